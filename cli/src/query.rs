//! `hoogoven query`: not built yet (arrives with its issue).

/// Arguments of `hoogoven query`.
#[derive(clap::Args)]
pub struct QueryArgs {
    /// Arguments (not yet defined).
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    pub rest: Vec<String>,
}

pub fn run(_args: &QueryArgs) -> Result<(), String> {
    Err("hoogoven query is not built yet".into())
}

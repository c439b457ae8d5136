//! `hoogoven serve`: not built yet (arrives with its issue).

/// Arguments of `hoogoven serve`.
#[derive(clap::Args)]
pub struct ServeArgs {
    /// Arguments (not yet defined).
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    pub rest: Vec<String>,
}

pub fn run(_args: &ServeArgs) -> Result<(), String> {
    Err("hoogoven serve is not built yet".into())
}

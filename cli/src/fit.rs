//! `hoogoven fit`: not built yet (arrives with its issue).

/// Arguments of `hoogoven fit`.
#[derive(clap::Args)]
pub struct FitArgs {
    /// Arguments (not yet defined).
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    pub rest: Vec<String>,
}

pub fn run(_args: &FitArgs) -> Result<(), String> {
    Err("hoogoven fit is not built yet".into())
}

//! `hoogoven sweep`: not built yet (arrives with its issue).

/// Arguments of `hoogoven sweep`.
#[derive(clap::Args)]
pub struct SweepArgs {
    /// Arguments (not yet defined).
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    pub rest: Vec<String>,
}

pub fn run(_args: &SweepArgs) -> Result<(), String> {
    Err("hoogoven sweep is not built yet".into())
}

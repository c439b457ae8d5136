//! `hoogoven study`: not built yet (arrives with its issue).

/// Arguments of `hoogoven study`.
#[derive(clap::Args)]
pub struct StudyArgs {
    /// Arguments (not yet defined).
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    pub rest: Vec<String>,
}

pub fn run(_args: &StudyArgs) -> Result<(), String> {
    Err("hoogoven study is not built yet".into())
}

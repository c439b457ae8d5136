//! `hoogoven query MODEL name=value ...`: one answer of a surrogate model as
//! JSON on stdout (outputs with held-out errors, out-of-box flags).
//!
//! Owns: arguments and printing. Must not: evaluate anything itself (that is
//! `hoogoven_rom::Model::query`).

use std::path::PathBuf;

use hoogoven_rom::json::{answer_json, model_summary_json, params_from_assignments, read_model};

/// Arguments of `hoogoven query`.
#[derive(clap::Args)]
#[command(
    long_about = "Ask a surrogate model (from `hoogoven fit`) for its outputs at one operating point. \
Give every parameter as name=value (in the units of the dataset); the answer is JSON: each output's \
value (a number, or an array for a profile) with its held-out RMSE, and whether the point lies inside \
the training box. Outside the box the model answers at the nearest point of the box and says, per \
parameter, how far out the query was in box widths (out_of_box); it never extrapolates silently.\n\n\
`hoogoven query MODEL --describe` lists the parameters with their box, and the outputs. Without MODEL \
the shipped model of the reduced EBF slot answers (models/ebf-reduced.hgm, embedded).",
    after_help = "Examples:\n  hoogoven query --describe\n  hoogoven query models/ebf.hgm --describe\n  \
hoogoven query models/ebf.hgm raceway_rate=0.0015 ore_coke=3.0"
)]
pub struct QueryArgs {
    /// Model file (from `hoogoven fit`); omitted, the shipped model of the
    /// reduced EBF slot (models/ebf-reduced.hgm, embedded in the binary).
    pub model: Option<PathBuf>,
    /// One name=value per parameter.
    pub assignments: Vec<String>,
    /// Print the model's parameters (with the training box), outputs and provenance instead.
    #[arg(long)]
    pub describe: bool,
    /// Compact JSON on one line.
    #[arg(long)]
    pub compact: bool,
}

/// The shipped model, embedded so `hoogoven query name=value ...` works
/// without any file.
const SHIPPED_MODEL: &[u8] = include_bytes!("../../models/ebf-reduced.hgm");

pub fn run(args: &QueryArgs) -> Result<(), String> {
    // A first argument of the form name=value is an assignment: the shipped
    // model answers.
    let mut assignments = args.assignments.clone();
    let model = match &args.model {
        Some(p) if p.is_file() || !p.to_string_lossy().contains('=') => read_model(p)?,
        other => {
            if let Some(p) = other {
                assignments.insert(0, p.to_string_lossy().into_owned());
            }
            hoogoven_rom::Model::from_bytes(SHIPPED_MODEL)
                .map_err(|e| format!("(embedded models/ebf-reduced.hgm): {e}"))?
        }
    };
    let args = &QueryArgs {
        model: None,
        assignments,
        describe: args.describe,
        compact: args.compact,
    };
    let value = if args.describe {
        model_summary_json(&model)
    } else {
        let params = params_from_assignments(&model, &args.assignments)?;
        let answer = model.query(&params).map_err(|e| e.to_string())?;
        if !answer.inside() {
            eprintln!(
                "warning: the query is outside the training box (up to {:.3} box widths); \
                 values are those at the nearest point of the box",
                answer.max_out_of_box()
            );
        }
        answer_json(&model, &params, &answer)
    };
    let text = if args.compact {
        serde_json::to_string(&value)
    } else {
        serde_json::to_string_pretty(&value)
    }
    .map_err(|e| e.to_string())?;
    // A reader that closed the pipe early (`| head -1`) has what it wanted:
    // not an error, and never a panic.
    use std::io::Write;
    match writeln!(std::io::stdout(), "{text}") {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            Err(format!("cannot write the answer: {e}"))
        }
        _ => Ok(()),
    }
}

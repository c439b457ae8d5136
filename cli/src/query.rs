//! `hoogoven query MODEL name=value ...`: one answer of a surrogate model as
//! JSON on stdout (outputs with held-out errors, out-of-box flags).
//!
//! Owns: arguments and printing. Must not: evaluate anything itself (that is
//! `hoogoven_rom::Model::query`).

use std::path::PathBuf;

use hoogoven_rom::json::{
    answer_json, fmt_number, model_summary_json, params_from_assignments, read_model,
};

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
                "warning: the query is outside the training box (up to {} box widths); \
                 values are those at the nearest point of the box",
                fmt_number(answer.max_out_of_box())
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
    write_answer(&mut std::io::stdout(), &text)
}

/// Writes the answer and a newline. A reader that closed the pipe early
/// (`| head -1`) has what it wanted: not an error, and never a panic (as
/// `println!` would).
fn write_answer(out: &mut impl std::io::Write, text: &str) -> Result<(), String> {
    match writeln!(out, "{text}").and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
            Err(format!("cannot write the answer: {e}"))
        }
        _ => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::write_answer;
    use std::io::{Error, ErrorKind, Write};

    /// A writer whose reader has gone, or whose disk is full.
    struct Failing(ErrorKind);

    impl Write for Failing {
        fn write(&mut self, _: &[u8]) -> std::io::Result<usize> {
            Err(Error::from(self.0))
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Err(Error::from(self.0))
        }
    }

    /// `hoogoven query ... | head -1`: the closed pipe is not an error and
    /// not a panic; any other write failure is an error that says so.
    #[test]
    fn a_closed_pipe_ends_the_answer_quietly() {
        assert_eq!(
            write_answer(&mut Failing(ErrorKind::BrokenPipe), "{}"),
            Ok(())
        );
        let e = write_answer(&mut Failing(ErrorKind::StorageFull), "{}").unwrap_err();
        assert!(e.starts_with("cannot write the answer"), "{e}");
        let mut ok = Vec::new();
        assert_eq!(write_answer(&mut ok, "{\"a\": 1}"), Ok(()));
        assert_eq!(ok, b"{\"a\": 1}\n");
    }
}

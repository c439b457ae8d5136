//! `hoogoven fit DATASET --out MODEL`: fits a surrogate to a sweep's dataset
//! and writes the model file (binary, read by `hoogoven query`, `hoogoven
//! serve`, the Rust API and the C ABI) and a JSON summary beside it.
//!
//! Owns: arguments, the printed cross-validation table and fit report, the
//! files. Must not: fit anything itself (that is `hoogoven_rom::fit`).

use std::path::PathBuf;

use hoogoven_rom::dataset::Dataset;
use hoogoven_rom::fit::{BasisChoice, FitOptions, FitReport, Selection, fit_dataset_with_report};
use hoogoven_rom::json::{model_summary_json, write_model};
use serde_json::json;

/// Arguments of `hoogoven fit`.
#[derive(clap::Args)]
#[command(
    long_about = "Fit a surrogate model to a sweep's dataset (hoogoven-dataset/1 JSON, written by \
`hoogoven sweep collect`).\n\n\
Per output group (descent, deadman, gas, pressure, ...): centre/scale, a POD basis, the POD \
coefficients as Legendre polynomials or Gaussian RBFs of the parameters; rank, basis and ridge are \
chosen by k-fold cross-validation; then one constrained least-squares problem (Clarabel) makes the \
dataset's constraints (nonnegative, share, monotone_in_blast_rate, lower/upper) hold on the \
reconstructed outputs over a dense set of points in the parameter box. The held-out error per output \
(k-fold, of the constrained fit) is stored in the model and carried by every answer.\n\n\
Writes MODEL (binary, CRC-checked) and MODEL with extension .json (box, outputs, held-out errors, \
provenance, the cross-validation table).",
    after_help = "Examples:\n  hoogoven fit sweep/dataset.json --out models/ebf.hgm\n  \
hoogoven fit data.json --out m.hgm --ranks 1,2,3 --degrees 2,3 --rbf-widths ''\n  \
hoogoven query models/ebf.hgm raceway_rate=0.0015 ore_coke=3"
)]
pub struct FitArgs {
    /// Dataset file (hoogoven-dataset/1 JSON).
    pub dataset: PathBuf,
    /// Model file to write; the JSON summary goes beside it (extension .json).
    #[arg(long)]
    pub out: PathBuf,
    /// POD ranks to try, comma-separated (1..=8).
    #[arg(long, value_delimiter = ',', default_value = "1,2,3,4,5,6,7,8")]
    pub ranks: Vec<usize>,
    /// Total degrees of the Legendre polynomials to try, comma-separated (0..=6; empty for none).
    /// Degree 0 is the constant, for an output that does not move with the parameters beyond
    /// its noise.
    #[arg(long, value_delimiter = ',', default_value = "0,1,2,3,4")]
    pub degrees: Vec<String>,
    /// Widths of the Gaussian RBFs to try, relative to the centre spacing (empty for none).
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    pub rbf_widths: Vec<String>,
    /// Relative ridge weights to try.
    #[arg(long, value_delimiter = ',', default_value = "1e-10,1e-7,1e-4,1e-2")]
    pub ridges: Vec<f64>,
    /// Folds of the cross-validation.
    #[arg(long, default_value_t = 5)]
    pub folds: usize,
    /// Seed of the fold assignment.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Points of the dense constraint set in the parameter box.
    #[arg(long, default_value_t = 400)]
    pub dense_points: usize,
    /// How to choose from the cross-validation: "one-se" (of the configurations within one
    /// standard error of the least CV error, the one with the fewest coefficients) or "least"
    /// (the least CV error, a richer fit winning by 1 %), to compare.
    #[arg(long, default_value = "one-se", value_parser = ["one-se", "least"])]
    pub select: String,
    /// Fit without the physics constraints (ridge least squares only), to compare.
    #[arg(long)]
    pub unconstrained: bool,
}

fn parse_list<T: std::str::FromStr>(items: &[String], what: &str) -> Result<Vec<T>, String> {
    items
        .iter()
        .filter(|s| !s.trim().is_empty())
        .map(|s| {
            s.trim()
                .parse::<T>()
                .map_err(|_| format!("--{what}: {s:?} is not a number"))
        })
        .collect()
}

pub fn run(args: &FitArgs) -> Result<(), String> {
    let json_path = args.out.with_extension("json");
    let same = |a: &std::path::Path, b: &std::path::Path| {
        a == b
            || std::fs::canonicalize(a)
                .ok()
                .zip(std::fs::canonicalize(b).ok())
                .is_some_and(|(x, y)| x == y)
    };
    if same(&json_path, &args.dataset) || same(&args.out, &args.dataset) {
        return Err(format!(
            "--out {}: the model or its summary ({}) would overwrite the dataset {}; \
             choose another name (e.g. {})",
            args.out.display(),
            json_path.display(),
            args.dataset.display(),
            args.out.with_extension("model.hgm").display()
        ));
    }
    let dataset = Dataset::from_path(&args.dataset).map_err(|e| e.to_string())?;
    let mut bases = vec![];
    for d in parse_list::<usize>(&args.degrees, "degrees")? {
        bases.push(BasisChoice::Legendre { degree: d });
    }
    for w in parse_list::<f64>(&args.rbf_widths, "rbf-widths")? {
        bases.push(BasisChoice::Gaussian { width_factor: w });
    }
    let options = FitOptions {
        ranks: args.ranks.clone(),
        bases,
        ridges: args.ridges.clone(),
        folds: args.folds,
        seed: args.seed,
        constrain: !args.unconstrained,
        dense_points: args.dense_points,
        selection: if args.select == "least" {
            Selection::LeastError
        } else {
            Selection::OneStandardError
        },
        ..FitOptions::default()
    };
    eprintln!(
        "fitting {} ({} runs, {} parameters, {} outputs)...",
        args.dataset.display(),
        dataset.runs.len(),
        dataset.parameters.len(),
        dataset.outputs.len()
    );
    let (model, report) = fit_dataset_with_report(&dataset, &options)
        .map_err(|e| format!("{}: {e}", args.dataset.display()))?;
    print_report(&report);
    if let Some(dir) = args.out.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("{}: cannot create: {e}", dir.display()))?;
    }
    write_model(&model, &args.out)?;
    let mut summary = model_summary_json(&model);
    summary["fit"] = report_json(&report, &options);
    summary["dataset_file"] = json!(args.dataset.display().to_string());
    let text = serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?;
    std::fs::write(&json_path, text + "\n")
        .map_err(|e| format!("{}: cannot write: {e}", json_path.display()))?;
    println!("wrote {} and {}", args.out.display(), json_path.display());
    Ok(())
}

fn print_report(report: &FitReport) {
    for w in &report.warnings {
        eprintln!("warning: {w}");
    }
    for g in &report.groups {
        println!(
            "\ngroup {:?}: {} runs x {} values",
            g.name, g.n_runs, g.n_values
        );
        println!("  cross-validation (RMSE in output standard deviations, best ridge per row):");
        println!(
            "  {:>8} {:>5} {:>8} {:>10}",
            "basis", "rank", "ridge", "cv_rmse"
        );
        for r in &g.cv_table {
            let mark = if *r == g.chosen { "  <- chosen" } else { "" };
            println!(
                "  {:>8} {:>5} {:>8.0e} {:>10.4}{mark}",
                r.basis.to_string(),
                r.rank,
                r.ridge,
                r.cv_rmse
            );
        }
        println!(
            "  chosen: {} rank {} ridge {:.0e}; constraints: {} rows at {} points, {} exchange rounds, \
             max violation {:.2e}, {} Clarabel iterations",
            g.chosen.basis,
            g.chosen.rank,
            g.chosen.ridge,
            g.constraint_rows,
            g.constraint_points,
            g.exchange_rounds,
            g.max_violation,
            g.solver_iterations
        );
        println!("  held-out error (k-fold, constrained fit):");
        for o in &g.heldout {
            println!(
                "    {:<28} RMSE {:>11.4e} {:<8} normalised {:>7.3} %",
                o.name,
                o.rmse,
                o.units,
                100.0 * o.nrmse
            );
        }
    }
    println!("\nfit time {:.2} s", report.fit_time_s);
}

fn report_json(report: &FitReport, options: &FitOptions) -> serde_json::Value {
    let groups: Vec<_> = report
        .groups
        .iter()
        .map(|g| {
            json!({
                "name": g.name, "n_runs": g.n_runs, "n_values": g.n_values,
                "chosen": {"basis": g.chosen.basis.to_string(), "rank": g.chosen.rank, "ridge": g.chosen.ridge, "cv_rmse": g.chosen.cv_rmse},
                "cv_table": g.cv_table.iter().map(|r| json!({"basis": r.basis.to_string(), "rank": r.rank, "ridge": r.ridge, "cv_rmse": r.cv_rmse})).collect::<Vec<_>>(),
                "heldout": g.heldout.iter().map(|o| json!({"name": o.name, "units": o.units, "rmse": o.rmse, "nrmse": o.nrmse})).collect::<Vec<_>>(),
                "constraint_points": g.constraint_points, "constraint_rows": g.constraint_rows,
                "exchange_rounds": g.exchange_rounds, "max_violation": g.max_violation,
                "solver_iterations": g.solver_iterations,
            })
        })
        .collect();
    json!({
        "folds": options.folds, "seed": options.seed, "constrained": options.constrain,
        "selection": match options.selection {
            Selection::OneStandardError => "one-se",
            Selection::LeastError => "least",
        },
        "dense_points": options.dense_points, "fit_time_s": report.fit_time_s,
        "warnings": report.warnings, "groups": groups,
    })
}

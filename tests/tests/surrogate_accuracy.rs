//! The surrogate against the full solver (issue 6, item 5), by small
//! sweeps run with the sweep engine of `hoogoven sweep` (included by path:
//! the same code), fitted on part of the points with `hoogoven_rom::fit`
//! and checked on the points held out: scalar outputs within 5 % relative
//! error, radial profiles within 10 % normalised RMSE (RMSE over the
//! profile / RMS of the solver's profile).
//! - Gas distribution: `scenes/sweeps/ebf-blast.plan.toml` (24 Sobol points
//!   of blast rate, gas temperature and top pressure through one charged
//!   packing, a warm start; 3 packings at the box centre, whose spread is
//!   reported beside). A warm-started run is checked against the same
//!   scene run from t = 0, to the bit.
//! - Burden descent: `scenes/sweeps/ebf-cold-ci.plan.toml` (12 Sobol
//!   points of the two raceways' rates in the reduced EBF-like cold slot,
//!   where all the burden leaves at the raceways at the set rates, from one
//!   bed: a warm start; 2 beds at the centre, whose spread is reported
//!   beside). Fits of the committed cold and reduced-EBF datasets (2 and 4
//!   parameters) are checked for the constraints on fine grids over the
//!   whole box, not only at the training points, and for a query outside
//!   the box being flagged with how far out.
//!
//! The sweep folder is kept in the target's temporary folder under the
//! plan's hash, so a killed test continues its sweep where it stopped.
//! Must not: copy expected values from the code's own output (the limits
//! are the issue's), or shrink the check to pass: if a run is too slow the
//! scene is made smaller, not the tolerance wider.

#[path = "../../cli/src/sweep/engine.rs"]
#[allow(dead_code)]
mod engine;

use hoogoven_rom::dataset::Dataset;
use hoogoven_rom::fit::{BasisChoice, FitOptions, fit_dataset_with_report};
use hoogoven_rom::model::Model;
use std::path::{Path, PathBuf};

fn plan_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/sweeps/ebf-cold-ci.plan.toml")
}

/// Runs (or continues) the CI sweep once per test process and returns its
/// dataset (the tests share it; a second caller waits for the first).
fn sweep_dataset() -> (engine::Plan, Dataset) {
    static SWEEP: std::sync::OnceLock<(engine::Plan, Dataset, PathBuf)> =
        std::sync::OnceLock::new();
    let (plan, ds, _) = SWEEP.get_or_init(|| run_sweep(&plan_path(), "ci"));
    (plan.clone(), ds.clone())
}

/// The blast sweep `scenes/sweeps/ebf-blast.plan.toml` (a warm start: one
/// packing per seed), once per test process: plan, dataset, sweep folder.
fn blast_sweep() -> &'static (engine::Plan, Dataset, PathBuf) {
    static SWEEP: std::sync::OnceLock<(engine::Plan, Dataset, PathBuf)> =
        std::sync::OnceLock::new();
    SWEEP.get_or_init(|| {
        let plan =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/sweeps/ebf-blast.plan.toml");
        run_sweep(&plan, "blast")
    })
}

/// The test binary's size and modification time, in hex: changes with
/// every rebuild.
fn build_stamp() -> String {
    let meta = std::env::current_exe().and_then(std::fs::metadata);
    let (len, nanos) = meta.map_or((0, 0), |m| {
        let t = m
            .modified()
            .ok()
            .and_then(|t| t.duration_since(std::time::UNIX_EPOCH).ok())
            .map_or(0, |d| d.as_nanos());
        (m.len(), t)
    });
    format!("{len:x}{nanos:x}")
}

fn run_sweep(plan_file: &Path, tag: &str) -> (engine::Plan, Dataset, PathBuf) {
    let plan = engine::Plan::load(plan_file).expect("the plan loads");
    let runs = plan.runs().unwrap();
    // Keyed by the runs and by this build: a rebuilt test binary (new code)
    // runs the sweep afresh instead of reading summaries an older build
    // wrote. Locally an unchanged build reuses them; CI starts clean.
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!(
        "sweep-{tag}-{}-{}",
        engine::runs_hash(&plan, &runs),
        build_stamp()
    ));
    let t0 = std::time::Instant::now();
    let events = |e: engine::Event| match e {
        engine::Event::Finished { id, wall_s, .. } => eprintln!("  {id}: {wall_s:.1} s"),
        engine::Event::Failed { id, error } => eprintln!("  {id}: FAILED: {error}"),
        engine::Event::Start { total, done, .. } => {
            eprintln!(
                "{tag} sweep: {total} runs, {done} done before, in {}",
                dir.display()
            )
        }
        engine::Event::Prelude { seed, wall_s, .. } => {
            eprintln!("  prelude of seed {seed}: {wall_s:.1} s")
        }
        _ => {}
    };
    let report = engine::execute(&plan, &dir, 2, engine::Shard::ALL, &events).unwrap();
    assert!(report.failed.is_empty(), "failed runs: {:?}", report.failed);
    eprintln!(
        "{tag} sweep: {} runs ran, {} kept from before, {:.1} s wall",
        report.ran.len(),
        report.skipped,
        t0.elapsed().as_secs_f64()
    );
    let (json, warnings) = engine::collect(&dir, false).unwrap();
    for w in &warnings {
        eprintln!("warning: {w}");
    }
    let text = serde_json::to_string(&json).unwrap();
    let ds = Dataset::from_json_in(&text, &format!("{tag} sweep dataset"))
        .expect("collect writes a valid dataset");
    (plan, ds, dir)
}

/// Relative error measure of one output: |a - b| / |b| for a scalar, and
/// RMSE(a - b) / RMS(b) for a profile.
fn rel_error(pred: &[f64], truth: &[f64]) -> f64 {
    let n = truth.len() as f64;
    let se: f64 = pred.iter().zip(truth).map(|(a, b)| (a - b) * (a - b)).sum();
    let rms: f64 = (truth.iter().map(|b| b * b).sum::<f64>() / n).sqrt();
    (se / n).sqrt() / rms
}

fn values_of(ds: &Dataset, run: usize, name: &str) -> Option<Vec<f64>> {
    let v = ds.runs[run].values.get(name)?.as_ref()?;
    v.iter().map(|x| *x).collect()
}

fn predict(model: &Model, params: &[f64], name: &str) -> Vec<f64> {
    let a = model.query(params).expect("a query of the right size");
    let (_, _, first, len) = model
        .output_location(name)
        .expect("the output is in the model");
    a.values()[first..first + len].to_vec()
}

/// Prints, per output, the worst held-out error of `model` over the runs
/// `held` (scalars: relative error, limit 5 %; profiles: normalised RMSE,
/// limit 10 %) beside the spread of the runs `scatter` (each against their
/// mean, the same measure; headed `spread`), and returns the outputs over
/// their limit.
fn held_out_table(
    ds: &Dataset,
    model: &Model,
    held: &[usize],
    scatter: &[usize],
    spread: &str,
) -> Vec<String> {
    println!(
        "{:<16} {:>8} {:>7} {:>10} {:>16}  verdict",
        "output", "kind", "limit", "held-out", spread
    );
    let mut failures = Vec::new();
    for o in &ds.outputs {
        let limit = if o.len() == 1 { 0.05 } else { 0.10 };
        let runs: Vec<Vec<f64>> = scatter
            .iter()
            .filter_map(|&i| values_of(ds, i, &o.name))
            .collect();
        let floor = if runs.len() >= 2 {
            let mean: Vec<f64> = (0..runs[0].len())
                .map(|k| runs.iter().map(|s| s[k]).sum::<f64>() / runs.len() as f64)
                .collect();
            runs.iter().map(|s| rel_error(s, &mean)).fold(0.0, f64::max)
        } else {
            f64::NAN
        };
        let mut worst: f64 = 0.0;
        for &i in held {
            let Some(truth) = values_of(ds, i, &o.name) else {
                continue;
            };
            let pred = predict(model, &ds.runs[i].params, &o.name);
            worst = worst.max(rel_error(&pred, &truth));
        }
        let ok = worst <= limit;
        println!(
            "{:<16} {:>8} {:>6.0}% {:>9.2}% {:>15.2}%  {}",
            o.name,
            if o.len() == 1 { "scalar" } else { "profile" },
            limit * 100.0,
            worst * 100.0,
            floor * 100.0,
            if ok { "ok" } else { "OVER" }
        );
        if !ok {
            failures.push(format!(
                "{}: held-out error {:.2} % > {:.0} % ({spread} {:.2} %)",
                o.name,
                worst * 100.0,
                limit * 100.0,
                floor * 100.0
            ));
        }
    }
    failures
}

/// The accuracy check on the descent sweep: 12 Sobol points of the
/// two raceways' rates in the cold slot, all from one bed (seed 1, a warm
/// start at 8 s), fitted on 9 and checked on the 3 held out (every fourth
/// point from the second): the shaft descent and the hearth force within
/// 5 % relative error, the descent profiles at two heights and the ore
/// share by radius within 10 % normalised RMSE. Beside each, the spread of
/// two beds of the same charge (seeds 1-2) at the box centre, by the same
/// measure: what the answer owes to the random packing (reported).
///
/// In `ebf-mini.toml` (pellets removed wherever they reach a drawn line,
/// each run its own bed) the same check failed by 17-88 %: the outflow
/// there is set by no parameter, and the solver's own scatter was 13-26 %
/// (docs/sweeps.md).
#[test]
fn surrogate_matches_the_full_solver_on_held_out_runs() {
    let (plan, ds) = sweep_dataset();
    let n_samples = plan.spec.sweep.samples;
    let runs = plan.runs().unwrap();
    assert_eq!(
        ds.runs.len(),
        runs.len(),
        "every run of the plan is in the dataset"
    );

    // Held out: every fourth sample point from the second (3 of 12),
    // spread over the design.
    let held: Vec<usize> = (0..ds.runs.len())
        .filter(|&i| runs[i].role == "sample" && runs[i].point % 4 == 1)
        .collect();
    let scatter: Vec<usize> = (0..ds.runs.len())
        .filter(|&i| runs[i].role == "scatter")
        .collect();
    assert_eq!(held.len(), (n_samples + 2) / 4);
    assert!(held.len() >= 3, "at least three held-out points");
    assert!(scatter.len() >= 2);
    let mut train = ds.clone();
    train.runs = (0..ds.runs.len())
        .filter(|&i| runs[i].role == "sample" && !held.contains(&i))
        .map(|i| ds.runs[i].clone())
        .collect();

    let t0 = std::time::Instant::now();
    let (model, report) =
        fit_dataset_with_report(&train, &FitOptions::default()).expect("the fit succeeds");
    eprintln!("fit: {:.2} s", t0.elapsed().as_secs_f64());
    for g in &report.groups {
        eprintln!(
            "group {}: {} runs, chosen {} rank {} ridge {:.0e}, max violation on the check set {:.2e}",
            g.name, g.n_runs, g.chosen.basis, g.chosen.rank, g.chosen.ridge, g.max_violation
        );
    }

    let failures = held_out_table(&ds, &model, &held, &scatter, "packing spread");
    assert!(failures.is_empty(), "outputs off the limit: {failures:#?}");
}

/// The accuracy check on the blast sweep: 24 Sobol points of
/// blast rate, gas temperature and top pressure through one charged
/// packing (seed 1, a warm start), fitted on 18 with `hoogoven fit`'s
/// defaults and checked on the 6 held out (every fourth point from the
/// second): the pressure drop and the centre share within 5 % relative
/// error, the upward gas profile within 10 % normalised RMSE. Beside each,
/// the spread over three other packings of the same charge at the box
/// centre (seeds 1-3): what the answer owes to the random packing, which no
/// model of these parameters can know. It is reported, not asserted.
#[test]
fn the_blast_surrogate_matches_the_full_solver_on_held_out_runs() {
    let (plan, ds, _) = blast_sweep();
    let runs = plan.runs().unwrap();
    assert_eq!(
        ds.runs.len(),
        runs.len(),
        "every run of the plan is in the dataset"
    );
    let held: Vec<usize> = (0..runs.len())
        .filter(|&i| runs[i].role == "sample" && runs[i].point % 4 == 1)
        .collect();
    let scatter: Vec<usize> = (0..runs.len())
        .filter(|&i| runs[i].role == "scatter")
        .collect();
    assert_eq!(held.len(), plan.spec.sweep.samples / 4);
    assert!(scatter.len() >= 2);
    let mut train = ds.clone();
    train.runs = (0..runs.len())
        .filter(|&i| runs[i].role == "sample" && !held.contains(&i))
        .map(|i| ds.runs[i].clone())
        .collect();
    let t0 = std::time::Instant::now();
    let (model, report) =
        fit_dataset_with_report(&train, &FitOptions::default()).expect("the fit succeeds");
    eprintln!(
        "fit of {} runs: {:.2} s",
        train.runs.len(),
        t0.elapsed().as_secs_f64()
    );
    for g in &report.groups {
        eprintln!(
            "group {}: chosen {} rank {} ridge {:.0e}",
            g.name, g.chosen.basis, g.chosen.rank, g.chosen.ridge
        );
    }
    let failures = held_out_table(ds, &model, &held, &scatter, "packing spread");
    assert!(failures.is_empty(), "outputs off the limit: {failures:#?}");
}

/// A warm-started run (continued from its seed's prelude) ends in the same
/// state, to the bit, as the same scene run from t = 0: the checkpoints it
/// leaves are byte for byte the same, and so are the observables.
#[test]
fn a_warm_started_run_ends_where_the_run_from_the_start_does() {
    let (plan, _, dir) = blast_sweep();
    let runs = plan.runs().unwrap();
    let run = &runs[0];
    let text = plan.scene_text(run).unwrap();
    let name = "run-0000 from t = 0";
    let base = plan.base_path.parent().unwrap().to_path_buf();
    let spec = hoogoven_fullsim::scene::parse_scene(&text, name).unwrap();
    let built = hoogoven_fullsim::scene::build_scene(spec, name, &base, Some(1)).unwrap();
    let cold = Path::new(env!("CARGO_TARGET_TMPDIR")).join("blast-run-0000-cold");
    let _ = std::fs::remove_dir_all(&cold);
    let info = hoogoven_fullsim::io::SceneInfo {
        name: run.id.clone(),
        file: name.into(),
        hash: hoogoven_fullsim::scene::scene_hash(&text),
        seed: run.seed,
    };
    let opts = hoogoven_fullsim::run::RunOptions {
        out: cold.clone(),
        resume: false,
        also_accept: None,
    };
    hoogoven_fullsim::run::run_scene(built, &info, &opts, &mut |_| {}).unwrap();
    let warm = engine::run_dir(dir, &run.id);
    let done: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(warm.join("done.json")).unwrap()).unwrap();
    assert!(
        done["warm_start_from"].is_string(),
        "the sweep's run was warm-started: {done}"
    );
    let a = std::fs::read(cold.join("checkpoint.bin")).unwrap();
    let b = std::fs::read(warm.join("checkpoint.bin")).unwrap();
    assert!(
        a == b,
        "final checkpoints differ ({} vs {} bytes)",
        a.len(),
        b.len()
    );
    let obs = |d: &Path| -> serde_json::Value {
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap())
                .unwrap();
        s["observables"].clone()
    };
    let (a, b) = (obs(&cold), obs(&warm));
    assert!(a.is_object() && !a.as_object().unwrap().is_empty());
    if let Some(path) = first_difference(&a, &b, "") {
        panic!("the observables differ first at {path}");
    }
}

/// Where two JSON trees first differ (a path), ignoring wall times.
fn first_difference(a: &serde_json::Value, b: &serde_json::Value, at: &str) -> Option<String> {
    use serde_json::Value;
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let keys: std::collections::BTreeSet<&String> = x.keys().chain(y.keys()).collect();
            keys.into_iter()
                .filter(|k| k.as_str() != "wall_time_s")
                .find_map(|k| match (x.get(k), y.get(k)) {
                    (Some(p), Some(q)) => first_difference(p, q, &format!("{at}/{k}")),
                    _ => Some(format!("{at}/{k} (in one only)")),
                })
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => x
            .iter()
            .zip(y)
            .enumerate()
            .find_map(|(i, (p, q))| first_difference(p, q, &format!("{at}/{i}"))),
        _ => (a != b).then(|| format!("{at}: {a} vs {b}")),
    }
}

/// Fits a committed dataset of `models/` with `options` and checks its
/// constraints on a grid of `per_axis` points per parameter (both ends
/// included): no violation above 1e-6 of the output's size (the QP holds
/// them on a dense set of its own; this grid is another). Returns the
/// dataset and the model.
fn constraints_on_a_grid(file: &str, options: &FitOptions, per_axis: usize) -> (Dataset, Model) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(file);
    let text = std::fs::read_to_string(&path).expect("the committed dataset");
    let ds = Dataset::from_json_in(&text, file).expect("a valid dataset");
    let model = hoogoven_rom::fit::fit_dataset(&ds, options).expect("the fit succeeds");
    let dim = ds.parameters.len();
    let total = per_axis.pow(dim as u32);
    let mut checked = 0;
    let mut worst = (0.0f64, String::new());
    for k in 0..total {
        let mut rest = k;
        let params: Vec<f64> = ds
            .parameters
            .iter()
            .map(|p| {
                let i = rest % per_axis;
                rest /= per_axis;
                p.min + (p.max - p.min) * i as f64 / (per_axis - 1) as f64
            })
            .collect();
        let a = model.query(&params).unwrap();
        assert!(a.inside(), "{params:?} is inside the box");
        for o in &ds.outputs {
            let (_, _, first, len) = model.output_location(&o.name).unwrap();
            let v = &a.values()[first..first + len];
            // Violations in units of the output's typical size.
            let size = ds
                .runs
                .iter()
                .filter_map(|r| r.values.get(&o.name)?.as_ref())
                .flat_map(|v| v.iter().flatten())
                .fold(0.0f64, |m, x| m.max(x.abs()))
                .max(1e-300);
            let lower = match o.constraint {
                hoogoven_rom::dataset::Constraint::Nonnegative
                | hoogoven_rom::dataset::Constraint::Share => Some(0.0),
                _ => None,
            }
            .into_iter()
            .chain(o.lower)
            .fold(f64::NEG_INFINITY, f64::max);
            for &x in v {
                let below = (lower - x) / size;
                let above = o.upper.map_or(f64::NEG_INFINITY, |u| (x - u) / size);
                let viol = below.max(above);
                if viol > worst.0 {
                    worst = (viol, format!("{} = {x} at {params:?}", o.name));
                }
                checked += 1;
            }
        }
    }
    println!(
        "{file}: constraints at {checked} values of {total} grid points; worst violation {:.2e} of the output's size {}",
        worst.0, worst.1
    );
    assert!(
        worst.0 <= 1e-6,
        "{file}: constraint violated on the grid: {:?}",
        worst
    );
    (ds, model)
}

/// The constraints of the descent fits hold on fine grids over the whole
/// box, not only at the training points, and a query outside the box is
/// flagged with how far out. The data are the committed datasets of the
/// shipped cold and reduced-EBF descent models.
#[test]
fn constraints_hold_on_a_fine_grid_and_outside_is_flagged() {
    // The cold descent model's dataset (2 parameters): a 41 x 41 grid.
    constraints_on_a_grid("models/ebf-cold.dataset.json", &FitOptions::default(), 41);
    // The reduced EBF dataset (4 parameters): 6^4 = 1296 points.
    let options = FitOptions {
        ranks: vec![1, 2, 3, 4],
        bases: vec![
            BasisChoice::Legendre { degree: 1 },
            BasisChoice::Legendre { degree: 2 },
            BasisChoice::Gaussian { width_factor: 2.0 },
        ],
        folds: 4,
        ..FitOptions::default()
    };
    let (ds, model) = constraints_on_a_grid("models/ebf-reduced.dataset.json", &options, 6);

    // Outside the box: flagged, with the distance in box widths.
    let p0 = &ds.parameters[0];
    let mut params: Vec<f64> = ds
        .parameters
        .iter()
        .map(|p| 0.5 * (p.min + p.max))
        .collect();
    assert!(model.query(&params).unwrap().inside());
    params[0] = p0.max + 0.5 * (p0.max - p0.min);
    let a = model.query(&params).unwrap();
    assert!(!a.inside(), "a query beyond the box is flagged");
    assert!(
        (a.max_out_of_box() - 0.5).abs() < 1e-9,
        "{}",
        a.max_out_of_box()
    );
    params[0] = p0.min - 0.25 * (p0.max - p0.min);
    let a = model.query(&params).unwrap();
    assert!(!a.inside());
    assert!((a.out_of_box[0] - 0.25).abs() < 1e-9, "{}", a.out_of_box[0]);
}

#[test]
fn a_sweep_is_deterministic_and_resumes() {
    // Same plan and seed -> same samples, every value within its range, an
    // integer field rounded (the shipped descent plan sweeps pellets per
    // layer).
    let reduced =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/sweeps/ebf-reduced.plan.toml");
    let mut integers = 0;
    for file in [plan_path(), reduced] {
        let plan = engine::Plan::load(&file).unwrap();
        let a = plan.runs().unwrap();
        let b = engine::Plan::load(&file).unwrap().runs().unwrap();
        assert_eq!(a, b);
        for r in &a {
            for ((p, x), int) in plan
                .spec
                .parameters
                .iter()
                .zip(&r.params)
                .zip(&plan.integer)
            {
                assert!(*x >= p.min && *x <= p.max, "{} = {x}", p.name);
                if *int {
                    assert_eq!(x.fract(), 0.0, "{} = {x}", p.name);
                    integers += 1;
                }
            }
        }
    }
    assert!(integers > 0, "an integer field was sampled");
    // Scene text of a run carries its values and seed.
    let plan = engine::Plan::load(&plan_path()).unwrap();
    let a = plan.runs().unwrap();
    let text = plan.scene_text(&a[3]).unwrap();
    let spec = hoogoven_fullsim::scene::parse_scene(&text, "run-0003").unwrap();
    assert_eq!(spec.scene.seed, a[3].seed);
    let rate = |name: &str| spec.sinks.iter().find(|k| k.name == name).unwrap().rate;
    assert_eq!(rate("raceway-left-after"), Some(a[3].params[0]));
    assert_eq!(rate("raceway-right-after"), Some(a[3].params[1]));
    assert_eq!(
        rate("raceway-left"),
        Some(0.001),
        "the prelude's rate is kept"
    );
}

#[test]
fn an_interrupted_sweep_continues_to_the_same_bits() {
    let plan_file = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/sweep-resume.plan.toml");
    let plan = engine::Plan::load(&plan_file).unwrap();
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("sweep-resume");
    let _ = std::fs::remove_dir_all(&dir);
    let quiet = |_: engine::Event| {};
    let first = engine::execute(&plan, &dir, 2, engine::Shard::ALL, &quiet).unwrap();
    assert_eq!(first.ran, vec!["run-0000", "run-0001"]);
    let series = |id: &str| std::fs::read(engine::run_dir(&dir, id).join("series.csv")).unwrap();
    let (s0, s1) = (series("run-0000"), series("run-0001"));

    // Nothing left to do: both runs are skipped.
    let again = engine::execute(&plan, &dir, 2, engine::Shard::ALL, &quiet).unwrap();
    assert!(again.ran.is_empty());
    assert_eq!(again.skipped, 2);

    // run-0001 killed in the middle: rerun by hand with a progress callback
    // that panics after step 500 (its checkpoint at step 400 stays), then
    // the sweep resumes it from that checkpoint.
    let d1 = engine::run_dir(&dir, "run-0001");
    std::fs::remove_file(d1.join("done.json")).unwrap();
    std::fs::remove_file(d1.join("summary.json")).unwrap();
    std::fs::remove_file(d1.join("checkpoint.bin")).unwrap();
    {
        let text = std::fs::read_to_string(d1.join("scene.toml")).unwrap();
        let name = d1.join("scene.toml").display().to_string();
        let spec = hoogoven_fullsim::scene::parse_scene(&text, &name).unwrap();
        let base = plan.base_path.parent().unwrap().to_path_buf();
        let built = hoogoven_fullsim::scene::build_scene(spec, &name, &base, Some(1)).unwrap();
        let info = hoogoven_fullsim::io::SceneInfo {
            name: "run-0001".into(),
            file: name.clone(),
            hash: hoogoven_fullsim::scene::scene_hash(&text),
            seed: 1,
        };
        let opts = hoogoven_fullsim::run::RunOptions {
            out: d1.clone(),
            resume: false,
            also_accept: None,
        };
        let killed = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            let mut kill = |p: &hoogoven_fullsim::run::Progress| {
                if p.step > 500 {
                    panic!("killed at step {}", p.step);
                }
            };
            let _ = hoogoven_fullsim::run::run_scene(built, &info, &opts, &mut kill);
        }));
        assert!(killed.is_err(), "the run was cut short");
        assert!(
            d1.join("checkpoint.bin").is_file(),
            "its checkpoint at step 400 is there"
        );
        assert!(!d1.join("summary.json").exists());
    }
    // run-0000 killed before any checkpoint: restarted, same series.
    let d0 = engine::run_dir(&dir, "run-0000");
    std::fs::remove_file(d0.join("done.json")).unwrap();
    std::fs::remove_file(d0.join("checkpoint.bin")).unwrap();
    let resumed = std::sync::Mutex::new(Vec::new());
    let events = |e: engine::Event| {
        if let engine::Event::Started { id, resume } = e {
            resumed.lock().unwrap().push((id, resume));
        }
    };
    // Shard 1/2 takes run-0001 only, then shard 0/2 run-0000.
    let r1 = engine::execute(
        &plan,
        &dir,
        1,
        engine::Shard::parse("1/2").unwrap(),
        &events,
    )
    .unwrap();
    assert_eq!(r1.ran, vec!["run-0001"]);
    let r0 = engine::execute(
        &plan,
        &dir,
        1,
        engine::Shard::parse("0/2").unwrap(),
        &events,
    )
    .unwrap();
    assert_eq!(r0.ran, vec!["run-0000"]);
    let mut started = resumed.into_inner().unwrap();
    started.sort();
    assert_eq!(
        started,
        vec![
            ("run-0000".to_string(), false),
            ("run-0001".to_string(), true)
        ]
    );
    assert_eq!(
        series("run-0000"),
        s0,
        "a restarted run gives the same bits"
    );
    assert_eq!(series("run-0001"), s1, "a resumed run gives the same bits");

    // Collect: both runs, the missing observable null with a warning.
    let (ds, warnings) = engine::collect(&dir, false).unwrap();
    let runs = ds["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 2);
    assert!(runs.iter().all(|r| r["values"]["missing"].is_null()));
    assert!(
        runs.iter()
            .all(|r| r["values"]["shaft_descent"][0].is_number())
    );
    assert_eq!(
        warnings.iter().filter(|w| w.contains("missing")).count(),
        2,
        "{warnings:?}"
    );
    let text = serde_json::to_string(&ds).unwrap();
    let parsed = Dataset::from_json_in(&text, "resume dataset");
    // The rom refuses a dataset whose output is null in every run, or takes
    // it with the run dropped; either way it parses the format.
    if let Err(e) = &parsed {
        assert!(!e.message.contains("not a hoogoven-dataset/1"), "{e}");
    }

    // Another plan into the same folder is refused, naming the hash.
    let other = engine::Plan::from_text(
        &plan_file,
        std::fs::read_to_string(&plan_file)
            .unwrap()
            .replace("seed = 3", "seed = 4"),
    )
    .unwrap();
    let e = engine::execute(&other, &dir, 1, engine::Shard::ALL, &quiet).unwrap_err();
    assert!(e.contains("plan_hash") && e.contains("another plan"), "{e}");
}

#[test]
fn a_bad_plan_is_refused_naming_the_field() {
    let plan_file = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/sweep-resume.plan.toml");
    let good = std::fs::read_to_string(&plan_file).unwrap();
    let cases = [
        ("method = \"sobol\"", "method = \"grid\"", "sweep.method"),
        (
            "sinks[name=raceway-left].rate",
            "sinks[name=raceway-middle].rate",
            "sinks[name=raceway-middle]",
        ),
        ("min = 0.0003", "min = 0.0009", "parameters[0].max"),
        ("kind = \"scalar\"", "kind = \"vector\"", "outputs[0].kind"),
        (
            "\"run.end_time\" = 0.15",
            "\"run.end_tim\" = 0.15",
            "run.end_tim",
        ),
        (
            "\"run.end_time\" = 0.15",
            "\"run.end_time\" = -1.0",
            "end_time",
        ),
    ];
    for (from, to, field) in cases {
        assert!(good.contains(from), "{from}");
        let e = engine::Plan::from_text(&plan_file, good.replacen(from, to, 1)).unwrap_err();
        assert!(e.contains(field), "{to}: the error names {field}: {e}");
        assert!(
            e.contains("sweep-resume.plan.toml") || e.contains("ebf-mini.toml"),
            "{e}"
        );
    }
    // A warm start shares everything before the gas: it must end by then,
    // and only gas fields may be swept.
    let blast = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/sweeps/ebf-blast.plan.toml");
    let good = std::fs::read_to_string(&blast).unwrap();
    assert!(engine::Plan::from_text(&blast, good.clone()).is_ok());
    let cases = [
        (
            "warm_start = 3.45",
            "warm_start = 3.6",
            "sweep.warm_start",
            "gas.start",
        ),
        (
            "warm_start = 3.45",
            "warm_start = -1.0",
            "sweep.warm_start",
            "> 0",
        ),
        (
            "path = \"gas.temperature\"",
            "path = \"templates[name=pellet].diameter\"",
            "parameters[1].path",
            "gas.* (not gas.start)",
        ),
        (
            "transform = \"log\"",
            "transform = \"sqrt\"",
            "outputs[0].transform",
            "\"log\"",
        ),
    ];
    for (from, to, field, valid) in cases {
        assert!(good.contains(from), "{from}");
        let e = engine::Plan::from_text(&blast, good.replacen(from, to, 1)).unwrap_err();
        assert!(
            e.contains(field) && e.contains(valid) && e.contains("ebf-blast.plan.toml"),
            "{to}: the error names the file, {field} and {valid}: {e}"
        );
    }
    // A warm start may sweep a sink's fields when the sink starts at or
    // after it; not a sink acting before, nor its start or stop.
    let good = std::fs::read_to_string(plan_path()).unwrap();
    assert!(engine::Plan::from_text(&plan_path(), good.clone()).is_ok());
    let left = "path = \"sinks[name=raceway-left-after].rate\"";
    let cases = [
        (
            "warm_start = 8.0",
            "warm_start = 9.0",
            "sweep.warm_start",
            "<= sinks[name=raceway-left-after].start = 8 s",
        ),
        (
            left,
            "path = \"sinks[name=raceway-left].rate\"",
            "sweep.warm_start",
            "<= sinks[name=raceway-left].start = 0 s",
        ),
        (
            left,
            "path = \"sinks[name=raceway-left-after].start\"",
            "parameters[0].path",
            "sinks.*.* (not start or stop)",
        ),
        (
            left,
            "path = \"interactions.2.static_friction\"",
            "parameters[0].path",
            "acts only from a start time",
        ),
    ];
    for (from, to, field, valid) in cases {
        assert!(good.contains(from), "{from}");
        let e = engine::Plan::from_text(&plan_path(), good.replacen(from, to, 1)).unwrap_err();
        assert!(
            e.contains(field) && e.contains(valid) && e.contains("ebf-cold-ci.plan.toml"),
            "{to}: the error names the file, {field} and {valid}: {e}"
        );
    }
}

/// The gas model shipped as `models/ebf-gas.hgm`, fitted again here from
/// its committed dataset (51 runs of `scenes/sweeps/ebf-mini-gas.toml`,
/// `scenes/sweeps/ebf-gas.plan.toml`) with `hoogoven fit`'s defaults: the
/// pressure drop never falls as the blast rises, checked on a grid four
/// times finer along the blast than the QP's constraint points and at
/// every pellet count and size between them; the centre share stays within
/// [0, 1] and the upward gas speeds >= 0 there. The held-out accuracy of
/// this model is at its seed scatter and above the limits
/// (docs/sweeps.md); this checks the constraints on real data. These data
/// rise steeply with the blast (225-1920 Pa over the box), so an
/// unconstrained fit of them (`constrain: false`) passes this check too.
/// The test guards the shipped model's promise; it does not show that the
/// QP is needed.
#[test]
fn the_gas_model_pressure_drop_never_falls_as_the_blast_rises() {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/ebf-gas.dataset.json");
    let text = std::fs::read_to_string(&file).expect("the committed gas dataset");
    let ds = Dataset::from_json_in(&text, "models/ebf-gas.dataset.json").expect("a valid dataset");
    let model =
        hoogoven_rom::fit::fit_dataset(&ds, &FitOptions::default()).expect("the fit succeeds");
    let blast = ds
        .parameters
        .iter()
        .position(|p| p.role == hoogoven_rom::dataset::Role::BlastRate)
        .expect("a blast-rate parameter");
    let (_, _, dp_at, _) = model.output_location("pressure_drop").unwrap();
    let (_, _, share_at, _) = model.output_location("centre_share").unwrap();
    let (_, _, gas_at, gas_len) = model.output_location("gas_z0.65").unwrap();
    let dp_size = ds
        .runs
        .iter()
        .filter_map(|r| {
            r.values
                .get("pressure_drop")?
                .as_ref()?
                .first()
                .copied()
                .flatten()
        })
        .fold(0.0f64, f64::max);
    let (n_blast, n_other) = (81usize, 7usize);
    let others: Vec<usize> = (0..ds.parameters.len()).filter(|&i| i != blast).collect();
    let mut worst_fall = 0.0f64;
    let mut worst_bound = 0.0f64;
    for k in 0..n_other.pow(others.len() as u32) {
        let mut params: Vec<f64> = ds.parameters.iter().map(|p| p.min).collect();
        let mut rest = k;
        for &i in &others {
            let p = &ds.parameters[i];
            params[i] = p.min + (p.max - p.min) * (rest % n_other) as f64 / (n_other - 1) as f64;
            rest /= n_other;
        }
        let mut last = f64::NEG_INFINITY;
        for j in 0..n_blast {
            let p = &ds.parameters[blast];
            params[blast] = p.min + (p.max - p.min) * j as f64 / (n_blast - 1) as f64;
            let a = model.query(&params).unwrap();
            let v = a.values();
            worst_fall = worst_fall.max((last - v[dp_at]) / dp_size);
            last = v[dp_at];
            worst_bound = worst_bound
                .max(-v[share_at])
                .max(v[share_at] - 1.0)
                .max(-v[dp_at] / dp_size);
            for &g in &v[gas_at..gas_at + gas_len] {
                worst_bound = worst_bound.max(-g);
            }
        }
    }
    println!(
        "gas model: largest fall of the pressure drop along the blast {worst_fall:.2e} of its largest value; largest bound violation {worst_bound:.2e}"
    );
    assert!(
        worst_fall <= 1e-6,
        "the pressure drop falls by {worst_fall:e} of its size"
    );
    assert!(
        worst_bound <= 1e-6,
        "a bound is violated by {worst_bound:e}"
    );
}

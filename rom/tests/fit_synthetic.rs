//! The fit on synthetic datasets whose truth is known: a profile family of
//! known POD rank recovered to the noise level; constraints (nonnegative,
//! share, monotone in blast rate) satisfied on a fine grid of the box — finer
//! than and different from the fit's own constraint points — in cases built
//! so that unconstrained least squares violates them; the same bits for the
//! same data; dropped runs reported; Clarabel outcomes other than Solved
//! reported as errors.

use std::collections::BTreeMap;

use hoogoven_rom::Model;
use hoogoven_rom::dataset::{
    Constraint, Dataset, Kind, Output, Parameter, Provenance, Role, Run, Scale, Transform,
};
use hoogoven_rom::fit::{
    BasisChoice, FitError, FitOptions, Selection, fit_dataset, fit_dataset_with_report,
};

/// Deterministic standard normal numbers (Box-Muller on an LCG).
struct Noise(u64);
impl Noise {
    fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (u, v) = (self.uniform(), self.uniform());
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    }
}

fn param(name: &str, min: f64, max: f64, role: Role) -> Parameter {
    Parameter {
        name: name.into(),
        min,
        max,
        units: String::new(),
        role,
        scale: Scale::Linear,
    }
}

fn output(name: &str, group: &str, n: usize, constraint: Constraint) -> Output {
    Output {
        name: name.into(),
        group: group.into(),
        kind: if n == 0 { Kind::Scalar } else { Kind::Profile },
        coords: (0..n).map(|i| (i as f64 + 0.5) / n as f64).collect(),
        units: "u".into(),
        lower: None,
        upper: None,
        constraint,
        transform: Transform::None,
    }
}

/// A dataset of `n` runs on a stratified (Latin-hypercube-like) design, the
/// values from `f(params) -> per output values`.
fn dataset(
    params: Vec<Parameter>,
    outputs: Vec<Output>,
    n: usize,
    seed: u64,
    f: impl Fn(&[f64], &mut Noise) -> Vec<Vec<f64>>,
) -> Dataset {
    let mut noise = Noise(seed);
    let d = params.len();
    let perms: Vec<Vec<usize>> = (0..d)
        .map(|k| {
            let mut p: Vec<usize> = (0..n).collect();
            if k > 0 {
                for i in (1..n).rev() {
                    let j = (noise.uniform() * (i + 1) as f64) as usize;
                    p.swap(i, j.min(i));
                }
            }
            p
        })
        .collect();
    let runs = (0..n)
        .map(|i| {
            let x: Vec<f64> = (0..d)
                .map(|k| {
                    let u = (perms[k][i] as f64 + noise.uniform()) / n as f64;
                    params[k].min + u * (params[k].max - params[k].min)
                })
                .collect();
            let vals = f(&x, &mut noise);
            let mut values = BTreeMap::new();
            for (o, v) in outputs.iter().zip(vals) {
                values.insert(o.name.clone(), Some(v.into_iter().map(Some).collect()));
            }
            Run {
                id: format!("run-{i:04}"),
                seed: i as u64,
                params: x,
                values,
                wall_time_s: None,
            }
        })
        .collect();
    Dataset {
        format: "hoogoven-dataset/1".into(),
        provenance: Provenance::default(),
        parameters: params,
        outputs,
        runs,
    }
}

/// Defaults with a lighter constraint set and 4 folds (CI-sized); the
/// checks on fine grids below are independent of these points.
fn light() -> FitOptions {
    FitOptions {
        folds: 4,
        dense_points: 200,
        check_points: 800,
        ..FitOptions::default()
    }
}

fn quick_options() -> FitOptions {
    FitOptions {
        ranks: vec![1, 2, 3, 4],
        bases: vec![
            BasisChoice::Legendre { degree: 1 },
            BasisChoice::Legendre { degree: 2 },
            BasisChoice::Legendre { degree: 3 },
        ],
        ridges: vec![1e-10, 1e-6, 1e-3],
        ..light()
    }
}

/// Profile y(x; a, b) = a sin(pi x) + b^2 x(1 - x) over 16 coordinates: POD
/// rank 2, coefficients polynomial of degree 2 in (a, b); noise 1e-3.
#[test]
fn known_rank_profile_family_is_recovered_to_the_noise_level() {
    let sigma = 1e-3;
    let ds = dataset(
        vec![
            param("a", 0.5, 1.5, Role::None),
            param("b", 1.0, 2.0, Role::None),
        ],
        vec![output("p", "prof", 16, Constraint::None)],
        40,
        3,
        |x, nz| {
            let v = (0..16)
                .map(|i| {
                    let c = (i as f64 + 0.5) / 16.0;
                    x[0] * (std::f64::consts::PI * c).sin()
                        + x[1] * x[1] * c * (1.0 - c)
                        + sigma * nz.normal()
                })
                .collect();
            vec![v]
        },
    );
    let (model, report) = fit_dataset_with_report(&ds, &quick_options()).unwrap();
    let g = &report.groups[0];
    assert_eq!(g.chosen.rank, 2, "chosen {:?}", g.chosen);
    assert!(
        matches!(g.chosen.basis, BasisChoice::Legendre { degree: 2 | 3 }),
        "chosen {:?}",
        g.chosen
    );
    // Held-out RMSE: noise level (1e-3) plus fit error; bound 2 sigma.
    assert!(
        g.heldout[0].rmse < 2.0 * sigma,
        "held-out RMSE {}",
        g.heldout[0].rmse
    );
    assert!(
        g.heldout[0].rmse > 0.5 * sigma,
        "held-out RMSE {} below the noise: not held out?",
        g.heldout[0].rmse
    );
    // Against the noise-free truth on a 21 x 21 grid: within 2 sigma RMS.
    let mut se = 0.0;
    let mut count = 0.0;
    for i in 0..=20 {
        for j in 0..=20 {
            let (a, b) = (0.5 + i as f64 / 20.0, 1.0 + j as f64 / 20.0);
            let ans = model.query(&[a, b]).unwrap();
            for (k, y) in ans.values().iter().enumerate() {
                let c = (k as f64 + 0.5) / 16.0;
                let t = a * (std::f64::consts::PI * c).sin() + b * b * c * (1.0 - c);
                se += (y - t).powi(2);
                count += 1.0;
            }
        }
    }
    let rms = (se / count).sqrt();
    assert!(rms < 2.0 * sigma, "RMS error against the truth {rms}");
    // Every answer carries the stored held-out error.
    let ans = model.query(&[1.0, 1.5]).unwrap();
    assert!(ans.errors().iter().all(|&e| e > 0.0 && e < 3.0 * sigma));
}

/// A bump moving across the profile, y = exp(-((x - a)/0.12)^2): with few
/// modes and low degree, least squares rings below zero; the constrained
/// fit must not, anywhere in the box.
fn bump_dataset() -> Dataset {
    dataset(
        vec![param("a", 0.0, 1.0, Role::None)],
        vec![output("descent", "descent", 12, Constraint::Nonnegative)],
        30,
        5,
        |x, _| {
            vec![
                (0..12)
                    .map(|i| {
                        let c = (i as f64 + 0.5) / 12.0;
                        (-((c - x[0]) / 0.12).powi(2)).exp()
                    })
                    .collect(),
            ]
        },
    )
}

fn min_on_grid(model: &Model, n: usize) -> f64 {
    (0..=n)
        .map(|i| {
            let a = i as f64 / n as f64;
            model
                .query(&[a])
                .unwrap()
                .values()
                .iter()
                .copied()
                .fold(f64::INFINITY, f64::min)
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn nonnegativity_holds_on_a_fine_grid_where_least_squares_violates_it() {
    let ds = bump_dataset();
    let options = FitOptions {
        ranks: vec![3],
        bases: vec![BasisChoice::Legendre { degree: 4 }],
        ridges: vec![1e-8],
        ..light()
    };
    let free = fit_dataset(
        &ds,
        &FitOptions {
            constrain: false,
            ..options.clone()
        },
    )
    .unwrap();
    let free_min = min_on_grid(&free, 2001);
    assert!(
        free_min < -0.01,
        "the case must make least squares go negative (min {free_min})"
    );
    let fitted = fit_dataset(&ds, &options).unwrap();
    let min = min_on_grid(&fitted, 2001);
    // Tolerance: Clarabel's feasibility tolerance (1e-8) on unit-scale data.
    assert!(
        min >= -1e-6,
        "constrained fit goes to {min} on the fine grid"
    );
}

#[test]
fn shares_are_nonnegative_and_sum_to_one_everywhere_in_the_box() {
    // Five shares from a softmax whose peak moves with a and sharpens with b.
    let ds = dataset(
        vec![
            param("a", 0.0, 1.0, Role::None),
            param("b", 2.0, 12.0, Role::None),
        ],
        vec![output("gas", "gas", 5, Constraint::Share)],
        40,
        9,
        |x, nz| {
            let w: Vec<f64> = (0..5)
                .map(|i| {
                    let c = (i as f64 + 0.5) / 5.0;
                    (-x[1] * (c - x[0]).powi(2)).exp() * (1.0 + 0.01 * nz.normal())
                })
                .collect();
            let s: f64 = w.iter().sum();
            vec![w.iter().map(|v| v / s).collect()]
        },
    );
    let options = FitOptions {
        ranks: vec![2],
        bases: vec![BasisChoice::Legendre { degree: 3 }],
        ridges: vec![1e-8],
        ..light()
    };
    let free = fit_dataset(
        &ds,
        &FitOptions {
            constrain: false,
            ..options.clone()
        },
    )
    .unwrap();
    let (fitted, report) = fit_dataset_with_report(&ds, &options).unwrap();
    let g = &report.groups[0];
    eprintln!(
        "shares: {} points, {} rows, {} rounds, violation {:e}, warnings {:?}",
        g.constraint_points, g.constraint_rows, g.exchange_rounds, g.max_violation, report.warnings
    );
    let (mut free_min, mut min, mut worst_sum) = (f64::INFINITY, f64::INFINITY, 0.0f64);
    for i in 0..=60 {
        for j in 0..=60 {
            let q = [i as f64 / 60.0, 2.0 + 10.0 * j as f64 / 60.0];
            let f = free.query(&q).unwrap();
            free_min = free_min.min(f.values().iter().copied().fold(f64::INFINITY, f64::min));
            let a = fitted.query(&q).unwrap();
            min = min.min(a.values().iter().copied().fold(f64::INFINITY, f64::min));
            worst_sum = worst_sum.max((a.values().iter().sum::<f64>() - 1.0).abs());
        }
    }
    assert!(
        free_min < -1e-3,
        "the case must make least squares go negative (min {free_min})"
    );
    assert!(min >= -1e-6, "constrained shares go to {min}");
    assert!(worst_sum < 1e-9, "shares sum off one by {worst_sum}");
}

#[test]
fn pressure_drop_is_non_decreasing_in_blast_rate_on_a_fine_grid() {
    // A smoothed step in the blast rate with noise: a degree-5 least-squares
    // fit wiggles downhill; the constrained one may not.
    let ds = dataset(
        vec![
            param("blast", 1.0, 2.0, Role::BlastRate),
            param("oc", 2.0, 4.0, Role::None),
        ],
        vec![output("dp", "pressure", 0, Constraint::MonotoneInBlastRate)],
        40,
        11,
        |x, nz| {
            let step = 1.0 / (1.0 + (-25.0 * (x[0] - 1.5)).exp());
            vec![vec![1000.0 * (step + 0.2 * x[1]) + 20.0 * nz.normal()]]
        },
    );
    let options = FitOptions {
        ranks: vec![1],
        bases: vec![BasisChoice::Legendre { degree: 5 }],
        ridges: vec![1e-10],
        ..light()
    };
    let worst_drop = |m: &Model| {
        let mut worst = 0.0f64;
        for j in 0..=20 {
            let oc = 2.0 + 2.0 * j as f64 / 20.0;
            let mut prev = m.query(&[1.0, oc]).unwrap().values()[0];
            for i in 1..=1000 {
                let y = m.query(&[1.0 + i as f64 / 1000.0, oc]).unwrap().values()[0];
                worst = worst.max(prev - y);
                prev = y;
            }
        }
        worst
    };
    let free = fit_dataset(
        &ds,
        &FitOptions {
            constrain: false,
            ..options.clone()
        },
    )
    .unwrap();
    assert!(
        worst_drop(&free) > 1.0,
        "the case must make least squares decrease"
    );
    let fitted = fit_dataset(&ds, &options).unwrap();
    // Tolerance: 1e-6 of the output scale (~400 Pa) per grid step.
    let drop = worst_drop(&fitted);
    assert!(
        drop < 4e-4,
        "constrained pressure drop falls by {drop} Pa between grid points"
    );
}

#[test]
fn same_data_give_the_same_bits() {
    let ds = bump_dataset();
    let o = quick_options();
    let a = hoogoven_rom::json::model_to_bytes(&fit_dataset(&ds, &o).unwrap()).unwrap();
    let b = hoogoven_rom::json::model_to_bytes(&fit_dataset(&ds, &o).unwrap()).unwrap();
    assert_eq!(a, b);
}

#[test]
fn contradictory_constraints_are_a_solver_error_naming_the_status() {
    // Four shares that must sum to one but each stay below 0.1: infeasible.
    let mut ds = dataset(
        vec![param("a", 0.0, 1.0, Role::None)],
        vec![output("gas", "gas", 4, Constraint::Share)],
        20,
        2,
        |x, _| vec![vec![0.25 + 0.1 * x[0], 0.25 - 0.1 * x[0], 0.25, 0.25]],
    );
    ds.outputs[0].upper = Some(0.1);
    let err = fit_dataset(&ds, &quick_options()).unwrap_err();
    match &err {
        FitError::Solver { group, error, .. } => {
            assert_eq!(group, "gas");
            assert!(
                error.status.contains("Infeasible"),
                "status {}",
                error.status
            );
        }
        e => panic!("expected a solver error, got {e}"),
    }
    assert!(err.to_string().contains("gas"));
}

#[test]
fn iteration_limit_is_a_solver_error() {
    let ds = bump_dataset();
    let err = fit_dataset(
        &ds,
        &FitOptions {
            max_iter: 1,
            ..quick_options()
        },
    )
    .unwrap_err();
    match err {
        FitError::Solver { error, .. } => assert_eq!(error.status, "MaxIterations"),
        e => panic!("expected MaxIterations, got {e}"),
    }
}

#[test]
fn runs_with_missing_values_are_dropped_with_a_warning() {
    let mut ds = bump_dataset();
    ds.runs[3].values.insert("descent".into(), None);
    ds.runs[7]
        .values
        .get_mut("descent")
        .unwrap()
        .as_mut()
        .unwrap()[2] = None;
    let (model, report) = fit_dataset_with_report(&ds, &quick_options()).unwrap();
    assert_eq!(report.groups[0].n_runs, 28);
    assert_eq!(report.warnings.len(), 2, "{:?}", report.warnings);
    assert!(report.warnings[0].contains("run-0003"));
    assert!(report.warnings[1].contains("run-0007") && report.warnings[1].contains("descent[2]"));
    assert_eq!(model.provenance.n_runs, 30);
}

#[test]
fn the_example_dataset_fits_with_small_held_out_errors() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/example-dataset.json");
    let ds = Dataset::from_path(&path).unwrap();
    let (model, report) = fit_dataset_with_report(&ds, &quick_options()).unwrap();
    assert_eq!(model.groups.len(), 4);
    // The example's noise: descent 1e-4 m/s on ~1e-2, pressure 5 Pa on
    // ~3e3, deadman 1e-3 on ~0.3: every normalised held-out error < 2 %.
    for g in &report.groups {
        for o in &g.heldout {
            assert!(
                o.nrmse < 0.02,
                "{}: normalised held-out RMSE {}",
                o.name,
                o.nrmse
            );
        }
    }
    assert_eq!(model.provenance.base_scene.as_str(), "scenes/example.toml");
    assert!(model.provenance.dataset_hash.starts_with("fnv1a64:"));
}

#[test]
fn invalid_datasets_name_the_field_and_value() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/example-dataset.json");
    let text = std::fs::read_to_string(&path).unwrap();
    let bad = text.replacen("\"max\": 0.002", "\"max\": 0.0005", 1);
    let e = Dataset::from_json(&bad).unwrap_err();
    assert_eq!(e.field, "parameters[0]");
    assert!(e.message.contains("0.0005"), "{e}");
    let bad = text.replacen("\"constraint\": \"share\"", "\"constraint\": \"sharez\"", 1);
    let e = Dataset::from_json(&bad).unwrap_err().to_string();
    assert!(e.contains("sharez") && e.contains("nonnegative"), "{e}");
    let bad = text.replacen("hoogoven-dataset/1", "hoogoven-dataset/9", 1);
    let e = Dataset::from_json(&bad).unwrap_err();
    assert_eq!(e.field, "format");
    let mut ds = Dataset::from_json(&text).unwrap();
    ds.runs[2].params.pop();
    let e = ds.validate("x.json").unwrap_err();
    assert_eq!(e.field, "runs[2].params");
    assert!(e.to_string().starts_with("x.json: runs[2].params"), "{e}");
}

/// A power law y = 5 u^1.7 T^-0.6 (the shape of a pressure drop in blast
/// rate and gas temperature) over a box spanning 3x and 4x: fitted in
/// logarithms (both parameters `scale = log`, the output `transform =
/// log`) a first-degree polynomial is exact, so the surrogate matches the
/// law to 1e-8 relative at points off the training set, its error estimate
/// is as small, and it survives the model file. Fitted linearly, the same
/// basis misses by more than 1 %.
#[test]
fn a_power_law_is_exact_when_fitted_in_logarithms() {
    let law = |x: &[f64]| 5.0 * x[0].powf(1.7) * x[1].powf(-0.6);
    let make = |log: bool| {
        let scale = if log { Scale::Log } else { Scale::Linear };
        let mut u = param("u", 1.0, 3.0, Role::BlastRate);
        let mut t = param("t", 300.0, 1200.0, Role::None);
        u.scale = scale;
        t.scale = scale;
        let mut y = output("dp", "pressure", 0, Constraint::MonotoneInBlastRate);
        y.lower = Some(0.0);
        if log {
            y.transform = Transform::Log;
        }
        dataset(vec![u, t], vec![y], 16, 3, |x, _| vec![vec![law(x)]])
    };
    let options = FitOptions {
        ranks: vec![1],
        bases: vec![BasisChoice::Legendre { degree: 1 }],
        ..light()
    };
    let worst = |m: &Model| {
        let mut w: f64 = 0.0;
        for i in 0..=8 {
            for j in 0..=8 {
                let x = [1.0 + 2.0 * i as f64 / 8.0, 300.0 + 900.0 * j as f64 / 8.0];
                let a = m.query(&x).unwrap();
                w = w.max((a.values()[0] / law(&x) - 1.0).abs());
                assert!(a.errors()[0] >= 0.0);
            }
        }
        w
    };
    let logged = fit_dataset(&make(true), &options).unwrap();
    let e = worst(&logged);
    assert!(e < 1e-8, "log-log fit misses the power law by {e:e}");
    let a = logged.query(&[2.0, 500.0]).unwrap();
    assert!(a.errors()[0] < 1e-8 * a.values()[0], "{:?}", a.errors());
    assert!(logged.params[0].log && logged.groups[0].outputs[0].log);

    let mut buf = vec![0u8; logged.encoded_len().unwrap()];
    let n = logged.write_to(&mut buf).unwrap();
    let back = Model::from_bytes(&buf[..n]).unwrap();
    assert!(back.params.iter().all(|p| p.log) && back.groups[0].outputs[0].log);
    let b = back.query(&[2.0, 500.0]).unwrap();
    assert_eq!(a.values()[0].to_bits(), b.values()[0].to_bits());

    let linear = fit_dataset(&make(false), &options).unwrap();
    let e = worst(&linear);
    assert!(
        e > 0.01,
        "a linear fit of degree 1 should miss the power law: {e}"
    );
}

/// Logarithms need positive numbers: a log-scaled parameter with min <= 0
/// and a log-transformed output with a value <= 0 are refused, naming the
/// field, the run and the value; shares cannot be log-transformed.
#[test]
fn logarithms_of_non_positive_numbers_are_refused() {
    let mut u = param("u", 0.0, 3.0, Role::None);
    u.scale = Scale::Log;
    let y = output("dp", "pressure", 0, Constraint::None);
    let ds = dataset(vec![u], vec![y.clone()], 8, 1, |x, _| vec![vec![x[0]]]);
    let e = ds.validate("d.json").unwrap_err();
    assert_eq!(e.field, "parameters[0].min");
    assert!(e.message.contains("log"), "{e}");

    let mut y = y;
    y.transform = Transform::Log;
    let u = param("u", -1.0, 1.0, Role::None);
    let ds = dataset(vec![u], vec![y], 8, 1, |x, _| vec![vec![x[0]]]);
    let e = ds.validate("d.json").unwrap_err();
    assert_eq!(e.field, "outputs[0].transform");
    assert!(
        e.message.contains("run-") && e.message.contains("> 0"),
        "{e}"
    );

    let mut s = output("shares", "g", 4, Constraint::Share);
    s.transform = Transform::Log;
    let ds = dataset(
        vec![param("u", 0.0, 1.0, Role::None)],
        vec![s],
        8,
        1,
        |_, _| vec![vec![0.25; 4]],
    );
    let e = ds.validate("d.json").unwrap_err();
    assert_eq!(e.field, "outputs[0].transform");
}

/// Ordinary least squares of y on (1, x0, x1): the coefficients.
fn plane_fit(xs: &[Vec<f64>], ys: &[f64]) -> [f64; 3] {
    let mut g = [[0.0; 3]; 3];
    let mut r = [0.0; 3];
    for (x, &y) in xs.iter().zip(ys) {
        let b = [1.0, x[0], x[1]];
        for i in 0..3 {
            r[i] += b[i] * y;
            for j in 0..3 {
                g[i][j] += b[i] * b[j];
            }
        }
    }
    // Gaussian elimination (the design is well-conditioned).
    for c in 0..3 {
        for k in c + 1..3 {
            let f = g[k][c] / g[c][c];
            for j in c..3 {
                g[k][j] -= f * g[c][j];
            }
            r[k] -= f * r[c];
        }
    }
    let mut x = [0.0; 3];
    for c in (0..3).rev() {
        let s: f64 = (c + 1..3).map(|j| g[c][j] * x[j]).sum();
        x[c] = (r[c] - s) / g[c][c];
    }
    x
}

/// With a handful of noisy runs (9, as a small sweep gives), the fit
/// chooses the simplest configuration the cross-validation cannot tell
/// from the best (the one-standard-error rule): an output that does not
/// depend on the parameters should get the constant, a linear one the
/// plane, not a richer basis that absorbs the noise. Over 12 draws of the
/// noise, the fits' RMS distance from the truth on an 11 x 11 grid of the
/// box, beside the oracle's (least squares of the true form on the same
/// runs: the mean, and a plane) and the least-CV-error rule's: the rule
/// must bring the fits at least a quarter closer to the truth than the
/// least-error rule, and within twice the oracle's distance.
#[test]
fn noisy_small_sweeps_get_the_simplest_fit_within_the_noise() {
    let sigma = 0.02;
    let truth = |x: &[f64]| (1.0, 1.0 + 0.5 * x[0] - 0.3 * x[1]);
    let grid: Vec<[f64; 2]> = (0..=10)
        .flat_map(|i| (0..=10).map(move |j| [i as f64 / 10.0, j as f64 / 10.0]))
        .collect();
    let n = 2.0 * grid.len() as f64;
    let draws = 12;
    let (mut one_se, mut least, mut oracle) = (0.0, 0.0, 0.0);
    let mut picks = vec![];
    for seed in 1..=draws {
        let ds = dataset(
            vec![
                param("a", 0.0, 1.0, Role::None),
                param("b", 0.0, 1.0, Role::None),
            ],
            vec![
                output("flat", "flat", 0, Constraint::None),
                output("plane", "plane", 0, Constraint::None),
            ],
            9,
            seed,
            |x, n| {
                let (f, p) = truth(x);
                vec![vec![f + sigma * n.normal()], vec![p + sigma * n.normal()]]
            },
        );
        // RMS distance of a fit from the truth on the grid, over both outputs.
        let off = |selection: Selection, picks: &mut Vec<String>| -> f64 {
            let options = FitOptions {
                selection,
                ..light()
            };
            let (model, report) = fit_dataset_with_report(&ds, &options).unwrap();
            for g in &report.groups {
                picks.push(format!(
                    "seed {seed} {selection:?} {}: {} rank {}",
                    g.name, g.chosen.basis, g.chosen.rank
                ));
            }
            let (_, _, fi, _) = model.output_location("flat").unwrap();
            let (_, _, pi, _) = model.output_location("plane").unwrap();
            let ss: f64 = grid
                .iter()
                .map(|x| {
                    let a = model.query(x).unwrap();
                    let (f, p) = truth(x);
                    (a.values()[fi] - f).powi(2) + (a.values()[pi] - p).powi(2)
                })
                .sum();
            (ss / n).sqrt()
        };
        one_se += off(Selection::OneStandardError, &mut picks) / draws as f64;
        least += off(Selection::LeastError, &mut picks) / draws as f64;
        let xs: Vec<Vec<f64>> = ds.runs.iter().map(|r| r.params.clone()).collect();
        let value = |name: &str| -> Vec<f64> {
            ds.runs
                .iter()
                .map(|r| r.values[name].as_ref().unwrap()[0].unwrap())
                .collect()
        };
        let flat = value("flat");
        let mean = flat.iter().sum::<f64>() / flat.len() as f64;
        let c = plane_fit(&xs, &value("plane"));
        let ss: f64 = grid
            .iter()
            .map(|x| {
                let (f, p) = truth(x);
                (mean - f).powi(2) + (c[0] + c[1] * x[0] + c[2] * x[1] - p).powi(2)
            })
            .sum();
        oracle += (ss / n).sqrt() / draws as f64;
    }
    eprintln!(
        "mean RMS off the truth, in noise widths: one-SE rule {:.3}, least CV error {:.3}, oracle {:.3}\n{picks:#?}",
        one_se / sigma,
        least / sigma,
        oracle / sigma
    );
    assert!(
        one_se <= 0.75 * least,
        "one-SE rule {:.3} sigma, least-error rule {:.3} sigma",
        one_se / sigma,
        least / sigma
    );
    assert!(
        one_se <= 2.0 * oracle,
        "one-SE rule {:.3} sigma, oracle {:.3} sigma",
        one_se / sigma,
        oracle / sigma
    );
}

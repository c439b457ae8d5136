//! Fitting a surrogate from a dataset (std, feature `fit`).
//!
//! Per output group: centre each value on its mean and scale each output by
//! its standard deviation; a POD basis from the SVD of the scaled snapshots;
//! the POD coefficients as functions of the scaled parameters (Legendre
//! polynomials of total degree p, or Gaussian RBFs with a linear tail);
//! POD rank, basis and ridge chosen by k-fold cross-validation of the ridge
//! least-squares fit; then the chosen configuration solved as ONE constrained
//! least-squares problem (`crate::qp`, Clarabel) whose constraints hold on the
//! reconstructed outputs at a dense set of points in the parameter box,
//! refined by exchange: points of a finer check set where the fit violates a
//! constraint are added and the problem solved again. The held-out error
//! stored per value is that of the constrained procedure, by k-fold.
//!
//! Owns: the pipeline, model selection and the fit report. Must not: call
//! Clarabel directly (only through `crate::qp`), or hide a run it dropped, a
//! solver status other than Solved, or a constraint it could not meet.

use std::fmt;
use std::string::{String, ToString};
use std::time::Instant;
use std::vec::Vec;
use std::{format, vec};

use nalgebra::DMatrix;
use rayon::prelude::*;

use crate::dataset::{Constraint, Dataset, DatasetError, GroupData, Kind, Role, Scale, Transform};
use crate::model::{
    Group, MAX_GROUPS, MAX_OUTPUTS, MAX_PARAMS, MAX_RANK, MAX_TERMS, MAX_VALUES, Model,
    ModelProvenance, Name, OutputConstraint, OutputInfo, ParamInfo, scaled_coordinate,
};
use crate::qp::{self, QpProblem, QpSettings};
use crate::terms::{MAX_DEGREE, Terms};

/// A family of basis terms offered to the cross-validation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BasisChoice {
    /// Legendre polynomials of total degree `degree`.
    Legendre {
        /// Total degree.
        degree: usize,
    },
    /// Gaussian RBFs centred on (up to 63 - d of) the training points, width =
    /// `width_factor` x the typical spacing of the centres.
    Gaussian {
        /// Width relative to the centre spacing.
        width_factor: f64,
    },
}

impl fmt::Display for BasisChoice {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BasisChoice::Legendre { degree } => write!(f, "poly{degree}"),
            BasisChoice::Gaussian { width_factor } => write!(f, "rbf{width_factor}"),
        }
    }
}

/// Options of a fit.
#[derive(Clone, Debug)]
pub struct FitOptions {
    /// POD ranks offered (each capped at the data's and [`MAX_RANK`]).
    pub ranks: Vec<usize>,
    /// Bases offered.
    pub bases: Vec<BasisChoice>,
    /// Ridge weights offered, relative to the mean diagonal of the normal
    /// matrix (> 0).
    pub ridges: Vec<f64>,
    /// Folds of the cross-validation (>= 2; capped at the number of runs).
    pub folds: usize,
    /// Seed of the fold assignment.
    pub seed: u64,
    /// Impose the dataset's constraints (false: ridge least squares only, to
    /// compare).
    pub constrain: bool,
    /// Target number of points of the dense constraint set in the box.
    pub dense_points: usize,
    /// Number of quasi-random check points (besides the finer grid) used to
    /// find violations between the constraint points.
    pub check_points: usize,
    /// Most exchange rounds (re-solves with added violating points).
    pub max_exchange_rounds: usize,
    /// Clarabel iteration limit.
    pub max_iter: u32,
    /// How the configuration is chosen from the cross-validation.
    pub selection: Selection,
}

/// How the fit chooses basis, rank and ridge from the cross-validation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Selection {
    /// Of the configurations within one standard error (over the folds) of
    /// the least CV error, the one with the fewest coefficients (Breiman et
    /// al. 1984; Hastie, Tibshirani & Friedman, The Elements of Statistical
    /// Learning, 2nd ed., 7.10).
    OneStandardError,
    /// The least CV error; a richer configuration must beat a simpler one
    /// by 1 % (the rule before 2026-12-15, kept to compare).
    LeastError,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            ranks: (1..=MAX_RANK).collect(),
            bases: vec![
                BasisChoice::Legendre { degree: 0 },
                BasisChoice::Legendre { degree: 1 },
                BasisChoice::Legendre { degree: 2 },
                BasisChoice::Legendre { degree: 3 },
                BasisChoice::Legendre { degree: 4 },
                BasisChoice::Gaussian { width_factor: 1.0 },
                BasisChoice::Gaussian { width_factor: 2.0 },
            ],
            ridges: vec![1e-10, 1e-7, 1e-4, 1e-2],
            folds: 5,
            seed: 1,
            constrain: true,
            dense_points: 400,
            check_points: 2000,
            max_exchange_rounds: 8,
            max_iter: 200,
            selection: Selection::OneStandardError,
        }
    }
}

/// A fit that could not be made.
#[derive(Clone, Debug, PartialEq)]
pub enum FitError {
    /// The dataset is invalid.
    Dataset(DatasetError),
    /// The dataset exceeds an evaluator capacity.
    Capacity {
        /// What (e.g. "values in group \"descent\"").
        what: String,
        /// The count.
        value: usize,
        /// The capacity.
        max: usize,
    },
    /// Too few usable runs in a group.
    TooFewRuns {
        /// Group.
        group: String,
        /// Usable runs.
        runs: usize,
        /// Needed.
        needed: usize,
    },
    /// No basis/rank/ridge candidate could be evaluated.
    NoCandidate {
        /// Group.
        group: String,
        /// Why.
        reason: String,
    },
    /// Bad options.
    Options(String),
    /// Clarabel did not solve the constrained problem.
    Solver {
        /// Group.
        group: String,
        /// Which solve (final fit, or a cross-validation fold).
        stage: String,
        /// Clarabel's status and iterations.
        error: qp::QpError,
    },
}

impl fmt::Display for FitError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FitError::Dataset(e) => write!(f, "{e}"),
            FitError::Capacity { what, value, max } => {
                write!(f, "{value} {what}: the evaluator holds at most {max}")
            }
            FitError::TooFewRuns {
                group,
                runs,
                needed,
            } => {
                write!(
                    f,
                    "group {group:?}: {runs} usable runs; a fit needs at least {needed}"
                )
            }
            FitError::NoCandidate { group, reason } => write!(f, "group {group:?}: {reason}"),
            FitError::Options(m) => write!(f, "fit options: {m}"),
            FitError::Solver {
                group,
                stage,
                error,
            } => write!(
                f,
                "group {group:?}, {stage}: {error} (the constraints may contradict each other or the data; \
                 check lower/upper/constraint of the group's outputs)"
            ),
        }
    }
}

impl std::error::Error for FitError {}

/// One row of the cross-validation table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CvRow {
    /// Basis.
    pub basis: BasisChoice,
    /// POD rank.
    pub rank: usize,
    /// Relative ridge.
    pub ridge: f64,
    /// Cross-validated RMSE over all values, in units of each output's
    /// standard deviation (ridge least squares, unconstrained).
    pub cv_rmse: f64,
}

/// Held-out error of one output.
#[derive(Clone, Debug, PartialEq)]
pub struct OutputError {
    /// Output name.
    pub name: String,
    /// Units.
    pub units: String,
    /// RMSE over the output's values and the held-out runs [units].
    pub rmse: f64,
    /// `rmse` / RMS of the output's values (a relative error).
    pub nrmse: f64,
}

/// What the fit of one group did.
#[derive(Clone, Debug, PartialEq)]
pub struct GroupReport {
    /// Group name.
    pub name: String,
    /// Runs used.
    pub n_runs: usize,
    /// Values per run.
    pub n_values: usize,
    /// Best ridge per (basis, rank), in the order tried.
    pub cv_table: Vec<CvRow>,
    /// The configuration chosen.
    pub chosen: CvRow,
    /// Held-out error per output of the constrained fit.
    pub heldout: Vec<OutputError>,
    /// Points of the final constraint set (0 when the group has no
    /// constraint).
    pub constraint_points: usize,
    /// Constraint rows of the final problem.
    pub constraint_rows: usize,
    /// Exchange rounds of the final fit.
    pub exchange_rounds: usize,
    /// Largest constraint violation on the check set after the final fit,
    /// in units of the output's scale (0 = none).
    pub max_violation: f64,
    /// Clarabel iterations of the final solve.
    pub solver_iterations: u32,
}

/// What a fit did.
#[derive(Clone, Debug, PartialEq)]
pub struct FitReport {
    /// One entry per group.
    pub groups: Vec<GroupReport>,
    /// Dropped runs and other warnings.
    pub warnings: Vec<String>,
    /// Wall time of the fit [s].
    pub fit_time_s: f64,
}

/// Fits a model to a dataset.
pub fn fit_dataset(dataset: &Dataset, options: &FitOptions) -> Result<Model, FitError> {
    fit_dataset_with_report(dataset, options).map(|(m, _)| m)
}

/// Fits a model to a dataset and says how.
pub fn fit_dataset_with_report(
    dataset: &Dataset,
    options: &FitOptions,
) -> Result<(Model, FitReport), FitError> {
    let start = Instant::now();
    dataset.validate("dataset").map_err(FitError::Dataset)?;
    check_options(options)?;
    let d = dataset.parameters.len();
    if d > MAX_PARAMS {
        return Err(FitError::Capacity {
            what: "parameters".into(),
            value: d,
            max: MAX_PARAMS,
        });
    }
    let names = dataset.group_names();
    if names.len() > MAX_GROUPS {
        return Err(FitError::Capacity {
            what: "output groups".into(),
            value: names.len(),
            max: MAX_GROUPS,
        });
    }
    let mut params = heapless::Vec::new();
    for (i, p) in dataset.parameters.iter().enumerate() {
        let _ = params.push(ParamInfo {
            name: name32(&p.name, &format!("parameters[{i}].name"))?,
            units: name32(&p.units, &format!("parameters[{i}].units"))?,
            min: p.min,
            max: p.max,
            blast_rate: p.role == Role::BlastRate,
            log: p.scale == Scale::Log,
        });
    }
    let results: Vec<Result<(Group, GroupReport, Vec<String>), FitError>> = names
        .par_iter()
        .map(|g| fit_group(dataset, &dataset.group_data(g), options))
        .collect();
    let mut groups = heapless::Vec::new();
    let mut reports = vec![];
    let mut warnings = vec![];
    for r in results {
        let (g, rep, w) = r?;
        let _ = groups.push(g);
        reports.push(rep);
        warnings.extend(w);
    }
    let p = &dataset.provenance;
    let provenance = ModelProvenance {
        dataset_hash: text128(&dataset.content_hash()),
        base_scene: text128(&p.base_scene),
        base_scene_hash: text128(&p.base_scene_hash),
        plan: text128(&p.plan),
        plan_hash: text128(&p.plan_hash),
        hoogoven_version: {
            let mut n = Name::new();
            let _ = n.push_str(truncate(&p.hoogoven_version, 32));
            n
        },
        n_runs: dataset.runs.len() as u32,
    };
    let model = Model {
        params,
        groups,
        provenance,
    };
    let report = FitReport {
        groups: reports,
        warnings,
        fit_time_s: start.elapsed().as_secs_f64(),
    };
    Ok((model, report))
}

fn check_options(o: &FitOptions) -> Result<(), FitError> {
    if o.ranks.is_empty() || o.ranks.iter().any(|&r| r == 0 || r > MAX_RANK) {
        return Err(FitError::Options(format!(
            "ranks {:?}: each must be 1..={MAX_RANK}",
            o.ranks
        )));
    }
    if o.bases.is_empty() {
        return Err(FitError::Options("no basis offered".into()));
    }
    for b in &o.bases {
        match *b {
            BasisChoice::Legendre { degree } if degree > MAX_DEGREE => {
                return Err(FitError::Options(format!(
                    "degree {degree}: at most {MAX_DEGREE}"
                )));
            }
            BasisChoice::Gaussian { width_factor }
                if !(width_factor > 0.0 && width_factor.is_finite()) =>
            {
                return Err(FitError::Options(format!(
                    "RBF width factor {width_factor}: must be > 0"
                )));
            }
            _ => {}
        }
    }
    if o.ridges.is_empty() || o.ridges.iter().any(|&r| !(r > 0.0 && r.is_finite())) {
        return Err(FitError::Options(format!(
            "ridges {:?}: each must be finite and > 0",
            o.ridges
        )));
    }
    if o.folds < 2 {
        return Err(FitError::Options(format!(
            "folds = {}: at least 2",
            o.folds
        )));
    }
    if o.dense_points < 2 {
        return Err(FitError::Options(format!(
            "dense_points = {}: at least 2",
            o.dense_points
        )));
    }
    Ok(())
}

fn truncate(s: &str, n: usize) -> &str {
    let mut end = s.len().min(n);
    while !s.is_char_boundary(end) {
        end -= 1;
    }
    &s[..end]
}

fn text128(s: &str) -> crate::model::Text {
    let mut t = crate::model::Text::new();
    let _ = t.push_str(truncate(s, 128));
    t
}

fn name32(s: &str, field: &str) -> Result<Name, FitError> {
    let mut n = Name::new();
    n.push_str(s).map_err(|_| FitError::Capacity {
        what: format!("bytes in {field} ({s:?})"),
        value: s.len(),
        max: 32,
    })?;
    Ok(n)
}

/// Per value: what the constraints ask.
#[derive(Clone, Debug)]
struct Layout {
    lower: Vec<Option<f64>>,
    upper: Vec<Option<f64>>,
    monotone: Vec<bool>,
    /// Value ranges of share outputs.
    shares: Vec<(usize, usize)>,
    blast: Option<usize>,
}

impl Layout {
    fn any(&self) -> bool {
        !self.shares.is_empty()
            || self.monotone.iter().any(|&m| m)
            || self.lower.iter().any(Option::is_some)
            || self.upper.iter().any(Option::is_some)
    }
}

/// Centring, scaling and POD of a set of snapshot rows.
struct Pod {
    mean: Vec<f64>,
    scale: Vec<f64>,
    /// Modes (up to MAX_RANK), each of length m.
    modes: Vec<Vec<f64>>,
    /// POD coefficients of the rows: a[i][k].
    coeffs: Vec<Vec<f64>>,
}

fn pod(rows: &[&Vec<f64>], spans: &[(usize, usize)], m: usize, max_rank: usize) -> Pod {
    let n = rows.len();
    let mut mean = vec![0.0; m];
    for r in rows {
        for v in 0..m {
            mean[v] += r[v];
        }
    }
    for x in &mut mean {
        *x /= n as f64;
    }
    let mut scale = vec![1.0; m];
    for &(a, b) in spans {
        let mut ss = 0.0;
        let mut big: f64 = 0.0;
        for r in rows {
            for v in a..b {
                ss += (r[v] - mean[v]).powi(2);
                big = big.max(mean[v].abs());
            }
        }
        let sd = (ss / (n * (b - a)) as f64).sqrt();
        let s = if sd > 1e-12 * big.max(1e-300) && sd > 0.0 {
            sd
        } else {
            big.max(1.0)
        };
        for x in &mut scale[a..b] {
            *x = s;
        }
    }
    let z = DMatrix::from_fn(n, m, |i, v| (rows[i][v] - mean[v]) / scale[v]);
    let svd = z.clone().svd(false, true);
    let vt = svd.v_t.expect("v_t was asked for");
    let mut order: Vec<usize> = (0..svd.singular_values.len()).collect();
    order.sort_by(|&a, &b| {
        svd.singular_values[b]
            .total_cmp(&svd.singular_values[a])
            .then(a.cmp(&b))
    });
    let smax = svd.singular_values.iter().fold(0.0f64, |a, &b| a.max(b));
    let mut modes = vec![];
    for &k in order.iter().take(max_rank) {
        if svd.singular_values[k] <= 1e-13 * smax.max(1e-300) && !modes.is_empty() {
            break;
        }
        let mut phi: Vec<f64> = (0..m).map(|v| vt[(k, v)]).collect();
        // NOTE: sign convention (largest component positive) so that the
        // same data give the same modes whatever the SVD's internal signs.
        let imax = (0..m).fold(0, |best, v| {
            if phi[v].abs() > phi[best].abs() {
                v
            } else {
                best
            }
        });
        if phi[imax] < 0.0 {
            for x in &mut phi {
                *x = -*x;
            }
        }
        modes.push(phi);
    }
    let coeffs = (0..n)
        .map(|i| {
            modes
                .iter()
                .map(|phi| (0..m).map(|v| z[(i, v)] * phi[v]).sum())
                .collect()
        })
        .collect();
    Pod {
        mean,
        scale,
        modes,
        coeffs,
    }
}

fn make_terms(choice: BasisChoice, d: usize, train_s: &[[f64; MAX_PARAMS]]) -> Option<Terms> {
    match choice {
        BasisChoice::Legendre { degree } => Terms::legendre(d, degree),
        BasisChoice::Gaussian { width_factor } => {
            let cap = MAX_TERMS - 1 - d;
            let n = train_s.len();
            let nc = n.min(cap);
            if nc == 0 {
                return None;
            }
            let centers: Vec<[f64; MAX_PARAMS]> = (0..nc).map(|c| train_s[c * n / nc]).collect();
            let h = 2.0 / (nc as f64).powf(1.0 / d as f64);
            Terms::gaussian(d, &centers, width_factor * h)
        }
    }
}

fn eval_terms(t: &Terms, s: &[f64; MAX_PARAMS]) -> Vec<f64> {
    let mut b = [0.0; MAX_TERMS];
    t.eval(&s[..t.n_params], &mut b);
    b[..t.n_terms].to_vec()
}

/// Ridge least squares for all modes at once: coef[k][j].
fn ridge_solve(
    bmat: &[Vec<f64>],
    a: &[Vec<f64>],
    rank: usize,
    ridge: f64,
) -> Option<Vec<Vec<f64>>> {
    let (g, rhs) = normal_equations(bmat, a, rank, ridge);
    let t = g.nrows();
    let chol = g.cholesky()?;
    let x = chol.solve(&rhs);
    Some(
        (0..rank)
            .map(|k| (0..t).map(|j| x[(j, k)]).collect())
            .collect(),
    )
}

/// `(B'B + lambda I, B'A)` with `lambda = ridge * trace(B'B)/T`.
fn normal_equations(
    bmat: &[Vec<f64>],
    a: &[Vec<f64>],
    rank: usize,
    ridge: f64,
) -> (DMatrix<f64>, DMatrix<f64>) {
    let t = bmat[0].len();
    let mut g = DMatrix::zeros(t, t);
    let mut rhs = DMatrix::zeros(t, rank);
    for (i, b) in bmat.iter().enumerate() {
        for p in 0..t {
            for q in 0..t {
                g[(p, q)] += b[p] * b[q];
            }
            for k in 0..rank {
                rhs[(p, k)] += b[p] * a[i][k];
            }
        }
    }
    let tr: f64 = (0..t).map(|p| g[(p, p)]).sum::<f64>() / t as f64;
    let lambda = ridge * tr.max(1e-300);
    for p in 0..t {
        g[(p, p)] += lambda;
    }
    (g, rhs)
}

/// A fitted configuration on one training set.
struct Fitted {
    pod: Pod,
    terms: Terms,
    rank: usize,
    coef: Vec<Vec<f64>>,
    points: usize,
    rows: usize,
    rounds: usize,
    violation: f64,
    iterations: u32,
}

impl Fitted {
    fn predict(&self, s: &[f64; MAX_PARAMS], out: &mut [f64]) {
        let b = eval_terms(&self.terms, s);
        let a: Vec<f64> = (0..self.rank)
            .map(|k| {
                (0..self.terms.n_terms)
                    .map(|j| self.coef[k][j] * b[j])
                    .sum()
            })
            .collect();
        for v in 0..out.len() {
            let z: f64 = (0..self.rank).map(|k| self.pod.modes[k][v] * a[k]).sum();
            out[v] = self.pod.mean[v] + self.pod.scale[v] * z;
        }
    }
}

fn scaled(dataset: &Dataset, params: &[f64]) -> [f64; MAX_PARAMS] {
    let mut s = [0.0; MAX_PARAMS];
    for (i, p) in dataset.parameters.iter().enumerate() {
        s[i] = scaled_coordinate(p.min, p.max, p.scale == Scale::Log, params[i]);
    }
    s
}

fn fit_group(
    dataset: &Dataset,
    data: &GroupData,
    options: &FitOptions,
) -> Result<(Group, GroupReport, Vec<String>), FitError> {
    let gname = data.name.clone();
    let m = data.n_values;
    let d = dataset.parameters.len();
    let mut warnings = data.warnings.clone();
    if m > MAX_VALUES {
        return Err(FitError::Capacity {
            what: format!("values in group {gname:?}"),
            value: m,
            max: MAX_VALUES,
        });
    }
    if data.outputs.len() > MAX_OUTPUTS {
        return Err(FitError::Capacity {
            what: format!("outputs in group {gname:?}"),
            value: data.outputs.len(),
            max: MAX_OUTPUTS,
        });
    }
    let n = data.runs.len();
    let needed = options.folds.max(4);
    if n < needed {
        return Err(FitError::TooFewRuns {
            group: gname,
            runs: n,
            needed,
        });
    }
    // Constraint layout and share normalisation.
    let mut layout = Layout {
        lower: vec![None; m],
        upper: vec![None; m],
        monotone: vec![false; m],
        shares: vec![],
        blast: dataset
            .parameters
            .iter()
            .position(|p| p.role == Role::BlastRate),
    };
    let mut spans = vec![];
    let mut values = data.values.clone();
    let mut is_log = vec![false; m];
    for (oi, &o) in data.outputs.iter().enumerate() {
        let out = &dataset.outputs[o];
        let (a, b) = (data.offsets[oi], data.offsets[oi] + out.len());
        spans.push((a, b));
        let mut lo = out.lower;
        let mut hi = out.upper;
        match out.constraint {
            Constraint::None => {}
            Constraint::Nonnegative => lo = Some(lo.map_or(0.0, |l| l.max(0.0))),
            Constraint::Share => {
                lo = Some(lo.map_or(0.0, |l| l.max(0.0)));
                hi = Some(hi.map_or(1.0, |h| h.min(1.0)));
                layout.shares.push((a, b));
                for (ri, row) in values.iter_mut().enumerate() {
                    let sum: f64 = row[a..b].iter().sum();
                    if (sum - 1.0).abs() > 1e-3 {
                        warnings.push(format!(
                            "run {:?}: shares of {} sum to {sum}; normalised to one",
                            dataset.runs[data.runs[ri]].id, out.name
                        ));
                    }
                    if sum > 0.0 {
                        for x in &mut row[a..b] {
                            *x /= sum;
                        }
                    }
                }
            }
            Constraint::MonotoneInBlastRate => {
                for v in a..b {
                    layout.monotone[v] = true;
                }
            }
        }
        if out.transform == Transform::Log {
            // The fit holds ln y: a positive y needs no bound, a positive
            // bound maps to its logarithm, monotonicity is kept.
            is_log[a..b].fill(true);
            lo = lo.filter(|&l| l > 0.0).map(f64::ln);
            hi = hi.map(f64::ln);
        }
        for v in a..b {
            layout.lower[v] = lo;
            layout.upper[v] = hi;
        }
    }
    // `truth`: the values in output units (shares normalised), for the
    // held-out report; `values`: what the fit approximates (ln y where
    // `is_log`).
    let truth = values.clone();
    for row in values.iter_mut() {
        for (x, _) in row.iter_mut().zip(&is_log).filter(|(_, l)| **l) {
            *x = x.ln();
        }
    }
    if !options.constrain {
        layout.lower.iter_mut().for_each(|x| *x = None);
        layout.upper.iter_mut().for_each(|x| *x = None);
        layout.monotone.iter_mut().for_each(|x| *x = false);
        layout.shares.clear();
    }
    let s_all: Vec<[f64; MAX_PARAMS]> = data.params.iter().map(|p| scaled(dataset, p)).collect();
    let all: Vec<usize> = (0..n).collect();
    let global = pod(&values.iter().collect::<Vec<_>>(), &spans, m, MAX_RANK);

    // Fold assignment: a seeded shuffle, then round robin.
    let k = options.folds.min(n);
    let mut perm: Vec<usize> = (0..n).collect();
    let mut state = options.seed ^ 0x9E37_79B9_7F4A_7C15;
    for i in (1..n).rev() {
        state = splitmix(state);
        let j = (state % (i as u64 + 1)) as usize;
        perm.swap(i, j);
    }
    let mut fold_of = vec![0; n];
    for (pos, &i) in perm.iter().enumerate() {
        fold_of[i] = pos % k;
    }
    let folds: Vec<(Vec<usize>, Vec<usize>)> = (0..k)
        .map(|f| {
            let train = (0..n).filter(|&i| fold_of[i] != f).collect();
            let test = (0..n).filter(|&i| fold_of[i] == f).collect();
            (train, test)
        })
        .collect();

    // Cross-validation of the ridge fit: SSE[basis][ridge][rank] in units of
    // the global scale.
    let nb = options.bases.len();
    let nr = options.ridges.len();
    let rmax = options.ranks.iter().copied().max().unwrap_or(1);
    let fold_sse: Vec<Vec<Vec<Vec<f64>>>> = folds
        .par_iter()
        .map(|(train, test)| {
            let rows: Vec<&Vec<f64>> = train.iter().map(|&i| &values[i]).collect();
            let p = pod(&rows, &spans, m, rmax.min(train.len() - 1).max(1));
            let train_s: Vec<[f64; MAX_PARAMS]> = train.iter().map(|&i| s_all[i]).collect();
            let mut out = vec![vec![vec![f64::NAN; rmax + 1]; nr]; nb];
            for (bi, &choice) in options.bases.iter().enumerate() {
                let Some(terms) = make_terms(choice, d, &train_s) else {
                    continue;
                };
                let bmat: Vec<Vec<f64>> = train_s.iter().map(|s| eval_terms(&terms, s)).collect();
                let rank_here = p.modes.len();
                for (li, &ridge) in options.ridges.iter().enumerate() {
                    let Some(coef) = ridge_solve(&bmat, &p.coeffs, rank_here, ridge) else {
                        continue;
                    };
                    for r in 1..=rmax {
                        if r > rank_here {
                            continue;
                        }
                        let mut sse = 0.0;
                        for &i in test {
                            let b = eval_terms(&terms, &s_all[i]);
                            let a: Vec<f64> = (0..r)
                                .map(|kk| (0..terms.n_terms).map(|j| coef[kk][j] * b[j]).sum())
                                .collect();
                            for v in 0..m {
                                let z: f64 = (0..r).map(|kk| p.modes[kk][v] * a[kk]).sum();
                                let y = p.mean[v] + p.scale[v] * z;
                                sse += ((y - values[i][v]) / global.scale[v]).powi(2);
                            }
                        }
                        out[bi][li][r] = sse;
                    }
                }
            }
            out
        })
        .collect();
    // Per (basis, rank): the ridge of least CV error, with that error's
    // standard error over the folds and the configuration's number of
    // coefficients.
    let mut cv_table = vec![];
    let mut candidates: Vec<(CvRow, f64, usize)> = vec![];
    for (bi, &choice) in options.bases.iter().enumerate() {
        let Some(n_terms) = make_terms(choice, d, &s_all).map(|t| t.n_terms) else {
            continue;
        };
        for &r in &options.ranks {
            let mut row_best: Option<(CvRow, usize)> = None;
            for (li, &ridge) in options.ridges.iter().enumerate() {
                let sse: f64 = fold_sse.iter().map(|f| f[bi][li][r]).sum();
                if !sse.is_finite() {
                    continue;
                }
                let row = CvRow {
                    basis: choice,
                    rank: r,
                    ridge,
                    cv_rmse: (sse / (n * m) as f64).sqrt(),
                };
                if row_best.is_none_or(|(b, _)| row.cv_rmse < b.cv_rmse) {
                    row_best = Some((row, li));
                }
            }
            if let Some((row, li)) = row_best {
                // Standard error of the mean squared error over the folds.
                let per_fold: Vec<f64> = fold_sse
                    .iter()
                    .zip(&folds)
                    .map(|(f, (_, test))| f[bi][li][r] / (test.len() * m) as f64)
                    .collect();
                let kf = per_fold.len() as f64;
                let mean = per_fold.iter().sum::<f64>() / kf;
                let var = per_fold.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (kf - 1.0);
                cv_table.push(row);
                candidates.push((row, (var / kf).sqrt(), r * n_terms));
            }
        }
    }
    // The one-standard-error rule (Breiman et al. 1984; Hastie, Tibshirani
    // & Friedman, The Elements of Statistical Learning, 2nd ed., 7.10): of
    // the configurations whose CV error is within one standard error of the
    // least, the one with the fewest coefficients. With a handful of noisy
    // runs, CV cannot tell a richer fit from the noise it absorbs.
    let least = candidates
        .iter()
        .min_by(|a, b| a.0.cv_rmse.total_cmp(&b.0.cv_rmse))
        .map(|&(row, se, _)| (row.cv_rmse * row.cv_rmse, se));
    let best: Option<CvRow> = match options.selection {
        Selection::OneStandardError => least.and_then(|(mse, se)| {
            candidates
                .iter()
                .filter(|(row, _, _)| row.cv_rmse * row.cv_rmse <= mse + se)
                .min_by(|a, b| a.2.cmp(&b.2).then(a.0.cv_rmse.total_cmp(&b.0.cv_rmse)))
                .map(|&(row, _, _)| row)
        }),
        Selection::LeastError => candidates
            .iter()
            .fold(None, |best, &(row, _, _)| match best {
                Some(b) if row.cv_rmse >= 0.99 * b.cv_rmse => Some(b),
                _ => Some(row),
            }),
    };
    let Some(chosen) = best else {
        return Err(FitError::NoCandidate {
            group: gname,
            reason: "no basis/rank/ridge could be fitted in cross-validation (too few runs for the bases offered?)"
                .into(),
        });
    };

    // Held-out error of the constrained procedure.
    let fold_fits: Vec<Result<Vec<(usize, Vec<f64>)>, FitError>> = folds
        .par_iter()
        .enumerate()
        .map(|(fi, (train, test))| {
            let f = fit_config(&values, &s_all, train, &spans, &layout, chosen, d, options)
                .map_err(|e| {
                    with_stage(e, &gname, &format!("cross-validation fold {}/{k}", fi + 1))
                })?;
            Ok(test
                .iter()
                .map(|&i| {
                    let mut y = vec![0.0; m];
                    f.predict(&s_all[i], &mut y);
                    (i, y)
                })
                .collect())
        })
        .collect();
    // Per value: the squared error in the fitted quantity (ln y for a log
    // output: the model's error estimate) and in output units (the report).
    let mut sse = vec![0.0; m];
    let mut sse_out = vec![0.0; m];
    for r in fold_fits {
        for (i, y) in r? {
            for v in 0..m {
                sse[v] += (y[v] - values[i][v]).powi(2);
                let pred = if is_log[v] { y[v].exp() } else { y[v] };
                sse_out[v] += (pred - truth[i][v]).powi(2);
            }
        }
    }
    let rmse: Vec<f64> = sse.iter().map(|s| (s / n as f64).sqrt()).collect();

    // Final fit on all runs.
    let f = fit_config(&values, &s_all, &all, &spans, &layout, chosen, d, options)
        .map_err(|e| with_stage(e, &gname, "final fit"))?;
    if f.violation > VIOLATION_TOL {
        warnings.push(format!(
            "group {gname:?}: constraints violated by up to {:.3e} (output scales) on the check set after {} exchange rounds",
            f.violation, f.rounds
        ));
    }

    let mut group = Group::empty(f.terms.clone());
    group.name = name32(&gname, "outputs[].group")?;
    group.n_values = m;
    group.rank = f.rank;
    group.ridge = chosen.ridge;
    for v in 0..m {
        group.mean[v] = f.pod.mean[v];
        group.scale[v] = f.pod.scale[v];
        group.rmse[v] = rmse[v];
        for kk in 0..f.rank {
            group.basis[kk][v] = f.pod.modes[kk][v];
        }
    }
    for kk in 0..f.rank {
        for j in 0..f.terms.n_terms {
            group.coef[kk][j] = f.coef[kk][j];
        }
    }
    let mut heldout = vec![];
    for (oi, &o) in data.outputs.iter().enumerate() {
        let out = &dataset.outputs[o];
        let (a, b) = spans[oi];
        let _ = group.outputs.push(OutputInfo {
            name: name32(&out.name, &format!("outputs[{o}].name"))?,
            units: name32(&out.units, &format!("outputs[{o}].units"))?,
            profile: out.kind == Kind::Profile,
            offset: a,
            len: b - a,
            constraint: match out.constraint {
                Constraint::None => OutputConstraint::None,
                Constraint::Nonnegative => OutputConstraint::Nonnegative,
                Constraint::Share => OutputConstraint::Share,
                Constraint::MonotoneInBlastRate => OutputConstraint::MonotoneInBlastRate,
            },
            lower: out.lower.unwrap_or(f64::NAN),
            upper: out.upper.unwrap_or(f64::NAN),
            log: out.transform == Transform::Log,
        });
        let e2: f64 = sse_out[a..b].iter().sum::<f64>() / (n * (b - a)) as f64;
        let y2: f64 = truth
            .iter()
            .map(|r| r[a..b].iter().map(|x| x * x).sum::<f64>())
            .sum::<f64>()
            / (n * (b - a)) as f64;
        heldout.push(OutputError {
            name: out.name.clone(),
            units: out.units.clone(),
            rmse: e2.sqrt(),
            nrmse: if y2 > 0.0 { (e2 / y2).sqrt() } else { 0.0 },
        });
    }
    let report = GroupReport {
        name: gname,
        n_runs: n,
        n_values: m,
        cv_table,
        chosen,
        heldout,
        constraint_points: f.points,
        constraint_rows: f.rows,
        exchange_rounds: f.rounds,
        max_violation: f.violation,
        solver_iterations: f.iterations,
    };
    Ok((group, report, warnings))
}

fn with_stage(e: FitError, group: &str, stage: &str) -> FitError {
    match e {
        FitError::Solver { error, .. } => FitError::Solver {
            group: group.to_string(),
            stage: stage.to_string(),
            error,
        },
        FitError::NoCandidate { reason, .. } => FitError::NoCandidate {
            group: group.to_string(),
            reason: format!("{stage}: {reason}"),
        },
        other => other,
    }
}

fn splitmix(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Halton point `i` (from 1) in [-1, 1]^d.
fn halton(i: usize, d: usize) -> [f64; MAX_PARAMS] {
    const PRIMES: [usize; MAX_PARAMS] = [2, 3, 5, 7, 11, 13, 17, 19];
    let mut p = [0.0; MAX_PARAMS];
    for (k, &base) in PRIMES.iter().enumerate().take(d) {
        let (mut f, mut r, mut x) = (1.0, 0.0, i);
        while x > 0 {
            f /= base as f64;
            r += f * (x % base) as f64;
            x /= base;
        }
        p[k] = 2.0 * r - 1.0;
    }
    p
}

/// A full grid with `per` points per parameter in [-1, 1]^d.
fn grid(per: usize, d: usize) -> Vec<[f64; MAX_PARAMS]> {
    let total = per.pow(d as u32);
    (0..total)
        .map(|mut idx| {
            let mut p = [0.0; MAX_PARAMS];
            for x in p.iter_mut().take(d) {
                *x = -1.0 + 2.0 * (idx % per) as f64 / (per - 1) as f64;
                idx /= per;
            }
            p
        })
        .collect()
}

fn grid_per_dim(target: usize, d: usize) -> usize {
    let mut per: usize = 2;
    while per < 41 && (per + 1).pow(d as u32) <= target {
        per += 1;
    }
    per
}

/// The dense constraint set: a grid plus Halton points up to `target`.
fn dense_set(target: usize, d: usize) -> Vec<[f64; MAX_PARAMS]> {
    let per = grid_per_dim(target, d);
    let mut pts = if per.pow(d as u32) <= 4 * target {
        grid(per, d)
    } else {
        vec![]
    };
    let mut i = 1;
    while pts.len() < target {
        pts.push(halton(i, d));
        i += 1;
    }
    pts
}

/// The check set: the grid at twice the density plus Halton points (a
/// different stretch of the sequence).
fn check_set(target: usize, checks: usize, d: usize) -> Vec<[f64; MAX_PARAMS]> {
    let per = 2 * grid_per_dim(target, d) - 1;
    let mut pts = if per.pow(d as u32) <= 20_000 {
        grid(per, d)
    } else {
        vec![]
    };
    pts.extend((0..checks).map(|i| halton(100_003 + i, d)));
    pts
}

/// Worst constraint violation of coefficients `coef` at point `s`, in units
/// of the output scales: negative when every constraint holds (minus the
/// smallest slack), -inf when there is none.
fn violation_at(
    pod: &Pod,
    terms: &Terms,
    rank: usize,
    coef: &[Vec<f64>],
    layout: &Layout,
    s: &[f64; MAX_PARAMS],
) -> f64 {
    let m = pod.mean.len();
    let b = eval_terms(terms, s);
    let a: Vec<f64> = (0..rank)
        .map(|k| (0..terms.n_terms).map(|j| coef[k][j] * b[j]).sum())
        .collect();
    let mut worst: f64 = f64::NEG_INFINITY;
    let mut da = vec![0.0; rank];
    if let Some(bl) = layout.blast {
        if layout.monotone.iter().any(|&x| x) {
            let mut db = [0.0; MAX_TERMS];
            terms.eval_derivative(&s[..terms.n_params], bl, &mut db);
            for k in 0..rank {
                da[k] = (0..terms.n_terms).map(|j| coef[k][j] * db[j]).sum();
            }
        }
    }
    for v in 0..m {
        let z: f64 = (0..rank).map(|k| pod.modes[k][v] * a[k]).sum();
        let y = pod.mean[v] + pod.scale[v] * z;
        if let Some(lo) = layout.lower[v] {
            worst = worst.max((lo - y) / pod.scale[v]);
        }
        if let Some(hi) = layout.upper[v] {
            worst = worst.max((y - hi) / pod.scale[v]);
        }
        if layout.monotone[v] {
            let dz: f64 = (0..rank).map(|k| pod.modes[k][v] * da[k]).sum();
            worst = worst.max(-dz);
        }
    }
    for &(a0, b0) in &layout.shares {
        let sum: f64 = (a0..b0)
            .map(|v| {
                pod.mean[v] + pod.scale[v] * (0..rank).map(|k| pod.modes[k][v] * a[k]).sum::<f64>()
            })
            .sum();
        // NOTE: the sum holds by construction (to rounding); only a real
        // deviation counts, so the signed slack of the bounds stays visible.
        let dev = (sum - 1.0).abs() / pod.scale[a0];
        if dev > 1e-3 * VIOLATION_TOL {
            worst = worst.max(dev);
        }
    }
    worst
}

/// Fits one configuration to the runs `train`, constrained when the layout
/// asks for it.
#[allow(clippy::too_many_arguments)]
fn fit_config(
    values: &[Vec<f64>],
    s_all: &[[f64; MAX_PARAMS]],
    train: &[usize],
    spans: &[(usize, usize)],
    layout: &Layout,
    choice: CvRow,
    d: usize,
    options: &FitOptions,
) -> Result<Fitted, FitError> {
    let m = values[0].len();
    let rows: Vec<&Vec<f64>> = train.iter().map(|&i| &values[i]).collect();
    let p = pod(&rows, spans, m, choice.rank.min(train.len() - 1).max(1));
    let rank = p.modes.len().min(choice.rank);
    let train_s: Vec<[f64; MAX_PARAMS]> = train.iter().map(|&i| s_all[i]).collect();
    let terms = make_terms(choice.basis, d, &train_s).ok_or_else(|| FitError::NoCandidate {
        group: String::new(),
        reason: format!("basis {} does not fit the capacity", choice.basis),
    })?;
    let t = terms.n_terms;
    let bmat: Vec<Vec<f64>> = train_s.iter().map(|s| eval_terms(&terms, s)).collect();
    let mut fitted = Fitted {
        coef: vec![],
        pod: p,
        terms,
        rank,
        points: 0,
        rows: 0,
        rounds: 0,
        violation: 0.0,
        iterations: 0,
    };
    if !layout.any() {
        fitted.coef =
            ridge_solve(&bmat, &fitted.pod.coeffs, rank, choice.ridge).ok_or_else(|| {
                FitError::NoCandidate {
                    group: String::new(),
                    reason: "normal equations not positive definite".into(),
                }
            })?;
        return Ok(fitted);
    }
    let (g, rhs) = normal_equations(&bmat, &fitted.pod.coeffs, rank, choice.ridge);
    let nvar = rank * t;
    let mut problem = QpProblem {
        n: nvar,
        ..QpProblem::default()
    };
    for k in 0..rank {
        for qq in 0..t {
            for pp in 0..=qq {
                let v = g[(pp, qq)];
                if v != 0.0 {
                    problem.p_upper.push((k * t + pp, k * t + qq, v));
                }
            }
        }
    }
    problem.q = (0..nvar).map(|x| -rhs[(x % t, x / t)]).collect();
    // Shares sum to one for every parameter value: since b_0 = 1 and the
    // terms are independent, sum_v y_v = 1 for all s iff, per term j,
    // sum_v scale_v sum_k phi_vk c_kj = (1 - sum_v mean_v) [j == 0].
    for &(a0, b0) in &layout.shares {
        let w: Vec<f64> = (0..rank)
            .map(|k| {
                (a0..b0)
                    .map(|v| fitted.pod.scale[v] * fitted.pod.modes[k][v])
                    .sum()
            })
            .collect();
        let resid = 1.0 - (a0..b0).map(|v| fitted.pod.mean[v]).sum::<f64>();
        let wmax = w.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
        if wmax < 1e-12 * fitted.pod.scale[a0] {
            // NOTE: normalised shares centre to rows summing to zero, so the
            // modes already keep the sum at the mean's (one).
            continue;
        }
        for j in 0..t {
            let mut row = vec![0.0; nvar];
            for k in 0..rank {
                row[k * t + j] = w[k];
            }
            problem.eq.push((row, if j == 0 { resid } else { 0.0 }));
        }
    }
    let base_points = dense_set(options.dense_points, d);
    let checks = check_set(options.dense_points, options.check_points, d);
    let check_step = 1.0 / (2 * grid_per_dim(options.dense_points, d) - 2) as f64;
    let mut points: Vec<[f64; MAX_PARAMS]> = vec![];
    let mut new_points = base_points;
    let settings = QpSettings {
        max_iter: options.max_iter,
    };
    loop {
        for s in &new_points {
            add_rows(&mut problem, &fitted.pod, &fitted.terms, rank, layout, s);
        }
        points.extend(new_points.drain(..));
        let sol = qp::solve(&problem, &settings).map_err(|error| FitError::Solver {
            group: String::new(),
            stage: String::new(),
            error,
        })?;
        fitted.iterations = sol.iterations;
        fitted.coef = (0..rank)
            .map(|k| sol.x[k * t..(k + 1) * t].to_vec())
            .collect();
        let viol_at = |s: &[f64; MAX_PARAMS]| {
            violation_at(&fitted.pod, &fitted.terms, rank, &fitted.coef, layout, s)
        };
        let mut viol: Vec<(f64, usize)> = checks
            .iter()
            .enumerate()
            .map(|(i, s)| (viol_at(s), i))
            .collect();
        viol.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        // The worst violations, each climbed to its local maximum: the
        // points where the constraint is really broken worst.
        let refined: Vec<(f64, [f64; MAX_PARAMS])> = viol
            .iter()
            .take_while(|v| v.0 > f64::NEG_INFINITY)
            .take(20)
            .map(|v| local_max(&viol_at, checks[v.1], d, check_step))
            .collect();
        fitted.violation = refined
            .iter()
            .fold(viol.first().map_or(0.0, |v| v.0.max(0.0)), |a, r| {
                a.max(r.0)
            });
        if fitted.violation <= VIOLATION_TOL || fitted.rounds >= options.max_exchange_rounds {
            break;
        }
        fitted.rounds += 1;
        new_points = refined
            .iter()
            .filter(|r| r.0 > VIOLATION_TOL)
            .map(|r| r.1)
            .collect();
    }
    fitted.points = points.len();
    fitted.rows = problem.eq.len() + problem.le.len();
    Ok(fitted)
}

/// Violations below this (in output scales) count as satisfied.
const VIOLATION_TOL: f64 = 1e-7;

/// Inequality constraints are imposed this far inside the bound (in output
/// scales), so that the interior-point solver's tolerance and the dips
/// between constraint points stay on the feasible side.
const CONSTRAINT_MARGIN: f64 = 1e-6;

/// Climbs `f` from `start` by compass search in the box [-1, 1]^d with
/// initial step `step`, halving it down to 1e-6: the local maximum near
/// `start`.
fn local_max(
    f: &dyn Fn(&[f64; MAX_PARAMS]) -> f64,
    start: [f64; MAX_PARAMS],
    d: usize,
    step: f64,
) -> (f64, [f64; MAX_PARAMS]) {
    let mut x = start;
    let mut fx = f(&x);
    let mut h = step;
    while h > 1e-6 {
        let mut moved = false;
        for i in 0..d {
            for dir in [1.0, -1.0] {
                let mut y = x;
                y[i] = (y[i] + dir * h).clamp(-1.0, 1.0);
                let fy = f(&y);
                if fy > fx {
                    x = y;
                    fx = fy;
                    moved = true;
                }
            }
        }
        if !moved {
            h *= 0.5;
        }
    }
    (fx, x)
}

/// Adds the inequality rows of one point: bounds and monotonicity per value.
fn add_rows(
    problem: &mut QpProblem,
    pod: &Pod,
    terms: &Terms,
    rank: usize,
    layout: &Layout,
    s: &[f64; MAX_PARAMS],
) {
    let t = terms.n_terms;
    let b = eval_terms(terms, s);
    let mut db = [0.0; MAX_TERMS];
    let mono = layout.monotone.iter().any(|&x| x);
    if let (Some(bl), true) = (layout.blast, mono) {
        terms.eval_derivative(&s[..terms.n_params], bl, &mut db);
    }
    let m = pod.mean.len();
    for v in 0..m {
        let row = |basis: &[f64]| -> Vec<f64> {
            let mut r = vec![0.0; rank * t];
            for k in 0..rank {
                let c = pod.scale[v] * pod.modes[k][v];
                for j in 0..t {
                    r[k * t + j] = c * basis[j];
                }
            }
            r
        };
        // y_v = mean_v + row . x
        if let Some(lo) = layout.lower[v] {
            let r: Vec<f64> = row(&b).iter().map(|x| -x).collect();
            problem
                .le
                .push((r, pod.mean[v] - lo - CONSTRAINT_MARGIN * pod.scale[v]));
        }
        if let Some(hi) = layout.upper[v] {
            problem
                .le
                .push((row(&b), hi - pod.mean[v] - CONSTRAINT_MARGIN * pod.scale[v]));
        }
        if layout.monotone[v] && layout.blast.is_some() {
            let r: Vec<f64> = row(&db[..t]).iter().map(|x| -x).collect();
            problem.le.push((r, -CONSTRAINT_MARGIN * pod.scale[v]));
        }
    }
}

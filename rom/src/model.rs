//! The fitted surrogate and its evaluator: `no_std`, allocation-free, fixed
//! capacities, deterministic (same model and query -> same bits).
//!
//! Owns: the model's data (training box, per-group scaling, POD basis,
//! coefficients of the basis terms, held-out error per value, provenance) and
//! `Model::query`, which flags a query outside the training box with how far
//! out it is per parameter and answers at the nearest point of the box.
//! Must not: allocate, panic on any query, or extrapolate silently.
//!
//! Capacities: [`MAX_PARAMS`] parameters, [`MAX_GROUPS`] output groups,
//! [`MAX_OUTPUTS`] named outputs and [`MAX_VALUES`] values per group, POD rank
//! [`MAX_RANK`], [`MAX_TERMS`] basis terms per group.

use core::fmt;

use crate::terms::Terms;

/// Most parameters a model takes.
pub const MAX_PARAMS: usize = 8;
/// Most output groups (one POD basis each).
pub const MAX_GROUPS: usize = 8;
/// Most named outputs (scalars or profiles) per group.
pub const MAX_OUTPUTS: usize = 16;
/// Most values per group (a profile counts one value per coordinate).
pub const MAX_VALUES: usize = 64;
/// Highest POD rank.
pub const MAX_RANK: usize = 8;
/// Most basis terms of the parameter dependence per group.
pub const MAX_TERMS: usize = 64;
/// Most values of a whole model (all groups).
pub const MAX_TOTAL_VALUES: usize = MAX_GROUPS * MAX_VALUES;

/// A short name (parameter, output, group, units): at most 32 bytes.
pub type Name = heapless::String<32>;
/// A provenance text (path, hash): at most 128 bytes.
pub type Text = heapless::String<128>;

/// One parameter and its training range.
#[derive(Clone, Debug, PartialEq)]
pub struct ParamInfo {
    /// Name (as in the dataset).
    pub name: Name,
    /// Units, for people.
    pub units: Name,
    /// Lower end of the training box [units].
    pub min: f64,
    /// Upper end of the training box [units].
    pub max: f64,
    /// True for the blast-rate parameter.
    pub blast_rate: bool,
    /// True when the model's coordinate of this parameter is `ln x` (a box
    /// scaled logarithmically: a power law in it is a straight line).
    pub log: bool,
}

impl ParamInfo {
    /// Scaled coordinate in [-1, 1] of `x`, moved into the box first.
    pub fn coordinate(&self, x: f64) -> f64 {
        scaled_coordinate(self.min, self.max, self.log, x.clamp(self.min, self.max))
            .clamp(-1.0, 1.0)
    }
}

/// The coordinate of `x` in a box `[min, max]` mapped onto [-1, 1]: linear
/// in `x`, or in `ln x` when `log` (min > 0). Not clamped.
pub fn scaled_coordinate(min: f64, max: f64, log: bool, x: f64) -> f64 {
    if log {
        let (a, b) = (libm::log(min), libm::log(max));
        2.0 * (libm::log(x) - a) / (b - a) - 1.0
    } else {
        2.0 * (x - min) / (max - min) - 1.0
    }
}

/// The constraint an output was fitted under (a copy of the dataset's).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutputConstraint {
    /// None beyond the bounds.
    None,
    /// Values >= 0.
    Nonnegative,
    /// Shares: values >= 0 summing to one.
    Share,
    /// Non-decreasing in the blast-rate parameter.
    MonotoneInBlastRate,
}

impl OutputConstraint {
    /// The dataset's spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            OutputConstraint::None => "none",
            OutputConstraint::Nonnegative => "nonnegative",
            OutputConstraint::Share => "share",
            OutputConstraint::MonotoneInBlastRate => "monotone_in_blast_rate",
        }
    }
}

/// One named output of a group: a scalar (`len == 1`) or a profile.
#[derive(Clone, Debug, PartialEq)]
pub struct OutputInfo {
    /// Name (as in the dataset).
    pub name: Name,
    /// Units, for people.
    pub units: Name,
    /// True for a profile (values over coordinates).
    pub profile: bool,
    /// First value of this output within its group.
    pub offset: usize,
    /// Number of values.
    pub len: usize,
    /// Constraint it was fitted under.
    pub constraint: OutputConstraint,
    /// Physical lower bound, NaN for none [units].
    pub lower: f64,
    /// Physical upper bound, NaN for none [units].
    pub upper: f64,
    /// True when the group holds `ln y` of this output (a strictly positive
    /// one, such as a pressure drop): the answer is `exp` of the
    /// reconstruction, and the group's `rmse` of these values is the
    /// held-out RMSE of `ln y`, a relative error.
    pub log: bool,
}

/// The surrogate of one output group:
/// `y_v(s) = mean_v + scale_v * sum_k basis[k][v] * sum_j coef[k][j] * b_j(s)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Group {
    /// Group name.
    pub name: Name,
    /// Its outputs, contiguous from value 0.
    pub outputs: heapless::Vec<OutputInfo, MAX_OUTPUTS>,
    /// Number of values.
    pub n_values: usize,
    /// Centring per value [output units].
    pub mean: [f64; MAX_VALUES],
    /// Scaling per value [output units].
    pub scale: [f64; MAX_VALUES],
    /// Held-out RMSE per value, from cross-validation of the fit [output
    /// units; for an output with `log`, of `ln y`, dimensionless].
    pub rmse: [f64; MAX_VALUES],
    /// POD rank.
    pub rank: usize,
    /// POD modes (orthonormal over values).
    pub basis: [[f64; MAX_VALUES]; MAX_RANK],
    /// Basis terms of the parameter dependence.
    pub terms: Terms,
    /// Coefficients: mode k, term j.
    pub coef: [[f64; MAX_TERMS]; MAX_RANK],
    /// Ridge regularisation the fit chose (relative).
    pub ridge: f64,
}

impl Group {
    /// A group with nothing in it, to be filled by a fit or a model file.
    pub fn empty(terms: Terms) -> Group {
        Group {
            name: Name::new(),
            outputs: heapless::Vec::new(),
            n_values: 0,
            mean: [0.0; MAX_VALUES],
            scale: [1.0; MAX_VALUES],
            rmse: [0.0; MAX_VALUES],
            rank: 0,
            basis: [[0.0; MAX_VALUES]; MAX_RANK],
            terms,
            coef: [[0.0; MAX_TERMS]; MAX_RANK],
            ridge: 0.0,
        }
    }

    /// Evaluates the group at scaled parameters `s` into `out[..n_values]`.
    pub fn eval_scaled(&self, s: &[f64], out: &mut [f64]) {
        let mut b = [0.0; MAX_TERMS];
        self.terms.eval(s, &mut b);
        self.reconstruct(&b, true, out);
    }

    /// `sum_k basis[k][v] * sum_j coef[k][j] * b[j]`, scaled back to output
    /// units, plus the mean when `with_mean`.
    pub fn reconstruct(&self, b: &[f64; MAX_TERMS], with_mean: bool, out: &mut [f64]) {
        let mut a = [0.0; MAX_RANK];
        for k in 0..self.rank {
            let mut acc = 0.0;
            for j in 0..self.terms.n_terms {
                acc += self.coef[k][j] * b[j];
            }
            a[k] = acc;
        }
        for v in 0..self.n_values {
            let mut acc = 0.0;
            for k in 0..self.rank {
                acc += self.basis[k][v] * a[k];
            }
            out[v] = if with_mean { self.mean[v] } else { 0.0 } + self.scale[v] * acc;
        }
    }
}

/// Where the model came from (copied from the dataset).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ModelProvenance {
    /// Hash of the dataset's content.
    pub dataset_hash: Text,
    /// Base scene of the sweep.
    pub base_scene: Text,
    /// Hash of the base scene.
    pub base_scene_hash: Text,
    /// Sweep plan.
    pub plan: Text,
    /// Hash of the plan.
    pub plan_hash: Text,
    /// hoogoven version that ran the sweep.
    pub hoogoven_version: Name,
    /// Number of runs in the dataset.
    pub n_runs: u32,
}

/// A fitted surrogate: parameters with their training box, output groups.
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    /// Parameters, in query order.
    pub params: heapless::Vec<ParamInfo, MAX_PARAMS>,
    /// Output groups.
    pub groups: heapless::Vec<Group, MAX_GROUPS>,
    /// Provenance.
    pub provenance: ModelProvenance,
}

/// A query the model cannot answer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum QueryError {
    /// Wrong number of parameter values.
    WrongCount {
        /// How many were given.
        given: usize,
        /// How many the model takes.
        expected: usize,
    },
    /// A parameter value is NaN or infinite.
    NotFinite {
        /// Index of the parameter.
        index: usize,
        /// The value.
        value: f64,
    },
}

impl fmt::Display for QueryError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            QueryError::WrongCount { given, expected } => {
                write!(
                    f,
                    "{given} parameter values given; the model takes {expected}"
                )
            }
            QueryError::NotFinite { index, value } => {
                write!(
                    f,
                    "parameter {index} is {value}; it must be a finite number"
                )
            }
        }
    }
}

/// The answer to a query: every group's values side by side (group order,
/// then value order), each with its held-out RMSE, and the out-of-box flags.
#[derive(Clone, Debug, PartialEq)]
pub struct Answer {
    /// Number of parameters.
    pub n_params: usize,
    /// Number of values (all groups).
    pub n_values: usize,
    /// Per parameter: how far outside the training box the query was, in
    /// units of the box width (0 inside; 0.5 = half a width beyond an end;
    /// always finite: saturates at `f64::MAX` for a query so far out that
    /// the distance overflows).
    pub out_of_box: [f64; MAX_PARAMS],
    /// The values [output units], evaluated at the query moved to the
    /// nearest point of the box when it was outside.
    pub values: [f64; MAX_TOTAL_VALUES],
    /// Held-out RMSE of each value [output units] (for an output fitted in
    /// `ln y`: its relative RMSE times the value).
    pub errors: [f64; MAX_TOTAL_VALUES],
}

impl Answer {
    /// An answer with nothing in it (to be filled by [`Model::query_into`]).
    pub const EMPTY: Answer = Answer {
        n_params: 0,
        n_values: 0,
        out_of_box: [0.0; MAX_PARAMS],
        values: [0.0; MAX_TOTAL_VALUES],
        errors: [0.0; MAX_TOTAL_VALUES],
    };

    /// True when the query was inside the training box.
    pub fn inside(&self) -> bool {
        self.out_of_box[..self.n_params].iter().all(|&d| d == 0.0)
    }

    /// Largest out-of-box distance over the parameters [box widths].
    pub fn max_out_of_box(&self) -> f64 {
        self.out_of_box[..self.n_params]
            .iter()
            .fold(0.0, |m, &d| if d > m { d } else { m })
    }

    /// The values [output units].
    pub fn values(&self) -> &[f64] {
        &self.values[..self.n_values]
    }

    /// The held-out RMSE per value [output units].
    pub fn errors(&self) -> &[f64] {
        &self.errors[..self.n_values]
    }
}

/// How far outside the box a query is, `excess / width` [box widths],
/// kept finite and positive: a huge query over a narrow box (1e308 over a
/// width of 0.001) would overflow to infinity (`null` in JSON) and saturates
/// at `f64::MAX` (C's `DBL_MAX`); a distance too small for an `f64` (or a
/// width that overflowed) is `f64::MIN_POSITIVE`, still flagged as outside.
fn out_of_box_distance(excess: f64, width: f64) -> f64 {
    (excess / width).clamp(f64::MIN_POSITIVE, f64::MAX)
}

impl Model {
    /// Total number of values over all groups.
    pub fn n_values(&self) -> usize {
        self.groups.iter().map(|g| g.n_values).sum()
    }

    /// Index of the parameter called `name`.
    pub fn param_index(&self, name: &str) -> Option<usize> {
        self.params.iter().position(|p| p.name.as_str() == name)
    }

    /// Where an output's values sit in [`Answer::values`]: (group index,
    /// output index, first value, count).
    pub fn output_location(&self, name: &str) -> Option<(usize, usize, usize, usize)> {
        let mut base = 0;
        for (gi, g) in self.groups.iter().enumerate() {
            for (oi, o) in g.outputs.iter().enumerate() {
                if o.name.as_str() == name {
                    return Some((gi, oi, base + o.offset, o.len));
                }
            }
            base += g.n_values;
        }
        None
    }

    /// Scaled coordinates in [-1, 1] of `params` moved into the box, and the
    /// out-of-box distances [box widths].
    pub fn scale_params(
        &self,
        params: &[f64],
        s: &mut [f64; MAX_PARAMS],
        out: &mut [f64; MAX_PARAMS],
    ) {
        for (i, p) in self.params.iter().enumerate() {
            let w = p.max - p.min;
            let x = params[i];
            let (d, xc) = if x < p.min {
                (out_of_box_distance(p.min - x, w), p.min)
            } else if x > p.max {
                (out_of_box_distance(x - p.max, w), p.max)
            } else {
                (0.0, x)
            };
            out[i] = d;
            s[i] = p.coordinate(xc);
        }
    }

    /// Answers a query (parameter values in the model's order [their units]).
    pub fn query(&self, params: &[f64]) -> Result<Answer, QueryError> {
        let mut a = Answer::EMPTY;
        self.query_into(params, &mut a)?;
        Ok(a)
    }

    /// Answers a query into `answer` (no copy of the answer).
    pub fn query_into(&self, params: &[f64], answer: &mut Answer) -> Result<(), QueryError> {
        if params.len() != self.params.len() {
            return Err(QueryError::WrongCount {
                given: params.len(),
                expected: self.params.len(),
            });
        }
        if let Some(index) = params.iter().position(|v| !v.is_finite()) {
            return Err(QueryError::NotFinite {
                index,
                value: params[index],
            });
        }
        let mut s = [0.0; MAX_PARAMS];
        answer.out_of_box = [0.0; MAX_PARAMS];
        self.scale_params(params, &mut s, &mut answer.out_of_box);
        answer.n_params = self.params.len();
        let mut base = 0;
        for g in &self.groups {
            let n = g.n_values;
            g.eval_scaled(&s[..self.params.len()], &mut answer.values[base..base + n]);
            answer.errors[base..base + n].copy_from_slice(&g.rmse[..n]);
            for o in g.outputs.iter().filter(|o| o.log) {
                for v in base + o.offset..base + o.offset + o.len {
                    // A relative error e of ln y is y * e in output units
                    // (to first order).
                    let y = libm::exp(answer.values[v]);
                    answer.values[v] = y;
                    answer.errors[v] *= y;
                }
            }
            base += n;
        }
        answer.n_values = base;
        Ok(())
    }
}

//! Basis terms of the parameter dependence: the functions `b_j(s)` of the
//! scaled parameters `s` in [-1, 1]^d that a model's coefficients multiply,
//! and their derivatives. Used by the evaluator and by the fit, so both
//! compute the same numbers bit for bit.
//!
//! Owns: Legendre tensor-product polynomials of total degree <= p and
//! Gaussian radial-basis functions with a constant + linear tail.
//! Must not: allocate, or read anything but its arguments.

use crate::model::{MAX_PARAMS, MAX_TERMS};

/// Highest polynomial degree a model may use.
pub const MAX_DEGREE: usize = 6;

/// Family of basis terms.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TermKind {
    /// Products of Legendre polynomials `prod_i P_{e_i}(s_i)`, total degree
    /// `sum_i e_i <= degree`.
    Legendre,
    /// Gaussians `exp(-(|s - c_j| / width)^2)` around centres `c_j`, after a
    /// tail `1, s_1, ..., s_d`.
    Gaussian,
}

/// The terms of one group's parameter dependence (capacity [`MAX_TERMS`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Terms {
    /// Family.
    pub kind: TermKind,
    /// Number of parameters `d`.
    pub n_params: usize,
    /// Number of terms in use.
    pub n_terms: usize,
    /// Legendre: the total degree; Gaussian: 0.
    pub degree: usize,
    /// Legendre: per term, the degree in each parameter.
    pub exps: [[u8; MAX_PARAMS]; MAX_TERMS],
    /// Gaussian: per term (from index `1 + d`), its centre in scaled
    /// parameters.
    pub centers: [[f64; MAX_PARAMS]; MAX_TERMS],
    /// Gaussian: width in scaled parameters (> 0).
    pub width: f64,
}

impl Terms {
    /// Legendre terms of total degree <= `degree` in `n_params` parameters,
    /// in graded lexicographic order (the constant first), or `None` when
    /// they exceed [`MAX_TERMS`] or [`MAX_DEGREE`].
    pub fn legendre(n_params: usize, degree: usize) -> Option<Terms> {
        if n_params == 0 || n_params > MAX_PARAMS || degree > MAX_DEGREE {
            return None;
        }
        let mut t = Terms {
            kind: TermKind::Legendre,
            n_params,
            n_terms: 0,
            degree,
            exps: [[0; MAX_PARAMS]; MAX_TERMS],
            centers: [[0.0; MAX_PARAMS]; MAX_TERMS],
            width: 0.0,
        };
        for total in 0..=degree {
            let mut e = [0u8; MAX_PARAMS];
            if !push_compositions(&mut t, &mut e, 0, total) {
                return None;
            }
        }
        Some(t)
    }

    /// Gaussian terms around `centers` (scaled parameters) with the tail
    /// `1, s_1..s_d`, or `None` when they exceed [`MAX_TERMS`] or the width is
    /// not positive and finite.
    pub fn gaussian(n_params: usize, centers: &[[f64; MAX_PARAMS]], width: f64) -> Option<Terms> {
        let n_terms = 1 + n_params + centers.len();
        if n_params == 0
            || n_params > MAX_PARAMS
            || n_terms > MAX_TERMS
            || !(width > 0.0 && width.is_finite())
        {
            return None;
        }
        let mut t = Terms {
            kind: TermKind::Gaussian,
            n_params,
            n_terms,
            degree: 0,
            exps: [[0; MAX_PARAMS]; MAX_TERMS],
            centers: [[0.0; MAX_PARAMS]; MAX_TERMS],
            width,
        };
        for (j, c) in centers.iter().enumerate() {
            t.centers[1 + n_params + j] = *c;
        }
        Some(t)
    }

    /// Index of the constant term (always 0).
    pub const CONSTANT: usize = 0;

    /// Writes `b_j(s)` for `j < n_terms` into `out`. `s` holds the scaled
    /// parameters (length `n_params`).
    pub fn eval(&self, s: &[f64], out: &mut [f64; MAX_TERMS]) {
        self.eval_impl(s, None, out);
    }

    /// Writes `d b_j / d s_dim` for `j < n_terms` into `out`.
    pub fn eval_derivative(&self, s: &[f64], dim: usize, out: &mut [f64; MAX_TERMS]) {
        self.eval_impl(s, Some(dim), out);
    }

    fn eval_impl(&self, s: &[f64], dim: Option<usize>, out: &mut [f64; MAX_TERMS]) {
        let d = self.n_params;
        match self.kind {
            TermKind::Legendre => {
                let mut p = [[0.0; MAX_DEGREE + 1]; MAX_PARAMS];
                let mut dp = [[0.0; MAX_DEGREE + 1]; MAX_PARAMS];
                for i in 0..d {
                    legendre_table(s[i], self.degree, &mut p[i], &mut dp[i]);
                }
                for j in 0..self.n_terms {
                    let mut v = 1.0;
                    for i in 0..d {
                        let e = self.exps[j][i] as usize;
                        v *= if dim == Some(i) { dp[i][e] } else { p[i][e] };
                    }
                    out[j] = v;
                }
            }
            TermKind::Gaussian => {
                out[0] = if dim.is_some() { 0.0 } else { 1.0 };
                for i in 0..d {
                    out[1 + i] = match dim {
                        None => s[i],
                        Some(k) if k == i => 1.0,
                        Some(_) => 0.0,
                    };
                }
                let inv_w2 = 1.0 / (self.width * self.width);
                for j in (1 + d)..self.n_terms {
                    let mut r2 = 0.0;
                    for i in 0..d {
                        let dx = s[i] - self.centers[j][i];
                        r2 += dx * dx;
                    }
                    let g = libm::exp(-r2 * inv_w2);
                    out[j] = match dim {
                        None => g,
                        Some(k) => -2.0 * (s[k] - self.centers[j][k]) * inv_w2 * g,
                    };
                }
            }
        }
    }
}

/// Appends every exponent vector with `sum = total` over parameters
/// `i..n_params`; false when capacity runs out.
fn push_compositions(t: &mut Terms, e: &mut [u8; MAX_PARAMS], i: usize, total: usize) -> bool {
    if i + 1 == t.n_params {
        if t.n_terms == MAX_TERMS {
            return false;
        }
        e[i] = total as u8;
        t.exps[t.n_terms] = *e;
        t.n_terms += 1;
        e[i] = 0;
        return true;
    }
    for k in (0..=total).rev() {
        e[i] = k as u8;
        if !push_compositions(t, e, i + 1, total - k) {
            return false;
        }
    }
    e[i] = 0;
    true
}

/// Legendre polynomials `P_0..P_n` at `x` and their derivatives, by Bonnet's
/// recursion `(k+1) P_{k+1} = (2k+1) x P_k - k P_{k-1}` and
/// `P'_{k+1} = P'_{k-1} + (2k+1) P_k`.
fn legendre_table(x: f64, n: usize, p: &mut [f64; MAX_DEGREE + 1], dp: &mut [f64; MAX_DEGREE + 1]) {
    p[0] = 1.0;
    dp[0] = 0.0;
    if n >= 1 {
        p[1] = x;
        dp[1] = 1.0;
    }
    for k in 1..n {
        let kf = k as f64;
        p[k + 1] = ((2.0 * kf + 1.0) * x * p[k] - kf * p[k - 1]) / (kf + 1.0);
        dp[k + 1] = dp[k - 1] + (2.0 * kf + 1.0) * p[k];
    }
}

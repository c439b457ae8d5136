//! The one module that talks to Clarabel: a convex quadratic program
//! `min 1/2 x'Px + q'x` subject to dense equality rows `a x = b` and dense
//! inequality rows `a x <= b`, solved by Clarabel's interior-point method.
//!
//! Owns: the translation into Clarabel's CSC matrices and cones, its settings
//! and the mapping of its status: anything other than `Solved` is a
//! [`QpError`] naming the status, never an unwrap.
//! Must not: know what the variables mean (the fit builds the rows).

use std::fmt;
use std::string::{String, ToString};
use std::vec::Vec;
use std::{format, vec};

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

/// A quadratic program with dense constraint rows.
#[derive(Clone, Debug, Default)]
pub struct QpProblem {
    /// Number of variables.
    pub n: usize,
    /// Upper triangle of P as (row, col, value), row <= col, sorted by
    /// column then row, no duplicates.
    pub p_upper: Vec<(usize, usize, f64)>,
    /// Linear term (length n).
    pub q: Vec<f64>,
    /// Equality rows: `a . x = b`.
    pub eq: Vec<(Vec<f64>, f64)>,
    /// Inequality rows: `a . x <= b`.
    pub le: Vec<(Vec<f64>, f64)>,
}

/// Settings passed to Clarabel.
#[derive(Clone, Copy, Debug)]
pub struct QpSettings {
    /// Iteration limit.
    pub max_iter: u32,
}

impl Default for QpSettings {
    fn default() -> Self {
        QpSettings { max_iter: 200 }
    }
}

/// The solution of a QP Clarabel solved.
#[derive(Clone, Debug)]
pub struct QpSolution {
    /// The minimiser.
    pub x: Vec<f64>,
    /// Interior-point iterations taken.
    pub iterations: u32,
}

/// A QP Clarabel did not solve.
#[derive(Clone, Debug, PartialEq)]
pub struct QpError {
    /// Clarabel's status (`PrimalInfeasible`, `MaxIterations`, ...) or the
    /// setup error.
    pub status: String,
    /// Iterations taken.
    pub iterations: u32,
}

impl fmt::Display for QpError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "Clarabel ended with status {} after {} iterations",
            self.status, self.iterations
        )
    }
}

/// Builds a CSC matrix (rows x n) from dense rows, dropping exact zeros.
fn csc_from_rows(rows: &[&[f64]], n: usize) -> CscMatrix<f64> {
    let m = rows.len();
    let mut colptr = Vec::with_capacity(n + 1);
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    colptr.push(0);
    for c in 0..n {
        for (r, row) in rows.iter().enumerate() {
            let v = row[c];
            if v != 0.0 {
                rowval.push(r);
                nzval.push(v);
            }
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(m, n, colptr, rowval, nzval)
}

/// Solves the QP; any status other than `Solved` is an error.
pub fn solve(problem: &QpProblem, settings: &QpSettings) -> Result<QpSolution, QpError> {
    let n = problem.n;
    let mut colptr = vec![0usize; n + 1];
    let mut rowval = Vec::with_capacity(problem.p_upper.len());
    let mut nzval = Vec::with_capacity(problem.p_upper.len());
    for &(r, c, v) in &problem.p_upper {
        colptr[c + 1] += 1;
        rowval.push(r);
        nzval.push(v);
    }
    for c in 0..n {
        colptr[c + 1] += colptr[c];
    }
    let p = CscMatrix::new(n, n, colptr, rowval, nzval);
    let rows: Vec<&[f64]> = problem
        .eq
        .iter()
        .chain(problem.le.iter())
        .map(|(a, _)| a.as_slice())
        .collect();
    let b: Vec<f64> = problem
        .eq
        .iter()
        .chain(problem.le.iter())
        .map(|(_, b)| *b)
        .collect();
    let a = csc_from_rows(&rows, n);
    let mut cones = Vec::new();
    if !problem.eq.is_empty() {
        cones.push(SupportedConeT::ZeroConeT(problem.eq.len()));
    }
    if !problem.le.is_empty() {
        cones.push(SupportedConeT::NonnegativeConeT(problem.le.len()));
    }
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(settings.max_iter)
        .build()
        .map_err(|e| QpError {
            status: format!("settings refused: {e}"),
            iterations: 0,
        })?;
    let mut solver =
        DefaultSolver::new(&p, &problem.q, &a, &b, &cones, settings).map_err(|e| QpError {
            status: format!("setup refused: {e}"),
            iterations: 0,
        })?;
    solver.solve();
    let status = solver.solution.status;
    let iterations = solver.solution.iterations;
    if status != SolverStatus::Solved {
        return Err(QpError {
            status: format!("{status:?}"),
            iterations,
        });
    }
    if solver.solution.x.iter().any(|v| !v.is_finite()) {
        return Err(QpError {
            status: "Solved with a non-finite solution".to_string(),
            iterations,
        });
    }
    Ok(QpSolution {
        x: solver.solution.x.clone(),
        iterations,
    })
}

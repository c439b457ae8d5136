//! The volume-averaged gas solver: Model B momentum and continuity on the
//! staggered grid, by SIMPLEC pressure correction.
//!
//! Owns: the flow state (interstitial face velocities, gauge pressure,
//! porosity, cell drag coefficients), the finite-volume discretisation and
//! the linear solvers (Gauss-Seidel sweeps for momentum, Jacobi-
//! preconditioned conjugate gradients for the pressure correction).
//! Must not: know particles (the coupling hands it the porosity and the
//! per-cell drag), or allocate per iteration beyond its scratch.
//!
//! Equations (Zhou, Kuang, Chu, Yu, J. Fluid Mech. 661 (2010) 482; physics.md
//! §4), gas density constant (the bed's pressure drop is a few percent of
//! the absolute pressure), porosity frozen over one gas step:
//! - continuity `div(eps rho u) = 0`
//! - Model B momentum `d(eps rho u)/dt + div(eps rho u u) = -grad p +
//!   div(eps mu grad u) + f_pf + eps rho g`, with the particle drag
//!   `f_pf = -B u + Bv` per unit volume, `B = sum w beta_p / V_cell` and
//!   `Bv = sum w beta_p v_p / V_cell` (Picard-linearised, implicit in `u`:
//!   the drag sits on the diagonal, so dense low-porosity beds stay stable).
//!
//! Discretisation: finite volumes on a uniform staggered (MAC) grid,
//! first-order upwind convection, implicit Euler in time, walls no-slip
//! (half-cell distance) or free-slip, inlets with a fixed superficial
//! velocity, a pressure outlet (zero gauge pressure, zero-gradient
//! velocity). The drag of a cell is split half and half onto its two faces
//! along each axis; where one of them is fixed (wall, inlet) the other one
//! takes the whole reaction so the momentum the gas loses equals the sum of
//! the particle forces exactly.

use super::grid::{FaceKind, GasGrid};
use super::turbulence::EddyViscosity;

/// Gas properties and numerical settings.
#[derive(Clone, Debug, PartialEq)]
pub struct GasParams {
    /// [kg/m^3]
    pub density: f64,
    /// [Pa s]
    pub viscosity: f64,
    /// Gravity acting on the gas [m/s^2] (zero to leave the gas weightless).
    pub gravity: [f64; 3],
    /// Under-relaxation of the face velocities and of the pressure [-].
    pub relax_velocity: f64,
    pub relax_pressure: f64,
    /// No-slip walls (else free-slip).
    pub no_slip: bool,
    /// Gauss-Seidel sweeps of each momentum equation per outer iteration.
    pub sweeps: usize,
}

/// The flow state.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GasState {
    /// Interstitial velocity normal to each face, per axis [m/s].
    pub u: [Vec<f64>; 3],
    /// The same at the previous gas step [m/s].
    pub u_old: [Vec<f64>; 3],
    /// Gauge pressure per cell, relative to the outlet [Pa].
    pub p: Vec<f64>,
    /// Porosity per cell (1 in masked cells) [-].
    pub eps: Vec<f64>,
    /// Drag coefficient per unit volume `B` [kg/(m^3 s)].
    pub drag_b: Vec<f64>,
    /// `Bv` per unit volume [N/m^3].
    pub drag_bv: Vec<[f64; 3]>,
}

/// Coefficients of one momentum row: diagonal, up to six neighbours, source.
#[derive(Clone, Copy, Debug, Default)]
struct Row {
    ap: f64,
    nb: [u32; 6],
    an: [f64; 6],
    len: u8,
    b: f64,
}

/// The solver: grid, settings, state and scratch.
#[derive(Clone, Debug)]
pub struct GasSolver {
    pub grid: GasGrid,
    pub params: GasParams,
    pub state: GasState,
    /// Superficial inflow velocity of each inlet at this step [m/s].
    pub inlet_velocity: Vec<f64>,
    /// Outer iterations of the last step and its final mass residual
    /// (relative to the inflow).
    pub last_iterations: usize,
    pub last_residual: f64,
    d: [Vec<f64>; 3],
    face_bv: [Vec<f64>; 3],
    face_b: [Vec<f64>; 3],
    rows: Vec<Row>,
    pp: Vec<f64>,
    /// Momentum of cells whose faces along an axis are both fixed (lost to
    /// the balance; counted) [N].
    pub unbalanced_drag: f64,
    /// Eddy and wall-function viscosity from a turbulence model; `None`:
    /// laminar.
    pub eddy: Option<EddyViscosity>,
}

const NONE: u32 = u32::MAX;

/// The pressure correction is solved to this fraction of its initial
/// residual per outer iteration (the outer iterations drive the mass
/// residual itself down; solving each correction exactly costs more than
/// the outer iterations it saves).
// PERF: 1e-8 -> 1e-3: the gas solve of the study's grid fell from 8.4 s to
// 2.7 s wall for the same 453 outer iterations (first 0.05 s of
// `scenes/bench/case-iii-gas.toml`, `hoogoven run`; the machine's load
// differed between the two runs, total wall time 23.2 s -> 8.6 s).
const CG_RELATIVE_TOLERANCE: f64 = 1e-3;
/// Iteration cap of the pressure-correction solve.
const CG_MAX_ITERATIONS: usize = 500;

impl GasSolver {
    pub fn new(grid: GasGrid, params: GasParams, inlets: usize) -> GasSolver {
        let cells = grid.cells();
        let nf = [0, 1, 2].map(|a| grid.faces[a].len());
        let state = GasState {
            u: nf.map(|n| vec![0.0; n]),
            u_old: nf.map(|n| vec![0.0; n]),
            p: vec![0.0; cells],
            eps: vec![1.0; cells],
            drag_b: vec![0.0; cells],
            drag_bv: vec![[0.0; 3]; cells],
        };
        GasSolver {
            grid,
            params,
            state,
            inlet_velocity: vec![0.0; inlets],
            last_iterations: 0,
            last_residual: 0.0,
            d: nf.map(|n| vec![0.0; n]),
            face_bv: nf.map(|n| vec![0.0; n]),
            face_b: nf.map(|n| vec![0.0; n]),
            rows: Vec::new(),
            pp: vec![0.0; cells],
            unbalanced_drag: 0.0,
            eddy: None,
        }
    }

    /// Porosity at face `f` (index `fi`) normal to axis `a`: the mean over
    /// its fluid cells [-].
    #[inline]
    pub fn face_porosity(&self, a: usize, f: [usize; 3]) -> f64 {
        let (lo, up) = self.grid.face_cells(a, f);
        let mut s = 0.0;
        let mut n = 0.0;
        for c in [lo, up].into_iter().flatten() {
            if self.grid.fluid[c] {
                s += self.state.eps[c];
                n += 1.0;
            }
        }
        if n > 0.0 { s / n } else { 1.0 }
    }

    /// Sign of the inward normal of a boundary face along its axis: +1 when
    /// the fluid cell is above it.
    #[inline]
    fn inward(&self, a: usize, f: [usize; 3]) -> f64 {
        let (_, up) = self.grid.face_cells(a, f);
        if up.is_some_and(|c| self.grid.fluid[c]) {
            1.0
        } else {
            -1.0
        }
    }

    /// Sets the velocity of every fixed face: walls zero, inlets
    /// `U / eps` inward.
    pub fn set_fixed_faces(&mut self) {
        for a in 0..3 {
            for fi in 0..self.grid.faces[a].len() {
                match self.grid.faces[a].kind[fi] {
                    FaceKind::Wall | FaceKind::Dead => self.state.u[a][fi] = 0.0,
                    FaceKind::Inlet(k) => {
                        let f = self.grid.faces[a].position(fi);
                        let eps = self.face_porosity(a, f);
                        self.state.u[a][fi] =
                            self.inward(a, f) * self.inlet_velocity[k as usize] / eps;
                    }
                    _ => {}
                }
            }
        }
    }

    /// Mass flow into the domain through the inlets [kg/s].
    pub fn inflow(&self) -> f64 {
        let mut m = 0.0;
        for a in 0..3 {
            let area = self.grid.face_area(a);
            for fi in 0..self.grid.faces[a].len() {
                if let FaceKind::Inlet(_) = self.grid.faces[a].kind[fi] {
                    let f = self.grid.faces[a].position(fi);
                    m += self.params.density
                        * self.face_porosity(a, f)
                        * self.state.u[a][fi]
                        * self.inward(a, f)
                        * area;
                }
            }
        }
        m
    }

    /// Mass flow out through the outlet [kg/s] (negative for net inflow).
    pub fn outflow(&self) -> f64 {
        let (a, upper) = self.grid.outlet;
        let area = self.grid.face_area(a);
        let sign = if upper { 1.0 } else { -1.0 };
        let mut m = 0.0;
        for fi in 0..self.grid.faces[a].len() {
            if self.grid.faces[a].kind[fi] == FaceKind::Outlet {
                let f = self.grid.faces[a].position(fi);
                m += self.params.density
                    * self.face_porosity(a, f)
                    * self.state.u[a][fi]
                    * sign
                    * area;
            }
        }
        m
    }

    /// Interstitial gas velocity at the centre of cell `c` (mean of its two
    /// faces per axis) [m/s].
    #[inline]
    pub fn cell_velocity(&self, c: usize) -> [f64; 3] {
        let pos = self.grid.cell_position(c);
        [0, 1, 2].map(|a| {
            let (lo, up) = self.grid.cell_faces(a, pos);
            0.5 * (self.state.u[a][lo] + self.state.u[a][up])
        })
    }

    /// Starts a gas step: the current velocities become the old ones.
    pub fn begin_step(&mut self) {
        for a in 0..3 {
            let (u, old) = (&self.state.u[a], &mut self.state.u_old[a]);
            old.clone_from(u);
        }
        self.set_fixed_faces();
    }

    /// Spreads the cell drag onto the faces (see the module comment).
    fn face_drag(&mut self) {
        let v = self.grid.cell_volume();
        self.unbalanced_drag = 0.0;
        for a in 0..3 {
            self.face_b[a].iter_mut().for_each(|x| *x = 0.0);
            self.face_bv[a].iter_mut().for_each(|x| *x = 0.0);
            for c in 0..self.grid.cells() {
                if !self.grid.fluid[c] {
                    continue;
                }
                let bc = self.state.drag_b[c] * v;
                let bvc = self.state.drag_bv[c][a] * v;
                if bc == 0.0 && bvc == 0.0 {
                    continue;
                }
                let pos = self.grid.cell_position(c);
                let (lo, up) = self.grid.cell_faces(a, pos);
                let kinds = &self.grid.faces[a].kind;
                match (kinds[lo].solved(), kinds[up].solved()) {
                    (true, true) => {
                        self.face_b[a][lo] += 0.5 * bc;
                        self.face_b[a][up] += 0.5 * bc;
                        self.face_bv[a][lo] += 0.5 * bvc;
                        self.face_bv[a][up] += 0.5 * bvc;
                    }
                    (true, false) => {
                        self.face_b[a][lo] += 0.5 * bc;
                        self.face_bv[a][lo] += bvc - 0.5 * bc * self.state.u[a][up];
                    }
                    (false, true) => {
                        self.face_b[a][up] += 0.5 * bc;
                        self.face_bv[a][up] += bvc - 0.5 * bc * self.state.u[a][lo];
                    }
                    (false, false) => {
                        let uc = 0.5 * (self.state.u[a][lo] + self.state.u[a][up]);
                        self.unbalanced_drag += (bvc - bc * uc).abs();
                    }
                }
            }
        }
    }

    /// Assembles the momentum rows of axis `a` (time step `dt` [s], infinite
    /// for a steady solve) and sweeps them; fills `d` for the correction.
    fn momentum(&mut self, a: usize, dt: f64) {
        let g = &self.grid;
        let prm = &self.params;
        let st = &self.state;
        let fs = &g.faces[a];
        let rho = prm.density;
        let mu = prm.viscosity;
        let ha = g.h[a];
        let area_a = g.face_area(a);
        let vol = g.cell_volume();
        let alpha = prm.relax_velocity;
        let (oa, ou) = g.outlet;
        self.rows.clear();
        self.rows.resize(fs.len(), Row::default());
        // Viscosities: laminar plus eddy per cell; the wall shear of a face
        // from the mean wall-function viscosity of its fluid cells.
        let eddy = self.eddy.as_ref();
        let mu_cell = |c: usize| mu + eddy.map_or(0.0, |e| e.mu_t[c]);
        let face_mean = |f: [usize; 3], field: &dyn Fn(usize) -> f64| {
            let (lo, up) = g.face_cells(a, f);
            let (mut s, mut n) = (0.0, 0.0);
            for c in [lo, up].into_iter().flatten() {
                if g.fluid[c] {
                    s += field(c);
                    n += 1.0;
                }
            }
            if n > 0.0 { s / n } else { mu }
        };
        let mu_wall_cell = |c: usize| eddy.map_or(mu, |e| e.mu_wall[c]);
        for fi in 0..fs.len() {
            let kind = fs.kind[fi];
            if !kind.solved() {
                continue;
            }
            let f = fs.position(fi);
            let (lo, up) = g.face_cells(a, f);
            let eps_f = self.face_porosity(a, f);
            let outlet = kind == FaceKind::Outlet;
            let len_a = if outlet { 0.5 * ha } else { ha };
            let vf = if outlet { 0.5 * vol } else { vol };
            let mut row = Row {
                nb: [NONE; 6],
                ..Row::default()
            };
            let mut fixed = 0.0; // sum of a_nb for fixed neighbours, times value
            let mut ap_extra = 0.0;
            let push = |row: &mut Row, ap_extra: &mut f64, fixed: &mut f64, n: usize, an: f64| {
                if fs.kind[n].solved() {
                    let l = row.len as usize;
                    row.nb[l] = n as u32;
                    row.an[l] = an;
                    row.len += 1;
                } else {
                    *ap_extra += an;
                    *fixed += an * st.u[a][n];
                }
            };
            // Along the normal: the CV faces sit at the two cell centres.
            if let Some(uc) = up {
                let (_, fe) = g.cell_faces(a, g.cell_position(uc));
                let fl = rho * st.eps[uc] * 0.5 * (st.u[a][fi] + st.u[a][fe]) * area_a;
                let dif = mu_cell(uc) * st.eps[uc] * area_a / ha;
                push(
                    &mut row,
                    &mut ap_extra,
                    &mut fixed,
                    fe,
                    dif + (-fl).max(0.0),
                );
            }
            if let Some(lc) = lo {
                let (fw, _) = g.cell_faces(a, g.cell_position(lc));
                let fl = rho * st.eps[lc] * 0.5 * (st.u[a][fi] + st.u[a][fw]) * area_a;
                let dif = mu_cell(lc) * st.eps[lc] * area_a / ha;
                push(&mut row, &mut ap_extra, &mut fixed, fw, dif + fl.max(0.0));
            }
            // Lateral neighbours.
            for b in 0..3 {
                if b == a {
                    continue;
                }
                let c3 = 3 - a - b;
                let area_l = len_a * g.h[c3];
                for d in [-1i64, 1] {
                    let fp = g.shift(b, f, d, fs.dims[b]);
                    // b-velocity on side d of the face's fluid cells.
                    let mut ub = 0.0;
                    let mut nub = 0.0;
                    for c in [lo, up].into_iter().flatten() {
                        if g.fluid[c] {
                            let (l, u) = g.cell_faces(b, g.cell_position(c));
                            ub += st.u[b][if d > 0 { u } else { l }];
                            nub += 1.0;
                        }
                    }
                    let ub = if nub > 0.0 { ub / nub } else { 0.0 };
                    match fp {
                        None => {
                            let outlet_side = b == oa && ((d > 0) == ou);
                            if !outlet_side && prm.no_slip {
                                ap_extra +=
                                    2.0 * face_mean(f, &mu_wall_cell) * eps_f * area_l / g.h[b];
                            }
                        }
                        Some(fp) => {
                            let n = fs.index(fp);
                            if fs.kind[n].solved() {
                                let eps_l = 0.5 * (eps_f + self.face_porosity(a, fp));
                                let fl = rho * eps_l * ub * area_l;
                                let mu_l = match eddy {
                                    Some(_) => {
                                        0.5 * (face_mean(f, &mu_cell) + face_mean(fp, &mu_cell))
                                    }
                                    None => mu,
                                };
                                let dif = mu_l * eps_l * area_l / g.h[b];
                                let an = dif + (-(d as f64) * fl).max(0.0);
                                let l = row.len as usize;
                                row.nb[l] = n as u32;
                                row.an[l] = an;
                                row.len += 1;
                            } else if prm.no_slip {
                                ap_extra +=
                                    2.0 * face_mean(f, &mu_wall_cell) * eps_f * area_l / g.h[b];
                            }
                        }
                    }
                }
            }
            let ap0 = if dt.is_finite() {
                rho * eps_f * vf / dt
            } else {
                0.0
            };
            let p_lo = lo.map_or(0.0, |c| st.p[c]);
            let p_up = up.map_or(0.0, |c| st.p[c]);
            let sum_nb: f64 = row.an[..row.len as usize].iter().sum();
            let ap = sum_nb + ap_extra + ap0 + self.face_b[a][fi];
            let ap = if ap > 0.0 { ap } else { 1e-30 };
            let apr = ap / alpha;
            row.ap = apr;
            row.b = fixed
                + ap0 * st.u_old[a][fi]
                + self.face_bv[a][fi]
                + rho * eps_f * prm.gravity[a] * vf
                + (p_lo - p_up) * area_a
                + (1.0 - alpha) * apr * st.u[a][fi];
            // SIMPLEC: d = A / (a_P - sum a_nb).
            self.d[a][fi] = area_a / (apr - sum_nb).max(1e-30);
            self.rows[fi] = row;
        }
        let u = &mut self.state.u[a];
        for sweep in 0..2 * prm.sweeps {
            let mut sweep_row = |fi: usize| {
                let r = &self.rows[fi];
                if r.ap == 0.0 {
                    return;
                }
                let mut s = r.b;
                for l in 0..r.len as usize {
                    s += r.an[l] * u[r.nb[l] as usize];
                }
                u[fi] = s / r.ap;
            };
            if sweep % 2 == 0 {
                (0..fs.len()).for_each(&mut sweep_row);
            } else {
                (0..fs.len()).rev().for_each(&mut sweep_row);
            }
        }
    }

    /// Pressure correction: solves for p', corrects p and the solved face
    /// velocities; returns the mass residual before correction [kg/s].
    fn pressure_correction(&mut self) -> f64 {
        let g = &self.grid;
        let rho = self.params.density;
        let cells = g.cells();
        // Matrix: diag, six neighbours (cell, coef), rhs.
        let mut diag = vec![0.0; cells];
        let mut nbs: Vec<[(u32, f64); 6]> = vec![[(NONE, 0.0); 6]; cells];
        let mut rhs = vec![0.0; cells];
        let mut residual = 0.0;
        for c in 0..cells {
            if !g.fluid[c] {
                continue;
            }
            let pos = g.cell_position(c);
            let mut k = 0;
            for a in 0..3 {
                let area = g.face_area(a);
                let (lo, up) = g.cell_faces(a, pos);
                for (fi, side) in [(lo, -1.0), (up, 1.0)] {
                    let f = g.faces[a].position(fi);
                    let eps = self.face_porosity(a, f);
                    let flux = rho * eps * self.state.u[a][fi] * area * side; // outward
                    rhs[c] -= flux;
                    if g.faces[a].kind[fi].solved() {
                        let coef = rho * eps * self.d[a][fi] * area;
                        diag[c] += coef;
                        let (fl, fu) = g.face_cells(a, f);
                        let other = if side > 0.0 { fu } else { fl };
                        if let Some(o) = other
                            && g.fluid[o]
                            && o != c
                        {
                            nbs[c][k] = (o as u32, coef);
                            k += 1;
                        } else if let Some(o) = other
                            && o == c
                        {
                            // One cell across a periodic axis: its own image.
                            diag[c] -= coef;
                        }
                    }
                }
            }
            residual += rhs[c].abs();
        }
        // Conjugate gradients with Jacobi preconditioning.
        let pp = &mut self.pp;
        pp.iter_mut().for_each(|x| *x = 0.0);
        let apply = |x: &[f64], y: &mut [f64]| {
            for c in 0..cells {
                if diag[c] == 0.0 {
                    y[c] = 0.0;
                    continue;
                }
                let mut s = diag[c] * x[c];
                for &(o, coef) in &nbs[c] {
                    if o != NONE {
                        s -= coef * x[o as usize];
                    }
                }
                y[c] = s;
            }
        };
        let inv: Vec<f64> = diag
            .iter()
            .map(|&d| if d > 0.0 { 1.0 / d } else { 0.0 })
            .collect();
        let mut r = rhs.clone();
        for c in 0..cells {
            if diag[c] == 0.0 {
                r[c] = 0.0;
            }
        }
        let mut z: Vec<f64> = r.iter().zip(&inv).map(|(a, b)| a * b).collect();
        let mut pdir = z.clone();
        let mut q = vec![0.0; cells];
        let mut rz: f64 = r.iter().zip(&z).map(|(a, b)| a * b).sum();
        let r0: f64 = r.iter().map(|x| x * x).sum::<f64>().sqrt();
        if r0 > 0.0 {
            for _ in 0..CG_MAX_ITERATIONS {
                apply(&pdir, &mut q);
                let pq: f64 = pdir.iter().zip(&q).map(|(a, b)| a * b).sum();
                if pq <= 0.0 || !pq.is_finite() {
                    break;
                }
                let alpha = rz / pq;
                for c in 0..cells {
                    pp[c] += alpha * pdir[c];
                    r[c] -= alpha * q[c];
                }
                let rn: f64 = r.iter().map(|x| x * x).sum::<f64>().sqrt();
                if rn <= CG_RELATIVE_TOLERANCE * r0 {
                    break;
                }
                for c in 0..cells {
                    z[c] = r[c] * inv[c];
                }
                let rz1: f64 = r.iter().zip(&z).map(|(a, b)| a * b).sum();
                let beta = rz1 / rz;
                rz = rz1;
                for c in 0..cells {
                    pdir[c] = z[c] + beta * pdir[c];
                }
            }
        }
        // Corrections.
        let ap = self.params.relax_pressure;
        for c in 0..cells {
            if g.fluid[c] {
                self.state.p[c] += ap * pp[c];
            }
        }
        for a in 0..3 {
            for fi in 0..g.faces[a].len() {
                if !g.faces[a].kind[fi].solved() {
                    continue;
                }
                let f = g.faces[a].position(fi);
                let (lo, up) = g.face_cells(a, f);
                let pl = lo.map_or(0.0, |c| pp[c]);
                let pu = up.map_or(0.0, |c| pp[c]);
                self.state.u[a][fi] += self.d[a][fi] * (pl - pu);
            }
        }
        residual
    }

    /// One SIMPLEC outer iteration with the current drag; returns the mass
    /// residual relative to the inflow (or to the outflow when nothing
    /// flows in).
    pub fn outer_iteration(&mut self, dt: f64) -> f64 {
        self.face_drag();
        for a in 0..3 {
            self.momentum(a, dt);
        }
        let res = self.pressure_correction();
        let scale = self.inflow().abs().max(self.outflow().abs());
        let rel = if scale > 0.0 {
            res / scale
        } else if res > 0.0 {
            f64::INFINITY
        } else {
            0.0
        };
        self.last_residual = rel;
        rel
    }

    /// Whether every velocity and pressure is finite.
    pub fn finite(&self) -> bool {
        self.state.p.iter().all(|x| x.is_finite())
            && self.state.u.iter().all(|u| u.iter().all(|x| x.is_finite()))
    }
}

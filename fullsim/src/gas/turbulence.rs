//! Standard k-epsilon turbulence for the volume-averaged gas (the study's
//! Fluent runs used it), an option of the gas effect (`[gas.turbulence]`).
//!
//! Owns: the turbulent kinetic energy `k` and its dissipation `e` per cell,
//! their transport equations, the eddy viscosity handed to the momentum
//! equations and the wall-function viscosity of the cells next to walls.
//! Must not: touch the face velocities or the pressure (the solver owns
//! them), or cost anything when the scene does not ask for it (the gas
//! solver then holds no eddy viscosity and its momentum rows are laminar).
//!
//! Model (Launder & Spalding, Comput. Methods Appl. Mech. Eng. 3 (1974)
//! 269), volume-averaged with the gas fraction `eps` as the momentum
//! equations:
//! - `d(eps rho k)/dt + div(eps rho u k) = div(eps (mu + mu_t/sigma_k) grad k)
//!   + eps (P_k - rho e)`,
//! - `d(eps rho e)/dt + div(eps rho u e) = div(eps (mu + mu_t/sigma_e) grad e)
//!   + eps (C1 P_k - C2 rho e) e / k`,
//! - `mu_t = rho C_mu k^2 / e`, `P_k = mu_t S^2`, `S^2 = 2 S_ij S_ij`,
//!
//! with the standard constants (C_mu 0.09, C1 1.44, C2 1.92, sigma_k 1.0,
//! sigma_e 1.3). Walls by the standard wall functions: in a cell next to a
//! wall at distance `y` (half a cell), `y* = rho C_mu^1/4 k^1/2 y / mu`; for
//! `y* > 11.225` the wall shear is `tau_w = rho C_mu^1/4 k^1/2 kappa U / ln(E
//! y*)` (kappa 0.4187, E 9.793), `P_k = tau_w C_mu^1/4 k^1/2 / (kappa y)`
//! and `e = C_mu^3/4 k^3/2 / (kappa y)`; below it the cell is laminar.
//! Inlets carry `k = 1.5 (I U)^2` and `e = C_mu^3/4 k^3/2 / l` (intensity
//! `I`, length scale `l`). The particles' own production and damping of
//! turbulence is not modelled (the study did not either).
//!
//! Discretisation: cell-centred finite volumes, first-order upwind
//! convection with the solver's face mass fluxes, implicit Euler in time,
//! dissipation implicit, Gauss-Seidel sweeps; updated after every SIMPLEC
//! outer iteration.

use super::grid::{FaceKind, GasGrid};
use super::solver::GasSolver;

/// Standard constants (Launder & Spalding 1974).
pub const C_MU: f64 = 0.09;
pub const C1: f64 = 1.44;
pub const C2: f64 = 1.92;
pub const SIGMA_K: f64 = 1.0;
pub const SIGMA_E: f64 = 1.3;
/// Log-law constants as in Fluent's standard wall functions.
pub const KAPPA: f64 = 0.4187;
pub const E_WALL: f64 = 9.793;
/// `y*` below which the wall cell is in the viscous sublayer.
pub const Y_STAR_LAMINAR: f64 = 11.225;
/// Eddy viscosity cap, as a multiple of the laminar viscosity (guards the
/// nearly still freeboard above the burden, where `e` can fall towards
/// zero); cells at the cap are counted.
pub const MU_T_MAX_RATIO: f64 = 1e5;
/// Floors of `k` [m^2/s^2] and `e` [m^2/s^3].
const K_MIN: f64 = 1e-12;
const E_MIN: f64 = 1e-14;
/// Under-relaxation of `k` and `e` per update.
const RELAX: f64 = 0.7;
/// Gauss-Seidel sweeps per update (forward and backward count as two).
const SWEEPS: usize = 4;

/// Inlet turbulence.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KEpsilonParams {
    /// Turbulence intensity at the inlets [-].
    pub intensity: f64,
    /// Turbulence length scale at the inlets [m].
    pub length_scale: f64,
}

/// Eddy viscosity the momentum equations use, per cell.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EddyViscosity {
    /// `mu_t` [Pa s].
    pub mu_t: Vec<f64>,
    /// Viscosity that gives the wall shear of the wall function from the
    /// cell's wall-parallel velocity over its wall distance [Pa s] (the
    /// laminar one where the cell has no wall or lies in the sublayer).
    pub mu_wall: Vec<f64>,
}

/// The k-epsilon state.
#[derive(Clone, Debug)]
pub struct KEpsilon {
    pub params: KEpsilonParams,
    pub k: Vec<f64>,
    pub e: Vec<f64>,
    k_old: Vec<f64>,
    e_old: Vec<f64>,
    /// Nearest wall of a cell next to one: (axis of the wall face, distance).
    wall: Vec<Option<(usize, f64)>>,
    /// Scratch: rows of the last assembled equation.
    ap: Vec<f64>,
    nb: Vec<[(u32, f64); 6]>,
    b: Vec<f64>,
    /// Production per unit volume (without `eps`) [W/m^3].
    prod: Vec<f64>,
    /// Scratch: cell-centre velocities, the eddy viscosity the update
    /// starts from, and the wall cells' fixed dissipation (NaN elsewhere).
    vel: Vec<[f64; 3]>,
    mu_t: Vec<f64>,
    e_fixed: Vec<f64>,
    /// Cells at the eddy-viscosity cap at the last update.
    pub capped_cells: usize,
}

const NONE: u32 = u32::MAX;

impl KEpsilon {
    /// A state for `grid`, filled with the inlet turbulence of `u_ref`
    /// (the largest inlet speed) so the eddy viscosity starts finite.
    pub fn new(grid: &GasGrid, params: KEpsilonParams, u_ref: f64) -> KEpsilon {
        let cells = grid.cells();
        let (k0, e0) = inlet_values(params, u_ref.abs().max(1e-3));
        let mut wall = vec![None; cells];
        for (c, w) in wall.iter_mut().enumerate() {
            if !grid.fluid[c] {
                continue;
            }
            let pos = grid.cell_position(c);
            for a in 0..3 {
                let (lo, up) = grid.cell_faces(a, pos);
                for fi in [lo, up] {
                    if grid.faces[a].kind[fi] == FaceKind::Wall {
                        let y = 0.5 * grid.h[a];
                        if w.is_none_or(|(_, d)| y < d) {
                            *w = Some((a, y));
                        }
                    }
                }
            }
        }
        KEpsilon {
            params,
            k: vec![k0; cells],
            e: vec![e0; cells],
            k_old: vec![k0; cells],
            e_old: vec![e0; cells],
            wall,
            ap: vec![0.0; cells],
            nb: vec![[(NONE, 0.0); 6]; cells],
            b: vec![0.0; cells],
            prod: vec![0.0; cells],
            vel: vec![[0.0; 3]; cells],
            mu_t: vec![0.0; cells],
            e_fixed: vec![f64::NAN; cells],
            capped_cells: 0,
        }
    }

    /// Starts a gas step: the current fields become the old ones.
    pub fn begin_step(&mut self) {
        self.k_old.clone_from(&self.k);
        self.e_old.clone_from(&self.e);
    }

    /// One update of `k` and `e` on the solver's current flow (time step
    /// `dt` [s], infinite for a steady solve), then the eddy viscosity and
    /// the wall viscosity in `s.eddy`.
    pub fn update(&mut self, s: &mut GasSolver, dt: f64) {
        let mu = s.params.viscosity;
        let rho = s.params.density;
        let cells = s.grid.cells();
        match &s.eddy {
            Some(ev) => self.mu_t.copy_from_slice(&ev.mu_t),
            None => self.mu_t.iter_mut().for_each(|m| *m = 0.0),
        }
        // Production: interior cells from the resolved strain, wall cells
        // from the wall function. Wall cells' dissipation is fixed.
        for c in 0..cells {
            self.vel[c] = if s.grid.fluid[c] {
                s.cell_velocity(c)
            } else {
                [0.0; 3]
            };
        }
        let c_mu4 = C_MU.powf(0.25);
        self.e_fixed.iter_mut().for_each(|e| *e = f64::NAN);
        for c in 0..cells {
            if !s.grid.fluid[c] {
                self.prod[c] = 0.0;
                continue;
            }
            match self.wall[c] {
                Some((b, y)) => {
                    let kp = self.k[c].max(K_MIN);
                    let u_par = (0..3)
                        .filter(|&a| a != b)
                        .map(|a| self.vel[c][a] * self.vel[c][a])
                        .sum::<f64>()
                        .sqrt();
                    let y_star = rho * c_mu4 * kp.sqrt() * y / mu;
                    let tau = if y_star > Y_STAR_LAMINAR {
                        rho * c_mu4 * kp.sqrt() * KAPPA * u_par / (E_WALL * y_star).ln()
                    } else {
                        mu * u_par / y
                    };
                    self.prod[c] = tau * c_mu4 * kp.sqrt() / (KAPPA * y);
                    self.e_fixed[c] = C_MU.powf(0.75) * kp.powf(1.5) / (KAPPA * y);
                }
                None => {
                    self.prod[c] = self.mu_t[c] * strain_squared(&s.grid, &self.vel, c);
                }
            }
        }
        // k, then e with the new k.
        self.assemble(s, dt, SIGMA_K, true);
        sweep(&s.grid, &self.ap, &self.nb, &self.b, &mut self.k);
        self.k.iter_mut().for_each(|k| *k = k.max(K_MIN));
        self.assemble(s, dt, SIGMA_E, false);
        sweep(&s.grid, &self.ap, &self.nb, &self.b, &mut self.e);
        self.e.iter_mut().for_each(|e| *e = e.max(E_MIN));
        self.refresh_eddy(s);
    }

    /// The eddy viscosity and the wall viscosity of the current `k` and `e`
    /// into `s.eddy` (also after a restore: they are functions of `k`, `e`).
    pub fn refresh_eddy(&mut self, s: &mut GasSolver) {
        let mu = s.params.viscosity;
        let rho = s.params.density;
        let cells = s.grid.cells();
        let c_mu4 = C_MU.powf(0.25);
        let cap = MU_T_MAX_RATIO * mu;
        let mut capped = 0;
        let ev = s.eddy.get_or_insert_with(EddyViscosity::default);
        ev.mu_t.resize(cells, 0.0);
        ev.mu_wall.resize(cells, mu);
        for c in 0..cells {
            if !s.grid.fluid[c] {
                ev.mu_t[c] = 0.0;
                ev.mu_wall[c] = mu;
                continue;
            }
            let m = rho * C_MU * self.k[c] * self.k[c] / self.e[c];
            ev.mu_t[c] = if m > cap {
                capped += 1;
                cap
            } else {
                m
            };
            ev.mu_wall[c] = match self.wall[c] {
                Some((_, y)) => {
                    let y_star = rho * c_mu4 * self.k[c].sqrt() * y / mu;
                    if y_star > Y_STAR_LAMINAR {
                        mu * y_star * KAPPA / (E_WALL * y_star).ln()
                    } else {
                        mu
                    }
                }
                None => mu,
            };
        }
        self.capped_cells = capped;
    }

    /// Assembles the rows of `k` (`is_k`) or `e` into the scratch.
    fn assemble(&mut self, s: &GasSolver, dt: f64, sigma: f64, is_k: bool) {
        let g = &s.grid;
        let mu = s.params.viscosity;
        let rho = s.params.density;
        let vol = g.cell_volume();
        let params = self.params;
        let inlet_phi = |k: usize| {
            let (ki, ei) = inlet_values(params, s.inlet_velocity[k]);
            if is_k { ki } else { ei }
        };
        for c in 0..g.cells() {
            self.nb[c] = [(NONE, 0.0); 6];
            self.ap[c] = 0.0;
            self.b[c] = 0.0;
            if !g.fluid[c] {
                continue;
            }
            if !is_k && !self.e_fixed[c].is_nan() {
                // Wall cell: dissipation from the wall function.
                self.ap[c] = 1.0;
                self.b[c] = self.e_fixed[c];
                continue;
            }
            let eps_c = s.state.eps[c];
            let pos = g.cell_position(c);
            let mut ap = 0.0;
            let mut b = 0.0;
            let mut n = 0;
            for a in 0..3 {
                let area = g.face_area(a);
                let (lo, up) = g.cell_faces(a, pos);
                for (fi, side) in [(lo, -1.0), (up, 1.0)] {
                    let f = g.faces[a].position(fi);
                    let eps_f = s.face_porosity(a, f);
                    let flux = rho * eps_f * s.state.u[a][fi] * area * side; // outward
                    match g.faces[a].kind[fi] {
                        FaceKind::Interior => {
                            let (fl, fu) = g.face_cells(a, f);
                            let other = if side > 0.0 { fu } else { fl };
                            let Some(o) = other else { continue };
                            if o == c || !g.fluid[o] {
                                continue;
                            }
                            let mt = 0.5 * (self.mu_t[c] + self.mu_t[o]);
                            let d = eps_f * (mu + mt / sigma) * area / g.h[a];
                            ap += d + flux.max(0.0);
                            self.nb[c][n] = (o as u32, d + (-flux).max(0.0));
                            n += 1;
                        }
                        FaceKind::Outlet => ap += flux.max(0.0),
                        FaceKind::Inlet(k) => {
                            let d = 2.0 * eps_f * (mu + self.mu_t[c] / sigma) * area / g.h[a];
                            let pin = inlet_phi(k as usize);
                            ap += d + flux.max(0.0);
                            b += (d + (-flux).max(0.0)) * pin;
                        }
                        FaceKind::Wall | FaceKind::Dead => {}
                    }
                }
            }
            if dt.is_finite() {
                let a0 = rho * eps_c * vol / dt;
                ap += a0;
                b += a0 * if is_k { self.k_old[c] } else { self.e_old[c] };
            }
            let ratio = self.e[c] / self.k[c].max(K_MIN);
            let p = eps_c * self.prod[c] * vol;
            if is_k {
                b += p;
                ap += rho * eps_c * ratio * vol;
            } else {
                b += C1 * ratio * p;
                ap += C2 * rho * eps_c * ratio * vol;
            }
            let ap = ap.max(1e-300) / RELAX;
            self.ap[c] = ap;
            let phi_c = if is_k { self.k[c] } else { self.e[c] };
            self.b[c] = b + (1.0 - RELAX) * ap * phi_c;
        }
    }

    /// The state saved in checkpoints.
    pub fn save(&self) -> serde_json::Value {
        serde_json::json!({ "k": self.k, "e": self.e })
    }

    /// Restores `save`'s output.
    pub fn restore(&mut self, v: &serde_json::Value) -> Result<(), String> {
        let get = |key: &str| -> Result<Vec<f64>, String> {
            let x = v
                .get(key)
                .cloned()
                .ok_or_else(|| format!("gas.turbulence: missing '{key}'"))?;
            serde_json::from_value(x).map_err(|e| format!("gas.turbulence: {e}"))
        };
        let (k, e) = (get("k")?, get("e")?);
        if k.len() != self.k.len() || e.len() != self.e.len() {
            return Err("gas.turbulence: the checkpoint's grid differs from the scene's".into());
        }
        self.k = k;
        self.e = e;
        Ok(())
    }
}

/// `k` and `e` of an inflow at speed `u` with the given intensity and
/// length scale.
fn inlet_values(p: KEpsilonParams, u: f64) -> (f64, f64) {
    let k = (1.5 * (p.intensity * u).powi(2)).max(K_MIN);
    let e = (C_MU.powf(0.75) * k.powf(1.5) / p.length_scale).max(E_MIN);
    (k, e)
}

/// `S^2 = 2 S_ij S_ij` at cell `c` from the cell-centre velocities, every
/// derivative by central differences between the neighbouring fluid cells
/// (one-sided next to a wall or mask; zero across a one-cell periodic axis).
fn strain_squared(g: &GasGrid, vel: &[[f64; 3]], c: usize) -> f64 {
    let pos = g.cell_position(c);
    let mut grad = [[0.0; 3]; 3]; // grad[i][j] = d u_i / d x_j
    for j in 0..3 {
        let lo = g
            .shift(j, pos, -1, g.n[j])
            .map(|p| g.cell(p))
            .filter(|&n| g.fluid[n] && n != c);
        let up = g
            .shift(j, pos, 1, g.n[j])
            .map(|p| g.cell(p))
            .filter(|&n| g.fluid[n] && n != c);
        for (i, gi) in grad.iter_mut().enumerate() {
            gi[j] = match (lo, up) {
                (Some(l), Some(u)) => (vel[u][i] - vel[l][i]) / (2.0 * g.h[j]),
                (Some(l), None) => (vel[c][i] - vel[l][i]) / g.h[j],
                (None, Some(u)) => (vel[u][i] - vel[c][i]) / g.h[j],
                (None, None) => 0.0,
            };
        }
    }
    let mut s2 = 0.0;
    for i in 0..3 {
        for j in 0..3 {
            let sij = 0.5 * (grad[i][j] + grad[j][i]);
            s2 += 2.0 * sij * sij;
        }
    }
    s2
}

/// Gauss-Seidel sweeps, forward and backward, over the assembled rows.
fn sweep(g: &GasGrid, ap: &[f64], nb: &[[(u32, f64); 6]], b: &[f64], phi: &mut [f64]) {
    for s in 0..SWEEPS {
        let mut row = |c: usize| {
            if !g.fluid[c] || ap[c] == 0.0 {
                return;
            }
            let mut v = b[c];
            for &(o, a) in &nb[c] {
                if o != NONE {
                    v += a * phi[o as usize];
                }
            }
            phi[c] = v / ap[c];
        };
        if s % 2 == 0 {
            (0..g.cells()).for_each(&mut row);
        } else {
            (0..g.cells()).rev().for_each(&mut row);
        }
    }
}

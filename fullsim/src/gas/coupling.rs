//! Gas-particle coupling: drag on every sphere (free or clump member) from
//! the gas, and its reaction on the gas as a momentum sink.
//!
//! Owns: the per-sphere solid volume (a clump's volume shared among its
//! members in proportion to their own sphere volumes, so overlaps are not
//! counted twice), the porosity and gas velocity seen by each sphere through
//! its stencil, the implicit drag coefficient `beta_p` (Picard, from the
//! last iterate) and the drag force column applied between gas steps.
//! Must not: discretise the gas (see `solver`) or integrate particles.
//!
//! Drag law and coupling come from `hoogoven_core::drag` (Di Felice, Model
//! B by default: the particle force is `F_A / eps` and the particle feels no
//! separate pressure-gradient force; the gas sees `-F`).

use super::grid::GasGrid;
use super::porosity::{Stencils, build_stencils, porosity, solid_volume};
use super::solver::GasSolver;
use crate::Vec3;
use crate::particles::NO_BODY;
use crate::world::World;
use hoogoven_core::drag::{CouplingModel, DragModel, particle_drag_coefficient};

/// Coupling settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CouplingParams {
    pub drag: DragModel,
    pub coupling: CouplingModel,
    /// Porosity clamp [-].
    pub porosity_min: f64,
    /// How a clump's drag is sized.
    pub clump_drag: ClumpDrag,
}

/// How the drag on a clump's member spheres is sized.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ClumpDrag {
    /// Each member feels the drag of a lone sphere of its own diameter (the
    /// issue's "drag on every sphere of every clump"). For the study's
    /// 6-sphere bi-pyramid in a bed at porosity 0.447 this gives Ergun's
    /// gradient at the clump's sphericity (0.70) to within 6 %.
    #[default]
    Members,
    /// The clump feels the drag of its volume-equivalent sphere, shared
    /// among its members in proportion to their solid volumes; each member
    /// still takes its share at its own position and slip. This drops the
    /// shape's drag (about half of Ergun's at sphericity 0.70 for the
    /// bi-pyramid): a way to test how much a result hangs on the coke's
    /// permeability, not a better model.
    Body,
}

impl ClumpDrag {
    /// The scene's and the summary's name of the mode (`gas.clump_drag`).
    pub fn name(self) -> &'static str {
        match self {
            ClumpDrag::Members => "members",
            ClumpDrag::Body => "body",
        }
    }
}

/// Per-sphere coupling data (owned spheres, in the world's current order).
#[derive(Clone, Debug, Default)]
pub struct Coupling {
    /// Solid volume of each sphere [m^3].
    pub volume: Vec<f64>,
    pub stencils: Stencils,
    /// Porosity seen by each sphere [-].
    pub eps: Vec<f64>,
    /// Implicit drag coefficient [kg/s].
    pub beta: Vec<f64>,
    /// Diameter each sphere's drag law is evaluated at [m].
    pub drag_diameter: Vec<f64>,
    /// Fraction of that law's drag each sphere takes [-] (1 for a free
    /// sphere and for `ClumpDrag::Members`).
    pub drag_share: Vec<f64>,
    /// Drag force on each sphere, applied every DEM step until the next gas
    /// step [N].
    pub force: Vec<Vec3>,
    /// Cells whose porosity was clamped at the last mapping.
    pub clamped_cells: usize,
    solid: Vec<f64>,
    pos: Vec<Vec3>,
    cell_u: Vec<[f64; 3]>,
}

impl Coupling {
    /// Solid volume of every owned sphere [m^3]: a free sphere's mass over
    /// its density; a member's share of its body's mass over density,
    /// in proportion to `r^3` among the members.
    pub fn volumes(world: &World, out: &mut Vec<f64>) {
        let p = &world.particles;
        let n = p.owned();
        out.clear();
        out.resize(n, 0.0);
        for (i, v) in out.iter_mut().enumerate() {
            if p.body[i] == NO_BODY {
                let rho = world.materials.materials[p.material[i].0 as usize].density;
                *v = p.mass[i] / rho;
            }
        }
        let b = &world.bodies;
        for body in 0..b.len() {
            let r = b.members(body);
            let mut sum = 0.0;
            for &m in &b.member_particle[r.clone()] {
                let rad = p.radius[m as usize];
                sum += rad * rad * rad;
            }
            if sum <= 0.0 {
                continue;
            }
            let first = b.member_particle[r.start] as usize;
            let rho = world.materials.materials[p.material[first].0 as usize].density;
            let vb = b.mass[body] / rho;
            for &m in &b.member_particle[r] {
                let m = m as usize;
                if m < n {
                    let rad = p.radius[m];
                    out[m] = vb * rad * rad * rad / sum;
                }
            }
        }
    }

    /// Diameter and share of the drag law for every owned sphere (see
    /// `ClumpDrag`), from the solid volumes in `volume`.
    pub fn drag_sizes(
        world: &World,
        mode: ClumpDrag,
        volume: &[f64],
        diameter: &mut Vec<f64>,
        share: &mut Vec<f64>,
    ) {
        let p = &world.particles;
        let n = volume.len();
        diameter.clear();
        diameter.extend((0..n).map(|i| 2.0 * p.radius[i]));
        share.clear();
        share.resize(n, 1.0);
        if mode == ClumpDrag::Members {
            return;
        }
        let b = &world.bodies;
        for body in 0..b.len() {
            let r = b.members(body);
            let vb: f64 = b.member_particle[r.clone()]
                .iter()
                .map(|&m| m as usize)
                .filter(|&m| m < n)
                .map(|m| volume[m])
                .sum();
            if vb <= 0.0 {
                continue;
            }
            let d = (6.0 * vb / std::f64::consts::PI).cbrt();
            for &m in &b.member_particle[r] {
                let m = m as usize;
                if m < n {
                    diameter[m] = d;
                    share[m] = volume[m] / vb;
                }
            }
        }
    }

    /// Maps the spheres onto `grid`: stencils, solid volume, porosity into
    /// `solver.state.eps`, and the porosity each sphere sees. Positions
    /// along periodic axes need not be wrapped.
    pub fn map(&mut self, world: &World, solver: &mut GasSolver, prm: &CouplingParams) {
        Self::volumes(world, &mut self.volume);
        Self::drag_sizes(
            world,
            prm.clump_drag,
            &self.volume,
            &mut self.drag_diameter,
            &mut self.drag_share,
        );
        let n = world.particles.owned();
        self.pos.clear();
        self.pos.extend_from_slice(&world.particles.pos[..n]);
        build_stencils(&solver.grid, &self.pos, &self.volume, &mut self.stencils);
        solid_volume(&solver.grid, &self.stencils, &self.volume, &mut self.solid);
        self.clamped_cells = porosity(
            &solver.grid,
            &self.solid,
            prm.porosity_min,
            &mut solver.state.eps,
        );
        self.eps.clear();
        self.eps.resize(n, 1.0);
        for s in 0..n {
            let mut e = 0.0;
            let mut wsum = 0.0;
            for k in self.stencils.range(s) {
                e += self.stencils.weight[k] * solver.state.eps[self.stencils.cell[k] as usize];
                wsum += self.stencils.weight[k];
            }
            self.eps[s] = if wsum > 0.0 { e / wsum } else { 1.0 };
        }
        self.beta.clear();
        self.beta.resize(n, 0.0);
        self.force.resize(n, Vec3::zeros());
    }

    /// Total solid volume mapped onto cells [m^3].
    pub fn mapped_volume(&self) -> f64 {
        self.solid.iter().sum()
    }

    /// Gas velocity at sphere `s` through its stencil, from the cell
    /// velocities `cell_u` [m/s].
    #[inline]
    pub fn gas_velocity(&self, cell_u: &[[f64; 3]], s: usize) -> Vec3 {
        let mut u = Vec3::zeros();
        for k in self.stencils.range(s) {
            let c = cell_u[self.stencils.cell[k] as usize];
            u += Vec3::from(c) * self.stencils.weight[k];
        }
        u
    }

    /// Interstitial velocity of every cell into `self.cell_u` [m/s].
    fn cache_cell_velocities(&mut self, solver: &GasSolver) {
        self.cell_u.clear();
        self.cell_u
            .extend((0..solver.grid.cells()).map(|c| solver.cell_velocity(c)));
    }

    /// Recomputes every sphere's `beta_p` from the current gas velocity and
    /// writes the cell drag `B`, `Bv` into the solver.
    pub fn update_drag(&mut self, world: &World, solver: &mut GasSolver, prm: &CouplingParams) {
        let p = &world.particles;
        let rho = solver.params.density;
        let mu = solver.params.viscosity;
        let inv_v = 1.0 / solver.grid.cell_volume();
        let cells = solver.grid.cells();
        let mut b = std::mem::take(&mut solver.state.drag_b);
        let mut bv = std::mem::take(&mut solver.state.drag_bv);
        self.cache_cell_velocities(solver);
        b.clear();
        b.resize(cells, 0.0);
        bv.clear();
        bv.resize(cells, [0.0; 3]);
        for s in 0..self.beta.len() {
            if self.stencils.range(s).is_empty() {
                self.beta[s] = 0.0;
                continue;
            }
            let u = self.gas_velocity(&self.cell_u, s);
            let v = p.vel[s];
            let slip = (u - v).norm();
            let beta = particle_drag_coefficient(
                prm.drag,
                prm.coupling,
                rho,
                mu,
                self.eps[s],
                self.drag_diameter[s],
                slip,
            ) * self.drag_share[s];
            self.beta[s] = beta;
            for k in self.stencils.range(s) {
                let c = self.stencils.cell[k] as usize;
                let w = self.stencils.weight[k] * beta * inv_v;
                b[c] += w;
                bv[c][0] += w * v.x;
                bv[c][1] += w * v.y;
                bv[c][2] += w * v.z;
            }
        }
        solver.state.drag_b = b;
        solver.state.drag_bv = bv;
    }

    /// Drag force on every sphere from the current gas velocity and the
    /// `beta_p` of the last update [N]; returns their sum [N].
    pub fn update_forces(&mut self, world: &World, solver: &GasSolver) -> Vec3 {
        let p = &world.particles;
        self.cache_cell_velocities(solver);
        let mut total = Vec3::zeros();
        for s in 0..self.beta.len() {
            let f = if self.stencils.range(s).is_empty() {
                Vec3::zeros()
            } else {
                (self.gas_velocity(&self.cell_u, s) - p.vel[s]) * self.beta[s]
            };
            self.force[s] = f;
            total += f;
        }
        total
    }

    /// Number of owned spheres the columns describe.
    pub fn len(&self) -> usize {
        self.force.len()
    }

    pub fn is_empty(&self) -> bool {
        self.force.is_empty()
    }

    /// The grid-independent part of a restore: the force column.
    pub fn set_forces(&mut self, f: Vec<Vec3>) {
        self.force = f;
    }
}

/// Whether the grid box spans `range` along `axis` (within 1e-9 m).
pub fn spans(grid: &GasGrid, axis: usize, range: (f64, f64)) -> bool {
    (grid.min[axis] - range.0).abs() < 1e-9 && (grid.max[axis] - range.1).abs() < 1e-9
}

//! Observables as an effect: the burden-flow figures of the reference study,
//! sampled during the run and time-averaged over a window.
//!
//! Owns: a grid over (radial coordinate, z) on which particle velocities
//! and ages are averaged, the descent-velocity profile by radius at set
//! heights, the deadman (cells slower than a fraction of the shaft mean
//! descent), the ore share by radius in a band, spin statistics by
//! material, the compressive-force network (per-particle force, its
//! distribution, the mean in a hearth band, wall normal force and stress
//! by height), layer interfaces by radius and their curvature at the wall,
//! and the entry time of every sphere (a column it keeps aligned).
//! Must not: change the world.
//!
//! A particle is a free sphere or a clump (judged by its centre of mass).
//! Its age (residence time so far) is the time since it entered the bed
//! (charging or the start).
//!
//! Compressive force of a particle: the sum of the magnitudes of the normal
//! contact forces on it (all its member spheres, pairs and walls), the
//! quantity EDEM and the reference study colour force networks by. Pair
//! normal forces are the elastic Hertz forces of the pairs touching in the
//! last force pass (from the positions; at rest exactly what the contact
//! carries); wall normal forces are those the walls applied in that pass,
//! every contact (elastic and damping).

use super::{Anomaly, Clock, Effect, Stage, StepContext};
use crate::Vec3;
use crate::contacts::ContactSet;
use crate::effects::cohesive::RadialCoordinate;
use crate::particles::{MaterialId, NO_BODY, permute_column};
use crate::world::World;
use hoogoven_core::contact::hertz::hertz_normal_force;

/// Settings of the observables.
#[derive(Clone, Debug)]
pub struct ObserveSettings {
    pub radial: RadialCoordinate,
    /// Radial extent of the grid [m] (r_min..r_max).
    pub r_min: f64,
    pub r_max: f64,
    pub z_min: f64,
    pub z_max: f64,
    /// Grid cells in r and z.
    pub nr: usize,
    pub nz: usize,
    /// Heights of the descent profiles [m] and the band half-height [m].
    pub profile_heights: Vec<f64>,
    pub band: f64,
    /// Shaft band (z0, z1) whose mean descent speed defines the deadman threshold [m].
    pub shaft: (f64, f64),
    /// Deadman: cells whose mean descent speed is below this fraction of the shaft mean.
    pub deadman_fraction: f64,
    /// Ore material (for the ore share) and the band it is measured in [m].
    pub ore: Option<MaterialId>,
    /// Time averaging starts here [s].
    pub average_from: f64,
    /// Sample every this many steps.
    pub every: u64,
    /// Depth of the slot [m] (to turn counts into areas), or 0 for 3D.
    pub depth: f64,
    /// Hearth band (z0, z1) for the mean compressive force [m].
    pub hearth: Option<(f64, f64)>,
    /// Sides of the slot wall that carry the wall stress (2 for a full
    /// slot, 1 for a half slot), used to turn wall force into stress.
    pub wall_sides: f64,
}

/// Log-spaced bins of the compressive-force distribution: edges at
/// `FORCE_BIN_MIN * 10^(k / FORCE_BINS_PER_DECADE)` [N].
pub const FORCE_BIN_MIN: f64 = 1e-4;
pub const FORCE_BINS_PER_DECADE: usize = 4;
pub const FORCE_BINS: usize = 36;

/// Compressive force of every owned sphere [N]: the sum of the normal force
/// magnitudes of its contacts touching in the last force pass: the elastic
/// force of each pair (from the positions), and the force each wall contact
/// applied. A resting contact carries exactly its elastic force (the dashpot
/// carries nothing at rest).
pub fn sphere_compressive_forces(world: &World, contacts: &ContactSet) -> Vec<f64> {
    let p = &world.particles;
    let owned = p.owned();
    let mut f = vec![0.0; owned];
    let list = &contacts.list;
    let rows = list.rows();
    if rows == p.len() {
        let src = |a: usize| {
            if a < owned {
                a
            } else {
                world.ghost_src[a - owned] as usize
            }
        };
        for a in 0..rows {
            for slot in list.range(a) {
                if contacts.active.get(slot).copied().unwrap_or(0) == 0 {
                    continue;
                }
                let b = list.nbr[slot] as usize;
                let rsum = p.radius[a] + p.radius[b];
                let d = p.pos[b] - p.pos[a];
                let dist = d.norm();
                let overlap = rsum - dist;
                if overlap <= 0.0 || dist <= 0.0 {
                    continue;
                }
                let e = world.materials.pair(p.material[a], p.material[b]).hm.e_star;
                let fnorm = hertz_normal_force(e, p.radius[a] * p.radius[b] / rsum, overlap);
                f[src(a)] += fnorm;
                f[src(b)] += fnorm;
            }
        }
    }
    if rows == p.len() {
        for (i, fi) in f.iter_mut().enumerate() {
            each_wall_force(world, contacts, i, |_, fw, _| *fi += fw);
        }
    }
    f
}

/// Calls `f(wall, force, height)` for every wall contact of owned sphere
/// `i` in the last force pass: the normal force the wall applied through it
/// [N] (elastic and damping, every contact: both faces of a box corner, each
/// segment of a profile the pass kept apart) and the contact's height [m].
fn each_wall_force(
    world: &World,
    contacts: &ContactSet,
    i: usize,
    mut f: impl FnMut(usize, f64, f64),
) {
    let p = &world.particles;
    for k in contacts.wall_range(i) {
        let fw = contacts.wall_normal.get(k).copied().unwrap_or(0.0);
        if fw <= 0.0 {
            continue;
        }
        let prim = contacts.wall_prim[k] as usize;
        let wall = world.walls.prims[prim].wall as usize;
        // The pass's geometry: positions have not moved since it ran.
        let z = world
            .walls
            .contact(prim, &p.pos[i], p.radius[i])
            .map_or(p.pos[i].z, |pc| pc.contact.point.z);
        f(wall, fw, z);
    }
}

/// Normal force the walls applied to the owned spheres, binned by wall and
/// contact height: `bins[wall][iz]` [N].
fn wall_forces_by_height(
    world: &World,
    contacts: &ContactSet,
    z_min: f64,
    z_max: f64,
    nz: usize,
) -> Vec<Vec<f64>> {
    let p = &world.particles;
    let owned = p.owned();
    let nwalls = world.walls.names.len();
    let mut bins = vec![vec![0.0; nz]; nwalls];
    if contacts.list.rows() != p.len() {
        return bins;
    }
    for i in 0..owned {
        each_wall_force(world, contacts, i, |w, fw, z| {
            if w < nwalls && z >= z_min && z < z_max {
                let iz = (((z - z_min) / (z_max - z_min)) * nz as f64) as usize;
                bins[w][iz.min(nz - 1)] += fw;
            }
        });
    }
    bins
}

/// Accumulated samples.
#[derive(Clone, Debug)]
pub struct ObserveEffect {
    pub s: ObserveSettings,
    samples: u64,
    /// Per cell: sum of descent speed (-vz), sum of age, count.
    cell_vz: Vec<f64>,
    cell_age: Vec<f64>,
    cell_n: Vec<f64>,
    cell_ore: Vec<f64>,
    /// Shaft band, each side of the plane x = 0 (x < 0, x >= 0): sum of
    /// descent speed and count, so that a slot's left and right halves can
    /// be told apart where the radial bins fold them together.
    shaft_side: [(f64, f64); 2],
    /// Per material: sum of |omega| and count.
    spin: Vec<(f64, f64)>,
    /// Entry time of every owned sphere [s] (kept aligned with the set).
    entry: Vec<f64>,
    /// Time of the last sample [s] (entry time of spheres inserted next).
    now: f64,
    /// Compressive force distribution: counts per log bin, sum, sum of
    /// squares, count and largest [N].
    force_hist: Vec<f64>,
    force_sum: f64,
    force_sq: f64,
    force_n: f64,
    force_max: f64,
    /// Hearth band: sum and count of particle compressive forces.
    hearth_sum: f64,
    hearth_n: f64,
    /// Wall normal force by wall and height bin, summed over samples [N].
    wall_force: Vec<Vec<f64>>,
    wall_names: Vec<String>,
    /// Layer interfaces of the last sample: per tag, median z by radial bin.
    layers: Vec<(u32, Vec<f64>)>,
}

impl ObserveEffect {
    /// `owned`: spheres already in the bed (entered at t = 0);
    /// `walls`: the scene's wall names.
    pub fn new(s: ObserveSettings, materials: usize, owned: usize, walls: Vec<String>) -> Self {
        let n = s.nr * s.nz;
        let nz = s.nz;
        ObserveEffect {
            s,
            samples: 0,
            cell_vz: vec![0.0; n],
            shaft_side: [(0.0, 0.0); 2],
            cell_age: vec![0.0; n],
            cell_n: vec![0.0; n],
            cell_ore: vec![0.0; n],
            spin: vec![(0.0, 0.0); materials],
            entry: vec![0.0; owned],
            now: 0.0,
            force_hist: vec![0.0; FORCE_BINS],
            force_sum: 0.0,
            force_sq: 0.0,
            force_n: 0.0,
            force_max: 0.0,
            hearth_sum: 0.0,
            hearth_n: 0.0,
            wall_force: vec![vec![0.0; nz]; walls.len()],
            wall_names: walls,
            layers: Vec::new(),
        }
    }

    /// Mean compressive force of particles in the hearth band [N].
    pub fn hearth_mean_force(&self) -> f64 {
        if self.hearth_n > 0.0 {
            self.hearth_sum / self.hearth_n
        } else {
            f64::NAN
        }
    }

    /// Mean compressive force of all particles [N].
    pub fn mean_force(&self) -> f64 {
        if self.force_n > 0.0 {
            self.force_sum / self.force_n
        } else {
            f64::NAN
        }
    }

    /// Layer interfaces of the last sample: per tag, median z of the
    /// layer's particles in each radial bin (NaN where the layer has fewer
    /// than three particles in the bin) [m].
    pub fn layer_profiles(&self) -> &[(u32, Vec<f64>)] {
        &self.layers
    }

    /// Curvature of each layer at the wall: height of the layer in its
    /// outermost occupied radial bin minus its mean height over the bins
    /// it fills [m]; only layers that fill at least 80 % of the bins.
    /// Positive: the layer rises at the wall (held back by wall friction).
    pub fn layer_wall_curvatures(&self) -> Vec<(u32, f64)> {
        let nr = self.s.nr;
        self.layers
            .iter()
            .filter_map(|(tag, z)| {
                let filled: Vec<(usize, f64)> = z
                    .iter()
                    .enumerate()
                    .filter(|(_, v)| v.is_finite())
                    .map(|(k, v)| (k, *v))
                    .collect();
                if (filled.len() as f64) < 0.8 * nr as f64 || filled.len() < 2 {
                    return None;
                }
                let mean = filled.iter().map(|x| x.1).sum::<f64>() / filled.len() as f64;
                let wall = filled.last().map(|x| x.1)?;
                Some((*tag, wall - mean))
            })
            .collect()
    }

    /// Mean absolute wall curvature of the layers [m].
    pub fn mean_wall_curvature(&self) -> f64 {
        let c = self.layer_wall_curvatures();
        if c.is_empty() {
            f64::NAN
        } else {
            c.iter().map(|x| x.1.abs()).sum::<f64>() / c.len() as f64
        }
    }

    /// Age (time since entering the bed) of every owned sphere [s].
    pub fn ages(&self, now: f64) -> Vec<f64> {
        self.entry.iter().map(|e| now - e).collect()
    }

    fn layer_snapshot(&mut self, world: &World) {
        let p = &world.particles;
        let nr = self.s.nr;
        let mut by_tag: std::collections::BTreeMap<u32, Vec<Vec<f64>>> = Default::default();
        for i in 0..p.owned() {
            let b = p.body[i];
            let pos = if b == NO_BODY {
                p.pos[i]
            } else {
                let b = b as usize;
                if !world.bodies.is_first_member(b, i) {
                    continue;
                }
                world.bodies.pos[b]
            };
            if pos.z < self.s.z_min || pos.z >= self.s.z_max {
                continue;
            }
            let Some(ir) = self.radial_bin(self.s.radial.of(&pos)) else {
                continue;
            };
            by_tag
                .entry(p.tag[i])
                .or_insert_with(|| vec![Vec::new(); nr])[ir]
                .push(pos.z);
        }
        self.layers = by_tag
            .into_iter()
            .map(|(tag, mut bins)| {
                let med = bins
                    .iter_mut()
                    .map(|v| {
                        if v.len() < 3 {
                            return f64::NAN;
                        }
                        v.sort_by(f64::total_cmp);
                        let m = v.len() / 2;
                        if v.len() % 2 == 1 {
                            v[m]
                        } else {
                            0.5 * (v[m - 1] + v[m])
                        }
                    })
                    .collect();
                (tag, med)
            })
            .collect();
    }

    fn sample_forces(&mut self, world: &World, contacts: &ContactSet) {
        let p = &world.particles;
        let f = sphere_compressive_forces(world, contacts);
        for i in 0..p.owned() {
            let b = p.body[i];
            let (fi, z) = if b == NO_BODY {
                (f[i], p.pos[i].z)
            } else {
                let b = b as usize;
                let m = world.bodies.members(b);
                if !world.bodies.is_first_member(b, i) {
                    continue;
                }
                let total: f64 = m.map(|k| f[world.bodies.member_particle[k] as usize]).sum();
                (total, world.bodies.pos[b].z)
            };
            self.force_sum += fi;
            self.force_sq += fi * fi;
            self.force_n += 1.0;
            self.force_max = self.force_max.max(fi);
            if fi > 0.0 {
                let k = ((fi / FORCE_BIN_MIN).log10() * FORCE_BINS_PER_DECADE as f64).floor();
                let k = k.clamp(0.0, (FORCE_BINS - 1) as f64) as usize;
                self.force_hist[k] += 1.0;
            }
            if let Some((z0, z1)) = self.s.hearth
                && z >= z0
                && z < z1
            {
                self.hearth_sum += fi;
                self.hearth_n += 1.0;
            }
        }
        let bins = wall_forces_by_height(world, contacts, self.s.z_min, self.s.z_max, self.s.nz);
        for (acc, b) in self.wall_force.iter_mut().zip(bins) {
            for (a, v) in acc.iter_mut().zip(b) {
                *a += v;
            }
        }
    }

    /// Width of a radial bin [m].
    fn dr(&self) -> f64 {
        (self.s.r_max - self.s.r_min) / self.s.nr as f64
    }

    /// Radial bin of radius `r`, or None outside r_min..r_max.
    fn radial_bin(&self, r: f64) -> Option<usize> {
        if !(r >= self.s.r_min && r < self.s.r_max) {
            return None;
        }
        Some((((r - self.s.r_min) / self.dr()) as usize).min(self.s.nr - 1))
    }

    fn cell(&self, p: &Vec3) -> Option<usize> {
        if p.z < self.s.z_min || p.z >= self.s.z_max {
            return None;
        }
        let ir = self.radial_bin(self.s.radial.of(p))?;
        let iz =
            (((p.z - self.s.z_min) / (self.s.z_max - self.s.z_min)) * self.s.nz as f64) as usize;
        Some(iz.min(self.s.nz - 1) * self.s.nr + ir)
    }

    /// Mean descent speed (-vz) per cell [m/s], NaN where never occupied.
    pub fn descent_field(&self) -> Vec<f64> {
        self.cell_vz
            .iter()
            .zip(&self.cell_n)
            .map(|(v, n)| if *n > 0.0 { v / n } else { f64::NAN })
            .collect()
    }

    /// Mean age per cell [s].
    pub fn age_field(&self) -> Vec<f64> {
        self.cell_age
            .iter()
            .zip(&self.cell_n)
            .map(|(v, n)| if *n > 0.0 { v / n } else { f64::NAN })
            .collect()
    }

    fn cell_area(&self) -> f64 {
        let dr = self.dr();
        let dz = (self.s.z_max - self.s.z_min) / self.s.nz as f64;
        dr * dz
    }

    /// Whether cell `c`'s row lies in the shaft band (by its centre height).
    fn in_shaft(&self, c: usize) -> bool {
        let iz = c / self.s.nr;
        let zc =
            self.s.z_min + (iz as f64 + 0.5) * (self.s.z_max - self.s.z_min) / self.s.nz as f64;
        zc >= self.s.shaft.0 && zc <= self.s.shaft.1
    }

    /// Mean descent speed in the shaft band on each side of the plane
    /// x = 0: `[x < 0, x >= 0]` [m/s], NaN for a side never occupied.
    pub fn shaft_descent_by_side(&self) -> [f64; 2] {
        self.shaft_side
            .map(|(v, n)| if n > 0.0 { v / n } else { f64::NAN })
    }

    /// Mean descent speed in the shaft band [m/s].
    pub fn shaft_descent(&self) -> f64 {
        let (mut v, mut n) = (0.0, 0.0);
        for iz in 0..self.s.nz {
            if !self.in_shaft(iz * self.s.nr) {
                continue;
            }
            for ir in 0..self.s.nr {
                let c = iz * self.s.nr + ir;
                v += self.cell_vz[c];
                n += self.cell_n[c];
            }
        }
        if n > 0.0 { v / n } else { f64::NAN }
    }

    /// Deadman: occupied cells below the shaft band whose mean descent is
    /// below `deadman_fraction` of the shaft mean; area in the (r, z) plane
    /// [m^2] (one side of the axis), and its cells.
    pub fn deadman(&self) -> (f64, Vec<bool>) {
        let thr = self.s.deadman_fraction * self.shaft_descent();
        let field = self.descent_field();
        let mut mask = vec![false; field.len()];
        let mut cells = 0usize;
        for iz in 0..self.s.nz {
            let zc =
                self.s.z_min + (iz as f64 + 0.5) * (self.s.z_max - self.s.z_min) / self.s.nz as f64;
            if zc >= self.s.shaft.0 {
                continue;
            }
            for ir in 0..self.s.nr {
                let c = iz * self.s.nr + ir;
                // Sparsely visited cells (walls, voids) do not count.
                if field[c].is_finite()
                    && self.cell_n[c] >= 0.5 * self.samples as f64
                    && field[c] < thr
                {
                    mask[c] = true;
                    cells += 1;
                }
            }
        }
        (cells as f64 * self.cell_area(), mask)
    }

    /// Mean descent speed by radial bin at height `z` [m/s].
    pub fn descent_profile(&self, z: f64) -> Vec<f64> {
        let mut v = vec![0.0; self.s.nr];
        let mut n = vec![0.0; self.s.nr];
        for iz in 0..self.s.nz {
            let zc =
                self.s.z_min + (iz as f64 + 0.5) * (self.s.z_max - self.s.z_min) / self.s.nz as f64;
            if (zc - z).abs() > self.s.band {
                continue;
            }
            for ir in 0..self.s.nr {
                v[ir] += self.cell_vz[iz * self.s.nr + ir];
                n[ir] += self.cell_n[iz * self.s.nr + ir];
            }
        }
        v.iter()
            .zip(&n)
            .map(|(a, b)| if *b > 0.0 { a / b } else { f64::NAN })
            .collect()
    }

    /// Ore (by count of particles) share by radial bin in the shaft band.
    pub fn ore_share(&self) -> Vec<f64> {
        let mut ore = vec![0.0; self.s.nr];
        let mut all = vec![0.0; self.s.nr];
        for iz in 0..self.s.nz {
            let zc =
                self.s.z_min + (iz as f64 + 0.5) * (self.s.z_max - self.s.z_min) / self.s.nz as f64;
            if zc < self.s.shaft.0 || zc > self.s.shaft.1 {
                continue;
            }
            for ir in 0..self.s.nr {
                ore[ir] += self.cell_ore[iz * self.s.nr + ir];
                all[ir] += self.cell_n[iz * self.s.nr + ir];
            }
        }
        ore.iter()
            .zip(&all)
            .map(|(a, b)| if *b > 0.0 { a / b } else { f64::NAN })
            .collect()
    }

    /// Mean |omega| of particles of each material [rad/s].
    pub fn mean_spin(&self) -> Vec<f64> {
        self.spin
            .iter()
            .map(|(s, n)| if *n > 0.0 { s / n } else { f64::NAN })
            .collect()
    }

    pub fn samples(&self) -> u64 {
        self.samples
    }
}

pub(crate) fn finite_or_null(x: f64) -> serde_json::Value {
    if x.is_finite() {
        serde_json::json!(x)
    } else {
        serde_json::Value::Null
    }
}

impl ObserveEffect {
    fn force_report(&self) -> serde_json::Value {
        let mean = self.mean_force();
        let var = if self.force_n > 0.0 {
            (self.force_sq / self.force_n - mean * mean).max(0.0)
        } else {
            f64::NAN
        };
        let edges: Vec<f64> = (0..=FORCE_BINS)
            .map(|k| FORCE_BIN_MIN * 10f64.powf(k as f64 / FORCE_BINS_PER_DECADE as f64))
            .collect();
        let total: f64 = self.force_hist.iter().sum();
        let fraction: Vec<f64> = self
            .force_hist
            .iter()
            .map(|c| if total > 0.0 { c / total } else { 0.0 })
            .collect();
        serde_json::json!({
            "mean_N": finite_or_null(mean),
            "std_N": finite_or_null(var.sqrt()),
            "max_N": self.force_max,
            "histogram_edges_N": edges,
            "histogram_fraction": fraction,
        })
    }

    fn wall_report(&self) -> serde_json::Value {
        let dz = (self.s.z_max - self.s.z_min) / self.s.nz as f64;
        let z: Vec<f64> = (0..self.s.nz)
            .map(|k| self.s.z_min + (k as f64 + 0.5) * dz)
            .collect();
        let per = if self.samples > 0 {
            1.0 / self.samples as f64
        } else {
            0.0
        };
        let walls: Vec<serde_json::Value> = self
            .wall_names
            .iter()
            .zip(&self.wall_force)
            .map(|(name, f)| {
                let force: Vec<f64> = f.iter().map(|v| v * per).collect();
                let stress = if self.s.depth > 0.0 {
                    serde_json::json!(
                        force
                            .iter()
                            .map(|v| v / (dz * self.s.depth * self.s.wall_sides))
                            .collect::<Vec<_>>()
                    )
                } else {
                    serde_json::Value::Null
                };
                serde_json::json!({ "wall": name, "force_N": force, "stress_Pa": stress })
            })
            .collect();
        serde_json::json!({ "z_bins_m": z, "walls": walls })
    }
}

fn nan_to_null(v: &[f64]) -> serde_json::Value {
    serde_json::Value::Array(
        v.iter()
            .map(|x| {
                if x.is_finite() {
                    serde_json::json!(x)
                } else {
                    serde_json::Value::Null
                }
            })
            .collect(),
    )
}

impl Effect for ObserveEffect {
    fn name(&self) -> &'static str {
        "observe"
    }

    fn stages(&self) -> &'static [Stage] {
        &[Stage::EndStep]
    }

    fn order(&self, _stage: Stage) -> i32 {
        // Observe after sources and sinks of the step.
        100
    }

    fn run(&mut self, _stage: Stage, ctx: &mut StepContext) -> Result<(), Anomaly> {
        let w = &*ctx.world;
        let p = &w.particles;
        let t = ctx.clock.time;
        // Entry times: every step would be costly; new ids are seen at the
        // next sample, within `every` steps of their insertion.
        if ctx.clock.step % self.s.every != 0 {
            return Ok(());
        }
        let averaging = t >= self.s.average_from;
        if averaging {
            self.samples += 1;
        }
        self.now = t;
        if !averaging {
            return Ok(());
        }
        for i in 0..p.owned() {
            let b = p.body[i];
            let (pos, vel, omega) = if b == NO_BODY {
                (p.pos[i], p.vel[i], p.omega[i])
            } else {
                let b = b as usize;
                if !w.bodies.is_first_member(b, i) {
                    continue;
                }
                (w.bodies.pos[b], w.bodies.vel[b], w.bodies.omega[b])
            };
            let entry = self.entry.get(i).copied().unwrap_or(t);
            let m = p.material[i].0 as usize;
            self.spin[m].0 += omega.norm();
            self.spin[m].1 += 1.0;
            if let Some(c) = self.cell(&pos) {
                if self.in_shaft(c) {
                    let side = &mut self.shaft_side[usize::from(pos.x >= 0.0)];
                    side.0 -= vel.z;
                    side.1 += 1.0;
                }
                self.cell_vz[c] -= vel.z;
                self.cell_age[c] += t - entry;
                self.cell_n[c] += 1.0;
                if Some(p.material[i]) == self.s.ore {
                    self.cell_ore[c] += 1.0;
                }
            }
        }
        self.sample_forces(w, ctx.contacts);
        self.layer_snapshot(w);
        Ok(())
    }

    fn on_permute(&mut self, order: &[u32]) {
        permute_column(&mut self.entry, order);
    }

    fn on_retain(&mut self, old_to_new: &[u32]) {
        let mut kept = vec![0.0; old_to_new.iter().filter(|&&k| k != u32::MAX).count()];
        for (old, &new) in old_to_new.iter().enumerate() {
            if new != u32::MAX {
                kept[new as usize] = self.entry[old];
            }
        }
        self.entry = kept;
    }

    fn on_insert(&mut self, first: usize, count: usize) {
        debug_assert_eq!(first, self.entry.len());
        self.entry.resize(first + count, self.now);
    }

    fn particle_columns(
        &self,
        world: &World,
        contacts: &ContactSet,
        clock: Clock,
    ) -> Vec<(&'static str, Vec<f64>)> {
        let p = &world.particles;
        let f = sphere_compressive_forces(world, contacts);
        // A clump's members all show the body's total.
        let mut body_f = vec![0.0; world.bodies.len()];
        for i in 0..p.owned() {
            if p.body[i] != NO_BODY {
                body_f[p.body[i] as usize] += f[i];
            }
        }
        let force = (0..p.owned())
            .map(|i| {
                if p.body[i] == NO_BODY {
                    f[i]
                } else {
                    body_f[p.body[i] as usize]
                }
            })
            .collect();
        vec![
            ("residence_time", self.ages(clock.time)),
            ("compressive_force", force),
        ]
    }

    fn report(&self) -> serde_json::Value {
        let (area, _) = self.deadman();
        let dr = self.dr();
        let radii: Vec<f64> = (0..self.s.nr)
            .map(|i| self.s.r_min + (i as f64 + 0.5) * dr)
            .collect();
        let profiles: Vec<serde_json::Value> = self
            .s
            .profile_heights
            .iter()
            .map(|&z| serde_json::json!({ "z_m": z, "descent_m_per_s": nan_to_null(&self.descent_profile(z)) }))
            .collect();
        serde_json::json!({
            "samples": self.samples,
            "average_from_s": self.s.average_from,
            "radius_bins_m": radii,
            "descent_profiles": profiles,
            "shaft_mean_descent_m_per_s": if self.shaft_descent().is_finite() { serde_json::json!(self.shaft_descent()) } else { serde_json::Value::Null },
            "shaft_mean_descent_by_side_m_per_s": nan_to_null(&self.shaft_descent_by_side()),
            "deadman_fraction": self.s.deadman_fraction,
            "deadman_area_m2": area,
            "deadman_volume_m3": if self.s.depth > 0.0 { serde_json::json!(area * self.s.depth) } else { serde_json::Value::Null },
            "ore_share_by_radius": nan_to_null(&self.ore_share()),
            "mean_spin_rad_per_s_by_material": nan_to_null(&self.mean_spin()),
            "grid": { "nr": self.s.nr, "nz": self.s.nz, "r_min_m": self.s.r_min, "r_max_m": self.s.r_max, "z_min_m": self.s.z_min, "z_max_m": self.s.z_max },
            "descent_field_m_per_s": nan_to_null(&self.descent_field()),
            "age_field_s": nan_to_null(&self.age_field()),
            "compressive_force": self.force_report(),
            "hearth_mean_compressive_force_N": finite_or_null(self.hearth_mean_force()),
            "wall_normal_force": self.wall_report(),
            "layers": self.layers.iter().map(|(t, z)| serde_json::json!({ "tag": t, "z_by_radius_m": nan_to_null(z) })).collect::<Vec<_>>(),
            "layer_wall_curvature_m": self.layer_wall_curvatures().iter().map(|(t, c)| serde_json::json!({ "tag": t, "curvature_m": c })).collect::<Vec<_>>(),
            "mean_layer_wall_curvature_m": finite_or_null(self.mean_wall_curvature()),
        })
    }

    fn save(&self) -> serde_json::Value {
        serde_json::json!({
            "samples": self.samples, "vz": self.cell_vz, "age": self.cell_age, "n": self.cell_n,
            "ore": self.cell_ore, "shaft_side": self.shaft_side, "spin": self.spin, "entry": self.entry, "now": self.now,
            "force_hist": self.force_hist,
            "force": [self.force_sum, self.force_sq, self.force_n, self.force_max],
            "hearth": [self.hearth_sum, self.hearth_n],
            "wall_force": self.wall_force, "layers": self.layers,
        })
    }

    fn restore(&mut self, s: &serde_json::Value) -> Result<(), String> {
        let get = |k: &str| s.get(k).cloned().ok_or_else(|| format!("missing '{k}'"));
        let e = |x: serde_json::Error| x.to_string();
        self.samples = serde_json::from_value(get("samples")?).map_err(e)?;
        self.cell_vz = serde_json::from_value(get("vz")?).map_err(e)?;
        self.cell_age = serde_json::from_value(get("age")?).map_err(e)?;
        self.cell_n = serde_json::from_value(get("n")?).map_err(e)?;
        self.cell_ore = serde_json::from_value(get("ore")?).map_err(e)?;
        // Absent in checkpoints written before it: those sides start empty.
        self.shaft_side = match s.get("shaft_side") {
            Some(v) => serde_json::from_value(v.clone()).map_err(e)?,
            None => [(0.0, 0.0); 2],
        };
        self.spin = serde_json::from_value(get("spin")?).map_err(e)?;
        self.entry = serde_json::from_value(get("entry")?).map_err(e)?;
        self.now = serde_json::from_value(get("now")?).map_err(e)?;
        self.force_hist = serde_json::from_value(get("force_hist")?).map_err(e)?;
        let f: [f64; 4] = serde_json::from_value(get("force")?).map_err(e)?;
        [self.force_sum, self.force_sq, self.force_n, self.force_max] = f;
        let h: [f64; 2] = serde_json::from_value(get("hearth")?).map_err(e)?;
        [self.hearth_sum, self.hearth_n] = h;
        self.wall_force = serde_json::from_value(get("wall_force")?).map_err(e)?;
        let layers: Vec<(u32, Vec<Option<f64>>)> =
            serde_json::from_value(get("layers")?).map_err(e)?;
        self.layers = layers
            .into_iter()
            .map(|(t, z)| (t, z.into_iter().map(|v| v.unwrap_or(f64::NAN)).collect()))
            .collect();
        if self.cell_n.len() != self.s.nr * self.s.nz {
            return Err("grid size differs from the scene's".into());
        }
        Ok(())
    }
}

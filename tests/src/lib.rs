//! Shared helpers of the cross-crate tests (scenes built in code, tolerances).
//!
//! Owns: building a scene from TOML text, re-assembling a simulation with
//! extra test-side effects (a pour source written against the public
//! `Effect` trait), and measurements of a bed (packing fraction of a slab,
//! surface height profile, line fits). Must not: change the physics of the
//! engine; the source only adds spheres.

use hoogoven_fullsim::Vec3;
use hoogoven_fullsim::effects::periodic::PeriodicEffect;
use hoogoven_fullsim::effects::{Anomaly, Effect, Stage, StepContext};
use hoogoven_fullsim::particles::{MaterialId, NO_BODY, SphereInit};
use hoogoven_fullsim::rng::Pcg32;
use hoogoven_fullsim::scene::{BuiltScene, SceneFile, build_scene, parse_scene};
use hoogoven_fullsim::sim::Simulation;
use hoogoven_fullsim::walls::WallSet;
use hoogoven_fullsim::world::World;
use std::f64::consts::PI;
use std::path::Path;

/// Builds the reduced scene file `scenes/reduced/NAME` as it is (no edits),
/// on one thread; panics with the scene error (tests only).
pub fn load_reduced(name: &str) -> BuiltScene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join("scenes")
        .join("reduced")
        .join(name);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
    let file = path.display().to_string();
    let spec = parse_scene(&text, &file).unwrap_or_else(|e| panic!("{e}"));
    build_scene(spec, &file, path.parent().unwrap(), Some(1)).unwrap_or_else(|e| panic!("{e}"))
}

/// What a furnace scene run to its end reports: the observables and the
/// mass and volume books the cold-flow findings are checked with.
pub struct FurnaceOutcome {
    /// `observables.observe` of the run.
    pub observe: serde_json::Value,
    /// Relative error of initial + charged - removed against the bed mass.
    pub mass_error: f64,
    /// Solid volume the sinks removed [m^3].
    pub removed_volume: f64,
    /// Volume the rate-controlled sinks are set to draw, the sum of rate x
    /// (end - start) [m^3] (outlets without a rate count 0).
    pub intended_volume: f64,
    /// The scene as run (material order of the per-material statistics,
    /// charging, templates).
    pub spec: SceneFile,
}

impl FurnaceOutcome {
    /// Asserts the run's books: the mass balance closes to 1e-9 and the
    /// rate sinks drew their set volume (a hung bed draws less). Rate sinks
    /// remove whole particles within their budget: a few particles (one
    /// clump is 0.3 % of Case Ib's draw) short of the set volume.
    pub fn assert_books(&self, name: &str) {
        assert!(
            self.mass_error < 1e-9,
            "{name}: mass balance off by {:e} (relative)",
            self.mass_error
        );
        assert!(
            self.removed_volume > 0.98 * self.intended_volume,
            "{name}: the outlets removed {:.5} m3 of the {:.5} m3 they draw (the bed hung)",
            self.removed_volume,
            self.intended_volume
        );
    }
}

/// Runs the reduced scene `scenes/reduced/NAME` on one thread to its end,
/// or to `until` seconds; panics on an anomaly (tests only).
pub fn run_reduced_furnace(name: &str, until: Option<f64>) -> FurnaceOutcome {
    let mut b = load_reduced(name);
    let steps = until.map_or(b.steps, |t| (t / b.sim.settings.dt).round() as u64);
    let end = steps as f64 * b.sim.settings.dt;
    let intended_volume = b
        .spec
        .sinks
        .iter()
        .map(|s| s.rate.unwrap_or(0.0) * (end - s.start).max(0.0))
        .sum();
    b.sim
        .run_steps(steps)
        .unwrap_or_else(|a| panic!("{name}: anomaly {a:?}"));
    let sim = &b.sim;
    let report = |effect: &str| {
        sim.effects()
            .iter()
            .find(|e| e.name() == effect)
            .map(|e| e.report())
            .unwrap_or_else(|| panic!("{name}: no {effect} effect"))
    };
    let removed_volume = report("sinks")
        .as_array()
        .expect("sink list")
        .iter()
        .map(|s| obs_num(s, "removed_volume_m3"))
        .sum();
    let mb = &sim.world.mass_balance;
    let removed =
        mb.removed_outlet + mb.removed_raceway + mb.removed_cohesive + mb.removed_out_of_domain;
    let bed = sim.world.total_mass();
    let observe = report("observe");
    let mass_error = (mb.initial + mb.charged - removed - bed).abs() / bed;
    FurnaceOutcome {
        observe,
        mass_error,
        removed_volume,
        intended_volume,
        spec: b.spec,
    }
}

/// A number of a JSON report; panics naming the key when missing or null.
pub fn obs_num(v: &serde_json::Value, key: &str) -> f64 {
    v.get(key)
        .and_then(serde_json::Value::as_f64)
        .unwrap_or_else(|| panic!("observable {key} missing or null in {v}"))
}

/// Parses and builds a scene given as TOML text; panics with the scene
/// error (tests only).
pub fn build(text: &str, name: &str) -> BuiltScene {
    let spec = parse_scene(text, name).unwrap_or_else(|e| panic!("{name}: {e}"));
    build_scene(spec, name, Path::new("."), None).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Re-assembles the simulation of `b` with its periodic boundaries followed
/// by `extra`. The world, the settings and the step are those of the built
/// scene; a scene that enables any other effect (clumps, sinks, ...) is
/// refused rather than silently losing it.
pub fn with_effects(b: &mut BuiltScene, extra: Vec<Box<dyn Effect>>) -> Simulation {
    let other: Vec<&str> = b
        .sim
        .effect_names()
        .into_iter()
        .filter(|n| *n != "periodic")
        .collect();
    assert!(
        other.is_empty(),
        "with_effects: cannot carry the scene's effects {other:?}"
    );
    let settings = b.sim.settings.clone();
    let placeholder = World::new(
        b.sim.world.materials.clone(),
        WallSet::default(),
        Vec3::zeros(),
        b.sim.world.max_radius,
    );
    let world = std::mem::replace(&mut b.sim.world, placeholder);
    let mut effects: Vec<Box<dyn Effect>> = Vec::new();
    if world.periodic() {
        effects.push(Box::new(PeriodicEffect::new(
            2.0 * world.max_radius + settings.skin,
        )));
    }
    effects.extend(extra);
    Simulation::new(world, settings, effects).expect("simulation")
}

/// Advances the simulation by `seconds` of simulated time (rounded to steps).
pub fn run_for(sim: &mut Simulation, seconds: f64) {
    let n = (seconds / sim.settings.dt).round() as u64;
    if let Err(a) = sim.run_steps(n) {
        panic!("anomaly at t = {:.4} s: {} {}", a.time, a.kind, a.detail);
    }
}

/// Pours spheres: every `interval` [s] (checked at list rebuilds, when no
/// ghost exists) it adds up to `batch` spheres of one size at random,
/// non-overlapping places in the box `[lo, hi]`, moving at `velocity`.
pub struct PourSource {
    pub lo: Vec3,
    pub hi: Vec3,
    pub radius: f64,
    pub density: f64,
    pub material: MaterialId,
    pub velocity: Vec3,
    pub batch: usize,
    pub interval: f64,
    /// Spheres still to pour.
    pub remaining: usize,
    pub next_time: f64,
    pub rng: Pcg32,
    /// Keep the inlet `clearance` [m] above the bed: the box is shifted
    /// vertically so that its bottom sits that far above the highest resting
    /// sphere (speed below 0.05 m/s) seen so far in the inlet's x range (a
    /// funnel raised as the heap grows). `None`: fixed box.
    pub clearance: Option<f64>,
    /// Highest resting sphere top seen under the inlet [m].
    pub bed_top: f64,
}

impl Effect for PourSource {
    fn name(&self) -> &'static str {
        "test_pour_source"
    }

    fn stages(&self) -> &'static [Stage] {
        // PreRebuild: ghosts are cleared and periodic wrapping has run (the
        // periodic effect is registered first), so pushing owned spheres is
        // safe; the lists are built right after.
        &[Stage::PreRebuild]
    }

    fn run(&mut self, _stage: Stage, ctx: &mut StepContext) -> Result<(), Anomaly> {
        if self.remaining == 0 || ctx.clock.time < self.next_time {
            return Ok(());
        }
        self.next_time = ctx.clock.time + self.interval;
        let w = &mut *ctx.world;
        let r = self.radius;
        let p = &w.particles;
        let (mut lo, mut hi) = (self.lo, self.hi);
        if let Some(gap) = self.clearance {
            self.bed_top = (0..p.owned())
                .filter(|&i| p.pos[i].x > lo.x && p.pos[i].x < hi.x && p.vel[i].norm() < 0.05)
                .map(|i| p.pos[i].z + p.radius[i])
                .fold(self.bed_top, f64::max);
            let shift = self.bed_top + gap - lo.z;
            lo.z += shift;
            hi.z += shift;
        }
        // Spheres already in (or near) the inlet box.
        let near: Vec<(Vec3, f64)> = (0..p.owned())
            .filter(|&i| p.pos[i].z > lo.z - 3.0 * r)
            .map(|i| (p.pos[i], p.radius[i]))
            .collect();
        let mut placed: Vec<Vec3> = Vec::new();
        let mut tries = 0;
        while placed.len() < self.batch.min(self.remaining) && tries < 50 * self.batch {
            tries += 1;
            let c = Vec3::new(
                self.rng.range(lo.x + r, hi.x - r),
                self.rng.range(lo.y + r, hi.y - r),
                self.rng.range(lo.z + r, hi.z - r),
            );
            let clear = near
                .iter()
                .all(|(q, rq)| (q - c).norm() > rq + r + 0.05 * r)
                && placed.iter().all(|q| (q - c).norm() > 2.1 * r);
            if clear {
                placed.push(c);
            }
        }
        for c in placed {
            w.add_sphere(SphereInit {
                pos: c,
                vel: self.velocity,
                omega: Vec3::zeros(),
                radius: r,
                mass: self.density * 4.0 / 3.0 * PI * r * r * r,
                material: self.material,
                body: NO_BODY,
                tag: 0,
            });
            self.remaining -= 1;
        }
        Ok(())
    }
}

/// Volume of the part of a sphere (centre height `zc`, radius `r`) between
/// the heights `z0 < z1` [m^3].
pub fn sphere_slab_volume(zc: f64, r: f64, z0: f64, z1: f64) -> f64 {
    // Volume of the sphere below height z: pi (r h^2 - h^3/3), h = clamp(z - zc + r).
    let below = |z: f64| {
        let h = (z - zc + r).clamp(0.0, 2.0 * r);
        PI * (r * h * h - h * h * h / 3.0)
    };
    below(z1) - below(z0)
}

/// Solid fraction of the slab `z0 < z < z1` of a bed whose horizontal cross
/// section has area `area` [m^2] (periodic or walled on every side).
pub fn slab_packing_fraction(world: &World, area: f64, z0: f64, z1: f64) -> f64 {
    let p = &world.particles;
    let solid: f64 = (0..p.owned())
        .map(|i| sphere_slab_volume(p.pos[i].z, p.radius[i], z0, z1))
        .sum();
    solid / (area * (z1 - z0))
}

/// Least-squares line `y = a + b x`; returns (a, b).
pub fn fit_line(pts: &[(f64, f64)]) -> (f64, f64) {
    let n = pts.len() as f64;
    let (sx, sy) = pts
        .iter()
        .fold((0.0, 0.0), |(a, b), &(x, y)| (a + x, b + y));
    let (mx, my) = (sx / n, sy / n);
    let (sxy, sxx) = pts.iter().fold((0.0, 0.0), |(a, b), &(x, y)| {
        (a + (x - mx) * (y - my), b + (x - mx) * (x - mx))
    });
    let b = sxy / sxx;
    (my - b * mx, b)
}

/// Height of the resting surface in bins of `width` along x over `[x0,
/// x1)`: each bin is split into cells of `width` along y over `[y0, y1)`, a
/// cell's height is the highest top `z + r` of a sphere slower than
/// `max_speed` [m/s] centred in it (spheres still falling or rolling are left
/// out), and the bin's height is the mean over its non-empty cells (`None`
/// when all are empty).
pub fn surface_profile(
    world: &World,
    (x0, x1): (f64, f64),
    (y0, y1): (f64, f64),
    width: f64,
    max_speed: f64,
) -> Vec<(f64, Option<f64>)> {
    let nx = ((x1 - x0) / width).round() as usize;
    let ny = (((y1 - y0) / width).round() as usize).max(1);
    let mut top: Vec<Option<f64>> = vec![None; nx * ny];
    let p = &world.particles;
    for i in 0..p.owned() {
        let (x, y) = (p.pos[i].x, p.pos[i].y);
        if x < x0 || x >= x1 || y < y0 || y >= y1 || p.vel[i].norm() > max_speed {
            continue;
        }
        let kx = (((x - x0) / width) as usize).min(nx - 1);
        let ky = (((y - y0) / width) as usize).min(ny - 1);
        let z = p.pos[i].z + p.radius[i];
        let t = &mut top[kx * ny + ky];
        *t = Some(t.map_or(z, |t: f64| t.max(z)));
    }
    (0..nx)
        .map(|kx| {
            let cells: Vec<f64> = top[kx * ny..(kx + 1) * ny]
                .iter()
                .flatten()
                .copied()
                .collect();
            let mean = (!cells.is_empty()).then(|| cells.iter().sum::<f64>() / cells.len() as f64);
            (x0 + (kx as f64 + 0.5) * width, mean)
        })
        .collect()
}

/// Energies of a world [J]: kinetic (translation and rotation; clumps as
/// rigid bodies) and potential in the world's gravity, measured from the
/// plane through the origin normal to gravity.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Energies {
    pub kinetic: f64,
    pub potential: f64,
}

/// Kinetic and potential energy of every owned sphere and body.
pub fn energies(world: &World) -> Energies {
    let p = &world.particles;
    let g = world.gravity;
    let mut e = Energies::default();
    for i in 0..p.owned() {
        if p.body[i] != NO_BODY {
            continue;
        }
        let m = p.mass[i];
        let inertia = 0.4 * m * p.radius[i] * p.radius[i];
        e.kinetic += 0.5 * m * p.vel[i].norm_squared() + 0.5 * inertia * p.omega[i].norm_squared();
        e.potential -= m * g.dot(&p.pos[i]);
    }
    let b = &world.bodies;
    for k in 0..b.len() {
        e.kinetic += b.kinetic_energy(k);
        e.potential -= b.mass[k] * g.dot(&b.pos[k]);
    }
    e
}

/// Largest speed of an owned sphere [m/s].
pub fn max_speed(world: &World) -> f64 {
    let p = &world.particles;
    (0..p.owned()).map(|i| p.vel[i].norm()).fold(0.0, f64::max)
}

/// Whether every kinematic column of every owned sphere and body is finite.
pub fn all_finite(world: &World) -> bool {
    let p = &world.particles;
    let v3 = |v: &Vec3| v.iter().all(|c| c.is_finite());
    (0..p.owned()).all(|i| v3(&p.pos[i]) && v3(&p.vel[i]) && v3(&p.omega[i]))
        && (0..world.bodies.len()).all(|k| {
            v3(&world.bodies.pos[k])
                && v3(&world.bodies.vel[k])
                && v3(&world.bodies.ang_mom[k])
                && world.bodies.quat[k]
                    .quaternion()
                    .coords
                    .iter()
                    .all(|c| c.is_finite())
        })
}

/// What a stability run saw, step by step.
#[derive(Clone, Debug, Default)]
pub struct Watch {
    /// Total energy (kinetic + potential + elastic normal) at the start [J].
    pub total_start: f64,
    /// Largest total energy seen [J].
    pub total_max: f64,
    /// Total energy at the end [J].
    pub total_end: f64,
    /// Largest kinetic energy seen [J].
    pub kinetic_max: f64,
    /// Kinetic energy at the end [J].
    pub kinetic_end: f64,
    /// Largest overlap / smaller radius over every contact and step [-].
    pub overlap_max: f64,
    /// Largest sphere speed seen [m/s].
    pub speed_max: f64,
    /// Largest | |q| - 1 | of a clump seen [-].
    pub quat_error_max: f64,
    /// Whether everything stayed finite.
    pub finite: bool,
    pub steps: u64,
}

/// Runs `steps` steps and watches energies, overlap, speed, |q| and
/// finiteness after every step (`check_every` steps for the speed and the
/// finiteness, which cost a pass over the spheres); `each` sees the
/// simulation after every step. Returns the anomaly that stopped the run,
/// if any, with what was seen until then.
pub fn watch(
    sim: &mut Simulation,
    steps: u64,
    check_every: u64,
    mut each: impl FnMut(&Simulation),
) -> (Watch, Option<hoogoven_fullsim::effects::Anomaly>) {
    let total = |sim: &Simulation| {
        let e = energies(&sim.world);
        let st = sim.stats();
        (
            e.kinetic + e.potential + st.elastic_energy,
            e.kinetic,
            st.max_overlap_ratio,
        )
    };
    let (t0, k0, _) = total(sim);
    let mut w = Watch {
        total_start: t0,
        total_max: t0,
        total_end: t0,
        kinetic_max: k0,
        kinetic_end: k0,
        finite: all_finite(&sim.world),
        ..Default::default()
    };
    for s in 0..steps {
        if let Err(a) = sim.run_steps(1) {
            w.finite &= all_finite(&sim.world);
            return (w, Some(a));
        }
        w.steps += 1;
        let (t, k, overlap) = total(sim);
        w.total_max = w.total_max.max(t);
        w.total_end = t;
        w.kinetic_max = w.kinetic_max.max(k);
        w.kinetic_end = k;
        w.overlap_max = w.overlap_max.max(overlap);
        let b = &sim.world.bodies;
        for q in &b.quat {
            w.quat_error_max = w.quat_error_max.max((q.quaternion().norm() - 1.0).abs());
        }
        if (s + 1) % check_every.max(1) == 0 || s + 1 == steps {
            w.speed_max = w.speed_max.max(max_speed(&sim.world));
            w.finite &= all_finite(&sim.world) && t.is_finite();
        }
        each(sim);
    }
    (w, None)
}

//! Stability suite of issue 7: the hard cases that break DEM codes, each a
//! small scene built from TOML text, run at the builder's step (or the
//! largest step the builder accepts), and checked against physical bounds,
//! never against this code's own output:
//!
//! - nothing becomes NaN or infinite;
//! - the total energy (kinetic + potential + elastic normal springs) never
//!   rises above its start by more than a stated tolerance (a closed elastic
//!   system keeps it within a stated band; removal of particles and damping
//!   only take energy away);
//! - no sphere moves faster than the energy available allows (free fall
//!   from the top of the scene, or all the stored elastic energy in the
//!   lightest sphere);
//! - overlaps stay below the Hertz overlap of the hardest impact the scene
//!   can produce;
//! - the anomaly report fires, naming the sphere, when a limit is crossed.
//!
//! Cases: restitution 1e-4 and 0.99 in dense beds; a closed elastic gas of
//! spheres; shear modulus 1e9 Pa at the largest allowed step; a step above
//! the stable limit refused with the numbers; insertion with initial
//! overlaps; pellets shrinking and vanishing inside a compressed bed
//! (cohesive zone); elongated clumps spinning fast (|q| = 1 to 1e-12);
//! clumps straddling periodic faces; a jammed bed over a raceway sink that
//! keeps removing coke; Di Felice drag as Re -> 0.
//!
//! Issue 7 regressions found while building the suite are named
//! `issue7_...` with their story in the header of the test.
//!
//! Every scene runs on one thread with a fixed seed, so the figures printed
//! (`--nocapture`) are reproducible.

use hoogoven_core::contact::{
    effective_youngs_modulus, hertz_contact_time, hertz_max_overlap, rayleigh_time, youngs_modulus,
};
use hoogoven_fullsim::Vec3;
use hoogoven_fullsim::particles::{MaterialId, NO_BODY, SphereInit};
use hoogoven_fullsim::rng::Pcg32;
use hoogoven_fullsim::scene::{build_scene, parse_scene};
use hoogoven_tests::*;
use std::f64::consts::PI;
use std::path::Path;
use std::time::Instant;

const DENSITY: f64 = 2500.0;
const POISSON: f64 = 0.25;
const G: f64 = 9.81;
/// Sphere diameter of most scenes [m].
const D: f64 = 0.01;

fn material(name: &str, density: f64, shear: f64) -> String {
    format!(
        r#"
[[materials]]
name = "{name}"
density = {density}
shear_modulus = {shear:e}
poisson = {POISSON}
"#
    )
}

fn interaction(e: f64, mu_s: f64, mu_r: f64) -> String {
    format!(
        r#"
[[interactions]]
between = ["*", "*"]
restitution = {e}
static_friction = {mu_s}
rolling_friction = {mu_r}
"#
    )
}

fn e_star_self(shear: f64) -> f64 {
    let e = youngs_modulus(shear, POISSON);
    effective_youngs_modulus(e, POISSON, e, POISSON)
}

fn sphere_mass(d: f64, density: f64) -> f64 {
    density * PI / 6.0 * d * d * d
}

/// Hertz overlap of a sphere of diameter `d` hitting a wall (m* = m,
/// R* = R: the stiffest and heaviest case) at `speed`, over its radius.
fn wall_impact_overlap_ratio(d: f64, density: f64, shear: f64, speed: f64) -> f64 {
    let r = 0.5 * d;
    hertz_max_overlap(sphere_mass(d, density), r, e_star_self(shear), speed) / r
}

/// A bed of `count` spheres (d = 10 mm) on a floor, periodic in x and y
/// over `width`, inserted on a lattice from z = 0 up; `extra` is appended.
fn bed_scene(count: usize, width: f64, shear: f64, e: f64, run: &str, extra: &str) -> String {
    let top = 0.6 * count as f64 * D * D * D / (width * width) * 2.0 + 3.0 * D;
    format!(
        r#"
[scene]
name = "bed"
seed = 7
[run]
steps = 1
threads = 1
{run}
[contact]
rolling = "epsd"
{m}
{i}
[[templates]]
name = "ball"
material = "m"
diameter = {D}
[[walls]]
name = "floor"
kind = "plane"
material = "m"
point = [0, 0, 0]
normal = [0, 0, 1]
[periodic]
x = [0, {width}]
y = [0, {width}]
[[insert]]
template = "ball"
method = "lattice"
count = {count}
min = [0, 0, 0.0005]
max = [{width}, {width}, {top}]
{extra}
"#,
        m = material("m", DENSITY, shear),
        i = interaction(e, 0.5, 0.05),
    )
}

/// Top of the highest sphere [m].
fn bed_top(sim: &hoogoven_fullsim::sim::Simulation) -> f64 {
    let p = &sim.world.particles;
    (0..p.owned())
        .map(|i| p.pos[i].z + p.radius[i])
        .fold(f64::NEG_INFINITY, f64::max)
}

fn report(name: &str, w: &Watch, t0: Instant) {
    eprintln!(
        "{name}: {} steps, total energy start {:.4e} max {:.4e} end {:.4e} J, kinetic max {:.3e} end {:.3e} J, overlap max {:.3e}, speed max {:.3} m/s, |q|-1 max {:.1e}, {:.1} s",
        w.steps,
        w.total_start,
        w.total_max,
        w.total_end,
        w.kinetic_max,
        w.kinetic_end,
        w.overlap_max,
        w.speed_max,
        w.quat_error_max,
        t0.elapsed().as_secs_f64()
    );
}

// ------------------------------------------------------------ dense beds

/// A bed of 400 spheres poured from a lattice settles, at e = 1e-4 (the
/// dashpot near critical: where an explicit dashpot goes unstable) and at
/// e = 0.99 (hardly any dissipation: where beds never settle), at the
/// builder's step. Bounds: total energy never above its start by more than
/// 0.1 % of the potential energy of the pour (it can only fall: gravity and
/// elastic springs are conservative, the rest dissipates); speed below free
/// fall from the top of the lattice; overlap below the Hertz overlap of a
/// wall impact at twice the free-fall speed. At e = 1e-4 the bed is at rest
/// at the end (kinetic energy below 1e-4 of the potential energy released).
#[test]
fn dense_bed_restitution_extremes() {
    for e in [1e-4, 0.99] {
        let t0 = Instant::now();
        let text = bed_scene(400, 0.07, 1e7, e, "", "");
        let mut b = build(&text, "bed.toml");
        let top = bed_top(&b.sim);
        let v_ff = (2.0 * G * top).sqrt();
        let steps = (0.5 / b.sim.settings.dt).round() as u64;
        let (w, anomaly) = watch(&mut b.sim, steps, 50, |_| {});
        report(&format!("bed e = {e}"), &w, t0);
        assert!(anomaly.is_none(), "e = {e}: anomaly {anomaly:?}");
        assert!(w.finite, "e = {e}: non-finite state");
        let pe = w.total_start;
        assert!(
            w.total_max <= w.total_start + 1e-3 * pe,
            "e = {e}: energy rose from {:.6e} to {:.6e} J",
            w.total_start,
            w.total_max
        );
        assert!(
            w.speed_max <= v_ff,
            "e = {e}: speed {:.3} m/s above free fall {v_ff:.3} m/s",
            w.speed_max
        );
        let bound = wall_impact_overlap_ratio(D, DENSITY, 1e7, 2.0 * v_ff);
        assert!(
            w.overlap_max <= bound,
            "e = {e}: overlap {:.3e} above the impact bound {bound:.3e}",
            w.overlap_max
        );
        if e < 0.01 {
            let released = w.total_start - w.total_end;
            assert!(
                w.kinetic_end <= 1e-4 * released,
                "e = {e}: still moving, kinetic {:.3e} J of {released:.3e} J released",
                w.kinetic_end
            );
        }
    }
}

/// A closed elastic system: 300 spheres in a box periodic on every axis, no
/// gravity, e = 1, no friction, random velocities of 1 m/s (zero mean).
/// Total energy (kinetic + elastic) stays within 0.5 % of its start at
/// every step (velocity Verlet is symplectic: no drift, only a bounded
/// fluctuation at collisions), momentum stays zero to 1e-12 of m v.
#[test]
fn closed_elastic_gas_keeps_its_energy() {
    let t0 = Instant::now();
    let l = 0.08;
    let text = format!(
        r#"
gravity = [0, 0, 0]
[scene]
name = "gas"
seed = 11
[run]
steps = 1
threads = 1
impact_speed = 3.0
[contact]
rolling = "none"
{m}
{i}
[[templates]]
name = "ball"
material = "m"
diameter = {D}
[periodic]
x = [0, {l}]
y = [0, {l}]
z = [0, {l}]
[[insert]]
template = "ball"
method = "lattice"
count = 300
min = [0, 0, 0]
max = [{l}, {l}, {l}]
"#,
        m = material("m", DENSITY, 1e7),
        i = interaction(1.0, 0.0, 0.0),
    );
    let mut b = build(&text, "gas.toml");
    let mut rng = Pcg32::new(5, 1);
    let p = &mut b.sim.world.particles;
    let n = p.owned();
    let mut mean = Vec3::zeros();
    for i in 0..n {
        let v = Vec3::new(
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
            rng.range(-1.0, 1.0),
        );
        p.vel[i] = v.normalize();
        mean += p.vel[i] / n as f64;
    }
    for i in 0..n {
        p.vel[i] -= mean;
    }
    let m_v = sphere_mass(D, DENSITY) * n as f64;
    let steps = (0.1 / b.sim.settings.dt).round() as u64;
    let (w, anomaly) = watch(&mut b.sim, steps, 50, |_| {});
    report("elastic gas", &w, t0);
    assert!(anomaly.is_none(), "anomaly {anomaly:?}");
    assert!(w.finite);
    assert!(
        w.total_max <= 1.005 * w.total_start && w.total_end >= 0.995 * w.total_start,
        "energy left the 0.5 % band: start {:.6e}, max {:.6e}, end {:.6e} J",
        w.total_start,
        w.total_max,
        w.total_end
    );
    let p = &b.sim.world.particles;
    let momentum: Vec3 = (0..p.owned()).map(|i| p.vel[i] * p.mass[i]).sum();
    assert!(
        momentum.norm() <= 1e-12 * m_v,
        "momentum {:.3e} kg m/s",
        momentum.norm()
    );
}

// ------------------------------------------------------------ stiff and step limits

/// Largest step the builder accepts for `shear` at `impact` m/s (d = 10 mm
/// sphere templates): min(0.5 t_R, t_c / 5), computed here from core's
/// time scales, with the builder's definition of t_c (two of the lightest
/// spheres, m* = m/2, R* = R/2).
fn largest_allowed_step(shear: f64, impact: f64) -> (f64, f64, f64) {
    let r = 0.5 * D;
    let t_r = rayleigh_time(r, DENSITY, shear, POISSON);
    let m = sphere_mass(D, DENSITY);
    let t_c = hertz_contact_time(0.5 * m, 0.5 * r, e_star_self(shear), impact);
    ((0.5 * t_r).min(t_c / 5.0), t_r, t_c)
}

/// Shear modulus 1e9 Pa (sinter-like, 100x the usual reduced stiffness) at
/// the largest step the builder accepts: a bed of 300 spheres settles with
/// no energy gain (0.1 % of the pour's potential energy), speeds below free
/// fall and overlaps below the impact bound, and comes to rest.
#[test]
fn very_stiff_bed_at_the_largest_allowed_step() {
    let t0 = Instant::now();
    let shear = 1e9;
    let impact = 1.5;
    let (dt, t_r, t_c) = largest_allowed_step(shear, impact);
    let dt = dt * (1.0 - 1e-9);
    let run = format!("dt = {dt:.17e}\nimpact_speed = {impact}");
    let text = bed_scene(300, 0.07, shear, 0.5, &run, "");
    let mut b = build(&text, "stiff.toml");
    eprintln!(
        "stiff: dt = {dt:.3e} s = {:.3} t_R, {:.2} steps per impact (t_R {t_r:.3e} s, t_c {t_c:.3e} s)",
        dt / t_r,
        t_c / dt
    );
    let top = bed_top(&b.sim);
    let v_ff = (2.0 * G * top).sqrt();
    let steps = (0.4 / dt).round() as u64;
    let (w, anomaly) = watch(&mut b.sim, steps, 50, |_| {});
    report("stiff bed", &w, t0);
    assert!(anomaly.is_none(), "anomaly {anomaly:?}");
    assert!(w.finite);
    assert!(
        w.total_max <= w.total_start * (1.0 + 1e-3),
        "energy rose from {:.6e} to {:.6e} J",
        w.total_start,
        w.total_max
    );
    assert!(w.speed_max <= v_ff, "speed {:.3} m/s", w.speed_max);
    let bound = wall_impact_overlap_ratio(D, DENSITY, shear, 2.0 * v_ff);
    assert!(
        w.overlap_max <= bound,
        "overlap {:.3e} above {bound:.3e}",
        w.overlap_max
    );
    let released = w.total_start - w.total_end;
    assert!(
        w.kinetic_end <= 1e-3 * released,
        "still moving: kinetic {:.3e} J of {released:.3e} J released",
        w.kinetic_end
    );
}

/// A step above either stable limit is refused on `run.dt`, and the error
/// gives the limits with their numbers (the Rayleigh limit for a stiff
/// material, the contact-time limit for a soft one hit fast), recomputed
/// here from core's time scales.
#[test]
fn step_above_the_stable_limit_is_refused_with_the_numbers() {
    // Stiff: 0.5 t_R binds.
    let (limit, t_r, t_c) = largest_allowed_step(1e9, 1.0);
    assert!(0.5 * t_r < t_c / 5.0, "the Rayleigh limit must bind here");
    let run = format!("dt = {:.17e}\nimpact_speed = 1.0", 1.01 * limit);
    let text = bed_scene(10, 0.07, 1e9, 0.5, &run, "");
    let spec = parse_scene(&text, "stiff.toml").unwrap();
    let err = match build_scene(spec, "stiff.toml", Path::new("."), None) {
        Ok(_) => panic!("a step of 1.01 x the Rayleigh limit was accepted"),
        Err(e) => e.to_string(),
    };
    eprintln!("refused: {err}");
    assert!(err.contains("run.dt"), "{err}");
    assert!(err.contains(&format!("{:.3e}", 0.5 * t_r)), "{err}");
    assert!(
        err.contains("1.010 x Rayleigh") || err.contains("0.505 x Rayleigh"),
        "{err}"
    );

    // Soft and fast: t_c / 5 binds.
    let impact = 30.0;
    let (limit, t_r, t_c) = largest_allowed_step(1e6, impact);
    assert!(
        t_c / 5.0 < 0.5 * t_r,
        "the contact-time limit must bind here"
    );
    let run = format!("dt = {:.17e}\nimpact_speed = {impact}", 1.01 * limit);
    let text = bed_scene(10, 0.07, 1e6, 0.5, &run, "");
    let spec = parse_scene(&text, "soft.toml").unwrap();
    let err = match build_scene(spec, "soft.toml", Path::new("."), None) {
        Ok(_) => panic!("a step of 1.01 x t_c / 5 was accepted"),
        Err(e) => e.to_string(),
    };
    eprintln!("refused: {err}");
    assert!(err.contains("run.dt"), "{err}");
    assert!(err.contains(&format!("{:.3e}", t_c / 5.0)), "{err}");
    assert!(
        err.contains(&format!("{:.1} steps", t_c / (1.01 * limit))),
        "{err}"
    );

    // Just below both: accepted.
    let run = format!("dt = {:.17e}\nimpact_speed = {impact}", 0.99 * limit);
    let text = bed_scene(10, 0.07, 1e6, 0.5, &run, "");
    let spec = parse_scene(&text, "soft.toml").unwrap();
    assert!(build_scene(spec, "soft.toml", Path::new("."), None).is_ok());
}

// ------------------------------------------------------------ crowded insertion

/// 125 spheres on a cubic lattice of spacing `(1 - f) d` in the middle of a
/// closed box with room to expand (1.6 x the lattice's extent), no gravity:
/// every neighbour pair starts overlapped by `f d`. Returns the built scene and
/// the elastic energy stored at the start [J] (analytic: 300 pairs of
/// `2/5 (4/3 E* sqrt(R*) delta^1.5) delta`).
fn crowded(f: f64, max_speed: f64) -> (hoogoven_fullsim::scene::BuiltScene, f64) {
    let s = (1.0 - f) * D;
    let n = 5;
    let extent = (n - 1) as f64 * s + D;
    let side = 1.6 * extent;
    let margin = 0.5 * (side - extent);
    let text = format!(
        r#"
gravity = [0, 0, 0]
[scene]
name = "crowded"
[run]
steps = 1
threads = 1
max_speed = {max_speed}
[contact]
rolling = "epsd"
{m}
{i}
[[templates]]
name = "ball"
material = "m"
diameter = {D}
[[walls]]
name = "box"
kind = "box"
material = "m"
min = [0, 0, 0]
max = [{side}, {side}, {side}]
"#,
        m = material("m", DENSITY, 1e7),
        i = interaction(0.5, 0.5, 0.05),
    );
    let mut b = build(&text, "crowded.toml");
    let r = 0.5 * D;
    for ix in 0..n {
        for iy in 0..n {
            for iz in 0..n {
                b.sim.world.add_sphere(SphereInit {
                    pos: Vec3::new(
                        margin + r + ix as f64 * s,
                        margin + r + iy as f64 * s,
                        margin + r + iz as f64 * s,
                    ),
                    vel: Vec3::zeros(),
                    omega: Vec3::zeros(),
                    radius: r,
                    mass: sphere_mass(D, DENSITY),
                    material: MaterialId(0),
                    body: NO_BODY,
                    tag: 0,
                });
            }
        }
    }
    let delta = f * D;
    let pairs = 3 * (n - 1) * n * n;
    let per_pair =
        0.4 * (4.0 / 3.0 * e_star_self(1e7) * (0.5 * r).sqrt() * delta.powf(1.5)) * delta;
    (b, pairs as f64 * per_pair)
}

/// Spheres inserted 5 % of a diameter into each other (a crowded charge)
/// push apart without explosion: the energy never exceeds the elastic
/// energy stored at the start (analytic, 2 % for the spring energy of the
/// walls' first contacts and discretisation), no sphere exceeds the speed
/// that all of it would give the sphere alone (sqrt(2 U0 / m)), and the
/// pack relaxes: at the end the largest overlap is below 1 % of a radius
/// and the kinetic energy below 1 % of U0.
#[test]
fn crowded_insertion_relaxes_without_explosion() {
    let t0 = Instant::now();
    let (mut b, u0) = crowded(0.05, 50.0);
    let v_bound = (2.0 * u0 / sphere_mass(D, DENSITY)).sqrt();
    let steps = (0.3 / b.sim.settings.dt).round() as u64;
    let (w, anomaly) = watch(&mut b.sim, steps, 10, |_| {});
    report("crowded", &w, t0);
    eprintln!("crowded: U0 = {u0:.4e} J (analytic), speed bound {v_bound:.3} m/s");
    assert!(anomaly.is_none(), "anomaly {anomaly:?}");
    assert!(w.finite);
    // The watch's first total is taken before the first force pass (no
    // elastic energy yet): compare with the analytic U0.
    assert!(
        w.total_max <= 1.02 * u0,
        "energy {:.4e} J above the stored {u0:.4e} J",
        w.total_max
    );
    assert!(
        w.speed_max <= v_bound,
        "speed {:.3} m/s above {v_bound:.3} m/s",
        w.speed_max
    );
    let end_overlap = b.sim.stats().max_overlap_ratio;
    assert!(end_overlap < 0.01, "not relaxed: overlap {end_overlap:.3e}");
    assert!(
        w.kinetic_end < 0.01 * u0,
        "still moving: {:.3e} J",
        w.kinetic_end
    );
}

/// The anomaly report fires when a limit is crossed: the same crowded
/// charge with a speed limit below the speed it must reach stops with a
/// `runaway_speed` anomaly that names a sphere, its speed and the limit;
/// a NaN velocity stops the run with `non_finite`.
#[test]
fn anomaly_report_fires_when_a_limit_is_crossed() {
    let (mut b, u0) = crowded(0.05, 0.05);
    let err = b
        .sim
        .run_steps(20_000)
        .expect_err("the speed limit must be crossed");
    eprintln!("anomaly: {} {} (U0 {u0:.3e} J)", err.kind, err.detail);
    assert_eq!(err.kind, "runaway_speed");
    assert!(err.particle.is_some() && err.position.is_some());
    assert!(err.detail.contains("limit 0.05 m/s"), "{}", err.detail);
    assert_eq!(b.sim.anomalies.len(), 1);

    let (mut b, _) = crowded(0.0, 50.0);
    b.sim.world.particles.vel[17] = Vec3::new(f64::NAN, 0.0, 0.0);
    let err = b.sim.run_steps(1000).expect_err("a NaN must be reported");
    eprintln!("anomaly: {} {}", err.kind, err.detail);
    assert_eq!(err.kind, "non_finite");
    assert!(err.particle.is_some());
}

// ------------------------------------------------------------ cohesive zone

/// Pellets shrinking and vanishing inside a compressed bed: a periodic
/// column of a coke support layer, a pellet layer and a heavy top layer
/// (density 7800); horizontal shrink lines cut through the pellet layer
/// (two radius steps, removal at the third). As pellets vanish the load
/// above falls into the voids. Bounds: energy never above the start (0.1 %
/// of it; removal and shrinking only take energy away); the heavy spheres
/// no faster than free fall from the top, the light ones no faster than
/// (1 + e) times it (a first run measured a light sphere at 1.15 v_ff: the
/// free-fall bound alone does not hold for a light sphere struck by a heavy
/// layer, which is physics, not an anomaly); overlap below the impact
/// bound; the mass balance
/// books exactly what left (to 1e-12); pellets above the last line remain
/// and none below it.
#[test]
fn pellets_shrink_and_vanish_inside_a_compressed_bed() {
    let t0 = Instant::now();
    let w = 0.06;
    let text = format!(
        r#"
[scene]
name = "cohesive"
seed = 3
[run]
steps = 1
threads = 1
[contact]
rolling = "epsd"
{coke}
{pellet}
{heavy}
{i}
[[templates]]
name = "coke"
material = "coke"
diameter = {D}
[[templates]]
name = "pellet"
material = "pellet"
diameter = {D}
[[templates]]
name = "heavy"
material = "heavy"
diameter = {D}
[[walls]]
name = "floor"
kind = "plane"
material = "coke"
point = [0, 0, 0]
normal = [0, 0, 1]
[periodic]
x = [0, {w}]
y = [0, {w}]
[[insert]]
template = "coke"
method = "lattice"
count = 50
min = [0, 0, 0.0005]
max = [{w}, {w}, 0.035]
[[insert]]
template = "pellet"
method = "lattice"
count = 70
min = [0, 0, 0.036]
max = [{w}, {w}, 0.075]
[[insert]]
template = "heavy"
method = "lattice"
count = 100
min = [0, 0, 0.076]
max = [{w}, {w}, 0.13]
[cohesive_zone]
material = "pellet"
radial = "abs_x"
lines = [
  [[0.0, 0.070], [1.0, 0.070]],
  [[0.0, 0.060], [1.0, 0.060]],
  [[0.0, 0.050], [1.0, 0.050]],
]
diameters = [0.008, 0.006]
"#,
        coke = material("coke", 1000.0, 1e7),
        pellet = material("pellet", 4000.0, 1e7),
        heavy = material("heavy", 7800.0, 1e7),
        i = interaction(0.3, 0.5, 0.05),
    );
    let mut b = build(&text, "cohesive.toml");
    let pellet = MaterialId(1);
    let count = |sim: &hoogoven_fullsim::sim::Simulation| {
        let p = &sim.world.particles;
        (0..p.owned()).filter(|&i| p.material[i] == pellet).count()
    };
    let pellet_mass = |sim: &hoogoven_fullsim::sim::Simulation| {
        let p = &sim.world.particles;
        (0..p.owned())
            .filter(|&i| p.material[i] == pellet)
            .map(|i| p.mass[i])
            .sum::<f64>()
    };
    let n0 = count(&b.sim);
    let m0 = pellet_mass(&b.sim);
    let top = bed_top(&b.sim);
    let v_ff = (2.0 * G * top).sqrt();
    let steps = (0.6 / b.sim.settings.dt).round() as u64;
    // Fastest sphere of each material over the run [m/s].
    let mut fastest = [0.0f64; 3];
    let (w, anomaly) = watch(&mut b.sim, steps, 50, |sim| {
        let p = &sim.world.particles;
        for i in 0..p.owned() {
            let m = p.material[i].0 as usize;
            fastest[m] = fastest[m].max(p.vel[i].norm());
        }
    });
    eprintln!(
        "cohesive: fastest coke {:.3}, pellet {:.3}, heavy {:.3} m/s; free fall from the top {v_ff:.3} m/s",
        fastest[0], fastest[1], fastest[2]
    );
    report("cohesive", &w, t0);
    let n1 = count(&b.sim);
    let removed = b.sim.world.mass_balance.removed_cohesive;
    eprintln!(
        "cohesive: pellets {n0} -> {n1}, pellet mass {m0:.4e} -> {:.4e} kg, booked {removed:.4e} kg",
        pellet_mass(&b.sim)
    );
    assert!(anomaly.is_none(), "anomaly {anomaly:?}");
    assert!(w.finite);
    assert!(n1 < n0, "no pellet vanished");
    assert!(
        w.total_max <= w.total_start * (1.0 + 1e-3),
        "energy rose from {:.6e} to {:.6e} J",
        w.total_start,
        w.total_max
    );
    // Nothing falls faster than from the top of the bed; a light sphere hit
    // by the heavy layer can leave at up to (1 + e) times the speed of what
    // hit it (a collision with a far heavier body), so the bound for the
    // light materials is (1 + e) v_ff, e = 0.3 here.
    assert!(
        fastest[2] <= v_ff,
        "heavy sphere at {:.3} m/s, above free fall {v_ff:.3}",
        fastest[2]
    );
    assert!(
        w.speed_max <= 1.3 * v_ff,
        "speed {:.3} m/s above (1 + e) v_ff = {:.3}",
        w.speed_max,
        1.3 * v_ff
    );
    let bound = wall_impact_overlap_ratio(D, 7800.0, 1e7, 2.0 * v_ff);
    assert!(
        w.overlap_max <= bound,
        "overlap {:.3e} above {bound:.3e}",
        w.overlap_max
    );
    let left = pellet_mass(&b.sim);
    assert!(
        ((m0 - left) - removed).abs() <= 1e-12 * m0,
        "mass balance: {m0:.6e} - {left:.6e} != booked {removed:.6e} kg"
    );
    // Removal happens at the end of a step and is applied at the next
    // rebuild; the run ended on a settled bed, so nothing is left below.
    let p = &b.sim.world.particles;
    for i in 0..p.owned() {
        if p.material[i] == pellet {
            assert!(
                p.pos[i].z >= 0.050 - 0.5 * D,
                "pellet {} at z = {:.4} m below the last line",
                p.id[i],
                p.pos[i].z
            );
        }
    }
}

// ------------------------------------------------------------ clumps

/// Elongated clumps (3 spheres in a row, aspect 2.5) spinning fast, about
/// non-principal axes, in a box periodic on every axis with no gravity,
/// colliding elastically without friction. |q| stays 1 to 1e-12 at every
/// step, the energy within 1 % of its start (no gain beyond it; the
/// rotation integrator is second order, 0.02 rad per step at the start),
/// linear momentum zero to 1e-12.
#[test]
fn elongated_clumps_spinning_fast_keep_unit_quaternions() {
    let t0 = Instant::now();
    let l = 0.1;
    let text = format!(
        r#"
gravity = [0, 0, 0]
[scene]
name = "spin"
seed = 5
[run]
steps = 1
threads = 1
impact_speed = 4.0
[contact]
rolling = "none"
{m}
{i}
[[templates]]
name = "rod"
material = "m"
shape = "elongated3"
diameter = {D}
width = 0.025
[periodic]
x = [0, {l}]
y = [0, {l}]
z = [0, {l}]
[[insert]]
template = "rod"
method = "lattice"
count = 24
min = [0, 0, 0]
max = [{l}, {l}, {l}]
"#,
        m = material("m", DENSITY, 1e7),
        i = interaction(1.0, 0.0, 0.0),
    );
    let mut b = build(&text, "spin.toml");
    let dt = b.sim.settings.dt;
    let w_mag = 0.02 / dt;
    let mut rng = Pcg32::new(9, 3);
    {
        let bodies = &mut b.sim.world.bodies;
        for k in 0..bodies.len() {
            let axis = Vec3::new(
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
            )
            .normalize();
            let v = Vec3::new(
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
                rng.range(-1.0, 1.0),
            );
            bodies.omega[k] = axis * w_mag;
            bodies.ang_mom[k] = hoogoven_fullsim::bodies::world_inertia_times(
                &bodies.quat[k],
                &bodies.inertia[k],
                &bodies.omega[k],
            );
            bodies.vel[k] = v;
        }
        let n = bodies.len() as f64;
        let mean: Vec3 = bodies.vel.iter().sum::<Vec3>() / n;
        for v in &mut bodies.vel {
            *v -= mean;
        }
        bodies.update_members(&mut b.sim.world.particles);
    }
    eprintln!(
        "spin: {} clumps at {w_mag:.0} rad/s (tip speed {:.2} m/s), dt {dt:.3e} s",
        b.sim.world.bodies.len(),
        w_mag * 0.0125
    );
    let steps = (0.05 / dt).round() as u64;
    let (w, anomaly) = watch(&mut b.sim, steps, 10, |_| {});
    report("spinning clumps", &w, t0);
    assert!(anomaly.is_none(), "anomaly {anomaly:?}");
    assert!(w.finite);
    assert!(
        w.quat_error_max <= 1e-12,
        "|q| - 1 = {:.3e}",
        w.quat_error_max
    );
    // Overlap: below the Hertz overlap of a body of three member masses
    // hitting a wall at twice the fastest initial point speed (|v| <= sqrt 3
    // plus the tip speed).
    let v_point = 3f64.sqrt() + w_mag * 0.0125;
    let bound = wall_impact_overlap_ratio(D, 3.0 * DENSITY, 1e7, 2.0 * v_point);
    assert!(
        w.overlap_max <= bound,
        "overlap {:.3e} above {bound:.3e}",
        w.overlap_max
    );
    assert!(
        w.total_max <= 1.01 * w.total_start,
        "energy rose from {:.6e} to {:.6e} J",
        w.total_start,
        w.total_max
    );
    let bodies = &b.sim.world.bodies;
    let m_v: f64 = (0..bodies.len()).map(|k| bodies.mass[k]).sum::<f64>();
    let momentum: Vec3 = (0..bodies.len())
        .map(|k| bodies.vel[k] * bodies.mass[k])
        .sum();
    assert!(
        momentum.norm() <= 1e-12 * m_v,
        "momentum {:.3e}",
        momentum.norm()
    );
}

/// Clumps straddling periodic faces: 8-sphere cubes poured into a box
/// periodic in x and y (3.5 clump widths across, so many sit across a
/// face) settle on a floor. Bounds: energy never above the start (0.1 %);
/// speed below free fall; overlap below the impact bound; at rest at the
/// end; and at least one clump straddles a face at the end (members on
/// both sides), so the case is exercised.
#[test]
fn clumps_straddling_periodic_faces_settle() {
    let t0 = Instant::now();
    let w = 0.06;
    let text = format!(
        r#"
[scene]
name = "straddle"
seed = 21
[run]
steps = 1
threads = 1
[contact]
rolling = "epsd"
{m}
{i}
[[templates]]
name = "cube"
material = "m"
shape = "cube8"
diameter = {D}
width = 0.017
[[walls]]
name = "floor"
kind = "plane"
material = "m"
point = [0, 0, 0]
normal = [0, 0, 1]
[periodic]
x = [0, {w}]
y = [0, {w}]
[[insert]]
template = "cube"
method = "lattice"
count = 30
min = [0, 0, 0.0005]
max = [{w}, {w}, 0.2]
"#,
        m = material("m", DENSITY, 1e7),
        i = interaction(0.3, 0.5, 0.05),
    );
    let mut b = build(&text, "straddle.toml");
    let top = bed_top(&b.sim);
    let v_ff = (2.0 * G * top).sqrt();
    let steps = (0.6 / b.sim.settings.dt).round() as u64;
    let (wt, anomaly) = watch(&mut b.sim, steps, 50, |_| {});
    report("straddling clumps", &wt, t0);
    assert!(anomaly.is_none(), "anomaly {anomaly:?}");
    assert!(wt.finite);
    assert!(wt.quat_error_max <= 1e-12);
    assert!(
        wt.total_max <= wt.total_start * (1.0 + 1e-3),
        "energy rose from {:.6e} to {:.6e} J",
        wt.total_start,
        wt.total_max
    );
    assert!(
        wt.speed_max <= v_ff,
        "speed {:.3} m/s above {v_ff:.3}",
        wt.speed_max
    );
    let bound = wall_impact_overlap_ratio(0.017, DENSITY, 1e7, 2.0 * v_ff);
    assert!(
        wt.overlap_max <= bound,
        "overlap {:.3e} above {bound:.3e}",
        wt.overlap_max
    );
    let released = wt.total_start - wt.total_end;
    assert!(
        wt.kinetic_end <= 1e-3 * released,
        "still moving: {:.3e} J of {released:.3e} J",
        wt.kinetic_end
    );
    let bodies = &b.sim.world.bodies;
    let p = &b.sim.world.particles;
    let straddling = (0..bodies.len())
        .filter(|&k| {
            bodies.members(k).any(|m| {
                let x = p.pos[bodies.member_particle[m] as usize];
                x.x < 0.0 || x.x > w || x.y < 0.0 || x.y > w
            })
        })
        .count();
    eprintln!(
        "straddling clumps at the end: {straddling} of {}",
        bodies.len()
    );
    assert!(
        straddling > 0,
        "no clump straddles a face: the case is not exercised"
    );
}

// ------------------------------------------------------------ hanging bed over a raceway

/// A jammed bed over a raceway: rough coke spheres (mu_s 0.8, EPSD mu_r
/// 0.3) settle in a narrow walled channel (9 d wide, periodic in depth),
/// then a raceway box in the middle of the floor keeps removing coke at
/// 40 spheres per second. The bed arches and the void under it grows and
/// collapses; bounds: no anomaly; speed below free fall from the top of
/// the settled bed; overlap below the impact bound; the sink removed coke
/// (no more than its rate allows) and the bed top came down.
#[test]
fn jammed_bed_over_a_raceway_collapses_without_runaway() {
    let t0 = Instant::now();
    let (half, depth) = (0.045, 0.04);
    let v_sphere = PI / 6.0 * D * D * D;
    let rate = 40.0 * v_sphere;
    let settle = 0.3;
    let text = format!(
        r#"
[scene]
name = "raceway"
seed = 13
[run]
steps = 1
threads = 1
[contact]
rolling = "epsd"
{m}
{i}
[[templates]]
name = "coke"
material = "m"
diameter = {D}
[[walls]]
name = "channel"
kind = "box"
material = "m"
min = [-{half}, -1, 0]
max = [{half}, 1, 1]
open = ["-y", "+y", "+z"]
[periodic]
y = [0, {depth}]
[[insert]]
template = "coke"
method = "lattice"
count = 300
min = [-{half}, 0, 0.0005]
max = [{half}, {depth}, 0.5]
[[sinks]]
name = "raceway"
kind = "box"
min = [-0.015, -1, 0]
max = [0.015, 1, 0.02]
materials = ["m"]
rate = {rate:e}
reason = "raceway"
"#,
        m = material("m", 1000.0, 1e7),
        i = interaction(0.3, 0.8, 0.3),
    );
    let mut b = build(&text, "raceway.toml");
    let top0 = bed_top(&b.sim);
    let v_ff = (2.0 * G * top0).sqrt();
    let steps = ((settle + 1.0) / b.sim.settings.dt).round() as u64;
    let (w, anomaly) = watch(&mut b.sim, steps, 50, |_| {});
    report("raceway", &w, t0);
    let removed = b.sim.world.mass_balance.removed_raceway;
    let m1 = sphere_mass(D, 1000.0);
    let top1 = bed_top(&b.sim);
    eprintln!(
        "raceway: removed {:.0} spheres (rate allows at most {:.0}), top {top0:.3} -> {top1:.3} m",
        removed / m1,
        40.0 * (settle + 1.0) + 1.0
    );
    assert!(anomaly.is_none(), "anomaly {anomaly:?}");
    assert!(w.finite);
    assert!(
        w.speed_max <= v_ff,
        "speed {:.3} m/s above {v_ff:.3}",
        w.speed_max
    );
    let bound = wall_impact_overlap_ratio(D, 1000.0, 1e7, 2.0 * v_ff);
    assert!(
        w.overlap_max <= bound,
        "overlap {:.3e} above {bound:.3e}",
        w.overlap_max
    );
    assert!(removed > 5.0 * m1, "the raceway removed almost nothing");
    assert!(
        removed <= (40.0 * (settle + 1.0) + 1.0) * m1 * (1.0 + 1e-9),
        "removed more than the rate allows"
    );
    assert!(
        w.total_max <= w.total_start * (1.0 + 1e-3),
        "energy rose from {:.6e} to {:.6e} J",
        w.total_start,
        w.total_max
    );
}

// ------------------------------------------------------------ drag

/// Di Felice as Re -> 0: the force stays finite and tends to the Stokes-like
/// limit `2.88 pi mu d eps^(1 - 3.7) (u - v)` (from C_d -> 23.04 / Re and
/// chi -> 3.7), both models, down to slips of 1e-300 m/s and at zero.
#[test]
fn di_felice_drag_is_finite_and_linear_as_re_goes_to_zero() {
    use hoogoven_core::drag::di_felice::{di_felice_drag_force, di_felice_drag_force_model_b};
    let (rho, mu, d) = (1.2, 1.8e-5, 0.01);
    for eps in [0.26, 0.4, 0.9, 1.0] {
        for s in [1e-8, 1e-50, 1e-300] {
            let slip = Vec3::new(0.6, 0.0, 0.8) * s;
            let f = di_felice_drag_force(rho, mu, eps, d, slip);
            // Compared per unit slip (the forces themselves underflow in a
            // norm at 1e-300).
            let want = Vec3::new(0.6, 0.0, 0.8) * (2.88 * PI * mu * d * eps.powf(1.0 - 3.7));
            assert!(
                f.iter().all(|c| c.is_finite()),
                "eps {eps}, slip {s:e}: {f:?}"
            );
            let rel = (f / s - want).norm() / want.norm();
            assert!(rel < 1e-3, "eps {eps}, slip {s:e}: rel {rel:.3e}");
            let fb = di_felice_drag_force_model_b(rho, mu, eps, d, slip);
            let rel_b = (fb / s - want / eps).norm() / (want.norm() / eps);
            assert!(
                rel_b < 1e-3,
                "model B eps {eps}, slip {s:e}: rel {rel_b:.3e}"
            );
        }
        let zero = di_felice_drag_force(rho, mu, eps, d, Vec3::zeros());
        assert_eq!(zero, Vec3::zeros());
        let zero_b = di_felice_drag_force_model_b(rho, mu, eps, d, Vec3::zeros());
        assert_eq!(zero_b, Vec3::zeros());
    }
}

// ------------------------------------------------------------ long settled bed (outside CI)

/// A long settled bed, outside CI (about 1e6 steps; run it with
/// `cargo test --release -p hoogoven-tests --test stability -- --ignored`):
/// 200 spheres settle for 0.3 s, then run 1e6 steps more. The kinetic
/// energy decays (its mean over the last tenth is below that over the first
/// tenth after settling, and below 1e-9 of the bed's potential energy) and
/// nothing creeps: no sphere moves more than 1e-3 d over the last half.
#[test]
#[ignore = "benchmark-style: 1e6 steps, about 10 minutes in release"]
fn long_settled_bed_energy_decays_without_creep() {
    let t0 = Instant::now();
    let text = bed_scene(200, 0.07, 1e7, 0.3, "", "");
    let mut b = build(&text, "long.toml");
    run_for(&mut b.sim, 0.3);
    let total: u64 = 1_000_000;
    let tenth = total / 10;
    let ke = |sim: &hoogoven_fullsim::sim::Simulation| energies(&sim.world).kinetic;
    let pe = energies(&b.sim.world).potential;
    let (mut first, mut last) = (0.0, 0.0);
    let mut mid_pos = Vec::new();
    let mut mid_ids = Vec::new();
    for s in 0..total {
        b.sim.run_steps(1).expect("no anomaly");
        if s < tenth {
            first += ke(&b.sim) / tenth as f64;
        }
        if s >= total - tenth {
            last += ke(&b.sim) / tenth as f64;
        }
        if s == total / 2 {
            let p = &b.sim.world.particles;
            mid_ids = p.id[..p.owned()].to_vec();
            mid_pos = (0..p.owned())
                .map(|i| (p.pos[i], b.sim.world.images.get(i).copied()))
                .collect();
        }
    }
    let p = &b.sim.world.particles;
    let lx = 0.07;
    let mut creep: f64 = 0.0;
    for i in 0..p.owned() {
        let k = mid_ids
            .iter()
            .position(|&id| id == p.id[i])
            .expect("same spheres");
        let (x0, img0) = mid_pos[k];
        let mut d = p.pos[i] - x0;
        if let (Some(a), Some(b0)) = (b.sim.world.images.get(i), img0) {
            d.x += (a[0] - b0[0]) as f64 * lx;
            d.y += (a[1] - b0[1]) as f64 * lx;
        }
        creep = creep.max(d.norm());
    }
    eprintln!(
        "long bed: kinetic first tenth {first:.3e} J, last tenth {last:.3e} J, potential {pe:.3e} J, creep {creep:.3e} m, {:.0} s",
        t0.elapsed().as_secs_f64()
    );
    assert!(
        last <= first,
        "kinetic energy grew: {first:.3e} -> {last:.3e} J"
    );
    assert!(last <= 1e-9 * pe, "not at rest: {last:.3e} J");
    assert!(creep <= 1e-3 * D, "creep {creep:.3e} m over 5e5 steps");
}

// ------------------------------------------------------------ gas

/// Gas at 40 m/s next to a raceway, with cells at the porosity minimum and
/// empty cells: a bed of 8 mm coke spheres in a walled channel (periodic
/// in depth, one gas cell deep) with a freeboard of empty cells above it;
/// from 0.15 s (ramped over 0.05 s) a tuyere on the left wall blows 40 m/s
/// (superficial) into the bottom of the bed beside a raceway sink that
/// removes coke; the porosity floor is set to 0.45 so the packed cells sit
/// at it. Bounds: no anomaly (speeds under the run's 50 m/s limit, nothing
/// non-finite), the gas report finite (mass residual, drag, inflow and
/// outflow), outflow equal to inflow within 5 % at the end (steady, the
/// gas density fixed), cells clamped at the minimum (the case is
/// exercised), and cells with no sphere in them (the freeboard: empty
/// cells exist). Measured: outflow = inflow to 4 digits, 11 clamped cells,
/// drag 0.48 N upward against about 0.6 N of bed weight.
#[test]
fn gas_jet_at_40_m_per_s_beside_a_raceway_with_clamped_and_empty_cells() {
    let t0 = Instant::now();
    let (half, depth, height) = (0.06, 0.02, 0.3);
    let d = 0.008;
    let text = format!(
        r#"
[scene]
name = "jet"
seed = 17
[run]
end_time = 0.4
threads = 1
max_speed = 50
[contact]
rolling = "epsd"
{m}
{i}
[[templates]]
name = "coke"
material = "m"
diameter = {d}
[[walls]]
name = "channel"
kind = "box"
material = "m"
min = [-{half}, -1, 0]
max = [{half}, 1, {height}]
open = ["-y", "+y", "+z"]
[periodic]
y = [0, {depth}]
[[insert]]
template = "coke"
method = "lattice"
count = 250
min = [-{half}, 0, 0.0005]
max = [{half}, {depth}, 0.2]
[[sinks]]
name = "raceway"
kind = "box"
min = [-{half}, -1, 0]
max = [-0.03, 1, 0.04]
materials = ["m"]
rate = {rate:e}
reason = "raceway"
start = 0.15
[gas]
cells = [12, 1, 30]
min = [-{half}, 0, 0]
max = [{half}, {depth}, {height}]
density = 1.2
viscosity = 1.8e-5
every = 20
start = 0.15
ramp = 0.05
porosity_min = 0.45
[[gas.inlets]]
name = "tuyere"
min = [-0.065, -1, 0.01]
max = [-0.055, 1, 0.04]
velocity = 40.0
"#,
        m = material("m", 1000.0, 1e7),
        i = interaction(0.3, 0.5, 0.1),
        rate = 20.0 * PI / 6.0 * d * d * d,
    );
    let mut b = build(&text, "jet.toml");
    let steps = b.steps;
    let (w, anomaly) = watch(&mut b.sim, steps, 50, |_| {});
    report("gas jet", &w, t0);
    assert!(anomaly.is_none(), "anomaly {anomaly:?}");
    assert!(w.finite);
    let gas = b
        .sim
        .effects()
        .iter()
        .find(|e| e.name() == "gas")
        .expect("the gas effect")
        .report();
    let num = |k: &str| gas[k].as_f64().unwrap_or(f64::NAN);
    let (inflow, outflow) = (num("inflow_kg_per_s"), num("outflow_kg_per_s"));
    let clamped = gas["clamped_cells"].as_f64().unwrap_or(0.0);
    let drag: Vec<f64> = (0..3)
        .map(|k| gas["drag_on_particles_n"][k].as_f64().unwrap_or(f64::NAN))
        .collect();
    eprintln!(
        "gas jet: inflow {inflow:.4e} kg/s, outflow {outflow:.4e} kg/s, residual {:.3e}, clamped cells {clamped}, drag {drag:?} N, unconverged steps {}",
        num("last_mass_residual"),
        gas["unconverged_steps"]
    );
    assert!(num("last_mass_residual").is_finite());
    assert!(drag.iter().all(|x| x.is_finite()), "drag {drag:?}");
    assert!(inflow.is_finite() && inflow > 0.0, "inflow {inflow}");
    assert!(
        (outflow.abs() - inflow).abs() <= 0.05 * inflow,
        "outflow {outflow:.4e} vs inflow {inflow:.4e} kg/s"
    );
    assert!(clamped > 0.0, "no cell at the porosity minimum");
    // Empty cells: grid cells holding no sphere centre (a longer run at
    // 40 m/s fluidised the bed and blew spheres out through the open top,
    // the outlet; they left the grid without trouble).
    let p = &b.sim.world.particles;
    let mut occupied = vec![false; 12 * 30];
    for k in 0..p.owned() {
        let x = p.pos[k];
        if x.z >= 0.0 && x.z < height && x.x.abs() < half {
            let ix = (((x.x + half) / (2.0 * half) * 12.0) as usize).min(11);
            let iz = ((x.z / height * 30.0) as usize).min(29);
            occupied[iz * 12 + ix] = true;
        }
    }
    let empty = occupied.iter().filter(|o| !**o).count();
    eprintln!(
        "gas jet: {empty} of 360 cells hold no sphere, {} spheres unmapped",
        gas["unmapped_spheres"]
    );
    assert!(empty > 0, "no empty cell: the case is not exercised");
}

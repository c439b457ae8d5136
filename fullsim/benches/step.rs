//! Steps per second of a settled bed of about 4000 spheres, as off/on pairs:
//!
//! - `rolling`: none / epsd / constant_torque (same bed, walls);
//! - `periodic`: a walled bin / the same bed in a box periodic in x and y
//!   (floor only);
//! - `clumps`: no clump effect / the clump effect registered with no clumps
//!   (an effect that is off must cost no more than noise);
//! - `call`: a lone sphere stepped by `run_steps(n)` / by `step()` per step,
//!   the cost of one call.
//!
//! The bed is settled once in the setup (a lattice of polydisperse glass
//! spheres dropped into a 0.15 m square bin, a few seconds of wall time) and
//! every variant starts from that settled state. Figures are steps per second
//! (criterion's elements/s). Threads: `HOOGOVEN_BENCH_THREADS` (default 1, so
//! the pairs compare like with like on a shared machine).
//!
//! Clock: with one worker thread on Linux, the CPU time of the process (the
//! sum over its threads of `/proc/self/task/*/schedstat`), which leaves out
//! the time spent waiting for a core on a loaded machine; otherwise, or with
//! `HOOGOVEN_BENCH_CLOCK=wall`, wall time. The setup prints which.

use criterion::{
    BenchmarkGroup, Criterion, Throughput, criterion_group, criterion_main, measurement::WallTime,
};
use hoogoven_core::contact::NormalForceLimit;
use hoogoven_fullsim::Vec3;
use hoogoven_fullsim::effects::Effect;
use hoogoven_fullsim::effects::clumps::ClumpEffect;
use hoogoven_fullsim::effects::periodic::PeriodicEffect;
use hoogoven_fullsim::force::RollingModel;
use hoogoven_fullsim::materials::{Interaction, Material, MaterialTable};
use hoogoven_fullsim::particles::{MaterialId, NO_BODY, ParticleSet, SphereInit};
use hoogoven_fullsim::scene::{build_scene, parse_scene};
use hoogoven_fullsim::sim::{SimSettings, Simulation};
use hoogoven_fullsim::walls::{WallSet, WallShape};
use hoogoven_fullsim::world::World;
use std::path::Path;
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// Edge of the square bin and of the periodic box [m].
const SIDE: f64 = 0.15;

const BED: &str = r#"
[scene]
name = "bench-bed"
seed = 17

[run]
steps = 1
dt = 4e-5
threads = 2

[contact]
rolling = "epsd"

[[materials]]
name = "glass"
density = 2500
shear_modulus = 1e7
poisson = 0.25

[[interactions]]
between = ["*", "*"]
restitution = 0.3
static_friction = 0.5
rolling_friction = 0.1

[[templates]]
name = "ball"
material = "glass"
diameter = 0.008
diameter_max = 0.01

[[walls]]
name = "bin"
kind = "box"
material = "glass"
min = [0, 0, 0]
max = [0.15, 0.15, 0.5]
open = ["+z"]

[[insert]]
template = "ball"
method = "lattice"
count = 4000
min = [0, 0, 0]
max = [0.15, 0.15, 0.34]
"#;

/// The settled bed every variant starts from.
struct Bed {
    particles: ParticleSet,
    materials: MaterialTable,
    walls: WallSet,
    gravity: Vec3,
    max_radius: f64,
    next_id: u64,
    dt: f64,
    skin: f64,
}

fn bed() -> &'static Bed {
    static BED_STATE: OnceLock<Bed> = OnceLock::new();
    BED_STATE.get_or_init(|| {
        let spec = parse_scene(BED, "bench-bed.toml").expect("bench scene parses");
        let mut b = build_scene(spec, "bench-bed.toml", Path::new("."), None).unwrap_or_else(|e| panic!("{e}"));
        let t = Instant::now();
        let n = b.sim.world.particles.owned();
        // Settle: at least 0.4 s, then until the mean kinetic energy per
        // sphere is below 1e-8 J (about 4 mm/s), at most 1.2 s.
        let dt = b.sim.settings.dt;
        while b.sim.clock.time < 1.2 {
            b.sim.run_steps(1000).expect("the bed settles without anomalies");
            if b.sim.clock.time >= 0.4 && b.sim.world.kinetic_energy() / (n as f64) < 1e-8 {
                break;
            }
        }
        let top = (0..n).map(|i| b.sim.world.particles.pos[i].z).fold(0.0, f64::max);
        eprintln!(
            "bench bed: {n} spheres settled in {:.2} s simulated ({:.1} s wall), KE {:.2e} J, top {top:.3} m, {} contacts",
            b.sim.clock.time,
            t.elapsed().as_secs_f64(),
            b.sim.world.kinetic_energy(),
            b.sim.stats().pair_contacts
        );
        let w = b.sim.world;
        Bed {
            particles: w.particles,
            materials: w.materials,
            walls: w.walls,
            gravity: w.gravity,
            max_radius: w.max_radius,
            next_id: w.next_id,
            dt,
            skin: b.sim.settings.skin,
        }
    })
}

fn threads() -> usize {
    std::env::var("HOOGOVEN_BENCH_THREADS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1)
}

#[derive(Clone, Copy)]
enum Boundary {
    Walls,
    Periodic,
}

/// A simulation of the settled bed, stepped a little so lists and history
/// are in place.
fn sim(rolling: RollingModel, boundary: Boundary, clump_effect: bool) -> Simulation {
    let bed = bed();
    let walls = match boundary {
        Boundary::Walls => bed.walls.clone(),
        Boundary::Periodic => {
            let mut w = WallSet::default();
            w.add_wall(
                "floor",
                MaterialId(0),
                [WallShape::Plane {
                    point: Vec3::zeros(),
                    normal: Vec3::z(),
                }],
            );
            w
        }
    };
    let mut world = World::new(bed.materials.clone(), walls, bed.gravity, bed.max_radius);
    world.particles = bed.particles.clone();
    world.next_id = bed.next_id;
    let mut effects: Vec<Box<dyn Effect>> = Vec::new();
    if clump_effect {
        effects.push(Box::new(ClumpEffect));
    }
    if let Boundary::Periodic = boundary {
        world.set_periodic([Some((0.0, SIDE)), Some((0.0, SIDE)), None]);
        let cut = 2.0 * bed.max_radius + bed.skin;
        effects.push(Box::new(PeriodicEffect::new(cut)));
    }
    let settings = SimSettings {
        dt: bed.dt,
        skin: bed.skin,
        rolling,
        threads: threads(),
        ..SimSettings::default()
    };
    let mut s = Simulation::new(world, settings, effects).expect("thread pool");
    s.run_steps(50).expect("the settled bed steps");
    s
}

fn group<'a>(c: &'a mut Criterion, name: &str) -> BenchmarkGroup<'a, WallTime> {
    let mut g = c.benchmark_group(name);
    g.throughput(Throughput::Elements(1));
    g.sample_size(10);
    g.warm_up_time(Duration::from_secs(1));
    g.measurement_time(Duration::from_secs(4));
    g
}

/// CPU time of every live thread of this process [ns], or `None` where
/// `/proc` does not tell.
fn process_cpu_ns() -> Option<u64> {
    let mut total = 0u64;
    for task in std::fs::read_dir("/proc/self/task").ok()? {
        let path = task.ok()?.path().join("schedstat");
        // A thread may exit between listing and reading: skip it.
        if let Ok(text) = std::fs::read_to_string(path) {
            total += text.split_whitespace().next()?.parse::<u64>().ok()?;
        }
    }
    Some(total)
}

/// Whether iterations are timed by process CPU time (see the header).
fn cpu_clock() -> bool {
    static CPU: OnceLock<bool> = OnceLock::new();
    *CPU.get_or_init(|| {
        let wanted = std::env::var("HOOGOVEN_BENCH_CLOCK").map_or(true, |v| v != "wall");
        let cpu = wanted && threads() == 1 && process_cpu_ns().is_some();
        eprintln!(
            "bench clock: {}, {} worker thread(s)",
            if cpu { "process CPU time" } else { "wall time" },
            threads()
        );
        cpu
    })
}

/// Times `f` by the bench clock.
fn timed(f: impl FnOnce()) -> Duration {
    if cpu_clock() {
        let c0 = process_cpu_ns().unwrap_or(0);
        f();
        Duration::from_nanos(process_cpu_ns().unwrap_or(0).saturating_sub(c0))
    } else {
        let t = Instant::now();
        f();
        t.elapsed()
    }
}

/// Steps per second of `s`, stepping `iters` at a time.
fn bench_steps(g: &mut BenchmarkGroup<WallTime>, name: &str, mut s: Simulation) {
    g.bench_function(name, |b| {
        b.iter_custom(|iters| timed(|| s.run_steps(iters).map(drop).expect("no anomaly")))
    });
}

fn rolling(c: &mut Criterion) {
    let mut g = group(c, "rolling");
    bench_steps(
        &mut g,
        "none",
        sim(RollingModel::None, Boundary::Walls, false),
    );
    bench_steps(
        &mut g,
        "epsd",
        sim(
            RollingModel::Epsd { damping_ratio: 0.3 },
            Boundary::Walls,
            false,
        ),
    );
    bench_steps(
        &mut g,
        "constant_torque",
        sim(RollingModel::ConstantTorque, Boundary::Walls, false),
    );
    g.finish();
}

fn periodic(c: &mut Criterion) {
    let mut g = group(c, "periodic");
    bench_steps(
        &mut g,
        "off_walls",
        sim(RollingModel::None, Boundary::Walls, false),
    );
    bench_steps(
        &mut g,
        "on_periodic_xy",
        sim(RollingModel::None, Boundary::Periodic, false),
    );
    g.finish();
}

fn clumps(c: &mut Criterion) {
    let mut g = group(c, "clumps");
    bench_steps(
        &mut g,
        "off_spheres",
        sim(RollingModel::None, Boundary::Walls, false),
    );
    bench_steps(
        &mut g,
        "on_no_clumps",
        sim(RollingModel::None, Boundary::Walls, true),
    );
    g.finish();
}

/// One free sphere, no walls: what is left is the cost of a call.
fn lone_sphere() -> Simulation {
    let glass = Material {
        name: "glass".into(),
        density: 2500.0,
        shear_modulus: 1e7,
        poisson: 0.25,
    };
    let it = Interaction {
        restitution: 0.3,
        static_friction: 0.5,
        rolling_friction: 0.0,
    };
    let table = MaterialTable::new(vec![glass], NormalForceLimit::None, |_, _| it);
    let mut world = World::new(table, WallSet::default(), Vec3::zeros(), 0.005);
    world.add_sphere(SphereInit {
        pos: Vec3::zeros(),
        vel: Vec3::new(0.01, 0.0, 0.0),
        omega: Vec3::zeros(),
        radius: 0.005,
        mass: 1.3e-3,
        material: MaterialId(0),
        body: NO_BODY,
        tag: 0,
    });
    let settings = SimSettings {
        dt: 4e-5,
        skin: 0.0016,
        threads: threads(),
        ..SimSettings::default()
    };
    Simulation::new(world, settings, Vec::new()).expect("thread pool")
}

fn call(c: &mut Criterion) {
    let mut g = group(c, "call");
    bench_steps(&mut g, "run_steps_lone_sphere", lone_sphere());
    let mut s = lone_sphere();
    g.bench_function("step_per_call_lone_sphere", |b| {
        b.iter_custom(|iters| timed(|| (0..iters).for_each(|_| s.step().expect("no anomaly"))))
    });
    g.finish();
}

criterion_group!(benches, rolling, periodic, clumps, call);
criterion_main!(benches);

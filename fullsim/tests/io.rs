//! Output and restart files: `.vtp` frames decode back to the state they were
//! written from, atomic writes keep the old file on failure, the CSV and the
//! `.pvd` drop what lies after a resume time, checkpoints reproduce every
//! column bit for bit and refuse a truncated, corrupt or foreign file, and a
//! run resumed from a checkpoint continues to the same bits as the
//! uninterrupted run.

use hoogoven_core::contact::NormalForceLimit;
use hoogoven_fullsim::Vec3;
use hoogoven_fullsim::bodies::BodyInit;
use hoogoven_fullsim::effects::clumps::ClumpEffect;
use hoogoven_fullsim::effects::periodic::PeriodicEffect;
use hoogoven_fullsim::effects::{Anomaly, Effect, Stage, StepContext};
use hoogoven_fullsim::force::RollingModel;
use hoogoven_fullsim::io::checkpoint::CHECKPOINT_VERSION;
use hoogoven_fullsim::io::{
    CheckpointError, CsvError, CsvSeries, ExtraColumns, PvdSeries, SceneInfo, Summary, VtpError,
    load_checkpoint, save_checkpoint, write_atomic, write_atomic_with, write_bodies_vtp,
    write_spheres_vtp, write_summary,
};
use hoogoven_fullsim::materials::{Interaction, Material, MaterialTable};
use hoogoven_fullsim::particles::{MaterialId, NO_BODY, SphereInit};
use hoogoven_fullsim::sim::{SimSettings, Simulation};
use hoogoven_fullsim::walls::{WallSet, WallShape};
use hoogoven_fullsim::world::{Change, RemovalReason, World};
use hoogoven_fullsim::{Quat, io};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};

// ---------------------------------------------------------------------------
// Scenes built in code
// ---------------------------------------------------------------------------

const HASH: &str = "5ce4e0a1b2c3d4e5";
const RADIUS: f64 = 0.005;
const MAX_RADIUS: f64 = 0.0052;
const BOX: f64 = 0.06;

/// Deterministic xorshift generator for test scenes.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in [-a, a].
    fn sym(&mut self, a: f64) -> f64 {
        a * (2.0 * self.next() - 1.0)
    }
}

fn materials() -> MaterialTable {
    let glass = Material {
        name: "glass".into(),
        density: 2500.0,
        shear_modulus: 1e7,
        poisson: 0.25,
    };
    MaterialTable::new(
        vec![
            glass.clone(),
            Material {
                name: "coke".into(),
                density: 1100.0,
                ..glass
            },
        ],
        NormalForceLimit::default(),
        |_, _| Interaction {
            restitution: 0.5,
            static_friction: 0.5,
            rolling_friction: 0.05,
        },
    )
}

/// A box open at the top; `periodic_x` leaves out the two x walls.
fn box_walls(periodic_x: bool) -> WallSet {
    let mut walls = WallSet::default();
    let plane = |p: [f64; 3], n: [f64; 3]| WallShape::Plane {
        point: Vec3::from(p),
        normal: Vec3::from(n),
    };
    walls.add_wall(
        "floor",
        MaterialId(0),
        [plane([0.0, 0.0, 0.0], [0.0, 0.0, 1.0])],
    );
    if !periodic_x {
        walls.add_wall(
            "x-",
            MaterialId(0),
            [plane([0.0, 0.0, 0.0], [1.0, 0.0, 0.0])],
        );
        walls.add_wall(
            "x+",
            MaterialId(0),
            [plane([BOX, 0.0, 0.0], [-1.0, 0.0, 0.0])],
        );
    }
    walls.add_wall(
        "y-",
        MaterialId(0),
        [plane([0.0, 0.0, 0.0], [0.0, 1.0, 0.0])],
    );
    walls.add_wall(
        "y+",
        MaterialId(0),
        [plane([0.0, BOX, 0.0], [0.0, -1.0, 0.0])],
    );
    walls
}

/// What a test scene holds.
#[derive(Clone, Copy, Debug)]
struct Bed {
    spheres: usize,
    /// Dimers (two-sphere clumps) added after the spheres.
    dimers: usize,
    periodic_x: bool,
    with_tracker: bool,
    /// x of the first lattice column [m], and a common x velocity [m/s].
    x0: f64,
    drift_x: f64,
    /// Amplitude of the random velocities [m/s].
    agitation: f64,
}

const BED: Bed = Bed {
    spheres: 200,
    dimers: 0,
    periodic_x: false,
    with_tracker: true,
    x0: 0.0052,
    drift_x: 0.0,
    agitation: 0.3,
};

fn settings() -> SimSettings {
    SimSettings {
        dt: 2e-5,
        skin: 1e-3,
        sort_every: 3,
        rebuild_every: 50,
        rolling: RollingModel::Epsd { damping_ratio: 0.3 },
        check_every: 100,
        max_speed: 100.0,
        threads: 1,
        simd: hoogoven_fullsim::force::SimdPath::detect(),
    }
}

/// A dense, slightly overlapping, polydisperse lattice of spheres with random
/// velocities, so that contacts and their history exist from the start.
fn build_world(bed: Bed) -> World {
    let mut w = World::new(
        materials(),
        box_walls(bed.periodic_x),
        Vec3::new(0.0, 0.0, -9.81),
        MAX_RADIUS,
    );
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let spacing = 0.0099;
    let per_row = 6;
    let density = 2500.0;
    for k in 0..bed.spheres {
        let (ix, iy, iz) = (
            k % per_row,
            (k / per_row) % per_row,
            k / (per_row * per_row),
        );
        let r = RADIUS * (1.0 + rng.sym(0.03));
        let pos = Vec3::new(
            bed.x0 + ix as f64 * spacing + rng.sym(1e-4),
            0.0052 + iy as f64 * spacing + rng.sym(1e-4),
            0.0052 + iz as f64 * spacing + rng.sym(1e-4),
        );
        w.add_sphere(SphereInit {
            pos,
            vel: Vec3::new(
                bed.drift_x + rng.sym(bed.agitation),
                rng.sym(bed.agitation),
                rng.sym(bed.agitation),
            ),
            omega: Vec3::new(rng.sym(10.0), rng.sym(10.0), rng.sym(10.0)),
            radius: r,
            mass: density * 4.0 / 3.0 * std::f64::consts::PI * r * r * r,
            material: MaterialId((k % 2) as u16),
            body: NO_BODY,
            tag: (k / 50) as u32,
        });
    }
    let top = 0.0052 + (bed.spheres / (per_row * per_row) + 1) as f64 * spacing;
    for d in 0..bed.dimers {
        let r = 0.004;
        let half = 0.003;
        let m1 = density * 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
        let mass = 1.8 * m1;
        let inertia = Vec3::new(
            0.4 * mass * r * r,
            0.4 * mass * r * r + mass * half * half,
            0.4 * mass * r * r + mass * half * half,
        );
        let b = BodyInit {
            pos: Vec3::new(
                0.012 + (d % 3) as f64 * 0.016,
                0.012 + (d / 3 % 3) as f64 * 0.016,
                top + 0.012 * (d / 9) as f64,
            ),
            vel: Vec3::new(rng.sym(0.2), rng.sym(0.2), -0.5),
            quat: Quat::from_scaled_axis(Vec3::new(rng.sym(1.0), rng.sym(1.0), rng.sym(1.0))),
            omega: Vec3::new(rng.sym(5.0), rng.sym(5.0), rng.sym(5.0)),
            mass,
            inertia,
            template: 1,
        };
        w.add_body(
            &b,
            &[
                (r, Vec3::new(-half, 0.0, 0.0)),
                (r, Vec3::new(half, 0.0, 0.0)),
            ],
            MaterialId(1),
            99,
        );
    }
    if bed.periodic_x {
        w.set_periodic([Some((0.0, BOX)), None, None]);
    }
    w
}

fn build(bed: Bed, settings: SimSettings) -> Simulation {
    let world = build_world(bed);
    let mut effects: Vec<Box<dyn Effect>> = Vec::new();
    if bed.dimers > 0 {
        effects.push(Box::new(ClumpEffect));
    }
    if bed.periodic_x {
        let cut = 2.0 * MAX_RADIUS + settings.skin;
        effects.push(Box::new(PeriodicEffect::new(cut)));
    }
    if bed.with_tracker {
        effects.push(Box::new(Tracker::default()));
    }
    Simulation::new(world, settings, effects).expect("simulation")
}

/// A test effect with state of its own: it accumulates the kinetic energy
/// seen at the end of each step, so its state is f64 bits that must survive
/// a checkpoint exactly.
#[derive(Debug, Default)]
struct Tracker {
    sum: f64,
    steps: u64,
    last: Vec<f64>,
}

impl Effect for Tracker {
    fn name(&self) -> &'static str {
        "tracker"
    }
    fn stages(&self) -> &'static [Stage] {
        &[Stage::EndStep]
    }
    fn run(&mut self, _stage: Stage, ctx: &mut StepContext) -> Result<(), Anomaly> {
        let e = ctx.world.kinetic_energy();
        self.sum += e;
        self.steps += 1;
        self.last.push(e / 3.0);
        if self.last.len() > 4 {
            self.last.remove(0);
        }
        Ok(())
    }
    fn report(&self) -> Value {
        json!({ "mean_kinetic_energy": self.sum / self.steps.max(1) as f64, "steps": self.steps })
    }
    fn save(&self) -> Value {
        json!({ "sum": self.sum, "steps": self.steps, "last": self.last, "note": "x", "neg": -3, "nested": { "t": [true, null] } })
    }
    fn restore(&mut self, state: &Value) -> Result<(), String> {
        let sum = state["sum"].as_f64().ok_or("sum is not a number")?;
        let steps = state["steps"].as_u64().ok_or("steps is not an integer")?;
        let last = state["last"].as_array().ok_or("last is not an array")?;
        self.last = last
            .iter()
            .map(|v| v.as_f64().ok_or("last holds a non-number"))
            .collect::<Result<_, _>>()?;
        self.sum = sum;
        self.steps = steps;
        Ok(())
    }
}

fn tracker(sim: &Simulation) -> Value {
    sim.effects()
        .iter()
        .find(|e| e.name() == "tracker")
        .map(|e| e.save())
        .unwrap_or(Value::Null)
}

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("io-tests")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch dir");
    dir
}

// ---------------------------------------------------------------------------
// Bit-for-bit comparison of two simulations
// ---------------------------------------------------------------------------

fn bits3(v: &Vec3) -> [u64; 3] {
    [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()]
}

/// First difference between the dynamic states of `a` and `b`, if any.
fn first_difference(a: &Simulation, b: &Simulation) -> Option<String> {
    let (pa, pb) = (&a.world.particles, &b.world.particles);
    if a.clock != b.clock {
        return Some(format!("clock {:?} vs {:?}", a.clock, b.clock));
    }
    if pa.owned() != pb.owned() {
        return Some(format!("owned spheres {} vs {}", pa.owned(), pb.owned()));
    }
    let n = pa.owned();
    if pa.id[..n] != pb.id[..n] {
        let mut ia = pa.id[..n].to_vec();
        let mut ib = pb.id[..n].to_vec();
        ia.sort_unstable();
        ib.sort_unstable();
        let k = (0..n).find(|&k| pa.id[k] != pb.id[k]).unwrap_or(0);
        return Some(format!(
            "sphere order differs (same id set: {}), first at index {k}: id {} vs {}",
            ia == ib,
            pa.id[k],
            pb.id[k]
        ));
    }
    type Col<'a> = (&'a str, &'a [Vec3], &'a [Vec3]);
    let cols: [Col; 5] = [
        ("pos", &pa.pos, &pb.pos),
        ("vel", &pa.vel, &pb.vel),
        ("omega", &pa.omega, &pb.omega),
        ("force", &pa.force, &pb.force),
        ("torque", &pa.torque, &pb.torque),
    ];
    for (name, ca, cb) in cols {
        if let Some(i) = (0..n).find(|&i| bits3(&ca[i]) != bits3(&cb[i])) {
            return Some(format!(
                "sphere id {} {name}: {:?} vs {:?} (diff {:e})",
                pa.id[i],
                ca[i],
                cb[i],
                (ca[i] - cb[i]).norm()
            ));
        }
    }
    for (name, ca, cb) in [
        ("radius", &pa.radius, &pb.radius),
        ("mass", &pa.mass, &pb.mass),
    ] {
        if let Some(i) = (0..n).find(|&i| ca[i].to_bits() != cb[i].to_bits()) {
            return Some(format!(
                "sphere id {} {name}: {} vs {}",
                pa.id[i], ca[i], cb[i]
            ));
        }
    }
    if pa.material[..n] != pb.material[..n]
        || pa.body[..n] != pb.body[..n]
        || pa.tag[..n] != pb.tag[..n]
    {
        return Some("material, body or tag column differs".into());
    }
    let (ba, bb) = (&a.world.bodies, &b.world.bodies);
    if ba.len() != bb.len() {
        return Some(format!("bodies {} vs {}", ba.len(), bb.len()));
    }
    for k in 0..ba.len() {
        let qa = ba.quat[k].quaternion().coords;
        let qb = bb.quat[k].quaternion().coords;
        let same = ba.id[k] == bb.id[k]
            && bits3(&ba.pos[k]) == bits3(&bb.pos[k])
            && bits3(&ba.vel[k]) == bits3(&bb.vel[k])
            && bits3(&ba.ang_mom[k]) == bits3(&bb.ang_mom[k])
            && bits3(&ba.omega[k]) == bits3(&bb.omega[k])
            && bits3(&ba.force[k]) == bits3(&bb.force[k])
            && bits3(&ba.torque[k]) == bits3(&bb.torque[k])
            && qa
                .iter()
                .zip(qb.iter())
                .all(|(x, y)| x.to_bits() == y.to_bits());
        if !same {
            return Some(format!("body {k} (id {}) state differs", ba.id[k]));
        }
    }
    if ba.member_particle != bb.member_particle || ba.member_start != bb.member_start {
        return Some("member table differs".into());
    }
    if a.world.images[..a.world.images.len().min(n)]
        != b.world.images[..b.world.images.len().min(n)]
    {
        return Some("image codes differ".into());
    }
    if a.world.body_images != b.world.body_images {
        return Some("body image codes differ".into());
    }
    if a.world.next_id != b.world.next_id {
        return Some("next id differs".into());
    }
    if tracker(a) != tracker(b) {
        return Some(format!("tracker state {} vs {}", tracker(a), tracker(b)));
    }
    if a.rebuilds != b.rebuilds {
        return Some(format!("rebuild count {} vs {}", a.rebuilds, b.rebuilds));
    }
    None
}

/// Runs `total` steps straight, and `at` steps + save + load into a fresh
/// simulation + the rest, comparing the two after every resumed step.
fn resume_check(
    name: &str,
    bed: Bed,
    settings: SimSettings,
    at: u64,
    total: u64,
) -> Result<(), String> {
    let dir = scratch(name);
    let path = dir.join("state.ckpt");
    let mut straight = build(bed, settings.clone());
    straight
        .run_steps(at)
        .map_err(|a| format!("straight run: {a:?}"))?;
    {
        let mut first = build(bed, settings.clone());
        first
            .run_steps(at)
            .map_err(|a| format!("first half: {a:?}"))?;
        save_checkpoint(&path, &first, HASH).map_err(|e| e.to_string())?;
    }
    let mut resumed = build(bed, settings);
    load_checkpoint(&path, &mut resumed, HASH).map_err(|e| e.to_string())?;
    for step in at..total {
        straight
            .step()
            .map_err(|a| format!("straight run: {a:?}"))?;
        resumed.step().map_err(|a| format!("resumed run: {a:?}"))?;
        if let Some(d) = first_difference(&straight, &resumed) {
            return Err(format!(
                "{name}: resumed at step {at}, first difference after step {}: {d}",
                step + 1
            ));
        }
    }
    let stats = (
        straight.stats().pair_contacts,
        straight.stats().wall_contacts,
        straight.rebuilds,
    );
    eprintln!(
        "{name}: identical over steps {at}..{total} (pair, wall contacts, rebuilds: {stats:?})"
    );
    Ok(())
}

// ---------------------------------------------------------------------------
// Resume to the same bits
// ---------------------------------------------------------------------------

#[test]
fn resumed_run_matches_uninterrupted_run_bit_for_bit() {
    resume_check("resume-bed", BED, settings(), 150, 300).unwrap();
}

#[test]
fn resume_matches_without_reordering_and_without_rolling_history() {
    let s = SimSettings {
        sort_every: 0,
        rolling: RollingModel::None,
        ..settings()
    };
    resume_check("resume-nosort", BED, s, 150, 300).unwrap();
}

#[test]
fn resume_matches_when_the_restore_falls_on_a_reordering_rebuild() {
    // With sort_every = 2 every other rebuild reorders; resuming at two
    // different steps puts the checkpoint's rebuild count on both parities.
    let s = SimSettings {
        sort_every: 2,
        ..settings()
    };
    resume_check("resume-sort2-a", BED, s.clone(), 100, 250).unwrap();
    resume_check("resume-sort2-b", BED, s, 150, 300).unwrap();
}

#[test]
fn resume_matches_with_two_threads() {
    let s = SimSettings {
        threads: 2,
        ..settings()
    };
    resume_check("resume-threads", BED, s, 150, 300).unwrap();
}

#[test]
fn resume_matches_with_clumps() {
    let bed = Bed {
        spheres: 144,
        dimers: 12,
        ..BED
    };
    resume_check("resume-clumps", bed, settings(), 150, 300).unwrap();
}

#[test]
fn resume_matches_when_every_rebuild_reorders() {
    let s = SimSettings {
        sort_every: 1,
        ..settings()
    };
    resume_check("resume-sort1", BED, s, 150, 300).unwrap();
}

#[test]
fn resume_matches_with_a_periodic_axis() {
    let bed = Bed {
        periodic_x: true,
        ..BED
    };
    resume_check("resume-periodic", bed, settings(), 150, 300).unwrap();
}

#[test]
fn resume_matches_with_spheres_outside_the_periodic_box_at_the_checkpoint() {
    // Spheres drift through the periodic x faces; they are wrapped back only
    // at rebuilds, so at the checkpoint some lie outside the box.
    //
    // Fails with the current engine: `Simulation::restore` rebuilds the
    // lists at once, and that rebuild's periodic wrap moves the outside
    // spheres by -L before the next drift, where the uninterrupted run wraps
    // them after it: (x - L) + v dt differs from (x + v dt) - L in the last
    // bit (sphere id 11 after step 101: x 8.88346333013934e-5 vs
    // 8.883463330139366e-5). Passes once `restore` only stores the history
    // for the next step's rebuild.
    let bed = Bed {
        periodic_x: true,
        x0: 0.0098,
        drift_x: 0.3,
        agitation: 0.05,
        ..BED
    };
    let mut probe = build(bed, settings());
    probe.run_steps(100).unwrap();
    let p = &probe.world.particles;
    let outside = (0..p.owned())
        .filter(|&i| !(0.0..BOX).contains(&p.pos[i].x))
        .count();
    assert!(
        outside > 0,
        "test premise: some sphere must be outside the periodic box at the checkpoint"
    );
    resume_check("resume-periodic-outside", bed, settings(), 100, 250).unwrap();
}

#[test]
fn resume_matches_at_step_zero() {
    resume_check("resume-zero", BED, settings(), 0, 120).unwrap();
}

// ---------------------------------------------------------------------------
// Checkpoint contents
// ---------------------------------------------------------------------------

#[test]
fn checkpoint_round_trip_reproduces_every_column() {
    let dir = scratch("ckpt-roundtrip");
    let path = dir.join("a.ckpt");
    let bed = Bed {
        spheres: 120,
        dimers: 6,
        ..BED
    };
    let mut a = build(bed, settings());
    a.run_steps(100).unwrap();
    a.world.mass_balance.charged = 1.25;
    a.world.mass_balance.removed_raceway = 0.1 + 0.2;
    a.world.mass_balance.removed_count = 3;
    a.world.pending.push(Change::RemoveSphere {
        index: 4,
        reason: RemovalReason::Raceway,
    });
    a.world.pending.push(Change::Resize {
        index: 7,
        radius: 0.0049,
    });
    let history = a.history();
    assert!(
        !history.pairs.is_empty() && !history.walls.is_empty(),
        "the test bed must have contact history"
    );
    save_checkpoint(&path, &a, HASH).unwrap();

    let mut b = build(bed, settings());
    load_checkpoint(&path, &mut b, HASH).unwrap();
    if let Some(d) = first_difference(&a, &b) {
        panic!("restored state differs: {d}");
    }
    let (pa, pb) = (&a.world.particles, &b.world.particles);
    assert_eq!(pa.owned(), pb.owned());
    let (ba, bb) = (&a.world.bodies, &b.world.bodies);
    assert_eq!(ba.inertia, bb.inertia);
    assert_eq!(
        ba.mass.iter().map(|m| m.to_bits()).collect::<Vec<_>>(),
        bb.mass.iter().map(|m| m.to_bits()).collect::<Vec<_>>()
    );
    assert_eq!(ba.template, bb.template);
    assert_eq!(ba.member_offset, bb.member_offset);
    let (ma, mb) = (&a.world.mass_balance, &b.world.mass_balance);
    assert_eq!(
        (
            ma.charged.to_bits(),
            ma.removed_raceway.to_bits(),
            ma.removed_count
        ),
        (
            mb.charged.to_bits(),
            mb.removed_raceway.to_bits(),
            mb.removed_count
        )
    );
    assert_eq!(
        format!("{:?}", a.world.pending),
        format!("{:?}", b.world.pending)
    );
    let hb = b.history();
    assert_eq!(history.pairs, hb.pairs);
    assert_eq!(history.walls, hb.walls);
    assert_eq!(tracker(&a), tracker(&b));
    assert_eq!(a.rebuilds, b.rebuilds);
}

#[test]
fn effect_state_floats_survive_exactly() {
    // Awkward doubles: sub-normals, near-max, values with 17 significant
    // digits, which JSON text may round on reading.
    let dir = scratch("ckpt-floats");
    let path = dir.join("f.ckpt");
    let mut rng = Rng(42);
    let mut values: Vec<f64> = vec![
        5e-324,
        2.2250738585072014e-308,
        1.7976931348623157e308,
        0.1 + 0.2,
        -0.0,
        1.0 / 3.0,
    ];
    values.extend(
        (0..200).map(|_| {
            f64::from_bits((rng.next() * (u64::MAX as f64)) as u64 & 0x7fef_ffff_ffff_ffff)
        }),
    );
    let mut a = build(Bed { spheres: 8, ..BED }, settings());
    a.run_steps(2).unwrap();
    for fx in a.effects_mut() {
        if fx.name() == "tracker" {
            fx.restore(&json!({ "sum": values[3], "steps": 2, "last": values }))
                .unwrap();
        }
    }
    save_checkpoint(&path, &a, HASH).unwrap();
    let mut b = build(Bed { spheres: 8, ..BED }, settings());
    load_checkpoint(&path, &mut b, HASH).unwrap();
    let got: Vec<u64> = tracker(&b)["last"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap().to_bits())
        .collect();
    let want: Vec<u64> = values.iter().map(|v| v.to_bits()).collect();
    assert_eq!(got, want);
}

fn fnv1a64(data: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in data {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// A checkpoint file with its payload replaced and the header made to fit,
/// so that the decoder (not the checksum) meets the damage.
fn with_payload(file: &[u8], payload: &[u8]) -> Vec<u8> {
    let mut out = file[..32].to_vec();
    out[16..24].copy_from_slice(&(payload.len() as u64).to_le_bytes());
    out[24..32].copy_from_slice(&fnv1a64(payload).to_le_bytes());
    out.extend_from_slice(payload);
    out
}

#[test]
fn truncated_or_corrupt_checkpoint_is_an_error_not_a_panic() {
    let dir = scratch("ckpt-corrupt");
    let good = dir.join("good.ckpt");
    let bad = dir.join("bad.ckpt");
    let bed = Bed {
        spheres: 30,
        dimers: 2,
        ..BED
    };
    let mut a = build(bed, settings());
    a.run_steps(20).unwrap();
    save_checkpoint(&good, &a, HASH).unwrap();
    let bytes = std::fs::read(&good).unwrap();
    assert_eq!(&bytes[..8], b"HOOGCKPT");
    assert_eq!(
        u32::from_le_bytes(bytes[8..12].try_into().unwrap()),
        CHECKPOINT_VERSION
    );

    let mut fresh = build(bed, settings());
    let before = fresh.world.particles.pos.clone();
    // Truncated anywhere, as a killed copy would leave it.
    for len in (0..bytes.len()).step_by(7).chain([bytes.len() - 1]) {
        std::fs::write(&bad, &bytes[..len]).unwrap();
        match load_checkpoint(&bad, &mut fresh, HASH) {
            Err(CheckpointError::Truncated { path, .. }) => assert_eq!(path, bad),
            other => panic!("truncated at {len} of {} bytes: {other:?}", bytes.len()),
        }
    }
    // One flipped bit in the data: the checksum catches it.
    for at in [32, 40, bytes.len() / 2, bytes.len() - 1] {
        let mut b = bytes.clone();
        b[at] ^= 0x10;
        std::fs::write(&bad, &b).unwrap();
        let e = load_checkpoint(&bad, &mut fresh, HASH).unwrap_err();
        assert!(
            matches!(e, CheckpointError::Corrupt { .. }),
            "flip at {at}: {e}"
        );
        assert!(e.to_string().contains("checksum"), "{e}");
    }
    // Not a checkpoint at all, or of a future version.
    std::fs::write(&bad, b"{\"not\": \"a checkpoint\"}").unwrap();
    assert!(matches!(
        load_checkpoint(&bad, &mut fresh, HASH),
        Err(CheckpointError::NotACheckpoint { .. })
    ));
    let mut b = bytes.clone();
    b[8] = 99;
    std::fs::write(&bad, &b).unwrap();
    let e = load_checkpoint(&bad, &mut fresh, HASH).unwrap_err();
    assert!(
        matches!(e, CheckpointError::Version { found: 99, .. }),
        "{e}"
    );
    // Damage behind a valid checksum: the decoder itself must refuse it.
    let payload = &bytes[32..];
    for len in (0..payload.len()).step_by(5) {
        std::fs::write(&bad, with_payload(&bytes, &payload[..len])).unwrap();
        assert!(
            load_checkpoint(&bad, &mut fresh, HASH).is_err(),
            "payload cut at {len}"
        );
    }
    let mut rng = Rng(7);
    for _ in 0..300 {
        let mut p = payload.to_vec();
        let at = (rng.next() * p.len() as f64) as usize % p.len();
        p[at] = (rng.next() * 256.0) as u8;
        std::fs::write(&bad, with_payload(&bytes, &p)).unwrap();
        // Any outcome but a panic is fine. (Stepping an accepted state is
        // not tried: a velocity made 1e50 m/s by a flipped exponent is a
        // valid number, and the engine's answer to it is its own business.)
        let mut probe = build(bed, settings());
        let _ = load_checkpoint(&bad, &mut probe, HASH);
    }
    let mut extra = payload.to_vec();
    extra.push(0);
    std::fs::write(&bad, with_payload(&bytes, &extra)).unwrap();
    assert!(matches!(
        load_checkpoint(&bad, &mut fresh, HASH),
        Err(CheckpointError::Corrupt { .. })
    ));
    // A failed load leaves the simulation as it was.
    assert_eq!(fresh.world.particles.pos, before);
    assert!(matches!(
        load_checkpoint(&dir.join("missing.ckpt"), &mut fresh, HASH),
        Err(CheckpointError::Read { .. })
    ));
}

#[test]
fn checkpoint_of_another_scene_is_refused_naming_both_hashes() {
    let dir = scratch("ckpt-scene");
    let path = dir.join("a.ckpt");
    let mut a = build(Bed { spheres: 10, ..BED }, settings());
    a.run_steps(5).unwrap();
    save_checkpoint(&path, &a, "aaaa1111").unwrap();
    let mut b = build(Bed { spheres: 10, ..BED }, settings());
    let e = load_checkpoint(&path, &mut b, "bbbb2222").unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, CheckpointError::SceneMismatch { .. }), "{msg}");
    assert!(
        msg.contains("aaaa1111") && msg.contains("bbbb2222") && msg.contains("a.ckpt"),
        "{msg}"
    );
}

#[test]
fn checkpoint_that_does_not_fit_the_scene_is_refused() {
    let dir = scratch("ckpt-fit");
    let path = dir.join("a.ckpt");
    let mut a = build(Bed { spheres: 10, ..BED }, settings());
    a.run_steps(5).unwrap();
    save_checkpoint(&path, &a, HASH).unwrap();
    // Other effects on.
    let mut b = build(
        Bed {
            spheres: 10,
            with_tracker: false,
            ..BED
        },
        settings(),
    );
    let e = load_checkpoint(&path, &mut b, HASH).unwrap_err();
    assert!(
        matches!(e, CheckpointError::Mismatch { .. }) && e.to_string().contains("tracker"),
        "{e}"
    );
    // Another time step.
    let mut c = build(
        Bed { spheres: 10, ..BED },
        SimSettings {
            dt: 1e-5,
            ..settings()
        },
    );
    let e = load_checkpoint(&path, &mut c, HASH).unwrap_err();
    assert!(e.to_string().contains("time step"), "{e}");
}

// ---------------------------------------------------------------------------
// Atomic writes
// ---------------------------------------------------------------------------

#[test]
fn atomic_write_keeps_the_old_file_when_the_writer_fails() {
    let dir = scratch("atomic");
    let path = dir.join("frame.vtp");
    write_atomic(&path, b"old complete file").unwrap();
    let e = write_atomic_with(&path, |w| {
        use std::io::Write;
        w.write_all(&[b'x'; 200_000])?;
        Err(std::io::Error::other("the frame writer gave up"))
    })
    .unwrap_err();
    assert!(
        e.to_string().contains("frame.vtp") && e.to_string().contains("gave up"),
        "{e}"
    );
    assert_eq!(std::fs::read(&path).unwrap(), b"old complete file");
    let names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names.len(), 1, "temporary file left behind: {names:?}");
    write_atomic(&path, b"new").unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), b"new");
    // A directory that does not exist is an error naming the file.
    let e = write_atomic(&dir.join("no/such/dir/f.csv"), b"x").unwrap_err();
    assert!(e.to_string().contains("f.csv"), "{e}");
}

// ---------------------------------------------------------------------------
// CSV and PVD
// ---------------------------------------------------------------------------

#[test]
fn csv_resume_drops_rows_after_the_resume_time() {
    let dir = scratch("csv");
    let path = dir.join("series.csv");
    let cols = ["time", "kinetic_energy", "height"];
    let mut csv = CsvSeries::create(&path, &cols).unwrap();
    for k in 0..6 {
        let t = k as f64 * 0.1;
        csv.row(&[t, 1.0 / (k as f64 + 3.0), 1e-7 * k as f64])
            .unwrap();
    }
    assert!(matches!(
        csv.row(&[1.0]),
        Err(CsvError::RowLength {
            got: 1,
            expected: 3,
            ..
        })
    ));
    drop(csv);
    // A torn last line, as a killed run leaves it.
    let mut text = std::fs::read_to_string(&path).unwrap();
    text.push_str("0.6,0.1");
    std::fs::write(&path, &text).unwrap();

    let t_resume = 3.0 * 0.1;
    let mut csv = CsvSeries::open_resume(&path, &cols, t_resume).unwrap();
    csv.row(&[0.4, 7.0, 8.0]).unwrap();
    drop(csv);
    let text = std::fs::read_to_string(&path).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "time,kinetic_energy,height");
    let times: Vec<f64> = lines[1..]
        .iter()
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(times, vec![0.0, 0.1, 0.2, 0.30000000000000004, 0.4]);
    assert_eq!(*lines.last().unwrap(), "0.4,7,8");
    // Values read back to the same bits.
    let second: f64 = lines[2].split(',').nth(1).unwrap().parse().unwrap();
    assert_eq!(second.to_bits(), (1.0f64 / 4.0).to_bits());
    let tiny: f64 = lines[2].split(',').nth(2).unwrap().parse().unwrap();
    assert_eq!(tiny.to_bits(), 1e-7f64.to_bits());

    let e = CsvSeries::open_resume(&path, &["time", "other"], 1.0).unwrap_err();
    assert!(matches!(e, CsvError::HeaderMismatch { .. }), "{e}");
    assert!(
        e.to_string().contains("series.csv") && e.to_string().contains("time,other"),
        "{e}"
    );
    assert!(matches!(
        CsvSeries::create(&path, &[]),
        Err(CsvError::BadColumns { .. })
    ));
    assert!(matches!(
        CsvSeries::create(&path, &["a,b"]),
        Err(CsvError::BadColumns { .. })
    ));
}

#[test]
fn pvd_lists_frames_and_resume_drops_later_ones() {
    let dir = scratch("pvd");
    let path = dir.join("spheres.pvd");
    let mut pvd = PvdSeries::new(&path);
    for k in 0..5 {
        pvd.add(k as f64 * 0.01, &format!("frames/spheres_{k:06}.vtp"))
            .unwrap();
    }
    let text = std::fs::read_to_string(&path).unwrap();
    let root = parse_xml(&text).unwrap();
    assert_eq!(root.name, "VTKFile");
    assert_eq!(root.attr("type"), Some("Collection"));
    let sets = &root.child("Collection").unwrap().children;
    assert_eq!(sets.len(), 5);
    assert_eq!(sets[2].attr("file"), Some("frames/spheres_000002.vtp"));
    assert_eq!(
        sets[2].attr("timestep").unwrap().parse::<f64>().unwrap(),
        0.02
    );

    let pvd = PvdSeries::open_resume(&path, 0.02).unwrap();
    assert_eq!(pvd.entries().len(), 3);
    let root = parse_xml(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(root.child("Collection").unwrap().children.len(), 3);
    assert!(pvd.clone().add(f64::NAN, "x.vtp").is_err());
}

// ---------------------------------------------------------------------------
// VTP
// ---------------------------------------------------------------------------

#[test]
fn spheres_vtp_is_xml_and_decodes_to_the_written_state() {
    let dir = scratch("vtp");
    let path = dir.join("spheres.vtp");
    let bed = Bed {
        spheres: 37,
        dimers: 3,
        ..BED
    };
    let mut sim = build(bed, settings());
    sim.run_steps(3).unwrap();
    let p = &sim.world.particles;
    let n = p.owned();
    let temperature: Vec<f64> = (0..n).map(|i| 300.0 + i as f64 / 7.0).collect();
    let force: Vec<Vec3> = p.force[..n].to_vec();
    let extra = ExtraColumns {
        scalars: &[("temperature", &temperature)],
        vectors: &[("contact_force", &force)],
    };
    write_spheres_vtp(&path, p, extra).unwrap();

    let text = std::fs::read_to_string(&path).unwrap();
    let root = parse_xml(&text).unwrap();
    assert_eq!(root.name, "VTKFile");
    assert_eq!(root.attr("type"), Some("PolyData"));
    assert_eq!(root.attr("header_type"), Some("UInt64"));
    let piece = root.child("PolyData").unwrap().child("Piece").unwrap();
    assert_eq!(piece.attr("NumberOfPoints"), Some(n.to_string().as_str()));
    assert_eq!(piece.attr("NumberOfVerts"), Some(n.to_string().as_str()));

    let points = array_f64(piece.child("Points").unwrap().children.first().unwrap(), 3);
    let want: Vec<f64> = p.pos[..n].iter().flat_map(|v| [v.x, v.y, v.z]).collect();
    assert_eq!(bits(&points), bits(&want));
    let verts = piece.child("Verts").unwrap();
    let offsets = array_i64(
        verts
            .children
            .iter()
            .find(|c| c.attr("Name") == Some("offsets"))
            .unwrap(),
    );
    assert_eq!(offsets, (1..=n as i64).collect::<Vec<_>>());

    let pd = piece.child("PointData").unwrap();
    let field = |name: &str| {
        pd.children
            .iter()
            .find(|c| c.attr("Name") == Some(name))
            .unwrap_or_else(|| panic!("no {name}"))
    };
    assert_eq!(field("id").attr("type"), Some("UInt64"));
    let ids: Vec<u64> = decode_array(field("id"))
        .chunks_exact(8)
        .map(|c| u64::from_le_bytes(c.try_into().unwrap()))
        .collect();
    assert_eq!(ids, p.id[..n].to_vec());
    assert_eq!(bits(&array_f64(field("radius"), 1)), bits(&p.radius[..n]));
    let vel: Vec<f64> = p.vel[..n].iter().flat_map(|v| [v.x, v.y, v.z]).collect();
    assert_eq!(bits(&array_f64(field("velocity"), 3)), bits(&vel));
    let body = array_i64(field("body"));
    let want_body: Vec<i64> = p.body[..n]
        .iter()
        .map(|&b| if b == NO_BODY { -1 } else { b as i64 })
        .collect();
    assert_eq!(body, want_body);
    assert!(body.contains(&-1) && body.contains(&2));
    let material: Vec<u16> = decode_array(field("material"))
        .chunks_exact(2)
        .map(|c| u16::from_le_bytes([c[0], c[1]]))
        .collect();
    assert_eq!(
        material,
        p.material[..n].iter().map(|m| m.0).collect::<Vec<_>>()
    );
    let tag: Vec<u32> = decode_array(field("tag"))
        .chunks_exact(4)
        .map(|c| u32::from_le_bytes(c.try_into().unwrap()))
        .collect();
    assert_eq!(tag, p.tag[..n].to_vec());
    assert_eq!(
        bits(&array_f64(field("temperature"), 1)),
        bits(&temperature)
    );
    let f: Vec<f64> = force.iter().flat_map(|v| [v.x, v.y, v.z]).collect();
    assert_eq!(bits(&array_f64(field("contact_force"), 3)), bits(&f));

    // A column of the wrong length names itself and keeps the old frame.
    let short = vec![1.0; n - 1];
    let e = write_spheres_vtp(
        &path,
        p,
        ExtraColumns {
            scalars: &[("short", &short)],
            vectors: &[],
        },
    )
    .unwrap_err();
    assert!(
        matches!(e, VtpError::ColumnLength { .. }) && e.to_string().contains("short"),
        "{e}"
    );
    assert_eq!(std::fs::read_to_string(&path).unwrap(), text);

    // Bodies.
    let bpath = dir.join("bodies.vtp");
    write_bodies_vtp(&bpath, &sim.world.bodies, ExtraColumns::default()).unwrap();
    let root = parse_xml(&std::fs::read_to_string(&bpath).unwrap()).unwrap();
    let piece = root.child("PolyData").unwrap().child("Piece").unwrap();
    assert_eq!(piece.attr("NumberOfPoints"), Some("3"));
    let b = &sim.world.bodies;
    let centres = array_f64(piece.child("Points").unwrap().children.first().unwrap(), 3);
    assert_eq!(
        bits(&centres),
        bits(
            &b.pos
                .iter()
                .flat_map(|v| [v.x, v.y, v.z])
                .collect::<Vec<_>>()
        )
    );
    let pd = piece.child("PointData").unwrap();
    let orientation = pd
        .children
        .iter()
        .find(|c| c.attr("Name") == Some("orientation"))
        .unwrap();
    let q = array_f64(orientation, 4);
    assert_eq!(
        bits(&q),
        bits(
            &b.quat
                .iter()
                .flat_map(|q| [q.w, q.i, q.j, q.k])
                .collect::<Vec<_>>()
        )
    );
}

#[test]
fn large_bed_frame_writes_quickly() {
    // Not a timing assertion (see STYLE): prints the figure for the record.
    let dir = scratch("vtp-large");
    let mut w = World::new(materials(), WallSet::default(), Vec3::zeros(), RADIUS);
    let mut rng = Rng(3);
    for k in 0..25_000 {
        w.add_sphere(SphereInit {
            pos: Vec3::new(rng.next(), rng.next(), rng.next()),
            vel: Vec3::new(rng.sym(1.0), rng.sym(1.0), rng.sym(1.0)),
            omega: Vec3::zeros(),
            radius: RADIUS,
            mass: 1e-3,
            material: MaterialId(0),
            body: NO_BODY,
            tag: k % 4,
        });
    }
    let t = std::time::Instant::now();
    write_spheres_vtp(&dir.join("big.vtp"), &w.particles, ExtraColumns::default()).unwrap();
    let len = std::fs::metadata(dir.join("big.vtp")).unwrap().len();
    eprintln!("25k-sphere frame: {len} bytes in {:?}", t.elapsed());
    let root = parse_xml(&std::fs::read_to_string(dir.join("big.vtp")).unwrap()).unwrap();
    let piece = root.child("PolyData").unwrap().child("Piece").unwrap();
    assert_eq!(piece.attr("NumberOfPoints"), Some("25000"));
}

// ---------------------------------------------------------------------------
// summary.json
// ---------------------------------------------------------------------------

#[test]
fn summary_json_holds_the_run_account() {
    let dir = scratch("summary");
    let path = dir.join("summary.json");
    let mut sim = build(
        Bed {
            spheres: 40,
            dimers: 2,
            ..BED
        },
        settings(),
    );
    sim.run_steps(30).unwrap();
    let scene = SceneInfo {
        name: "bed".into(),
        file: "scenes/bed.toml".into(),
        hash: HASH.into(),
        seed: 7,
    };
    let mut s = Summary::from_simulation(&sim, &scene, 0.5, 30);
    s.extra.insert("note".into(), json!("test"));
    write_summary(&path, &s).unwrap();
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(v["hoogoven_version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(v["scene_hash"], HASH);
    assert_eq!(v["seed"], 7);
    assert_eq!(v["threads"], 1);
    assert_eq!(v["effects"], json!(["clumps", "tracker"]));
    assert_eq!(
        v["counts"],
        json!({ "spheres": 44, "bodies": 2, "particles": 42, "wall_primitives": 5 })
    );
    assert_eq!(v["steps"], 30);
    assert_eq!(v["throughput"].as_f64().unwrap(), 42.0 * 30.0 / 0.5);
    let stages = v["wall_time"]["stages"].as_object().unwrap();
    assert!(
        stages.contains_key("contact") && stages.contains_key("tracker"),
        "{stages:?}"
    );
    assert!(v["energy"]["kinetic"].as_f64().unwrap() > 0.0);
    assert_eq!(v["observables"]["tracker"]["steps"], 30);
    assert!(v["mass_balance"].is_object() && v["anomalies"].is_array());
    assert_eq!(v["extra"]["note"], "test");
    let _ = io::summary::stage_seconds(&sim.timers);
}

// ---------------------------------------------------------------------------
// Small XML parser and base64 decoder, independent of the writer
// ---------------------------------------------------------------------------

#[derive(Debug, Default)]
struct Element {
    name: String,
    attrs: Vec<(String, String)>,
    children: Vec<Element>,
    text: String,
}

impl Element {
    fn attr(&self, name: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|a| a.0 == name)
            .map(|a| a.1.as_str())
    }
    fn child(&self, name: &str) -> Option<&Element> {
        self.children.iter().find(|c| c.name == name)
    }
}

/// Parses a well-formed XML document (elements, attributes, text, the
/// standard entities, an optional declaration); any violation is an error.
fn parse_xml(s: &str) -> Result<Element, String> {
    let b = s.as_bytes();
    let mut i = 0;
    let skip_ws = |i: &mut usize| {
        while *i < b.len() && b[*i].is_ascii_whitespace() {
            *i += 1;
        }
    };
    if s.starts_with("<?xml") {
        i = s.find("?>").ok_or("unterminated declaration")? + 2;
    }
    skip_ws(&mut i);
    let root = parse_element(b, &mut i)?;
    skip_ws(&mut i);
    if i != b.len() {
        return Err(format!("content after the root element at byte {i}"));
    }
    Ok(root)
}

fn is_name(c: u8) -> bool {
    c.is_ascii_alphanumeric() || matches!(c, b'_' | b'-' | b'.' | b':')
}

fn parse_name(b: &[u8], i: &mut usize) -> Result<String, String> {
    let start = *i;
    while *i < b.len() && is_name(b[*i]) {
        *i += 1;
    }
    if start == *i || b[start].is_ascii_digit() {
        return Err(format!("expected a name at byte {start}"));
    }
    Ok(String::from_utf8_lossy(&b[start..*i]).into_owned())
}

fn check_text(t: &str) -> Result<String, String> {
    let mut out = String::new();
    let mut rest = t;
    while let Some(k) = rest.find('&') {
        out.push_str(&rest[..k]);
        let end = rest[k..].find(';').ok_or("unterminated entity")? + k;
        out.push_str(match &rest[k + 1..end] {
            "amp" => "&",
            "lt" => "<",
            "gt" => ">",
            "quot" => "\"",
            "apos" => "'",
            other => return Err(format!("unknown entity &{other};")),
        });
        rest = &rest[end + 1..];
    }
    out.push_str(rest);
    Ok(out)
}

fn parse_element(b: &[u8], i: &mut usize) -> Result<Element, String> {
    if b.get(*i) != Some(&b'<') {
        return Err(format!("expected '<' at byte {i}"));
    }
    *i += 1;
    let mut el = Element {
        name: parse_name(b, i)?,
        ..Default::default()
    };
    loop {
        let had_ws = *i < b.len() && b[*i].is_ascii_whitespace();
        while *i < b.len() && b[*i].is_ascii_whitespace() {
            *i += 1;
        }
        match b.get(*i) {
            Some(b'/') => {
                if b.get(*i + 1) != Some(&b'>') {
                    return Err(format!("expected '/>' at byte {i}"));
                }
                *i += 2;
                return Ok(el);
            }
            Some(b'>') => {
                *i += 1;
                break;
            }
            Some(_) if had_ws => {
                let name = parse_name(b, i)?;
                if b.get(*i) != Some(&b'=') {
                    return Err(format!("expected '=' after attribute {name}"));
                }
                *i += 1;
                let q = *b.get(*i).ok_or("end of input in attribute")?;
                if q != b'"' && q != b'\'' {
                    return Err(format!("attribute {name} is not quoted"));
                }
                *i += 1;
                let start = *i;
                while *i < b.len() && b[*i] != q {
                    if b[*i] == b'<' {
                        return Err(format!("'<' in attribute {name}"));
                    }
                    *i += 1;
                }
                let raw = std::str::from_utf8(&b[start..*i]).map_err(|e| e.to_string())?;
                *i += 1;
                if el.attrs.iter().any(|a| a.0 == name) {
                    return Err(format!("duplicate attribute {name}"));
                }
                el.attrs.push((name, check_text(raw)?));
            }
            _ => return Err(format!("bad tag syntax at byte {i}")),
        }
    }
    loop {
        let start = *i;
        while *i < b.len() && b[*i] != b'<' {
            *i += 1;
        }
        el.text.push_str(&check_text(
            std::str::from_utf8(&b[start..*i]).map_err(|e| e.to_string())?,
        )?);
        if *i >= b.len() {
            return Err(format!("element {} not closed", el.name));
        }
        if b.get(*i + 1) == Some(&b'/') {
            *i += 2;
            let name = parse_name(b, i)?;
            if name != el.name {
                return Err(format!("</{name}> closes <{}>", el.name));
            }
            while *i < b.len() && b[*i].is_ascii_whitespace() {
                *i += 1;
            }
            if b.get(*i) != Some(&b'>') {
                return Err("expected '>'".into());
            }
            *i += 1;
            return Ok(el);
        }
        el.children.push(parse_element(b, i)?);
    }
}

fn base64_decode(s: &str) -> Vec<u8> {
    let val = |c: u8| -> u32 {
        match c {
            b'A'..=b'Z' => (c - b'A') as u32,
            b'a'..=b'z' => (c - b'a' + 26) as u32,
            b'0'..=b'9' => (c - b'0' + 52) as u32,
            b'+' => 62,
            b'/' => 63,
            _ => panic!("not base64: {:?}", c as char),
        }
    };
    let clean: Vec<u8> = s.bytes().filter(|c| !c.is_ascii_whitespace()).collect();
    assert_eq!(clean.len() % 4, 0, "base64 length");
    let mut out = Vec::new();
    for g in clean.chunks_exact(4) {
        let pad = g.iter().filter(|&&c| c == b'=').count();
        let v = g
            .iter()
            .take(4 - pad)
            .enumerate()
            .fold(0u32, |acc, (k, &c)| acc | val(c) << (18 - 6 * k));
        let bytes = [(v >> 16) as u8, (v >> 8) as u8, v as u8];
        out.extend_from_slice(&bytes[..3 - pad]);
    }
    out
}

/// The values of an inline binary DataArray, after checking its header.
fn decode_array(el: &Element) -> Vec<u8> {
    assert_eq!(el.name, "DataArray");
    assert_eq!(el.attr("format"), Some("binary"));
    let raw = base64_decode(&el.text);
    let declared = u64::from_le_bytes(raw[..8].try_into().unwrap()) as usize;
    assert_eq!(declared, raw.len() - 8, "header of {:?}", el.attr("Name"));
    raw[8..].to_vec()
}

fn array_f64(el: &Element, components: usize) -> Vec<f64> {
    assert_eq!(el.attr("type"), Some("Float64"));
    assert_eq!(
        el.attr("NumberOfComponents"),
        Some(components.to_string().as_str())
    );
    decode_array(el)
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect()
}

fn array_i64(el: &Element) -> Vec<i64> {
    assert_eq!(el.attr("type"), Some("Int64"));
    decode_array(el)
        .chunks_exact(8)
        .map(|c| i64::from_le_bytes(c.try_into().unwrap()))
        .collect()
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

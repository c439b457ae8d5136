//! Engine properties of the full simulator, each on a small scene:
//!
//! 1. the neighbor list equals a brute-force enumeration (polydisperse
//!    spheres, clumps, periodic axes, a box thinner than two ranges);
//! 2. the same bits for 1 and 2 threads, and for two runs with one count;
//! 3. contact history survives rebuilds and reorders, with the right sign
//!    when the dense order of a pair flips (pairs and walls);
//! 4. rigid clumps: |q| = 1, angular momentum and rotational energy in free
//!    flight, a clump dropped on a plane comes to rest;
//! 5. periodic boundaries: a clump across a face touches a sphere on the
//!    other side, momentum is conserved in a periodic box, a pair that
//!    crosses a face keeps its history;
//! 6. scene errors name the field, the value and what would be valid.
//!
//! Tolerances are stated at each assertion. Every scene uses fixed seeds.

use hoogoven_core::contact::NormalForceLimit;
use hoogoven_fullsim::bodies::{BodyInit, clump_mass_properties, world_inertia_times};
use hoogoven_fullsim::effects::Effect;
use hoogoven_fullsim::effects::clumps::ClumpEffect;
use hoogoven_fullsim::effects::periodic::PeriodicEffect;
use hoogoven_fullsim::force::RollingModel;
use hoogoven_fullsim::force::SimdPath;
use hoogoven_fullsim::materials::{Interaction, Material, MaterialTable};
use hoogoven_fullsim::neighbor::build_neighbor_list;
use hoogoven_fullsim::particles::{MaterialId, NO_BODY, SphereInit};
use hoogoven_fullsim::scene::{BuiltScene, build_scene, parse_scene};
use hoogoven_fullsim::sim::{SimSettings, Simulation};
use hoogoven_fullsim::walls::{WallSet, WallShape};
use hoogoven_fullsim::world::World;
use hoogoven_fullsim::{Quat, Vec3};
use std::collections::BTreeSet;
use std::f64::consts::PI;
use std::path::Path;

// ---------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------

const DENSITY: f64 = 2500.0;

/// One material against itself [Pa, -, -, -].
fn table(
    shear_modulus: f64,
    restitution: f64,
    static_friction: f64,
    rolling_friction: f64,
) -> MaterialTable {
    MaterialTable::new(
        vec![Material {
            name: "m".into(),
            density: DENSITY,
            shear_modulus,
            poisson: 0.25,
        }],
        NormalForceLimit::None,
        move |_, _| Interaction {
            restitution,
            static_friction,
            rolling_friction,
        },
    )
}

fn settings(dt: f64, skin: f64, threads: usize) -> SimSettings {
    SimSettings {
        dt,
        skin,
        sort_every: 0,
        rebuild_every: 0,
        rolling: RollingModel::None,
        check_every: 100,
        max_speed: 100.0,
        threads,
        simd: hoogoven_fullsim::force::SimdPath::detect(),
    }
}

/// Adds a free sphere; returns its stable id.
fn ball(world: &mut World, pos: Vec3, vel: Vec3, r: f64) -> u64 {
    let mass = DENSITY * 4.0 / 3.0 * PI * r * r * r;
    let i = world.add_sphere(SphereInit {
        pos,
        vel,
        omega: Vec3::zeros(),
        radius: r,
        mass,
        material: MaterialId(0),
        body: NO_BODY,
        tag: 0,
    });
    world.particles.id[i]
}

/// Adds a rod of three spheres of radius `r` along the body x axis, centres
/// `spacing` apart; returns the body index.
fn rod(
    world: &mut World,
    pos: Vec3,
    vel: Vec3,
    quat: Quat,
    omega: Vec3,
    r: f64,
    spacing: f64,
) -> usize {
    let offsets = [
        Vec3::new(-spacing, 0.0, 0.0),
        Vec3::zeros(),
        Vec3::new(spacing, 0.0, 0.0),
    ];
    let (mass, _, principal, _) = clump_mass_properties(&offsets, &[r; 3], DENSITY, 64);
    // The rod is symmetric about its middle sphere: body x is the axis of
    // the smallest moment, y and z share the two larger ones.
    let mut m = [principal.x, principal.y, principal.z];
    m.sort_by(f64::total_cmp);
    let inertia = Vec3::new(m[0], m[1], m[2]);
    let members: Vec<(f64, Vec3)> = offsets.iter().map(|&o| (r, o)).collect();
    let b = BodyInit {
        pos,
        vel,
        quat,
        omega,
        mass,
        inertia,
        template: 0,
    };
    world.add_body(&b, &members, MaterialId(0), 0)
}

/// Dense index of the sphere with stable id `id`.
fn index_of(sim: &Simulation, id: u64) -> usize {
    let p = &sim.world.particles;
    (0..p.owned()).find(|&i| p.id[i] == id).expect("id present")
}

/// Tangential and (EPSD) rolling springs of the pair of stable ids (a, b),
/// oriented from a to b, and whether a owns the slot; `None` when the pair
/// has no slot.
fn pair_springs(sim: &Simulation, a: u64, b: u64) -> Option<(Vec3, Vec3, bool)> {
    let p = &sim.world.particles;
    let c = &sim.contacts;
    let roll = |k: usize| {
        if c.with_roll {
            c.roll[k]
        } else {
            Vec3::zeros()
        }
    };
    for i in 0..p.owned() {
        for k in c.list.range(i) {
            let j = c.list.nbr[k] as usize;
            if p.id[i] == a && p.id[j] == b {
                return Some((c.spring[k], roll(k), true));
            }
            if p.id[i] == b && p.id[j] == a {
                return Some((-c.spring[k], -roll(k), false));
            }
        }
    }
    None
}

/// Tangential spring of the pair (a, b) oriented from a; see [`pair_springs`].
fn pair_spring(sim: &Simulation, a: u64, b: u64) -> Option<(Vec3, bool)> {
    pair_springs(sim, a, b).map(|(s, _, owner)| (s, owner))
}

fn build(text: &str, threads: Option<usize>) -> BuiltScene {
    let spec = parse_scene(text, "engine.toml").unwrap_or_else(|e| panic!("{e}"));
    match build_scene(spec, "engine.toml", Path::new("."), threads) {
        Ok(b) => b,
        Err(e) => panic!("{e}"),
    }
}

fn rel_diff(a: Vec3, b: Vec3, scale: f64) -> f64 {
    (a - b).norm() / scale
}

// ---------------------------------------------------------------------------
// 1. Neighbor search equals brute force
// ---------------------------------------------------------------------------

/// A pair as (owned a, owned b, image of b in box lengths): the image of b
/// displaced by `image` lies within reach of a. Canonical: a < b, or a == b
/// with the first non-zero image component positive.
type Pair = (u32, u32, [i32; 3]);

fn canonical(a: u32, b: u32, image: [i32; 3]) -> Pair {
    let neg = [-image[0], -image[1], -image[2]];
    if a < b {
        (a, b, image)
    } else if a > b {
        (b, a, neg)
    } else if image > neg {
        (a, a, image)
    } else {
        (a, a, neg)
    }
}

/// Every pair of owned spheres (and periodic images up to two box lengths
/// away) with a gap below `skin`, excluding spheres of one body.
fn brute_force_pairs(world: &World, lengths: [Option<f64>; 3], skin: f64) -> BTreeSet<Pair> {
    let p = &world.particles;
    let n = p.owned();
    let range = |a: usize| if lengths[a].is_some() { -2..=2 } else { 0..=0 };
    let mut images = Vec::new();
    for x in range(0) {
        for y in range(1) {
            for z in range(2) {
                images.push([x, y, z]);
            }
        }
    }
    let mut out = BTreeSet::new();
    for i in 0..n {
        for j in i..n {
            if p.body[i] != NO_BODY && p.body[i] == p.body[j] {
                continue;
            }
            for &img in &images {
                if i == j && img == [0; 3] {
                    continue;
                }
                let shift = Vec3::new(
                    img[0] as f64 * lengths[0].unwrap_or(0.0),
                    img[1] as f64 * lengths[1].unwrap_or(0.0),
                    img[2] as f64 * lengths[2].unwrap_or(0.0),
                );
                let reach = p.radius[i] + p.radius[j] + skin;
                if (p.pos[j] + shift - p.pos[i]).norm_squared() < reach * reach {
                    out.insert(canonical(i as u32, j as u32, img));
                }
            }
        }
    }
    out
}

/// The engine's list as canonical pairs (ghosts resolved to their source and
/// image from positions, not from the engine's image codes); fails if a pair
/// is listed twice.
fn engine_pairs(sim: &Simulation, lengths: [Option<f64>; 3]) -> BTreeSet<Pair> {
    let p = &sim.world.particles;
    let owned = p.owned();
    let l = &sim.contacts.list;
    let total = p.len();
    assert_eq!(l.rows(), total, "one row per sphere, owned and ghost");
    // Every sphere has exactly one row position, slab by slab, in
    // increasing index within a slab.
    let mut seen = vec![false; total];
    for s in 0..l.slabs.count {
        let rows = &l.slab_rows[l.slab(s)];
        assert!(
            rows.windows(2).all(|w| w[0] < w[1]),
            "slab {s} not in index order"
        );
        for &a in rows {
            assert!(!seen[a as usize], "sphere {a} in two rows");
            seen[a as usize] = true;
            assert_eq!(l.slabs.of(&p.pos[a as usize]), s as u32);
        }
    }
    assert!(seen.iter().all(|&s| s), "a sphere has no row");
    let mut out = BTreeSet::new();
    let src = |a: usize| {
        if a < owned {
            a
        } else {
            sim.world.ghost_src[a - owned] as usize
        }
    };
    for a in 0..total {
        for k in l.range(a) {
            let b = l.nbr[k] as usize;
            let (sa, sb) = (l.slabs.of(&p.pos[a]), l.slabs.of(&p.pos[b]));
            // The pass writes only to its own slab and the next.
            assert!(
                (sa, a) < (sb, b) && sb <= sa + 1,
                "pair ({a}, {b}) in slabs {sa}, {sb} breaks the slab order"
            );
            assert!(!(a >= owned && b >= owned), "ghost-ghost pair ({a}, {b})");
            let pair = if a < owned && b < owned {
                canonical(a as u32, b as u32, [0; 3])
            } else {
                let (o, g) = if a < owned { (a, b) } else { (b, a) };
                let gs = src(g);
                assert!(
                    o < gs,
                    "ghost pair ({o}, ghost of {gs}) breaks the i < src rule"
                );
                let d = p.pos[g] - p.pos[gs];
                let img =
                    [0, 1, 2].map(|ax| lengths[ax].map_or(0, |len| (d[ax] / len).round() as i32));
                canonical(o as u32, gs as u32, img)
            };
            assert!(out.insert(pair), "pair {pair:?} listed twice");
        }
    }
    out
}

fn assert_list_matches_brute_force(
    sim: &Simulation,
    lengths: [Option<f64>; 3],
    what: &str,
) -> usize {
    let w = &sim.world;
    let engine = engine_pairs(sim, lengths);
    let brute = brute_force_pairs(w, lengths, sim.settings.skin);
    let describe = |set: Vec<&Pair>| -> String {
        set.iter()
            .take(5)
            .map(|&&(a, b, img)| {
                let p = &w.particles;
                format!(
                    "\n  ({a}: body {} at {:?} r {}, {b}: body {} at {:?} r {}, image {img:?})",
                    p.body[a as usize] as i64,
                    p.pos[a as usize].as_slice(),
                    p.radius[a as usize],
                    p.body[b as usize] as i64,
                    p.pos[b as usize].as_slice(),
                    p.radius[b as usize],
                )
            })
            .collect()
    };
    let missing: Vec<&Pair> = brute.difference(&engine).collect();
    let extra: Vec<&Pair> = engine.difference(&brute).collect();
    assert!(
        missing.is_empty() && extra.is_empty(),
        "{what}: {} pairs missing from the list:{}\n{} pairs listed but not within the skin:{}",
        missing.len(),
        describe(missing.clone()),
        extra.len(),
        describe(extra.clone()),
    );
    // The list the contact set holds is the one `build_neighbor_list` gives.
    let again = build_neighbor_list(&w.particles, &w.ghost_src, sim.settings.skin, w.max_radius);
    assert_eq!(again.start, sim.contacts.list.start);
    assert_eq!(again.nbr, sim.contacts.list.nbr);
    brute.len()
}

/// Scene of test 1: `periodic` and `walls` are TOML fragments; `counts` of
/// balls, rods and pyramids (clumps are inserted first, balls fill the gaps).
fn neighbor_scene(periodic: &str, walls: &str, region_y: f64, counts: [usize; 3]) -> String {
    format!(
        r#"
[scene]
name = "neighbors"
seed = 11

[run]
steps = 1
dt = 1e-5
skin = 0.003
impact_speed = 3.0
sort_every = 3

[[materials]]
name = "glass"
density = 2500
shear_modulus = 1e7
poisson = 0.25

[[interactions]]
between = ["*", "*"]
restitution = 0.5
static_friction = 0.5
rolling_friction = 0.05

[[templates]]
name = "ball"
material = "glass"
diameter = 0.004
diameter_max = 0.01

[[templates]]
name = "rod"
material = "glass"
shape = "elongated3"
diameter = 0.006
width = 0.016

[[templates]]
name = "pyr"
material = "glass"
shape = "pyramid4"
diameter = 0.006
width = 0.012

{walls}

[periodic]
{periodic}

[[insert]]
template = "rod"
method = "random"
count = {}
min = [0, 0, 0]
max = [0.06, {region_y}, 0.12]
velocity = [-1.5, 0.3, 0.0]

[[insert]]
template = "pyr"
method = "random"
count = {}
min = [0, 0, 0]
max = [0.06, {region_y}, 0.12]
velocity = [1.0, -0.4, 0.0]

[[insert]]
template = "ball"
method = "random"
count = {}
min = [0, 0, 0]
max = [0.06, {region_y}, 0.12]
velocity = [2.0, 0.0, -0.5]

[output]
checkpoint_every = 1
"#,
        counts[1], counts[2], counts[0]
    )
}

/// Runs a scene whose lists are rebuilt every step (so the list always
/// belongs to the current positions) and compares with brute force often.
fn neighbor_check(text: &str, lengths: [Option<f64>; 3], what: &str) {
    let mut b = build(text, Some(2));
    assert_eq!(b.sim.settings.rebuild_every, 1);
    let mut pairs = 0;
    let mut ghost_pairs = 0;
    for round in 0..12 {
        b.sim.run_steps(if round == 0 { 1 } else { 50 }).unwrap();
        pairs += assert_list_matches_brute_force(
            &b.sim,
            lengths,
            &format!("{what}, step {}", b.sim.clock.step),
        );
        let owned = b.sim.world.particles.owned();
        ghost_pairs += b
            .sim
            .contacts
            .list
            .nbr
            .iter()
            .filter(|&&j| j as usize >= owned)
            .count();
    }
    // The comparison is not vacuous: pairs, and pairs through a face.
    assert!(pairs > 500, "{what}: only {pairs} candidate pairs compared");
    assert!(
        ghost_pairs > 20,
        "{what}: only {ghost_pairs} pairs through a periodic face"
    );
}

#[test]
fn neighbor_list_equals_brute_force_periodic_x() {
    let walls = r#"
[[walls]]
name = "bin"
kind = "box"
material = "glass"
min = [0, 0, 0]
max = [0.06, 0.05, 0.2]
open = ["-x", "+x", "+z"]
"#;
    let text = neighbor_scene("x = [0.0, 0.06]", walls, 0.05, [100, 25, 15]);
    neighbor_check(&text, [Some(0.06), None, None], "periodic x");
}

#[test]
fn neighbor_list_equals_brute_force_periodic_xy_thin_slot() {
    // y is 0.02 m deep: twice the largest sphere diameter, less than two
    // ghost cuts (2 x 0.013 m), so a sphere can touch another one and that
    // one's image at once.
    let walls = r#"
[[walls]]
name = "floor"
kind = "plane"
material = "glass"
point = [0, 0, 0]
normal = [0, 0, 1]
"#;
    let text = neighbor_scene("x = [0.0, 0.06]\ny = [0.0, 0.02]", walls, 0.02, [40, 8, 6]);
    neighbor_check(&text, [Some(0.06), Some(0.02), None], "periodic x and y");
}

/// A clump member outside the box (its body's centre is inside) and a free
/// sphere on the other side of the box, touching the member's image. The
/// sphere is farther than the ghost cut from its face, so the pair can only
/// be listed as (sphere, ghost of member), which the i < src rule keeps only
/// when the sphere has the lower index.
///
/// Story: only bodies are wrapped, so a member may lie outside the box by up
/// to its offset from the centre of mass, but ghosts were made only within
/// `2 r_max + skin` of a face. The fix widens the ghost layer by the farthest
/// any sphere sticks out of the box at the rebuild
/// (`PeriodicEffect::make_ghosts`).
fn straddling_clump_world(sphere_first: bool, gap: f64) -> (Simulation, u64, usize) {
    let (r, spacing, len, skin) = (0.005, 0.008, 0.1, 0.001);
    let mut world = World::new(
        table(1e7, 0.5, 0.5, 0.0),
        WallSet::default(),
        Vec3::zeros(),
        r,
    );
    // Rod along x with its centre at x = 0.003: members at -0.005, 0.003,
    // 0.011. The member at x = -0.005 has its image at 0.095; the sphere is
    // `gap` beyond touching that image (negative: overlap), at about 0.085,
    // 0.015 from the face, beyond the ghost cut 2r + skin = 0.011.
    let com = Vec3::new(0.003, 0.05, 0.05);
    let sphere_x = len - 0.005 - 2.0 * r - gap;
    let add_sphere = |w: &mut World| ball(w, Vec3::new(sphere_x, 0.05, 0.05), Vec3::zeros(), r);
    let mut sid = 0;
    if sphere_first {
        sid = add_sphere(&mut world);
    }
    let body = rod(
        &mut world,
        com,
        Vec3::zeros(),
        Quat::identity(),
        Vec3::zeros(),
        r,
        spacing,
    );
    if !sphere_first {
        sid = add_sphere(&mut world);
    }
    world.set_periodic([Some((0.0, len)), None, None]);
    let effects: Vec<Box<dyn Effect>> = vec![
        Box::new(ClumpEffect),
        Box::new(PeriodicEffect::new(2.0 * r + skin)),
    ];
    let sim = Simulation::new(world, settings(1e-6, skin, 1), effects).unwrap();
    (sim, sid, body)
}

#[test]
fn periodic_clump_member_outside_box_is_listed() {
    for sphere_first in [true, false] {
        for gap in [-1e-4, 0.5e-3] {
            let (mut sim, _, _) = straddling_clump_world(sphere_first, gap);
            sim.step().unwrap();
            assert_list_matches_brute_force(
                &sim,
                [Some(0.1), None, None],
                &format!("clump across the face, sphere first: {sphere_first}, gap {gap}"),
            );
        }
    }
}

// ---------------------------------------------------------------------------
// 2. Same bits for any thread count
// ---------------------------------------------------------------------------

const DETERMINISM_BED: &str = r#"
[scene]
name = "determinism-bed"
seed = 5

[run]
steps = 1
dt = 2e-5
skin = 0.001
impact_speed = 4.0
sort_every = 2

[contact]
rolling = "epsd"
rolling_damping = 0.3

[[materials]]
name = "ore"
density = 3500
shear_modulus = 1e7
poisson = 0.25

[[materials]]
name = "coke"
density = 1100
shear_modulus = 5e6
poisson = 0.22

[[interactions]]
between = ["*", "*"]
restitution = 0.4
static_friction = 0.5
rolling_friction = 0.1

[[interactions]]
between = ["coke", "ore"]
restitution = 0.3
static_friction = 0.6
rolling_friction = 0.2

[[templates]]
name = "pellet"
material = "ore"
diameter = 0.008
diameter_max = 0.012

[[templates]]
name = "rod"
material = "coke"
shape = "elongated3"
diameter = 0.008
width = 0.02

[[templates]]
name = "pyr"
material = "coke"
shape = "pyramid4"
diameter = 0.008
width = 0.016

[[walls]]
name = "bin"
kind = "box"
material = "ore"
min = [0, 0, 0]
max = [0.12, 0.06, 0.8]
open = ["-y", "+y", "+z"]

[periodic]
y = [0.0, 0.06]

[[insert]]
template = "pellet"
method = "lattice"
count = 600
min = [0, 0, 0]
max = [0.12, 0.06, 0.3]
velocity = [0.0, 0.3, -1.0]

[[insert]]
template = "rod"
method = "lattice"
count = 80
min = [0, 0, 0.3]
max = [0.12, 0.06, 0.56]
velocity = [0.4, 0.6, -2.0]

[[insert]]
template = "pyr"
method = "lattice"
count = 60
min = [0, 0, 0.56]
max = [0.12, 0.06, 0.7]
velocity = [-0.3, -0.5, -2.5]

[output]
checkpoint_every = 0
"#;

/// Every bit of the dynamic state: sphere and body columns and the springs.
fn state_bits(sim: &Simulation) -> Vec<u64> {
    let p = &sim.world.particles;
    let b = &sim.world.bodies;
    let n = p.owned();
    let c = &sim.contacts;
    let vectors = p.pos[..n]
        .iter()
        .chain(&p.vel[..n])
        .chain(&p.omega[..n])
        .chain(&b.pos)
        .chain(&b.vel)
        .chain(&b.ang_mom)
        .chain(&b.omega)
        .chain(&c.spring)
        .chain(&c.roll)
        .chain(&c.wall_spring)
        .chain(&c.wall_roll);
    let scalars: Vec<u64> = c
        .predictor
        .iter()
        .chain(&c.wall_predictor)
        .map(|x| x.to_bits())
        .collect();
    let mut v: Vec<u64> = vectors
        .flat_map(|x| x.iter().map(|c| c.to_bits()).collect::<Vec<_>>())
        .collect();
    v.extend(
        b.quat
            .iter()
            .flat_map(|q| q.coords.iter().map(|c| c.to_bits()).collect::<Vec<_>>()),
    );
    v.extend(scalars);
    v.extend_from_slice(&p.id[..n]);
    v
}

/// Same bits for 1, 2, 3 and 4 threads and for the portable and the AVX2
/// force pass (where the processor has AVX2).
#[test]
fn same_bits_for_any_thread_count_and_simd_path() {
    const STEPS: u64 = 2400;
    let run_with = |threads: usize, simd: SimdPath| {
        let mut b = build(DETERMINISM_BED, Some(threads));
        b.sim.settings.simd = simd;
        assert!(
            b.sim.world.particles.owned() > 1024,
            "the bed must span several work blocks"
        );
        b.sim.run_steps(1).unwrap();
        let order_after_first = b.sim.world.particles.id.clone();
        let mut snapshots = Vec::new();
        for _ in 0..3 {
            b.sim.run_steps(STEPS / 3).unwrap();
            snapshots.push(state_bits(&b.sim));
        }
        assert!(
            b.sim.rebuilds >= 10,
            "only {} list rebuilds",
            b.sim.rebuilds
        );
        assert_ne!(
            b.sim.world.particles.id, order_after_first,
            "no reorder changed the dense order"
        );
        (snapshots, b.sim.rebuilds, b.sim.stats().pair_contacts)
    };
    let best = SimdPath::detect();
    let run = |threads: usize| run_with(threads, best);
    let one = run(1);
    let two = run(2);
    let two_again = run(2);
    for (threads, simd) in [
        (3, best),
        (4, best),
        (1, SimdPath::Portable),
        (2, SimdPath::Portable),
    ] {
        let other = run_with(threads, simd);
        assert_eq!(
            other.0,
            one.0,
            "{threads} thread(s), {} path: not the bits of 1 thread, {} path",
            simd.name(),
            best.name()
        );
    }
    assert!(
        one.2 > 200,
        "too few contacts ({}) to exercise the force pass",
        one.2
    );
    for (k, (a, b)) in one.0.iter().zip(&two.0).enumerate() {
        let first = a.iter().zip(b).position(|(x, y)| x != y);
        assert!(
            first.is_none(),
            "1 vs 2 threads: snapshot {k} differs first at word {first:?}"
        );
    }
    assert_eq!(one.1, two.1);
    assert_eq!(two.0, two_again.0, "two runs with 2 threads differ");
    // The comparison sees round-off: another reorder schedule changes only
    // the order of the force sums (bits differ once a sphere has three or
    // more contacts, as a + b = b + a exactly).
    let mut b = build(DETERMINISM_BED, Some(1));
    b.sim.settings.sort_every = 3;
    b.sim.run_steps(1 + 3 * (STEPS / 3)).unwrap();
    let other = state_bits(&b.sim);
    let n = b.sim.world.particles.owned();
    let by_id = |bits: &[u64]| -> Vec<(u64, [u64; 3])> {
        let ids = &bits[bits.len() - n..];
        let mut v: Vec<(u64, [u64; 3])> = (0..n)
            .map(|k| (ids[k], [bits[3 * k], bits[3 * k + 1], bits[3 * k + 2]]))
            .collect();
        v.sort_unstable();
        v
    };
    let (x, y) = (by_id(&other), by_id(&one.0[2]));
    let differ = x.iter().zip(&y).filter(|(p, q)| p != q).count();
    eprintln!("another reorder schedule: {differ} of {n} sphere positions differ in some bit");
    assert!(
        differ > 0,
        "a different reorder schedule gave the same bits"
    );
}

// ---------------------------------------------------------------------------
// 3. History survives rebuilds and reorders
// ---------------------------------------------------------------------------

/// An oblique collision of two soft spheres A and B that drift in +x, with
/// a still "anchor" sphere at the origin fixing the Morton grid. Morton
/// cells are 2r + skin = 0.014 m with the rebuild run's skin; A starts in
/// cell (1, 1, 1) and B in (1, 0, 1), so B comes first; when B crosses
/// x = 0.028 into (2, 0, 1), A comes first. The contact lasts about 6 ms, B
/// crosses after 3 ms.
fn flip_world() -> (World, u64, u64) {
    let r = 0.005;
    let mut world = World::new(
        table(2e5, 0.5, 0.3, 0.2),
        WallSet::default(),
        Vec3::zeros(),
        r,
    );
    let drift = Vec3::new(0.5, 0.0, 0.0);
    let n = Vec3::new(1.0, -1.0, 0.0).normalize();
    // B 1.5 mm short of x = 0.028; A touching it along n, at y = 0.0175.
    let b_pos = Vec3::new(0.0265, 0.0175 + 2.0 * r * n.y, 0.021);
    let a_pos = b_pos - n * (2.0 * r);
    ball(&mut world, Vec3::zeros(), Vec3::zeros(), r);
    let a = ball(
        &mut world,
        a_pos,
        drift + n * 0.05 + Vec3::new(0.0, 0.0, 0.08),
        r,
    );
    let b = ball(&mut world, b_pos, drift, r);
    // A spins about z, so the pair rolls on each other (EPSD springs).
    world.particles.omega[1] = Vec3::new(0.0, 0.0, 20.0);
    (world, a, b)
}

#[test]
fn pair_history_survives_rebuilds_and_order_flips() {
    const STEPS: usize = 1000;
    let dt = 1e-5;
    // EPSD rolling, so the rolling springs are carried too.
    let rolling = RollingModel::Epsd { damping_ratio: 0.3 };
    // Reference: a skin so wide that the first list serves the whole run.
    let (w, a, b) = flip_world();
    let mut reference = Simulation::new(
        w,
        SimSettings {
            rolling,
            ..settings(dt, 0.05, 1)
        },
        Vec::new(),
    )
    .unwrap();
    // Rebuild and reorder at every step.
    let (w, _, _) = flip_world();
    let s = SimSettings {
        rebuild_every: 1,
        sort_every: 1,
        rolling,
        ..settings(dt, 0.004, 1)
    };
    let mut every = Simulation::new(w, s, Vec::new()).unwrap();
    let mut max_roll = 0.0f64;

    let mut flips_in_contact = 0;
    let mut owner_a_before: Option<bool> = None;
    let mut contact_steps = 0;
    let mut worst = 0.0f64;
    for step in 0..STEPS {
        reference.step().unwrap();
        every.step().unwrap();
        let (sr, rr, _) = pair_springs(&reference, a, b).expect("reference lists the pair");
        let (se, re, owner_a) = pair_springs(&every, a, b).expect("rebuild run lists the pair");
        max_roll = max_roll.max(rr.norm());
        assert!(
            rel_diff(rr, re, rr.norm().max(1e-12)) < 1e-9,
            "step {step}: rolling spring {re:?} vs reference {rr:?}"
        );
        if sr != Vec3::zeros() {
            contact_steps += 1;
            if owner_a_before.is_some_and(|o| o != owner_a) {
                flips_in_contact += 1;
            }
        }
        owner_a_before = Some(owner_a);
        // Same spring, oriented from A, to round-off.
        let spring_scale = sr.norm().max(1e-9);
        assert!(
            rel_diff(sr, se, spring_scale) < 1e-9,
            "step {step}: spring {se:?} vs reference {sr:?}"
        );
        for id in [a, b] {
            let (i, j) = (index_of(&reference, id), index_of(&every, id));
            let (pr, pe) = (&reference.world.particles, &every.world.particles);
            let d = rel_diff(pr.pos[i], pe.pos[j], 0.01)
                .max(rel_diff(pr.vel[i], pe.vel[j], 0.5))
                .max(rel_diff(pr.omega[i], pe.omega[j], 10.0));
            worst = worst.max(d);
            assert!(
                d < 1e-12,
                "step {step}: sphere {id} differs by {d:e} (relative)"
            );
        }
    }
    eprintln!(
        "pair history: {contact_steps} steps in contact, {flips_in_contact} order flips in contact, largest rolling spring {max_roll:e} N m, worst relative difference {worst:e}"
    );
    assert!(
        contact_steps > 200,
        "the spheres touched for only {contact_steps} steps"
    );
    assert!(
        flips_in_contact >= 1,
        "the dense order of the pair never flipped during the contact"
    );
    assert!(max_roll > 0.0, "no rolling spring was stored");
    assert!(
        every.rebuilds as usize > STEPS,
        "the rebuild run did not rebuild every step"
    );
    assert_eq!(reference.rebuilds, 1, "the reference rebuilt its list");
    // The tangential force mattered: the collision set the spheres spinning.
    let wa = reference.world.particles.omega[index_of(&reference, a)].norm();
    assert!(wa > 1.0, "spin after the collision only {wa} rad/s");
}

/// A rod of three spheres lying along the fall line of a 20 degree slope
/// (gravity tilted against a plane z = 0): static friction (0.5 > tan 20)
/// holds it, which takes the tangential wall springs of its members carried
/// across every rebuild. Compared with a run that never rebuilds.
#[test]
fn wall_history_holds_a_clump_on_a_slope() {
    let (r, spacing) = (0.005, 0.008);
    let theta = 20f64.to_radians();
    let g = Vec3::new(9.81 * theta.sin(), 0.0, -9.81 * theta.cos());
    let make = |every: bool| {
        let mut walls = WallSet::default();
        walls.add_wall(
            "slope",
            MaterialId(0),
            [WallShape::Plane {
                point: Vec3::zeros(),
                normal: Vec3::z(),
            }],
        );
        let mut world = World::new(table(1e7, 0.3, 0.5, 0.0), walls, g, r);
        rod(
            &mut world,
            Vec3::new(0.05, 0.05, r),
            Vec3::zeros(),
            Quat::identity(),
            Vec3::zeros(),
            r,
            spacing,
        );
        let s = if every {
            SimSettings {
                rebuild_every: 1,
                sort_every: 1,
                ..settings(2e-5, 0.001, 1)
            }
        } else {
            settings(2e-5, 0.02, 1)
        };
        Simulation::new(world, s, vec![Box::new(ClumpEffect)]).unwrap()
    };
    let (mut every, mut never) = (make(true), make(false));
    let start = every.world.bodies.pos[0];
    for step in 0..10_000 {
        every.step().unwrap();
        never.step().unwrap();
        let d = rel_diff(every.world.bodies.pos[0], never.world.bodies.pos[0], 0.01).max(rel_diff(
            every.world.bodies.vel[0],
            never.world.bodies.vel[0],
            0.01,
        ));
        assert!(d < 1e-12, "step {step}: runs differ by {d:e}");
    }
    assert_eq!(never.rebuilds, 1);
    let slide = (every.world.bodies.pos[0] - start).x;
    // Elastic tangential deflection only: micrometres, not a slide.
    assert!(
        slide.abs() < 1e-5,
        "the rod slid {slide} m down the slope in 0.2 s"
    );
    assert!(
        every.world.bodies.vel[0].norm() < 1e-4,
        "the rod still moves at {} m/s",
        every.world.bodies.vel[0].norm()
    );
}

// ---------------------------------------------------------------------------
// 4. Clumps
// ---------------------------------------------------------------------------

#[test]
fn spinning_rod_in_free_flight_conserves_norm_momentum_and_energy() {
    let (r, spacing) = (0.005, 0.008);
    let mut world = World::new(
        table(1e7, 0.5, 0.5, 0.0),
        WallSet::default(),
        Vec3::zeros(),
        r,
    );
    let q0 = Quat::from_euler_angles(0.3, -0.7, 1.1);
    rod(
        &mut world,
        Vec3::new(0.1, 0.1, 0.1),
        Vec3::new(0.01, 0.0, 0.0),
        q0,
        Vec3::new(30.0, 200.0, -50.0),
        r,
        spacing,
    );
    let mut sim =
        Simulation::new(world, settings(1e-5, 0.001, 1), vec![Box::new(ClumpEffect)]).unwrap();
    let b = &sim.world.bodies;
    let l0 = world_inertia_times(&b.quat[0], &b.inertia[0], &b.omega[0]);
    let e0 = 0.5 * b.omega[0].dot(&l0);
    let member_gap0 = (sim.world.particles.pos[2] - sim.world.particles.pos[0]).norm();
    let (mut worst_q, mut worst_l, mut worst_e) = (0.0f64, 0.0f64, 0.0f64);
    let mut turned = 0.0;
    for _ in 0..500 {
        sim.run_steps(100).unwrap();
        let b = &sim.world.bodies;
        worst_q = worst_q.max((b.quat[0].coords.norm() - 1.0).abs());
        // Angular momentum recomputed from the orientation and angular
        // velocity (L = R I R^T w), not read from the stored column.
        let l = world_inertia_times(&b.quat[0], &b.inertia[0], &b.omega[0]);
        worst_l = worst_l.max((l - l0).norm() / l0.norm());
        worst_e = worst_e.max((0.5 * b.omega[0].dot(&l) - e0).abs() / e0);
        let p = &sim.world.particles;
        assert!(
            ((p.pos[2] - p.pos[0]).norm() - member_gap0).abs() < 1e-12 * member_gap0,
            "members moved apart"
        );
        let arm = p.pos[2] - b.pos[0];
        assert!(
            (p.vel[2] - b.vel[0] - b.omega[0].cross(&arm)).norm() < 1e-12,
            "member velocity not rigid"
        );
        turned = b.quat[0].angle_to(&q0);
    }
    eprintln!(
        "free rod: |q|-1 {worst_q:e}, L {worst_l:e}, E_rot {worst_e:e} (relative), final turn {turned} rad"
    );
    assert!(worst_q < 1e-12, "|q| drifted by {worst_q:e}");
    assert!(
        worst_l < 1e-10,
        "angular momentum drifted by {worst_l:e} (relative)"
    );
    // Stated tolerance: the midpoint rotation keeps E_rot to O((w dt)^2),
    // with w dt = 2e-3 here; seen 1e-8 over 50 000 steps, asserted 1e-7.
    assert!(
        worst_e < 1e-7,
        "rotational energy drifted by {worst_e:e} (relative)"
    );
    assert!(turned > 0.1, "the rod did not turn");
}

#[test]
fn rod_dropped_on_a_plane_comes_to_rest() {
    let (r, spacing) = (0.005, 0.008);
    let mut walls = WallSet::default();
    walls.add_wall(
        "floor",
        MaterialId(0),
        [WallShape::Plane {
            point: Vec3::zeros(),
            normal: Vec3::z(),
        }],
    );
    let g = Vec3::new(0.0, 0.0, -9.81);
    let mut world = World::new(table(1e7, 0.5, 0.5, 0.05), walls, g, r);
    let q = Quat::from_euler_angles(0.4, 0.9, -0.2);
    let h0 = 0.05;
    rod(
        &mut world,
        Vec3::new(0.0, 0.0, h0),
        Vec3::new(0.2, 0.0, 0.0),
        q,
        Vec3::new(5.0, -3.0, 8.0),
        r,
        spacing,
    );
    let s = SimSettings {
        rolling: RollingModel::Epsd { damping_ratio: 0.3 },
        ..settings(2e-5, 0.001, 1)
    };
    let mut sim = Simulation::new(world, s, vec![Box::new(ClumpEffect)]).unwrap();
    let m = sim.world.bodies.mass[0];
    let mut peak = 0.0f64;
    for _ in 0..60 {
        sim.run_steps(500).unwrap();
        peak = peak.max(sim.world.kinetic_energy());
    }
    let ke = sim.world.kinetic_energy();
    let z = sim.world.bodies.pos[0].z;
    eprintln!("dropped rod: KE {ke:e} J after 0.6 s (peak {peak:e} J), centre at z = {z}");
    assert!(sim.anomalies.is_empty());
    // Peak energy no higher than the potential energy it started with.
    assert!(
        peak <= m * 9.81 * h0 + 0.5 * m * 0.04 + 1e-3 * m,
        "energy grew to {peak:e} J"
    );
    assert!(ke < 1e-6 * m * 9.81 * h0, "still moving: KE {ke:e} J");
    // Lying flat: the centre one radius above the floor, within the overlap.
    assert!(
        (z - r).abs() < 0.02 * r,
        "centre at z = {z}, expected about {r}"
    );
}

// ---------------------------------------------------------------------------
// 5. Periodic boundaries
// ---------------------------------------------------------------------------

/// The clump across the face pushes the sphere on the other side, and the
/// two momenta cancel. Both insertion orders: the pair is then owned by the
/// sphere or by the clump member.
#[test]
fn clump_across_a_face_pushes_a_sphere_on_the_other_side() {
    for sphere_first in [true, false] {
        let (mut sim, sid, body) = straddling_clump_world(sphere_first, -1e-4);
        sim.run_steps(20).unwrap();
        let i = index_of(&sim, sid);
        let p = &sim.world.particles;
        let b = &sim.world.bodies;
        let (ps, pb) = (p.vel[i] * p.mass[i], b.vel[body] * b.mass[body]);
        assert!(
            ps.x < 0.0,
            "sphere first: {sphere_first}: the sphere felt no push (momentum {ps:?})"
        );
        assert!(
            pb.x > 0.0,
            "sphere first: {sphere_first}: the clump felt no push (momentum {pb:?})"
        );
        assert!(
            (ps + pb).norm() < 1e-12 * ps.norm(),
            "momentum not conserved: {:?}",
            ps + pb
        );
    }
}

const PERIODIC_BOX: &str = r#"
gravity = [0.0, 0.0, 0.0]

[scene]
name = "periodic-box"
seed = 3

[run]
steps = 1
dt = 1e-5
skin = 0.002
impact_speed = 3.0
sort_every = 2

[contact]
rolling = "epsd"

[[materials]]
name = "glass"
density = 2500
shear_modulus = 1e7
poisson = 0.25

[[interactions]]
between = ["*", "*"]
restitution = 0.6
static_friction = 0.5
rolling_friction = 0.1

[[templates]]
name = "ball"
material = "glass"
diameter = 0.005
diameter_max = 0.009

[[templates]]
name = "rod"
material = "glass"
shape = "elongated3"
diameter = 0.006
width = 0.016

[[templates]]
name = "pyr"
material = "glass"
shape = "pyramid4"
diameter = 0.006
width = 0.012

[periodic]
x = [0.0, 0.07]
y = [0.0, 0.07]
z = [0.0, 0.07]

[[insert]]
template = "rod"
method = "random"
count = 20
min = [0, 0, 0]
max = [0.07, 0.07, 0.07]
velocity = [-0.6, 0.4, 0.3]

[[insert]]
template = "pyr"
method = "random"
count = 15
min = [0, 0, 0]
max = [0.07, 0.07, 0.07]
velocity = [0.0, -0.8, 0.5]

[[insert]]
template = "ball"
method = "random"
count = 70
min = [0, 0, 0]
max = [0.07, 0.07, 0.07]
velocity = [1.0, 0.2, 0.0]
"#;

#[test]
fn periodic_box_conserves_momentum() {
    let mut b = build(PERIODIC_BOX, Some(2));
    assert_eq!(b.sim.world.gravity, Vec3::zeros());
    let momentum = |sim: &Simulation| {
        let w = &sim.world;
        let p = &w.particles;
        let (mut total, mut scale) = (Vec3::zeros(), 0.0);
        for i in 0..p.owned() {
            if p.body[i] == NO_BODY {
                total += p.vel[i] * p.mass[i];
                scale += p.vel[i].norm() * p.mass[i];
            }
        }
        for k in 0..w.bodies.len() {
            total += w.bodies.vel[k] * w.bodies.mass[k];
            scale += w.bodies.vel[k].norm() * w.bodies.mass[k];
        }
        (total, scale)
    };
    let (p0, scale) = momentum(&b.sim);
    let mut contacts = 0;
    let mut worst = 0.0f64;
    for _ in 0..80 {
        b.sim.run_steps(50).unwrap();
        contacts += b.sim.stats().pair_contacts;
        let (p, _) = momentum(&b.sim);
        worst = worst.max((p - p0).norm() / scale);
    }
    let wraps = b
        .sim
        .world
        .images
        .iter()
        .chain(&b.sim.world.body_images)
        .filter(|c| **c != [0; 3])
        .count();
    eprintln!(
        "periodic box: momentum drift {worst:e} of sum m|v|, {contacts} sampled contacts, {wraps} wrapped"
    );
    assert!(contacts > 50, "too few collisions ({contacts})");
    assert!(wraps > 10, "too few spheres crossed a face ({wraps})");
    assert!(
        worst < 1e-12,
        "total momentum changed by {worst:e} of sum m|v|"
    );
}

/// The oblique collision of test 3, once across the face x = L (B crosses
/// during the contact and is wrapped at the next rebuild, so the pair goes
/// through a ghost) and once shifted by L/2 into the box, where the first
/// list serves the whole run. Same trajectory (unwrapped) and same spring.
#[test]
fn pair_crossing_a_periodic_face_keeps_its_history() {
    let (r, len) = (0.005, 0.1);
    let make = |shift: f64| {
        let mut world = World::new(
            table(2e5, 0.5, 0.3, 0.0),
            WallSet::default(),
            Vec3::zeros(),
            r,
        );
        let drift = Vec3::new(0.5, 0.0, 0.0);
        let n = Vec3::new(1.0, 0.3, 0.0).normalize();
        let b_pos = Vec3::new(0.0995 - shift, 0.05, 0.05);
        let a_pos = b_pos - n * (2.0 * r);
        let a = ball(
            &mut world,
            a_pos,
            drift + n * 0.05 + Vec3::new(0.0, 0.0, 0.08),
            r,
        );
        let b = ball(&mut world, b_pos, drift, r);
        world.set_periodic([Some((0.0, len)), None, None]);
        let skin = 0.001;
        let effects: Vec<Box<dyn Effect>> = vec![Box::new(PeriodicEffect::new(2.0 * r + 0.02))];
        // Across the face: rebuilt, wrapped and reordered at every step.
        // Inside the box: a skin so wide that the first list serves the run.
        let s = if shift == 0.0 {
            SimSettings {
                rebuild_every: 1,
                sort_every: 1,
                ..settings(1e-5, skin, 1)
            }
        } else {
            settings(1e-5, 0.02, 1)
        };
        (Simulation::new(world, s, effects).unwrap(), a, b)
    };
    let (mut across, a, b) = make(0.0);
    let (mut inside, _, _) = make(0.5 * len);
    let mut ghost_contact_steps = 0;
    let mut contact_steps = 0;
    let mut worst = 0.0f64;
    for step in 0..1200 {
        across.step().unwrap();
        inside.step().unwrap();
        let (sa, _) = pair_spring(&across, a, b).expect("pair listed");
        let (si, _) = pair_spring(&inside, a, b).expect("pair listed");
        if si != Vec3::zeros() {
            contact_steps += 1;
            let (ia, ib) = (index_of(&across, a), index_of(&across, b));
            if across.world.images[ia] != across.world.images[ib] {
                ghost_contact_steps += 1;
            }
        }
        assert!(
            rel_diff(sa, si, si.norm().max(1e-9)) < 1e-6,
            "step {step}: spring {sa:?} vs unshifted {si:?}"
        );
        for id in [a, b] {
            let (i, j) = (index_of(&across, id), index_of(&inside, id));
            let (pa, pi) = (&across.world.particles, &inside.world.particles);
            let unwrapped = pa.pos[i] + Vec3::new(across.world.images[i][0] as f64 * len, 0.0, 0.0)
                - Vec3::new(0.5 * len, 0.0, 0.0);
            let d = rel_diff(unwrapped, pi.pos[j], 0.01)
                .max(rel_diff(pa.vel[i], pi.vel[j], 0.5))
                .max(rel_diff(pa.omega[i], pi.omega[j], 10.0));
            worst = worst.max(d);
            assert!(
                d < 1e-9,
                "step {step}: sphere {id} differs by {d:e} (relative)"
            );
        }
    }
    eprintln!(
        "crossing pair: {contact_steps} steps in contact, {ghost_contact_steps} of them across the face, worst relative difference {worst:e}"
    );
    assert!(
        contact_steps > 200,
        "in contact for only {contact_steps} steps"
    );
    assert!(
        ghost_contact_steps > 100,
        "across the face for only {ghost_contact_steps} contact steps"
    );
    assert!(
        inside.world.images.iter().all(|c| *c == [0; 3]),
        "the shifted run crossed a face"
    );
    assert_eq!(
        inside.rebuilds, 1,
        "the run inside the box rebuilt its list"
    );
}

/// A periodic scene that starts empty (charging fills it later) keeps image
/// codes for spheres added afterwards.
///
/// Story: `World::periodic()` used to mean "the image columns are
/// non-empty", so an empty periodic world was not periodic, `add_sphere`
/// pushed no image code and the first ghost indexed past the image column
/// (`PeriodicEffect::make_ghosts`). The world now has an explicit flag.
#[test]
fn periodic_scene_that_starts_empty_accepts_spheres() {
    let text = VALID.split("[[insert]]").next().unwrap();
    let mut b = build(text, Some(1));
    assert_eq!(b.sim.world.particles.owned(), 0);
    assert!(
        b.sim.world.periodic(),
        "an empty periodic world does not count as periodic"
    );
    ball(
        &mut b.sim.world,
        Vec3::new(0.001, 0.05, 0.05),
        Vec3::new(-0.5, 0.0, 0.0),
        0.005,
    );
    b.sim.request_rebuild();
    b.sim.run_steps(100).unwrap();
    assert_eq!(b.sim.world.images.len(), b.sim.world.particles.len());
    assert_eq!(
        b.sim.world.images[0],
        [-1, 0, 0],
        "the sphere crossed x = 0 once"
    );
}

// ---------------------------------------------------------------------------
// 6. Scene errors name the field
// ---------------------------------------------------------------------------

const VALID: &str = r#"
[scene]
name = "errors"

[run]
steps = 10

[[materials]]
name = "glass"
density = 2500
shear_modulus = 1e7
poisson = 0.25

[[interactions]]
between = ["*", "*"]
restitution = 0.5
static_friction = 0.5

[[templates]]
name = "ball"
material = "glass"
diameter = 0.01

[[walls]]
name = "floor"
kind = "plane"
material = "glass"
point = [0, 0, 0]
normal = [0, 0, 1]

[periodic]
x = [0.0, 0.1]

[[insert]]
template = "ball"
method = "lattice"
count = 10
min = [0, 0, 0]
max = [0.1, 0.1, 0.1]
"#;

fn scene_error(text: &str) -> String {
    let spec = match parse_scene(text, "bad.toml") {
        Ok(s) => s,
        Err(e) => return e.to_string(),
    };
    match build_scene(spec, "bad.toml", Path::new("."), Some(1)) {
        Ok(_) => panic!("scene accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

fn assert_error(from: &str, to: &str, needles: &[&str]) {
    assert!(VALID.contains(from), "test scene lacks {from:?}");
    let msg = scene_error(&VALID.replacen(from, to, 1));
    eprintln!("{to:?}: {msg}");
    assert!(
        msg.starts_with("bad.toml"),
        "error does not name the file: {msg}"
    );
    for n in needles {
        assert!(msg.contains(n), "error lacks {n:?}: {msg}");
    }
}

#[test]
fn scene_errors_name_field_value_and_range() {
    // The unchanged scene builds.
    let spec = parse_scene(VALID, "ok.toml").unwrap();
    assert!(build_scene(spec, "ok.toml", Path::new("."), Some(1)).is_ok());

    assert_error(
        "density = 2500",
        "density = -2500",
        &["materials[0].density", "-2500", "[0.001, 1e9]", "kg/m^3"],
    );
    assert_error(
        "template = \"ball\"",
        "template = \"pebble\"",
        &["insert[0].template", "\"pebble\"", "one of", "\"ball\""],
    );
    assert_error(
        "material = \"glass\"\ndiameter",
        "material = \"steel\"\ndiameter",
        &["templates[0].material", "\"steel\"", "\"glass\""],
    );
    assert_error(
        "restitution = 0.5",
        "restitution = 1.5",
        &["interactions[0].restitution", "1.5", "[0, 1]"],
    );
    assert_error(
        "x = [0.0, 0.1]",
        "x = [0.0, 0.005]",
        &["periodic.x", "[0, 0.005]", "at least", "0.0120 m"],
    );
    assert_error(
        "steps = 10",
        "steps = 10\ndt = 1e-3",
        &["run.dt", "1e-3", "stable limit", "Rayleigh time"],
    );
    assert_error(
        "kind = \"plane\"",
        "kind = \"sphere\"",
        &["walls[0].kind", "\"sphere\"", "\"plane\""],
    );
    // A misspelt key is a parse error with its place.
    assert_error(
        "steps = 10",
        "steps = 10\nstep = 3",
        &["bad.toml:", "unknown field `step`"],
    );
}

/// Issue 24 item 5: the neighbor search costs in proportion to the spheres,
/// not to the empty box they span. Spheres at the corners of a 32 m box,
/// and a 1 000-sphere bed with one sphere thrown 1 km away, keep the cell
/// grid within `4 n + 64` cells, and the grid still finds every pair within
/// the range (checked against all pairs) without visiting more candidates
/// than the bed's own density gives.
#[test]
fn the_cell_grid_grows_with_the_spheres_not_with_the_box() {
    use hoogoven_fullsim::neighbor::CellGrid;
    let corners = [Vec3::new(-16.0, -16.0, 0.0), Vec3::new(16.0, 16.0, 32.0)];
    let g = CellGrid::build(&corners, 0.022);
    assert!(g.cell_count() <= 4 * 2 + 64, "{} cells", g.cell_count());
    // A 10 x 10 x 10 lattice of spacing 0.02 m, jittered, and one far away.
    let mut pts: Vec<Vec3> = (0..1000)
        .map(|i| {
            let (x, y, z) = (i % 10, (i / 10) % 10, i / 100);
            let j = (i as f64 * 0.618_033_988_7).fract() * 0.004;
            Vec3::new(
                x as f64 * 0.02 + j,
                y as f64 * 0.02 - j,
                z as f64 * 0.02 + 0.5 * j,
            )
        })
        .collect();
    pts.push(Vec3::new(1000.0, 0.0, 0.0));
    let range = 0.022;
    let g = CellGrid::build(&pts, range);
    assert!(
        g.cell_count() <= 4 * pts.len() + 64,
        "{} cells for {} points",
        g.cell_count(),
        pts.len()
    );
    let mut visited = 0usize;
    for (i, p) in pts.iter().enumerate() {
        let mut found = Vec::new();
        g.for_each_near(p, |j| found.push(j as usize));
        visited += found.len();
        for (j, q) in pts.iter().enumerate() {
            if j != i && (p - q).norm() < range {
                assert!(
                    found.contains(&j),
                    "pair {i}-{j} at {} m missed",
                    (p - q).norm()
                );
            }
        }
    }
    // The far sphere must not coarsen the bed's cells: at most the 27 cells
    // of edge `range` around each sphere, about 27 x 1.3 spheres at this
    // spacing (a coarsened grid visits the whole bed from every sphere).
    let per_sphere = visited as f64 / pts.len() as f64;
    assert!(per_sphere < 60.0, "{per_sphere:.0} candidates per sphere");
}

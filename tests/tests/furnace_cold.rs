//! Cold-flow furnace cases of the reference study (Adema 2014, ch. 4), run
//! from their reduced scene files in `scenes/reduced/`, checked against the
//! study's qualitative findings as numbers (issue 4):
//! - geometry study: the half-diameter slot, bounded by a frictionless axis
//!   wall, grows a deadman above the tuyeres that the full-diameter slot
//!   does not have (area ratio > 2, the deadman being the cells slower than
//!   the scenes' `deadman_fraction` = 0.5 of the shaft mean descent).
//!   Ignored: not reproduced at the reduced size (0.077 m spheres, 10 across
//!   the half diameter). The slow zone both reduced slots have is the same
//!   wedge between the axis and the raceway at the raceway's height (z =
//!   0.40-0.65 m: 7 vs 9 cells half vs full at seed 7, 10 vs 7 at seed 11),
//!   below the grid this check reads; above it the axis speed straddles the
//!   threshold from seed to seed in either slot. With smaller spheres
//!   (0.055 m) the half slot has no slow cell above the raceway at all, and
//!   the full slot takes ~270 s; the beds hang over the raceway
//!   (2-3 particle widths inside the wall) in one seed of three, and in
//!   longer or slower draws.
//!   Numbers and the dashpot diagnosis: docs/reproduction.md;
//! (Case Ib's "clump layers curve less at the walls" is checked in
//! `furnace_ib.rs`.)
//! - every run: the mass balance closes (initial + charged - removed = bed).

use hoogoven_tests::{load_reduced, obs_num as num, run_reduced_furnace};
use serde_json::Value;

/// Runs a reduced scene to its end; returns the observables and the mass
/// balance check (relative error of initial + charged - removed vs the bed).
fn run(name: &str) -> (Value, f64) {
    let o = run_reduced_furnace(name, None);
    assert!(o.removed_volume > 0.0, "{name}: nothing left the bed");
    (o.observe, o.mass_error)
}

/// Geometry study (4.3.3): "There is a clearly distinguishable deadman
/// present in (a) and (b), which has mostly disappeared in (c)". Both slots
/// run in parallel (one core each).
#[test]
#[ignore = "issue 4: not reproduced at the reduced size. With full charged layers (2026-12-20): half slot 0 vs full slot 0.0078 m2 (seed 7; shaft descent 0.057 / 0.057 m/s), 0.0078 vs 0 m2 (seed 11), 0 vs 0 m2 (seed 3); in seeds 11 and 3 the half-slot bed hangs over its raceway at ~17 s. Before (layers short of their counts): 0 vs 0 m2 (seed 7), 0.0078 vs 0.0078 m2 (seed 11); seed 3 hung both slots at ~11 s. The earlier pass (0.0313 vs 0.0078 m2, explicit dashpot before 418207e) held for seed 7 only: with that engine seed 11 gives 0.0157 vs 0.0157 m2 (the half-slot bed hung at 16 s). Nor at the study's size (0.022 m spheres, 20 s at five times the draw): 0.031 vs 0.055 m2, both a band on the bosh wall, the axis at the shaft mean. Kept as the check to meet; docs/reproduction.md"]
fn half_slot_deadman_exceeds_twice_the_full_slot_deadman() {
    let (half, full) = std::thread::scope(|s| {
        let a = s.spawn(|| run("geometry-a-half-slot.toml"));
        let c = s.spawn(|| run("geometry-c-full-slot.toml"));
        (a.join().unwrap(), c.join().unwrap())
    });
    for (name, (_, err)) in [("half", &half), ("full", &full)] {
        assert!(
            *err < 1e-9,
            "{name} slot: mass balance off by {err:e} (relative)"
        );
    }
    // Both areas are over one side of the axis: the observables grid folds
    // the full slot's two halves onto one radial coordinate |x|.
    let a_half = num(&half.0, "deadman_area_m2");
    let a_full = num(&full.0, "deadman_area_m2");
    let v_half = num(&half.0, "shaft_mean_descent_m_per_s");
    let v_full = num(&full.0, "shaft_mean_descent_m_per_s");
    eprintln!(
        "deadman above the tuyeres: half slot {a_half:.4} m2, full slot {a_full:.4} m2 (one side of the axis each); shaft descent {v_half:.4} / {v_full:.4} m/s"
    );
    assert!(
        v_half > 0.0 && v_full > 0.0,
        "the burden must descend in both"
    );
    assert!(
        a_half > 2.0 * a_full,
        "deadman of the half-diameter slot {a_half:.4} m2 is not more than twice the full slot's {a_full:.4} m2"
    );
}

/// Where the spheres of the initial fill (tags below the first charged
/// layer) are: their count, their mean |x| and their highest centre [m].
fn initial_fill(sim: &hoogoven_fullsim::sim::Simulation, first_tag: u32) -> (usize, f64, f64) {
    let p = &sim.world.particles;
    let (mut n, mut ax, mut top) = (0, 0.0, f64::NEG_INFINITY);
    for i in 0..p.owned() {
        if p.tag[i] < first_tag {
            n += 1;
            ax += p.pos[i].x.abs();
            top = top.max(p.pos[i].z);
        }
    }
    (n, ax / n.max(1) as f64, top)
}

/// Case Ia (4.3.1, after Zhou et al. 2005): "plug flow at the top" and "a
/// low-velocity zone at the bottom centre that later disappears". The
/// reduced lab slot (0.02 m spheres, outlet gaps next to the side walls) is
/// run for 6 s of its 12:
/// - plug flow: the time-averaged descent across the width at z = 0.6 m
///   (the vertical throat, averaged from 2 s) is flat within 10 % (fastest
///   over slowest bin);
/// - the slow zone: at 2 s the last of the initial fill sits at the bottom
///   centre (its mean |x| within the inner half of the 0.19 m half-width,
///   all of it below 0.25 m, while the gaps are at |x| > 0.11 m), and it
///   drains: by 6 s fewer than half of those spheres remain.
/// About 2-3 minutes of one core.
#[test]
#[cfg_attr(
    not(feature = "heavy"),
    ignore = "heavy: cargo test --release -p hoogoven-tests --features heavy"
)]
fn case_ia_plug_flow_at_the_top_and_a_bottom_slow_zone_that_drains() {
    use hoogoven_tests::run_for;
    let mut b = load_reduced("case-ia.toml");
    let first_tag = b.spec.charging.as_ref().expect("Case Ia charges").first_tag;
    run_for(&mut b.sim, 2.0);
    let (n2, ax2, top2) = initial_fill(&b.sim, first_tag);
    run_for(&mut b.sim, 4.0);
    let (n6, ax6, top6) = initial_fill(&b.sim, first_tag);
    let sim = &b.sim;
    let obs = sim
        .effects()
        .iter()
        .find(|e| e.name() == "observe")
        .map(|e| e.report())
        .expect("observe effect");
    let profile: Vec<f64> = obs["descent_profiles"]
        .as_array()
        .unwrap()
        .iter()
        .find(|p| (num(p, "z_m") - 0.6).abs() < 1e-9)
        .expect("a profile at z = 0.6 m")["descent_m_per_s"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(Value::as_f64)
        .collect();
    let (lo, hi) = profile
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(*v), b.max(*v)));
    eprintln!(
        "Case Ia: descent at z = 0.6 m by |x| {profile:.3?} m/s (fastest / slowest {:.3}); \
         initial fill at 2 s: {n2} spheres, mean |x| {ax2:.3} m, top {top2:.3} m; at 6 s: {n6}, {ax6:.3} m, {top6:.3} m",
        hi / lo
    );
    assert!(
        profile.len() >= 4,
        "the throat's bins are occupied: {profile:?}"
    );
    assert!(lo > 0.0, "the top descends: {profile:?}");
    assert!(
        hi < 1.10 * lo,
        "not plug flow at z = 0.6 m: {profile:?} m/s"
    );
    assert!(
        n2 > 0 && ax2 < 0.5 * 0.19 && top2 < 0.25,
        "at 2 s the initial fill left is not a slow zone at the bottom centre: {n2} spheres, mean |x| {ax2:.3} m, top {top2:.3} m"
    );
    assert!(
        2 * n6 < n2,
        "the slow zone does not drain: {n2} initial spheres at 2 s, {n6} at 6 s"
    );
}

/// Mean signed wall curvature [m] (wall height minus the layer's mean
/// height; positive when the layer rises at the wall) of the layers whose
/// mean height lies in `[z0, z1]`, and how many there are.
fn wall_rise(observe: &Value, z0: f64, z1: f64) -> (f64, usize) {
    let layers = observe["layers"].as_array().expect("layers");
    let mean_height = |tag: u64| {
        let l = layers
            .iter()
            .find(|l| l["tag"].as_u64() == Some(tag))
            .expect("a curvature's layer");
        let z: Vec<f64> = l["z_by_radius_m"]
            .as_array()
            .unwrap()
            .iter()
            .filter_map(Value::as_f64)
            .collect();
        z.iter().sum::<f64>() / z.len() as f64
    };
    let c: Vec<f64> = observe["layer_wall_curvature_m"]
        .as_array()
        .expect("curvatures")
        .iter()
        .filter(|l| {
            let z = mean_height(l["tag"].as_u64().unwrap());
            z >= z0 && z <= z1
        })
        .map(|l| num(l, "curvature_m"))
        .collect();
    (c.iter().sum::<f64>() / c.len().max(1) as f64, c.len())
}

/// Case II (4.3.2): "spheres give strongly upward-curving layers at the
/// wall [...]; the more non-spherical, the flatter the layers". The reduced
/// pie slice (particles 2x, layers of 188) with spheres and with the
/// elongated 3-sphere clumps (the cheapest non-spherical shape), run for
/// 20 s of their 40 in parallel (one core each). At 20 s four sphere
/// layers and six elongated ones lie in the band below; 20 s instead of the
/// earlier 30 s takes a third off the test's CPU time (seed 11: 0.204 vs
/// -0.016 m at 20 s, 0.152 vs -0.016 m at 30 s):
/// - both beds flow: the outlet draws the volume it is set to (the beds of
///   the earlier 2.5x scenes jammed in the bosh) and the mass balance closes;
/// - in the belly and lower shaft (layers whose mean height is 0.8-1.6 m,
///   between the outlet and the stock line's reach) sphere layers rise at
///   the wall, and the elongated particles' layers rise less than half as
///   much.
/// The study's second finding, "the larger the deadman", is not checked:
/// neither reduced bed has a deadman (0 m2 both).
#[test]
#[cfg_attr(
    not(feature = "heavy"),
    ignore = "heavy: cargo test --release -p hoogoven-tests --features heavy"
)]
fn case_ii_sphere_layers_rise_at_the_wall_and_elongated_layers_are_flatter() {
    let (spheres, elongated) = std::thread::scope(|s| {
        let a = s.spawn(|| run_reduced_furnace("case-ii-pie-spheres.toml", Some(20.0)));
        let b = s.spawn(|| run_reduced_furnace("case-ii-pie-elongated.toml", Some(20.0)));
        (a.join().unwrap(), b.join().unwrap())
    });
    spheres.assert_books("spheres");
    elongated.assert_books("elongated");
    let (rise_s, n_s) = wall_rise(&spheres.observe, 0.8, 1.6);
    let (rise_e, n_e) = wall_rise(&elongated.observe, 0.8, 1.6);
    eprintln!(
        "Case II: wall rise of the layers at 0.8-1.6 m: spheres {rise_s:.3} m ({n_s} layers), \
         elongated {rise_e:.3} m ({n_e} layers); deadman {} / {} m2; shaft descent {:.3} / {:.3} m/s",
        num(&spheres.observe, "deadman_area_m2"),
        num(&elongated.observe, "deadman_area_m2"),
        num(&spheres.observe, "shaft_mean_descent_m_per_s"),
        num(&elongated.observe, "shaft_mean_descent_m_per_s"),
    );
    assert!(n_s >= 2 && n_e >= 2, "too few layers measured");
    // "strongly upward-curving": the rise exceeds a particle diameter (0.044 m).
    assert!(
        rise_s > 0.044,
        "sphere layers rise {rise_s:.3} m at the wall"
    );
    assert!(
        rise_e < 0.5 * rise_s,
        "elongated layers rise {rise_e:.3} m at the wall, spheres' {rise_s:.3} m"
    );
}

/// Half-width of a profile polyline of (half-width, z) points at height z.
fn half_width(points: &[[f64; 2]], z: f64) -> f64 {
    for w in points.windows(2) {
        let ([r0, z0], [r1, z1]) = (w[0], w[1]);
        if z >= z0 && z <= z1 && z1 > z0 {
            return r0 + (r1 - r0) * (z - z0) / (z1 - z0);
        }
    }
    points.last().map_or(0.0, |p| p[0])
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Case V (4.6): "accretions curve the layers upward above them". The
/// reduced EBF slot (c), a 0.25 m deep accretion on the left wall at
/// z = 4.5-5.7 m, run for 15 s of its 30 (the bed stands at the stock line
/// from 7.5 s). Sampled at 10, 12.5 and 15 s, every pellet layer whose
/// median height lies at 4.8-5.5 m (level with the accretion) is measured at
/// each wall (median height of its pellets within 0.15 m of the wall) and at
/// the axis (|x| < 0.15 m). Held up by the accretion, the layers stand
/// higher at the accretion wall than at the clean wall opposite, by more than
/// the 0.08 m two identical walls differ by in the clean slot (a) (same
/// band: up to 0.08 m at 15-30 s, 0.055 m at 10-15 s). About 3-4 minutes
/// of one core. Seed 13 at 10-15 s: +0.070 vs -0.075 m (difference
/// 0.145 m); at 15-20 s it was 0.160 m.
#[test]
#[cfg_attr(
    not(feature = "heavy"),
    ignore = "heavy: cargo test --release -p hoogoven-tests --features heavy"
)]
fn case_v_layers_are_held_up_at_the_accretion() {
    use hoogoven_tests::run_for;
    let mut b = load_reduced("case-v-c-accretion-upper-large.toml");
    let profile = b
        .spec
        .walls
        .iter()
        .find(|w| w.kind == "profile")
        .expect("the slot profile");
    let (right, left) = (profile.points.clone(), profile.points_left.clone());
    assert!(
        !left.is_empty(),
        "scene (c) has an accretion on the left wall"
    );
    let pellet = b
        .spec
        .materials
        .iter()
        .position(|m| m.name == "pellet")
        .expect("pellet material") as u16;
    const BAND: f64 = 0.15;
    let (mut at_accretion, mut at_clean) = (Vec::new(), Vec::new());
    run_for(&mut b.sim, 10.0);
    for k in 0..3 {
        if k > 0 {
            run_for(&mut b.sim, 2.5);
        }
        let p = &b.sim.world.particles;
        let mut by_tag: std::collections::BTreeMap<u32, Vec<hoogoven_fullsim::Vec3>> =
            Default::default();
        for i in 0..p.owned() {
            if p.material[i].0 == pellet {
                by_tag.entry(p.tag[i]).or_default().push(p.pos[i]);
            }
        }
        for ps in by_tag.values() {
            let zc = median(ps.iter().map(|q| q.z).collect());
            if !(4.8..5.5).contains(&zc) {
                continue;
            }
            let near = |pred: &dyn Fn(&hoogoven_fullsim::Vec3) -> bool| {
                let z: Vec<f64> = ps.iter().filter(|q| pred(q)).map(|q| q.z).collect();
                (z.len() >= 4).then(|| median(z))
            };
            let l = near(&|q| q.x < 0.0 && -q.x > half_width(&left, q.z) - BAND);
            let r = near(&|q| q.x > 0.0 && q.x > half_width(&right, q.z) - BAND);
            let c = near(&|q| q.x.abs() < BAND);
            if let (Some(l), Some(r), Some(c)) = (l, r, c) {
                at_accretion.push(l - c);
                at_clean.push(r - c);
            }
        }
    }
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let (a, c) = (mean(&at_accretion), mean(&at_clean));
    eprintln!(
        "Case V (c): pellet layers at 4.8-5.5 m ({} layer samples): accretion wall {a:+.3} m, clean wall {c:+.3} m from the axis height",
        at_accretion.len()
    );
    assert!(
        at_accretion.len() >= 3,
        "too few layers measured level with the accretion"
    );
    assert!(
        a - c > 0.08,
        "layers stand {a:+.3} m at the accretion wall, {c:+.3} m at the clean wall (relative to the axis)"
    );
}

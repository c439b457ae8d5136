//! Scenes whose derived step, step count or thread count cannot run are
//! refused when they are built (and so by `hoogoven check`), with an error
//! naming the file, the field, the value and what would be valid (issue
//! 24, item 11). Before, a density of 1e-308 gave dt = 0 with `check`
//! passing, an end time of 1e308 saturated the step count at u64::MAX, and
//! any thread count was handed to the pool.

use hoogoven_fullsim::scene::{
    MAX_STEPS, SceneError, build_scene, max_threads, parse_scene, threads_refusal,
};
use std::path::Path;

/// Twelve beads in an open box: builds in milliseconds.
const BEADS: &str = r#"
[scene]
name = "beads"
seed = 3

[run]
steps = 3000
impact_speed = 1.0

[[materials]]
name = "glass"
density = 2500
shear_modulus = 1e7
poisson = 0.25

[[interactions]]
between = ["*", "*"]
restitution = 0.3
static_friction = 0.5
rolling_friction = 0.05

[[templates]]
name = "bead"
material = "glass"
diameter = 0.02

[[walls]]
name = "bin"
kind = "box"
material = "glass"
min = [0.0, 0.0, 0.0]
max = [0.06, 0.06, 0.2]
open = ["+z"]

[[insert]]
template = "bead"
method = "lattice"
count = 12
min = [0.001, 0.001, 0.001]
max = [0.059, 0.059, 0.1]
"#;

/// The scene with `from` replaced by `to`, built with `threads`.
fn build(from: &str, to: &str, threads: Option<usize>) -> Result<(), SceneError> {
    assert!(BEADS.contains(from), "test scene lacks {from:?}");
    let text = BEADS.replacen(from, to, 1);
    let spec = parse_scene(&text, "beads.toml").unwrap();
    build_scene(spec, "beads.toml", Path::new("."), threads).map(|_| ())
}

/// The error of a refused scene, checked to name the file and `field`.
fn refusal(from: &str, to: &str, threads: Option<usize>, field: &str) -> String {
    let e = match build(from, to, threads) {
        Ok(()) => panic!("accepted: {to}"),
        Err(e) => e,
    };
    let msg = e.to_string();
    assert_eq!(e.field(), Some(field), "{msg}");
    assert!(msg.starts_with("beads.toml: "), "no file named: {msg}");
    msg
}

#[test]
fn the_unchanged_scene_builds() {
    build("seed = 3", "seed = 3", Some(1)).unwrap();
}

#[test]
fn a_density_whose_step_underflows_to_zero_is_refused() {
    // A 1e-308 kg/m^3 bead (its contact time underflows to 0 s: dt = 0) is
    // refused at its density, which lies outside any solid's, written short.
    let msg = refusal(
        "density = 2500",
        "density = 1e-308",
        Some(1),
        "materials[0].density",
    );
    for needle in ["1e-308", "must be in [0.001, 1e9]", "kg/m^3"] {
        assert!(msg.contains(needle), "lacks {needle:?}: {msg}");
    }
}

#[test]
fn a_modulus_whose_contact_time_underflows_is_refused() {
    // E^2 of a 1e308 Pa modulus overflows: the contact time comes out 0 s.
    let msg = refusal(
        "shear_modulus = 1e7",
        "shear_modulus = 1e308",
        Some(1),
        "materials[0]",
    );
    for needle in [
        "\"glass\"",
        "shear_modulus 1e308 Pa",
        "Hertz contact time",
        "0e0 s",
    ] {
        assert!(msg.contains(needle), "lacks {needle:?}: {msg}");
    }
}

#[test]
fn moduli_whose_time_scales_leave_the_floats_are_refused() {
    let msg = refusal(
        "shear_modulus = 1e7",
        "shear_modulus = 1e-300",
        Some(1),
        "materials[0]",
    );
    assert!(msg.contains("comes out as inf s"), "{msg}");
    assert!(msg.contains("shear_modulus 1e-300 Pa"), "{msg}");
}

#[test]
fn an_end_time_whose_step_count_overflows_is_refused() {
    let msg = refusal("steps = 3000", "end_time = 1e308", Some(1), "run.end_time");
    // 1e308 s over dt = 7.15e-5 s: about 1.4e312 steps, never u64::MAX.
    for needle in [
        "= 1e308",
        "1.40e312 steps",
        "dt = 7.1512e-5 s",
        "at most 1e12",
    ] {
        assert!(msg.contains(needle), "lacks {needle:?}: {msg}");
    }
    // The largest end time the message offers is accepted.
    let limit = MAX_STEPS as f64 * 7.1512e-5 * 0.999;
    build("steps = 3000", &format!("end_time = {limit}"), Some(1)).unwrap();
}

#[test]
fn a_step_count_beyond_the_limit_is_refused() {
    let msg = refusal(
        "steps = 3000",
        "steps = 18446744073709551615",
        Some(1),
        "run.steps",
    );
    assert!(msg.contains("18446744073709551615"), "{msg}");
    assert!(msg.contains("at most 1e12 steps"), "{msg}");
    build("steps = 3000", &format!("steps = {MAX_STEPS}"), Some(1)).unwrap();
}

#[test]
fn a_thread_count_beyond_the_cap_is_refused_in_the_scene_and_as_override() {
    let cap = max_threads();
    let too_many = cap + 1;
    // `check` builds on one thread, yet refuses the scene's own count.
    let msg = refusal(
        "steps = 3000",
        &format!("steps = 3000\nthreads = {too_many}"),
        Some(1),
        "run.threads",
    );
    assert!(msg.contains(&format!("run.threads = {too_many}")), "{msg}");
    assert!(msg.contains(&format!("at most {cap}")), "{msg}");
    let msg = refusal("seed = 3", "seed = 3", Some(too_many), "--threads");
    assert!(msg.contains(&format!("at most {cap}")), "{msg}");
    assert!(threads_refusal(cap).is_none() && threads_refusal(0).is_none());
    build(
        "steps = 3000",
        &format!("steps = 3000\nthreads = {cap}"),
        Some(1),
    )
    .unwrap();
}

// Issue 24, item 10: `check` used to insert a billion particles before it
// estimated their memory, and ran out of it after 13 s. The estimate is now
// made from the scene's counts (inserts, charged layers, clump members)
// before anything is allocated per particle, and a scene above the limit
// is refused naming the field, the figure and the limit.

/// The beads scene with `from` replaced by `to`, built within `max_memory`.
fn build_within(
    from: &str,
    to: &str,
    max_memory: Option<u64>,
) -> Result<hoogoven_fullsim::scene::BuiltScene, SceneError> {
    assert!(BEADS.contains(from), "test scene lacks {from:?}");
    let text = BEADS.replacen(from, to, 1);
    let spec = parse_scene(&text, "beads.toml").unwrap();
    hoogoven_fullsim::scene::build_scene_within(
        spec,
        "beads.toml",
        Path::new("."),
        Some(1),
        max_memory,
    )
}

#[test]
fn a_billion_inserted_particles_are_refused_before_they_are_allocated() {
    let msg = refusal(
        "count = 12",
        "count = 1000000000",
        Some(1),
        "insert[0].count",
    );
    for needle in [
        "insert[0].count = 1000000000",
        "1000000000 spheres",
        "above the memory limit of",
        "--max-memory",
    ] {
        assert!(msg.contains(needle), "lacks {needle:?}: {msg}");
    }
    // A limit given is the one held to, both ways.
    let e = build_within("count = 12", "count = 12", Some(1024))
        .err()
        .unwrap();
    assert_eq!(e.field(), Some("insert[0].count"), "{e}");
    assert!(
        e.to_string().contains("limit of 1.0 KiB (--max-memory)"),
        "{e}"
    );
    let d = build_within("count = 12", "count = 12", Some(1 << 30))
        .unwrap()
        .derived;
    assert_eq!(d.memory_limit_bytes, 1 << 30);
    assert!(d.memory_estimate_bytes >= d.memory_bytes as u64 && d.memory_estimate_bytes > 0);
}

/// Twelve beads plus a charged layer of `count` beads, `max_layers` times.
fn charged(count: u64, max_layers: u64) -> String {
    format!(
        r#"count = 12
min = [0.001, 0.001, 0.001]
max = [0.059, 0.059, 0.1]

[charging]
stock_level = 0.15
release_z = 0.16
y = [0.0, 0.06]
max_layers = {max_layers}

[[charging.layers]]
template = "bead"
zones = [{{ r_min = 0.0, r_max = 0.03, count = {count} }}]
"#
    )
}

#[test]
fn charged_layers_count_toward_the_memory_limit() {
    let insert = "count = 12\nmin = [0.001, 0.001, 0.001]\nmax = [0.059, 0.059, 0.1]\n";
    // A million layers of a thousand: a billion spheres over the run.
    let e = build_within(insert, &charged(1000, 1_000_000), None)
        .err()
        .unwrap();
    assert_eq!(e.field(), Some("charging.layers[0].zones[0].count"), "{e}");
    assert!(
        e.to_string().contains("1000 (charged 1000000 times)"),
        "{e}"
    );
    assert!(e.to_string().contains("1000000012 spheres"), "{e}");
    // Charging without end: one layer of a billion is refused as well.
    let e = build_within(insert, &charged(1_000_000_000, 0), None)
        .err()
        .unwrap();
    assert_eq!(e.field(), Some("charging.layers[0].zones[0].count"), "{e}");
    // Ten layers of ten: 112 spheres estimated.
    let few = build_within(insert, &charged(10, 10), None)
        .unwrap()
        .derived;
    let none = build_within("seed = 3", "seed = 3", None).unwrap().derived;
    assert_eq!(
        few.memory_estimate_bytes * 12,
        none.memory_estimate_bytes * 112,
        "{} against {}",
        few.memory_estimate_bytes,
        none.memory_estimate_bytes
    );
}

#[test]
fn clump_members_count_toward_the_memory_limit() {
    let spheres = build_within("seed = 3", "seed = 3", None).unwrap().derived;
    // The same count of 8-sphere clumps: refused at 4 x the spheres' figure.
    let limit = Some(4 * spheres.memory_estimate_bytes);
    build_within("seed = 3", "seed = 3", limit).unwrap();
    let e = build_within(
        "diameter = 0.02",
        "shape = \"cube8\"\ndiameter = 0.01\noverlap = 0.0",
        limit,
    )
    .err()
    .unwrap();
    assert_eq!(e.field(), Some("insert[0].count"), "{e}");
    assert!(e.to_string().contains("96 spheres"), "{e}");
}

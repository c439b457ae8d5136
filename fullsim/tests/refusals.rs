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
    // The contact time of a 1e-308 kg/m^3 bead underflows to 0 s: dt = 0.
    let msg = refusal(
        "density = 2500",
        "density = 1e-308",
        Some(1),
        "materials[0]",
    );
    for needle in [
        "\"glass\"",
        "density 1e-308",
        "Hertz contact time",
        "0e0 s",
        "kg/m^3",
    ] {
        assert!(msg.contains(needle), "lacks {needle:?}: {msg}");
    }
}

#[test]
fn moduli_whose_rayleigh_time_overflows_are_refused() {
    let msg = refusal(
        "density = 2500\nshear_modulus = 1e7",
        "density = 1e300\nshear_modulus = 1e-300",
        Some(1),
        "materials[0]",
    );
    assert!(msg.contains("Rayleigh time comes out as inf s"), "{msg}");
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

//! Rate sinks in time: a sink acts from its `start` and before its `stop`,
//! and removes its rate's volume over that time. A pair of sinks on one
//! region, one stopping where the other starts, changes a raceway's rate
//! during a run.

use hoogoven_fullsim::scene::{build_scene, parse_scene};
use std::f64::consts::PI;
use std::path::Path;

const D: f64 = 0.02;

fn scene(sinks: &str) -> String {
    format!(
        r#"
[scene]
name = "sinks-in-time"
seed = 5
[run]
end_time = 1.0
dt = 1e-4
threads = 1
[[materials]]
name = "m"
density = 1000
shear_modulus = 1e7
poisson = 0.25
[[interactions]]
between = ["m", "m"]
restitution = 0.3
static_friction = 0.5
rolling_friction = 0.0
[[templates]]
name = "ball"
material = "m"
diameter = {D}
[[walls]]
name = "box"
kind = "box"
material = "m"
min = [-0.1, -0.1, 0]
max = [0.1, 0.1, 1]
open = ["+z"]
[[insert]]
template = "ball"
method = "lattice"
count = 400
min = [-0.1, -0.1, 0.0]
max = [0.1, 0.1, 0.5]
{sinks}
"#
    )
}

/// Removed volume [m^3] at the times `at` [s] (ascending).
fn removed_at(sinks: &str, at: &[f64]) -> Vec<f64> {
    let text = scene(sinks);
    let spec = parse_scene(&text, "sinks.toml").unwrap();
    let mut b = build_scene(spec, "sinks.toml", Path::new("."), Some(1)).unwrap();
    let dt = b.sim.settings.dt;
    let v = PI / 6.0 * D * D * D;
    let m = 1000.0 * v;
    at.iter()
        .map(|&t| {
            let to = (t / dt).round() as u64;
            b.sim.run_steps(to - b.sim.clock.step).unwrap();
            b.sim.world.mass_balance.removed_raceway / m * v
        })
        .collect()
}

fn sink(name: &str, rate: f64, times: &str) -> String {
    format!(
        "[[sinks]]\nname = \"{name}\"\nkind = \"box\"\nmin = [-0.1, -0.1, 0.0]\nmax = [0.1, 0.1, 0.1]\nrate = {rate:e}\nreason = \"raceway\"\n{times}\n"
    )
}

#[test]
fn a_sink_acts_from_start_to_stop_at_its_rate() {
    let v = PI / 6.0 * D * D * D;
    let rate = 50.0 * v;
    let s = sink("raceway", rate, "start = 0.2\nstop = 0.6");
    let r = removed_at(&s, &[0.19, 0.4, 0.6, 0.9]);
    assert_eq!(r[0], 0.0, "nothing before start");
    // 0.2 s at 50 spheres per second: 10 spheres, within one sphere.
    assert!(
        (r[1] - 0.2 * rate).abs() <= v * 1.0001,
        "{} vs {}",
        r[1] / v,
        10
    );
    assert!(
        (r[2] - 0.4 * rate).abs() <= v * 1.0001,
        "{} vs {}",
        r[2] / v,
        20
    );
    assert_eq!(r[3], r[2], "nothing after stop");
}

#[test]
fn a_pair_of_sinks_changes_the_rate_at_the_handover() {
    let v = PI / 6.0 * D * D * D;
    let (before, after) = (30.0 * v, 80.0 * v);
    let s = sink("first", before, "stop = 0.3") + &sink("second", after, "start = 0.3");
    let r = removed_at(&s, &[0.3, 0.7]);
    assert!((r[0] - 0.3 * before).abs() <= v * 1.0001, "{}", r[0] / v);
    let late = r[1] - r[0];
    assert!(
        (late - 0.4 * after).abs() <= 2.0 * v * 1.0001,
        "{}",
        late / v
    );
}

#[test]
fn a_stop_before_the_start_is_refused_naming_the_field() {
    let s = sink("raceway", 1e-4, "start = 0.5\nstop = 0.2");
    let text = scene(&s);
    let spec = parse_scene(&text, "sinks.toml").unwrap();
    let err = match build_scene(spec, "sinks.toml", Path::new("."), Some(1)) {
        Ok(_) => panic!("a stop before the start was accepted"),
        Err(e) => e.to_string(),
    };
    assert!(err.contains("sinks.toml"), "{err}");
    assert!(err.contains("stop"), "{err}");
    assert!(err.contains("0.2") && err.contains("0.5"), "{err}");
}

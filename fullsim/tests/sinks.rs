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

/// Shaft descent on each side of x = 0 and the band's mean [m/s], for a
/// bed 0.2 m wide, about 0.35 m deep (2 000 spheres), settled for 0.5 s,
/// then drawn until 1.5 s by a sink under the half `x_min..x_max`; the
/// band is the row just above the sink.
fn one_sided_draw(x_min: f64, x_max: f64) -> ([f64; 2], f64) {
    let v = PI / 6.0 * D * D * D;
    let sinks = format!(
        "[[sinks]]\nname = \"one-side\"\nkind = \"box\"\nmin = [{x_min}, -0.1, 0.0]\nmax = [{x_max}, 0.1, 0.1]\nrate = {:e}\nreason = \"raceway\"\nstart = 0.5\n\
         [observe]\nradial = \"abs_x\"\nr_max = 0.1\nz_min = 0.0\nz_max = 0.5\nnr = 2\nnz = 5\nshaft = [0.1, 0.2]\naverage_from = 0.6\nevery = 0.01\n",
        100.0 * v
    );
    let text = scene(&sinks)
        .replace("end_time = 1.0", "end_time = 1.5")
        .replace("count = 400", "count = 2000")
        .replace("max = [0.1, 0.1, 0.5]", "max = [0.1, 0.1, 0.95]");
    let spec = parse_scene(&text, "one-side.toml").unwrap();
    let mut b = build_scene(spec, "one-side.toml", Path::new("."), Some(1)).unwrap();
    let steps = b.steps;
    b.sim.run_steps(steps).unwrap();
    let o = b
        .sim
        .effects()
        .iter()
        .find(|e| e.name() == "observe")
        .unwrap()
        .report();
    let side = |k: usize| o["shaft_mean_descent_by_side_m_per_s"][k].as_f64().unwrap();
    (
        [side(0), side(1)],
        o["shaft_mean_descent_m_per_s"].as_f64().unwrap(),
    )
}

/// A sink under one half of the bed draws that half down faster, and the
/// sides swap when the sink does (`shaft_mean_descent_by_side_m_per_s`,
/// which the radial bins, folded about the axis, cannot show); the band's
/// mean lies between its sides. How much faster is the kinematic model's
/// spreading (Nedderman & Tuzun 1979: a draw widens upwards with a
/// variance of 2 B z, B of one to a few diameters), which in a bed 0.2 m
/// wide reaches across most of the width within 0.1-0.2 m, so the margin
/// asked is only 10 %. Measured: 2.0 times in the row just above the sink,
/// both ways; 1.2 times 0.1 m higher.
#[test]
fn a_sink_under_one_half_draws_that_side_down_faster() {
    let (left_sink, mean_l) = one_sided_draw(-0.1, 0.0);
    let (right_sink, mean_r) = one_sided_draw(0.0, 0.1);
    eprintln!(
        "one-sided draw: sink left: descent left {:.4}, right {:.4}, mean {mean_l:.4} m/s; sink right: left {:.4}, right {:.4}, mean {mean_r:.4} m/s",
        left_sink[0], left_sink[1], right_sink[0], right_sink[1]
    );
    assert!(
        left_sink[0] > 1.1 * left_sink[1] && left_sink[1] > 0.0,
        "sink on the left: sides {left_sink:?} m/s"
    );
    assert!(
        right_sink[1] > 1.1 * right_sink[0] && right_sink[0] > 0.0,
        "sink on the right: sides {right_sink:?} m/s"
    );
    for (sides, mean) in [(left_sink, mean_l), (right_sink, mean_r)] {
        let (lo, hi) = (sides[0].min(sides[1]), sides[0].max(sides[1]));
        assert!(
            mean > lo && mean < hi,
            "mean {mean} outside its sides {sides:?}"
        );
    }
}

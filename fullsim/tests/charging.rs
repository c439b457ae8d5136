//! When a charged bed has filled: the charging effect's
//! `stock_level_first_reached_s`, checked against the bed's own mass.
//!
//! The sweeps' base scene `scenes/sweeps/ebf-mini.toml` starts from a coke
//! lattice that reaches above the stock level before it settles, then fills
//! by charging. The fill time must be when the bed's mass has (nearly)
//! stopped growing, not the first check on the unsettled lattice (which
//! the first version reported, at 0.04 s).

use hoogoven_fullsim::scene::{build_scene, parse_scene};
use std::path::Path;

#[test]
fn the_fill_time_is_when_the_bed_mass_stops_growing() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/sweeps/ebf-mini.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let spec = parse_scene(&text, "ebf-mini.toml").unwrap();
    let mut b = build_scene(spec, "ebf-mini.toml", path.parent().unwrap(), Some(1)).unwrap();
    let dt = b.derived.dt;
    // Mass in the bed every 0.1 s over the first 4 s.
    let chunk = (0.1 / dt).round() as u64;
    let mut series = Vec::new();
    for _ in 0..40 {
        b.sim.run_steps(chunk).unwrap();
        series.push((b.sim.clock.time, b.sim.world.total_mass()));
    }
    let names = b.sim.effect_names();
    let k = names.iter().position(|&e| e == "charging").unwrap();
    let report = b.sim.effects()[k].report();
    let full = report["stock_level_first_reached_s"]
        .as_f64()
        .unwrap_or_else(|| panic!("the bed never filled: {report}"));
    let peak = series.iter().map(|s| s.1).fold(0.0, f64::max);
    let mass_at = |t: f64| {
        series
            .iter()
            .min_by(|a, b| (a.0 - t).abs().total_cmp(&(b.0 - t).abs()))
            .unwrap()
            .1
    };
    eprintln!(
        "filled at {full:.3} s; mass there {:.2} kg, 1 s before {:.2} kg, peak {peak:.2} kg",
        mass_at(full),
        mass_at(full - 1.0)
    );
    assert!(full > 1.0 && full < 4.0, "fill time {full} s");
    assert!(
        mass_at(full) > 0.9 * peak,
        "at the fill time the bed holds {} of its peak {peak} kg",
        mass_at(full)
    );
    assert!(
        mass_at(full - 1.0) < 0.9 * peak,
        "a second before the fill time the bed already held {} of {peak} kg",
        mass_at(full - 1.0)
    );
}

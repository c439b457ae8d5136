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

use hoogoven_tests::load_reduced;
use serde_json::Value;

/// Runs a reduced scene to its end; returns the observables and the mass
/// balance check (relative error of initial + charged - removed vs the bed).
fn run(name: &str) -> (Value, f64) {
    let mut b = load_reduced(name);
    let steps = b.steps;
    b.sim
        .run_steps(steps)
        .unwrap_or_else(|a| panic!("{name}: anomaly {a:?}"));
    let sim = &b.sim;
    let obs = sim
        .effects()
        .iter()
        .find(|e| e.name() == "observe")
        .map(|e| e.report())
        .unwrap_or_else(|| panic!("{name}: no observe effect"));
    let mb = &sim.world.mass_balance;
    let removed =
        mb.removed_outlet + mb.removed_raceway + mb.removed_cohesive + mb.removed_out_of_domain;
    let expected = mb.initial + mb.charged - removed;
    let bed = sim.world.total_mass();
    let err = (expected - bed).abs() / bed;
    assert!(removed > 0.0, "{name}: nothing left the bed");
    (obs, err)
}

fn num(v: &Value, key: &str) -> f64 {
    v.get(key)
        .and_then(Value::as_f64)
        .unwrap_or_else(|| panic!("observable {key} missing or null in {v}"))
}

/// Geometry study (4.3.3): "There is a clearly distinguishable deadman
/// present in (a) and (b), which has mostly disappeared in (c)". Both slots
/// run in parallel (one core each).
#[test]
#[ignore = "issue 4: not reproduced at the reduced size. Current engine: half slot 0 vs full slot 0 m2 (seed 7; shaft descent 0.0593 / 0.0575 m/s), 0.0078 vs 0.0078 m2 (seed 11); seed 3 hangs both slots at ~11 s (0.0392 vs 0.0470 m2). The earlier pass (0.0313 vs 0.0078 m2, explicit dashpot before 418207e) held for seed 7 only: with that engine seed 11 gives 0.0157 vs 0.0157 m2 (the half-slot bed hung at 16 s). Kept as the check to meet; docs/reproduction.md"]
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

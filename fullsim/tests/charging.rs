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
    // Particles per layer of the charging cycle, from the scene itself.
    let per_layer: Vec<u64> = spec
        .charging
        .as_ref()
        .unwrap()
        .layers
        .iter()
        .map(|l| l.zones.iter().map(|z| z.count as u64).sum())
        .collect();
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

    // Every charged layer holds its count. Between the release height and
    // the top of this scene's container only a few particles fit at once
    // (before pouring, 147 layers in 6 s placed 585 particles, about 4 of
    // the 15 asked each); the rest pours in as the first part falls clear.
    let layers = report["layers_charged"].as_u64().unwrap();
    let asked: u64 = (0..layers)
        .map(|k| per_layer[k as usize % per_layer.len()])
        .sum();
    let placed = report["particles_charged"].as_u64().unwrap();
    let pouring = report["particles_still_pouring"].as_u64().unwrap();
    assert_eq!(
        report["layers_short_of_count"].as_u64(),
        Some(0),
        "{report}"
    );
    assert_eq!(placed + pouring, asked, "{report}");
}

/// A checkpoint written while a layer is still pouring resumes to the same
/// bits: the remainder, its boxes and the idle count are saved with it.
#[test]
fn a_run_resumed_mid_pour_matches_the_uninterrupted_run() {
    use hoogoven_fullsim::io::{load_checkpoint, save_checkpoint};
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/sweeps/ebf-mini.toml");
    // A run resumes to the same bits from a step where the uninterrupted run
    // also rebuilt its lists: a multiple of `checkpoint_every`, made 50 here
    // so that one falls inside a pour.
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("checkpoint_every = 10000", "checkpoint_every = 50");
    assert!(text.contains("checkpoint_every = 50"));
    let build = || {
        let spec = parse_scene(&text, "ebf-mini.toml").unwrap();
        build_scene(spec, "ebf-mini.toml", path.parent().unwrap(), Some(1)).unwrap()
    };
    let pouring = |s: &hoogoven_fullsim::sim::Simulation| {
        let k = s
            .effect_names()
            .iter()
            .position(|&e| e == "charging")
            .unwrap();
        s.effects()[k].report()["particles_still_pouring"]
            .as_u64()
            .unwrap()
    };
    // Step on until a layer is pouring (within the first 2 s of charging).
    let mut a = build();
    let mut steps = 0;
    while pouring(&a.sim) == 0 {
        assert!(a.sim.clock.time < 3.0, "no layer poured by 3 s");
        a.sim.run_steps(50).unwrap();
        steps += 50;
    }
    let left = pouring(&a.sim);
    let dir = std::env::temp_dir().join(format!("hoogoven-pour-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let ckpt = dir.join("c.bin");
    save_checkpoint(&ckpt, &a.sim, "pour").unwrap();
    let mut b = build();
    load_checkpoint(&ckpt, &mut b.sim, "pour").unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(pouring(&b.sim), left, "the remainder is restored");
    // On until the pour is done and the next layer has begun.
    a.sim.run_steps(2000).unwrap();
    b.sim.run_steps(2000).unwrap();
    let bits = |s: &hoogoven_fullsim::sim::Simulation| -> Vec<u64> {
        let p = &s.world.particles;
        (0..p.owned())
            .flat_map(|i| [p.pos[i].x, p.pos[i].y, p.pos[i].z, p.vel[i].z])
            .map(f64::to_bits)
            .chain([p.owned() as u64])
            .collect()
    };
    eprintln!(
        "checkpoint at step {steps} with {left} particles still to pour; {} particles 2000 steps on",
        a.sim.world.particles.owned()
    );
    assert_eq!(bits(&a.sim), bits(&b.sim), "resumed run differs");
}

/// `fill_layers`: the first entries of `[[charging.layers]]` are charged
/// once, in order, and only the rest repeat. The sweeps' mini slot gets a
/// fill layer of 12 coke spheres before its pellet / coke cycle (20 / 10);
/// each charged layer's tag says which entry it was, by its material and
/// its count. A fill that leaves nothing to repeat is refused, naming the
/// field.
#[test]
fn fill_layers_are_charged_once_before_the_cycle_repeats() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/sweeps/ebf-mini.toml");
    let base = std::fs::read_to_string(&path).unwrap();
    let fill = "first_tag = 1\nfill_layers = 1\n\n[[charging.layers]]\ntemplate = \"coke\"\nzones = [{ r_min = 0.0, r_max = 0.24, count = 12 }]\n";
    let text = base.replacen("first_tag = 1\n", fill, 1);
    assert!(text.contains("fill_layers = 1"));
    let spec = parse_scene(&text, "fill.toml").unwrap();
    let mut b = build_scene(spec, "fill.toml", path.parent().unwrap(), Some(1)).unwrap();
    let steps = (1.5 / b.derived.dt).round() as u64;
    b.sim.run_steps(steps).unwrap();
    let names = b.sim.effect_names();
    let k = names.iter().position(|&e| e == "charging").unwrap();
    let report = b.sim.effects()[k].report();
    assert_eq!(report["fill_layers"].as_u64(), Some(1), "{report}");
    let charged = report["layers_charged"].as_u64().unwrap();
    assert!(
        charged >= 5,
        "only {charged} layers charged in 1.5 s: {report}"
    );

    let world = &b.sim.world;
    let id = |name: &str| {
        let m = world
            .materials
            .materials
            .iter()
            .position(|m| m.name == name);
        hoogoven_fullsim::particles::MaterialId(m.unwrap() as u16)
    };
    let (coke, pellet) = (id("coke"), id("pellet"));
    let p = &world.particles;
    // Tag 1 is the fill, then tags 2, 3, ... cycle pellet (20), coke (10).
    // The newest layer may still be pouring, so it is left out.
    for tag in 1..charged as u32 {
        let of_tag: Vec<usize> = (0..p.owned()).filter(|&i| p.tag[i] == tag).collect();
        let (material, count) = match tag {
            1 => (coke, 12),
            t if t % 2 == 0 => (pellet, 20),
            _ => (coke, 10),
        };
        assert!(
            of_tag.iter().all(|&i| p.material[i] == material),
            "layer tag {tag}: expected material {material:?}"
        );
        // Pellets may already have melted at the drawn removal line.
        let n = of_tag.len();
        assert!(
            n == count || (material == pellet && n < count),
            "layer tag {tag}: {n} particles, expected {count}"
        );
    }

    let bad = base.replacen("first_tag = 1\n", "first_tag = 1\nfill_layers = 2\n", 1);
    let spec = parse_scene(&bad, "fill.toml").unwrap();
    let err = build_scene(spec, "fill.toml", path.parent().unwrap(), Some(1))
        .err()
        .expect("a fill as long as the layer list must be refused")
        .to_string();
    assert!(
        err.contains("charging.fill_layers") && err.contains('2'),
        "error names the field and value: {err}"
    );
}

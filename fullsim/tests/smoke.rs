//! Quick end-to-end check that a small bed settles under gravity.
use hoogoven_fullsim::scene::{build_scene, parse_scene};
use std::path::Path;

const BED: &str = r#"
[scene]
name = "smoke-bed"
seed = 7

[run]
end_time = 0.6
threads = 1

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
diameter = 0.01

[[walls]]
name = "bin"
kind = "box"
material = "glass"
min = [0, 0, 0]
max = [0.08, 0.08, 0.4]
open = ["+z"]

[[insert]]
template = "ball"
method = "lattice"
count = 400
min = [0, 0, 0.0]
max = [0.08, 0.08, 0.4]
"#;

#[test]
fn small_bed_settles() {
    let spec = parse_scene(BED, "smoke.toml").unwrap();
    let mut b = build_scene(spec, "smoke.toml", Path::new("."), None).unwrap();
    let steps = b.steps;
    eprintln!(
        "dt {} steps {} derived {:?}",
        b.derived.dt, steps, b.derived
    );
    let t = std::time::Instant::now();
    b.sim.run_steps(steps).unwrap();
    eprintln!(
        "wall {:?} ke {} stats {:?}",
        t.elapsed(),
        b.sim.world.kinetic_energy(),
        b.sim.stats()
    );
    let p = &b.sim.world.particles;
    let zmax = (0..p.owned())
        .map(|i| p.pos[i].z + p.radius[i])
        .fold(0.0, f64::max);
    let solid: f64 = (0..p.owned())
        .map(|i| 4.0 / 3.0 * std::f64::consts::PI * p.radius[i].powi(3))
        .sum();
    eprintln!("zmax {zmax} packing {}", solid / (0.08 * 0.08 * zmax));
    assert!(b.sim.world.kinetic_energy() < 1e-4);
}

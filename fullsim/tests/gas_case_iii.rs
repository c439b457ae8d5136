//! Case III with gas, CI-sized (issue 5): the hearth and bosh of the reduced
//! EBF slot (`scenes/reduced/case-iii-ebf-slot-*ms.toml`: same profile,
//! materials, particle sizes, grid spacing and tuyeres), filled with coke
//! and a pellet band near the walls, without charging, raceway sinks and
//! cohesive zone so that it runs in minutes. The bed settles for 1 s
//! without gas (shared by every run through a checkpoint), then CO is blown
//! in at 0, 20 and 40 m/s through the tuyeres for 1 s, with the standard
//! k-epsilon model as the study.
//!
//! Checked as numbers: more gas lowers the mean compressive force in the
//! hearth (the study, thesis 4.4: the force network in the hearth shrinks as
//! the gas rises), and the drag carries a growing share of the bed's weight.
//!
//! Not reproduced here, and checked as what this bed gives instead: the
//! study's rise of the centre gas share with more gas. In a burden that has
//! not rearranged, the bed's drag is in Ergun's inertial regime (particle
//! Reynolds numbers of hundreds to thousands), where the flow distribution
//! barely depends on the flow rate; the study's rise comes with the burden
//! changing shape over many charged layers (layers curving up at the axis,
//! pellet layers splitting into a coke-filled centre), which a CI-sized run
//! cannot show. The check is that the share changes by less than 0.01
//! between 20 and 40 m/s.

use hoogoven_fullsim::io::{load_checkpoint, save_checkpoint};
use hoogoven_fullsim::scene::{build_scene, parse_scene};
use std::path::Path;

const SCENE: &str = r#"
[scene]
name = "case-iii-gas-ci"
seed = 3
[run]
end_time = 2.0
dt = 1e-4
max_speed = 30
threads = 1
[contact]
rolling = "epsd"
[[materials]]
name = "coke"
density = 1000
shear_modulus = 1e7
poisson = 0.25
[[materials]]
name = "pellet"
density = 4000
shear_modulus = 1e7
poisson = 0.25
[[materials]]
name = "wall"
density = 7800
shear_modulus = 1e7
poisson = 0.25
[[interactions]]
between = ["coke", "*"]
restitution = 0.2
static_friction = 0.5
rolling_friction = 0.05
[[interactions]]
between = ["pellet", "*"]
restitution = 0.2
static_friction = 0.2
rolling_friction = 0.02
[[interactions]]
between = ["pellet", "coke"]
restitution = 0.2
static_friction = 0.35
rolling_friction = 0.035
[[interactions]]
between = ["wall", "wall"]
restitution = 0.2
static_friction = 0.5
rolling_friction = 0.05
[[templates]]
name = "coke"
material = "coke"
shape = "bipyramid6"
diameter = 0.032
width = 0.072
[[templates]]
name = "pellet"
material = "pellet"
diameter = 0.04
[[walls]]
name = "profile"
kind = "profile"
mode = "slot"
material = "wall"
points = [[0.6, 0.0], [0.6, 0.3], [0.75, 1.0], [0.75, 2.0]]
[[walls]]
name = "hearth"
kind = "plane"
material = "wall"
point = [0, 0, 0]
normal = [0, 0, 1]
[periodic]
y = [0.0, 0.12]
[[insert]]
template = "coke"
method = "lattice"
count = 300
min = [-0.75, 0.0, 0.0]
max = [0.75, 0.12, 1.5]
[[insert]]
template = "pellet"
method = "lattice"
count = 60
min = [0.35, 0.0, 1.5]
max = [0.75, 0.12, 2.0]
tag = 1
[[insert]]
template = "pellet"
method = "lattice"
count = 60
min = [-0.75, 0.0, 1.5]
max = [-0.35, 0.12, 2.0]
tag = 1
[observe]
radial = "abs_x"
r_max = 0.75
z_min = 0.0
z_max = 2.0
nr = 10
nz = 20
shaft = [0.8, 1.2]
hearth = [0.0, 0.3]
ore = "pellet"
average_from = 1.5
every = 0.01
[output]
checkpoint_every = 2000
[gas]
cells = [22, 1, 34]
min = [-0.75, 0.0, 0.0]
max = [0.75, 0.12, 2.0]
every = 50
start = 1.0
ramp = 0.3
[gas.turbulence]
model = "k_epsilon"
[[gas.inlets]]
name = "tuyere-left"
min = [-0.70, -1.0, 0.25]
max = [-0.55, 1.0, 0.28]
velocity = U_IN
[[gas.inlets]]
name = "tuyere-right"
min = [0.55, -1.0, 0.25]
max = [0.70, 1.0, 0.28]
velocity = U_IN
[gas.observe]
centre_radius = 0.15
average_from = 1.5
"#;

struct Outcome {
    centre_share: f64,
    hearth_force: f64,
    bed_speed: f64,
    pressure_drop: f64,
    gas_fraction: f64,
}

fn run(u: f64, ckpt: &Path) -> Outcome {
    let text = SCENE.replace("U_IN", &format!("{u:.1}"));
    let spec = parse_scene(&text, "case-iii-ci.toml").unwrap();
    let mut b = build_scene(spec, "case-iii-ci.toml", Path::new("."), Some(1)).unwrap();
    let settle = (1.0 / b.derived.dt).round() as u64;
    if ckpt.exists() {
        load_checkpoint(ckpt, &mut b.sim, "case-iii-ci").unwrap();
    } else {
        b.sim.run_steps(settle).unwrap();
        save_checkpoint(ckpt, &b.sim, "case-iii-ci").unwrap();
    }
    assert_eq!(b.sim.clock.step, settle);
    let steps = b.steps;
    b.sim.run_steps(steps - settle).unwrap();
    let names = b.sim.effect_names();
    let gas = names.iter().position(|&e| e == "gas").unwrap();
    let obs = names.iter().position(|&e| e == "observe").unwrap();
    let g = b.sim.effects()[gas].report();
    let o = b.sim.effects()[obs].report();
    let go = &g["observables"];
    let f = |v: &serde_json::Value| v.as_f64().unwrap_or(f64::NAN);
    let weight = b.sim.world.total_mass() * 9.81;
    Outcome {
        centre_share: f(&go["centre_share"]),
        hearth_force: f(&o["hearth_mean_compressive_force_N"]),
        bed_speed: f(&go["bed_mean_gas_speed_m_per_s"]),
        pressure_drop: f(&go["pressure_drop_pa"]),
        gas_fraction: f(&g["drag_on_particles_n"][2]) / weight,
    }
}

#[test]
#[cfg_attr(
    not(feature = "heavy"),
    ignore = "heavy: cargo test --release -p hoogoven-fullsim --features heavy"
)]
fn more_gas_unloads_the_hearth() {
    let dir = std::env::temp_dir().join(format!("hoogoven-case-iii-ci-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let ckpt = dir.join("settled.bin");
    let _ = std::fs::remove_file(&ckpt);
    let r0 = run(0.0, &ckpt);
    let r20 = run(20.0, &ckpt);
    let r40 = run(40.0, &ckpt);
    let _ = std::fs::remove_dir_all(&dir);
    for (u, r) in [(0, &r0), (20, &r20), (40, &r40)] {
        eprintln!(
            "case III CI, {u} m/s: centre share {:.4}, hearth mean compressive force {:.3} N, bed gas speed {:.3} m/s, pressure drop {:.1} Pa, drag/weight {:.3}",
            r.centre_share, r.hearth_force, r.bed_speed, r.pressure_drop, r.gas_fraction
        );
    }
    assert!(r0.hearth_force.is_finite() && r0.hearth_force > 0.0);
    assert!(
        r40.hearth_force < r20.hearth_force && r20.hearth_force < r0.hearth_force,
        "hearth compressive force must fall with gas: {} / {} / {} N",
        r0.hearth_force,
        r20.hearth_force,
        r40.hearth_force
    );
    assert!(
        r40.gas_fraction > r20.gas_fraction && r20.gas_fraction > 0.0,
        "drag / weight must grow with gas: {} at 20 m/s, {} at 40 m/s",
        r20.gas_fraction,
        r40.gas_fraction
    );
    assert!(
        (r40.centre_share - r20.centre_share).abs() < 0.01,
        "centre share in the unchanged burden: {} at 20 m/s, {} at 40 m/s",
        r20.centre_share,
        r40.centre_share
    );
}

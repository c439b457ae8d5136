//! Extending a finished run: resuming its final checkpoint with a later end
//! (what `hoogoven run --resume --until T` does) continues to the same bits
//! as one run to that end, and a checkpoint past the end is refused.
use hoogoven_fullsim::io::SceneInfo;
use hoogoven_fullsim::run::{RunOptions, run_scene};
use hoogoven_fullsim::scene::{build_scene, parse_scene, scene_hash};
use std::path::{Path, PathBuf};

const BED: &str = r#"
[scene]
name = "extend-bed"
seed = 11

[run]
steps = 600
dt = 1e-5
threads = 1

[output]
series_every = 1e-3
checkpoint_every = 200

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
max = [0.06, 0.06, 0.2]
open = ["+z"]

[[insert]]
template = "ball"
method = "lattice"
count = 150
min = [0, 0, 0.0]
max = [0.06, 0.06, 0.2]
"#;

/// Runs the scene to `steps` steps into `out`, as `hoogoven run --until`
/// does: the end is overridden, the scene hash stays that of the text.
fn run_to(out: &Path, steps: u64, resume: bool) -> Result<(), String> {
    let mut spec = parse_scene(BED, "extend.toml").map_err(|e| e.to_string())?;
    spec.run.steps = Some(steps);
    spec.run.end_time = None;
    let built =
        build_scene(spec, "extend.toml", Path::new("."), Some(1)).map_err(|e| e.to_string())?;
    let info = SceneInfo {
        name: "extend-bed".into(),
        file: "extend.toml".into(),
        hash: scene_hash(BED),
        seed: 11,
    };
    let opts = RunOptions {
        out: out.to_path_buf(),
        resume,
        also_accept: None,
    };
    run_scene(built, &info, &opts, &mut |_| {})
        .map(|_| ())
        .map_err(|e| e.to_string())
}

fn fresh(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("hoogoven-extend-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn a_finished_run_extended_by_resume_matches_one_longer_run() {
    let straight = fresh("straight");
    run_to(&straight, 1200, false).unwrap();
    let extended = fresh("extended");
    run_to(&extended, 600, false).unwrap();
    run_to(&extended, 1200, true).unwrap();
    for file in ["series.csv", "checkpoint.bin"] {
        let a = std::fs::read(straight.join(file)).unwrap();
        let b = std::fs::read(extended.join(file)).unwrap();
        assert!(
            a == b,
            "{file} differs between one run to step 1200 and a run to 600 extended to 1200"
        );
    }
    // The series really covers the extension: rows up to 12 ms.
    let series = std::fs::read_to_string(extended.join("series.csv")).unwrap();
    let last_t: f64 = series
        .lines()
        .last()
        .unwrap()
        .split(',')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!((last_t - 0.012).abs() < 1e-9, "last row at t = {last_t} s");
    let _ = std::fs::remove_dir_all(&straight);
    let _ = std::fs::remove_dir_all(&extended);
}

#[test]
fn resuming_to_an_end_before_the_checkpoint_is_refused() {
    let d = fresh("past");
    run_to(&d, 600, false).unwrap();
    let err = run_to(&d, 400, true).unwrap_err();
    assert!(
        err.contains("past this run's end") && err.contains("checkpoint.bin"),
        "error names the checkpoint and why: {err}"
    );
    let _ = std::fs::remove_dir_all(&d);
}

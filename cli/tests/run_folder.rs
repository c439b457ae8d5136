//! What `hoogoven run` does to its output folder (issue 24, items 6, 7, 9
//! and 11), on scenes of a dozen beads that run in well under a second:
//!
//! - a folder holding a run is refused unless `--resume` or `--overwrite`,
//!   and then left byte for byte as it was; `--overwrite` replaces the run as
//!   a whole, and a failed or killed overwrite leaves the old run whole;
//! - resuming a finished run keeps its `summary.json`;
//! - a picture that cannot be drawn is a warning and the run ends with its
//!   summary; pictures are switched off by the scene or `--no-pictures`;
//! - an end time or thread count that cannot run is refused before any file
//!   is written.

mod common;

use common::{hoogoven, snapshot};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Twelve beads settling in an open box: 3000 steps, frames every 0.05 s.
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

[output]
series_every = 0.01
particles_every = 0.05
checkpoint_every = 1000
"#;

/// Eight beads at the bottom of a gas column 0.1 m wide and `height` m
/// high (its pictures are 1200 px wide: 2 m make them 17 314 px high, over
/// the 16 000 px a picture may be).
fn gas_column(height: f64) -> String {
    format!(
        r#"
[scene]
name = "gas-column"
seed = 1

[run]
steps = 200
impact_speed = 1.0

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
name = "bead"
material = "glass"
diameter = 0.02

[[walls]]
name = "bin"
kind = "box"
material = "glass"
min = [-0.05, 0.0, 0.0]
max = [0.05, 0.1, {height}]
open = ["+z"]

[[insert]]
template = "bead"
method = "lattice"
count = 8
min = [-0.049, 0.001, 0.001]
max = [0.049, 0.099, 0.2]

[output]
series_every = 0.0
particles_every = 0.0

[gas]
cells = [2, 1, 8]
min = [-0.05, 0.0, 0.0]
max = [0.05, 0.1, {height}]
every = 50

[[gas.inlets]]
name = "bottom"
min = [-0.05, -1.0, -0.01]
max = [0.05, 1.0, 0.01]
velocity = 0.5
"#
    )
}

/// A fresh, empty folder for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("run_folder")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Writes `text` as `dir/name` and returns its path.
fn scene(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

const LIMIT: Duration = Duration::from_secs(120);

/// Names of the entries of `dir`, sorted.
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap()
}

/// A first run of the beads into `dir/run`; returns the scene and the folder.
fn first_run(dir: &Path) -> (PathBuf, PathBuf) {
    let s = scene(dir, "beads.toml", BEADS);
    let out = dir.join("run");
    let o = hoogoven(
        dir,
        &["run", s.to_str().unwrap(), "--out", "run", "--quiet"],
        LIMIT,
    );
    assert!(o.ok, "{}", o.stderr);
    (s, out)
}

/// Item 6: a rerun used to truncate `series.csv` first and leave the old
/// frames beside the new; now it is refused and nothing changes.
#[test]
fn a_rerun_into_a_run_folder_is_refused_and_changes_nothing() {
    let dir = scratch("refused");
    let (s, out) = first_run(&dir);
    let before = snapshot(&out);
    assert!(before.len() > 10, "{:?}", before.keys());
    let o = hoogoven(
        &dir,
        &["run", s.to_str().unwrap(), "--out", "run", "--quiet"],
        LIMIT,
    );
    assert!(!o.ok, "a rerun into a run folder was accepted");
    for needle in ["--out run", "--resume", "--overwrite", "series.csv"] {
        assert!(o.stderr.contains(needle), "lacks {needle:?}: {}", o.stderr);
    }
    assert!(
        snapshot(&out) == before,
        "the refused rerun changed the folder"
    );
}

/// Item 6: `--overwrite` replaces the run as a whole: none of the old
/// run's frames or pictures survive beside the new ones.
#[test]
fn overwrite_replaces_the_previous_run_as_a_whole() {
    let dir = scratch("overwrite");
    let (_, out) = first_run(&dir);
    assert_eq!(names(&out.join("particles")).len(), 6);
    // The second run: another name, only its last frame.
    let b = scene(
        &dir,
        "beads-b.toml",
        &BEADS
            .replace("name = \"beads\"", "name = \"beads-b\"")
            .replace("particles_every = 0.05", "particles_every = 0.0"),
    );
    let o = hoogoven(
        &dir,
        &[
            "run",
            b.to_str().unwrap(),
            "--out",
            "run",
            "--quiet",
            "--overwrite",
        ],
        LIMIT,
    );
    assert!(o.ok, "{}", o.stderr);
    assert_eq!(summary(&out)["scene"], "beads-b");
    assert_eq!(names(&out.join("particles")), ["00003000.vtp"]);
    assert_eq!(
        names(&out.join("pictures")),
        ["speed-00003000.png", "tag-00003000.png"]
    );
    // No staging or replaced folder is left beside it.
    let left: Vec<String> = names(&dir)
        .into_iter()
        .filter(|n| n.starts_with(".run."))
        .collect();
    assert!(left.is_empty(), "{left:?}");
}

/// Item 6: an overwrite whose run fails (an anomaly: a speed limit the
/// falling beads pass at once) leaves the previous run byte for byte.
#[test]
fn a_failed_overwrite_leaves_the_previous_run_untouched() {
    let dir = scratch("failed-overwrite");
    let (_, out) = first_run(&dir);
    let before = snapshot(&out);
    let bad = scene(
        &dir,
        "fast.toml",
        &BEADS.replace("impact_speed = 1.0", "impact_speed = 1.0\nmax_speed = 1e-6"),
    );
    let o = hoogoven(
        &dir,
        &[
            "run",
            bad.to_str().unwrap(),
            "--out",
            "run",
            "--quiet",
            "--overwrite",
        ],
        LIMIT,
    );
    assert!(!o.ok, "the anomaly did not fail the run: {}", o.stderr);
    assert!(o.stderr.contains("anomaly"), "{}", o.stderr);
    assert!(o.stderr.contains("untouched"), "{}", o.stderr);
    assert!(
        snapshot(&out) == before,
        "a failed overwrite changed the run"
    );
}

/// Item 6: an overwrite killed while it runs leaves the previous run whole.
#[test]
fn an_overwrite_killed_midway_leaves_the_previous_run_whole() {
    let dir = scratch("killed-overwrite");
    let (_, out) = first_run(&dir);
    let before = snapshot(&out);
    let long = scene(
        &dir,
        "long.toml",
        &BEADS.replace("steps = 3000", "steps = 100000000"),
    );
    let mut child = Command::new(env!("CARGO_BIN_EXE_hoogoven"))
        .args([
            "run",
            long.to_str().unwrap(),
            "--out",
            "run",
            "--quiet",
            "--overwrite",
        ])
        .current_dir(&dir)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Kill it once it has written rows and frames of its own.
    let t0 = Instant::now();
    let staging = loop {
        let found = names(&dir)
            .into_iter()
            .find(|n| n.starts_with(".run.new-"))
            .map(|n| dir.join(n));
        if let Some(s) = found.filter(|s| s.join("particles").join("00000699.vtp").exists()) {
            break s;
        }
        assert!(
            t0.elapsed() < LIMIT && child.try_wait().unwrap().is_none(),
            "the overwrite never wrote its frames beside the run"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(
        snapshot(&out) == before,
        "a killed overwrite changed the run"
    );
    assert!(staging.join("series.csv").exists());
}

/// Item 7: `--resume` on a finished run used to rewrite `summary.json`
/// with zero elastic energy, overlap and throughput and no stage timings.
#[test]
fn resuming_a_finished_run_keeps_its_summary() {
    let dir = scratch("resume-finished");
    let (s, out) = first_run(&dir);
    let kept = std::fs::read(out.join("summary.json")).unwrap();
    let v = summary(&out);
    // The figures a resume could lose are there to lose.
    assert!(v["energy"]["elastic"].as_f64().unwrap() > 0.0, "{v}");
    assert!(v["max_overlap_ratio"].as_f64().unwrap() > 0.0, "{v}");
    assert!(v["throughput"].as_f64().unwrap() > 0.0, "{v}");
    assert!(!v["wall_time"]["stages"].as_object().unwrap().is_empty());
    let o = hoogoven(
        &dir,
        &[
            "run",
            s.to_str().unwrap(),
            "--out",
            "run",
            "--quiet",
            "--resume",
        ],
        LIMIT,
    );
    assert!(o.ok, "{}", o.stderr);
    assert!(
        o.stderr.contains("already ended at step 3000"),
        "{}",
        o.stderr
    );
    let after = std::fs::read(out.join("summary.json")).unwrap();
    assert!(
        after == kept,
        "summary.json changed:\n{}",
        String::from_utf8_lossy(&after)
    );
}

/// Item 9: a gas picture too tall to draw used to stop the run before its
/// summary; now it is a warning (stderr and summary) and the run ends.
#[test]
fn a_gas_picture_that_cannot_be_drawn_warns_and_the_run_ends() {
    let dir = scratch("gas-picture");
    let s = scene(&dir, "column.toml", &gas_column(2.0));
    let o = hoogoven(
        &dir,
        &["run", s.to_str().unwrap(), "--out", "run", "--quiet"],
        LIMIT,
    );
    assert!(o.ok, "{}", o.stderr);
    let out = dir.join("run");
    let warnings = summary(&out)["warnings"].clone();
    let w = warnings[0].as_str().unwrap_or_default();
    assert!(
        w.starts_with("gas: its pictures were not drawn"),
        "{warnings}"
    );
    assert!(w.contains("17314 px high") && w.contains("16000 px"), "{w}");
    assert!(w.contains("pictures = false"), "{w}");
    assert!(!w.contains("width_px"), "advice names no scene field: {w}");
    assert!(
        o.stderr.contains("warning: gas: its pictures"),
        "{}",
        o.stderr
    );
    assert!(out.join("gas").join("00000200.vtr").exists());
    assert!(out.join("pictures").join("tag-00000200.png").exists());
}

/// Item 9: `[output] pictures = false` and `--no-pictures` draw none (not
/// even the gas effect's two); by default the same scene draws four.
#[test]
fn pictures_are_switched_off_by_the_scene_and_by_no_pictures() {
    let dir = scratch("no-pictures");
    let text = gas_column(0.4);
    let on = scene(&dir, "on.toml", &text);
    let off = scene(
        &dir,
        "off.toml",
        &text.replace("[output]\n", "[output]\npictures = false\n"),
    );
    for (s, out, extra) in [
        (&on, "on", None),
        (&off, "off", None),
        (&on, "flag", Some("--no-pictures")),
    ] {
        let mut args = vec!["run", s.to_str().unwrap(), "--out", out, "--quiet"];
        args.extend(extra);
        let o = hoogoven(&dir, &args, LIMIT);
        assert!(o.ok, "{}", o.stderr);
        assert!(dir.join(out).join("summary.json").exists());
        assert!(dir.join(out).join("gas").join("00000200.vtr").exists());
    }
    assert_eq!(
        names(&dir.join("on").join("pictures")),
        [
            "gas-speed.png",
            "solid-fraction.png",
            "speed-00000200.png",
            "tag-00000200.png"
        ]
    );
    assert!(!dir.join("off").join("pictures").exists());
    assert!(!dir.join("flag").join("pictures").exists());
}

/// Item 11: `--until 1e308` used to saturate the step count at u64::MAX and
/// run forever; now it is refused with the numbers before any file.
#[test]
fn an_end_time_beyond_the_step_limit_is_refused_before_any_file() {
    let dir = scratch("until");
    let s = scene(&dir, "beads.toml", BEADS);
    let o = hoogoven(
        &dir,
        &[
            "run",
            s.to_str().unwrap(),
            "--out",
            "run",
            "--quiet",
            "--until",
            "1e308",
        ],
        Duration::from_secs(30),
    );
    assert!(!o.ok);
    for needle in ["--until 1e308", "steps of dt = 7.1512e-5 s", "at most 1e12"] {
        assert!(o.stderr.contains(needle), "lacks {needle:?}: {}", o.stderr);
    }
    assert!(!dir.join("run").exists());
}

/// Item 11: a thread count far beyond the cores is refused, naming the cap.
#[test]
fn a_thread_count_beyond_the_cap_is_refused() {
    let dir = scratch("threads");
    let s = scene(&dir, "beads.toml", BEADS);
    let o = hoogoven(
        &dir,
        &[
            "run",
            s.to_str().unwrap(),
            "--out",
            "run",
            "--quiet",
            "--threads",
            "1000000",
        ],
        Duration::from_secs(30),
    );
    assert!(!o.ok);
    assert!(o.stderr.contains("--threads 1000000"), "{}", o.stderr);
    assert!(o.stderr.contains("x the"), "{}", o.stderr);
    assert!(!dir.join("run").exists());
    let many = scene(
        &dir,
        "many.toml",
        &BEADS.replace("steps = 3000", "steps = 3000\nthreads = 1000000"),
    );
    let o = hoogoven(
        &dir,
        &["check", many.to_str().unwrap()],
        Duration::from_secs(30),
    );
    assert!(!o.ok, "check passed run.threads = 1000000");
    assert!(o.stderr.contains("run.threads = 1000000"), "{}", o.stderr);
}

//! What `hoogoven sweep` refuses and how it reruns (issue 24, items 8 and
//! 10), on a base scene of a dozen beads that runs in well under a second:
//!
//! - a plan whose parameters set the same field, or whose box leaves the
//!   scene's valid ranges, is refused before any file is written;
//! - `sweep collect` refuses a run whose recorded scene is not what the
//!   plan and its parameters give (a hand-edited `sweep.json` or
//!   `params.json`), and writes no dataset;
//! - a run that starts over replaces its folder as a whole;
//! - a scene whose particles would not fit in memory is refused by
//!   `check`, `run` and `sweep` before anything is allocated.

mod common;

use common::{hoogoven, snapshot};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// Twelve beads settling in an open box: 200 steps, a checkpoint every 100.
const BEADS: &str = r#"
[scene]
name = "beads"
seed = 3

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
particles_every = 0.0
checkpoint_every = 100
pictures = false
"#;

/// A plan over `beads.toml` with `samples` Latin-hypercube points and the
/// given `[[parameters]]` tables; its one output is the step count.
fn plan(samples: usize, parameters: &str) -> String {
    format!(
        r#"
[sweep]
name = "beads"
base_scene = "beads.toml"
method = "lhs"
seed = 2
samples = {samples}

{parameters}

[[outputs]]
name = "steps"
group = "run"
kind = "scalar"
pointer = "/steps"
"#
    )
}

/// The bead density swept over 2000-3000 kg/m^3.
const DENSITY: &str = r#"
[[parameters]]
name = "density"
path = "materials[name=glass].density"
min = 2000.0
max = 3000.0
"#;

/// A fresh folder for one test, holding `beads.toml` and `plan.toml`.
fn scratch(name: &str, plan_text: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("sweep_refusals")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("beads.toml"), BEADS).unwrap();
    std::fs::write(dir.join("plan.toml"), plan_text).unwrap();
    dir
}

const LIMIT: Duration = Duration::from_secs(60);

/// Runs `hoogoven ARGS` in `dir`, expects a refusal naming every one of
/// `needles`, and checks that `dir` is byte for byte as it was.
fn refused(dir: &Path, args: &[&str], needles: &[&str]) -> String {
    let before = snapshot(dir);
    let o = hoogoven(dir, args, LIMIT);
    assert!(!o.ok, "hoogoven {args:?} was accepted: {}", o.stderr);
    for n in needles {
        assert!(o.stderr.contains(n), "lacks {n:?}: {}", o.stderr);
    }
    assert!(!o.stderr.contains("panicked"), "{}", o.stderr);
    assert!(
        snapshot(dir) == before,
        "the refusal changed {}",
        dir.display()
    );
    o.stderr
}

/// Runs the sweep of `dir/plan.toml` into `dir/sweep`, expecting success.
fn sweep(dir: &Path) {
    let o = hoogoven(dir, &["sweep", "plan.toml", "--out", "sweep"], LIMIT);
    assert!(o.ok, "{}", o.stderr);
}

fn read_json(path: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

fn write_json(path: &Path, v: &serde_json::Value) {
    std::fs::write(path, serde_json::to_vec_pretty(v).unwrap()).unwrap();
}

/// Names of the entries of `dir`, sorted.
fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// A run whose scene changed, or whose checkpoint does not resume, used to
/// be rerun into its folder, over the earlier attempt's files: a stale
/// file stayed beside the new run. Now the rerun replaces the folder whole.
#[test]
fn a_rerun_of_a_sweep_run_replaces_its_folder_as_a_whole() {
    let dir = scratch("rerun", &plan(1, DENSITY));
    sweep(&dir);
    let run = dir.join("sweep/runs/run-0000");
    let scene = std::fs::read_to_string(run.join("scene.toml")).unwrap();
    // What the run computed (its wall times differ from rerun to rerun).
    let computed = |run: &Path| {
        let s = read_json(&run.join("summary.json"));
        (
            s["steps"].clone(),
            s["energy"].clone(),
            s["max_overlap_ratio"].clone(),
        )
    };
    let first = computed(&run);

    // The scene changed since the attempt (edited by hand, another version).
    std::fs::remove_file(run.join("done.json")).unwrap();
    std::fs::write(run.join("scene.toml"), format!("{scene}# edited\n")).unwrap();
    std::fs::write(run.join("stale.txt"), "of the earlier attempt").unwrap();
    sweep(&dir);
    assert!(run.join("done.json").is_file());
    assert!(!run.join("stale.txt").exists(), "{:?}", names(&run));
    assert_eq!(
        std::fs::read_to_string(run.join("scene.toml")).unwrap(),
        scene
    );
    assert_eq!(computed(&run), first);

    // The checkpoint of the same scene does not resume (torn, another format).
    std::fs::remove_file(run.join("done.json")).unwrap();
    std::fs::write(run.join("checkpoint.bin"), b"not a checkpoint").unwrap();
    std::fs::write(run.join("stale.txt"), "of the earlier attempt").unwrap();
    sweep(&dir);
    assert!(run.join("done.json").is_file());
    assert!(!run.join("stale.txt").exists(), "{:?}", names(&run));
    assert_eq!(computed(&run), first);
    assert_eq!(
        names(&dir.join("sweep/runs")),
        ["run-0000"],
        "no attempt is left beside the run"
    );
}

/// Item 8: two parameters on one field used to run with the second's value
/// while `params.json` and the dataset recorded both. Now the plan is
/// refused, naming both parameters and the path, before any file exists;
/// so is the same field written another way, and a parameter on the seed.
#[test]
fn two_parameters_on_one_field_are_refused_naming_both() {
    let twice = |path_b: &str| {
        plan(
            2,
            &format!(
                r#"{DENSITY}
[[parameters]]
name = "heavier"
path = "{path_b}"
min = 4000.0
max = 5000.0
"#
            ),
        )
    };
    let dir = scratch("same-path", &twice("materials[name=glass].density"));
    let args = ["sweep", "plan.toml", "--out", "sweep"];
    let e = refused(
        &dir,
        &args,
        &[
            "plan.toml",
            "parameters[1].path",
            "density",
            "heavier",
            "materials[name=glass].density",
        ],
    );
    assert!(!dir.join("sweep").exists(), "{e}");

    std::fs::write(dir.join("plan.toml"), twice("materials.0.density")).unwrap();
    refused(
        &dir,
        &args,
        &[
            "parameters[1].path = materials.0.density",
            "parameters[0] (density)",
            "parameters[1] (heavier)",
            "materials[name=glass].density",
        ],
    );

    let seed = DENSITY
        .replace("materials[name=glass].density", "scene.seed")
        .replace("2000.0", "1.0")
        .replace("3000.0", "9.0");
    std::fs::write(dir.join("plan.toml"), plan(2, &seed)).unwrap();
    refused(&dir, &args, &["parameters[0].path = scene.seed", "density"]);

    // A `[fixed]` override on a swept field would be silently replaced.
    let fixed = format!("{DENSITY}\n[fixed]\n\"materials.0.density\" = 2500.0\n");
    std::fs::write(dir.join("plan.toml"), plan(2, &fixed)).unwrap();
    refused(
        &dir,
        &args,
        &["fixed.\"materials.0.density\"", "parameters[0] (density)"],
    );

    // One parameter with two paths to one field is no conflict.
    let both = DENSITY.replace(
        "path = \"materials[name=glass].density\"",
        "path = [\"materials[name=glass].density\", \"materials.0.density\"]",
    );
    std::fs::write(dir.join("plan.toml"), plan(1, &both)).unwrap();
    sweep(&dir);
}

/// Item 8: a box reaching outside the scene's valid ranges used to be found
/// only by the runs sampled there (and only the first run was built before
/// the sweep began). Now the scene is built at each parameter's bounds and
/// the plan refused before any file, naming the parameter, its bound and
/// what the scene accepts.
#[test]
fn a_box_outside_the_scene_valid_range_is_refused_before_any_run() {
    let poisson = r#"
[[parameters]]
name = "poisson"
path = "materials[name=glass].poisson"
min = 0.2
max = 0.7
"#;
    let dir = scratch("box", &plan(4, poisson));
    let e = refused(
        &dir,
        &["sweep", "plan.toml", "--out", "sweep"],
        &[
            "plan.toml",
            "parameters[0].max = 0.7",
            "poisson = 0.7",
            "materials[0].poisson",
            "(-1, 0.5]",
        ],
    );
    assert!(!dir.join("sweep").exists(), "{e}");

    // The lower bound, of an integer field: no bead fits a count below 1 ...
    let count = r#"
[[parameters]]
name = "beads"
path = "insert.0.count"
min = -3.0
max = 12.0
"#;
    std::fs::write(dir.join("plan.toml"), plan(4, count)).unwrap();
    refused(
        &dir,
        &["sweep", "plan.toml", "--out", "sweep"],
        &["parameters[0].min = -3", "beads = -3", "insert.0.count"],
    );
    // ... and a box inside the valid ranges runs.
    std::fs::write(
        dir.join("plan.toml"),
        plan(1, &poisson.replace("0.7", "0.5")),
    )
    .unwrap();
    sweep(&dir);
}

/// Item 8: `sweep collect` took each run's parameters from `sweep.json` as
/// they stood, so a hand edit there (or in `params.json`) went into the
/// dataset beside values the run computed with others. Now each run is
/// checked against what the plan gives, and a run that differs stops the
/// collect, naming the run and what differs, with no dataset written.
#[test]
fn collect_refuses_a_run_whose_recorded_parameters_were_edited() {
    let dir = scratch("collect", &plan(2, DENSITY));
    sweep(&dir);
    let o = hoogoven(
        &dir,
        &["sweep", "collect", "sweep", "--out", "data.json"],
        LIMIT,
    );
    assert!(o.ok, "{}", o.stderr);
    let collect = ["sweep", "collect", "sweep", "--out", "edited.json"];

    // sweep.json: run-0001's density moved by hand.
    let manifest = dir.join("sweep/sweep.json");
    let original = read_json(&manifest);
    let ran = original["runs"][1]["params"][0].as_f64().unwrap();
    let mut edited = original.clone();
    edited["runs"][1]["params"][0] = serde_json::json!(ran + 100.0);
    write_json(&manifest, &edited);
    let e = refused(
        &dir,
        &collect,
        &[
            "run-0001",
            "sweep.json",
            "density",
            &format!("{}", ran + 100.0),
        ],
    );
    assert!(
        e.contains(&format!("{ran}")),
        "names the value the run had: {e}"
    );
    write_json(&manifest, &original);

    // params.json of run-0000 edited.
    let params = dir.join("sweep/runs/run-0000/params.json");
    let original = read_json(&params);
    let mut edited = original.clone();
    edited["params"]["density"] = serde_json::json!(1234.5);
    write_json(&params, &edited);
    refused(
        &dir,
        &collect,
        &["run-0000", "params.json", "density", "1234.5"],
    );
    write_json(&params, &original);

    // The plan text in sweep.json edited: the scene the runs ran is no
    // longer the one the plan gives (same parameters, another fixed field).
    let mut edited = read_json(&manifest);
    let text = edited["plan_text"].as_str().unwrap().to_string();
    edited["plan_text"] = serde_json::json!(format!("{text}\n[fixed]\n\"run.steps\" = 150\n"));
    write_json(&manifest, &edited);
    refused(&dir, &collect, &["run-0000", "done.json", "scene_hash"]);
    let mut back = read_json(&manifest);
    back["plan_text"] = serde_json::json!(text);
    write_json(&manifest, &back);

    // Untouched again: collected.
    let o = hoogoven(&dir, &collect, LIMIT);
    assert!(o.ok, "{}", o.stderr);
}

/// Item 10: `check` inserted a billion particles before estimating their
/// memory (an out-of-memory kill after 13 s). Now `check`, `run` and
/// `sweep` refuse before allocating, with the figure and the limit, and
/// `--max-memory` sets the limit.
#[test]
fn a_scene_beyond_the_memory_limit_is_refused_by_check_run_and_sweep() {
    let dir = scratch("memory", &plan(1, DENSITY));
    let billion = BEADS.replace("count = 12", "count = 1000000000");
    std::fs::write(dir.join("billion.toml"), billion).unwrap();
    let needles = [
        "billion.toml",
        "insert[0].count = 1000000000",
        "1000000000 spheres",
        "above the memory limit of",
        "--max-memory",
    ];
    refused(&dir, &["check", "billion.toml"], &needles);
    let e = refused(
        &dir,
        &["run", "billion.toml", "--out", "out", "--quiet"],
        &needles,
    );
    assert!(!dir.join("out").exists(), "{e}");

    // --max-memory sets the limit, both ways, on check, run and sweep.
    let low = ["limit of 1.0 KiB (--max-memory)", "insert[0].count = 12"];
    refused(&dir, &["check", "beads.toml", "--max-memory", "1KiB"], &low);
    refused(
        &dir,
        &["run", "beads.toml", "--out", "out", "--max-memory", "1KiB"],
        &low,
    );
    refused(
        &dir,
        &[
            "sweep",
            "plan.toml",
            "--out",
            "sweep",
            "--max-memory",
            "1KiB",
        ],
        &low,
    );
    refused(
        &dir,
        &["check", "beads.toml", "--max-memory", "12 parsecs"],
        &["--max-memory", "12 parsecs", "GiB"],
    );
    let o = hoogoven(
        &dir,
        &["check", "beads.toml", "--max-memory", "1.5GiB"],
        LIMIT,
    );
    assert!(o.ok, "{}", o.stderr);
    let o = hoogoven(
        &dir,
        &[
            "sweep",
            "plan.toml",
            "--out",
            "sweep",
            "--max-memory",
            "1GiB",
        ],
        LIMIT,
    );
    assert!(o.ok, "{}", o.stderr);
    // A Slurm script's tasks are held to the limit the sweep was given.
    let slurm = [
        "sweep",
        "plan.toml",
        "--out",
        "sweep",
        "--max-memory",
        "1GiB",
        "--slurm",
        "job.sh",
    ];
    let o = hoogoven(&dir, &slurm, LIMIT);
    assert!(o.ok, "{}", o.stderr);
    let script = std::fs::read_to_string(dir.join("job.sh")).unwrap();
    assert!(
        script.contains("/1\" --max-memory 1073741824\n"),
        "{script}"
    );
}

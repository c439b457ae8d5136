//! Every scene shipped in `scenes/` (the study's cases at their sizes, the
//! reduced cases, the sweep bases, the benchmark and study scenes) parses,
//! builds and takes its first steps: no error, no anomaly, every sphere at
//! a finite position and slower than 100 m/s, and no averaging window that
//! opens only after the run's end. This is not a run to the end (the
//! full-size cases take hours to days); it is that each file is a scene
//! `hoogoven run` accepts and starts. The reduced cases run to their end
//! in the other test files.

use hoogoven_fullsim::scene::{build_scene, parse_scene};
use std::path::{Path, PathBuf};

/// Steps each scene takes.
const STEPS: u64 = 20;

fn scene_files() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
    let mut files = vec![];
    for dir in ["", "reduced", "sweeps", "bench", "study"] {
        let d = root.join(dir);
        for e in std::fs::read_dir(&d).unwrap_or_else(|e| panic!("{}: {e}", d.display())) {
            let p = e.unwrap().path();
            let name = p.file_name().unwrap().to_string_lossy().to_string();
            if name.ends_with(".toml") && !name.ends_with(".plan.toml") {
                files.push(p);
            }
        }
    }
    files.sort();
    files
}

/// Builds `path` and takes `STEPS` steps; the error, if any, as text.
fn start(path: &Path) -> Result<String, String> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let name = path
        .strip_prefix(&root)
        .unwrap_or(path)
        .display()
        .to_string();
    let text = std::fs::read_to_string(path).map_err(|e| format!("{name}: {e}"))?;
    let spec = parse_scene(&text, &name).map_err(|e| e.to_string())?;
    let mut b =
        build_scene(spec, &name, path.parent().unwrap(), Some(1)).map_err(|e| e.to_string())?;
    // A time average that starts at or after the end would leave the
    // run's averaged observables empty.
    if let Some(w) = b
        .derived
        .warnings
        .iter()
        .find(|w| w.contains("average_from"))
    {
        return Err(format!("{name}: {w}"));
    }
    let steps = STEPS.min(b.steps);
    b.sim
        .run_steps(steps)
        .map_err(|a| format!("{name}: anomaly in the first {steps} steps: {a:?}"))?;
    let p = &b.sim.world.particles;
    for i in 0..p.owned() {
        let (x, v) = (p.pos[i], p.vel[i]);
        if !(x.x.is_finite() && x.y.is_finite() && x.z.is_finite()) {
            return Err(format!("{name}: sphere {i} at {x:?}"));
        }
        if !(v.norm() < 100.0) {
            return Err(format!("{name}: sphere {i} moving at {v:?}"));
        }
    }
    Ok(format!("{name}: {} spheres, {steps} steps", p.owned()))
}

#[test]
fn every_shipped_scene_builds_and_starts() {
    let files = scene_files();
    assert!(files.len() >= 50, "{} scene files found", files.len());
    // Two workers, each taking every other file.
    let results: Vec<Result<String, String>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..2)
            .map(|w| {
                let files = &files;
                s.spawn(move || {
                    files
                        .iter()
                        .skip(w)
                        .step_by(2)
                        .map(|f| start(f))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect()
    });
    let failed: Vec<&String> = results.iter().filter_map(|r| r.as_ref().err()).collect();
    for r in results.iter().flatten() {
        eprintln!("{r}");
    }
    assert!(failed.is_empty(), "{failed:#?}");
}

/// A scene whose averaging starts after its end gets a warning naming the
/// field, its value and the end (the full-size lab cases had one: 10 s
/// against an end of 4-4.5 s, found by running them).
#[test]
fn an_average_starting_after_the_end_is_warned_about() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes/reduced/case-ia.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains("\naverage_from = 2\n"));
    let text = text.replace("\naverage_from = 2\n", "\naverage_from = 20\n");
    let spec = parse_scene(&text, "late.toml").unwrap();
    let b = build_scene(spec, "late.toml", path.parent().unwrap(), Some(1)).unwrap();
    let w: Vec<&String> = b
        .derived
        .warnings
        .iter()
        .filter(|w| w.contains("average_from"))
        .collect();
    assert_eq!(w.len(), 1, "{:?}", b.derived.warnings);
    assert!(
        w[0].contains("observe.average_from = 20 s") && w[0].contains("12"),
        "{}",
        w[0]
    );
}

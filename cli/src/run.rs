//! `hoogoven run`: run a scene to its end with a progress bar.

use hoogoven_fullsim::io::SceneInfo;
use hoogoven_fullsim::run::{Progress, RunOptions, run_scene};
use hoogoven_fullsim::scene::{build_scene, parse_scene, scene_hash};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};

/// The default scene, embedded so `hoogoven run` works without any file: the
/// reduced full-diameter slot of the reference study's geometry study (its
/// preferred furnace approximation), with raceways, charging and observables.
pub const DEFAULT_SCENE: &str = include_str!("../../scenes/reduced/geometry-c-full-slot.toml");
/// How `summary.json` names the embedded scene.
pub const DEFAULT_SCENE_FILE: &str = "(embedded reduced/geometry-c-full-slot.toml)";

pub fn run(
    scene: Option<&Path>,
    out: &Path,
    resume: bool,
    until: Option<f64>,
    threads: Option<usize>,
    quiet: bool,
) -> Result<(), String> {
    let (text, name, base) = match scene {
        Some(p) => (
            std::fs::read_to_string(p)
                .map_err(|e| format!("{}: cannot read the scene: {e}", p.display()))?,
            p.display().to_string(),
            p.parent().map(Path::to_path_buf).unwrap_or_default(),
        ),
        None => (
            DEFAULT_SCENE.to_string(),
            DEFAULT_SCENE_FILE.to_string(),
            PathBuf::from("."),
        ),
    };
    let mut spec = parse_scene(&text, &name).map_err(|e| e.to_string())?;
    if let Some(t) = until {
        if !(t.is_finite() && t > 0.0) {
            return Err(format!(
                "--until {t}: the end time must be a positive number of seconds"
            ));
        }
        // The scene hash stays that of the file, so a finished run's
        // checkpoint resumes and runs on to the new end.
        spec.run.end_time = Some(t);
        spec.run.steps = None;
    }
    let info = SceneInfo {
        name: spec.scene.name.clone(),
        file: name.clone(),
        hash: scene_hash(&text),
        seed: spec.scene.seed,
    };
    let built = build_scene(spec, &name, &base, threads).map_err(|e| e.to_string())?;
    for w in &built.derived.warnings {
        eprintln!("warning: {w}");
    }
    eprintln!(
        "{}: {} particles ({} spheres), dt {:.3e} s ({:.2} x Rayleigh), {} steps, effects: {}",
        info.name,
        built.derived.particles,
        built.derived.spheres,
        built.derived.dt,
        built.derived.dt_over_rayleigh,
        built.derived.steps,
        built.derived.effects.join(", ")
    );
    let bar = if quiet {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(built.steps)
    };
    bar.set_style(
        ProgressStyle::with_template(
            "{bar:40.cyan/blue} {percent:>3}% t = {msg} [{elapsed_precise} < {eta_precise}]",
        )
        .map_err(|e| e.to_string())?,
    );
    let opts = RunOptions {
        out: out.to_path_buf(),
        resume,
        also_accept: None,
    };
    let mut on_progress = |p: &Progress| {
        bar.set_position(p.step);
        bar.set_message(format!(
            "{:.4} / {:.4} s, {} particles",
            p.time, p.end_time, p.particles
        ));
    };
    let report = run_scene(built, &info, &opts, &mut on_progress).map_err(|e| e.to_string())?;
    bar.finish_and_clear();
    // Pictures: the sequence of frames coloured by layer tag, and the last
    // frame by residence time, compressive force and speed.
    let picture = |colour: &str, last: bool| crate::render::RenderArgs {
        out: out.to_path_buf(),
        colour_by: colour.into(),
        every: 1,
        last,
        width: 1200,
        plane: "xz".into(),
        slab: None,
        range: None,
        scene: scene.map(Path::to_path_buf),
        no_walls: false,
        field: None,
    };
    let mut drawn = Vec::new();
    for (colour, last) in [
        ("tag", false),
        ("residence_time", true),
        ("compressive_force", true),
        ("speed", true),
    ] {
        match crate::render::run(&picture(colour, last)) {
            Ok(()) => drawn.push(colour),
            // Residence time and force exist only with [observe].
            Err(e) if colour == "tag" || colour == "speed" => {
                eprintln!("warning: no {colour} picture drawn: {e}")
            }
            Err(_) => {}
        }
    }
    let field = |name: &str| crate::render::RenderArgs {
        field: Some(name.into()),
        ..picture("tag", true)
    };
    for name in ["descent", "age"] {
        if crate::render::run(&field(name)).is_ok() {
            drawn.push(name);
        }
    }
    if !drawn.is_empty() {
        eprintln!(
            "pictures ({}) in {}",
            drawn.join(", "),
            out.join("pictures").display()
        );
    }
    let s = &report.summary;
    eprintln!(
        "done: {} steps to t = {:.4} s in {:.1} s wall ({:.2} million particle-steps/s); wrote {}",
        s.steps,
        s.simulated_time,
        s.wall_time.total,
        s.throughput / 1e6,
        report.out.display()
    );
    Ok(())
}

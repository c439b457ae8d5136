//! `hoogoven run`: run a scene to its end with a progress bar, then draw its
//! pictures.
//!
//! Owns: the run-folder rule (a folder holding files is refused unless
//! `--resume` or `--overwrite`; an overwrite replaces the previous run as a
//! whole, see `run_folder.rs`), the progress display and the pictures of a
//! finished run. Must not: step or write run files itself (the fullsim
//! driver does).

use crate::run_folder::RunFolder;
use hoogoven_fullsim::io::{SceneInfo, append_summary_warnings};
use hoogoven_fullsim::run::{Progress, RunOptions, run_scene};
use hoogoven_fullsim::scene::{
    SceneError, build_scene_within, parse_scene, scene_hash, threads_refusal,
};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

/// The default scene, embedded so `hoogoven run` works without any file: the
/// reduced full-diameter slot of the reference study's geometry study (its
/// preferred furnace approximation), with raceways, charging and observables.
pub const DEFAULT_SCENE: &str = include_str!("../../scenes/reduced/geometry-c-full-slot.toml");
/// How `summary.json` names the embedded scene.
pub const DEFAULT_SCENE_FILE: &str = "(embedded reduced/geometry-c-full-slot.toml)";

/// The switches of `hoogoven run` besides the scene and the folder.
pub struct RunFlags {
    pub resume: bool,
    pub overwrite: bool,
    pub no_pictures: bool,
    pub until: Option<f64>,
    pub threads: Option<usize>,
    pub quiet: bool,
    /// `--max-memory` [bytes].
    pub max_memory: Option<u64>,
}

pub fn run(scene: Option<&Path>, out: &Path, flags: &RunFlags) -> Result<(), String> {
    let &RunFlags {
        resume,
        overwrite,
        no_pictures,
        until,
        threads,
        quiet,
        max_memory,
    } = flags;
    if let Some(n) = threads
        && let Some(expected) = threads_refusal(n)
    {
        return Err(format!("--threads {n}: {expected}"));
    }
    if let Some(t) = until
        && !(t.is_finite() && t > 0.0)
    {
        return Err(format!(
            "--until {t}: the end time must be a positive number of seconds"
        ));
    }
    let folder = RunFolder::choose(out, resume, overwrite)?;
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
        // The scene hash stays that of the file, so a finished run's
        // checkpoint resumes and runs on to the new end.
        spec.run.end_time = Some(t);
        spec.run.steps = None;
    }
    if no_pictures {
        spec.output.pictures = false;
    }
    let info = SceneInfo {
        name: spec.scene.name.clone(),
        file: name.clone(),
        hash: scene_hash(&text),
        seed: spec.scene.seed,
    };
    let built = build_scene_within(spec, &name, &base, threads, max_memory).map_err(|e| {
        match (e, until) {
            // The end time came from the command line, not from the file.
            (
                SceneError::Invalid {
                    field, expected, ..
                },
                Some(t),
            ) if field == "run.end_time" => format!("--until {t:e}: {expected}"),
            (e, _) => e.to_string(),
        }
    })?;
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
    let pictures = built.spec.output.pictures;
    let observed = built.spec.observe.is_some();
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
    let dir = folder.prepare()?.to_path_buf();
    let opts = RunOptions {
        out: dir.clone(),
        resume,
        also_accept: None,
    };
    // Without a terminal (a batch job, `nohup`, a log file) the bar is not
    // drawn; a plain line every minute says where the run is instead.
    let log_lines = !quiet && !std::io::stderr().is_terminal();
    let started = std::time::Instant::now();
    let mut last_line = started;
    let mut first_step: Option<u64> = None;
    let mut on_progress = |p: &Progress| {
        bar.set_position(p.step);
        bar.set_message(format!(
            "{:.4} / {:.4} s, {} particles",
            p.time, p.end_time, p.particles
        ));
        if log_lines {
            let first = *first_step.get_or_insert(p.step);
            let now = std::time::Instant::now();
            if now.duration_since(last_line).as_secs() >= 60 || p.step == p.steps {
                last_line = now;
                eprintln!(
                    "{}",
                    progress_line(p, first, now.duration_since(started).as_secs_f64())
                );
            }
        }
    };
    let report = run_scene(built, &info, &opts, &mut on_progress)
        .map_err(|e| folder.failed(e.to_string()))?;
    bar.finish_and_clear();
    let mut failed = Vec::new();
    if pictures {
        failed = draw_pictures(&dir, out, scene, observed);
        if !failed.is_empty() {
            let path = dir.join("summary.json");
            if let Err(e) = append_summary_warnings(&path, &failed) {
                eprintln!("warning: {e}");
            }
        }
    }
    folder.commit()?;
    let s = &report.summary;
    if report.already_finished {
        eprintln!(
            "the run had already ended at step {} (t = {:.4} s); its summary.json is kept as written",
            s.steps, s.simulated_time
        );
    } else {
        eprintln!(
            "done: {} steps to t = {:.4} s in {:.1} s wall ({:.2} million particle-steps/s); wrote {}",
            s.steps,
            s.simulated_time,
            s.wall_time.total,
            s.throughput / 1e6,
            out.display()
        );
    }
    for w in s.warnings.iter().chain(&failed) {
        eprintln!("warning: {w}");
    }
    Ok(())
}

/// Draws a run's pictures into `dir/pictures`: the sequence of frames
/// coloured by layer tag, the last frame by speed and, with `[observe]`
/// (`observed`), by residence time and compressive force, and the descent
/// and age fields. Returns a warning per picture that could not be drawn:
/// pictures are optional output and never fail a run. `out` is where the
/// run folder ends up (`dir` until an overwrite is swapped in).
fn draw_pictures(dir: &Path, out: &Path, scene: Option<&Path>, observed: bool) -> Vec<String> {
    let picture = |colour: &str, last: bool| crate::render::RenderArgs {
        out: dir.to_path_buf(),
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
    let field = |name: &str| crate::render::RenderArgs {
        field: Some(name.into()),
        ..picture("tag", true)
    };
    let mut jobs = vec![
        ("tag", picture("tag", false)),
        ("speed", picture("speed", true)),
    ];
    if observed {
        jobs.push(("residence_time", picture("residence_time", true)));
        jobs.push(("compressive_force", picture("compressive_force", true)));
        jobs.push(("descent", field("descent")));
        jobs.push(("age", field("age")));
    }
    let mut drawn = Vec::new();
    let mut failed = Vec::new();
    for (what, args) in &jobs {
        match crate::render::run(args) {
            Ok(()) => drawn.push(*what),
            Err(e) => failed.push(format!(
                "no {what} picture drawn: {e} (the run is complete; --no-pictures skips the pictures)"
            )),
        }
    }
    if !drawn.is_empty() {
        eprintln!(
            "pictures ({}) in {}",
            drawn.join(", "),
            out.join("pictures").display()
        );
    }
    failed
}

/// One line of progress for logs: simulated time, share done, particles,
/// wall time so far and the estimate of what is left (from the pace since
/// this process started at step `first`, so a resumed run is not credited
/// with the steps it loaded).
fn progress_line(p: &Progress, first: u64, elapsed_s: f64) -> String {
    let done = p.step.saturating_sub(first);
    let left = p.steps.saturating_sub(p.step);
    let eta = if left == 0 {
        "done".to_string()
    } else if done > 0 {
        format!(
            "about {} left",
            minutes(elapsed_s * left as f64 / done as f64)
        )
    } else {
        "time left not known yet".to_string()
    };
    format!(
        "t = {:.4} / {:.4} s ({:.0} %), {} particles, {} elapsed, {eta}",
        p.time,
        p.end_time,
        100.0 * p.step as f64 / p.steps.max(1) as f64,
        p.particles,
        minutes(elapsed_s)
    )
}

/// A duration as "42 s", "12 min" or "3.4 h".
fn minutes(s: f64) -> String {
    if s < 90.0 {
        format!("{s:.0} s")
    } else if s < 5400.0 {
        format!("{:.0} min", s / 60.0)
    } else {
        format!("{:.1} h", s / 3600.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_progress_line_estimates_from_this_process_pace() {
        let p = Progress {
            step: 600,
            steps: 1000,
            time: 0.6,
            end_time: 1.0,
            particles: 42,
        };
        // Resumed at step 400: 200 steps in 80 s, 400 to go (160 s).
        let line = progress_line(&p, 400, 80.0);
        assert_eq!(
            line,
            "t = 0.6000 / 1.0000 s (60 %), 42 particles, 80 s elapsed, about 3 min left"
        );
        assert!(progress_line(&p, 600, 5.0).contains("not known yet"));
        let end = Progress { step: 1000, ..p };
        assert!(progress_line(&end, 0, 50.0).ends_with("50 s elapsed, done"));
        assert_eq!(minutes(7200.0), "2.0 h");
    }
}

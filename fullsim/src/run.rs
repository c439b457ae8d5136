//! The run driver: steps a built scene to its end and writes what a run
//! leaves on disk, at the intervals the scene asks for.
//!
//! Owns: output scheduling (time-series rows, particle frames, checkpoints,
//! the summary), resuming from the last checkpoint, and progress reports to
//! the caller. Must not: draw progress (the CLI does) or hold physics.

use crate::io::{
    CsvSeries, ExtraColumns, PvdSeries, SceneInfo, Summary, load_checkpoint, save_checkpoint,
    summary_of_run, write_spheres_vtp, write_summary,
};
use crate::render::{MAX_HEIGHT, RenderError};
use crate::scene::BuiltScene;
use crate::sim::Simulation;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Where and how to run.
#[derive(Clone, Debug)]
pub struct RunOptions {
    pub out: PathBuf,
    /// Continue from `out/checkpoint.bin` instead of starting over.
    pub resume: bool,
    /// With `resume`: the scene hash the checkpoint may also carry, when it
    /// was written by another scene whose run up to the checkpoint is this
    /// one's (a sweep's shared prelude, see `hoogoven sweep`'s `warm_start`).
    /// `None`: only a checkpoint of this scene is accepted.
    pub also_accept: Option<String>,
}

/// What a progress callback is told.
#[derive(Clone, Copy, Debug)]
pub struct Progress {
    pub step: u64,
    pub steps: u64,
    /// Simulated time [s].
    pub time: f64,
    pub end_time: f64,
    pub particles: usize,
}

/// Why a run stopped early.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error("{path}: {message}")]
    Output { path: PathBuf, message: String },
    #[error("anomaly at step {step} (t = {time:.6} s): {kind}: {detail} (summary.json records it)")]
    Anomaly {
        step: u64,
        time: f64,
        kind: String,
        detail: String,
    },
    #[error("{0}")]
    Resume(String),
}

fn out_err(path: &Path, e: impl std::fmt::Display) -> RunError {
    RunError::Output {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// Columns of `series.csv`.
pub const SERIES_COLUMNS: [&str; 13] = [
    "time",
    "step",
    "particles",
    "spheres",
    "kinetic_energy",
    "potential_energy",
    "elastic_energy",
    "max_overlap_ratio",
    "pair_contacts",
    "wall_contacts",
    "sliding_contacts",
    "mass_in_bed",
    "mass_removed",
];

fn series_row(sim: &Simulation) -> [f64; 13] {
    let w = &sim.world;
    let mb = &w.mass_balance;
    let removed =
        mb.removed_outlet + mb.removed_raceway + mb.removed_cohesive + mb.removed_out_of_domain;
    let st = sim.stats();
    [
        sim.clock.time,
        sim.clock.step as f64,
        w.particle_count() as f64,
        w.particles.owned() as f64,
        w.kinetic_energy(),
        w.potential_energy(),
        st.elastic_energy,
        st.max_overlap_ratio,
        st.pair_contacts as f64,
        st.wall_contacts as f64,
        st.sliding as f64,
        w.total_mass(),
        removed,
    ]
}

/// Result of a completed run.
#[derive(Debug)]
pub struct RunReport {
    pub summary: Summary,
    pub out: PathBuf,
    /// The run had already ended when it was resumed: nothing was stepped,
    /// and `summary.json` was left as the process that ended it wrote it
    /// (`summary` holds its figures).
    pub already_finished: bool,
}

/// Pictures an effect could not draw beside its frames (warnings, not
/// errors: pictures are optional output).
#[derive(Default)]
struct PictureFailures {
    /// Per effect: the first failure and how many frames failed after it.
    first: Vec<(&'static str, String, u64)>,
}

impl PictureFailures {
    fn add(&mut self, effect: &'static str, step: u64, e: &RenderError) {
        if let Some(f) = self.first.iter_mut().find(|f| f.0 == effect) {
            f.2 += 1;
            return;
        }
        // NOTE: the renderer's advice speaks to whoever chose the picture's
        // width and bounds; an effect's pictures have neither in the scene,
        // so the warning says what the scene can do instead.
        let why = match e {
            RenderError::BadView {
                field: "bounds",
                value,
                ..
            } => format!(
                "the section it shows, {value}, is taller than a picture may be ({MAX_HEIGHT} px) \
                 at the picture's width"
            ),
            other => other.to_string(),
        };
        self.first.push((
            effect,
            format!(
                "{effect}: its pictures were not drawn at step {step}: {why}; the run went on \
                 and its data files are complete ([output] pictures = false or --no-pictures \
                 skips these pictures)"
            ),
            0,
        ));
    }

    fn warnings(&self) -> Vec<String> {
        self.first
            .iter()
            .map(|(_, w, later)| match later {
                0 => w.clone(),
                n => format!("{w} (and at {n} later frames)"),
            })
            .collect()
    }
}

/// The rendering failure behind an effect's frame error, if it is one.
fn picture_error(e: &std::io::Error) -> Option<&RenderError> {
    e.get_ref()?.downcast_ref::<RenderError>()
}

/// With pictures off, removes the pictures an effect drew beside its frame
/// (`written`, relative to `out`).
// NOTE: `Effect::write_frame` has no switch for its pictures (the gas draws
// two with every frame), so they are drawn and removed here; a switch in the
// trait would also save the drawing.
fn remove_pictures(out: &Path, written: &[PathBuf]) {
    for p in written.iter().filter(|p| p.starts_with("pictures")) {
        let _ = std::fs::remove_file(out.join(p));
    }
    // Only an empty folder is removed.
    let _ = std::fs::remove_dir(out.join("pictures"));
}

/// Runs `built` to its end, writing into `opts.out`:
/// `series.csv`, `particles/NNNNNNNN.vtp` (step number) with `particles.pvd`,
/// `checkpoint.bin` and `summary.json`.
///
/// A picture an effect cannot draw beside its frame is a warning in the
/// summary, never the end of the run. `summary.json` is written before the
/// final checkpoint, so a checkpoint at the run's end means the summary of
/// the process that ended the run is on disk: resuming such a run steps
/// nothing and leaves that summary as it is.
pub fn run_scene(
    built: BuiltScene,
    info: &SceneInfo,
    opts: &RunOptions,
    progress: &mut dyn FnMut(&Progress),
) -> Result<RunReport, RunError> {
    let BuiltScene {
        mut sim,
        steps,
        spec,
        ..
    } = built;
    let out = &opts.out;
    let frames_dir = out.join("particles");
    let ckpt_path = out.join("checkpoint.bin");
    if opts.resume && !ckpt_path.exists() {
        return Err(RunError::Resume(format!(
            "{}: no checkpoint to resume from",
            ckpt_path.display()
        )));
    }
    std::fs::create_dir_all(&frames_dir).map_err(|e| out_err(&frames_dir, e))?;
    let dt = sim.settings.dt;
    let every = |s: f64| {
        if s > 0.0 {
            ((s / dt).round() as u64).max(1)
        } else {
            0
        }
    };
    let series_every = every(spec.output.series_every);
    let frame_every = every(spec.output.particles_every);
    let ckpt_every = spec.output.checkpoint_every;
    let pictures = spec.output.pictures;
    let series_path = out.join("series.csv");
    let pvd_path = out.join("particles.pvd");

    let (mut series, mut pvd) = if opts.resume {
        let loaded = match (
            load_checkpoint(&ckpt_path, &mut sim, &info.hash),
            &opts.also_accept,
        ) {
            (Err(crate::io::CheckpointError::SceneMismatch { .. }), Some(other)) => {
                load_checkpoint(&ckpt_path, &mut sim, other)
            }
            (r, _) => r,
        };
        loaded.map_err(|e| RunError::Resume(e.to_string()))?;
        let t = sim.clock.time;
        if sim.clock.step > steps {
            return Err(RunError::Resume(format!(
                "{}: the checkpoint is at t = {t} s (step {}), past this run's end at step {steps}; resume to a later end",
                ckpt_path.display(),
                sim.clock.step
            )));
        }
        (
            CsvSeries::open_resume(&series_path, &SERIES_COLUMNS, t)
                .map_err(|e| out_err(&series_path, e))?,
            PvdSeries::open_resume(&pvd_path, t).map_err(|e| out_err(&pvd_path, e))?,
        )
    } else {
        let mut s = CsvSeries::create(&series_path, &SERIES_COLUMNS)
            .map_err(|e| out_err(&series_path, e))?;
        s.row(&series_row(&sim))
            .map_err(|e| out_err(&series_path, e))?;
        (s, PvdSeries::new(&pvd_path))
    };

    let start_step = sim.clock.step;
    let end_time = steps as f64 * dt;
    let t0 = Instant::now();
    let mut failed_pictures = PictureFailures::default();
    let mut write_frame = |sim: &Simulation, pvd: &mut PvdSeries| -> Result<(), RunError> {
        let name = format!("{:08}.vtp", sim.clock.step);
        let path = frames_dir.join(&name);
        let columns: Vec<(&'static str, Vec<f64>)> = sim
            .effects()
            .iter()
            .flat_map(|e| e.particle_columns(&sim.world, &sim.contacts, sim.clock))
            .collect();
        let scalars: Vec<(&str, &[f64])> =
            columns.iter().map(|(n, v)| (*n, v.as_slice())).collect();
        let extra = ExtraColumns {
            scalars: &scalars,
            vectors: &[],
        };
        write_spheres_vtp(&path, &sim.world.particles, extra).map_err(|e| out_err(&path, e))?;
        for e in sim.effects() {
            match e.write_frame(out, sim.clock) {
                Ok(written) if !pictures => remove_pictures(out, &written),
                Ok(_) => {}
                Err(err) => match picture_error(&err) {
                    Some(_) if !pictures => {}
                    Some(r) => failed_pictures.add(e.name(), sim.clock.step, r),
                    None => return Err(out_err(out, err)),
                },
            }
        }
        pvd.add(sim.clock.time, &format!("particles/{name}"))
            .map_err(|e| out_err(&pvd_path, e))
    };
    if !opts.resume && frame_every > 0 {
        write_frame(&sim, &mut pvd)?;
    }
    let report_every = (steps / 200).max(1);
    while sim.clock.step < steps {
        let s = sim.clock.step;
        let next = |k: u64| if k > 0 { (s / k + 1) * k } else { u64::MAX };
        let stop = steps
            .min(next(series_every))
            .min(next(frame_every))
            .min(next(ckpt_every))
            .min(next(report_every));
        if let Err(a) = sim.run_steps(stop - s) {
            let mut summary = Summary::from_simulation(
                &sim,
                info,
                t0.elapsed().as_secs_f64(),
                sim.clock.step - start_step,
            );
            summary.effects = effect_names(&sim);
            drop(write_frame);
            summary.warnings.extend(failed_pictures.warnings());
            let _ = write_summary(&out.join("summary.json"), &summary);
            return Err(RunError::Anomaly {
                step: a.step,
                time: a.time,
                kind: a.kind,
                detail: a.detail,
            });
        }
        let s = sim.clock.step;
        if series_every > 0 && s % series_every == 0 {
            series
                .row(&series_row(&sim))
                .map_err(|e| out_err(&series_path, e))?;
        }
        if frame_every > 0 && s % frame_every == 0 {
            write_frame(&sim, &mut pvd)?;
        }
        if ckpt_every > 0 && s % ckpt_every == 0 && s < steps {
            save_checkpoint(&ckpt_path, &sim, &info.hash).map_err(|e| out_err(&ckpt_path, e))?;
        }
        progress(&Progress {
            step: s,
            steps,
            time: sim.clock.time,
            end_time,
            particles: sim.world.particle_count(),
        });
    }
    // NOTE: a run resumed from its final checkpoint already wrote its last
    // frame and row before that checkpoint; writing them again would repeat
    // the row (with no force pass behind it: zero contacts).
    let finished_before = sim.clock.step == start_step && opts.resume;
    if !finished_before && (frame_every == 0 || sim.clock.step % frame_every != 0) {
        write_frame(&sim, &mut pvd)?;
    }
    if !finished_before && (series_every == 0 || sim.clock.step % series_every != 0) {
        series
            .row(&series_row(&sim))
            .map_err(|e| out_err(&series_path, e))?;
    }
    drop(write_frame);
    let mut summary = Summary::from_simulation(
        &sim,
        info,
        t0.elapsed().as_secs_f64(),
        sim.clock.step - start_step,
    );
    summary.effects = effect_names(&sim);
    let summary_path = out.join("summary.json");
    if finished_before {
        // Nothing was stepped: no force pass, no timings. The summary of the
        // process that ended the run holds them.
        let mut hashes = vec![info.hash.as_str()];
        hashes.extend(opts.also_accept.as_deref());
        match summary_of_run(&summary_path, &hashes, sim.clock.step) {
            Some(kept) => {
                summary.keep_stepping_figures(&kept);
                return Ok(RunReport {
                    summary,
                    out: out.clone(),
                    already_finished: true,
                });
            }
            None => summary.forget_stepping_figures(),
        }
    }
    summary.warnings.extend(failed_pictures.warnings());
    // NOTE: the summary goes first: a final checkpoint on disk then implies
    // this summary is too (see the doc comment).
    write_summary(&summary_path, &summary).map_err(|e| out_err(&summary_path, e))?;
    if !finished_before {
        save_checkpoint(&ckpt_path, &sim, &info.hash).map_err(|e| out_err(&ckpt_path, e))?;
    }
    Ok(RunReport {
        summary,
        out: out.clone(),
        already_finished: finished_before,
    })
}

/// Effects on, with the contact model first.
fn effect_names(sim: &Simulation) -> Vec<String> {
    let rolling = match sim.settings.rolling {
        crate::force::RollingModel::None => "contact: hertz_mindlin".to_string(),
        crate::force::RollingModel::ConstantTorque => {
            "contact: hertz_mindlin + rolling constant_torque".to_string()
        }
        crate::force::RollingModel::Epsd { .. } => {
            "contact: hertz_mindlin + rolling epsd".to_string()
        }
    };
    let mut v = vec![rolling];
    v.extend(sim.effect_names().iter().map(|s| s.to_string()));
    v
}

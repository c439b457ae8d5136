//! The run driver: steps a built scene to its end and writes what a run
//! leaves on disk, at the intervals the scene asks for.
//!
//! Owns: output scheduling (time-series rows, particle frames, checkpoints,
//! the summary), resuming from the last checkpoint, and progress reports to
//! the caller. Must not: draw progress (the CLI does) or hold physics.

use crate::io::{
    CsvSeries, ExtraColumns, PvdSeries, SceneInfo, Summary, load_checkpoint, save_checkpoint,
    write_spheres_vtp, write_summary,
};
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
}

/// Runs `built` to its end, writing into `opts.out`:
/// `series.csv`, `particles/NNNNNNNN.vtp` (step number) with `particles.pvd`,
/// `checkpoint.bin` and `summary.json`.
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
    let ckpt_path = out.join("checkpoint.bin");
    let series_path = out.join("series.csv");
    let pvd_path = out.join("particles.pvd");

    let (mut series, mut pvd) = if opts.resume {
        if !ckpt_path.exists() {
            return Err(RunError::Resume(format!(
                "{}: no checkpoint to resume from",
                ckpt_path.display()
            )));
        }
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
    let write_frame = |sim: &Simulation, pvd: &mut PvdSeries| -> Result<(), RunError> {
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
            e.write_frame(out, sim.clock)
                .map_err(|err| out_err(out, err))?;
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
    save_checkpoint(&ckpt_path, &sim, &info.hash).map_err(|e| out_err(&ckpt_path, e))?;
    let mut summary = Summary::from_simulation(
        &sim,
        info,
        t0.elapsed().as_secs_f64(),
        sim.clock.step - start_step,
    );
    summary.effects = effect_names(&sim);
    let summary_path = out.join("summary.json");
    write_summary(&summary_path, &summary).map_err(|e| out_err(&summary_path, e))?;
    Ok(RunReport {
        summary,
        out: out.clone(),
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

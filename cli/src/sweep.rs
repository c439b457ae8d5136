//! `hoogoven sweep`: run a sweep plan (`hoogoven sweep PLAN --out DIR`),
//! write a Slurm job-array script for it (`--slurm FILE`), and gather the
//! finished runs into a dataset (`hoogoven sweep collect DIR --out FILE`).
//!
//! Owns: the arguments and the progress lines on stderr. Must not: sample,
//! run or collect itself (the engine in `sweep/engine.rs` does, so the
//! accuracy test drives the same code) or hold physics.

mod engine;

use engine::{Event, Plan, Shard};
use std::path::PathBuf;
use std::sync::Mutex;
use std::time::Instant;

/// Arguments of `hoogoven sweep`.
#[derive(clap::Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SweepArgs {
    #[command(subcommand)]
    pub command: Option<SweepCommand>,
    /// Sweep plan (TOML; see docs/sweeps.md and scenes/sweeps/).
    #[arg(required = true)]
    pub plan: Option<PathBuf>,
    /// Sweep folder: runs go to OUT/runs/run-NNNN (created; an existing
    /// sweep of the same plan is continued).
    #[arg(long, required = true)]
    pub out: Option<PathBuf>,
    /// Runs in parallel (each single-threaded).
    #[arg(long, default_value_t = 1)]
    pub jobs: usize,
    /// Take only every n-th run, starting at run i (0 <= i < n): `--shard i/n`.
    #[arg(long)]
    pub shard: Option<String>,
    /// Write a Slurm job-array script to FILE (one shard per array task)
    /// instead of running.
    #[arg(long)]
    pub slurm: Option<PathBuf>,
    /// Array tasks of the Slurm script (default: one per run, at most 1000).
    #[arg(long)]
    pub slurm_tasks: Option<usize>,
    /// Refuse a scene of the sweep whose particles would need more memory
    /// than this, per run (e.g. 512MiB, 64GiB; default: the machine's
    /// physical memory, else 16GiB).
    #[arg(long, value_name = "SIZE", value_parser = crate::parse_memory_size)]
    pub max_memory: Option<u64>,
}

#[derive(clap::Subcommand)]
pub enum SweepCommand {
    /// Gather the finished runs of a sweep folder into a dataset
    /// (`hoogoven-dataset/1` JSON) for `hoogoven fit`.
    Collect {
        /// Sweep folder (holds sweep.json).
        dir: PathBuf,
        /// Dataset file to write.
        #[arg(long)]
        out: PathBuf,
        /// Leave out the [scatter] runs (e.g. for a plan with
        /// `warm_start`, whose samples share one packing and whose scatter
        /// runs are other packings).
        #[arg(long)]
        samples_only: bool,
    },
}

pub fn run(args: &SweepArgs) -> Result<(), String> {
    if let Some(SweepCommand::Collect {
        dir,
        out,
        samples_only,
    }) = &args.command
    {
        let (dataset, warnings) = engine::collect(dir, *samples_only)?;
        for w in &warnings {
            eprintln!("warning: {w}");
        }
        let n = dataset["runs"].as_array().map_or(0, |a| a.len());
        if n == 0 {
            return Err(format!("{}: no finished runs to collect", dir.display()));
        }
        engine::write_dataset(out, &dataset)?;
        eprintln!("collected {n} runs into {}", out.display());
        return Ok(());
    }
    let (Some(plan_path), Some(out)) = (&args.plan, &args.out) else {
        return Err(
            "hoogoven sweep PLAN --out DIR (or hoogoven sweep collect DIR --out FILE)".into(),
        );
    };
    let plan = Plan::load_within(plan_path, args.max_memory)?;
    let runs = plan.runs()?;
    if let Some(script) = &args.slurm {
        let tasks = args.slurm_tasks.unwrap_or(runs.len().min(1000));
        if tasks == 0 {
            return Err("--slurm-tasks 0: at least one task".into());
        }
        // Slurm writes the tasks' logs into OUT: it must exist at submission.
        std::fs::create_dir_all(out)
            .map_err(|e| format!("{}: cannot create the sweep folder: {e}", out.display()))?;
        let text = engine::slurm_script(
            plan_path,
            out,
            &plan.spec.sweep.name,
            tasks,
            args.max_memory,
        );
        hoogoven_fullsim::io::write_atomic(script, text.as_bytes()).map_err(|e| e.to_string())?;
        eprintln!(
            "wrote {} ({tasks} array tasks for {} runs); submit with: sbatch {}",
            script.display(),
            runs.len(),
            script.display()
        );
        return Ok(());
    }
    let shard = match &args.shard {
        Some(s) => Shard::parse(s)?,
        None => Shard::ALL,
    };
    if args.jobs == 0 {
        return Err("--jobs 0: at least one job".into());
    }
    let t0 = Instant::now();
    let walls = Mutex::new(Vec::<f64>::new());
    let todo = Mutex::new(0usize);
    let events = |e: Event| match e {
        Event::Start {
            total,
            in_shard,
            done,
        } => {
            *todo.lock().unwrap() = in_shard - done;
            eprintln!(
                "sweep {}: {total} runs ({in_shard} in shard {}/{}), {done} already done, \
                 {} to run with {} job(s)",
                plan.spec.sweep.name,
                shard.index,
                shard.count,
                in_shard - done,
                args.jobs
            );
        }
        Event::Started { id, resume } => {
            eprintln!(
                "  {id}: {}",
                if resume {
                    "resuming from its checkpoint"
                } else {
                    "started"
                }
            );
        }
        Event::Finished {
            id,
            wall_s,
            finished,
            pending,
        } => {
            let mut w = walls.lock().unwrap();
            w.push(wall_s);
            let elapsed = t0.elapsed().as_secs_f64();
            let left = pending - finished;
            let eta = elapsed / finished as f64 * left as f64;
            eprintln!(
                "  {id}: done in {wall_s:.1} s [{finished}/{pending}, {:.0} s elapsed, ~{eta:.0} s left]",
                elapsed
            );
        }
        Event::Failed { id, error } => eprintln!("  {id}: FAILED: {error}"),
        Event::Prelude { seed, wall_s, ran } => {
            if ran {
                eprintln!(
                    "  prelude of seed {seed} (shared up to sweep.warm_start): done in {wall_s:.1} s"
                );
            } else {
                eprintln!("  prelude of seed {seed}: kept from before");
            }
        }
    };
    let report = engine::execute(&plan, out, args.jobs, shard, &events)?;
    let w = walls.into_inner().unwrap();
    let mean = if w.is_empty() {
        0.0
    } else {
        w.iter().sum::<f64>() / w.len() as f64
    };
    eprintln!(
        "sweep done: {} run, {} skipped (finished before), {} failed, {:.1} s wall (mean {:.1} s per run); \
         collect with: hoogoven sweep collect {} --out DATASET.json",
        report.ran.len(),
        report.skipped,
        report.failed.len(),
        report.wall_s,
        mean,
        out.display()
    );
    let _ = todo;
    if report.failed.is_empty() {
        Ok(())
    } else {
        Err(format!(
            "{} run(s) failed (rerun the sweep to retry them): {}",
            report.failed.len(),
            report
                .failed
                .iter()
                .map(|(id, e)| format!("{id}: {e}"))
                .collect::<Vec<_>>()
                .join("; ")
        ))
    }
}

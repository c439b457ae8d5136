//! `hoogoven`: the command line of the blast-furnace simulator.
//!
//! Owns: argument parsing, progress display, reading scene files and
//! choosing output folders. Must not: contain physics; everything it runs
//! lives in `hoogoven-fullsim` (and later `hoogoven-rom`).

mod bench;
mod check;
mod fit;
mod query;
mod render;
mod run;
mod run_folder;
mod serve;
mod study;
mod sweep;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "hoogoven",
    version,
    about = "DEM simulation of the blast-furnace burden",
    long_about = "hoogoven simulates the burden of an ironmaking blast furnace with the discrete element \
method: coke and pellet particles (spheres and rigid clumps) with Hertz-Mindlin contact and rolling \
friction, in slots, pie slices or full furnaces.\n\n\
Start with `hoogoven check SCENE.toml` to validate a scene and see its step, particle count and memory; \
then `hoogoven run SCENE.toml --out DIR`. Scenes of the reference study are in scenes/; every field is \
documented in docs/scene-reference.md."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene to its end, writing series.csv, particles/*.vtp (+ .pvd
    /// for ParaView), checkpoint.bin and summary.json into --out. Without a
    /// scene, runs the embedded reduced furnace scene (full-diameter slot with
    /// raceways, charging and observables) and draws its pictures.
    Run {
        /// Scene file (TOML); omit for the embedded reduced furnace scene.
        scene: Option<PathBuf>,
        /// Output folder: created if missing; a folder holding files is
        /// refused unless --resume or --overwrite.
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Continue from OUT/checkpoint.bin (same bits as an uninterrupted run).
        #[arg(long, conflicts_with = "overwrite")]
        resume: bool,
        /// Replace the run in OUT as a whole: the new run is written beside
        /// it and takes its place only once it has finished (the previous
        /// run stays untouched if this one fails or is interrupted).
        #[arg(long)]
        overwrite: bool,
        /// Draw no pictures (as `[output] pictures = false` in the scene).
        #[arg(long)]
        no_pictures: bool,
        /// Run to this simulated time [s] instead of the scene's run.end_time
        /// or run.steps. With --resume it extends a finished run: the
        /// checkpoint must still belong to the same scene file.
        #[arg(long, value_name = "SECONDS")]
        until: Option<f64>,
        /// Worker threads (default: the scene's run.threads; 0 = all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
        /// Refuse the scene when its particles would need more memory than
        /// this (e.g. 512MiB, 64GiB; default: the machine's physical memory,
        /// else 16GiB).
        #[arg(long, value_name = "SIZE", value_parser = parse_memory_size)]
        max_memory: Option<u64>,
    },
    /// Validate a scene and print its derived figures (Rayleigh time, step,
    /// steps per impact, particles, memory, effects).
    Check {
        /// Scene file (TOML).
        scene: PathBuf,
        /// Print the figures as JSON.
        #[arg(long)]
        json: bool,
        /// Refuse the scene when its particles would need more memory than
        /// this (e.g. 512MiB, 64GiB; default: the machine's physical memory,
        /// else 16GiB).
        #[arg(long, value_name = "SIZE", value_parser = parse_memory_size)]
        max_memory: Option<u64>,
    },
    /// Draw PNG pictures of a run's saved frames (slices coloured by layer
    /// tag, material, speed, velocity or any column) into OUT/pictures.
    Render(render::RenderArgs),
    /// Measure throughput (particle-steps per second) on the 25 344-sphere
    /// bed of the LAMMPS/LIGGGHTS comparison (scenes/bench/bed-hm.toml).
    Bench {
        /// Scene to measure (default: the benchmark bed).
        scene: Option<PathBuf>,
        /// Worker threads; a list (`--threads 1,2`) runs the benchmark once
        /// per count and prints the speed-up of each over the first, per
        /// phase and stage.
        #[arg(long, value_delimiter = ',', default_values_t = [1usize])]
        threads: Vec<usize>,
        /// Steps of the fall, settle and dense phases (the dense phase is the one compared).
        #[arg(long, num_args = 3, value_names = ["FALL", "SETTLE", "DENSE"], default_values_t = [10000u64, 15000, 5000])]
        phases: Vec<u64>,
        /// Start from this bench checkpoint (written by --save) instead of
        /// the scene's initial state: e.g. `--phases 0 0 5000` on a
        /// settled bed.
        #[arg(long, value_name = "FILE")]
        from: Option<PathBuf>,
        /// Write a bench checkpoint of the final state to FILE.
        #[arg(long, value_name = "FILE")]
        save: Option<PathBuf>,
    },
    /// Run a sweep of a base scene over parameter ranges (surrogate training data).
    Sweep(sweep::SweepArgs),
    /// Fit a surrogate model to a sweep's dataset.
    Fit(fit::FitArgs),
    /// Ask a surrogate model for its outputs at given parameters (JSON out).
    Query(query::QueryArgs),
    /// Serve a surrogate model as JSON over HTTP (loopback by default).
    Serve(serve::ServeArgs),
    /// Studies: what accuracy costs in time.
    Study(study::StudyArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let r = match cli.command {
        Command::Run {
            scene,
            out,
            resume,
            overwrite,
            no_pictures,
            until,
            threads,
            quiet,
            max_memory,
        } => run::run(
            scene.as_deref(),
            &out,
            &run::RunFlags {
                resume,
                overwrite,
                no_pictures,
                until,
                threads,
                quiet,
                max_memory,
            },
        ),
        Command::Check {
            scene,
            json,
            max_memory,
        } => check::run(&scene, json, max_memory),
        Command::Render(args) => render::run(&args),
        Command::Bench {
            scene,
            threads,
            phases,
            from,
            save,
        } => bench::run(
            scene.as_deref(),
            &threads,
            &phases,
            from.as_deref(),
            save.as_deref(),
        ),
        Command::Sweep(a) => sweep::run(&a),
        Command::Fit(a) => fit::run(&a),
        Command::Query(a) => query::run(&a),
        Command::Serve(a) => serve::run(&a),
        Command::Study(a) => study::run(&a),
    };
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Parses `--max-memory`: a size with a binary (KiB, MiB, GiB, TiB) or
/// decimal (kB, MB, GB, TB) unit, or bare bytes; K, M, G, T are binary.
pub fn parse_memory_size(s: &str) -> Result<u64, String> {
    let t = s.trim();
    let split = t
        .find(|c: char| !(c.is_ascii_digit() || c == '.'))
        .unwrap_or(t.len());
    let (number, unit) = (&t[..split], t[split..].trim());
    let scale: f64 = match unit.to_ascii_lowercase().as_str() {
        "" | "b" => 1.0,
        "k" | "kib" => 1024.0,
        "m" | "mib" => 1024f64.powi(2),
        "g" | "gib" => 1024f64.powi(3),
        "t" | "tib" => 1024f64.powi(4),
        "kb" => 1e3,
        "mb" => 1e6,
        "gb" => 1e9,
        "tb" => 1e12,
        _ => f64::NAN,
    };
    let bytes = number.parse::<f64>().map_or(f64::NAN, |x| x * scale);
    if bytes.is_finite() && bytes >= 1.0 && bytes < u64::MAX as f64 {
        Ok(bytes as u64)
    } else {
        Err(format!(
            "{s:?}: a memory size above 0 such as 512MiB, 64GiB or 1.5TiB (units B, KiB, MiB, \
             GiB, TiB or kB, MB, GB, TB; a bare number is bytes)"
        ))
    }
}

/// Reads and builds a scene file, with errors that name the file.
pub fn load_scene(
    path: &std::path::Path,
    threads: Option<usize>,
) -> Result<hoogoven_fullsim::scene::BuiltScene, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("{}: cannot read the scene: {e}", path.display()))?;
    let name = path.display().to_string();
    let spec = hoogoven_fullsim::scene::parse_scene(&text, &name).map_err(|e| e.to_string())?;
    let base = path.parent().map(|p| p.to_path_buf()).unwrap_or_default();
    hoogoven_fullsim::scene::build_scene(spec, &name, &base, threads).map_err(|e| e.to_string())
}

//! `hoogoven bench`: particle-steps per second on a fixed scene.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The benchmark bed, relative to the repository root.
const DEFAULT_SCENE: &str = "scenes/bench/bed-hm.toml";

pub fn run(
    scene: Option<&Path>,
    threads: usize,
    phases: &[u64],
    from: Option<&Path>,
    save: Option<&Path>,
) -> Result<(), String> {
    let path = match scene {
        Some(p) => p.to_path_buf(),
        None => locate_default()?,
    };
    let mut built = crate::load_scene(&path, Some(threads))?;
    // Bench checkpoints name the scene file they belong to.
    let tag = format!("bench:{}", path.display());
    if let Some(f) = from {
        hoogoven_fullsim::io::load_checkpoint(f, &mut built.sim, &tag).map_err(|e| e.to_string())?;
    }
    let n = built.sim.world.particles.owned();
    println!(
        "bench {} ({} spheres, {} thread(s), dt {:.2e} s)",
        path.display(),
        n,
        threads,
        built.sim.settings.dt
    );
    let names = ["fall", "settle", "dense"];
    for (k, &steps) in phases.iter().enumerate() {
        let rebuilds0 = built.sim.rebuilds;
        let before = built.sim.timers.entries.clone();
        let t = Instant::now();
        built
            .sim
            .run_steps(steps)
            .map_err(|a| format!("anomaly at step {}: {}", a.step, a.detail))?;
        let secs = t.elapsed().as_secs_f64();
        let n = built.sim.world.particles.owned();
        println!(
            "{:<7} {:>6} steps in {:>8.3} s: {:>6.3} million particle-steps/s  ({} rebuilds, {} contacts, KE {:.3e} J)",
            names.get(k).copied().unwrap_or("phase"),
            steps,
            secs,
            n as f64 * steps as f64 / secs / 1e6,
            built.sim.rebuilds - rebuilds0,
            built.sim.stats().pair_contacts + built.sim.stats().wall_contacts,
            built.sim.world.kinetic_energy()
        );
        print_phase_split(&before, &built.sim.timers.entries);
    }
    let total: f64 = built
        .sim
        .timers
        .entries
        .iter()
        .map(|e| e.1.as_secs_f64())
        .sum();
    for (name, d) in &built.sim.timers.entries {
        println!(
            "  {:<10} {:>8.3} s ({:>4.1} %)",
            name,
            d.as_secs_f64(),
            100.0 * d.as_secs_f64() / total
        );
    }
    println!(
        "memory: {} bytes of lists and history per sphere",
        built.sim.contacts.bytes() / built.sim.world.particles.owned().max(1)
    );
    if let Some(f) = save {
        hoogoven_fullsim::io::save_checkpoint(f, &built.sim, &tag).map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// Wall time per stage and effect spent in one phase (the timers are
/// cumulative, so the phase's share is the difference of two snapshots).
/// With a gas effect, also its cost against the DEM's: every other stage
/// and effect of the phase.
fn print_phase_split(before: &[(String, Duration)], after: &[(String, Duration)]) {
    let spent: Vec<(&str, f64)> = after
        .iter()
        .map(|(name, d)| {
            let d0 = before
                .iter()
                .find(|e| &e.0 == name)
                .map_or(Duration::ZERO, |e| e.1);
            (name.as_str(), d.saturating_sub(d0).as_secs_f64())
        })
        .collect();
    let total: f64 = spent.iter().map(|e| e.1).sum();
    if total <= 0.0 {
        return;
    }
    let parts: Vec<String> = spent
        .iter()
        .filter(|e| e.1 > 0.0)
        .map(|(name, s)| format!("{name} {:.1} %", 100.0 * s / total))
        .collect();
    println!("        {}", parts.join(", "));
    if let Some(&(_, gas)) = spent.iter().find(|e| e.0 == "gas") {
        let dem = total - gas;
        if dem > 0.0 {
            println!(
                "        gas {gas:.3} s against DEM {dem:.3} s: {:.1} % of the DEM time",
                100.0 * gas / dem
            );
        }
    }
}

fn locate_default() -> Result<PathBuf, String> {
    let mut dir = std::env::current_dir().map_err(|e| e.to_string())?;
    loop {
        let cand = dir.join(DEFAULT_SCENE);
        if cand.exists() {
            return Ok(cand);
        }
        if !dir.pop() {
            return Err(format!(
                "{DEFAULT_SCENE} not found above the current folder; pass the scene file"
            ));
        }
    }
}

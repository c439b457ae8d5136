//! `hoogoven bench`: particle-steps per second on a fixed scene.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// The benchmark bed, relative to the repository root.
const DEFAULT_SCENE: &str = "scenes/bench/bed-hm.toml";

/// What one benchmark run measured, per phase: (name, seconds, stage times).
struct Measured {
    phases: Vec<(String, f64, Vec<(String, f64)>)>,
}

/// Runs the benchmark once per thread count in `threads`; with more than
/// one, prints the speed-up of each over the first, per phase and stage.
pub fn run(
    scene: Option<&Path>,
    threads: &[usize],
    phases: &[u64],
    from: Option<&Path>,
    save: Option<&Path>,
) -> Result<(), String> {
    let mut all = Vec::new();
    for &t in threads {
        all.push((t, run_once(scene, t, phases, from, save)?));
    }
    if let Some((t0, base)) = all.first() {
        for (t, m) in &all[1..] {
            println!("speed-up of {t} threads over {t0}:");
            for ((name, s0, st0), (_, s1, st1)) in base.phases.iter().zip(&m.phases) {
                let stages: Vec<String> = st0
                    .iter()
                    .filter_map(|(n, a)| {
                        let b = st1.iter().find(|e| &e.0 == n)?.1;
                        (b > 0.0).then(|| format!("{n} {:.2}x", a / b))
                    })
                    .collect();
                println!("  {name:<7} {:.2}x  ({})", s0 / s1, stages.join(", "));
            }
        }
    }
    Ok(())
}

fn run_once(
    scene: Option<&Path>,
    threads: usize,
    phases: &[u64],
    from: Option<&Path>,
    save: Option<&Path>,
) -> Result<Measured, String> {
    let path = match scene {
        Some(p) => p.to_path_buf(),
        None => locate_default()?,
    };
    let mut built = crate::load_scene(&path, Some(threads))?;
    // Bench checkpoints name the scene file they belong to.
    let tag = format!("bench:{}", path.display());
    if let Some(f) = from {
        hoogoven_fullsim::io::load_checkpoint(f, &mut built.sim, &tag)
            .map_err(|e| e.to_string())?;
    }
    let n = built.sim.world.particles.owned();
    let simd = hoogoven_fullsim::force::SimdPath::available(built.sim.settings.simd);
    println!(
        "bench {} ({} spheres, {} thread(s), dt {:.2e} s, {} force pass)",
        path.display(),
        n,
        threads,
        built.sim.settings.dt,
        simd.name()
    );
    let names = ["fall", "settle", "dense"];
    let mut measured = Measured { phases: Vec::new() };
    for (k, &steps) in phases.iter().enumerate() {
        if steps == 0 {
            continue;
        }
        let rebuilds0 = built.sim.rebuilds;
        let rebuild_time0 = built.sim.rebuild_time;
        let before = built.sim.timers.entries.clone();
        let t = Instant::now();
        built
            .sim
            .run_steps(steps)
            .map_err(|a| format!("anomaly at step {}: {}", a.step, a.detail))?;
        let secs = t.elapsed().as_secs_f64();
        let n = built.sim.world.particles.owned();
        let stats = built.sim.stats();
        let contacts = stats.pair_contacts + stats.wall_contacts;
        let name = names.get(k).copied().unwrap_or("phase");
        let rebuilds = built.sim.rebuilds - rebuilds0;
        println!(
            "{:<7} {:>6} steps in {:>8.3} s: {:>6.3} million particle-steps/s  ({} rebuilds, {} contacts, KE {:.3e} J)",
            name,
            steps,
            secs,
            n as f64 * steps as f64 / secs / 1e6,
            rebuilds,
            contacts,
            built.sim.world.kinetic_energy()
        );
        let spent = print_phase_split(&before, &built.sim.timers.entries);
        let contact_s = spent.iter().find(|e| e.0 == "contact").map_or(0.0, |e| e.1);
        let slots = built.sim.contacts.list.slots() + built.sim.contacts.wall_prim.len();
        let per_step = contact_s / steps as f64;
        let rebuild_s = (built.sim.rebuild_time - rebuild_time0).as_secs_f64();
        println!(
            "        contact pass: {:.1} ns per contact, {:.1} ns per candidate slot, {:.2} slots per contact (at the end); {:.2} ms per rebuild",
            1e9 * per_step / contacts.max(1) as f64,
            1e9 * per_step / slots.max(1) as f64,
            slots as f64 / contacts.max(1) as f64,
            1e3 * rebuild_s / rebuilds.max(1) as f64
        );
        measured.phases.push((name.to_string(), secs, spent));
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
    let owned = built.sim.world.particles.owned().max(1);
    println!(
        "memory: {} bytes of lists and history per sphere; {} bytes of sphere columns and {} of the force pass's records (scatter, packed position and velocity)",
        built.sim.contacts.bytes() / owned,
        built.sim.world.particles.bytes_per_sphere(),
        built.sim.contacts.pass_record_bytes() / owned
    );
    println!("state digest: {:016x}", state_digest(&built.sim));
    if let Some(f) = save {
        hoogoven_fullsim::io::save_checkpoint(f, &built.sim, &tag).map_err(|e| e.to_string())?;
    }
    Ok(measured)
}

/// FNV-1a over the bits of every owned sphere's id, position, velocity and
/// spin: equal digests mean the same final state (1 vs 2 threads, resume).
fn state_digest(sim: &hoogoven_fullsim::sim::Simulation) -> u64 {
    let p = &sim.world.particles;
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |x: u64| {
        for b in x.to_le_bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    };
    for i in 0..p.owned() {
        eat(p.id[i]);
        for v in [p.pos[i], p.vel[i], p.omega[i]] {
            for c in v.iter() {
                eat(c.to_bits());
            }
        }
    }
    h
}

/// Wall time per stage and effect spent in one phase (the timers are
/// cumulative, so the phase's share is the difference of two snapshots).
/// With a gas effect, also its cost against the DEM's: every other stage
/// and effect of the phase.
fn print_phase_split(
    before: &[(String, Duration)],
    after: &[(String, Duration)],
) -> Vec<(String, f64)> {
    let spent: Vec<(String, f64)> = after
        .iter()
        .map(|(name, d)| {
            let d0 = before
                .iter()
                .find(|e| &e.0 == name)
                .map_or(Duration::ZERO, |e| e.1);
            (name.clone(), d.saturating_sub(d0).as_secs_f64())
        })
        .collect();
    let total: f64 = spent.iter().map(|e| e.1).sum();
    if total <= 0.0 {
        return spent;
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
    spent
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

//! `hoogoven check`: validate a scene and print what it implies.

use hoogoven_fullsim::scene::{build_scene_within, format_bytes, parse_scene};
use std::path::Path;

/// Checks the scene at `path` (its particles held to `max_memory` bytes,
/// default the machine's memory) and prints its figures.
pub fn run(path: &Path, json: bool, max_memory: Option<u64>) -> Result<(), String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("{}: cannot read the scene: {e}", path.display()))?;
    let name = path.display().to_string();
    let spec = parse_scene(&text, &name).map_err(|e| e.to_string())?;
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let built =
        build_scene_within(spec, &name, &base, Some(1), max_memory).map_err(|e| e.to_string())?;
    let d = &built.derived;
    if json {
        println!(
            "{}",
            serde_json::to_string_pretty(d).map_err(|e| e.to_string())?
        );
        return Ok(());
    }
    println!(
        "scene          {} ({})",
        built.spec.scene.name,
        path.display()
    );
    println!("particles      {} ({} spheres)", d.particles, d.spheres);
    println!("Rayleigh time  {:.3e} s (smallest sphere)", d.rayleigh_time);
    println!(
        "Hertz contact  {:.3e} s at {:.2} m/s impact",
        d.contact_time, d.impact_speed
    );
    println!(
        "step           {:.3e} s = {:.3} x Rayleigh, {:.1} steps per impact",
        d.dt, d.dt_over_rayleigh, d.steps_per_contact
    );
    println!("skin           {:.3e} m", d.skin);
    println!("run            {} steps to {:.4} s", d.steps, d.end_time);
    println!(
        "memory         ~{:.1} MiB ({} bytes per sphere); from the counts (inserts, charged \
         layers, clump members) ~{} (limit {}: {})",
        d.memory_bytes as f64 / 1048576.0,
        d.memory_bytes / d.spheres.max(1),
        format_bytes(d.memory_estimate_bytes),
        format_bytes(d.memory_limit_bytes),
        d.memory_limit_source
    );
    println!("effects        {}", d.effects.join(", "));
    for w in &d.warnings {
        println!("warning        {w}");
    }
    Ok(())
}

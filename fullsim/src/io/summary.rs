//! `summary.json`: the machine-readable account of one run.
//!
//! Owns: the `Summary` record (versions, scene identity, counts, steps, wall
//! time per stage and per effect, throughput, energies, anomalies, mass
//! balance, observables), filling it from a `Simulation`, and writing it as
//! pretty JSON atomically.
//! Must not: compute observables (effects report them) or hash scenes (the
//! caller hands the hash in).

use crate::effects::Anomaly;
use crate::io::atomic::{AtomicWriteError, write_atomic};
use crate::sim::{Simulation, Timers};
use crate::world::MassBalance;
use serde::Serialize;
use serde_json::{Map, Value};
use std::path::{Path, PathBuf};

/// Why `summary.json` could not be written.
#[derive(Debug, thiserror::Error)]
pub enum SummaryError {
    #[error("cannot encode the summary for {path}: {source}")]
    Encode {
        path: PathBuf,
        source: serde_json::Error,
    },
    #[error(transparent)]
    Write(#[from] AtomicWriteError),
    #[error("{path}: cannot add warnings to the summary: {message}")]
    Read { path: PathBuf, message: String },
}

/// What identifies the scene of a run (given by the caller).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SceneInfo {
    pub name: String,
    pub file: String,
    /// Hash of the scene description, hex.
    pub hash: String,
    pub seed: u64,
}

/// Sizes of the scene.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Counts {
    /// Owned spheres (free and clump members).
    pub spheres: usize,
    pub bodies: usize,
    /// Free spheres plus bodies.
    pub particles: usize,
    pub wall_primitives: usize,
}

/// Energy diagnostics at the end of the run [J].
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Energy {
    pub kinetic: f64,
    /// Gravitational, relative to the origin.
    pub potential: f64,
    /// Stored in the normal contact springs.
    pub elastic: f64,
}

/// Wall time of the run [s].
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct WallTime {
    pub total: f64,
    /// Per stage and per effect, in the order first timed; written as a JSON
    /// object in that order.
    #[serde(serialize_with = "ordered_map")]
    pub stages: Vec<(String, f64)>,
}

/// Everything `summary.json` holds.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Summary {
    pub hoogoven_version: String,
    pub scene: String,
    pub scene_file: String,
    pub scene_hash: String,
    pub seed: u64,
    pub threads: usize,
    /// Names of the effects on, in registration order.
    pub effects: Vec<String>,
    pub counts: Counts,
    pub steps: u64,
    /// [s]
    pub simulated_time: f64,
    /// [s]
    pub dt: f64,
    pub wall_time: WallTime,
    /// Particle-steps per wall-clock second [1/s].
    pub throughput: f64,
    pub energy: Energy,
    /// Largest overlap divided by the smaller radius, at the last step [-].
    pub max_overlap_ratio: f64,
    pub anomalies: Vec<Anomaly>,
    /// What the reader of the observables should know (e.g. averages that
    /// began while a charged bed was still filling).
    pub warnings: Vec<String>,
    pub mass_balance: MassBalance,
    /// Each effect's `report()`, keyed by effect name (effects reporting
    /// nothing are left out).
    pub observables: Map<String, Value>,
    /// Anything else the caller wants to record.
    pub extra: Map<String, Value>,
}

impl Summary {
    /// Fills a summary from the state of `sim` after a run that took
    /// `wall_total` seconds and stepped `steps_run` steps in this process
    /// (for the throughput; a resumed run counts only its own steps).
    pub fn from_simulation(
        sim: &Simulation,
        scene: &SceneInfo,
        wall_total: f64,
        steps_run: u64,
    ) -> Self {
        let w = &sim.world;
        let stats = sim.stats();
        let particles = w.particle_count();
        let mut observables = Map::new();
        for e in sim.effects() {
            let r = e.report();
            if !r.is_null() {
                observables.insert(e.name().to_string(), r);
            }
        }
        let threads = match sim.settings.threads {
            0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
            n => n,
        };
        Summary {
            hoogoven_version: env!("CARGO_PKG_VERSION").to_string(),
            scene: scene.name.clone(),
            scene_file: scene.file.clone(),
            scene_hash: scene.hash.clone(),
            seed: scene.seed,
            threads,
            effects: sim.effect_names().iter().map(|s| s.to_string()).collect(),
            counts: Counts {
                spheres: w.particles.owned(),
                bodies: w.bodies.len(),
                particles,
                wall_primitives: w.walls.prims.len(),
            },
            steps: sim.clock.step,
            simulated_time: sim.clock.time,
            dt: sim.settings.dt,
            wall_time: WallTime {
                total: wall_total,
                stages: stage_seconds(&sim.timers),
            },
            throughput: if wall_total > 0.0 {
                particles as f64 * steps_run as f64 / wall_total
            } else {
                0.0
            },
            energy: Energy {
                kinetic: w.kinetic_energy(),
                potential: w.potential_energy(),
                elastic: stats.elastic_energy,
            },
            max_overlap_ratio: stats.max_overlap_ratio,
            anomalies: sim.anomalies.clone(),
            warnings: [
                filling_warnings(&observables),
                transient_warnings(&observables),
            ]
            .concat(),
            mass_balance: w.mass_balance.clone(),
            observables,
            extra: Map::new(),
        }
    }
}

/// The figures of a summary that only the process which stepped the run
/// can know: they come from its last force pass and its clock.
const STEPPING_FIGURES: &str = "energy.elastic, max_overlap_ratio, throughput and wall_time";

impl Summary {
    /// Takes the figures only the stepping process knows (wall time and
    /// stages, throughput, threads, elastic energy, max overlap, warnings)
    /// from `kept`, the `summary.json` that process wrote for this run at
    /// this step. A run resumed after its end steps nothing, so these are
    /// the figures that describe it.
    pub fn keep_stepping_figures(&mut self, kept: &Value) {
        let num = |p: &str| kept.pointer(p).and_then(Value::as_f64);
        if let Some(v) = num("/wall_time/total") {
            self.wall_time.total = v;
        }
        if let Some(stages) = kept.pointer("/wall_time/stages").and_then(Value::as_object) {
            self.wall_time.stages = stages
                .iter()
                .filter_map(|(k, v)| Some((k.clone(), v.as_f64()?)))
                .collect();
        }
        if let Some(v) = num("/throughput") {
            self.throughput = v;
        }
        if let Some(v) = kept.get("threads").and_then(Value::as_u64) {
            self.threads = v as usize;
        }
        if let Some(v) = num("/energy/elastic") {
            self.energy.elastic = v;
        }
        if let Some(v) = num("/max_overlap_ratio") {
            self.max_overlap_ratio = v;
        }
        if let Some(w) = kept.get("warnings").and_then(Value::as_array) {
            self.warnings = w
                .iter()
                .filter_map(|v| v.as_str().map(str::to_string))
                .collect();
        }
    }

    /// Marks the figures only the stepping process knows as unknown (NaN,
    /// written as `null`) and says so in `warnings`: for a run resumed after
    /// its end whose own `summary.json` is missing or of another run.
    pub fn forget_stepping_figures(&mut self) {
        self.wall_time = WallTime {
            total: f64::NAN,
            stages: Vec::new(),
        };
        self.throughput = f64::NAN;
        self.energy.elastic = f64::NAN;
        self.max_overlap_ratio = f64::NAN;
        self.warnings.push(format!(
            "{STEPPING_FIGURES} are unknown (null): the run had already ended when it was resumed, \
             and the summary.json of the process that ended it was missing or of another run"
        ));
    }
}

/// `summary.json` at `path` when it describes the run of one of `hashes`
/// at step `step` (what a resumed, already finished run keeps).
pub fn summary_of_run(path: &Path, hashes: &[&str], step: u64) -> Option<Value> {
    let text = std::fs::read_to_string(path).ok()?;
    let v: Value = serde_json::from_str(&text).ok()?;
    let hash = v.get("scene_hash")?.as_str()?;
    (v.get("steps")?.as_u64()? == step && hashes.contains(&hash)).then_some(v)
}

/// Adds `warnings` (those not there yet) to the `warnings` of the
/// `summary.json` at `path`, leaving every other field as it was,
/// atomically: for what happens after the run wrote it (its pictures).
pub fn append_summary_warnings(path: &Path, warnings: &[String]) -> Result<(), SummaryError> {
    let read_err = |message: String| SummaryError::Read {
        path: path.into(),
        message,
    };
    let text = std::fs::read_to_string(path).map_err(|e| read_err(e.to_string()))?;
    let mut v: Value = serde_json::from_str(&text).map_err(|e| read_err(e.to_string()))?;
    let list = v
        .get_mut("warnings")
        .and_then(Value::as_array_mut)
        .ok_or_else(|| read_err("no \"warnings\" list".into()))?;
    for w in warnings {
        if !list.iter().any(|x| x.as_str() == Some(w)) {
            list.push(Value::String(w.clone()));
        }
    }
    let mut bytes = serde_json::to_vec_pretty(&v).map_err(|source| SummaryError::Encode {
        path: path.into(),
        source,
    })?;
    bytes.push(b'\n');
    write_atomic(path, &bytes)?;
    Ok(())
}

/// Averages that began before a charged bed first reached its stock level
/// (the `charging` report's `stock_level_first_reached_s`): they mix the
/// filling into what should describe the steady burden. One line per
/// averaging effect (`observe`, `gas`), naming its field and both times.
pub fn filling_warnings(observables: &Map<String, Value>) -> Vec<String> {
    let Some(charging) = observables.get("charging") else {
        return Vec::new();
    };
    let full = charging["stock_level_first_reached_s"].as_f64();
    let level = charging["stock_level_m"].as_f64().unwrap_or(f64::NAN);
    // A charging that stopped at its `max_layers` (Case IV: a set number of
    // layers onto a bed) is not meant to fill the furnace.
    let limit = charging["max_layers"].as_u64().unwrap_or(0);
    let finished = limit > 0 && charging["layers_charged"].as_u64().unwrap_or(0) >= limit;
    let mut out = Vec::new();
    for (effect, field) in [
        ("observe", "observe.average_from"),
        ("gas", "gas.observe.average_from"),
    ] {
        let Some(r) = observables.get(effect) else {
            continue;
        };
        // The gas keeps its observables one level down.
        let r = if r.get("observables").is_some() {
            &r["observables"]
        } else {
            r
        };
        let Some(from) = r["average_from_s"].as_f64() else {
            continue;
        };
        match full {
            Some(t) if t > from => out.push(format!(
                "{field} = {from} s comes before the burden first reached the stock level \
                 ({level} m) at {t:.2} s: the averages include the filling; start them after {t:.2} s"
            )),
            Some(_) => {}
            None if finished => {}
            None => out.push(format!(
                "the burden never reached the stock level ({level} m): the averages from \
                 {field} = {from} s describe a bed still filling"
            )),
        }
    }
    out
}

/// Relative change of the pressure drop between the first and the last
/// quarter of the gas samples above which the averages are said to hold a
/// transient.
pub const TRANSIENT_CHANGE: f64 = 0.1;

/// Gas averages whose window holds a transient: the pressure drop of the
/// first quarter of the samples differs from the last quarter's by more
/// than [`TRANSIENT_CHANGE`] of the latter (the gas start-up when the
/// averages begin with the gas, or a bed still settling). One line naming
/// the field and both values.
pub fn transient_warnings(observables: &Map<String, Value>) -> Vec<String> {
    let Some(gas) = observables.get("gas") else {
        return Vec::new();
    };
    let r = gas.get("observables").unwrap_or(gas);
    let q = &r["pressure_drop_quarters_pa"];
    let (Some(first), Some(last)) = (q[0].as_f64(), q[1].as_f64()) else {
        return Vec::new();
    };
    if (first - last).abs() <= TRANSIENT_CHANGE * last.abs() {
        return Vec::new();
    }
    let from = r["average_from_s"].as_f64().unwrap_or(0.0);
    vec![format!(
        "gas.observe.average_from = {from} s: the pressure drop averaged {first:.4e} Pa over the \
         first quarter of the samples and {last:.4e} Pa over the last, so the gas averages \
         (pressure_drop_pa and the others) include a transient such as the gas start-up; \
         start them later, when the two agree"
    )]
}

/// Seconds per timed part, in the timers' order.
pub fn stage_seconds(timers: &Timers) -> Vec<(String, f64)> {
    timers
        .entries
        .iter()
        .map(|(name, d)| (name.clone(), d.as_secs_f64()))
        .collect()
}

/// Writes `summary` to `path` as pretty JSON, atomically.
pub fn write_summary(path: &Path, summary: &Summary) -> Result<(), SummaryError> {
    let mut bytes = serde_json::to_vec_pretty(summary).map_err(|source| SummaryError::Encode {
        path: path.into(),
        source,
    })?;
    bytes.push(b'\n');
    write_atomic(path, &bytes)?;
    Ok(())
}

fn ordered_map<S: serde::Serializer>(entries: &[(String, f64)], s: S) -> Result<S::Ok, S::Error> {
    use serde::ser::SerializeMap;
    let mut m = s.serialize_map(Some(entries.len()))?;
    for (k, v) in entries {
        m.serialize_entry(k, v)?;
    }
    m.end()
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    fn observables(full: Value, observe_from: f64, gas_from: f64) -> Map<String, Value> {
        let mut m = Map::new();
        m.insert(
            "charging".into(),
            json!({ "stock_level_m": 3.5, "stock_level_first_reached_s": full }),
        );
        m.insert("observe".into(), json!({ "average_from_s": observe_from }));
        m.insert(
            "gas".into(),
            json!({ "observables": { "average_from_s": gas_from } }),
        );
        m
    }

    /// Averages from 4 s in a bed that filled at 13.5 s are warned about,
    /// each naming its field and both times; an average from 20 s is not.
    #[test]
    fn averages_begun_while_the_bed_filled_are_warned_about() {
        let w = filling_warnings(&observables(json!(13.5), 4.0, 20.0));
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(w[0].starts_with("observe.average_from = 4 s"), "{}", w[0]);
        assert!(
            w[0].contains("13.50 s") && w[0].contains("3.5 m"),
            "{}",
            w[0]
        );
        let w = filling_warnings(&observables(json!(13.5), 4.0, 4.0));
        assert_eq!(w.len(), 2, "{w:?}");
        assert!(
            w[1].starts_with("gas.observe.average_from = 4 s"),
            "{}",
            w[1]
        );
        assert!(filling_warnings(&observables(json!(13.5), 20.0, 20.0)).is_empty());
    }

    /// A bed that never reached its stock level: every average is flagged,
    /// unless the charging ran its set number of layers; without charging
    /// nothing is.
    #[test]
    fn a_bed_that_never_filled_is_warned_about_and_no_charging_is_not() {
        let w = filling_warnings(&observables(Value::Null, 20.0, 20.0));
        assert_eq!(w.len(), 2, "{w:?}");
        assert!(
            w[0].contains("never reached the stock level (3.5 m)"),
            "{}",
            w[0]
        );
        let mut m = observables(Value::Null, 4.0, 4.0);
        // A charging that ran its set number of layers is not a filling.
        m["charging"]["max_layers"] = json!(12);
        m["charging"]["layers_charged"] = json!(12);
        assert!(filling_warnings(&m).is_empty());
        m["charging"]["layers_charged"] = json!(11);
        assert_eq!(filling_warnings(&m).len(), 2);
        m.remove("charging");
        assert!(filling_warnings(&m).is_empty());
    }
}

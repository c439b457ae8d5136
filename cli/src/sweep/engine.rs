//! The sweep engine: plans, sampling, running, collecting.
//!
//! Owns: the sweep plan format (TOML) and its validation, the Latin
//! hypercube and Sobol samplers, the list of runs a plan expands to (their
//! parameters, scene seeds and overrides), running them in parallel,
//! resumably and by shard into `DIR/runs/run-NNNN/`, the Slurm job-array
//! script, and collecting finished runs into a `hoogoven-dataset/1` file.
//! Must not: parse command-line arguments or draw progress bars (`sweep.rs`
//! does), contain physics (it calls `hoogoven_fullsim::run::run_scene`), or
//! depend on anything of the `hoogoven` binary: the cross-crate accuracy
//! test includes this file by path and drives the same code.
//!
//! Layout of a sweep folder:
//! - `sweep.json`: the expanded plan (plan and base-scene hashes, every
//!   run's id, seed and parameters); a sweep refuses a folder made by a
//!   different plan;
//! - `runs/run-NNNN/scene.toml` (the overridden scene), `params.json`, the
//!   run's output (`summary.json`, `series.csv`, `checkpoint.bin`, frames)
//!   and `done.json`, written last: a run without it is unfinished and is
//!   resumed from its checkpoint (or restarted) by the next sweep; a
//!   restart over an earlier attempt's files is written into
//!   `runs/.run-NNNN.new-PID` and replaces the folder whole.

use hoogoven_fullsim::io::{SceneInfo, write_atomic};
use hoogoven_fullsim::rng::Pcg32;
use hoogoven_fullsim::run::{RunOptions, run_scene};
use hoogoven_fullsim::scene::overrides::{apply_overrides, get_value};
use hoogoven_fullsim::scene::{build_scene_within, parse_scene, scene_hash};
use run_folder::RunFolder;
use serde::Deserialize;
use serde_json::{Value as Json, json};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

// The run-folder rule of `hoogoven run`, by path: this file is included by
// the accuracy test too, which sees none of the binary's modules.
#[path = "../run_folder.rs"]
mod run_folder;

/// Format tag of `sweep.json`.
pub const MANIFEST_FORMAT: &str = "hoogoven-sweep/1";
/// Format tag of the dataset `collect` writes.
pub const DATASET_FORMAT: &str = "hoogoven-dataset/1";

// ---------------------------------------------------------------- plan

/// A sweep plan file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanFile {
    pub sweep: SweepSpec,
    pub parameters: Vec<ParameterSpec>,
    pub outputs: Vec<OutputSpec>,
    /// Overrides applied to every run: path -> value.
    #[serde(default)]
    pub fixed: toml::Table,
    /// Extra runs at one point with several seeds (the solver's scatter).
    pub scatter: Option<ScatterSpec>,
}

/// The `[sweep]` table.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    #[serde(default)]
    pub name: String,
    /// Base scene, relative to the plan file.
    pub base_scene: String,
    /// "lhs" or "sobol".
    pub method: String,
    /// Seed of the sampler.
    #[serde(default = "one")]
    pub seed: u64,
    /// Number of sample points in the box.
    pub samples: usize,
    /// Runs per sample point, with scene seeds `scene_seed`, `scene_seed + 1`, ...
    #[serde(default = "one_usize")]
    pub seeds_per_point: usize,
    /// Scene seed of the first repeat.
    #[serde(default = "one")]
    pub scene_seed: u64,
    /// Time [s] up to which all runs of one scene seed are the same run
    /// (the burden is charged and settles; the swept fields act only
    /// later). That part is run once per seed, as a prelude in
    /// `DIR/preludes/seed-N/`, and each run continues from the prelude's
    /// checkpoint, to the same bits as if it had run from the start. Only
    /// `gas.*` fields (not `gas.start`) may then be swept, and the gas must
    /// start at or after this time. The prelude ends at the last step at or
    /// before it where checkpoints resume exactly.
    pub warm_start: Option<f64>,
}

fn one() -> u64 {
    1
}
fn one_usize() -> usize {
    1
}

/// One swept parameter.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParameterSpec {
    pub name: String,
    /// Override path(s) into the scene; every path gets the same value.
    pub path: PathOrPaths,
    pub min: f64,
    pub max: f64,
    /// "linear" (default) or "log": samples spread evenly in the value or
    /// in its logarithm, and the fit's coordinate is the same (written to
    /// the dataset).
    #[serde(default = "linear")]
    pub scale: String,
    /// "" or "blast_rate".
    #[serde(default)]
    pub role: String,
    #[serde(default)]
    pub units: String,
}

fn linear() -> String {
    "linear".into()
}

/// `path = "a.b"` or `path = ["a.b", "c.d"]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(untagged)]
pub enum PathOrPaths {
    One(String),
    Many(Vec<String>),
}

impl PathOrPaths {
    pub fn paths(&self) -> Vec<String> {
        match self {
            PathOrPaths::One(p) => vec![p.clone()],
            PathOrPaths::Many(v) => v.clone(),
        }
    }
}

/// One observable taken from every run's `summary.json`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    pub name: String,
    pub group: String,
    /// "scalar" or "profile".
    pub kind: String,
    /// JSON pointer into `summary.json` (RFC 6901).
    pub pointer: String,
    /// Profile coordinates: a pointer into `summary.json` ...
    pub coords_pointer: Option<String>,
    /// ... or the values themselves.
    pub coords: Option<Vec<f64>>,
    #[serde(default)]
    pub units: String,
    pub lower: Option<f64>,
    pub upper: Option<f64>,
    /// "none", "nonnegative", "share" or "monotone_in_blast_rate".
    #[serde(default = "none")]
    pub constraint: String,
    /// "none" or "log": the fit approximates `ln y` (every value > 0; for
    /// outputs that follow a power law of the parameters).
    #[serde(default = "none")]
    pub transform: String,
}

fn none() -> String {
    "none".into()
}

/// `[scatter]`: `seeds` runs at `point` ("centre" or one value per parameter).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScatterSpec {
    #[serde(default = "centre")]
    pub point: PointSpec,
    pub seeds: usize,
}

fn centre() -> PointSpec {
    PointSpec::Named("centre".into())
}

#[derive(Clone, Debug, Deserialize)]
#[serde(untagged)]
pub enum PointSpec {
    Named(String),
    Values(Vec<f64>),
}

/// A loaded, validated plan with its base scene.
#[derive(Clone, Debug)]
pub struct Plan {
    pub file: PathBuf,
    pub text: String,
    pub spec: PlanFile,
    pub base_path: PathBuf,
    pub base_text: String,
    /// Per parameter: does the base scene hold an integer there (the
    /// sampled value is then rounded)?
    pub integer: Vec<bool>,
    /// Memory limit of every scene the sweep builds [bytes] (`None`: the
    /// default of `build_scene`, the machine's memory).
    pub max_memory: Option<u64>,
}

/// What one run is.
#[derive(Clone, Debug, PartialEq)]
pub struct RunPlan {
    pub index: usize,
    pub id: String,
    /// Scene seed.
    pub seed: u64,
    /// Parameter values, in plan order, as applied (rounded for integers).
    pub params: Vec<f64>,
    /// "sample" or "scatter".
    pub role: &'static str,
    /// Sample point index (scatter runs: `samples`).
    pub point: usize,
}

fn perr(file: &Path, field: &str, value: impl std::fmt::Display, expected: &str) -> String {
    format!("{}: {field} = {value}: {expected}", file.display())
}

impl Plan {
    /// Reads and validates a plan and its base scene.
    // NOTE: the binary loads with `--max-memory` (`load_within`); the
    // accuracy test, which includes this file, loads with the default.
    #[allow(dead_code)]
    pub fn load(file: &Path) -> Result<Plan, String> {
        Plan::load_within(file, None)
    }

    /// [`Plan::load`] with every scene held to `max_memory` bytes.
    pub fn load_within(file: &Path, max_memory: Option<u64>) -> Result<Plan, String> {
        let text = std::fs::read_to_string(file)
            .map_err(|e| format!("{}: cannot read the sweep plan: {e}", file.display()))?;
        Plan::from_text_within(file, text, max_memory)
    }

    /// Validates a plan given as text (`file` names it and anchors the base scene).
    #[allow(dead_code)]
    pub fn from_text(file: &Path, text: String) -> Result<Plan, String> {
        Plan::from_text_within(file, text, None)
    }

    /// [`Plan::from_text`] with every scene held to `max_memory` bytes.
    pub fn from_text_within(
        file: &Path,
        text: String,
        max_memory: Option<u64>,
    ) -> Result<Plan, String> {
        let spec: PlanFile = toml::from_str(&text).map_err(|e| {
            let span = e
                .span()
                .map(|s| {
                    let before = &text[..s.start.min(text.len())];
                    format!(":{}", before.matches('\n').count() + 1)
                })
                .unwrap_or_default();
            format!("{}{span}: {}", file.display(), e.message().trim())
        })?;
        let base_path = file
            .parent()
            .unwrap_or(Path::new(""))
            .join(&spec.sweep.base_scene);
        let base_text = std::fs::read_to_string(&base_path).map_err(|e| {
            perr(
                file,
                "sweep.base_scene",
                &spec.sweep.base_scene,
                &format!(
                    "a scene file relative to the plan ({} cannot be read: {e})",
                    base_path.display()
                ),
            )
        })?;
        let s = &spec.sweep;
        if s.method != "lhs" && s.method != "sobol" {
            return Err(perr(
                file,
                "sweep.method",
                &s.method,
                "\"lhs\" or \"sobol\"",
            ));
        }
        if s.samples == 0 || s.samples > 100_000 {
            return Err(perr(file, "sweep.samples", s.samples, "1 ... 100000"));
        }
        if s.seeds_per_point == 0 || s.seeds_per_point > 1000 {
            return Err(perr(
                file,
                "sweep.seeds_per_point",
                s.seeds_per_point,
                "1 ... 1000",
            ));
        }
        if spec.parameters.is_empty() {
            return Err(perr(
                file,
                "parameters",
                "[]",
                "at least one [[parameters]]",
            ));
        }
        if s.method == "sobol" && spec.parameters.len() > SOBOL_MAX_DIM {
            return Err(perr(
                file,
                "parameters",
                spec.parameters.len(),
                &format!("at most {SOBOL_MAX_DIM} parameters with method = \"sobol\""),
            ));
        }
        let base_name = base_path.display().to_string();
        let mut names = std::collections::BTreeSet::new();
        let mut integer = Vec::new();
        for (k, p) in spec.parameters.iter().enumerate() {
            let f = |x: &str| format!("parameters[{k}].{x}");
            if !names.insert(p.name.clone()) || p.name.is_empty() {
                return Err(perr(file, &f("name"), &p.name, "a unique, non-empty name"));
            }
            if !(p.min.is_finite() && p.max.is_finite() && p.min < p.max) {
                return Err(perr(
                    file,
                    &f("max"),
                    p.max,
                    &format!("finite and above min = {}", p.min),
                ));
            }
            match p.scale.as_str() {
                "linear" => {}
                "log" if p.min > 0.0 => {}
                "log" => return Err(perr(file, &f("min"), p.min, "> 0 with scale = \"log\"")),
                o => return Err(perr(file, &f("scale"), o, "\"linear\" or \"log\"")),
            }
            if !(p.role.is_empty() || p.role == "blast_rate") {
                return Err(perr(file, &f("role"), &p.role, "\"\" or \"blast_rate\""));
            }
            let paths = p.path.paths();
            if paths.is_empty() {
                return Err(perr(file, &f("path"), "[]", "at least one override path"));
            }
            if let Some(path) = paths
                .iter()
                .find(|p| s.warm_start.is_some() && acts_from(p).is_none())
            {
                return Err(perr(
                    file,
                    &f("path"),
                    path,
                    "a field that acts only from a start time: gas.* (not gas.start) or \
                     sinks.*.* (not start or stop); with sweep.warm_start every run of a \
                     seed shares all that happens before then",
                ));
            }
            let mut is_int = None;
            for path in &paths {
                let v = get_value(&base_text, &base_name, path)
                    .map_err(|e| format!("{}: {}: {e}", file.display(), f("path")))?;
                let i = match v {
                    toml::Value::Integer(_) => true,
                    toml::Value::Float(_) => false,
                    o => {
                        return Err(perr(
                            file,
                            &f("path"),
                            path,
                            &format!("a numeric field (the base scene has {o} there)"),
                        ));
                    }
                };
                if is_int.is_some_and(|x| x != i) {
                    return Err(perr(
                        file,
                        &f("path"),
                        path,
                        "paths of one parameter all integers or all floats",
                    ));
                }
                is_int = Some(i);
            }
            integer.push(is_int.unwrap_or(false));
        }
        if let Some(e) = shared_field(file, &base_text, &base_name, &spec.parameters, &spec.fixed) {
            return Err(e);
        }
        if spec
            .parameters
            .iter()
            .filter(|p| p.role == "blast_rate")
            .count()
            > 1
        {
            return Err(perr(
                file,
                "parameters.role",
                "blast_rate",
                "at most one parameter with role = \"blast_rate\"",
            ));
        }
        if spec.outputs.is_empty() {
            return Err(perr(file, "outputs", "[]", "at least one [[outputs]]"));
        }
        let mut onames = std::collections::BTreeSet::new();
        for (k, o) in spec.outputs.iter().enumerate() {
            let f = |x: &str| format!("outputs[{k}].{x}");
            if !onames.insert(o.name.clone()) || o.name.is_empty() {
                return Err(perr(file, &f("name"), &o.name, "a unique, non-empty name"));
            }
            if o.group.is_empty() {
                return Err(perr(
                    file,
                    &f("group"),
                    "\"\"",
                    "a group name (one surrogate per group)",
                ));
            }
            match o.kind.as_str() {
                "scalar" => {
                    if o.coords.is_some() || o.coords_pointer.is_some() {
                        return Err(perr(
                            file,
                            &f("coords"),
                            "(given)",
                            "no coords for a scalar",
                        ));
                    }
                }
                "profile" => {
                    if o.coords.is_some() == o.coords_pointer.is_some() {
                        return Err(perr(
                            file,
                            &f("coords"),
                            "(both or neither)",
                            "exactly one of coords and coords_pointer for a profile",
                        ));
                    }
                }
                other => return Err(perr(file, &f("kind"), other, "\"scalar\" or \"profile\"")),
            }
            if !(o.pointer.is_empty() || o.pointer.starts_with('/')) {
                return Err(perr(
                    file,
                    &f("pointer"),
                    &o.pointer,
                    "a JSON pointer starting with /",
                ));
            }
            let c = o.constraint.as_str();
            if !["none", "nonnegative", "share", "monotone_in_blast_rate"].contains(&c) {
                return Err(perr(
                    file,
                    &f("constraint"),
                    c,
                    "\"none\", \"nonnegative\", \"share\" or \"monotone_in_blast_rate\"",
                ));
            }
            match o.transform.as_str() {
                "none" => {}
                "log" if c != "share" => {}
                "log" => {
                    return Err(perr(
                        file,
                        &f("transform"),
                        "log",
                        "\"none\" for shares (logarithms cannot sum to one)",
                    ));
                }
                t => return Err(perr(file, &f("transform"), t, "\"none\" or \"log\"")),
            }
            if c == "monotone_in_blast_rate"
                && !spec.parameters.iter().any(|p| p.role == "blast_rate")
            {
                return Err(perr(
                    file,
                    &f("constraint"),
                    c,
                    "a parameter with role = \"blast_rate\" to be monotone in",
                ));
            }
            if let (Some(l), Some(u)) = (o.lower, o.upper)
                && !(l < u)
            {
                return Err(perr(file, &f("upper"), u, &format!("above lower = {l}")));
            }
        }
        if let Some(sc) = &spec.scatter {
            if sc.seeds == 0 || sc.seeds > 1000 {
                return Err(perr(file, "scatter.seeds", sc.seeds, "1 ... 1000"));
            }
            match &sc.point {
                PointSpec::Named(n) if n == "centre" || n == "center" => {}
                PointSpec::Named(n) => {
                    return Err(perr(
                        file,
                        "scatter.point",
                        n,
                        "\"centre\" or one value per parameter",
                    ));
                }
                PointSpec::Values(v) => {
                    if v.len() != spec.parameters.len() {
                        return Err(perr(
                            file,
                            "scatter.point",
                            format!("{} values", v.len()),
                            &format!("{} values (one per parameter)", spec.parameters.len()),
                        ));
                    }
                    for (p, x) in spec.parameters.iter().zip(v) {
                        if !(p.min..=p.max).contains(x) {
                            return Err(perr(
                                file,
                                "scatter.point",
                                x,
                                &format!("{} within [{}, {}]", p.name, p.min, p.max),
                            ));
                        }
                    }
                }
            }
        }
        let plan = Plan {
            file: file.to_path_buf(),
            text,
            spec,
            base_path,
            base_text,
            integer,
            max_memory,
        };
        // Fixed overrides and the first run's scene must make a valid scene
        // (built once here, so a bad plan fails before any run starts).
        let first = plan.runs()?;
        plan.check_box(&first[0])?;
        let text = plan.scene_text(&first[0])?;
        let name = format!("{} ({})", plan.base_path.display(), first[0].id);
        let spec = parse_scene(&text, &name).map_err(|e| e.to_string())?;
        let base = plan
            .base_path
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default();
        let built = build_scene_within(spec, &name, &base, Some(1), plan.max_memory)
            .map_err(|e| e.to_string())?;
        if let Some(t) = plan.spec.sweep.warm_start {
            plan.check_warm_start(t, &text, built.sim.settings.dt)?;
        }
        Ok(plan)
    }

    /// The plan a sweep folder records (`sweep.json`'s plan text and base
    /// scene), to recompute its runs without validating it again. The base
    /// scene is `base_scene_text`, or, in folders written before it was
    /// kept, the base scene file, if its hash is still the recorded one.
    fn recorded(
        mpath: &Path,
        m: &Json,
        file: &Path,
        text: &str,
        spec: &PlanFile,
    ) -> Result<Plan, String> {
        let base_path = PathBuf::from(m["base_scene"].as_str().unwrap_or(""));
        let base_text = match m["base_scene_text"].as_str() {
            Some(t) => t.to_string(),
            None => {
                let t = std::fs::read_to_string(&base_path).map_err(|e| {
                    format!(
                        "{}: base_scene = {}: cannot be read to check the runs against ({e})",
                        mpath.display(),
                        base_path.display()
                    )
                })?;
                if json!(scene_hash(&t)) != m["base_scene_hash"] {
                    return Err(format!(
                        "{}: base_scene_hash = {}: {} now has hash {}; the runs cannot be \
                         checked against the scene they ran",
                        mpath.display(),
                        m["base_scene_hash"],
                        base_path.display(),
                        scene_hash(&t)
                    ));
                }
                t
            }
        };
        let name = base_path.display().to_string();
        let integer = spec
            .parameters
            .iter()
            .map(|p| {
                p.path.paths().first().is_some_and(|q| {
                    matches!(get_value(&base_text, &name, q), Ok(toml::Value::Integer(_)))
                })
            })
            .collect();
        Ok(Plan {
            file: file.to_path_buf(),
            text: text.to_string(),
            spec: spec.clone(),
            base_path,
            base_text,
            integer,
            max_memory: None,
        })
    }

    /// Checks the box against the scene's valid ranges before any run: the
    /// scene is built with each parameter at its min and at its max (the
    /// others at the centre of the box), and a refusal names the parameter,
    /// its bound and what the scene validation accepts.
    fn check_box(&self, run: &RunPlan) -> Result<(), String> {
        let dim = self.spec.parameters.len();
        let base = self
            .base_path
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default();
        for (k, p) in self.spec.parameters.iter().enumerate() {
            for (bound, u, value) in [("min", 0.0, p.min), ("max", 1.0, p.max)] {
                let mut unit = vec![0.5; dim];
                unit[k] = u;
                let at = RunPlan {
                    params: self.to_params(&unit),
                    ..run.clone()
                };
                let refusal = |e: String| {
                    perr(
                        &self.file,
                        &format!("parameters[{k}].{bound}"),
                        value,
                        &format!(
                            "a value the scene accepts: with {} = {value} (at {}; the \
                             other parameters at the box centre) the scene is refused: {e}",
                            p.name,
                            p.path.paths().join(", ")
                        ),
                    )
                };
                let text = self.scene_text(&at).map_err(refusal)?;
                let name = format!("{} ({} at its {bound})", self.base_path.display(), p.name);
                let spec = parse_scene(&text, &name).map_err(|e| refusal(e.to_string()))?;
                build_scene_within(spec, &name, &base, Some(1), self.max_memory)
                    .map_err(|e| refusal(e.to_string()))?;
            }
        }
        Ok(())
    }

    /// Checks that a warm start at `t` is sound for this plan (that only gas
    /// fields are swept is checked with the parameters): the gas starts at
    /// or after `t`, the runs end after it, and the prelude builds with the
    /// runs' time step and a step count where checkpoints resume exactly.
    fn check_warm_start(&self, t: f64, run_text: &str, run_dt: f64) -> Result<(), String> {
        let file = &self.file;
        let field = "sweep.warm_start";
        if !(t.is_finite() && t > 0.0) {
            return Err(perr(file, field, t, "a time > 0 [s]"));
        }
        let name = self.base_path.display().to_string();
        let number = |path: &str| -> Option<f64> {
            match get_value(run_text, &name, path).ok()? {
                toml::Value::Float(x) => Some(x),
                toml::Value::Integer(i) => Some(i as f64),
                _ => None,
            }
        };
        for path in self.spec.parameters.iter().flat_map(|p| p.path.paths()) {
            let Some(from) = acts_from(&path) else {
                continue; // refused with the parameters
            };
            // A sink without `start` acts from t = 0.
            let start = number(&from).or(from.starts_with("sinks").then_some(0.0));
            let Some(start) = start else {
                return Err(perr(
                    file,
                    field,
                    t,
                    &format!("a base scene with {from} set (the swept {path} acts from then)"),
                ));
            };
            if t > start {
                return Err(perr(
                    file,
                    field,
                    t,
                    &format!(
                        "<= {from} = {start} s (the prelude must end before the swept {path} acts)"
                    ),
                ));
            }
        }
        if let Some(end) = number("run.end_time")
            && t >= end
        {
            return Err(perr(file, field, t, &format!("< run.end_time = {end} s")));
        }
        let text = self.prelude_text(self.spec.sweep.scene_seed)?;
        let built = self.build_prelude(&text)?;
        if built.sim.settings.dt != run_dt {
            return Err(perr(
                file,
                field,
                t,
                &format!(
                    "a prelude with the runs' time step (prelude {} s, runs {run_dt} s)",
                    built.sim.settings.dt
                ),
            ));
        }
        Ok(())
    }

    /// The scene text of the prelude of scene seed `seed`: the base scene
    /// with the fixed overrides, the seed, and the end at `warm_start`.
    pub fn prelude_text(&self, seed: u64) -> Result<String, String> {
        let t = self.spec.sweep.warm_start.unwrap_or(0.0);
        let mut ov: Vec<(String, toml::Value)> = self
            .spec
            .fixed
            .iter()
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect();
        ov.push(("scene.seed".into(), toml::Value::Integer(seed as i64)));
        ov.push(("run.end_time".into(), toml::Value::Float(t)));
        let name = self.base_path.display().to_string();
        apply_overrides(&self.base_text, &name, &ov)
            .map_err(|e| format!("{} (plan {}, prelude): {e}", name, self.file.display()))
    }

    /// Builds a prelude scene, its end moved back to the last step that
    /// `rebuild_every` divides (where a checkpoint resumes exactly).
    fn build_prelude(&self, text: &str) -> Result<hoogoven_fullsim::scene::BuiltScene, String> {
        let name = format!("{} (prelude)", self.base_path.display());
        let spec = parse_scene(text, &name).map_err(|e| e.to_string())?;
        let base = self
            .base_path
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default();
        let mut built = build_scene_within(spec, &name, &base, Some(1), self.max_memory)
            .map_err(|e| e.to_string())?;
        let every = built.sim.settings.rebuild_every;
        if every == 0 {
            return Err(perr(
                &self.file,
                "sweep.warm_start",
                self.spec.sweep.warm_start.unwrap_or(0.0),
                "a base scene with output.checkpoint_every > 0 (the prelude ends where a \
                 checkpoint resumes to the same bits)",
            ));
        }
        built.steps = built.steps / every * every;
        if built.steps == 0 {
            return Err(perr(
                &self.file,
                "sweep.warm_start",
                self.spec.sweep.warm_start.unwrap_or(0.0),
                &format!(
                    "at least output.checkpoint_every = {every} steps ({} s)",
                    every as f64 * built.sim.settings.dt
                ),
            ));
        }
        Ok(built)
    }

    /// Hash (hex) of the plan text.
    pub fn hash(&self) -> String {
        scene_hash(&self.text)
    }

    /// Hash (hex) of the base scene text.
    pub fn base_hash(&self) -> String {
        scene_hash(&self.base_text)
    }

    /// Maps unit-cube coordinates to parameter values (rounded where the
    /// scene holds integers).
    pub fn to_params(&self, u: &[f64]) -> Vec<f64> {
        self.spec
            .parameters
            .iter()
            .zip(u)
            .zip(&self.integer)
            .map(|((p, &u), &int)| {
                let x = if p.scale == "log" {
                    (p.min.ln() + u * (p.max.ln() - p.min.ln())).exp()
                } else {
                    p.min + u * (p.max - p.min)
                };
                let x = x.clamp(p.min, p.max);
                if int { x.round() } else { x }
            })
            .collect()
    }

    /// Every run of the plan, in order: sample points (each with
    /// `seeds_per_point` seeds), then the scatter runs.
    pub fn runs(&self) -> Result<Vec<RunPlan>, String> {
        let s = &self.spec.sweep;
        let dim = self.spec.parameters.len();
        let unit = match s.method.as_str() {
            "lhs" => latin_hypercube(s.samples, dim, s.seed),
            _ => sobol_points(s.samples, dim, s.seed)?,
        };
        let mut runs = Vec::new();
        for (p, u) in unit.iter().enumerate() {
            let params = self.to_params(u);
            for r in 0..s.seeds_per_point {
                runs.push((params.clone(), s.scene_seed + r as u64, "sample", p));
            }
        }
        if let Some(sc) = &self.spec.scatter {
            let params = match &sc.point {
                PointSpec::Named(_) => self.to_params(&vec![0.5; dim]),
                PointSpec::Values(v) => v.clone(),
            };
            for r in 0..sc.seeds {
                runs.push((
                    params.clone(),
                    s.scene_seed + r as u64,
                    "scatter",
                    s.samples,
                ));
            }
        }
        Ok(runs
            .into_iter()
            .enumerate()
            .map(|(index, (params, seed, role, point))| RunPlan {
                index,
                id: format!("run-{index:04}"),
                seed,
                params,
                role,
                point,
            })
            .collect())
    }

    /// The overridden scene text of one run.
    pub fn scene_text(&self, run: &RunPlan) -> Result<String, String> {
        let mut ov: Vec<(String, toml::Value)> = self
            .spec
            .fixed
            .iter()
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect();
        for (p, &x) in self.spec.parameters.iter().zip(&run.params) {
            for path in p.path.paths() {
                ov.push((path, toml::Value::Float(x)));
            }
        }
        ov.push(("scene.seed".into(), toml::Value::Integer(run.seed as i64)));
        let name = self.base_path.display().to_string();
        let text = apply_overrides(&self.base_text, &name, &ov)
            .map_err(|e| format!("{} (plan {}, {}): {e}", name, self.file.display(), run.id))?;
        parse_scene(&text, &format!("{} ({})", name, run.id)).map_err(|e| e.to_string())?;
        Ok(text)
    }
}

// ---------------------------------------------------------------- sampling

/// Latin hypercube of `n` points in `[0,1)^dim`: each axis cut into `n`
/// equal strata, every stratum used once per axis, a uniform position
/// inside it; the strata of each axis are a Fisher-Yates permutation. All
/// draws come from `Pcg32(seed, 0x1a7e)` in a fixed order, so the same
/// seed gives the same points.
pub fn latin_hypercube(n: usize, dim: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = Pcg32::new(seed, 0x1a7e);
    let mut pts = vec![vec![0.0; dim]; n];
    for d in 0..dim {
        let mut perm: Vec<usize> = (0..n).collect();
        for i in (1..n).rev() {
            let j = (rng.uniform() * (i + 1) as f64) as usize;
            perm.swap(i, j.min(i));
        }
        for (i, pt) in pts.iter_mut().enumerate() {
            pt[d] = (perm[i] as f64 + rng.uniform()) / n as f64;
        }
    }
    pts
}

/// Largest dimension of the built-in Sobol direction numbers.
pub const SOBOL_MAX_DIM: usize = 10;

/// Primitive polynomials and initial direction numbers of dimensions 2-10:
/// (s, a, m_1..m_s), from S. Joe and F. Y. Kuo, "Constructing Sobol
/// sequences with better two-dimensional projections", SIAM J. Sci.
/// Comput. 30 (2008) 2635-2654, file `new-joe-kuo-6.21201`. Dimension 1 is
/// the van der Corput sequence (all m = 1).
const JOE_KUO: [(u32, u32, &[u32]); SOBOL_MAX_DIM - 1] = [
    (1, 0, &[1]),
    (2, 1, &[1, 3]),
    (3, 1, &[1, 3, 1]),
    (3, 2, &[1, 1, 1]),
    (4, 1, &[1, 1, 3, 3]),
    (4, 4, &[1, 3, 5, 13]),
    (5, 2, &[1, 1, 5, 5, 17]),
    (5, 4, &[1, 1, 5, 5, 5]),
    (5, 7, &[1, 1, 7, 11, 19]),
];

/// Direction numbers V_1..V_32 (scaled by 2^32) of dimension `d` (0-based).
fn sobol_directions(d: usize) -> [u32; 32] {
    let mut v = [0u32; 32];
    if d == 0 {
        for (i, x) in v.iter_mut().enumerate() {
            *x = 1u32 << (31 - i);
        }
        return v;
    }
    let (s, a, m) = JOE_KUO[d - 1];
    let s = s as usize;
    for i in 0..32 {
        if i < s {
            v[i] = m[i] << (31 - i);
        } else {
            let mut x = v[i - s] ^ (v[i - s] >> s);
            for k in 1..s {
                if (a >> (s - 1 - k)) & 1 == 1 {
                    x ^= v[i - k];
                }
            }
            v[i] = x;
        }
    }
    v
}

/// The unscrambled Sobol points 1..=n (the origin, point 0, is skipped) in
/// `[0,1)^dim`, by Gray-code order as in Joe and Kuo's generator.
pub fn sobol_raw(n: usize, dim: usize) -> Result<Vec<Vec<f64>>, String> {
    if dim > SOBOL_MAX_DIM {
        return Err(format!(
            "Sobol points in {dim} dimensions: at most {SOBOL_MAX_DIM} are built in"
        ));
    }
    if n >= (1usize << 32) - 1 {
        return Err(format!("{n} Sobol points: fewer than 2^32 - 1"));
    }
    let dirs: Vec<[u32; 32]> = (0..dim).map(sobol_directions).collect();
    let mut x = vec![0u32; dim];
    let mut pts = Vec::with_capacity(n);
    for i in 0..n {
        // Rightmost zero bit of i (0-based) selects the direction number.
        let c = (!i).trailing_zeros() as usize;
        for d in 0..dim {
            x[d] ^= dirs[d][c];
        }
        pts.push(x.iter().map(|&v| v as f64 / 4_294_967_296.0).collect());
    }
    Ok(pts)
}

/// Sobol points 1..=n with a random digital shift (one 32-bit XOR mask per
/// axis from `Pcg32(seed, 0x50b0)`), which keeps the net's stratification
/// and makes `seed` matter; seed 0 gives the unshifted sequence.
pub fn sobol_points(n: usize, dim: usize, seed: u64) -> Result<Vec<Vec<f64>>, String> {
    let raw = sobol_raw(n, dim)?;
    if seed == 0 {
        return Ok(raw);
    }
    let mut rng = Pcg32::new(seed, 0x50b0);
    let masks: Vec<u32> = (0..dim).map(|_| rng.next_u32()).collect();
    Ok(raw
        .into_iter()
        .map(|p| {
            p.iter()
                .zip(&masks)
                .map(|(&u, &m)| ((u * 4_294_967_296.0) as u32 ^ m) as f64 / 4_294_967_296.0)
                .collect()
        })
        .collect())
}

// ---------------------------------------------------------------- running

/// `--shard i/n`: this process takes runs with `index % n == i` (0-based).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// Parses "i/n" with 0 <= i < n.
    pub fn parse(s: &str) -> Result<Shard, String> {
        let bad = || format!("--shard {s}: expected i/n with 0 <= i < n (e.g. 0/4)");
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count): (usize, usize) = (
            i.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    pub fn takes(&self, run: usize) -> bool {
        run % self.count == self.index
    }
}

/// Events reported to the caller while a sweep runs.
#[derive(Clone, Debug)]
pub enum Event {
    /// Before anything runs: runs of the plan, of this shard, already done.
    Start {
        total: usize,
        in_shard: usize,
        done: usize,
    },
    Started {
        id: String,
        resume: bool,
    },
    Finished {
        id: String,
        wall_s: f64,
        finished: usize,
        pending: usize,
    },
    Failed {
        id: String,
        error: String,
    },
    /// A warm start's prelude of scene seed `seed` is ready (`ran`: it was
    /// run now, in `wall_s`; otherwise kept from before).
    Prelude {
        seed: u64,
        wall_s: f64,
        ran: bool,
    },
}

/// What a sweep did.
#[derive(Clone, Debug, Default)]
pub struct SweepReport {
    pub ran: Vec<String>,
    pub skipped: usize,
    pub failed: Vec<(String, String)>,
    pub wall_s: f64,
}

fn ioe(path: &Path, what: &str, e: impl std::fmt::Display) -> String {
    format!("{}: cannot {what}: {e}", path.display())
}

fn write_json(path: &Path, v: &Json) -> Result<(), String> {
    let bytes = serde_json::to_vec_pretty(v).map_err(|e| ioe(path, "encode JSON", e))?;
    write_atomic(path, &bytes).map_err(|e| e.to_string())
}

fn read_json(path: &Path) -> Result<Json, String> {
    let t = std::fs::read_to_string(path).map_err(|e| ioe(path, "read", e))?;
    serde_json::from_str(&t).map_err(|e| ioe(path, "parse JSON", e))
}

/// The expanded plan written to `DIR/sweep.json`.
pub fn manifest(plan: &Plan, runs: &[RunPlan]) -> Json {
    json!({
        "format": MANIFEST_FORMAT,
        "name": plan.spec.sweep.name,
        "plan": plan.file.display().to_string(),
        "plan_hash": plan.hash(),
        "plan_text": plan.text,
        "runs_hash": runs_hash(plan, runs),
        "base_scene": plan.base_path.display().to_string(),
        "base_scene_hash": plan.base_hash(),
        "base_scene_text": plan.base_text,
        "hoogoven_version": env!("CARGO_PKG_VERSION"),
        "parameters": plan.spec.parameters.iter().map(|p| p.name.clone()).collect::<Vec<_>>(),
        "runs": runs.iter().map(|r| json!({
            "id": r.id, "seed": r.seed, "params": r.params, "role": r.role, "point": r.point,
        })).collect::<Vec<_>>(),
    })
}

/// Hash (hex) of every run's id, seed and overridden scene text: two
/// plans with the same runs_hash make the same runs (they may differ in
/// outputs, units or comments).
pub fn runs_hash(plan: &Plan, runs: &[RunPlan]) -> String {
    let mut all = String::new();
    for r in runs {
        all.push_str(&r.id);
        all.push('\n');
        all.push_str(&r.seed.to_string());
        all.push('\n');
        all.push_str(&plan.scene_text(r).unwrap_or_else(|e| e));
        all.push('\n');
    }
    scene_hash(&all)
}

/// Creates `out` and its manifest, or checks that an existing one makes
/// the same runs (same runs_hash: a plan edited only in its outputs, units
/// or comments continues the sweep, and the manifest takes the new plan).
pub fn prepare(plan: &Plan, out: &Path, runs: &[RunPlan]) -> Result<(), String> {
    std::fs::create_dir_all(out.join("runs"))
        .map_err(|e| ioe(out, "create the sweep folder", e))?;
    let path = out.join("sweep.json");
    let m = manifest(plan, runs);
    if path.exists() {
        let old = read_json(&path)?;
        let same_runs =
            old.get("runs_hash").is_some() && old.get("runs_hash") == m.get("runs_hash");
        for key in ["plan_hash", "base_scene_hash"] {
            if same_runs {
                break;
            }
            if old.get(key) != m.get(key) {
                return Err(format!(
                    "{}: {key} = {}: this folder holds a sweep of another plan or base scene \
                     with other runs (now {}); use a new --out folder",
                    path.display(),
                    old.get(key).unwrap_or(&Json::Null),
                    m[key]
                ));
            }
        }
        // Same plan: keep the file (another shard may be reading it).
        if old == m {
            return Ok(());
        }
    }
    write_json(&path, &m)
}

/// Folder of a run.
pub fn run_dir(out: &Path, id: &str) -> PathBuf {
    out.join("runs").join(id)
}

/// True when the run has its done marker.
pub fn is_done(out: &Path, id: &str) -> bool {
    run_dir(out, id).join("done.json").is_file()
}

/// Refuses two parameters that set the same field of the base scene, in
/// any spelling (`sinks.0.rate`, `sinks[0].rate`, `sinks[name=a].rate`),
/// and a parameter on `scene.seed`, which every run sets to its own seed:
/// the later override would win in the scene while `params.json` and the
/// dataset record both values. `None` when every field has one owner.
///
/// NOTE: the paths are resolved the way they are applied: two paths share
/// a field when, applied in turn with two marker values, the first reads
/// back the second's value.
fn shared_field(
    file: &Path,
    base_text: &str,
    base_name: &str,
    parameters: &[ParameterSpec],
    fixed: &toml::Table,
) -> Option<String> {
    let (first, second) = (1_000_001.0, 1_000_002.0);
    let overwritten = |p: &str, q: &str, q_value: toml::Value| {
        let ov = [
            (p.to_string(), toml::Value::Float(first)),
            (q.to_string(), q_value),
        ];
        let Ok(text) = apply_overrides(base_text, base_name, &ov) else {
            return false;
        };
        match get_value(&text, base_name, p) {
            Ok(toml::Value::Float(x)) => x == second,
            Ok(toml::Value::Integer(i)) => i as f64 == second,
            _ => false,
        }
    };
    for (i, a) in parameters.iter().enumerate() {
        for p in a.path.paths() {
            // A `[fixed]` override is applied before the parameters: on the
            // same field it would be silently replaced.
            for k in fixed.keys() {
                if overwritten(k, &p, toml::Value::Float(second)) {
                    return Some(perr(
                        file,
                        &format!("fixed.\"{k}\""),
                        &k,
                        &format!(
                            "a field no parameter sets: parameters[{i}] ({}) sets it too \
                             (as {p}), and every run would hold the parameter's value, \
                             not the fixed one",
                            a.name
                        ),
                    ));
                }
            }
            if overwritten(&p, "scene.seed", toml::Value::Integer(second as i64)) {
                return Some(perr(
                    file,
                    &format!("parameters[{i}].path"),
                    &p,
                    &format!(
                        "a field other than scene.seed: every run sets it to its own seed \
                         (sweep.scene_seed, seeds_per_point), so no run would have {}'s value",
                        a.name
                    ),
                ));
            }
            for (j, b) in parameters.iter().enumerate().skip(i + 1) {
                for q in b.path.paths() {
                    if overwritten(&p, &q, toml::Value::Float(second)) {
                        let same = if p == q {
                            String::new()
                        } else {
                            format!(" (written {q})")
                        };
                        return Some(perr(
                            file,
                            &format!("parameters[{j}].path"),
                            &q,
                            &format!(
                                "a field no other parameter sets: parameters[{i}] ({}) and \
                                 parameters[{j}] ({}) both set {p}{same}; every run would hold \
                                 only {}'s value there while params.json and the dataset \
                                 record both",
                                a.name, b.name, b.name
                            ),
                        ));
                    }
                }
            }
        }
    }
    None
}

/// The field whose time a swept `path` acts from, when it acts only from
/// then (a warm start may sweep it): `gas.start` for a gas field, the
/// sink's `start` for a field of a sink. `None` for any other field, and
/// for the start and stop times themselves.
fn acts_from(path: &str) -> Option<String> {
    let (owner, field) = path.rsplit_once('.')?;
    if path.starts_with("gas.") {
        return (path != "gas.start").then(|| "gas.start".to_string());
    }
    // "sinks.N" or "sinks[name=X]": a field of one sink.
    let is_sink = owner.strip_prefix("sinks").is_some_and(|rest| {
        (rest.starts_with('[') && rest.ends_with(']'))
            || rest
                .strip_prefix('.')
                .is_some_and(|n| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()))
    });
    (is_sink && field != "start" && field != "stop").then(|| format!("{owner}.start"))
}

/// Folder of the warm-start prelude of scene seed `seed`.
pub fn prelude_dir(out: &Path, seed: u64) -> PathBuf {
    out.join("preludes").join(format!("seed-{seed}"))
}

/// Runs the prelude of scene seed `seed` unless it is already done with
/// the same scene; returns its scene hash, the wall time and whether it ran.
pub fn run_prelude(plan: &Plan, out: &Path, seed: u64) -> Result<(String, f64, bool), String> {
    let dir = prelude_dir(out, seed);
    let text = plan.prelude_text(seed)?;
    let hash = scene_hash(&text);
    // done.json is written last and the folder renamed into place whole, so
    // its scene hash says whether the prelude is this one and complete.
    let is_ready = |d: &Path| {
        read_json(&d.join("done.json"))
            .ok()
            .is_some_and(|j| j.get("scene_hash") == Some(&json!(hash)))
    };
    if is_ready(&dir) {
        return Ok((hash, 0.0, false));
    }
    // Run into a folder of this process's own and rename it into place when
    // done: shards of one sweep may need the same prelude at once, and a
    // killed prelude leaves no half-written folder under the final name.
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos());
    let tmp = out
        .join("preludes")
        .join(format!(".seed-{seed}-{}-{nanos}", std::process::id()));
    std::fs::create_dir_all(&tmp).map_err(|e| ioe(&tmp, "create the prelude folder", e))?;
    let scene_path = tmp.join("scene.toml");
    write_atomic(&scene_path, text.as_bytes()).map_err(|e| e.to_string())?;
    let t0 = Instant::now();
    let built = plan.build_prelude(&text)?;
    let end_step = built.steps;
    let info = SceneInfo {
        name: format!("prelude-seed-{seed}"),
        file: dir.join("scene.toml").display().to_string(),
        hash: hash.clone(),
        seed,
    };
    let opts = RunOptions {
        out: tmp.clone(),
        resume: false,
        also_accept: None,
    };
    run_scene(built, &info, &opts, &mut |_| {}).map_err(|e| format!("prelude seed {seed}: {e}"))?;
    let wall = t0.elapsed().as_secs_f64();
    write_json(
        &tmp.join("done.json"),
        &json!({ "seed": seed, "scene_hash": hash, "end_step": end_step, "wall_time_s": wall }),
    )?;
    if std::fs::rename(&tmp, &dir).is_err() {
        if is_ready(&dir) {
            // Another shard finished the same prelude first: the same bits.
            let _ = std::fs::remove_dir_all(&tmp);
        } else {
            // A prelude of another plan (e.g. another warm_start) is in the way.
            std::fs::remove_dir_all(&dir).map_err(|e| ioe(&dir, "replace the stale prelude", e))?;
            std::fs::rename(&tmp, &dir).map_err(|e| ioe(&dir, "move the prelude into place", e))?;
        }
    }
    Ok((hash, wall, true))
}

/// Copies a prelude's output (checkpoint, series, frames) into a run
/// folder, the checkpoint last, so the run continues from it.
fn copy_prelude(from: &Path, to: &Path) -> Result<(), String> {
    fn walk(
        from: &Path,
        to: &Path,
        top: bool,
        last: &mut Option<(PathBuf, PathBuf)>,
    ) -> Result<(), String> {
        let entries =
            std::fs::read_dir(from).map_err(|e| ioe(from, "read the prelude folder", e))?;
        let mut names: Vec<_> = entries.filter_map(|e| e.ok()).map(|e| e.path()).collect();
        names.sort();
        for src in names {
            let Some(file) = src.file_name() else {
                continue;
            };
            let dst = to.join(file);
            if src.is_dir() {
                std::fs::create_dir_all(&dst).map_err(|e| ioe(&dst, "create", e))?;
                walk(&src, &dst, false, last)?;
                continue;
            }
            let skip = top
                && ["done.json", "scene.toml", "summary.json"]
                    .iter()
                    .any(|n| file == *n);
            if skip {
                continue;
            }
            if top && file == "checkpoint.bin" {
                *last = Some((src, dst));
                continue;
            }
            let bytes = std::fs::read(&src).map_err(|e| ioe(&src, "read", e))?;
            write_atomic(&dst, &bytes).map_err(|e| e.to_string())?;
        }
        Ok(())
    }
    let mut ckpt = None;
    walk(from, to, true, &mut ckpt)?;
    let (src, dst) =
        ckpt.ok_or_else(|| format!("{}: the prelude has no checkpoint.bin", from.display()))?;
    let bytes = std::fs::read(&src).map_err(|e| ioe(&src, "read", e))?;
    write_atomic(&dst, &bytes).map_err(|e| e.to_string())
}

/// How one attempt at a run failed: its own checkpoint did not resume (the
/// run then starts over), or anything else.
enum Failure {
    Resume(String),
    Other(String),
}

impl From<String> for Failure {
    fn from(e: String) -> Self {
        Failure::Other(e)
    }
}

/// Runs one run to its end in its folder (single-threaded), resuming from
/// its checkpoint when an earlier attempt left one with the same scene.
/// With a warm start the run continues from its seed's prelude (run first
/// if needed).
///
/// NOTE: a run that starts over (its scene changed, it left no checkpoint,
/// or its checkpoint does not resume) never writes into a folder holding
/// an earlier attempt's files: by the run-folder rule of `hoogoven run`
/// ([`RunFolder`]) it is written beside it, in `runs/.run-NNNN.new-PID`,
/// and replaces the folder as a whole once its `done.json` is written. A
/// failed or killed rerun leaves the earlier attempt as it was (and is
/// retried by the next sweep).
pub fn run_one(
    plan: &Plan,
    out: &Path,
    run: &RunPlan,
    on_start: &mut dyn FnMut(bool),
) -> Result<f64, String> {
    let dir = run_dir(out, &run.id);
    let text = plan.scene_text(run)?;
    let same_scene = std::fs::read_to_string(dir.join("scene.toml")).is_ok_and(|t| t == text);
    // Resumed from this run's own earlier attempt (not from the prelude).
    let resumed = same_scene && dir.join("checkpoint.bin").is_file();
    let warm = match plan.spec.sweep.warm_start {
        Some(_) => Some(run_prelude(plan, out, run.seed)?.0),
        None => None,
    };
    let params: BTreeMap<String, f64> = plan
        .spec
        .parameters
        .iter()
        .zip(&run.params)
        .map(|(p, &x)| (p.name.clone(), x))
        .collect();
    let params = json!({ "id": run.id, "seed": run.seed, "role": run.role, "point": run.point,
                         "params": params, "plan_hash": plan.hash() });
    on_start(resumed);
    let t0 = Instant::now();
    // The scene is named by its final place, wherever the attempt writes.
    let name = dir.join("scene.toml").display().to_string();
    let base = plan
        .base_path
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default();
    let info = SceneInfo {
        name: run.id.clone(),
        file: name.clone(),
        hash: scene_hash(&text),
        seed: run.seed,
    };
    // One attempt in `into`: from the run's own checkpoint (`own`), else
    // from the start (with a warm start, from the prelude's checkpoint).
    let attempt_in = |into: &Path, own: bool| -> Result<f64, Failure> {
        std::fs::create_dir_all(into).map_err(|e| ioe(into, "create the run folder", e))?;
        if !own {
            write_atomic(&into.join("scene.toml"), text.as_bytes()).map_err(|e| e.to_string())?;
            if warm.is_some() {
                copy_prelude(&prelude_dir(out, run.seed), into)?;
            }
        }
        write_json(&into.join("params.json"), &params)?;
        let spec = parse_scene(&text, &name).map_err(|e| e.to_string())?;
        let built = build_scene_within(spec, &name, &base, Some(1), plan.max_memory)
            .map_err(|e| e.to_string())?;
        let opts = RunOptions {
            out: into.to_path_buf(),
            resume: own || warm.is_some(),
            also_accept: warm.clone(),
        };
        let report = run_scene(built, &info, &opts, &mut |_| {}).map_err(|e| match e {
            hoogoven_fullsim::run::RunError::Resume(m) if own => Failure::Resume(m),
            e => Failure::Other(e.to_string()),
        })?;
        let wall = t0.elapsed().as_secs_f64();
        write_json(
            &into.join("done.json"),
            &json!({ "id": run.id, "scene_hash": info.hash, "wall_time_s": wall,
                     "resumed": resumed, "steps": report.summary.steps,
                     "warm_start_from": warm }),
        )?;
        Ok(wall)
    };
    let attempt = |folder: RunFolder, own: bool| -> Result<f64, Failure> {
        let wall = attempt_in(folder.prepare()?, own).map_err(|f| match f {
            Failure::Other(e) => Failure::Other(folder.failed(e)),
            f => f,
        })?;
        folder.commit()?;
        Ok(wall)
    };
    let afresh = || attempt(RunFolder::choose(&dir, false, true)?, false);
    let wall = if resumed {
        match attempt(RunFolder::InPlace(dir.clone()), true) {
            // The checkpoint does not fit (another version, torn folder):
            // start over, from the prelude with a warm start.
            Err(Failure::Resume(_)) => afresh(),
            r => r,
        }
    } else {
        afresh()
    };
    wall.map_err(|f| match f {
        Failure::Resume(e) | Failure::Other(e) => e,
    })
}

/// Calls `f(k)` for every `k < n` on `jobs` threads (at least one, at most
/// `n`), each thread taking the next `k` as it gets free.
fn parallel_for(n: usize, jobs: usize, f: impl Fn(usize) + Sync) {
    let next = AtomicUsize::new(0);
    std::thread::scope(|s| {
        for _ in 0..jobs.clamp(1, n.max(1)) {
            s.spawn(|| {
                loop {
                    let k = next.fetch_add(1, Ordering::SeqCst);
                    if k >= n {
                        break;
                    }
                    f(k);
                }
            });
        }
    });
}

/// Runs every unfinished run of `shard` with `jobs` parallel workers (one
/// thread each). Failed runs are reported and left without a done marker
/// (the next sweep retries them); the others go on.
pub fn execute(
    plan: &Plan,
    out: &Path,
    jobs: usize,
    shard: Shard,
    events: &(dyn Fn(Event) + Sync),
) -> Result<SweepReport, String> {
    let t0 = Instant::now();
    let runs = plan.runs()?;
    prepare(plan, out, &runs)?;
    let mine: Vec<&RunPlan> = runs.iter().filter(|r| shard.takes(r.index)).collect();
    let pending: Vec<&RunPlan> = mine
        .iter()
        .copied()
        .filter(|r| !is_done(out, &r.id))
        .collect();
    events(Event::Start {
        total: runs.len(),
        in_shard: mine.len(),
        done: mine.len() - pending.len(),
    });
    // A warm start: the preludes the pending runs need, first, in parallel.
    if plan.spec.sweep.warm_start.is_some() {
        let mut seeds: Vec<u64> = pending.iter().map(|r| r.seed).collect();
        seeds.sort_unstable();
        seeds.dedup();
        let error = Mutex::new(None);
        parallel_for(seeds.len(), jobs, |k| {
            let seed = seeds[k];
            match run_prelude(plan, out, seed) {
                Ok((_, wall_s, ran)) => events(Event::Prelude { seed, wall_s, ran }),
                Err(e) => {
                    error.lock().unwrap().get_or_insert(e);
                }
            }
        });
        if let Some(e) = error.into_inner().unwrap() {
            return Err(e);
        }
    }
    let finished = AtomicUsize::new(0);
    let report = Mutex::new(SweepReport {
        skipped: mine.len() - pending.len(),
        ..Default::default()
    });
    parallel_for(pending.len(), jobs, |k| {
        let run = pending[k];
        let mut on_start = |resume| {
            events(Event::Started {
                id: run.id.clone(),
                resume,
            })
        };
        match run_one(plan, out, run, &mut on_start) {
            Ok(wall) => {
                let f = finished.fetch_add(1, Ordering::SeqCst) + 1;
                report.lock().unwrap().ran.push(run.id.clone());
                events(Event::Finished {
                    id: run.id.clone(),
                    wall_s: wall,
                    finished: f,
                    pending: pending.len(),
                });
            }
            Err(e) => {
                report
                    .lock()
                    .unwrap()
                    .failed
                    .push((run.id.clone(), e.clone()));
                events(Event::Failed {
                    id: run.id.clone(),
                    error: e,
                });
            }
        }
    });
    let mut r = report.into_inner().unwrap();
    r.ran.sort();
    r.failed.sort();
    r.wall_s = t0.elapsed().as_secs_f64();
    Ok(r)
}

/// A Slurm job-array script running `tasks` shards of the plan (each held
/// to `max_memory` bytes when given, as the sweep that wrote it).
pub fn slurm_script(
    plan: &Path,
    out: &Path,
    name: &str,
    tasks: usize,
    max_memory: Option<u64>,
) -> String {
    let abs = |p: &Path| {
        std::fs::canonicalize(p)
            .or_else(|_| std::env::current_dir().map(|d| d.join(p)))
            .unwrap_or_else(|_| p.to_path_buf())
    };
    let (plan, out) = (abs(plan), abs(out));
    let q = |p: &Path| format!("'{}'", p.display().to_string().replace('\'', r"'\''"));
    let job: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect();
    format!(
        "#!/bin/bash\n\
         # Slurm job array for the hoogoven sweep {plan_d}: {tasks} tasks, one\n\
         # shard each (every {tasks}-th run), one core per task. Submit with\n\
         #   sbatch THIS_FILE\n\
         # then, when all tasks are done:\n\
         #   hoogoven sweep collect {out_q} --out dataset.json\n\
         # Finished runs are kept: resubmitting continues where tasks stopped.\n\
         #SBATCH --job-name=hoogoven-{job}\n\
         #SBATCH --array=0-{last}\n\
         #SBATCH --ntasks=1\n\
         #SBATCH --cpus-per-task=1\n\
         #SBATCH --output={out_d}/slurm-%A_%a.out\n\
         set -euo pipefail\n\
         HOOGOVEN=\"${{HOOGOVEN:-hoogoven}}\"\n\
         \"$HOOGOVEN\" sweep {plan_q} --out {out_q} --jobs 1 --shard \"${{SLURM_ARRAY_TASK_ID}}/{tasks}\"{limit}\n",
        plan_d = plan.display(),
        out_d = out.display(),
        plan_q = q(&plan),
        out_q = q(&out),
        last = tasks.saturating_sub(1),
        limit = max_memory.map_or(String::new(), |b| format!(" --max-memory {b}")),
    )
}

// ---------------------------------------------------------------- collect

fn finite_or_null(v: &Json) -> Json {
    match v.as_f64() {
        Some(x) if x.is_finite() => json!(x),
        _ => Json::Null,
    }
}

/// The values of one output in one summary, or None when the pointer finds
/// nothing (a warning names it).
fn extract(summary: &Json, o: &OutputSpec, len: usize) -> Option<Json> {
    let v = summary.pointer(&o.pointer)?;
    match (o.kind.as_str(), v) {
        ("scalar", Json::Array(a)) if a.len() == 1 => Some(json!([finite_or_null(&a[0])])),
        ("scalar", Json::Array(_)) => None,
        ("scalar", x) => Some(json!([finite_or_null(x)])),
        (_, Json::Array(a)) if a.len() == len => {
            Some(Json::Array(a.iter().map(finite_or_null).collect()))
        }
        _ => None,
    }
}

/// A number as it reads back from JSON (how `sweep.json` and `params.json`
/// hold it), so a value the plan gives compares with a recorded one.
fn as_recorded(x: f64) -> Json {
    serde_json::to_string(&x)
        .ok()
        .and_then(|t| serde_json::from_str(&t).ok())
        .unwrap_or(Json::Null)
}

/// Checks that a finished run is what the plan and its parameters give, so
/// no hand-edited `sweep.json` or `params.json` reaches a dataset: its
/// entry in `sweep.json` (seed, role, parameters) and its `params.json`
/// equal the plan's run, and the scene hash recorded at run time
/// (`done.json`, `summary.json`) is the hash of the scene the plan gives
/// with those parameters. The error names the run and what differs.
fn verify_run(
    plan: &Plan,
    planned: &BTreeMap<String, RunPlan>,
    mpath: &Path,
    entry: &Json,
    dir: &Path,
    summary: &Json,
    done: &Json,
) -> Result<(), String> {
    let id = entry["id"].as_str().unwrap_or("");
    let refuse = |what: String| {
        Err(format!(
            "{id}: {what}; the run's values cannot go into a dataset (rerun it: remove {} \
             and sweep again)",
            dir.join("done.json").display()
        ))
    };
    let Some(run) = planned.get(id) else {
        return refuse(format!(
            "{}: runs has {id}, which the plan does not make",
            mpath.display()
        ));
    };
    let names = plan.spec.parameters.iter().map(|p| p.name.as_str());
    for (key, want) in [
        ("seed", json!(run.seed)),
        ("role", json!(run.role)),
        ("point", json!(run.point)),
    ] {
        if entry[key] != want {
            return refuse(format!(
                "{}: {id}'s {key} = {}: the plan gives {want}",
                mpath.display(),
                entry[key]
            ));
        }
    }
    let recorded = entry["params"].as_array().cloned().unwrap_or_default();
    if recorded.len() != run.params.len() {
        return refuse(format!(
            "{}: {id}'s params hold {} values: the plan has {} parameters",
            mpath.display(),
            recorded.len(),
            run.params.len()
        ));
    }
    let params_path = dir.join("params.json");
    let params_file = read_json(&params_path)?;
    for ((name, &x), got) in names.zip(&run.params).zip(&recorded) {
        let want = as_recorded(x);
        if *got != want {
            return refuse(format!(
                "{}: {id}'s {name} = {got}: the plan gives {want}, which the run ran with",
                mpath.display()
            ));
        }
        let in_file = &params_file["params"][name];
        if *in_file != want {
            return refuse(format!(
                "{}: params.{name} = {in_file}: the plan and sweep.json give {want}",
                params_path.display()
            ));
        }
    }
    if params_file["seed"] != json!(run.seed) {
        return refuse(format!(
            "{}: seed = {}: the plan and sweep.json give {}",
            params_path.display(),
            params_file["seed"],
            run.seed
        ));
    }
    let text = plan.scene_text(run)?;
    let want = json!(scene_hash(&text));
    if done["scene_hash"] != want {
        // Say which swept field the scene that ran held otherwise.
        let ran = std::fs::read_to_string(dir.join("scene.toml")).unwrap_or_default();
        let name = dir.join("scene.toml").display().to_string();
        let field = plan
            .spec
            .parameters
            .iter()
            .zip(&run.params)
            .flat_map(|(p, &x)| p.path.paths().into_iter().map(move |q| (p, q, x)))
            .find_map(|(p, q, x)| {
                let held = get_value(&ran, &name, &q).ok()?;
                let held_x = held.as_float().or(held.as_integer().map(|i| i as f64))?;
                (held_x != x).then(|| {
                    format!(
                        " (its scene.toml holds {q} = {held} where the plan gives {} = {x})",
                        p.name
                    )
                })
            })
            .unwrap_or_default();
        return refuse(format!(
            "{}: scene_hash = {}: the plan with this run's parameters gives a scene of hash \
             {want}{field}",
            dir.join("done.json").display(),
            done["scene_hash"]
        ));
    }
    if summary["scene_hash"] != want {
        return refuse(format!(
            "{}: scene_hash = {}: the plan with this run's parameters gives {want}",
            dir.join("summary.json").display(),
            summary["scene_hash"]
        ));
    }
    Ok(())
}

/// Reads every finished run of the sweep in `out` (with `samples_only`,
/// not the scatter runs) and returns the dataset (`hoogoven-dataset/1`) and
/// warnings (runs unfinished, observables missing).
pub fn collect(out: &Path, samples_only: bool) -> Result<(Json, Vec<String>), String> {
    let mpath = out.join("sweep.json");
    let m = read_json(&mpath).map_err(|e| format!("{e} (is {} a sweep folder?)", out.display()))?;
    if m["format"] != MANIFEST_FORMAT {
        return Err(format!(
            "{}: format = {}: expected \"{MANIFEST_FORMAT}\"",
            mpath.display(),
            m["format"]
        ));
    }
    let plan_file = PathBuf::from(m["plan"].as_str().unwrap_or(""));
    let plan_text = m["plan_text"]
        .as_str()
        .ok_or_else(|| format!("{}: plan_text missing", mpath.display()))?;
    let spec: PlanFile = toml::from_str(plan_text)
        .map_err(|e| format!("{}: plan_text: {}", mpath.display(), e.message()))?;
    let recorded = Plan::recorded(&mpath, &m, &plan_file, plan_text, &spec)?;
    let planned: BTreeMap<String, RunPlan> = recorded
        .runs()?
        .into_iter()
        .map(|r| (r.id.clone(), r))
        .collect();
    let mut warnings = Vec::new();
    let runs = m["runs"].as_array().cloned().unwrap_or_default();
    let mut summaries = Vec::new();
    for r in &runs {
        let id = r["id"].as_str().unwrap_or("").to_string();
        if samples_only && r["role"] == "scatter" {
            continue;
        }
        if !is_done(out, &id) {
            warnings.push(format!("{id}: not finished (no done.json); left out"));
            continue;
        }
        let dir = run_dir(out, &id);
        let s = read_json(&dir.join("summary.json"))?;
        let done = read_json(&dir.join("done.json"))?;
        verify_run(&recorded, &planned, &mpath, r, &dir, &s, &done)?;
        summaries.push((r.clone(), s, done));
    }
    // Profile coordinates: given, or read from the first finished run.
    let mut outputs = Vec::new();
    let mut lens = Vec::new();
    for o in &spec.outputs {
        let coords: Vec<f64> = match (&o.coords, &o.coords_pointer) {
            (Some(c), _) => c.clone(),
            (None, Some(p)) => match summaries.first() {
                Some((_, s, _)) => s
                    .pointer(p)
                    .and_then(|v| v.as_array())
                    .map(|a| a.iter().filter_map(|x| x.as_f64()).collect())
                    .ok_or_else(|| {
                        format!(
                            "output {}: coords_pointer {p} finds no number array in summary.json",
                            o.name
                        )
                    })?,
                None => Vec::new(),
            },
            (None, None) => Vec::new(),
        };
        lens.push(if o.kind == "scalar" { 1 } else { coords.len() });
        outputs.push(json!({
            "name": o.name, "group": o.group, "kind": o.kind,
            "coords": coords, "units": o.units,
            "lower": o.lower, "upper": o.upper, "constraint": o.constraint,
            "transform": o.transform,
        }));
    }
    let mut data_runs = Vec::new();
    for (r, s, done) in &summaries {
        let id = r["id"].as_str().unwrap_or("");
        let mut values = serde_json::Map::new();
        for (o, &len) in spec.outputs.iter().zip(&lens) {
            let v = extract(s, o, len).unwrap_or_else(|| {
                warnings.push(format!(
                    "{id}: output {} ({}) missing or of the wrong length in summary.json; null",
                    o.name, o.pointer
                ));
                Json::Null
            });
            values.insert(o.name.clone(), v);
        }
        let wall = s
            .pointer("/wall_time/total")
            .cloned()
            .or_else(|| done.get("wall_time_s").cloned())
            .unwrap_or(Json::Null);
        data_runs.push(json!({
            "id": id, "seed": r["seed"], "params": r["params"],
            "values": values, "wall_time_s": wall,
        }));
    }
    let dataset = json!({
        "format": DATASET_FORMAT,
        "provenance": {
            "base_scene": m["base_scene"], "base_scene_hash": m["base_scene_hash"],
            "plan": plan_file.display().to_string(), "plan_hash": m["plan_hash"],
            "hoogoven_version": m["hoogoven_version"], "created": "",
        },
        "parameters": spec.parameters.iter().map(|p| json!({
            "name": p.name, "min": p.min, "max": p.max, "units": p.units, "role": p.role,
            "scale": p.scale,
        })).collect::<Vec<_>>(),
        "outputs": outputs,
        "runs": data_runs,
    });
    Ok((dataset, warnings))
}

/// Writes `dataset` to `path` atomically.
pub fn write_dataset(path: &Path, dataset: &Json) -> Result<(), String> {
    if let Some(d) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(d).map_err(|e| ioe(d, "create the folder", e))?;
    }
    write_json(path, dataset)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sobol_starts_like_joe_kuo() {
        // Joe & Kuo's generator, dimensions 1-2, points 1-5.
        let p = sobol_raw(5, 2).unwrap();
        let want = [
            [0.5, 0.5],
            [0.75, 0.25],
            [0.25, 0.75],
            [0.375, 0.375],
            [0.875, 0.875],
        ];
        for (a, b) in p.iter().zip(want) {
            assert_eq!(a.as_slice(), b.as_slice());
        }
    }

    #[test]
    fn sobol_is_stratified_in_every_dimension() {
        // Points 0..2^k - 1 of a Sobol sequence put one point in each of the
        // 2^k intervals of every axis; with the origin skipped, points
        // 1..=2^k - 1 miss exactly the interval of the origin.
        let n = 63;
        let p = sobol_raw(n, SOBOL_MAX_DIM).unwrap();
        for d in 0..SOBOL_MAX_DIM {
            let mut hit = vec![0; 64];
            for x in &p {
                hit[(x[d] * 64.0) as usize] += 1;
            }
            assert_eq!(hit[0], 0, "dim {d}");
            assert!(hit[1..].iter().all(|&h| h == 1), "dim {d}: {hit:?}");
        }
        // 2D projections of the first 4 dimensions: 16 points of 1..=16 fall
        // in a 4x4 grid with at most 2 in a cell (t-value small).
        let p = sobol_raw(16, 4).unwrap();
        for a in 0..4 {
            for b in (a + 1)..4 {
                let mut cells = [0; 16];
                for x in &p {
                    cells[(x[a] * 4.0) as usize * 4 + (x[b] * 4.0) as usize] += 1;
                }
                assert!(cells.iter().all(|&c| c <= 2), "dims {a},{b}: {cells:?}");
            }
        }
    }

    #[test]
    fn latin_hypercube_uses_each_stratum_once_and_repeats_by_seed() {
        let n = 17;
        let p = latin_hypercube(n, 5, 42);
        for d in 0..5 {
            let mut s: Vec<usize> = p.iter().map(|x| (x[d] * n as f64) as usize).collect();
            s.sort();
            assert_eq!(s, (0..n).collect::<Vec<_>>(), "dim {d}");
        }
        assert_eq!(p, latin_hypercube(n, 5, 42));
        assert_ne!(p, latin_hypercube(n, 5, 43));
    }

    #[test]
    fn shards_partition_the_runs() {
        let s = Shard::parse("2/3").unwrap();
        assert_eq!((s.index, s.count), (2, 3));
        for bad in ["3/3", "1", "a/2", "0/0", "-1/2"] {
            assert!(Shard::parse(bad).is_err(), "{bad}");
        }
        let shards: Vec<Shard> = (0..3).map(|i| Shard { index: i, count: 3 }).collect();
        for r in 0..20 {
            assert_eq!(shards.iter().filter(|s| s.takes(r)).count(), 1);
        }
    }
}

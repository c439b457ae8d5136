//! Training datasets of the surrogate: the `hoogoven-dataset/1` JSON format
//! written by `hoogoven sweep collect` and read by `hoogoven fit` (std,
//! feature `fit`).
//!
//! Owns: the serde types of the format, their validation (every error names
//! the field, the value and what would be valid), the dataset hash used as
//! provenance, and the per-group snapshot matrices the fit starts from.
//! Must not: fit anything, or silently repair data (runs with missing values
//! are dropped *with a warning* that names them).

use std::collections::BTreeMap;
use std::fmt;
use std::string::{String, ToString};
use std::vec::Vec;
use std::{format, vec};

use serde::{Deserialize, Serialize};

/// The format tag every dataset file carries.
pub const DATASET_FORMAT: &str = "hoogoven-dataset/1";

/// A whole dataset: parameters, outputs and one entry per simulation run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Dataset {
    /// Always [`DATASET_FORMAT`].
    pub format: String,
    /// Where the data came from.
    #[serde(default)]
    pub provenance: Provenance,
    /// The swept parameters, in the order of every run's `params`.
    pub parameters: Vec<Parameter>,
    /// The observables, each in an output group (one surrogate per group).
    pub outputs: Vec<Output>,
    /// One entry per finished run.
    pub runs: Vec<Run>,
}

/// Provenance of a dataset (copied into the model file).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Provenance {
    /// Path of the sweep's base scene.
    #[serde(default)]
    pub base_scene: String,
    /// Hash (hex) of the base scene file.
    #[serde(default)]
    pub base_scene_hash: String,
    /// Path of the sweep plan.
    #[serde(default)]
    pub plan: String,
    /// Hash (hex) of the plan file.
    #[serde(default)]
    pub plan_hash: String,
    /// Version of hoogoven that ran the sweep.
    #[serde(default)]
    pub hoogoven_version: String,
    /// ISO 8601 time of collection, or empty.
    #[serde(default)]
    pub created: String,
}

/// What a parameter means to the constraints.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Role {
    /// No special meaning.
    #[default]
    #[serde(rename = "")]
    None,
    /// The blast rate: outputs constrained `monotone_in_blast_rate` must not
    /// decrease as it grows.
    #[serde(rename = "blast_rate")]
    BlastRate,
}

/// One swept parameter and its range (the training box).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Parameter {
    /// Name used by `hoogoven query name=value`.
    pub name: String,
    /// Lower end of the sweep range [units].
    pub min: f64,
    /// Upper end of the sweep range [units].
    pub max: f64,
    /// Units, for people (e.g. "m3/s").
    #[serde(default)]
    pub units: String,
    /// "" or "blast_rate".
    #[serde(default)]
    pub role: Role,
    /// The fit's coordinate: "linear" (default) or "log" (`ln x`, for a
    /// parameter outputs follow as a power law; needs min > 0).
    #[serde(default, skip_serializing_if = "Scale::is_linear")]
    pub scale: Scale,
}

/// How the fit maps a parameter onto its coordinate in [-1, 1].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Scale {
    /// Linear in the value.
    #[default]
    Linear,
    /// Linear in the logarithm of the value.
    Log,
}

impl Scale {
    /// True for [`Scale::Linear`] (the default, left out of the JSON).
    pub fn is_linear(&self) -> bool {
        *self == Scale::Linear
    }
}

/// What the fit approximates of an output's values.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Transform {
    /// The values themselves.
    #[default]
    None,
    /// Their logarithm (strictly positive outputs that scale as a power law
    /// of the parameters, such as a pressure drop): the surrogate is
    /// positive everywhere and its error relative.
    Log,
}

impl Transform {
    /// True for [`Transform::None`] (the default, left out of the JSON).
    pub fn is_none(&self) -> bool {
        *self == Transform::None
    }
}

/// Scalar (one value) or profile (one value per coordinate).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Kind {
    /// One value, `coords` empty.
    Scalar,
    /// One value per entry of `coords` (e.g. a radial profile).
    Profile,
}

/// Physics the fitted surrogate must respect over the whole training box.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Constraint {
    /// No constraint beyond `lower`/`upper`.
    #[default]
    None,
    /// Every value >= 0 (e.g. descent speeds).
    Nonnegative,
    /// The profile's values are shares: each >= 0, summing to one.
    Share,
    /// Non-decreasing in the parameter whose role is "blast_rate".
    MonotoneInBlastRate,
}

/// One observable.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Output {
    /// Unique name (key of every run's `values`).
    pub name: String,
    /// Output group: one surrogate (POD basis) per group.
    pub group: String,
    /// "scalar" or "profile".
    pub kind: Kind,
    /// Coordinates of a profile's values (e.g. radius [m]); empty for a scalar.
    #[serde(default)]
    pub coords: Vec<f64>,
    /// Units, for people.
    #[serde(default)]
    pub units: String,
    /// Physical lower bound, or null.
    #[serde(default)]
    pub lower: Option<f64>,
    /// Physical upper bound, or null.
    #[serde(default)]
    pub upper: Option<f64>,
    /// "none", "nonnegative", "share" or "monotone_in_blast_rate".
    #[serde(default)]
    pub constraint: Constraint,
    /// "none" (default) or "log": fit `ln y` (every value must be > 0).
    #[serde(default, skip_serializing_if = "Transform::is_none")]
    pub transform: Transform,
}

impl Output {
    /// Number of values this output has in a run (1 for a scalar).
    pub fn len(&self) -> usize {
        match self.kind {
            Kind::Scalar => 1,
            Kind::Profile => self.coords.len(),
        }
    }

    /// True when the output has no values (an empty profile; refused by
    /// validation).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// One simulation run: its parameters and observed values.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Run {
    /// Run identifier (e.g. "run-0000").
    pub id: String,
    /// Seed of the run.
    #[serde(default)]
    pub seed: u64,
    /// Parameter values, in the order of `parameters` [their units].
    pub params: Vec<f64>,
    /// Values per output name; null (whole array or one entry) for a
    /// missing/NaN observable.
    pub values: BTreeMap<String, Option<Vec<Option<f64>>>>,
    /// Wall time of the run [s], or null.
    #[serde(default)]
    pub wall_time_s: Option<f64>,
}

/// A dataset that could not be read, naming where and what.
#[derive(Clone, Debug, PartialEq)]
pub struct DatasetError {
    /// File (or "<string>") the dataset came from.
    pub file: String,
    /// Field path, e.g. `parameters[1].max`.
    pub field: String,
    /// What is wrong and what would be valid.
    pub message: String,
}

impl fmt::Display for DatasetError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.field.is_empty() {
            write!(f, "{}: {}", self.file, self.message)
        } else {
            write!(f, "{}: {}: {}", self.file, self.field, self.message)
        }
    }
}

impl std::error::Error for DatasetError {}

/// The snapshots of one output group, ready for fitting: one row per usable
/// run, the group's outputs' values side by side.
#[derive(Clone, Debug, PartialEq)]
pub struct GroupData {
    /// Group name.
    pub name: String,
    /// Indices into `Dataset::outputs` of the group's outputs, in file order.
    pub outputs: Vec<usize>,
    /// Offset of each output's first value in a row.
    pub offsets: Vec<usize>,
    /// Number of values in a row.
    pub n_values: usize,
    /// Indices into `Dataset::runs` of the runs kept.
    pub runs: Vec<usize>,
    /// Parameters of the kept runs (rows) [parameter units].
    pub params: Vec<Vec<f64>>,
    /// Values of the kept runs (rows) [output units].
    pub values: Vec<Vec<f64>>,
    /// One line per dropped run: its id and the missing value.
    pub warnings: Vec<String>,
}

impl Dataset {
    /// Parses and validates a dataset from JSON text; `file` names it in
    /// errors.
    pub fn from_json_in(text: &str, file: &str) -> Result<Dataset, DatasetError> {
        let dataset: Dataset = serde_json::from_str(text).map_err(|e| DatasetError {
            file: file.to_string(),
            field: String::new(),
            message: format!("not a {DATASET_FORMAT} JSON file: {e}"),
        })?;
        dataset.validate(file)?;
        Ok(dataset)
    }

    /// Parses and validates a dataset from JSON text.
    pub fn from_json(text: &str) -> Result<Dataset, DatasetError> {
        Self::from_json_in(text, "<string>")
    }

    /// Reads, parses and validates a dataset file.
    pub fn from_path(path: &std::path::Path) -> Result<Dataset, DatasetError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| DatasetError {
            file: file.clone(),
            field: String::new(),
            message: format!("cannot read: {e}"),
        })?;
        Self::from_json_in(&text, &file)
    }

    /// Pretty JSON of the dataset.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a dataset always serialises")
    }

    /// Hash of the dataset's content: FNV-1a 64 of its compact JSON, as
    /// `fnv1a64:<16 hex digits>` (the same for the same data, whatever the
    /// file's layout).
    pub fn content_hash(&self) -> String {
        let compact = serde_json::to_string(self).expect("a dataset always serialises");
        format!("fnv1a64:{:016x}", fnv1a64(compact.as_bytes()))
    }

    /// Checks everything the fit relies on; the first problem found is
    /// returned.
    pub fn validate(&self, file: &str) -> Result<(), DatasetError> {
        let err = |field: String, message: String| DatasetError {
            file: file.to_string(),
            field,
            message,
        };
        if self.format != DATASET_FORMAT {
            return Err(err(
                "format".into(),
                format!("is {:?}; expected {DATASET_FORMAT:?}", self.format),
            ));
        }
        if self.parameters.is_empty() {
            return Err(err(
                "parameters".into(),
                "is empty; a dataset needs at least one parameter".into(),
            ));
        }
        let mut blast = 0;
        for (i, p) in self.parameters.iter().enumerate() {
            if p.name.is_empty() || p.name.contains(['=', ' ']) {
                return Err(err(
                    format!("parameters[{i}].name"),
                    format!(
                        "is {:?}; a name must be non-empty without '=' or spaces",
                        p.name
                    ),
                ));
            }
            if self.parameters[..i].iter().any(|q| q.name == p.name) {
                return Err(err(
                    format!("parameters[{i}].name"),
                    format!("{:?} appears twice", p.name),
                ));
            }
            if !(p.min.is_finite() && p.max.is_finite() && p.min < p.max) {
                return Err(err(
                    format!("parameters[{i}]"),
                    format!(
                        "range min = {}, max = {}; need finite min < max",
                        p.min, p.max
                    ),
                ));
            }
            if p.scale == Scale::Log && !(p.min > 0.0) {
                return Err(err(
                    format!("parameters[{i}].min"),
                    format!("is {}; scale \"log\" needs min > 0", p.min),
                ));
            }
            if p.role == Role::BlastRate {
                blast += 1;
            }
        }
        if blast > 1 {
            return Err(err(
                "parameters".into(),
                format!("{blast} parameters have role \"blast_rate\"; at most one may"),
            ));
        }
        if self.outputs.is_empty() {
            return Err(err(
                "outputs".into(),
                "is empty; a dataset needs at least one output".into(),
            ));
        }
        for (i, o) in self.outputs.iter().enumerate() {
            let f = |name: &str| format!("outputs[{i}].{name}");
            if o.name.is_empty() {
                return Err(err(f("name"), "is empty".into()));
            }
            if self.outputs[..i].iter().any(|q| q.name == o.name) {
                return Err(err(f("name"), format!("{:?} appears twice", o.name)));
            }
            if o.group.is_empty() {
                return Err(err(
                    f("group"),
                    "is empty; name the output group (e.g. \"descent\")".into(),
                ));
            }
            match o.kind {
                Kind::Scalar if !o.coords.is_empty() => {
                    return Err(err(
                        f("coords"),
                        format!("has {} entries; a scalar has none", o.coords.len()),
                    ));
                }
                Kind::Profile if o.coords.is_empty() => {
                    return Err(err(
                        f("coords"),
                        "is empty; a profile needs at least one coordinate".into(),
                    ));
                }
                _ => {}
            }
            if o.coords.iter().any(|c| !c.is_finite()) {
                return Err(err(f("coords"), "holds a non-finite value".into()));
            }
            for (b, name) in [(o.lower, "lower"), (o.upper, "upper")] {
                if let Some(v) = b {
                    if !v.is_finite() {
                        return Err(err(f(name), format!("is {v}; give a finite bound or null")));
                    }
                }
            }
            if let (Some(lo), Some(hi)) = (o.lower, o.upper) {
                if lo > hi {
                    return Err(err(f("lower"), format!("{lo} is above upper = {hi}")));
                }
            }
            if o.constraint == Constraint::Share && o.kind != Kind::Profile {
                return Err(err(
                    f("constraint"),
                    "\"share\" needs kind \"profile\" (shares across coords)".into(),
                ));
            }
            if o.transform == Transform::Log {
                if o.constraint == Constraint::Share {
                    return Err(err(
                        f("transform"),
                        "\"log\" cannot hold shares summing to one; use \"none\"".into(),
                    ));
                }
                if let Some(hi) = o.upper.filter(|&h| h <= 0.0) {
                    return Err(err(
                        f("upper"),
                        format!(
                            "is {hi}; transform \"log\" needs positive values below a positive bound"
                        ),
                    ));
                }
                for r in &self.runs {
                    let bad = r
                        .values
                        .get(&o.name)
                        .and_then(|v| v.as_ref())
                        .and_then(|v| v.iter().flatten().find(|&&x| !(x > 0.0)));
                    if let Some(x) = bad {
                        return Err(err(
                            f("transform"),
                            format!(
                                "is \"log\" but run {:?} has {} = {x}; every value must be > 0",
                                r.id, o.name
                            ),
                        ));
                    }
                }
            }
            if o.constraint == Constraint::MonotoneInBlastRate && blast == 0 {
                return Err(err(
                    f("constraint"),
                    "\"monotone_in_blast_rate\" needs a parameter with role \"blast_rate\"".into(),
                ));
            }
        }
        for (i, r) in self.runs.iter().enumerate() {
            if r.params.len() != self.parameters.len() {
                return Err(err(
                    format!("runs[{i}].params"),
                    format!(
                        "run {:?} has {} values; expected {} (one per parameter)",
                        r.id,
                        r.params.len(),
                        self.parameters.len()
                    ),
                ));
            }
            if let Some(j) = r.params.iter().position(|v| !v.is_finite()) {
                return Err(err(
                    format!("runs[{i}].params[{j}]"),
                    format!("is {}; must be finite", r.params[j]),
                ));
            }
            for key in r.values.keys() {
                if !self.outputs.iter().any(|o| &o.name == key) {
                    return Err(err(
                        format!("runs[{i}].values.{key}"),
                        format!(
                            "run {:?} has a value for an output not listed under outputs",
                            r.id
                        ),
                    ));
                }
            }
            for o in &self.outputs {
                if let Some(Some(v)) = r.values.get(&o.name) {
                    if v.len() != o.len() {
                        return Err(err(
                            format!("runs[{i}].values.{}", o.name),
                            format!(
                                "run {:?} has {} values; expected {}",
                                r.id,
                                v.len(),
                                o.len()
                            ),
                        ));
                    }
                }
            }
        }
        Ok(())
    }

    /// Names of the output groups, in order of first appearance.
    pub fn group_names(&self) -> Vec<String> {
        let mut names: Vec<String> = Vec::new();
        for o in &self.outputs {
            if !names.contains(&o.group) {
                names.push(o.group.clone());
            }
        }
        names
    }

    /// The snapshot matrix of one group. A run with a missing (null or
    /// non-finite) value in this group is dropped, with a warning.
    pub fn group_data(&self, group: &str) -> GroupData {
        let outputs: Vec<usize> = (0..self.outputs.len())
            .filter(|&i| self.outputs[i].group == group)
            .collect();
        let mut offsets = vec![];
        let mut n_values = 0;
        for &o in &outputs {
            offsets.push(n_values);
            n_values += self.outputs[o].len();
        }
        let mut data = GroupData {
            name: group.to_string(),
            outputs,
            offsets,
            n_values,
            runs: vec![],
            params: vec![],
            values: vec![],
            warnings: vec![],
        };
        'runs: for (ri, run) in self.runs.iter().enumerate() {
            let mut row = Vec::with_capacity(n_values);
            for &o in &data.outputs {
                let out = &self.outputs[o];
                let Some(Some(vals)) = run.values.get(&out.name) else {
                    data.warnings.push(format!(
                        "run {:?} dropped from group {group:?}: {} missing",
                        run.id, out.name
                    ));
                    continue 'runs;
                };
                for (k, v) in vals.iter().enumerate() {
                    match v {
                        Some(x) if x.is_finite() => row.push(*x),
                        _ => {
                            data.warnings.push(format!(
                                "run {:?} dropped from group {group:?}: {}[{k}] missing",
                                run.id, out.name
                            ));
                            continue 'runs;
                        }
                    }
                }
            }
            data.runs.push(ri);
            data.params.push(run.params.clone());
            data.values.push(row);
        }
        data
    }
}

/// FNV-1a, 64 bits.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

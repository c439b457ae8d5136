//! std helpers around the model: reading and writing model files by path,
//! and the JSON views of a model (for people and provenance) and of an answer.
//!
//! Owns: the file-path wrappers (errors name the file), JSON shapes, the
//! strict JSON reading of requests (a key twice is an error) and the short
//! form of numbers in messages.
//! Must not: evaluate anything itself (answers come from `Model::query`).

use std::fmt;
use std::format;
use std::path::Path;
use std::string::{String, ToString};
use std::vec;
use std::vec::Vec;

use serde_json::{Map, Value, json};

use crate::model::{Answer, Model};

/// The model file's bytes.
pub fn model_to_bytes(model: &Model) -> Result<Vec<u8>, crate::FileError> {
    let n = model.encoded_len()?;
    let mut buf = vec![0u8; n];
    let written = model.write_to(&mut buf)?;
    buf.truncate(written);
    Ok(buf)
}

/// Reads a model file; the error names the file.
pub fn read_model(path: &Path) -> Result<Model, String> {
    let bytes = std::fs::read(path)
        .map_err(|e| format!("{}: cannot read the model file: {e}", path.display()))?;
    Model::from_bytes(&bytes).map_err(|e| format!("{}: {e}", path.display()))
}

/// Writes a model file; the error names the file.
pub fn write_model(model: &Model, path: &Path) -> Result<(), String> {
    let bytes = model_to_bytes(model).map_err(|e| format!("{}: {e}", path.display()))?;
    std::fs::write(path, bytes)
        .map_err(|e| format!("{}: cannot write the model file: {e}", path.display()))
}

/// `x` for a message: as Rust prints it when that is short, in exponent
/// form (`1e308`, `2.5e-9`) when it is very large or very small (plain
/// `{}` prints 1e308 as 309 digits).
pub fn fmt_number(x: f64) -> String {
    let a = x.abs();
    if a == 0.0 || !a.is_finite() || (1e-5..1e16).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// A JSON value read strictly: an object with a key twice is an error
/// naming the key (serde_json's `Value` keeps the last one silently).
struct StrictValue(Value);

impl<'de> serde::Deserialize<'de> for StrictValue {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(StrictVisitor)
    }
}

struct StrictVisitor;

impl<'de> serde::de::Visitor<'de> for StrictVisitor {
    type Value = StrictValue;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a JSON value")
    }
    fn visit_bool<E>(self, v: bool) -> Result<StrictValue, E> {
        Ok(StrictValue(Value::Bool(v)))
    }
    fn visit_i64<E>(self, v: i64) -> Result<StrictValue, E> {
        Ok(StrictValue(Value::from(v)))
    }
    fn visit_u64<E>(self, v: u64) -> Result<StrictValue, E> {
        Ok(StrictValue(Value::from(v)))
    }
    fn visit_f64<E>(self, v: f64) -> Result<StrictValue, E> {
        Ok(StrictValue(Value::from(v)))
    }
    fn visit_str<E>(self, v: &str) -> Result<StrictValue, E> {
        Ok(StrictValue(Value::String(v.to_string())))
    }
    fn visit_string<E>(self, v: String) -> Result<StrictValue, E> {
        Ok(StrictValue(Value::String(v)))
    }
    fn visit_unit<E>(self) -> Result<StrictValue, E> {
        Ok(StrictValue(Value::Null))
    }
    fn visit_none<E>(self) -> Result<StrictValue, E> {
        Ok(StrictValue(Value::Null))
    }
    fn visit_some<D: serde::Deserializer<'de>>(self, d: D) -> Result<StrictValue, D::Error> {
        serde::Deserialize::deserialize(d)
    }
    fn visit_seq<A: serde::de::SeqAccess<'de>>(self, mut seq: A) -> Result<StrictValue, A::Error> {
        let mut items = Vec::new();
        while let Some(StrictValue(v)) = seq.next_element()? {
            items.push(v);
        }
        Ok(StrictValue(Value::Array(items)))
    }
    fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> Result<StrictValue, A::Error> {
        let mut out = Map::new();
        while let Some(key) = map.next_key::<String>()? {
            if out.contains_key(&key) {
                return Err(serde::de::Error::custom(format!(
                    "duplicate key {key:?}: each key may appear once"
                )));
            }
            let StrictValue(v) = map.next_value()?;
            out.insert(key, v);
        }
        Ok(StrictValue(Value::Object(out)))
    }
}

/// Reads JSON from `bytes`, refusing an object with a key twice (the error
/// names the key, line and column).
pub fn parse_json_strict(bytes: &[u8]) -> Result<Value, serde_json::Error> {
    let mut de = serde_json::Deserializer::from_slice(bytes);
    let StrictValue(v) = serde::Deserialize::deserialize(&mut de)?;
    de.end()?;
    Ok(v)
}

fn bound(x: f64) -> Value {
    if x.is_nan() { Value::Null } else { json!(x) }
}

/// A JSON description of a model: parameters with the training box, groups
/// with their outputs, constraints, bounds and held-out RMSE, provenance.
pub fn model_summary_json(model: &Model) -> Value {
    let params: Vec<Value> = model
        .params
        .iter()
        .map(|p| {
            json!({
                "name": p.name.as_str(), "units": p.units.as_str(), "min": p.min, "max": p.max,
                "role": if p.blast_rate { "blast_rate" } else { "" },
                "scale": if p.log { "log" } else { "linear" },
            })
        })
        .collect();
    let groups: Vec<Value> = model
        .groups
        .iter()
        .map(|g| {
            let outputs: Vec<Value> = g
                .outputs
                .iter()
                .map(|o| {
                    let r = &g.rmse[o.offset..o.offset + o.len];
                    let mut v = json!({
                        "name": o.name.as_str(), "units": o.units.as_str(),
                        "kind": if o.profile { "profile" } else { "scalar" },
                        "len": o.len, "constraint": o.constraint.as_str(),
                        "lower": bound(o.lower), "upper": bound(o.upper),
                        "transform": if o.log { "log" } else { "none" },
                    });
                    // Fitted in ln y: the held-out RMSE is of ln y, relative.
                    let key = if o.log {
                        "heldout_relative_rmse"
                    } else {
                        "heldout_rmse"
                    };
                    v[key] = json!(r);
                    v
                })
                .collect();
            let basis = match g.terms.kind {
                crate::terms::TermKind::Legendre => format!("legendre degree {}", g.terms.degree),
                crate::terms::TermKind::Gaussian => {
                    format!(
                        "gaussian rbf, {} centres, width {}",
                        g.terms.n_terms - 1 - g.terms.n_params,
                        g.terms.width
                    )
                }
            };
            json!({
                "name": g.name.as_str(), "n_values": g.n_values, "rank": g.rank,
                "basis": basis, "n_terms": g.terms.n_terms, "ridge": g.ridge, "outputs": outputs,
            })
        })
        .collect();
    let p = &model.provenance;
    json!({
        "format": "hoogoven-model/1",
        "parameters": params,
        "groups": groups,
        "provenance": {
            "dataset_hash": p.dataset_hash.as_str(), "base_scene": p.base_scene.as_str(),
            "base_scene_hash": p.base_scene_hash.as_str(), "plan": p.plan.as_str(),
            "plan_hash": p.plan_hash.as_str(), "hoogoven_version": p.hoogoven_version.as_str(),
            "n_runs": p.n_runs,
        },
    })
}

/// The JSON of an answer: every output's value (a number for a scalar, an
/// array for a profile) with its held-out RMSE, and the out-of-box flags.
pub fn answer_json(model: &Model, params: &[f64], answer: &Answer) -> Value {
    let mut outputs = Map::new();
    let mut base = 0;
    for g in &model.groups {
        for o in &g.outputs {
            let v = &answer.values()[base + o.offset..base + o.offset + o.len];
            let e = &answer.errors()[base + o.offset..base + o.offset + o.len];
            let entry = if o.profile {
                json!({"group": g.name.as_str(), "units": o.units.as_str(), "values": v, "errors": e})
            } else {
                json!({"group": g.name.as_str(), "units": o.units.as_str(), "value": v[0], "error": e[0]})
            };
            outputs.insert(o.name.to_string(), entry);
        }
        base += g.n_values;
    }
    let mut query = Map::new();
    let mut out_of_box = Map::new();
    for (i, p) in model.params.iter().enumerate() {
        query.insert(p.name.to_string(), json!(params[i]));
        if answer.out_of_box[i] > 0.0 {
            out_of_box.insert(p.name.to_string(), json!(answer.out_of_box[i]));
        }
    }
    let note = if answer.inside() {
        Value::Null
    } else {
        json!(
            "outside the training box: values are those at the nearest point of the box; \
               out_of_box gives how far out, in box widths"
        )
    };
    json!({
        "query": query,
        "inside_box": answer.inside(),
        "out_of_box": out_of_box,
        "max_out_of_box": answer.max_out_of_box(),
        "note": note,
        "outputs": outputs,
    })
}

/// What the model takes, for error messages: `name [min, max] units, ...`.
pub fn describe_params(model: &Model) -> String {
    model
        .params
        .iter()
        .map(|p| {
            format!(
                "{} [{}, {}] {}",
                p.name,
                fmt_number(p.min),
                fmt_number(p.max),
                p.units
            )
            .trim_end()
            .to_string()
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// Parameter values from `(name, value)` pairs: every parameter exactly once;
/// unknown, repeated, missing or non-finite ones are errors naming them.
pub fn params_from_pairs(model: &Model, pairs: &[(String, f64)]) -> Result<Vec<f64>, String> {
    let mut vals: Vec<Option<f64>> = vec![None; model.params.len()];
    for (name, v) in pairs {
        let Some(i) = model.param_index(name) else {
            return Err(format!(
                "unknown parameter {name:?}; the model takes: {}",
                describe_params(model)
            ));
        };
        if vals[i].is_some() {
            return Err(format!("parameter {name:?} given twice"));
        }
        if !v.is_finite() {
            return Err(format!("parameter {name:?} = {v}: must be a finite number"));
        }
        vals[i] = Some(*v);
    }
    let missing: Vec<&str> = model
        .params
        .iter()
        .zip(&vals)
        .filter(|(_, v)| v.is_none())
        .map(|(p, _)| p.name.as_str())
        .collect();
    if !missing.is_empty() {
        return Err(format!(
            "missing parameter(s): {}; the model takes: {}",
            missing.join(", "),
            describe_params(model)
        ));
    }
    Ok(vals.into_iter().map(|v| v.unwrap_or(f64::NAN)).collect())
}

/// Parameter values from `name=value` arguments.
pub fn params_from_assignments(model: &Model, args: &[String]) -> Result<Vec<f64>, String> {
    let mut pairs = vec![];
    for a in args {
        let Some((name, value)) = a.split_once('=') else {
            return Err(format!(
                "{a:?}: expected name=value, e.g. {}=...",
                model.params[0].name
            ));
        };
        let v: f64 = value
            .trim()
            .parse()
            .map_err(|_| format!("{name}={value:?}: not a number"))?;
        pairs.push((name.trim().to_string(), v));
    }
    params_from_pairs(model, &pairs)
}

/// Parameter values from a JSON object `{"params": {"name": value, ...}}`
/// (or the inner object alone).
pub fn params_from_json(model: &Model, body: &Value) -> Result<Vec<f64>, String> {
    let obj = match body.get("params") {
        Some(p) => p,
        None => body,
    };
    let Some(map) = obj.as_object() else {
        return Err("expected a JSON object {\"params\": {\"name\": number, ...}}".to_string());
    };
    let mut pairs = vec![];
    for (k, v) in map {
        let Some(x) = v.as_f64() else {
            return Err(format!("parameter {k:?} = {v}: must be a number"));
        };
        pairs.push((k.clone(), x));
    }
    params_from_pairs(model, &pairs)
}

//! Scene overrides: set fields of a scene's TOML text by path before it is
//! parsed (sweeps and studies vary a base scene this way).
//!
//! Owns: the path syntax (`sinks.0.rate`, `materials[name=pellet].density`,
//! `charging.layers.1.zones.0.count`, `walls[1].points`), walking a TOML
//! document along it, the type rules of a replacement and the errors that
//! name the path. Must not: validate the physics of the result (the scene
//! parser and builder do that on the returned text) or add fields a base
//! scene does not have (a mistyped path is an error here, not a silent new
//! key).
//!
//! Path syntax: segments separated by `.`; a segment is a key, a decimal
//! array index, or a key followed by selectors in brackets: `[N]` (index)
//! or `[field=value]` (the one element of an array of tables whose `field`
//! equals `value`, compared as a string or an integer).
//!
//! Type rules: the new value must have the kind of the old one. An integer
//! is accepted where a float stands; a float with an integral value is
//! accepted where an integer stands (sweeps sample floats); anything else
//! is an error naming both kinds.

use super::SceneError;
use toml::{Table, Value};

/// One step along a path.
#[derive(Clone, Debug, PartialEq)]
enum Step {
    Key(String),
    Index(usize),
    Select { field: String, value: String },
}

/// Splits `path` into steps; `file` names the error's source.
fn parse_path(path: &str, file: &str) -> Result<Vec<Step>, SceneError> {
    let bad = |why: &str| {
        SceneError::invalid(
            file,
            format!("override {path}"),
            path,
            format!("a path like `sinks.0.rate` or `materials[name=pellet].density` ({why})"),
        )
    };
    if path.trim().is_empty() {
        return Err(bad("the path is empty"));
    }
    let mut steps = Vec::new();
    // Split on '.' outside brackets.
    let mut segments = Vec::new();
    let mut depth = 0usize;
    let mut start = 0usize;
    for (i, c) in path.char_indices() {
        match c {
            '[' => depth += 1,
            ']' => {
                if depth == 0 {
                    return Err(bad("a `]` without its `[`"));
                }
                depth -= 1
            }
            '.' if depth == 0 => {
                segments.push(&path[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    if depth != 0 {
        return Err(bad("a `[` without its `]`"));
    }
    segments.push(&path[start..]);
    for seg in segments {
        if seg.is_empty() {
            return Err(bad("an empty segment"));
        }
        let (head, mut rest) = match seg.find('[') {
            Some(p) => (&seg[..p], &seg[p..]),
            None => (seg, ""),
        };
        if !head.is_empty() {
            if head.bytes().all(|b| b.is_ascii_digit()) {
                let n = head.parse().map_err(|_| bad("an index too large"))?;
                steps.push(Step::Index(n));
            } else {
                steps.push(Step::Key(head.to_string()));
            }
        }
        while !rest.is_empty() {
            let close = rest.find(']').ok_or_else(|| bad("a `[` without its `]`"))?;
            if !rest.starts_with('[') {
                return Err(bad("text between selectors"));
            }
            let inner = rest[1..close].trim();
            if let Some((f, v)) = inner.split_once('=') {
                let (f, v) = (f.trim(), v.trim().trim_matches('"'));
                if f.is_empty() || v.is_empty() {
                    return Err(bad("a selector `[field=value]` with an empty side"));
                }
                steps.push(Step::Select {
                    field: f.to_string(),
                    value: v.to_string(),
                });
            } else {
                let n = inner
                    .parse()
                    .map_err(|_| bad("a selector that is neither `[N]` nor `[field=value]`"))?;
                steps.push(Step::Index(n));
            }
            rest = &rest[close + 1..];
        }
    }
    Ok(steps)
}

fn kind(v: &Value) -> &'static str {
    match v {
        Value::String(_) => "a string",
        Value::Integer(_) => "an integer",
        Value::Float(_) => "a float",
        Value::Boolean(_) => "a boolean",
        Value::Datetime(_) => "a date-time",
        Value::Array(_) => "an array",
        Value::Table(_) => "a table",
    }
}

fn keys_of(t: &Table) -> String {
    let k: Vec<&str> = t.keys().map(String::as_str).collect();
    if k.is_empty() {
        "(none)".into()
    } else {
        k.join(", ")
    }
}

fn matches(v: &Value, want: &str) -> bool {
    match v {
        Value::String(s) => s == want,
        Value::Integer(i) => want.parse::<i64>() == Ok(*i),
        _ => false,
    }
}

/// Walks `steps` from `root` and returns the value they end on.
fn walk<'a>(
    root: &'a mut Table,
    steps: &[Step],
    path: &str,
    file: &str,
) -> Result<&'a mut Value, SceneError> {
    let missing = |at: &str, expected: String| {
        SceneError::invalid(file, format!("override {path}"), at, expected)
    };
    let Some((Step::Key(first), rest)) = steps.split_first() else {
        return Err(missing(
            path,
            "a path starting with a top-level key (e.g. `sinks`, `materials`)".into(),
        ));
    };
    if !root.contains_key(first.as_str()) {
        let keys = keys_of(root);
        return Err(missing(
            first,
            format!("a top-level key of the base scene (it has: {keys})"),
        ));
    }
    let mut cur: &'a mut Value = root.get_mut(first.as_str()).expect("key checked above");
    let mut here = first.clone();
    for step in rest {
        cur = match step {
            Step::Key(k) => match cur {
                Value::Table(t) => {
                    if !t.contains_key(k.as_str()) {
                        let keys = keys_of(t);
                        return Err(missing(
                            &format!("{here}.{k}"),
                            format!(
                                "does not exist in the base scene; `{here}` has: {keys} \
                                 (an override may only change a field the base scene sets)"
                            ),
                        ));
                    }
                    here = format!("{here}.{k}");
                    t.get_mut(k.as_str()).expect("key checked above")
                }
                other => {
                    return Err(missing(
                        &format!("{here}.{k}"),
                        format!("`{here}` is {}, not a table with keys", kind(other)),
                    ));
                }
            },
            Step::Index(i) => match cur {
                Value::Array(a) => {
                    let n = a.len();
                    if *i >= n {
                        return Err(missing(
                            &format!("{here}.{i}"),
                            format!("an index below {n} (`{here}` has {n} elements)"),
                        ));
                    }
                    here = format!("{here}.{i}");
                    &mut a[*i]
                }
                other => {
                    return Err(missing(
                        &format!("{here}.{i}"),
                        format!("`{here}` is {}, not an array", kind(other)),
                    ));
                }
            },
            Step::Select { field, value } => match cur {
                Value::Array(a) => {
                    let hits: Vec<usize> = (0..a.len())
                        .filter(|&j| {
                            a[j].as_table()
                                .and_then(|t| t.get(field.as_str()))
                                .is_some_and(|v| matches(v, value))
                        })
                        .collect();
                    let at = format!("{here}[{field}={value}]");
                    match hits.as_slice() {
                        [j] => {
                            here = at;
                            &mut a[*j]
                        }
                        [] => {
                            let names: Vec<String> = a
                                .iter()
                                .filter_map(|e| e.as_table()?.get(field.as_str()))
                                .map(|v| match v {
                                    Value::String(s) => s.clone(),
                                    o => o.to_string(),
                                })
                                .collect();
                            return Err(missing(
                                &at,
                                format!(
                                    "an element of `{here}` whose {field} is one of: {}",
                                    if names.is_empty() {
                                        "(no element has this field)".into()
                                    } else {
                                        names.join(", ")
                                    }
                                ),
                            ));
                        }
                        many => {
                            return Err(missing(
                                &at,
                                format!(
                                    "a selector matching one element; {} elements of `{here}` \
                                     match (indices {:?}): use an index",
                                    many.len(),
                                    many
                                ),
                            ));
                        }
                    }
                }
                other => {
                    return Err(missing(
                        &format!("{here}[{field}={value}]"),
                        format!("`{here}` is {}, not an array of tables", kind(other)),
                    ));
                }
            },
        };
    }
    Ok(cur)
}

/// The replacement for `old`, converted by the type rules, or why not.
fn convert(old: &Value, new: &Value) -> Result<Value, String> {
    match (old, new) {
        (Value::Float(_), Value::Integer(i)) => Ok(Value::Float(*i as f64)),
        (Value::Integer(_), Value::Float(f)) => {
            if f.is_finite() && f.fract() == 0.0 && f.abs() < 9.0e15 {
                Ok(Value::Integer(*f as i64))
            } else {
                Err(format!(
                    "an integer (the base scene has one here); {f} is not integral \
                     (round it, e.g. a sweep parameter with `integer = true`)"
                ))
            }
        }
        (Value::Float(_), Value::Float(f)) if !f.is_finite() => Err("a finite number".to_string()),
        (a, b) if std::mem::discriminant(a) == std::mem::discriminant(b) => Ok(new.clone()),
        (a, b) => Err(format!(
            "{} (the base scene has {} here), not {}",
            kind(a),
            kind(a),
            kind(b)
        )),
    }
}

fn parse_table(text: &str, file: &str) -> Result<Table, SceneError> {
    toml::from_str::<Table>(text).map_err(|e| SceneError::parse(file, text, &e))
}

/// Returns the value at `path` in the scene `text` (a copy), or an error
/// naming the path (e.g. to learn whether a swept field is an integer).
pub fn get_value(text: &str, file: &str, path: &str) -> Result<Value, SceneError> {
    let mut table = parse_table(text, file)?;
    let steps = parse_path(path, file)?;
    walk(&mut table, &steps, path, file).map(|v| v.clone())
}

/// Applies `overrides` (path, new value) in order to the scene `text` (read
/// from `file`, named in errors) and returns the new TOML text. Every path
/// must exist in the base scene; the new value must have the old one's kind
/// (see the module header for the integer/float rules). Comments of the
/// base scene are not kept.
pub fn apply_overrides(
    text: &str,
    file: &str,
    overrides: &[(String, Value)],
) -> Result<String, SceneError> {
    let mut table = parse_table(text, file)?;
    for (path, value) in overrides {
        let steps = parse_path(path, file)?;
        let slot = walk(&mut table, &steps, path, file)?;
        let new = convert(slot, value).map_err(|expected| {
            SceneError::invalid(file, format!("override {path}"), value, expected)
        })?;
        *slot = new;
    }
    toml::to_string(&table).map_err(|e| {
        SceneError::invalid(
            file,
            "overrides",
            "(the overridden scene)",
            format!("a scene TOML can write back: {e}"),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_split_into_steps() {
        let s = parse_path("materials[name=pellet].density", "f").unwrap();
        assert_eq!(
            s,
            vec![
                Step::Key("materials".into()),
                Step::Select {
                    field: "name".into(),
                    value: "pellet".into()
                },
                Step::Key("density".into())
            ]
        );
        let s = parse_path("charging.layers.1.zones[0].count", "f").unwrap();
        assert_eq!(
            s,
            vec![
                Step::Key("charging".into()),
                Step::Key("layers".into()),
                Step::Index(1),
                Step::Key("zones".into()),
                Step::Index(0),
                Step::Key("count".into())
            ]
        );
        assert!(parse_path("a..b", "f").is_err());
        assert!(parse_path("a[0", "f").is_err());
        assert!(parse_path("a]", "f").is_err());
        assert!(parse_path("a[x]", "f").is_err());
    }
}

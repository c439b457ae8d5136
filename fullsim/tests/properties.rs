//! Property tests of the scene reader (issue 24): a valid scene with one
//! leaf value replaced by a generated bad one (a wrong kind, a negative, a
//! zero, a huge or non-finite number, an empty string or array) is either
//! accepted or refused with an error that names the field; it never
//! panics, and a scene that builds also steps. A checkpoint with bytes
//! flipped is refused or loaded, never a panic, and the file is left as it
//! was.
//!
//! Bounded: 256 scenes and 64 checkpoints per run (a few seconds).

use hoogoven_fullsim::io::{load_checkpoint, save_checkpoint};
use hoogoven_fullsim::scene::{build_scene, parse_scene};
use proptest::prelude::*;
use std::path::Path;

/// A small scene touching most sections: materials, interactions,
/// templates (a sphere and a clump), walls, inserts, output.
const BASE: &str = r#"
gravity = [0, 0, -9.81]
[scene]
name = "props"
seed = 3
[run]
steps = 20
impact_speed = 1.0
threads = 1
[contact]
rolling = "epsd"
[[materials]]
name = "glass"
density = 2500
shear_modulus = 1e7
poisson = 0.25
[[interactions]]
between = ["*", "*"]
restitution = 0.5
static_friction = 0.5
rolling_friction = 0.05
[[templates]]
name = "bead"
material = "glass"
diameter = 0.02
[[templates]]
name = "pair"
material = "glass"
shape = "clump"
spheres = [[0, 0, 0, 0.008], [0.008, 0, 0, 0.008]]
[[walls]]
name = "bin"
kind = "box"
material = "glass"
min = [-0.1, -0.1, 0.0]
max = [0.1, 0.1, 0.4]
open = ["+z"]
[[insert]]
template = "bead"
method = "lattice"
count = 12
min = [-0.09, -0.09, 0.01]
max = [0.09, 0.09, 0.2]
[[insert]]
template = "pair"
method = "random"
count = 3
min = [-0.09, -0.09, 0.2]
max = [0.09, 0.09, 0.35]
[output]
series_every = 0.0
particles_every = 0.0
"#;

/// Every leaf of a TOML tree: its path (keys and indices) and last key.
fn leaves(v: &toml::Value, path: &mut Vec<String>, out: &mut Vec<(Vec<String>, String)>) {
    match v {
        toml::Value::Table(t) => {
            for (k, x) in t {
                path.push(k.clone());
                leaves(x, path, out);
                path.pop();
            }
        }
        toml::Value::Array(a) if a.iter().any(|x| x.is_table() || x.is_array()) => {
            for (i, x) in a.iter().enumerate() {
                path.push(i.to_string());
                leaves(x, path, out);
                path.pop();
            }
        }
        _ => {
            let key = path
                .iter()
                .rev()
                .find(|p| p.parse::<usize>().is_err())
                .cloned()
                .unwrap_or_default();
            out.push((path.clone(), key));
        }
    }
}

fn set(v: &mut toml::Value, path: &[String], x: toml::Value) {
    match (v, path.split_first()) {
        (v, None) => *v = x,
        (toml::Value::Table(t), Some((k, rest))) => set(t.get_mut(k).unwrap(), rest, x),
        (toml::Value::Array(a), Some((i, rest))) => {
            set(&mut a[i.parse::<usize>().unwrap()], rest, x)
        }
        _ => unreachable!("paths come from the tree"),
    }
}

fn bad_value() -> impl Strategy<Value = toml::Value> {
    prop_oneof![
        Just(toml::Value::Float(-1.0)),
        Just(toml::Value::Float(0.0)),
        Just(toml::Value::Float(1e308)),
        Just(toml::Value::Float(-1e308)),
        Just(toml::Value::Float(1e-308)),
        Just(toml::Value::Float(f64::NAN)),
        Just(toml::Value::Float(f64::INFINITY)),
        Just(toml::Value::Integer(-1)),
        Just(toml::Value::Integer(0)),
        Just(toml::Value::Integer(i64::MAX)),
        Just(toml::Value::String(String::new())),
        Just(toml::Value::String("bogus".into())),
        Just(toml::Value::Boolean(true)),
        Just(toml::Value::Array(Vec::new())),
        Just(toml::Value::Array(vec![toml::Value::Float(f64::NAN); 3])),
    ]
}

fn base_leaves() -> (toml::Value, Vec<(Vec<String>, String)>) {
    let v: toml::Value = toml::from_str(BASE).unwrap();
    let mut out = Vec::new();
    leaves(&v, &mut Vec::new(), &mut out);
    (v, out)
}

/// The path as serde names it: `materials[0].density`.
fn serde_path(path: &[String]) -> String {
    let mut out = String::new();
    for p in path {
        if p.parse::<usize>().is_ok() {
            out.push_str(&format!("[{p}]"));
        } else {
            if !out.is_empty() {
                out.push('.');
            }
            out.push_str(p);
        }
    }
    out
}

/// Builds and steps `text`; Err(message) on refusal, Err("panicked") never
/// expected.
fn outcome(text: &str) -> Result<Result<(), String>, ()> {
    std::panic::catch_unwind(|| {
        let spec = parse_scene(text, "props.toml").map_err(|e| e.to_string())?;
        let mut b =
            build_scene(spec, "props.toml", Path::new("."), Some(1)).map_err(|e| e.to_string())?;
        b.sim.run_steps(20).map_err(|e| format!("{e:?}"))?;
        Ok::<_, String>(())
    })
    .map_err(|_| ())
}

/// A scene field is named: `section.key` or `section[i].key` (or
/// `section[i]` for a whole entry).
fn names_a_field(e: &str) -> bool {
    let b = e.as_bytes();
    (1..b.len()).any(|i| {
        (b[i] == b'.' || b[i] == b'[') && b[i - 1].is_ascii_alphabetic() && {
            let j = i + 1;
            j < b.len() && (b[j].is_ascii_alphabetic() || b[j].is_ascii_digit())
        }
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, failure_persistence: None, ..ProptestConfig::default() })]

    /// Any bad value: no panic, and a refusal says where in the scene
    /// (the field, or the field it breaks: an oversized diameter is
    /// refused at the insert region that cannot hold one particle).
    #[test]
    fn a_bad_scene_value_is_refused_naming_a_field_or_runs(pick in any::<prop::sample::Index>(), x in bad_value()) {
        let (mut v, all) = base_leaves();
        let (path, _) = all[pick.index(all.len())].clone();
        set(&mut v, &path, x.clone());
        let text = toml::to_string(&v).unwrap();
        let at = serde_path(&path);
        let r = outcome(&text).map_err(|_| TestCaseError::fail(format!("panicked with {at} = {x}")))?;
        if let Err(e) = r {
            prop_assert!(names_a_field(&e), "{at} = {x}: the error names no field: {e}");
        }
    }

    /// A value of the wrong kind (text or a flag where a number is read, a
    /// number where text is) is refused naming exactly its field.
    #[test]
    fn a_value_of_the_wrong_kind_is_refused_naming_its_field(
        pick in any::<prop::sample::Index>(),
        as_text in any::<bool>(),
    ) {
        let (mut v, all) = base_leaves();
        let numbers: Vec<_> = all
            .iter()
            .filter(|(p, _)| {
                let mut x = &v;
                for k in p {
                    x = match x {
                        toml::Value::Table(t) => &t[k.as_str()],
                        toml::Value::Array(a) => &a[k.parse::<usize>().unwrap()],
                        _ => unreachable!(),
                    };
                }
                x.is_float() || x.is_integer()
            })
            .cloned()
            .collect();
        let (path, _) = numbers[pick.index(numbers.len())].clone();
        let x = if as_text { toml::Value::String("bogus".into()) } else { toml::Value::Boolean(true) };
        set(&mut v, &path, x.clone());
        let text = toml::to_string(&v).unwrap();
        let at = serde_path(&path);
        let r = outcome(&text).map_err(|_| TestCaseError::fail(format!("panicked with {at} = {x}")))?;
        let e = r.err().unwrap_or_default();
        prop_assert!(e.contains(&at), "{at} = {x}: the error does not name {at}: {e:?}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn a_damaged_checkpoint_is_refused_or_loaded_and_left_as_it_was(
        flips in prop::collection::vec((any::<prop::sample::Index>(), 1u8..=255), 1..4),
        cut in prop::option::of(any::<prop::sample::Index>()),
    ) {
        let build = || {
            let spec = parse_scene(BASE, "props.toml").unwrap();
            build_scene(spec, "props.toml", Path::new("."), Some(1)).unwrap()
        };
        let dir = std::env::temp_dir().join(format!("hoogoven-props-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("c.bin");
        let mut a = build();
        a.sim.run_steps(10).unwrap();
        save_checkpoint(&file, &a.sim, "props").unwrap();
        let mut bytes = std::fs::read(&file).unwrap();
        for (i, x) in &flips {
            let k = i.index(bytes.len());
            bytes[k] ^= x;
        }
        if let Some(c) = cut {
            bytes.truncate(c.index(bytes.len()));
        }
        std::fs::write(&file, &bytes).unwrap();
        let mut b = build();
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            load_checkpoint(&file, &mut b.sim, "props")
        }));
        let after = std::fs::read(&file).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
        prop_assert!(r.is_ok(), "loading a damaged checkpoint panicked");
        prop_assert!(after == bytes, "loading changed the checkpoint file");
    }
}

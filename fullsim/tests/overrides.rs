//! Scene overrides (`scene::overrides`): a path sets exactly the field it
//! names in a real scene, the result still parses as a scene, and every bad
//! path or value is an error that names the path.
//!
//! Must not: run a simulation (parsing and building only).

use hoogoven_fullsim::scene::overrides::{apply_overrides, get_value};
use hoogoven_fullsim::scene::{SceneError, parse_scene};
use toml::Value;

const CASE_III: &str = include_str!("../../scenes/reduced/case-iii-ebf-slot.toml");
const FILE: &str = "case-iii-ebf-slot.toml";

fn ov(pairs: &[(&str, Value)]) -> Vec<(String, Value)> {
    pairs
        .iter()
        .map(|(p, v)| (p.to_string(), v.clone()))
        .collect()
}

fn err_of(pairs: &[(&str, Value)]) -> SceneError {
    apply_overrides(CASE_III, FILE, &ov(pairs)).expect_err("the override must be refused")
}

#[test]
fn overrides_set_the_named_fields_and_nothing_else() {
    let text = apply_overrides(
        CASE_III,
        FILE,
        &ov(&[
            ("sinks.0.rate", Value::Float(0.0017)),
            ("sinks[name=raceway-right].rate", Value::Float(0.0009)),
            ("materials[name=pellet].density", Value::Float(4200.0)),
            ("charging.layers.1.zones.0.count", Value::Float(95.0)),
            ("charging.layers[0].zones[0].r_min", Value::Float(0.3)),
            ("interactions.2.static_friction", Value::Float(0.41)),
            ("scene.seed", Value::Integer(17)),
            // An integer where the base has a float is taken as that float.
            ("run.end_time", Value::Integer(12)),
        ]),
    )
    .unwrap();
    let before = parse_scene(CASE_III, FILE).unwrap();
    let after = parse_scene(&text, FILE).unwrap();
    assert_eq!(after.sinks[0].rate, Some(0.0017));
    assert_eq!(after.sinks[1].rate, Some(0.0009));
    let pellet = after.materials.iter().find(|m| m.name == "pellet").unwrap();
    assert_eq!(pellet.density, 4200.0);
    let coke = after.materials.iter().find(|m| m.name == "coke").unwrap();
    assert_eq!(coke.density, 1000.0, "only the selected material changes");
    let ch = after.charging.as_ref().unwrap();
    assert_eq!(ch.layers[1].zones[0].count, 95);
    assert_eq!(ch.layers[0].zones[0].r_min, 0.3);
    assert_eq!(
        ch.layers[0].zones[0].count,
        before.charging.as_ref().unwrap().layers[0].zones[0].count
    );
    assert_eq!(after.interactions[2].static_friction, 0.41);
    assert_eq!(after.interactions[0].static_friction, 0.5);
    assert_eq!(after.scene.seed, 17);
    assert_eq!(after.run.end_time, Some(12.0));
    // Untouched fields survive the round trip.
    assert_eq!(after.walls.len(), before.walls.len());
    assert_eq!(after.insert[0].count, before.insert[0].count);
    assert_eq!(after.observe.as_ref().unwrap().nr, 10);
}

#[test]
fn no_overrides_give_the_same_scene_back() {
    let text = apply_overrides(CASE_III, FILE, &[]).unwrap();
    let a = format!("{:?}", parse_scene(CASE_III, FILE).unwrap());
    let b = format!("{:?}", parse_scene(&text, FILE).unwrap());
    assert_eq!(a, b);
}

#[test]
fn get_value_reads_what_apply_writes() {
    let v = get_value(CASE_III, FILE, "charging.layers.0.zones.0.count").unwrap();
    assert_eq!(v, Value::Integer(120));
    let text = apply_overrides(
        CASE_III,
        FILE,
        &ov(&[("templates[name=pellet].diameter", Value::Float(0.035))]),
    )
    .unwrap();
    assert_eq!(
        get_value(&text, FILE, "templates[name=pellet].diameter").unwrap(),
        Value::Float(0.035)
    );
}

#[test]
fn a_path_that_does_not_exist_is_named_in_the_error() {
    let cases: &[(&str, &str)] = &[
        ("sinks.0.rat", "sinks.0.rat"),
        ("sinks.5.rate", "sinks.5"),
        ("materials[name=iron].density", "materials[name=iron]"),
        ("gas.inlet_velocity", "gas"),
        (
            "charging.layers.1.zones.0.cnt",
            "charging.layers.1.zones.0.cnt",
        ),
        ("run.end_time.x", "run.end_time.x"),
        ("scene.seed.0", "scene.seed.0"),
    ];
    for (path, at) in cases {
        let e = err_of(&[(path, Value::Float(1.0))]);
        let msg = e.to_string();
        assert!(msg.contains(FILE), "{path}: {msg}");
        assert!(
            msg.contains(&format!("override {path}")),
            "the error names the whole path {path}: {msg}"
        );
        assert!(
            msg.contains(at),
            "the error names where it broke ({at}): {msg}"
        );
        assert_eq!(e.field(), Some(format!("override {path}").as_str()));
    }
    // What exists is listed.
    let msg = err_of(&[("sinks.0.rat", Value::Float(1.0))]).to_string();
    assert!(msg.contains("rate"), "{msg}");
    let msg = err_of(&[("materials[name=iron].density", Value::Float(1.0))]).to_string();
    assert!(msg.contains("pellet") && msg.contains("coke"), "{msg}");
    let msg = err_of(&[("sinks.5.rate", Value::Float(1.0))]).to_string();
    assert!(msg.contains("2 elements"), "{msg}");
}

#[test]
fn a_value_of_the_wrong_kind_is_refused() {
    let msg = err_of(&[("sinks.0.rate", Value::String("fast".into()))]).to_string();
    assert!(
        msg.contains("override sinks.0.rate") && msg.contains("a float"),
        "{msg}"
    );
    let msg = err_of(&[("charging.layers.0.zones.0.count", Value::Float(95.5))]).to_string();
    assert!(msg.contains("95.5") && msg.contains("integer"), "{msg}");
    let msg = err_of(&[("sinks.0.rate", Value::Float(f64::NAN))]).to_string();
    assert!(msg.contains("finite"), "{msg}");
    // A selector on a field that is not a string or integer matches nothing.
    let msg = err_of(&[(
        "interactions[restitution=x].static_friction",
        Value::Float(0.1),
    )])
    .to_string();
    assert!(msg.contains("interactions[restitution=x]"), "{msg}");
}

#[test]
fn an_ambiguous_selector_is_refused() {
    // Both raceway sinks share reason = "raceway".
    let msg = err_of(&[("sinks[reason=raceway].rate", Value::Float(0.001))]).to_string();
    assert!(msg.contains("2 elements"), "{msg}");
}

#[test]
fn a_malformed_path_or_scene_is_an_error() {
    for p in [
        "",
        "sinks..rate",
        "sinks[0.rate",
        "sinks[zero].rate",
        "0.rate",
    ] {
        let e = err_of(&[(p, Value::Float(1.0))]);
        assert!(e.to_string().contains(FILE), "{p}: {e}");
    }
    let e = apply_overrides("[scene\nname = 1", "broken.toml", &[]).unwrap_err();
    assert!(matches!(e, SceneError::Parse { .. }), "{e}");
    assert!(e.to_string().starts_with("broken.toml:"), "{e}");
}

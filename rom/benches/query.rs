//! Criterion benchmark of one surrogate query: the example dataset
//! (`tests/data`, 2 parameters, 4 groups, 10 values) fitted, then
//! `Model::query_into` inside and outside the box, the shipped blast model
//! (`models/ebf-blast.hgm`, logarithmic coordinates), and a model at full
//! capacity-like size (8 parameters, rank 8, 45 terms, 64 values).
//!
//! Run: `cargo bench -p hoogoven-rom --features fit --bench query`.

use criterion::{Criterion, criterion_group, criterion_main};
use hoogoven_rom::dataset::Dataset;
use hoogoven_rom::fit::{FitOptions, fit_dataset};
use hoogoven_rom::model::{Answer, Group, Model, Name, OutputConstraint, OutputInfo, ParamInfo};
use hoogoven_rom::terms::Terms;
use std::hint::black_box;

fn example_model() -> Model {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/example-dataset.json");
    let ds = Dataset::from_path(&path).expect("example dataset");
    fit_dataset(&ds, &FitOptions::default()).expect("example fit")
}

/// 8 parameters, one group of 64 values, rank 8, Legendre degree 2 (45
/// terms), coefficients arbitrary but fixed.
fn large_model() -> Model {
    let terms = Terms::legendre(8, 2).expect("45 terms fit");
    let mut g = Group::empty(terms.clone());
    g.n_values = 64;
    g.rank = 8;
    for k in 0..8 {
        for v in 0..64 {
            g.basis[k][v] = ((k * 64 + v) as f64 * 0.37).sin() / 8.0;
        }
        for j in 0..terms.n_terms {
            g.coef[k][j] = ((k * 45 + j) as f64 * 0.11).cos();
        }
    }
    let mut name = Name::new();
    let _ = name.push_str("p");
    let _ = g.outputs.push(OutputInfo {
        name: name.clone(),
        units: Name::new(),
        profile: true,
        offset: 0,
        len: 64,
        constraint: OutputConstraint::None,
        lower: f64::NAN,
        upper: f64::NAN,
        log: false,
    });
    let mut m = Model {
        params: heapless::Vec::new(),
        groups: heapless::Vec::new(),
        provenance: Default::default(),
    };
    for i in 0..8 {
        let mut n = Name::new();
        let _ = n.push_str(&format!("x{i}"));
        let _ = m.params.push(ParamInfo {
            name: n,
            units: Name::new(),
            min: 0.0,
            max: 1.0,
            blast_rate: false,
            log: false,
        });
    }
    let _ = m.groups.push(g);
    m
}

fn bench_query(c: &mut Criterion) {
    let m = example_model();
    let mut a = Answer::EMPTY;
    c.bench_function("query example model (2 params, 4 groups, 10 values)", |b| {
        b.iter(|| m.query_into(black_box(&[0.0015, 3.0]), &mut a))
    });
    c.bench_function("query example model outside the box", |b| {
        b.iter(|| m.query_into(black_box(&[0.0025, 1.0]), &mut a))
    });
    // The shipped blast model: 3 log-scaled parameters, the pressure drop
    // fitted as ln y (ln and exp in every query).
    let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/ebf-blast.hgm");
    let bytes = std::fs::read(&file).expect("models/ebf-blast.hgm");
    let blast = Model::from_bytes(&bytes).expect("a valid model file");
    c.bench_function(
        "query shipped ebf-blast model (3 log params, 12 values)",
        |b| b.iter(|| blast.query_into(black_box(&[2.0, 500.0, 150000.0]), &mut a)),
    );
    let big = large_model();
    let q = [0.3, 0.1, 0.5, 0.9, 0.2, 0.7, 0.4, 0.6];
    c.bench_function("query 8 params, rank 8, 45 terms, 64 values", |b| {
        b.iter(|| big.query_into(black_box(&q), &mut a))
    });
}

criterion_group!(benches, bench_query);
criterion_main!(benches);

//! The evaluator and the model file on a hand-built model whose answer is
//! known in closed form: out-of-box flags and distances, answers at the
//! nearest point of the box, query errors, file round trip to the same bits,
//! and corrupted or truncated files refused with an error (never a panic).

use hoogoven_rom::file::FileProblem;
use hoogoven_rom::model::{Group, Name, OutputConstraint, OutputInfo, ParamInfo, Text};
use hoogoven_rom::terms::Terms;
use hoogoven_rom::{Model, QueryError};

fn name(s: &str) -> Name {
    let mut n = Name::new();
    n.push_str(s).unwrap();
    n
}

/// Two parameters a in [1, 3], b in [0, 10]; one group "g" with a scalar
/// `y = 2 + 0.5 (1 + s_a + P2(s_b))` (Legendre terms of degree 2, rank 1,
/// mode [1], mean 2, scale 0.5).
fn model() -> Model {
    let terms = Terms::legendre(2, 2).unwrap();
    let mut g = Group::empty(terms.clone());
    g.name = name("g");
    g.n_values = 1;
    g.mean[0] = 2.0;
    g.scale[0] = 0.5;
    g.rmse[0] = 0.125;
    g.rank = 1;
    g.basis[0][0] = 1.0;
    for j in 0..terms.n_terms {
        let e = terms.exps[j];
        g.coef[0][j] = match (e[0], e[1]) {
            (0, 0) => 1.0,
            (1, 0) => 1.0,
            (0, 2) => 1.0,
            _ => 0.0,
        };
    }
    g.outputs
        .push(OutputInfo {
            name: name("y"),
            units: name("m/s"),
            profile: false,
            offset: 0,
            len: 1,
            constraint: OutputConstraint::None,
            lower: f64::NAN,
            upper: f64::NAN,
            log: false,
        })
        .unwrap();
    let mut m = Model {
        params: heapless::Vec::new(),
        groups: heapless::Vec::new(),
        provenance: Default::default(),
    };
    for (n, lo, hi) in [("a", 1.0, 3.0), ("b", 0.0, 10.0)] {
        m.params
            .push(ParamInfo {
                name: name(n),
                units: name(""),
                min: lo,
                max: hi,
                blast_rate: false,
                log: false,
            })
            .unwrap();
    }
    let mut t = Text::new();
    t.push_str("fnv1a64:0123456789abcdef").unwrap();
    m.provenance.dataset_hash = t;
    m.groups.push(g).unwrap();
    m
}

/// y(a, b) = 2 + 0.5 (1 + s_a + (3 s_b^2 - 1)/2), s = scaled to [-1, 1].
fn truth(a: f64, b: f64) -> f64 {
    let sa = (a - 1.0) - 1.0;
    let sb = b / 5.0 - 1.0;
    2.0 + 0.5 * (1.0 + sa + 0.5 * (3.0 * sb * sb - 1.0))
}

#[test]
fn inside_the_box_the_answer_is_the_closed_form_with_its_error() {
    let m = model();
    for &(a, b) in &[(1.0, 0.0), (2.0, 5.0), (3.0, 10.0), (1.7, 2.3)] {
        let ans = m.query(&[a, b]).unwrap();
        assert!(ans.inside());
        assert!((ans.values()[0] - truth(a, b)).abs() < 1e-13, "{a} {b}");
        assert_eq!(ans.errors(), &[0.125]);
    }
}

#[test]
fn outside_the_box_is_flagged_with_the_distance_and_answered_at_the_nearest_point() {
    let m = model();
    // a: 0.25 widths above (3 + 0.5); b: 1.5 widths below (0 - 15).
    let ans = m.query(&[3.5, -15.0]).unwrap();
    assert!(!ans.inside());
    assert!((ans.out_of_box[0] - 0.25).abs() < 1e-15);
    assert!((ans.out_of_box[1] - 1.5).abs() < 1e-15);
    assert!((ans.max_out_of_box() - 1.5).abs() < 1e-15);
    let edge = m.query(&[3.0, 0.0]).unwrap();
    assert_eq!(ans.values()[0].to_bits(), edge.values()[0].to_bits());
    // One parameter out, the other in: only that one flagged.
    let ans = m.query(&[0.0, 5.0]).unwrap();
    assert!((ans.out_of_box[0] - 0.5).abs() < 1e-15);
    assert_eq!(ans.out_of_box[1], 0.0);
}

#[test]
fn bad_queries_are_errors() {
    let m = model();
    assert_eq!(
        m.query(&[1.0]).unwrap_err(),
        QueryError::WrongCount {
            given: 1,
            expected: 2
        }
    );
    assert!(matches!(
        m.query(&[1.0, f64::NAN]),
        Err(QueryError::NotFinite { index: 1, .. })
    ));
    assert!(matches!(
        m.query(&[f64::INFINITY, 1.0]),
        Err(QueryError::NotFinite { index: 0, .. })
    ));
}

fn bytes(m: &Model) -> Vec<u8> {
    let n = m.encoded_len().unwrap();
    let mut buf = vec![0u8; n];
    assert_eq!(m.write_to(&mut buf).unwrap(), n);
    buf
}

#[test]
fn model_file_round_trip_gives_the_same_bits() {
    let m = model();
    let b1 = bytes(&m);
    let back = Model::from_bytes(&b1).unwrap();
    // (Model's PartialEq would compare the NaN "no bound" markers unequal.)
    assert_eq!(back.params, m.params);
    assert_eq!(back.groups[0].coef, m.groups[0].coef);
    assert_eq!(back.groups[0].terms, m.groups[0].terms);
    assert_eq!(bytes(&back), b1);
    for &(a, b) in &[(1.3, 7.7), (9.0, -1.0)] {
        let x = m.query(&[a, b]).unwrap();
        let y = back.query(&[a, b]).unwrap();
        assert_eq!(x.values()[0].to_bits(), y.values()[0].to_bits());
    }
    // A buffer one byte short is refused with the size needed.
    let mut short = vec![0u8; b1.len() - 1];
    assert_eq!(
        m.write_to(&mut short).unwrap_err().problem,
        FileProblem::BufferTooSmall(b1.len())
    );
}

#[test]
fn truncated_and_corrupted_files_are_errors_not_panics() {
    let good = bytes(&model());
    for len in 0..good.len() {
        assert!(
            Model::from_bytes(&good[..len]).is_err(),
            "truncated at {len} accepted"
        );
    }
    // Any single flipped bit is caught (CRC-32 detects all 1-bit errors).
    for pos in 0..good.len() {
        for bit in [0u8, 3, 7] {
            let mut b = good.clone();
            b[pos] ^= 1 << bit;
            assert!(
                Model::from_bytes(&b).is_err(),
                "flip at byte {pos} bit {bit} accepted"
            );
        }
    }
    // Corruption with a recomputed checksum (a hostile file): decoded
    // without panicking, either refused or a model that still answers.
    let body = good.len() - 4;
    let mut state = 12345u64;
    for _ in 0..3000 {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let pos = 16 + (state >> 33) as usize % (body - 16);
        let mut b = good.clone();
        b[pos] = (state >> 17) as u8;
        let crc = hoogoven_rom::file::crc32(&b[..body]);
        b[body..].copy_from_slice(&crc.to_le_bytes());
        if let Ok(m) = Model::from_bytes(&b) {
            let _ = m.query(&[2.0, 5.0]);
        }
    }
    let mut b = good.clone();
    b[0] = b'X';
    assert_eq!(
        Model::from_bytes(&b).unwrap_err().problem,
        FileProblem::BadMagic
    );
    let mut b = good.clone();
    b[8] = 9;
    assert_eq!(
        Model::from_bytes(&b).unwrap_err().problem,
        FileProblem::UnsupportedVersion(9)
    );
}

#[test]
fn crc32_matches_the_standard_check_value() {
    // The CRC-32/IEEE check value of "123456789".
    assert_eq!(hoogoven_rom::file::crc32(b"123456789"), 0xCBF4_3926);
}

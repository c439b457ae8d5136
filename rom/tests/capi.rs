//! The C ABI from C: the committed header `include/hoogoven_rom.h` is what
//! cbindgen generates from `src/capi.rs` (set `HOOGOVEN_UPDATE_HEADER=1` to
//! rewrite it), and `examples/query.c` compiled with the system `cc` against
//! the static library loads a fitted model, reads names and box, answers in
//! and outside the box (flag and distance checked by the C program) and gets
//! error codes, not crashes, for bad calls.
//!
//! The static library is built by a nested cargo into `target/rom-capi`
//! (its own target directory: no contention for the outer build's lock).

use std::path::{Path, PathBuf};
use std::process::Command;

use hoogoven_rom::dataset::Dataset;
use hoogoven_rom::fit::{BasisChoice, FitOptions, fit_dataset};

fn crate_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn generated_header() -> String {
    let config =
        cbindgen::Config::from_file(crate_dir().join("cbindgen.toml")).expect("rom/cbindgen.toml");
    let mut out = Vec::new();
    cbindgen::Builder::new()
        .with_config(config)
        .with_src(crate_dir().join("src/capi.rs"))
        .generate()
        .expect("cbindgen generates the header")
        .write(&mut out);
    String::from_utf8(out).expect("UTF-8 header")
}

#[test]
fn committed_header_is_up_to_date() {
    let path = crate_dir().join("include/hoogoven_rom.h");
    let fresh = generated_header();
    if std::env::var_os("HOOGOVEN_UPDATE_HEADER").is_some() {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, &fresh).unwrap();
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == fresh,
        "{} differs from what cbindgen generates from src/capi.rs; rerun this test with \
         HOOGOVEN_UPDATE_HEADER=1 and commit the header",
        path.display()
    );
}

fn build_staticlib(target_dir: &Path) -> PathBuf {
    let out = Command::new(env!("CARGO"))
        .args([
            "rustc",
            "--lib",
            "--features",
            "capi",
            "--crate-type",
            "staticlib",
            "--manifest-path",
        ])
        .arg(crate_dir().join("Cargo.toml"))
        .env("CARGO_TARGET_DIR", target_dir)
        .output()
        .expect("run cargo");
    assert!(
        out.status.success(),
        "building the static library failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lib = target_dir.join("debug").join("libhoogoven_rom.a");
    assert!(lib.is_file(), "no {}", lib.display());
    lib
}

#[test]
fn c_example_compiles_and_runs() {
    let target_dir = crate_dir()
        .parent()
        .unwrap()
        .join("target")
        .join("rom-capi");
    std::fs::create_dir_all(&target_dir).unwrap();
    let ds = Dataset::from_path(&crate_dir().join("tests/data/example-dataset.json")).unwrap();
    let options = FitOptions {
        ranks: vec![1, 2],
        bases: vec![BasisChoice::Legendre { degree: 2 }],
        ridges: vec![1e-8],
        ..FitOptions::default()
    };
    let model = fit_dataset(&ds, &options).unwrap();
    let model_path = target_dir.join("example.hgm");
    hoogoven_rom::json::write_model(&model, &model_path).unwrap();

    let lib = build_staticlib(&target_dir);
    let exe = target_dir.join("query-example");
    let cc = Command::new("cc")
        .arg(crate_dir().join("examples/query.c"))
        .arg("-I")
        .arg(crate_dir().join("include"))
        .arg(&lib)
        .args(["-lpthread", "-ldl", "-lm", "-o"])
        .arg(&exe)
        .output()
        .expect("run cc (the system C compiler)");
    assert!(
        cc.status.success(),
        "cc failed:\n{}",
        String::from_utf8_lossy(&cc.stderr)
    );
    let run = Command::new(&exe).arg(&model_path).output().unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(
        run.status.success(),
        "the C example failed ({}):\n{stdout}\n{}",
        run.status,
        String::from_utf8_lossy(&run.stderr)
    );
    // The C program prints every value; compare one with the Rust answer.
    let direct = model.query(&[0.0015, 3.0]).unwrap();
    let (_, _, first, _) = model.output_location("pressure_drop").unwrap();
    let line = stdout
        .lines()
        .find(|l| l.starts_with("value pressure/pressure_drop = "))
        .expect("the C example prints pressure_drop");
    let c_value: f64 = line
        .trim_start_matches("value pressure/pressure_drop = ")
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(
        (c_value - direct.values()[first]).abs() <= 1e-8 * direct.values()[first].abs(),
        "C printed {c_value}, Rust answers {}",
        direct.values()[first]
    );
    assert!(stdout.contains("\nok\n"));
}

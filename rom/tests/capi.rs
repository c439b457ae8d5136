//! The C ABI from C: the committed header `include/hoogoven_rom.h` is what
//! cbindgen generates from `src/capi.rs` (set `HOOGOVEN_UPDATE_HEADER=1` to
//! rewrite it), and `examples/query.c` compiled with the system `cc` against
//! the static library loads a fitted model, reads names and box, answers in
//! and outside the box (flag and distance checked by the C program) and gets
//! error codes, not crashes, for bad calls.
//!
//! A second C program checks the calls that were unsafe or wrong: a wrong
//! parameter count (even `SIZE_MAX`) is a code before `params` is read, a
//! model file whose name is not UTF-8 loads, a NULL name buffer is
//! `HG_ERR_NULL`, a 1e308 parameter is out of the box by `DBL_MAX`, not inf.
//! It runs plain, built with the C sanitizers (AddressSanitizer and
//! UndefinedBehaviorSanitizer, when `cc` has them), and under valgrind (when
//! installed), which watches the Rust side's reads and writes too.
//!
//! The static library is built by a nested cargo into `target/rom-capi`
//! (its own target directory: no contention for the outer build's lock), in
//! the dev profile: Rust's checks of unsafe preconditions are on, so a
//! slice made from a wrong count aborts there instead of passing unseen.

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

fn capi_target_dir() -> PathBuf {
    let dir = crate_dir()
        .parent()
        .unwrap()
        .join("target")
        .join("rom-capi");
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn example_model() -> hoogoven_rom::Model {
    let ds = Dataset::from_path(&crate_dir().join("tests/data/example-dataset.json")).unwrap();
    let options = FitOptions {
        ranks: vec![1, 2],
        bases: vec![BasisChoice::Legendre { degree: 2 }],
        ridges: vec![1e-8],
        ..FitOptions::default()
    };
    fit_dataset(&ds, &options).unwrap()
}

/// Compiles `source` with `cc` (and `flags`) against the static library.
fn compile_c(source: &Path, lib: &Path, exe: &Path, flags: &[&str]) -> Result<(), String> {
    let cc = Command::new("cc")
        .args(flags)
        .arg(source)
        .arg("-I")
        .arg(crate_dir().join("include"))
        .arg(lib)
        .args(["-lpthread", "-ldl", "-lm", "-o"])
        .arg(exe)
        .output()
        .expect("run cc (the system C compiler)");
    if cc.status.success() {
        Ok(())
    } else {
        Err(String::from_utf8_lossy(&cc.stderr).into_owned())
    }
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
    let target_dir = capi_target_dir();
    let model = example_model();
    let model_path = target_dir.join("example.hgm");
    hoogoven_rom::json::write_model(&model, &model_path).unwrap();

    let lib = build_staticlib(&target_dir);
    let exe = target_dir.join("query-example");
    if let Err(e) = compile_c(&crate_dir().join("examples/query.c"), &lib, &exe, &[]) {
        panic!("cc failed:\n{e}");
    }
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

/// The calls of the C ABI that were undefined behaviour or wrong, from C.
const C_CHECKS: &str = r#"
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include "hoogoven_rom.h"

#define CHECK(cond) do { if (!(cond)) { \
    fprintf(stderr, "check failed, line %d: %s\n", __LINE__, #cond); return 1; } } while (0)

int main(int argc, char **argv) {
    char err[512];
    CHECK(argc == 2);
    /* argv[1] is a file name that is not UTF-8. */
    HgModel *m = hg_model_load_file(argv[1], err, sizeof err);
    if (!m) { fprintf(stderr, "cannot load: %s\n", err); return 2; }
    size_t np = hg_model_n_params(m), nv = hg_model_n_values(m);
    CHECK(np == 2 && nv > 0 && nv <= 512);
    double params[2], values[512], errors[512], oob[2], lo, hi;
    for (size_t i = 0; i < np; i++) {
        CHECK(hg_model_param_box(m, i, &lo, &hi) == HG_OK);
        params[i] = 0.5 * (lo + hi);
    }
    CHECK(hg_model_query(m, params, np, values, errors, nv, oob) == HG_OK);

    /* A wrong count, however absurd, is a code: params is not read. */
    CHECK(hg_model_query(m, params, SIZE_MAX, values, errors, nv, oob) == HG_ERR_PARAM_COUNT);
    CHECK(hg_model_query(m, params, np + 1, values, errors, nv, oob) == HG_ERR_PARAM_COUNT);
    CHECK(hg_model_query(m, params, 0, values, errors, nv, oob) == HG_ERR_PARAM_COUNT);

    /* A NULL buffer is HG_ERR_NULL; an empty or short one HG_ERR_BUFFER. */
    char name[16];
    CHECK(hg_model_param_name(m, 0, NULL, 64) == HG_ERR_NULL);
    CHECK(hg_model_value_name(m, 0, NULL, 64) == HG_ERR_NULL);
    CHECK(hg_model_param_name(NULL, 0, name, sizeof name) == HG_ERR_NULL);
    CHECK(hg_model_param_name(m, 0, name, 0) == HG_ERR_BUFFER);
    CHECK(hg_model_param_name(m, 0, name, 4) == HG_ERR_BUFFER && strlen(name) == 3);
    CHECK(hg_model_param_name(m, 0, name, sizeof name) == HG_OK);
    CHECK(strcmp(name, "raceway_rate") == 0);
    CHECK(hg_model_param_name(m, 99, name, sizeof name) == HG_ERR_INDEX);

    /* 1e308 is far outside a box 0.001 wide: flagged, by a finite distance. */
    params[0] = 1e308;
    CHECK(hg_model_query(m, params, np, values, errors, nv, oob) == HG_OUT_OF_BOX);
    CHECK(isfinite(oob[0]) && oob[0] == DBL_MAX && oob[1] == 0.0);
    params[0] = -1e308;
    CHECK(hg_model_query(m, params, np, values, errors, nv, oob) == HG_OUT_OF_BOX);
    CHECK(oob[0] == DBL_MAX);
    for (size_t v = 0; v < nv; v++) CHECK(isfinite(values[v]) && isfinite(errors[v]));

    hg_model_free(m);
    printf("checks ok\n");
    return 0;
}
"#;

/// `hg_model_query` made a slice of `(params, n_params)` before checking
/// the count (undefined behaviour for a wrong one; `SIZE_MAX` aborted the
/// dev build), a non-UTF-8 file name was replaced by another and not found,
/// a NULL name buffer answered `HG_ERR_BUFFER`, and a far-out parameter's
/// distance was inf. The C checks run plain, with the C sanitizers, and
/// under valgrind, each where the machine has it.
#[cfg(unix)]
#[test]
fn c_abi_checks_counts_paths_and_buffers() {
    use std::os::unix::ffi::OsStrExt;
    let target_dir = capi_target_dir();
    let model_path = target_dir.join(std::ffi::OsStr::from_bytes(
        b"model-\xff\xfe-latin1-\xe9.hgm",
    ));
    hoogoven_rom::json::write_model(&example_model(), &model_path).unwrap();
    let source = target_dir.join("capi-checks.c");
    std::fs::write(&source, C_CHECKS).unwrap();
    let lib = build_staticlib(&target_dir);

    let run = |cmd: &mut Command, what: &str| {
        let out = cmd.output().unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success() && stdout.contains("checks ok"),
            "{what}: {}\n{stdout}\n{}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
    };
    let exe = target_dir.join("capi-checks");
    if let Err(e) = compile_c(&source, &lib, &exe, &["-g"]) {
        panic!("cc failed:\n{e}");
    }
    run(Command::new(&exe).arg(&model_path), "the C checks");

    let exe_san = target_dir.join("capi-checks-sanitized");
    let sanitizers = [
        "-g",
        "-fsanitize=address,undefined",
        "-fno-sanitize-recover=all",
    ];
    match compile_c(&source, &lib, &exe_san, &sanitizers) {
        Ok(()) => run(
            Command::new(&exe_san)
                .arg(&model_path)
                .env("ASAN_OPTIONS", "detect_leaks=1:abort_on_error=1"),
            "the C checks with AddressSanitizer and UBSan",
        ),
        Err(e) => eprintln!("cc has no -fsanitize=address,undefined here; skipped:\n{e}"),
    }

    let valgrind = Command::new("valgrind").arg("--version").output();
    if valgrind.is_ok_and(|v| v.status.success()) {
        run(
            Command::new("valgrind")
                .args([
                    "--quiet",
                    "--error-exitcode=97",
                    "--leak-check=full",
                    "--errors-for-leak-kinds=definite",
                ])
                .arg(&exe)
                .arg(&model_path),
            "the C checks under valgrind",
        );
    } else {
        eprintln!("no valgrind here: the C checks ran without it");
    }
}

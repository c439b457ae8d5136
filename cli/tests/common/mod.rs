//! Helpers shared by the `hoogoven` binary's tests: running the binary
//! with a deadline, and a folder's contents for before/after checks.
#![allow(dead_code)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// What a finished `hoogoven` invocation left.
pub struct Outcome {
    pub ok: bool,
    pub stderr: String,
}

/// Runs `hoogoven ARGS` in `dir`, killed (and the test failed) after
/// `limit`; stderr goes to a file outside `dir`, so a refusal can be
/// checked to leave `dir` as it was.
pub fn hoogoven(dir: &Path, args: &[&str], limit: Duration) -> Outcome {
    let log = dir.with_extension(format!(
        "{}.stderr",
        args.join("_").replace(['/', '.'], "_")
    ));
    let mut child = Command::new(env!("CARGO_BIN_EXE_hoogoven"))
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&log).unwrap())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if t0.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("hoogoven {args:?} still running after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    Outcome {
        ok: status.success(),
        stderr: std::fs::read_to_string(&log).unwrap(),
    }
}

/// Every file under `dir`, by path relative to it, with its bytes.
pub fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<PathBuf, Vec<u8>>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                let rel = p.strip_prefix(root).unwrap().to_path_buf();
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    let mut out = BTreeMap::new();
    walk(dir, dir, &mut out);
    out
}

//! The run-folder rule shared by `hoogoven run` and the sweep engine: a
//! run never shares a folder with files of another run, and a run that
//! replaces another is written beside it and swapped in whole when done.
//!
//! Owns: choosing where a run writes and putting a finished run in place.
//! Must not: run anything or depend on the rest of the `hoogoven` binary
//! (the sweep engine, which the cross-crate accuracy test includes by path,
//! includes this file by path too).

use std::path::{Path, PathBuf};

/// Where a run writes, by the run-folder rule: a run never shares a folder
/// with files of another run.
///
/// - A missing or empty folder is written in place; so is a folder that is
///   resumed (`--resume` continues the run it holds).
/// - A folder holding files is refused, unless `--overwrite`: then the new
///   run is written into a fresh hidden sibling, `.NAME.new-PID`, and only
///   when it has finished (summary and pictures included) is it swapped in:
///   `NAME` is renamed to `.NAME.old-PID`, the new folder to `NAME`, and the
///   old one removed.
///
/// NOTE: so a failed or interrupted overwrite leaves `NAME` exactly as it
/// was (the failed attempt's files stay in `.NAME.new-PID`, named in the
/// error). Only a kill between the two renames (microseconds) leaves no
/// `NAME`; both complete runs are then in the hidden siblings, never a
/// mixture. Removing the old run first, once the scene had been built,
/// would not have that property: a run failing after it would leave
/// nothing, a kill a half-written folder.
pub enum RunFolder {
    InPlace(PathBuf),
    Replace { out: PathBuf, staging: PathBuf },
}

impl RunFolder {
    /// Applies the rule to `out`; touches nothing.
    pub fn choose(out: &Path, resume: bool, overwrite: bool) -> Result<Self, String> {
        let entries = match std::fs::read_dir(out) {
            Ok(dir) => {
                let mut names: Vec<String> = dir
                    .filter_map(Result::ok)
                    .map(|e| e.file_name().to_string_lossy().into_owned())
                    .collect();
                names.sort();
                names
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Vec::new(),
            Err(_) if out.exists() && !out.is_dir() => {
                return Err(format!(
                    "--out {}: this is a file, not a folder; give a folder for the run",
                    out.display()
                ));
            }
            Err(e) => {
                return Err(format!(
                    "--out {}: cannot read the folder: {e}",
                    out.display()
                ));
            }
        };
        if entries.is_empty() || resume {
            return Ok(RunFolder::InPlace(out.to_path_buf()));
        }
        if !overwrite {
            let shown: Vec<&str> = entries.iter().take(5).map(String::as_str).collect();
            return Err(format!(
                "--out {}: the folder already holds {} entries ({}{}); a new run would mix its \
                 files with these. Give --resume to continue the run it holds, --overwrite to \
                 replace it as a whole, or another --out",
                out.display(),
                entries.len(),
                shown.join(", "),
                if entries.len() > shown.len() {
                    ", ..."
                } else {
                    ""
                }
            ));
        }
        let Some(name) = out.file_name() else {
            return Err(format!(
                "--out {}: give the folder to overwrite by its name (e.g. ../NAME), not as . or ..",
                out.display()
            ));
        };
        let staging = parent_of(out).join(format!(
            ".{}.new-{}",
            name.to_string_lossy(),
            std::process::id()
        ));
        Ok(RunFolder::Replace {
            out: out.to_path_buf(),
            staging,
        })
    }

    /// The folder the run writes into, created when it must be fresh.
    pub fn prepare(&self) -> Result<&Path, String> {
        match self {
            RunFolder::InPlace(out) => Ok(out),
            RunFolder::Replace { staging, .. } => {
                std::fs::create_dir(staging).map_err(|e| {
                    format!(
                        "{}: cannot create the folder the new run is written into: {e}",
                        staging.display()
                    )
                })?;
                Ok(staging)
            }
        }
    }

    /// What a failed run says about the folder.
    pub fn failed(&self, e: String) -> String {
        match self {
            RunFolder::InPlace(_) => e,
            RunFolder::Replace { out, staging } => format!(
                "{e}\n(the previous run in {} is untouched; this attempt's files are in {})",
                out.display(),
                staging.display()
            ),
        }
    }

    /// Puts a finished run in place.
    pub fn commit(&self) -> Result<(), String> {
        let RunFolder::Replace { out, staging } = self else {
            return Ok(());
        };
        let name = out.file_name().unwrap_or_default().to_string_lossy();
        let old = parent_of(out).join(format!(".{name}.old-{}", std::process::id()));
        std::fs::rename(out, &old).map_err(|e| {
            format!(
                "{}: cannot move the previous run aside to {} ({e}); it is untouched and the new run is in {}",
                out.display(),
                old.display(),
                staging.display()
            )
        })?;
        if let Err(e) = std::fs::rename(staging, out) {
            let back = std::fs::rename(&old, out);
            return Err(format!(
                "{}: cannot move the new run into place ({e}); it is in {}; the previous run {}",
                out.display(),
                staging.display(),
                match back {
                    Ok(()) => "is back in place".to_string(),
                    Err(_) => format!("is in {}", old.display()),
                }
            ));
        }
        if let Ok(dir) = std::fs::File::open(parent_of(out)) {
            let _ = dir.sync_all();
        }
        if let Err(e) = std::fs::remove_dir_all(&old) {
            eprintln!(
                "warning: {}: the replaced run could not be removed: {e}",
                old.display()
            );
        }
        Ok(())
    }
}

/// Folder holding `path` (`.` for a bare name).
fn parent_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

//! Output and restart files: what a run leaves on disk.
//!
//! Owns: ParaView frames (`vtp`) and their collection (`pvd`), the time-series
//! CSV (`csv`), `summary.json` (`summary`), binary checkpoints
//! (`checkpoint`), and the atomic replacement every one of them is written
//! with (`atomic`), so an interrupted run leaves the earlier complete files.
//! Must not: step the simulation, decide output intervals (the driver does),
//! or panic on a bad file or a failing disk: every failure is an error that
//! names the file and what went wrong.

pub mod atomic;
pub mod checkpoint;
pub mod csv;
pub mod pvd;
pub mod summary;
pub mod vtp;

pub use atomic::{AtomicWriteError, write_atomic, write_atomic_with};
pub use checkpoint::{
    CHECKPOINT_VERSION, CheckpointError, load_checkpoint, resumes_exactly, save_checkpoint,
};
pub use csv::{CsvError, CsvSeries};
pub use pvd::{PvdEntry, PvdError, PvdSeries};
pub use summary::{
    Counts, Energy, SceneInfo, Summary, SummaryError, WallTime, append_summary_warnings,
    summary_of_run, write_summary,
};
pub use vtp::{ExtraColumns, VtpError, write_bodies_vtp, write_spheres_vtp};

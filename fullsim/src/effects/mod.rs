//! Scene effects: plug-ins that join fixed stages of the step.
//!
//! Owns: the `Effect` trait, the list of stages and the per-stage call lists
//! built once from the enabled effects. Must not: dispatch per particle; a
//! disabled effect is never constructed, so it costs nothing per step and
//! allocates nothing.

pub mod charging;
pub mod clumps;
pub mod cohesive;
pub mod observe;
pub mod periodic;
pub mod sinks;

use crate::Vec3;
use crate::contacts::ContactSet;
use crate::world::World;

/// The fixed stages of one step, in order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Stage {
    /// Before anything moves.
    PreStep,
    /// After the first half kick and drift of free spheres.
    PostDrift,
    /// At a list rebuild, after pending changes, before reordering.
    PreRebuild,
    /// At a list rebuild, after reordering, before lists are built.
    MakeGhosts,
    /// After contact forces: add body forces (drag, ...).
    Force,
    /// Fold forces onto their owners (ghosts, bodies).
    PostForce,
    /// After the second half kick.
    PostKick,
    /// End of step: sources, sinks, observers.
    EndStep,
}

impl Stage {
    pub const ALL: [Stage; 8] = [
        Stage::PreStep,
        Stage::PostDrift,
        Stage::PreRebuild,
        Stage::MakeGhosts,
        Stage::Force,
        Stage::PostForce,
        Stage::PostKick,
        Stage::EndStep,
    ];

    pub fn index(self) -> usize {
        self as usize
    }
}

/// Time of the running scene.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Clock {
    pub step: u64,
    /// Simulated time [s].
    pub time: f64,
    /// Step [s].
    pub dt: f64,
}

/// What an effect sees when it runs.
pub struct StepContext<'a> {
    pub world: &'a mut World,
    pub contacts: &'a ContactSet,
    pub clock: Clock,
}

/// A problem found while stepping, with where and when.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Anomaly {
    pub step: u64,
    pub time: f64,
    pub kind: String,
    pub detail: String,
    /// Stable id of the sphere concerned, when there is one.
    pub particle: Option<u64>,
    pub position: Option<[f64; 3]>,
}

/// A scene plug-in. It declares its stages once; the simulation calls it
/// only in those.
pub trait Effect: Send {
    /// Name shown in `summary.json`.
    fn name(&self) -> &'static str;
    /// Stages this effect joins.
    fn stages(&self) -> &'static [Stage];
    /// Place within a stage relative to other effects (lower runs first;
    /// equal keeps registration order).
    fn order(&self, _stage: Stage) -> i32 {
        0
    }
    /// Runs the effect in one of its stages.
    fn run(&mut self, stage: Stage, ctx: &mut StepContext) -> Result<(), Anomaly>;
    /// Owned spheres were renumbered: new `k` is old `order[k]`.
    fn on_permute(&mut self, _order: &[u32]) {}
    /// Owned spheres were removed: `old_to_new[old]` is the new index or `u32::MAX`.
    fn on_retain(&mut self, _old_to_new: &[u32]) {}
    /// Spheres `first..first + count` were inserted.
    fn on_insert(&mut self, _first: usize, _count: usize) {}
    /// Observables and counters for `summary.json`.
    fn report(&self) -> serde_json::Value {
        serde_json::Value::Null
    }
    /// State needed to resume to the same bits.
    fn save(&self) -> serde_json::Value {
        serde_json::Value::Null
    }
    /// Writes this effect's own fields for an output frame (e.g. the gas
    /// grid as VTK) into `out` (the run's output folder), atomically; the
    /// run calls it beside every particle frame. Returns the files written,
    /// relative to `out`.
    fn write_frame(
        &self,
        _out: &std::path::Path,
        _clock: Clock,
    ) -> std::io::Result<Vec<std::path::PathBuf>> {
        Ok(Vec::new())
    }
    /// Per-sphere columns this effect adds to particle frames (e.g. age,
    /// compressive force), one value per owned sphere.
    fn particle_columns(
        &self,
        _world: &World,
        _contacts: &ContactSet,
        _clock: Clock,
    ) -> Vec<(&'static str, Vec<f64>)> {
        Vec::new()
    }
    /// Restores what `save` wrote.
    fn restore(&mut self, _state: &serde_json::Value) -> Result<(), String> {
        Ok(())
    }
}

/// Extra force an effect adds to owned spheres, e.g. drag [N].
pub type ForceColumn = Vec<Vec3>;

//! Volume-averaged gas flow through the burden (effect `gas`).
//!
//! Not built yet: the grid, the pressure-correction solver, the porosity
//! mapping and the drag coupling arrive with the gas issue. The scene
//! section and the builder hook exist so that the rest of the simulator
//! already knows where they plug in.

pub mod spec;

pub use spec::GasSpec;

use crate::effects::Effect;
use crate::scene::{SceneError, SceneFile};
use crate::world::World;

/// Builds the gas effect for `spec.gas`; `file` names the scene in errors.
pub fn build_effect(
    gas: &GasSpec,
    _scene: &SceneFile,
    file: &str,
    _world: &World,
    _dt: f64,
) -> Result<Box<dyn Effect>, SceneError> {
    let _ = gas;
    Err(SceneError::invalid(
        file,
        "gas",
        "[gas]",
        "the gas solver is not built yet; remove the [gas] section",
    ))
}

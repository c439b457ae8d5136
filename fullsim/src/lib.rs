//! `hoogoven-fullsim`: the DEM(-CFD) simulator of the blast-furnace burden.
//!
//! Data sets (`particles`, `bodies`, `walls`, `contacts`, `materials`) are
//! kept apart from the algorithms that step them (`neighbor`, `force`,
//! `integrate`, `effects`), which `sim` strings into a fixed list of stages.

pub mod bodies;
pub mod contacts;
pub mod effects;
pub mod force;
pub mod gas;
pub mod integrate;
pub mod io;
pub mod materials;
pub mod neighbor;
pub mod particles;
pub mod render;
pub mod rng;
pub mod run;
pub mod scene;
pub mod sim;
pub mod walls;
pub mod world;

/// Three-vector [SI units].
pub type Vec3 = nalgebra::Vector3<f64>;
/// Unit quaternion (orientation).
pub type Quat = nalgebra::UnitQuaternion<f64>;

//! Contact laws between two spheres or a sphere and a wall.
//!
//! Owns: effective properties, Hertz-Mindlin normal and tangential forces with
//! their damping and Coulomb limit, rolling resistance models, contact time
//! scales. Must not: know about particle indices, lists or walls; everything
//! arrives as plain values and caller-owned history.

pub mod effective;
pub mod hertz;
pub mod kernel;
pub mod rolling;
pub mod timescale;

pub use effective::*;
pub use hertz::*;
pub use kernel::*;
pub use rolling::*;
pub use timescale::*;

//! Geometry kernels: where a sphere touches another sphere or a wall.
//!
//! Owns: one pure function per shape pair (sphere-sphere, sphere-plane,
//! sphere-triangle, sphere-profile segment), each returning the contact
//! normal, overlap and contact point, or `None` when the shapes do not touch.
//! Must not: compute forces (that is `contact`), know about particle indices
//! or neighbour lists, allocate, or produce NaN or panic on finite input.
//!
//! Sign convention, shared with `contact::hertz`: the normal points from the
//! sphere (body i) towards the other body or the wall (body j), and the
//! overlap is positive when the bodies interpenetrate.

pub mod profile;
pub mod sphere_plane;
pub mod sphere_sphere;
pub mod sphere_triangle;

pub use profile::*;
pub use sphere_plane::*;
pub use sphere_sphere::*;
pub use sphere_triangle::*;

use crate::Vec3;

/// Contact of a sphere with a wall (plane, triangle or profile segment).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WallContact {
    /// Unit normal from the sphere centre towards the wall [-]; the wall
    /// pushes the sphere along `-normal`.
    pub normal: Vec3,
    /// Overlap `delta_n > 0` [m]: the sphere radius minus the signed distance
    /// from its centre to the wall.
    pub overlap: f64,
    /// Contact point on the wall surface (the point of the wall closest to
    /// the centre) [m].
    pub point: Vec3,
}

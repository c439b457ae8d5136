//! Walls: the static boundary of a scene as a flat list of primitives.
//!
//! Owns: the primitives (infinite planes, triangles from rectangles and STL
//! meshes, segments of a furnace profile used as a body of revolution or as a
//! slot side), which wall each belongs to, its material, and the dispatch to
//! the geometry kernels of `hoogoven-core`.
//! Must not: hold contact history (the contact set does) or move.

pub mod stl;

use crate::Vec3;
use crate::particles::MaterialId;
use hoogoven_core::geometry::{
    ProfileSegment, SegmentFeature, SlotSide, TriangleFeature, WallContact, sphere_plane_contact,
    sphere_revolution_segment_contact_with_feature, sphere_slot_segment_contact_with_feature,
    sphere_triangle_contact,
};

/// Shape of one wall primitive.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum WallShape {
    /// Infinite plane through `point`, `normal` pointing to the particles.
    Plane { point: Vec3, normal: Vec3 },
    /// Triangle; either side repels.
    Triangle { a: Vec3, b: Vec3, c: Vec3 },
    /// Segment of a body of revolution about the z axis; particles inside.
    Revolution(ProfileSegment),
    /// Segment of a profile extruded along y, at x = +-half_width(z).
    Slot(ProfileSegment, SlotSide),
}

/// One primitive of a wall.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WallPrimitive {
    pub shape: WallShape,
    /// Index of the wall (as named in the scene) this primitive belongs to.
    pub wall: u16,
    pub material: MaterialId,
}

/// A contact with a primitive, and whether it is through an edge or vertex
/// that a neighbouring primitive may report as well.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PrimitiveContact {
    pub contact: WallContact,
    pub shared_feature: bool,
}

/// A region the particles must stay inside, used to place new particles
/// (a lattice point beyond a furnace profile is not in the furnace even if
/// it touches no wall).
#[derive(Clone, Debug, PartialEq)]
pub enum Container {
    /// -left(z) < x < right(z) over the profile's z range (half-widths).
    Slot {
        right: Vec<[f64; 2]>,
        left: Vec<[f64; 2]>,
    },
    /// x >= 0 and x < half_width(z).
    HalfSlot(Vec<[f64; 2]>),
    /// sqrt(x^2 + y^2) < r(z) over the profile's z range.
    Revolution(Vec<[f64; 2]>),
    /// The side of a plane its normal points to.
    HalfSpace { point: Vec3, normal: Vec3 },
}

impl Container {
    /// Whether `c` lies inside.
    pub fn contains(&self, c: &Vec3) -> bool {
        let within = |pts: &[[f64; 2]], r: f64| -> bool {
            let (z0, z1) = (pts[0][1], pts[pts.len() - 1][1]);
            if c.z < z0.min(z1) || c.z > z0.max(z1) {
                return false;
            }
            pts.windows(2).any(|w| {
                let ([r0, za], [r1, zb]) = (w[0], w[1]);
                let (lo, hi) = (za.min(zb), za.max(zb));
                if c.z < lo || c.z > hi {
                    return false;
                }
                // A horizontal step counts with its wider end.
                let limit = if zb != za {
                    r0 + (c.z - za) / (zb - za) * (r1 - r0)
                } else {
                    r0.max(r1)
                };
                r < limit
            })
        };
        match self {
            Container::Slot { right, left } => {
                if c.x >= 0.0 {
                    within(right, c.x)
                } else {
                    within(left, -c.x)
                }
            }
            Container::HalfSlot(p) => c.x >= 0.0 && within(p, c.x),
            Container::Revolution(p) => within(p, (c.x * c.x + c.y * c.y).sqrt()),
            Container::HalfSpace { point, normal } => (c - point).dot(normal) >= 0.0,
        }
    }
}

/// All walls of a scene.
#[derive(Clone, Debug, Default)]
pub struct WallSet {
    pub prims: Vec<WallPrimitive>,
    /// Scene names of the walls, indexed by `WallPrimitive::wall`.
    pub names: Vec<String>,
    /// Regions new particles must lie in.
    pub containers: Vec<Container>,
}

impl WallSet {
    pub fn is_empty(&self) -> bool {
        self.prims.is_empty()
    }

    /// Adds a named wall made of `shapes`; returns its index.
    pub fn add_wall(
        &mut self,
        name: &str,
        material: MaterialId,
        shapes: impl IntoIterator<Item = WallShape>,
    ) -> u16 {
        let wall = self.names.len() as u16;
        self.names.push(name.to_string());
        self.prims
            .extend(shapes.into_iter().map(|shape| WallPrimitive {
                shape,
                wall,
                material,
            }));
        wall
    }

    /// Whether a point lies inside every container (the furnace).
    pub fn inside(&self, c: &Vec3) -> bool {
        self.containers.iter().all(|k| k.contains(c))
    }

    /// Contact of a sphere with primitive `p`, if they touch.
    #[inline]
    pub fn contact(&self, p: usize, centre: &Vec3, radius: f64) -> Option<PrimitiveContact> {
        let face = |contact| PrimitiveContact {
            contact,
            shared_feature: false,
        };
        let segment = |(contact, feature): (WallContact, SegmentFeature)| PrimitiveContact {
            contact,
            shared_feature: feature != SegmentFeature::Interior,
        };
        match &self.prims[p].shape {
            WallShape::Plane { point, normal } => {
                sphere_plane_contact(centre, radius, point, normal).map(face)
            }
            WallShape::Triangle { a, b, c } => sphere_triangle_contact(centre, radius, a, b, c)
                .map(|(contact, feature)| PrimitiveContact {
                    contact,
                    shared_feature: feature != TriangleFeature::Face,
                }),
            WallShape::Revolution(seg) => {
                sphere_revolution_segment_contact_with_feature(centre, radius, seg).map(segment)
            }
            WallShape::Slot(seg, side) => {
                sphere_slot_segment_contact_with_feature(centre, radius, seg, *side).map(segment)
            }
        }
    }
}

/// Two triangles covering the rectangle with corner `origin` and edges `u`, `v`.
pub fn rectangle(origin: Vec3, u: Vec3, v: Vec3) -> [WallShape; 2] {
    [
        WallShape::Triangle {
            a: origin,
            b: origin + u,
            c: origin + u + v,
        },
        WallShape::Triangle {
            a: origin,
            b: origin + u + v,
            c: origin + v,
        },
    ]
}

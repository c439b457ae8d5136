//! The sphere columns: every sphere of the scene, free or member of a clump.
//!
//! Owns: the structure-of-arrays storage of spheres (stable id, position,
//! velocity, angular velocity, force, torque, radius, mass, material, body,
//! tag), ghost images appended after the owned spheres, and the operations
//! that keep every column aligned (push, swap-remove, permute).
//! Must not: know laws, neighbors or walls; effects own their own columns and
//! are told about permutations and removals by the simulation.

use crate::Vec3;

/// Dense index of a sphere in the current ordering (changes at reorders).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct ParticleIdx(pub u32);

/// Index of a material in the scene's material table.
#[derive(
    Clone,
    Copy,
    Debug,
    Default,
    PartialEq,
    Eq,
    PartialOrd,
    Ord,
    Hash,
    serde::Serialize,
    serde::Deserialize,
)]
pub struct MaterialId(pub u16);

/// Marker in the `body` column of a sphere that belongs to no clump.
pub const NO_BODY: u32 = u32::MAX;

/// Moment of inertia factor of a solid sphere, `I = 0.4 m r^2`.
pub const SPHERE_INERTIA_FACTOR: f64 = 0.4;

/// Everything needed to create one sphere.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SphereInit {
    pub pos: Vec3,
    pub vel: Vec3,
    pub omega: Vec3,
    pub radius: f64,
    /// Mass of the sphere, or of its whole body for a clump member [kg].
    pub mass: f64,
    pub material: MaterialId,
    pub body: u32,
    pub tag: u32,
}

/// The spheres. Indices `0..owned` are real spheres; `owned..len()` are ghost
/// images (periodic boundaries), whose kinematic columns mirror a source
/// sphere and whose forces are folded back onto it.
#[derive(Clone, Debug, Default)]
pub struct ParticleSet {
    /// Stable id, unique over the whole run (output, restart, history keys).
    pub id: Vec<u64>,
    /// Centre [m].
    pub pos: Vec<Vec3>,
    /// Velocity of the centre [m/s].
    pub vel: Vec<Vec3>,
    /// Angular velocity [rad/s].
    pub omega: Vec<Vec3>,
    /// Force accumulated in this step [N] (owned spheres only).
    pub force: Vec<Vec3>,
    /// Torque about the sphere's centre [N m] (owned spheres only).
    pub torque: Vec<Vec3>,
    /// Radius [m].
    pub radius: Vec<f64>,
    /// Mass of the sphere, or of its body for a clump member [kg]; this is
    /// the mass a contact sees.
    pub mass: Vec<f64>,
    pub material: Vec<MaterialId>,
    /// Body (clump) index or [`NO_BODY`].
    pub body: Vec<u32>,
    /// User tag: layer number, charge, colour.
    pub tag: Vec<u32>,
    owned: usize,
}

impl ParticleSet {
    /// Number of real (non-ghost) spheres.
    #[inline]
    pub fn owned(&self) -> usize {
        self.owned
    }

    /// Number of spheres including ghost images.
    #[inline]
    pub fn len(&self) -> usize {
        self.id.len()
    }

    pub fn is_empty(&self) -> bool {
        self.owned == 0
    }

    /// Adds an owned sphere with the given stable id. Ghosts must have been
    /// cleared first.
    pub fn push(&mut self, id: u64, s: SphereInit) -> ParticleIdx {
        debug_assert_eq!(self.owned, self.len(), "push with ghosts present");
        self.id.push(id);
        self.pos.push(s.pos);
        self.vel.push(s.vel);
        self.omega.push(s.omega);
        self.force.push(Vec3::zeros());
        self.torque.push(Vec3::zeros());
        self.radius.push(s.radius);
        self.mass.push(s.mass);
        self.material.push(s.material);
        self.body.push(s.body);
        self.tag.push(s.tag);
        self.owned += 1;
        ParticleIdx((self.owned - 1) as u32)
    }

    /// Removes every ghost image, leaving the owned spheres.
    pub fn clear_ghosts(&mut self) {
        let n = self.owned;
        self.id.truncate(n);
        self.pos.truncate(n);
        self.vel.truncate(n);
        self.omega.truncate(n);
        self.force.truncate(n);
        self.torque.truncate(n);
        self.radius.truncate(n);
        self.mass.truncate(n);
        self.material.truncate(n);
        self.body.truncate(n);
        self.tag.truncate(n);
    }

    /// Appends a ghost image of owned sphere `src` displaced by `shift`.
    pub fn push_ghost(&mut self, src: usize, shift: Vec3) {
        self.id.push(self.id[src]);
        self.pos.push(self.pos[src] + shift);
        self.vel.push(self.vel[src]);
        self.omega.push(self.omega[src]);
        self.force.push(Vec3::zeros());
        self.torque.push(Vec3::zeros());
        self.radius.push(self.radius[src]);
        self.mass.push(self.mass[src]);
        self.material.push(self.material[src]);
        self.body.push(self.body[src]);
        self.tag.push(self.tag[src]);
    }

    /// Removes the owned spheres whose `remove` flag is set, keeping the
    /// order of the others; returns the map old index -> new index
    /// (`u32::MAX` for removed ones). Ghosts must have been cleared first.
    pub fn retain(&mut self, remove: &[bool]) -> Vec<u32> {
        debug_assert_eq!(self.owned, self.len());
        let mut map = vec![u32::MAX; self.owned];
        let mut w = 0usize;
        for r in 0..self.owned {
            if remove[r] {
                continue;
            }
            map[r] = w as u32;
            if w != r {
                self.id[w] = self.id[r];
                self.pos[w] = self.pos[r];
                self.vel[w] = self.vel[r];
                self.omega[w] = self.omega[r];
                self.force[w] = self.force[r];
                self.torque[w] = self.torque[r];
                self.radius[w] = self.radius[r];
                self.mass[w] = self.mass[r];
                self.material[w] = self.material[r];
                self.body[w] = self.body[r];
                self.tag[w] = self.tag[r];
            }
            w += 1;
        }
        self.owned = w;
        self.clear_ghosts();
        map
    }

    /// Reorders the owned spheres: new index `k` takes old index `order[k]`.
    /// Ghosts must have been cleared first.
    pub fn permute(&mut self, order: &[u32]) {
        debug_assert_eq!(self.owned, self.len());
        permute_column(&mut self.id, order);
        permute_column(&mut self.pos, order);
        permute_column(&mut self.vel, order);
        permute_column(&mut self.omega, order);
        permute_column(&mut self.force, order);
        permute_column(&mut self.torque, order);
        permute_column(&mut self.radius, order);
        permute_column(&mut self.mass, order);
        permute_column(&mut self.material, order);
        permute_column(&mut self.body, order);
        permute_column(&mut self.tag, order);
    }

    /// Moment of inertia of a free sphere [kg m^2].
    #[inline]
    pub fn sphere_inertia(&self, i: usize) -> f64 {
        SPHERE_INERTIA_FACTOR * self.mass[i] * self.radius[i] * self.radius[i]
    }

    /// Bytes held per owned sphere by these columns (capacity, not length).
    pub fn bytes_per_sphere(&self) -> usize {
        8 + 5 * 24 + 8 + 8 + 2 + 4 + 4
    }
}

/// Applies `new[k] = old[order[k]]` to one column.
pub fn permute_column<T: Copy>(col: &mut Vec<T>, order: &[u32]) {
    let permuted: Vec<T> = order.iter().map(|&o| col[o as usize]).collect();
    *col = permuted;
}

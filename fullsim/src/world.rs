//! The world: every set a step reads and writes, and the structural changes
//! (insertions, removals, reorders) that must keep them aligned.
//!
//! Owns: particles, bodies, walls, materials, gravity, the stable-id counter,
//! the periodic image columns (empty without periodic boundaries), pending
//! changes requested by effects, and the mass balance of removals.
//! Must not: step time or evaluate forces.

use crate::Vec3;
use crate::bodies::{BodyInit, BodySet};
use crate::materials::MaterialTable;
use crate::particles::{NO_BODY, ParticleSet, SphereInit, permute_column};
use crate::walls::WallSet;

/// A structural change an effect asks for; applied at the next list rebuild
/// so that no list ever names a sphere that moved or vanished.
#[derive(Clone, Debug)]
pub enum Change {
    /// Remove an owned sphere (a clump member removes its whole body).
    RemoveSphere { index: u32, reason: RemovalReason },
    /// Change a free sphere's radius (cohesive-zone shrink), keeping its density.
    Resize { index: u32, radius: f64 },
    /// Nothing to change, but rebuild the lists (an effect inserts then).
    Rebuild,
}

/// Why mass left the bed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RemovalReason {
    Outlet,
    Raceway,
    CohesiveZone,
    OutOfDomain,
}

/// Mass that entered and left the bed [kg], by cause.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct MassBalance {
    pub charged: f64,
    pub initial: f64,
    pub removed_outlet: f64,
    pub removed_raceway: f64,
    pub removed_cohesive: f64,
    pub removed_out_of_domain: f64,
    pub removed_count: u64,
}

/// All data of a running scene.
#[derive(Debug)]
pub struct World {
    pub particles: ParticleSet,
    pub bodies: BodySet,
    pub walls: WallSet,
    pub materials: MaterialTable,
    /// [m/s^2]
    pub gravity: Vec3,
    /// Next stable id for a new sphere or body.
    pub next_id: u64,
    /// Owned source of each ghost sphere `owned + g` (periodic only).
    pub ghost_src: Vec<u32>,
    /// Periodic image code of every sphere, owned and ghost (empty without
    /// periodic boundaries): owned spheres count their wraps, ghosts their
    /// source's code minus the shift.
    pub images: Vec<[i32; 3]>,
    /// Wrap count of every body (periodic only).
    pub body_images: Vec<[i32; 3]>,
    /// Changes requested in this step.
    pub pending: Vec<Change>,
    pub mass_balance: MassBalance,
    /// Largest sphere radius that may ever exist in the scene [m].
    pub max_radius: f64,
    /// Whether periodic image columns are kept (set once, before inserting).
    periodic: bool,
    /// The periodic range of each axis, `None` where the axis is not
    /// periodic [m]: the periodic effect wraps and images across it, and
    /// insertions during a run check their overlaps against the images too.
    periodic_box: [Option<(f64, f64)>; 3],
}

impl World {
    pub fn new(materials: MaterialTable, walls: WallSet, gravity: Vec3, max_radius: f64) -> Self {
        World {
            particles: ParticleSet::default(),
            bodies: BodySet::default(),
            walls,
            materials,
            gravity,
            next_id: 0,
            ghost_src: Vec::new(),
            images: Vec::new(),
            body_images: Vec::new(),
            pending: Vec::new(),
            mass_balance: MassBalance::default(),
            max_radius,
            periodic: false,
            periodic_box: [None; 3],
        }
    }

    /// The periodic range of each axis (`None`: not periodic) [m].
    pub fn periodic_box(&self) -> [Option<(f64, f64)>; 3] {
        self.periodic_box
    }

    /// Whether periodic image columns are kept.
    pub fn periodic(&self) -> bool {
        self.periodic
    }

    /// The shifts to a sphere's periodic images: every combination of
    /// -L, 0, +L over the periodic axes, except no shift at all.
    pub fn periodic_shifts(&self) -> Vec<Vec3> {
        let mut shifts = vec![Vec3::zeros()];
        for (a, r) in self.periodic_box.iter().enumerate() {
            if let Some((lo, hi)) = r {
                let l = hi - lo;
                let mut next = Vec::with_capacity(shifts.len() * 3);
                for s in &shifts {
                    for k in [-1.0, 0.0, 1.0] {
                        let mut t = *s;
                        t[a] += k * l;
                        next.push(t);
                    }
                }
                shifts = next;
            }
        }
        shifts.retain(|s| *s != Vec3::zeros());
        shifts
    }

    /// Makes the axes with `Some((lo, hi))` periodic over that range [m]
    /// and keeps periodic image columns from now on (call before
    /// inserting). The periodic effect reads the box from here.
    pub fn set_periodic(&mut self, axes: [Option<(f64, f64)>; 3]) {
        debug_assert!(axes.iter().any(Option::is_some), "no periodic axis");
        self.periodic_box = axes;
        self.periodic = true;
        self.images.resize(self.particles.len(), [0; 3]);
        self.body_images.resize(self.bodies.len(), [0; 3]);
    }

    /// Adds a free sphere; returns its dense index.
    pub fn add_sphere(&mut self, mut s: SphereInit) -> usize {
        s.body = NO_BODY;
        let id = self.next_id;
        self.next_id += 1;
        let i = self.particles.push(id, s).0 as usize;
        if self.periodic() {
            self.images.push([0; 3]);
        }
        i
    }

    /// Adds a clump: a body and its member spheres (radius, body-frame offset).
    pub fn add_body(
        &mut self,
        b: &BodyInit,
        members: &[(f64, Vec3)],
        material: crate::particles::MaterialId,
        tag: u32,
    ) -> usize {
        let body_index = self.bodies.len() as u32;
        let mut idx = Vec::with_capacity(members.len());
        let mut offs = Vec::with_capacity(members.len());
        for &(r, off) in members {
            let arm = b.quat * off;
            let s = SphereInit {
                pos: b.pos + arm,
                vel: b.vel + b.omega.cross(&arm),
                omega: b.omega,
                radius: r,
                mass: b.mass,
                material,
                body: body_index,
                tag,
            };
            let id = self.next_id;
            self.next_id += 1;
            idx.push(self.particles.push(id, s).0);
            offs.push(off);
            if self.periodic() {
                self.images.push([0; 3]);
            }
        }
        let id = self.next_id;
        self.next_id += 1;
        self.bodies.push(id, b, &idx, &offs);
        if self.periodic() {
            self.body_images.push([0; 3]);
        }
        body_index as usize
    }

    /// Drops ghost spheres and their image codes.
    pub fn clear_ghosts(&mut self) {
        self.particles.clear_ghosts();
        self.ghost_src.clear();
        if self.periodic() {
            self.images.truncate(self.particles.owned());
        }
    }

    /// Renumbers owned spheres: new index `k` is old `order[k]`. Returns the
    /// map old -> new. Ghosts must have been cleared.
    pub fn permute(&mut self, order: &[u32]) -> Vec<u32> {
        self.particles.permute(order);
        if self.periodic() {
            permute_column(&mut self.images, order);
        }
        let mut old_to_new = vec![0u32; order.len()];
        for (new, &old) in order.iter().enumerate() {
            old_to_new[old as usize] = new as u32;
        }
        self.bodies.remap_particles(&old_to_new);
        old_to_new
    }

    /// Applies pending changes. Returns the sphere map old -> new (u32::MAX
    /// for removed) if anything was removed. Ghosts must have been cleared.
    pub fn apply_pending(&mut self) -> Option<Vec<u32>> {
        if self.pending.is_empty() {
            return None;
        }
        let n = self.particles.owned();
        let mut remove = vec![false; n];
        let mut remove_body = vec![false; self.bodies.len()];
        let mut any_removal = false;
        let changes = std::mem::take(&mut self.pending);
        for ch in &changes {
            match *ch {
                Change::RemoveSphere { index, reason } => {
                    let i = index as usize;
                    if i >= n || remove[i] {
                        continue;
                    }
                    let b = self.particles.body[i];
                    let (mass, members): (f64, Vec<usize>) = if b == NO_BODY {
                        (self.particles.mass[i], vec![i])
                    } else if !remove_body[b as usize] {
                        remove_body[b as usize] = true;
                        let r = self.bodies.members(b as usize);
                        (
                            self.bodies.mass[b as usize],
                            self.bodies.member_particle[r]
                                .iter()
                                .map(|&p| p as usize)
                                .collect(),
                        )
                    } else {
                        continue;
                    };
                    for m in members {
                        remove[m] = true;
                    }
                    any_removal = true;
                    let mb = &mut self.mass_balance;
                    mb.removed_count += 1;
                    match reason {
                        RemovalReason::Outlet => mb.removed_outlet += mass,
                        RemovalReason::Raceway => mb.removed_raceway += mass,
                        RemovalReason::CohesiveZone => mb.removed_cohesive += mass,
                        RemovalReason::OutOfDomain => mb.removed_out_of_domain += mass,
                    }
                }
                Change::Rebuild => {}
                Change::Resize { index, radius } => {
                    let i = index as usize;
                    if i >= n || remove[i] || self.particles.body[i] != NO_BODY {
                        continue;
                    }
                    let old = self.particles.radius[i];
                    let ratio = radius / old;
                    let new_mass = self.particles.mass[i] * ratio * ratio * ratio;
                    self.mass_balance.removed_cohesive += self.particles.mass[i] - new_mass;
                    self.particles.mass[i] = new_mass;
                    self.particles.radius[i] = radius;
                }
            }
        }
        if !any_removal {
            return None;
        }
        let body_map = self.bodies.retain(&remove_body);
        let map = self.particles.retain(&remove);
        if self.periodic() {
            let mut w = 0;
            for r in 0..n {
                if !remove[r] {
                    self.images[w] = self.images[r];
                    w += 1;
                }
            }
            self.images.truncate(w);
            let mut w = 0;
            for (r, &gone) in remove_body.iter().enumerate() {
                if !gone {
                    self.body_images[w] = self.body_images[r];
                    w += 1;
                }
            }
            self.body_images.truncate(w);
        }
        self.bodies.remap_particles(&map);
        for b in &mut self.particles.body {
            if *b != NO_BODY {
                *b = body_map[*b as usize];
            }
        }
        Some(map)
    }

    /// Kinetic energy of every free sphere and body [J].
    pub fn kinetic_energy(&self) -> f64 {
        let p = &self.particles;
        let mut e = 0.0;
        for i in 0..p.owned() {
            if p.body[i] == NO_BODY {
                e += 0.5 * p.mass[i] * p.vel[i].norm_squared()
                    + 0.5 * p.sphere_inertia(i) * p.omega[i].norm_squared();
            }
        }
        for b in 0..self.bodies.len() {
            e += self.bodies.kinetic_energy(b);
        }
        e
    }

    /// Gravitational potential energy relative to the origin [J].
    pub fn potential_energy(&self) -> f64 {
        let p = &self.particles;
        let mut e = 0.0;
        for i in 0..p.owned() {
            if p.body[i] == NO_BODY {
                e -= p.mass[i] * self.gravity.dot(&p.pos[i]);
            }
        }
        for b in 0..self.bodies.len() {
            e -= self.bodies.mass[b] * self.gravity.dot(&self.bodies.pos[b]);
        }
        e
    }

    /// Total mass of spheres and bodies in the bed [kg].
    pub fn total_mass(&self) -> f64 {
        let p = &self.particles;
        let free: f64 = (0..p.owned())
            .filter(|&i| p.body[i] == NO_BODY)
            .map(|i| p.mass[i])
            .sum();
        free + self.bodies.mass.iter().sum::<f64>()
    }

    /// Number of particles (free spheres plus bodies).
    pub fn particle_count(&self) -> usize {
        let p = &self.particles;
        (0..p.owned()).filter(|&i| p.body[i] == NO_BODY).count() + self.bodies.len()
    }
}

#[cfg(test)]
mod periodic_tests {
    use super::*;

    #[test]
    fn periodic_shifts_are_every_image_but_the_sphere_itself() {
        let materials = crate::materials::MaterialTable::new(
            vec![crate::materials::Material {
                name: "m".into(),
                density: 1000.0,
                shear_modulus: 1e7,
                poisson: 0.25,
            }],
            hoogoven_core::contact::NormalForceLimit::None,
            |_, _| crate::materials::Interaction {
                restitution: 0.5,
                static_friction: 0.5,
                rolling_friction: 0.0,
            },
        );
        let mut w = World::new(materials, WallSet::default(), Vec3::zeros(), 0.01);
        assert!(w.periodic_shifts().is_empty());
        w.set_periodic([Some((0.0, 2.0)), Some((-0.05, 0.05)), None]);
        let s = w.periodic_shifts();
        assert_eq!(s.len(), 8);
        assert!(s.contains(&Vec3::new(2.0, -0.1, 0.0)));
        assert!(s.contains(&Vec3::new(0.0, 0.1, 0.0)));
        assert!(!s.contains(&Vec3::zeros()));
    }
}

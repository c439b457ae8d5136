//! Rigid clumps: bodies made of overlapping member spheres.
//!
//! Owns: the body columns (centre of mass, velocity, orientation quaternion,
//! angular momentum, principal inertia, mass), the member table (which
//! spheres, at which body-frame offsets) and rigid-body integration.
//! Must not: compute contacts; members are ordinary spheres in the
//! `ParticleSet` carrying their body index, and contacts inside a body are
//! excluded by the neighbor search.

use crate::particles::ParticleSet;
use crate::{Quat, Vec3};
use nalgebra::{Matrix3, UnitQuaternion};

/// The clumps of a scene.
#[derive(Clone, Debug, Default)]
pub struct BodySet {
    /// Stable id, unique over the run.
    pub id: Vec<u64>,
    /// Centre of mass [m].
    pub pos: Vec<Vec3>,
    /// Velocity of the centre of mass [m/s].
    pub vel: Vec<Vec3>,
    /// Orientation (body frame -> world frame), |q| = 1.
    pub quat: Vec<Quat>,
    /// Angular momentum about the centre of mass, world frame [kg m^2/s].
    pub ang_mom: Vec<Vec3>,
    /// Angular velocity, world frame [rad/s] (derived from `ang_mom`).
    pub omega: Vec<Vec3>,
    /// Principal moments of inertia, body frame [kg m^2].
    pub inertia: Vec<Vec3>,
    /// Mass [kg].
    pub mass: Vec<f64>,
    /// Total force on the body in this step [N].
    pub force: Vec<Vec3>,
    /// Total torque about the centre of mass [N m].
    pub torque: Vec<Vec3>,
    /// Template (shape) index of the body.
    pub template: Vec<u16>,
    /// Members of body `b`: `member_start[b]..member_start[b+1]`.
    pub member_start: Vec<u32>,
    /// Dense particle index of each member (kept current on reorders).
    pub member_particle: Vec<u32>,
    /// Member centre in the body frame, relative to the centre of mass [m].
    pub member_offset: Vec<Vec3>,
}

/// A rigid body to add, its members given in the body (principal) frame.
#[derive(Clone, Debug)]
pub struct BodyInit {
    pub pos: Vec3,
    pub vel: Vec3,
    pub quat: Quat,
    pub omega: Vec3,
    pub mass: f64,
    pub inertia: Vec3,
    pub template: u16,
}

impl BodySet {
    pub fn len(&self) -> usize {
        self.id.len()
    }

    pub fn is_empty(&self) -> bool {
        self.id.is_empty()
    }

    /// Adds a body whose members are the spheres `particles` (already pushed
    /// into the particle set) at body-frame `offsets`.
    pub fn push(&mut self, id: u64, b: &BodyInit, particles: &[u32], offsets: &[Vec3]) -> u32 {
        if self.member_start.is_empty() {
            self.member_start.push(0);
        }
        let ang_mom = world_inertia_times(&b.quat, &b.inertia, &b.omega);
        self.id.push(id);
        self.pos.push(b.pos);
        self.vel.push(b.vel);
        self.quat.push(b.quat);
        self.ang_mom.push(ang_mom);
        self.omega.push(b.omega);
        self.inertia.push(b.inertia);
        self.mass.push(b.mass);
        self.force.push(Vec3::zeros());
        self.torque.push(Vec3::zeros());
        self.template.push(b.template);
        self.member_particle.extend_from_slice(particles);
        self.member_offset.extend_from_slice(offsets);
        self.member_start.push(self.member_particle.len() as u32);
        (self.id.len() - 1) as u32
    }

    /// Member range of body `b` into `member_particle` / `member_offset`.
    #[inline]
    pub fn members(&self, b: usize) -> core::ops::Range<usize> {
        self.member_start[b] as usize..self.member_start[b + 1] as usize
    }

    /// Whether sphere `i` is the first member of body `b`: loops over the
    /// spheres that handle each clump once do so at its first member.
    #[inline]
    pub fn is_first_member(&self, b: usize, i: usize) -> bool {
        self.member_particle[self.member_start[b] as usize] as usize == i
    }

    /// Renumbers member particle indices after the particle set was permuted
    /// or compacted: `old_to_new[old] = new`.
    pub fn remap_particles(&mut self, old_to_new: &[u32]) {
        for p in &mut self.member_particle {
            *p = old_to_new[*p as usize];
        }
    }

    /// Removes the flagged bodies (their members must be removed from the
    /// particle set by the caller); returns old -> new body index map.
    pub fn retain(&mut self, remove: &[bool]) -> Vec<u32> {
        let n = self.len();
        let mut map = vec![u32::MAX; n];
        let mut out = BodySet::default();
        for b in 0..n {
            if remove[b] {
                continue;
            }
            map[b] = out.len() as u32;
            let r = self.members(b);
            let init = BodyInit {
                pos: self.pos[b],
                vel: self.vel[b],
                quat: self.quat[b],
                omega: self.omega[b],
                mass: self.mass[b],
                inertia: self.inertia[b],
                template: self.template[b],
            };
            let k = out.push(
                self.id[b],
                &init,
                &self.member_particle[r.clone()],
                &self.member_offset[r],
            ) as usize;
            // Keep the exact angular momentum (push recomputes it from omega).
            out.ang_mom[k] = self.ang_mom[b];
            out.force[k] = self.force[b];
            out.torque[k] = self.torque[b];
        }
        *self = out;
        map
    }

    /// Writes member positions, velocities and angular velocities from the
    /// bodies' state.
    pub fn update_members(&self, particles: &mut ParticleSet) {
        for b in 0..self.len() {
            let rot = self.quat[b];
            for k in self.members(b) {
                let p = self.member_particle[k] as usize;
                let arm = rot * self.member_offset[k];
                particles.pos[p] = self.pos[b] + arm;
                particles.vel[p] = self.vel[b] + self.omega[b].cross(&arm);
                particles.omega[p] = self.omega[b];
            }
        }
    }

    /// Sums member forces and torques (about the centre of mass) onto the
    /// bodies, in member order (deterministic).
    pub fn gather_forces(&mut self, particles: &ParticleSet) {
        for b in 0..self.len() {
            let mut f = Vec3::zeros();
            let mut t = Vec3::zeros();
            for k in self.members(b) {
                let p = self.member_particle[k] as usize;
                let arm = particles.pos[p] - self.pos[b];
                f += particles.force[p];
                t += particles.torque[p] + arm.cross(&particles.force[p]);
            }
            self.force[b] = f;
            self.torque[b] = t;
        }
    }

    /// Adds the constant-torque rolling resistance of every body to its
    /// torque (after `gather_forces`): the body's limit is the sum of its
    /// members' `mu_r F_n R_i` in `limit` [N m], resolved on the angular
    /// momentum and spin the body would reach by the next half step
    /// ([`hoogoven_core::contact::cdt_rolling_torque_implicit`]).
    pub fn resolve_constant_torque(&mut self, limit: &[f64], dt: f64) {
        for b in 0..self.len() {
            let m: f64 = self
                .members(b)
                .map(|k| limit[self.member_particle[k] as usize])
                .sum();
            if m <= 0.0 {
                continue;
            }
            let trial = self.ang_mom[b] + self.torque[b] * dt;
            let spin = world_omega(&self.quat[b], &self.inertia[b], &trial);
            self.torque[b] +=
                hoogoven_core::contact::cdt_rolling_torque_implicit(m, &trial, &spin, dt);
        }
    }

    /// First half of the velocity-Verlet step: half kick of velocity and
    /// angular momentum, drift of position and orientation.
    ///
    /// Orientation: a two-stage midpoint rotation with the angular momentum
    /// held fixed over the drift (as in Johnson, Williams & Cleary 2008 and
    /// Omelyan 1998), then renormalised so |q| = 1 to round-off.
    pub fn kick_drift(&mut self, dt: f64, gravity: &Vec3) {
        let h = 0.5 * dt;
        for b in 0..self.len() {
            self.vel[b] += (self.force[b] / self.mass[b] + gravity) * h;
            self.pos[b] += self.vel[b] * dt;
            self.ang_mom[b] += self.torque[b] * h;
            let l = self.ang_mom[b];
            let inertia = self.inertia[b];
            let q0 = self.quat[b];
            let w0 = world_omega(&q0, &inertia, &l);
            let q_half = rotate_by(&q0, &w0, h);
            let w_half = world_omega(&q_half, &inertia, &l);
            let q1 = rotate_by(&q0, &w_half, dt);
            self.quat[b] = q1;
            self.omega[b] = world_omega(&q1, &inertia, &l);
        }
    }

    /// Second half kick, after the new forces are known.
    pub fn kick(&mut self, dt: f64, gravity: &Vec3) {
        let h = 0.5 * dt;
        for b in 0..self.len() {
            self.vel[b] += (self.force[b] / self.mass[b] + gravity) * h;
            self.ang_mom[b] += self.torque[b] * h;
            self.omega[b] = world_omega(&self.quat[b], &self.inertia[b], &self.ang_mom[b]);
        }
    }

    /// Kinetic energy of body `b`, translation plus rotation [J].
    pub fn kinetic_energy(&self, b: usize) -> f64 {
        0.5 * self.mass[b] * self.vel[b].norm_squared() + 0.5 * self.omega[b].dot(&self.ang_mom[b])
    }
}

/// `omega = R I^-1 R^T L` for principal inertia `inertia` [rad/s].
#[inline]
pub fn world_omega(q: &Quat, inertia: &Vec3, ang_mom: &Vec3) -> Vec3 {
    let lb = q.inverse_transform_vector(ang_mom);
    q.transform_vector(&Vec3::new(
        lb.x / inertia.x,
        lb.y / inertia.y,
        lb.z / inertia.z,
    ))
}

/// `L = R I R^T omega` [kg m^2/s].
#[inline]
pub fn world_inertia_times(q: &Quat, inertia: &Vec3, omega: &Vec3) -> Vec3 {
    let wb = q.inverse_transform_vector(omega);
    q.transform_vector(&Vec3::new(
        wb.x * inertia.x,
        wb.y * inertia.y,
        wb.z * inertia.z,
    ))
}

/// Rotates orientation `q` by angular velocity `w` (world frame) over `dt`.
#[inline]
fn rotate_by(q: &Quat, w: &Vec3, dt: f64) -> Quat {
    let step = UnitQuaternion::from_scaled_axis(w * dt);
    let mut r = step * q;
    r.renormalize();
    r
}

/// Mass properties of a clump of overlapping spheres of one density,
/// estimated by counting points of a fine lattice inside the union (overlaps
/// counted once), then diagonalised. Returns (mass, centre of mass, principal
/// inertia, rotation from principal frame to the template frame).
pub fn clump_mass_properties(
    centres: &[Vec3],
    radii: &[f64],
    density: f64,
    resolution: usize,
) -> (f64, Vec3, Vec3, Quat) {
    let mut lo = Vec3::repeat(f64::INFINITY);
    let mut hi = Vec3::repeat(f64::NEG_INFINITY);
    for (c, &r) in centres.iter().zip(radii) {
        lo = lo.inf(&(c - Vec3::repeat(r)));
        hi = hi.sup(&(c + Vec3::repeat(r)));
    }
    let extent = hi - lo;
    let h = extent.max() / resolution as f64;
    let n = [
        (extent.x / h).ceil() as usize,
        (extent.y / h).ceil() as usize,
        (extent.z / h).ceil() as usize,
    ];
    let cell_volume = h * h * h;
    let mut volume = 0.0;
    let mut first = Vec3::zeros();
    let mut second = Matrix3::zeros();
    for ix in 0..n[0] {
        for iy in 0..n[1] {
            for iz in 0..n[2] {
                let p = lo
                    + Vec3::new(
                        (ix as f64 + 0.5) * h,
                        (iy as f64 + 0.5) * h,
                        (iz as f64 + 0.5) * h,
                    );
                let inside = centres
                    .iter()
                    .zip(radii)
                    .any(|(c, &r)| (p - c).norm_squared() <= r * r);
                if inside {
                    volume += cell_volume;
                    first += p * cell_volume;
                    second += p * p.transpose() * cell_volume;
                }
            }
        }
    }
    let mass = density * volume;
    let com = first / volume;
    // Inertia tensor about the centre of mass: I = rho * integral(|r|^2 1 - r r^T).
    let cov = second / volume - com * com.transpose();
    let trace = cov.trace();
    let tensor = (Matrix3::identity() * trace - cov) * mass;
    let eig = nalgebra::SymmetricEigen::new(tensor);
    let mut axes = eig.eigenvectors;
    if axes.determinant() < 0.0 {
        axes.set_column(2, &(-axes.column(2)));
    }
    let rot = nalgebra::Rotation3::from_matrix_unchecked(axes);
    let principal = Vec3::new(eig.eigenvalues[0], eig.eigenvalues[1], eig.eigenvalues[2]);
    (
        mass,
        com,
        principal,
        UnitQuaternion::from_rotation_matrix(&rot),
    )
}

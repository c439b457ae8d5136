//! Time integration of free spheres: velocity Verlet.
//!
//! Owns: the half kicks and the drift of spheres that belong to no body, and
//! the end-of-step resolution of the constant-torque rolling resistance of
//! free spheres.
//! Must not: touch clump members (the clump effect moves them) or ghosts.

use crate::Vec3;
use crate::particles::{NO_BODY, ParticleSet, SPHERE_INERTIA_FACTOR};
use hoogoven_core::contact::cdt_rolling_torque_implicit;
use rayon::prelude::*;

const MIN_LEN: usize = 4096;

/// First half of velocity Verlet: `v += dt/2 a`, `w += dt/2 alpha`, `x += dt v`.
pub fn kick_drift(p: &mut ParticleSet, dt: f64, gravity: &Vec3) {
    let n = p.owned();
    let h = 0.5 * dt;
    let g = *gravity;
    let (force, torque, radius, mass, body) = (
        &p.force[..n],
        &p.torque[..n],
        &p.radius[..n],
        &p.mass[..n],
        &p.body[..n],
    );
    p.pos[..n]
        .par_iter_mut()
        .zip(p.vel[..n].par_iter_mut())
        .zip(p.omega[..n].par_iter_mut())
        .enumerate()
        .with_min_len(MIN_LEN)
        .for_each(|(i, ((x, v), w))| {
            if body[i] != NO_BODY {
                return;
            }
            let inv_m = 1.0 / mass[i];
            *v += (force[i] * inv_m + g) * h;
            *x += *v * dt;
            *w += torque[i] * (h * inv_m / (SPHERE_INERTIA_FACTOR * radius[i] * radius[i]));
        });
}

/// Second half kick after the new forces: `v += dt/2 a`, `w += dt/2 alpha`.
pub fn kick(p: &mut ParticleSet, dt: f64, gravity: &Vec3) {
    let n = p.owned();
    let h = 0.5 * dt;
    let g = *gravity;
    let (force, torque, radius, mass, body) = (
        &p.force[..n],
        &p.torque[..n],
        &p.radius[..n],
        &p.mass[..n],
        &p.body[..n],
    );
    p.vel[..n]
        .par_iter_mut()
        .zip(p.omega[..n].par_iter_mut())
        .enumerate()
        .with_min_len(MIN_LEN)
        .for_each(|(i, (v, w))| {
            if body[i] != NO_BODY {
                return;
            }
            let inv_m = 1.0 / mass[i];
            *v += (force[i] * inv_m + g) * h;
            *w += torque[i] * (h * inv_m / (SPHERE_INERTIA_FACTOR * radius[i] * radius[i]));
        });
}

/// Adds the constant-torque rolling resistance to every free sphere's
/// torque, once every other torque of the step is in `p.torque` (contacts,
/// effects, ghost images folded). `limit[i]` is the sphere's
/// `sum mu_r F_n R_i` [N m] (owned spheres; ghost entries already folded).
///
/// NOTE: with velocity Verlet the torque of this step moves the spin from
/// the half step n+1/2 (now in `omega`) to n+3/2 by `dt T / I`; the law
/// ([`cdt_rolling_torque_implicit`]) is resolved on that trial spin, so a
/// sphere whose other torques stay below its limit stops and stays at rest.
pub fn resolve_constant_torque(p: &mut ParticleSet, limit: &[f64], dt: f64) {
    let n = p.owned();
    let (omega, radius, mass, body) = (&p.omega[..n], &p.radius[..n], &p.mass[..n], &p.body[..n]);
    p.torque[..n]
        .par_iter_mut()
        .enumerate()
        .with_min_len(MIN_LEN)
        .for_each(|(i, t)| {
            if body[i] != NO_BODY || limit[i] <= 0.0 {
                return;
            }
            let inertia = SPHERE_INERTIA_FACTOR * mass[i] * radius[i] * radius[i];
            let trial = omega[i] + *t * (dt / inertia);
            *t += cdt_rolling_torque_implicit(limit[i], &(trial * inertia), &trial, dt);
        });
}

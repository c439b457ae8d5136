//! Hertz-Mindlin (no slip) contact: normal force with damping, tangential
//! spring with history, tangential damping and the Coulomb limit.
//!
//! Owns: the force of one contact given its kinematics and the caller-owned
//! tangential spring. Must not: decide whether two bodies touch (geometry
//! does) or store history itself.
//!
//! Equations (EDEM manual "Hertz-Mindlin (no slip)"; LIGGGHTS
//! `normal_model_hertz.h`, `tangential_model_history.h`; Mindlin &
//! Deresiewicz 1953; Tsuji et al. 1992):
//! - `F_n = 4/3 E* sqrt(R*) delta^(3/2)`, `S_n = 2 E* sqrt(R* delta)`
//! - `F_n^d = -2 sqrt(5/6) beta sqrt(S_n m*) v_n`
//! - `S_t = 8 G* sqrt(R* delta)`, `F_t = -S_t delta_t`,
//!   `F_t^d = -2 sqrt(5/6) beta sqrt(S_t m*) v_t`, `|F_t| <= mu_s F_n`.
//!
//! Sign conventions: `normal` is the unit vector from body i to body j; the
//! relative velocity is that of i's contact point minus j's, so `v_n > 0`
//! while the bodies approach. Forces are returned as the force on i; j
//! receives the opposite.

use crate::Vec3;

/// `2 sqrt(5/6)`, the damping factor of the Tsuji / EDEM Hertz model.
const DAMPING_FACTOR: f64 = 1.825_741_858_350_553_8;

/// Whether the total normal force may become attractive near the end of a
/// damped contact.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NormalForceLimit {
    /// The damped force is used as it is, also when it pulls (EDEM and
    /// LIGGGHTS default). With this convention the restitution obtained is
    /// the requested one for every `e` (the `beta` law is exact for it).
    #[default]
    None,
    /// The total normal force is clipped at zero (no attraction). The
    /// restitution obtained is then higher than requested at low `e`
    /// (about 0.25 for a requested 0.1).
    NonAttractive,
}

/// Coefficients of one Hertz-Mindlin material pair, computed once when a
/// scene is built.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HertzMindlinParams {
    /// Effective Young's modulus E* [Pa].
    pub e_star: f64,
    /// Effective shear modulus G* [Pa].
    pub g_star: f64,
    /// Damping ratio beta from the restitution, in `[-1, 0]` [-].
    pub beta: f64,
    /// Static (sliding) friction coefficient [-].
    pub mu_s: f64,
    /// Normal force clipping convention.
    pub limit: NormalForceLimit,
}

/// Geometry and motion of one contact, as seen from body i.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactKinematics {
    /// Unit normal from i to j [-].
    pub normal: Vec3,
    /// Overlap `delta_n > 0` [m].
    pub overlap: f64,
    /// Velocity of i's contact point minus j's [m/s].
    pub relative_velocity: Vec3,
    /// Effective radius R* [m].
    pub r_eff: f64,
    /// Effective mass m* [kg].
    pub m_eff: f64,
}

/// Result of one contact evaluation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactForce {
    /// Total contact force on body i [N]; j receives `-force`.
    pub force: Vec3,
    /// Signed total normal force, positive when repulsive [N].
    pub normal_force: f64,
    /// Elastic (undamped) normal force `4/3 E* sqrt(R*) delta^1.5` [N].
    pub elastic_normal_force: f64,
    /// Normal stiffness `S_n` [N/m].
    pub normal_stiffness: f64,
    /// True when the tangential force sits at the Coulomb limit.
    pub sliding: bool,
}

/// Elastic Hertz normal force `4/3 E* sqrt(R*) delta^(3/2)` [N]; zero for
/// `delta <= 0`.
#[inline]
pub fn hertz_normal_force(e_star: f64, r_eff: f64, overlap: f64) -> f64 {
    if overlap <= 0.0 {
        return 0.0;
    }
    4.0 / 3.0 * e_star * libm::sqrt(r_eff * overlap) * overlap
}

/// Hertz normal stiffness `S_n = 2 E* sqrt(R* delta)` [N/m].
#[inline]
pub fn hertz_normal_stiffness(e_star: f64, r_eff: f64, overlap: f64) -> f64 {
    2.0 * e_star * libm::sqrt(r_eff * overlap.max(0.0))
}

/// Mindlin tangential stiffness `S_t = 8 G* sqrt(R* delta)` [N/m].
#[inline]
pub fn mindlin_tangential_stiffness(g_star: f64, r_eff: f64, overlap: f64) -> f64 {
    8.0 * g_star * libm::sqrt(r_eff * overlap.max(0.0))
}

/// Viscous damping coefficient `-2 sqrt(5/6) beta sqrt(S m*)` [kg/s], >= 0
/// for `beta <= 0`; multiply by the relative velocity and negate for the
/// damping force on i.
#[inline]
pub fn hertz_damping_coefficient(beta: f64, stiffness: f64, m_eff: f64) -> f64 {
    -DAMPING_FACTOR * beta * libm::sqrt(stiffness * m_eff)
}

/// Rotates a stored tangential vector into the plane normal to `normal`,
/// keeping its length (the contact plane turns as the bodies roll).
///
/// A vector parallel to the normal has no tangential part and becomes zero.
#[inline]
pub fn rotate_into_tangent_plane(stored: Vec3, normal: &Vec3) -> Vec3 {
    let old_len2 = stored.norm_squared();
    if old_len2 == 0.0 {
        return stored;
    }
    let projected = stored - normal * normal.dot(&stored);
    let new_len2 = projected.norm_squared();
    if new_len2 == 0.0 {
        return Vec3::zeros();
    }
    projected * libm::sqrt(old_len2 / new_len2)
}

/// Hertz-Mindlin (no slip) force on body i for one step of length `dt` [s].
///
/// `spring` is the accumulated tangential displacement `delta_t` [m] of this
/// contact, owned by the caller: zero when the contact starts, updated here
/// (rotated into the current tangent plane, advanced by `v_t dt`, and
/// rescaled to the Coulomb limit while sliding). Requires `overlap > 0`;
/// a non-positive overlap returns zero force and resets the spring.
#[inline]
pub fn hertz_mindlin_force(
    params: &HertzMindlinParams,
    kin: &ContactKinematics,
    spring: &mut Vec3,
    dt: f64,
) -> ContactForce {
    hertz_mindlin_force_with_lead(params, kin, spring, dt, 0.0)
}

/// Hertz-Mindlin (no slip) force for a leapfrog / velocity-Verlet caller
/// whose `kin.relative_velocity` is the half-step velocity `v(n+1/2)` [m/s]
/// while the positions (and so the overlap) are those of step `n+1`.
///
/// Fed to the dashpot, the half-step velocity lags the force by `dt/2`,
/// which makes the restitution obtained first-order low in `dt/t_c`
/// (-11 % for a requested 0.1 at 23 steps per impact). Here the normal
/// dashpot sees instead the end-of-step normal velocity of this contact's
/// own two-body motion, with the dashpot taken implicitly (backward Euler
/// over the half kick `h = dt/2`):
///
/// `v_n(n+1) = v_n(n+1/2) - h/m* (F_el + c_n v_n(n+1))`, i.e.
/// `v_n(n+1) = (v_n(n+1/2) - h F_el/m*) / (1 + h c_n/m*)`,
///
/// and `F_n = F_el + c_n v_n(n+1)`. Other contacts of the two bodies are
/// left out of the prediction. The scheme is the explicit one with the
/// elastic force scaled by `1 - h c'/m*` and the damping coefficient
/// reduced to `c' = c_n/(1 + h c_n/m*)`: neither can exceed its explicit
/// value, so it is never less stable, and heavy damping (e -> 0) cannot
/// make it unstable. In a 1-D Hertz impact at 20 steps per contact the
/// restitution error falls from -11.6 % to -0.1 % (e = 0.1) and from
/// -97 % to -4.5 % (e = 1e-4). The tangential spring and its dashpot keep
/// the half-step velocity (the spring increment must be `v_t dt` with the
/// velocity of the step). Same conventions and result as
/// [`hertz_mindlin_force`].
#[inline]
pub fn hertz_mindlin_force_half_step(
    params: &HertzMindlinParams,
    kin: &ContactKinematics,
    spring: &mut Vec3,
    dt: f64,
) -> ContactForce {
    hertz_mindlin_force_with_lead(params, kin, spring, dt, 0.5 * dt)
}

/// Both forms: `lead` [s] is the time over which the normal dashpot
/// velocity is predicted (0: the velocity as given).
#[inline]
fn hertz_mindlin_force_with_lead(
    params: &HertzMindlinParams,
    kin: &ContactKinematics,
    spring: &mut Vec3,
    dt: f64,
    lead: f64,
) -> ContactForce {
    if kin.overlap <= 0.0 {
        *spring = Vec3::zeros();
        return ContactForce {
            force: Vec3::zeros(),
            normal_force: 0.0,
            elastic_normal_force: 0.0,
            normal_stiffness: 0.0,
            sliding: false,
        };
    }
    let n = &kin.normal;
    let root = libm::sqrt(kin.r_eff * kin.overlap);
    // Normal part.
    let s_n = 2.0 * params.e_star * root;
    let f_elastic = 4.0 / 3.0 * params.e_star * root * kin.overlap;
    let v_n = kin.relative_velocity.dot(n);
    let c_n = hertz_damping_coefficient(params.beta, s_n, kin.m_eff);
    let v_damp = if lead > 0.0 {
        let k = lead / kin.m_eff;
        (v_n - k * f_elastic) / (1.0 + k * c_n)
    } else {
        v_n
    };
    let mut f_n = f_elastic + c_n * v_damp;
    if params.limit == NormalForceLimit::NonAttractive && f_n < 0.0 {
        f_n = 0.0;
    }
    // Tangential part.
    let v_t = kin.relative_velocity - n * v_n;
    let mut delta_t = rotate_into_tangent_plane(*spring, n);
    delta_t += v_t * dt;
    let s_t = 8.0 * params.g_star * root;
    let c_t = hertz_damping_coefficient(params.beta, s_t, kin.m_eff);
    let mut f_t = -(delta_t * s_t) - v_t * c_t;
    let f_t_max = params.mu_s * f_n.max(0.0);
    let f_t_len2 = f_t.norm_squared();
    let sliding = f_t_len2 > f_t_max * f_t_max;
    if sliding {
        // NOTE: at the limit the spring carries the whole force and the
        // damping is dropped, so the stored displacement reproduces the
        // limit force in the next step (LIGGGHTS convention).
        let len = libm::sqrt(f_t_len2);
        f_t *= f_t_max / len;
        delta_t = if s_t > 0.0 { -f_t / s_t } else { Vec3::zeros() };
    }
    *spring = delta_t;
    ContactForce {
        force: f_t - n * f_n,
        normal_force: f_n,
        elastic_normal_force: f_elastic,
        normal_stiffness: s_n,
        sliding,
    }
}

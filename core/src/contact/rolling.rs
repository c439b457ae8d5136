//! Rolling resistance of a contact.
//!
//! Owns: the EDEM standard constant directional torque (CDT) model (per
//! contact, and resolved implicitly per body) and the
//! elastic-plastic spring-dashpot (EPSD, "type C") model of Ai et al. (2011).
//! Must not: store history; the EPSD spring torque is caller-owned.

use crate::Vec3;
use crate::contact::hertz::rotate_into_tangent_plane;

/// Constant directional torque (EDEM standard rolling friction) on body i [N m]:
/// `tau_i = -mu_r F_n R_i w_i / |w_i|`, `R_i` the distance from i's centre to
/// the contact point and `w_i` i's own angular velocity.
///
/// The torque opposes rotation but must not reverse it within one step, which
/// is what makes CDT chatter around `w = 0`: its magnitude is therefore
/// bounded by `stop_torque` [N m], the torque that would bring the spin to
/// rest in one step (`I |w| / dt`, or a share of it when several contacts
/// act), given by the caller. Zero for `w = 0` or `F_n <= 0`.
/// Source: EDEM manual "Rolling friction"; Ai et al., Powder Technol. 206 (2011) 269, model A.
#[inline]
pub fn cdt_rolling_torque(
    mu_r: f64,
    normal_force: f64,
    lever_arm: f64,
    angular_velocity: &Vec3,
    stop_torque: f64,
) -> Vec3 {
    let w2 = angular_velocity.norm_squared();
    if w2 == 0.0 || normal_force <= 0.0 {
        return Vec3::zeros();
    }
    let magnitude = (mu_r * normal_force * lever_arm).min(stop_torque.max(0.0));
    angular_velocity * (-magnitude / libm::sqrt(w2))
}

/// Constant directional torque resolved implicitly over one step, for a
/// whole body [N m]: the EDEM law `tau = -M w/|w|`, `M = sum mu_r F_n R_i`
/// over the body's contacts (`limit` [N m]), taken at the end of the step
/// (backward Euler on the set-valued law, as Moreau-Jean time stepping
/// treats Coulomb friction): with `L* = L + dt T_other` the angular momentum
/// [kg m^2/s] the body would reach by the next half step without rolling
/// resistance, and `w*` [rad/s] the angular velocity it gives,
/// - `|L*| <= M dt`: the resistance holds the body: `tau = -L*/dt`
///   (the spin is zero after the step, and stays zero while the other
///   torques stay below `M`: static rolling resistance);
/// - otherwise `tau = -M w*/|w*|`, the full torque against the spin.
///
/// `|tau| <= M` always, and the torque never reverses the spin. Explicit
/// CDT (direction of the current spin) chatters at `w = 0`; bounded by the
/// torque that stops the spin alone (`I |w| / dt`) it turns into a viscous
/// torque and a body on a slope below `mu_r` creeps at `T dt / I` instead
/// of stopping. For a sphere `L* = I w*`. Zero for `limit <= 0`.
/// Source: EDEM manual "Rolling friction"; Ai et al. 2011, model A;
/// Jean, Comput. Methods Appl. Mech. Engrg. 177 (1999) 235.
#[inline]
pub fn cdt_rolling_torque_implicit(
    limit: f64,
    trial_momentum: &Vec3,
    trial_spin: &Vec3,
    dt: f64,
) -> Vec3 {
    if limit.is_nan() || limit <= 0.0 || dt.is_nan() || dt <= 0.0 {
        return Vec3::zeros();
    }
    let l2 = trial_momentum.norm_squared();
    let cap = limit * dt;
    if l2 <= cap * cap {
        return -trial_momentum / dt;
    }
    let w2 = trial_spin.norm_squared();
    if w2 == 0.0 {
        return Vec3::zeros();
    }
    trial_spin * (-limit / libm::sqrt(w2))
}

/// Rolling stiffness of the EPSD model, `k_r = 2.25 k_n mu_r^2 R*^2` [N m / rad],
/// `k_n` the secant normal stiffness [N/m] (`4/3 E* sqrt(R* delta)` for Hertz).
/// Source: Ai et al. 2011, eq. 14; LIGGGHTS `rolling_model_epsd.h`.
#[inline]
pub fn epsd_rolling_stiffness(normal_secant_stiffness: f64, mu_r: f64, r_eff: f64) -> f64 {
    2.25 * normal_secant_stiffness * mu_r * mu_r * r_eff * r_eff
}

/// Equivalent moment of inertia for relative rotation of the EPSD model [kg m^2]:
/// `I_r = 1 / (1/(I_i + m_i R_i^2) + 1/(I_j + m_j R_j^2))` with `I = 0.4 m R^2`,
/// i.e. `1.4 (m_i R_i^2 m_j R_j^2) / (m_i R_i^2 + m_j R_j^2)`.
/// A wall (`m_j = inf`) gives `1.4 m_i R_i^2`. Source: Ai et al. 2011, eq. 15.
#[inline]
pub fn epsd_rolling_inertia(m_i: f64, r_i: f64, m_j: f64, r_j: f64) -> f64 {
    let a = m_i * r_i * r_i;
    let b = m_j * r_j * r_j;
    if !b.is_finite() {
        return 1.4 * a;
    }
    if !a.is_finite() {
        return 1.4 * b;
    }
    1.4 * a * b / (a + b)
}

/// Coefficients of the EPSD model for one contact at its current overlap.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EpsdContact {
    /// Rolling friction coefficient mu_r [-].
    pub mu_r: f64,
    /// Viscous damping ratio eta of the rolling dashpot [-] (0.3 in Ai et al.).
    pub damping_ratio: f64,
    /// Effective radius R* [m].
    pub r_eff: f64,
    /// Rolling stiffness k_r [N m / rad].
    pub stiffness: f64,
    /// Equivalent moment of inertia I_r [kg m^2].
    pub inertia: f64,
    /// Normal force, positive when repulsive [N].
    pub normal_force: f64,
}

/// EPSD rolling torque on body i for one step [N m]; body j receives the opposite.
///
/// `relative_angular_velocity` is `w_i - w_j` [rad/s]; only its part in the
/// contact plane rolls. `spring` is the stored spring torque M_k [N m], owned
/// by the caller (zero at contact onset): rotated into the current contact
/// plane, incremented by `-k_r w_r dt`, capped at `mu_r R* |F_n|`. Once capped
/// (full mobilisation) the dashpot is off:
/// `M = M_k + M_d`, `M_d = -eta 2 sqrt(I_r k_r) w_r` below the cap.
/// Source: Ai et al. 2011, eqs. 12-17 (model C).
#[inline]
pub fn epsd_rolling_torque(
    contact: &EpsdContact,
    normal: &Vec3,
    relative_angular_velocity: &Vec3,
    spring: &mut Vec3,
    dt: f64,
) -> Vec3 {
    let w = relative_angular_velocity;
    let w_r = w - normal * normal.dot(w);
    let mut m_k = rotate_into_tangent_plane(*spring, normal);
    m_k -= w_r * (contact.stiffness * dt);
    let m_max = contact.mu_r * contact.r_eff * libm::fabs(contact.normal_force);
    let len2 = m_k.norm_squared();
    if len2 > m_max * m_max {
        m_k *= m_max / libm::sqrt(len2);
        *spring = m_k;
        return m_k;
    }
    *spring = m_k;
    let c_r = contact.damping_ratio * 2.0 * libm::sqrt(contact.inertia * contact.stiffness);
    m_k - w_r * c_r
}

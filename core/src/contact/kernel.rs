//! The contact kernel: Hertz normal force, Tsuji damping and Mindlin
//! tangential force with its Coulomb limit, from per-pair constants
//! resolved once per material pair.
//!
//! Owns: [`PairConstants`] (the constants of one material pair, computed
//! once when a scene is built) and [`contact_force`], the one function every
//! sphere-sphere and sphere-wall contact of the simulator goes through.
//! Must not: know indices, lists or walls; history arrives as caller-owned
//! plain values.
//!
//! Sub-model slots, as LAMMPS `pair granular` composes them:
//! - normal: Hertz, `F_el = 4/3 E* sqrt(R*) delta^(3/2)` ([`super::hertz`]);
//! - damping: Tsuji (`c = -2 sqrt(5/6) beta sqrt(S m*)`), the dashpot fed
//!   the predicted end-of-step velocity (below);
//! - tangential: Mindlin spring with history and Coulomb limit, or none
//!   (`mu_s = 0` makes the contact frictionless and keeps no spring);
//! - normal limit: none (the damped force may pull, EDEM/LIGGGHTS) or
//!   non-attractive.
//! Rolling resistance is the simulator's own slot (it needs both bodies'
//! spins and inertias): see `hoogoven-fullsim`'s force pass.
//!
//! The arithmetic is laid out for speed (EDEM manual; LIGGGHTS
//! `normal_model_hertz.h`; LAMMPS `gran_sub_mod_normal.cpp`): one square
//! root for `sqrt(R* delta)`, one for the damping (`c_t / c_n = sqrt(4 G*/E*)`
//! is a constant of the pair), and the tangential rescaling only where the
//! spring exists.

use crate::Vec3;
use crate::contact::hertz::{HertzMindlinParams, NormalForceLimit};

/// `2 sqrt(5/6)`, the damping factor of the Tsuji / EDEM Hertz model.
const DAMPING_FACTOR: f64 = 1.825_741_858_350_553_8;

/// Constants of one material pair, computed once [`PairConstants::new`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairConstants {
    /// `4/3 E*` [Pa]: `F_el = k_el sqrt(R* delta) delta`.
    pub k_el: f64,
    /// `8 G*` [Pa]: `S_t = k_t sqrt(R* delta)`.
    pub k_t: f64,
    /// `-2 sqrt(5/6) beta sqrt(2 E*)` [Pa^0.5]: `c_n = d_n sqrt(sqrt(R* delta) m*)`.
    pub d_n: f64,
    /// `-2 sqrt(5/6) beta sqrt(8 G*)` [Pa^0.5]: `c_t = d_t sqrt(sqrt(R* delta) m*)`.
    pub d_t: f64,
    /// Static (sliding) friction coefficient [-].
    pub mu_s: f64,
    /// Rolling friction coefficient [-].
    pub mu_r: f64,
    /// Whether the total normal force is clipped at zero.
    pub non_attractive: bool,
}

impl PairConstants {
    /// Resolves the Hertz-Mindlin coefficients of a pair and its rolling
    /// friction into the kernel's constants.
    pub fn new(hm: &HertzMindlinParams, mu_r: f64) -> Self {
        let scale = -DAMPING_FACTOR * hm.beta;
        PairConstants {
            k_el: 4.0 / 3.0 * hm.e_star,
            k_t: 8.0 * hm.g_star,
            d_n: scale * libm::sqrt(2.0 * hm.e_star),
            d_t: scale * libm::sqrt(8.0 * hm.g_star),
            mu_s: hm.mu_s,
            mu_r,
            non_attractive: hm.limit == NormalForceLimit::NonAttractive,
        }
    }
}

/// One contact as the kernel sees it, from body i.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KernelInput {
    /// Unit normal from i to j [-].
    pub normal: Vec3,
    /// Overlap `delta > 0` [m].
    pub overlap: f64,
    /// Velocity of i's contact point minus j's at the half step [m/s].
    pub relative_velocity: Vec3,
    /// Effective radius R* [m].
    pub r_eff: f64,
    /// Effective mass m* [kg].
    pub m_eff: f64,
}

/// What the kernel returns of one contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KernelOutput {
    /// Total contact force on i [N]; j receives the opposite.
    pub force: Vec3,
    /// Signed total normal force, positive when repulsive [N].
    pub normal_force: f64,
    /// Elastic normal force [N].
    pub elastic_normal_force: f64,
    /// True when the tangential force sits at the Coulomb limit.
    pub sliding: bool,
}

/// Caller-owned history of one contact.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct KernelHistory {
    /// Accumulated tangential displacement `delta_t` [m].
    pub spring: Vec3,
    /// Dashpot predictor state `v_n - dt F_n / m*` of the previous step
    /// [m/s]; meaningful only when `carried` is true.
    pub predictor: f64,
}

/// Hertz-Mindlin force of one contact for a velocity-Verlet caller: the
/// overlap is that of step `n+1`, `relative_velocity` that of the half step
/// `n+1/2`, `dt` [s] the step.
///
/// The normal dashpot is fed the predicted end-of-step normal velocity,
/// with this contact's own force taken implicitly (backward Euler over the
/// half kick `h = dt/2`) and every other force on the two bodies (gravity,
/// other contacts, drag) at its value of the previous step:
///
/// `v_n(n+1) = v_n(n+1/2) + h a_ext - h (F_el + c_n v_n(n+1)) / m*`,
///
/// `a_ext` the relative normal acceleration from all other forces. It is
/// measured from the previous step: the normal velocity changed by
/// `dt a(n)` over it (`a(n)` every force, this contact's included), and
/// this contact's part of that was `-F_n(n)/m*`, so
/// `h a_ext = (v_n(n+1/2) - q) / 2`, with `q = v_n(n-1/2) - dt F_n(n)/m*`
/// kept in [`KernelHistory::predictor`]. At rest every velocity is zero and
/// `q = -dt F_n/m*`: the dashpot then carries nothing and the contact holds
/// exactly its elastic load (leaving `a_ext` out, as the earlier predictor
/// did, made a resting contact carry `F_el / (1 + h c_n / m*)`, 2.4 % under
/// its load at e = 0.1). In a two-body impact `a_ext = 0` and the scheme
/// is the implicit one: the restitution error at 20 steps per contact is
/// -0.1 % (e = 0.1) where the half-step velocity alone gives -11.6 %.
/// A contact that is new this step (`carried = false`) takes `a_ext = 0`.
///
/// The tangential spring and its dashpot use the half-step velocity (the
/// spring increment is `v_t dt` with the velocity of the step); at the
/// Coulomb limit the spring is rescaled to carry the limit force and the
/// tangential damping is dropped (LIGGGHTS convention). `overlap` must be
/// positive.
#[inline(always)]
pub fn contact_force(
    c: &PairConstants,
    inp: &KernelInput,
    hist: &mut KernelHistory,
    carried: bool,
    dt: f64,
) -> KernelOutput {
    let n = &inp.normal;
    let h = 0.5 * dt;
    let root = libm::sqrt(inp.r_eff * inp.overlap);
    let f_el = c.k_el * root * inp.overlap;
    let sq = libm::sqrt(root * inp.m_eff);
    let c_n = c.d_n * sq;
    let v_n = inp.relative_velocity.dot(n);
    let ext = if carried { 0.5 * (v_n - hist.predictor) } else { 0.0 };
    let k = h / inp.m_eff;
    let v_damp = (v_n + ext - k * f_el) / (1.0 + k * c_n);
    let mut f_n = f_el + c_n * v_damp;
    if c.non_attractive && f_n < 0.0 {
        f_n = 0.0;
    }
    hist.predictor = v_n - dt * f_n / inp.m_eff;
    let mut force = -(n * f_n);
    let mut sliding = false;
    if c.mu_s > 0.0 {
        let v_t = inp.relative_velocity - n * v_n;
        let mut s = hist.spring;
        let old2 = s.norm_squared();
        if old2 > 0.0 {
            let p = s - n * n.dot(&s);
            let new2 = p.norm_squared();
            s = if new2 > 0.0 {
                p * libm::sqrt(old2 / new2)
            } else {
                Vec3::zeros()
            };
        }
        s += v_t * dt;
        let s_t = c.k_t * root;
        let c_t = c.d_t * sq;
        let mut f_t = -(s * s_t) - v_t * c_t;
        let f_max = c.mu_s * f_n.max(0.0);
        let len2 = f_t.norm_squared();
        if len2 > f_max * f_max {
            sliding = true;
            f_t *= f_max / libm::sqrt(len2);
            s = if s_t > 0.0 { -f_t / s_t } else { Vec3::zeros() };
        }
        hist.spring = s;
        force += f_t;
    }
    KernelOutput {
        force,
        normal_force: f_n,
        elastic_normal_force: f_el,
        sliding,
    }
}

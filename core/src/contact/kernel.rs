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
use crate::contact::hertz::{ContactKinematics, HertzMindlinParams, NormalForceLimit};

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

/// The square root the kernel uses: `libm` here (no_std), the processor's
/// instruction in the simulator (which the compiler can vectorise). Both
/// are correctly rounded, so they give the same bits.
pub trait Sqrt {
    fn sqrt(x: f64) -> f64;
}

/// [`Sqrt`] by `libm`.
pub struct LibmSqrt;

impl Sqrt for LibmSqrt {
    #[inline(always)]
    fn sqrt(x: f64) -> f64 {
        libm::sqrt(x)
    }
}

/// `L` contacts side by side (structure of arrays), in and out of
/// [`contact_force_lanes`]. Every field is per lane.
#[derive(Clone, Copy, Debug)]
pub struct KernelLanes<const L: usize> {
    /// Unit normal from i to j [-].
    pub n: [[f64; L]; 3],
    /// Overlap `delta > 0` [m].
    pub overlap: [f64; L],
    /// Velocity of i's contact point minus j's at the half step [m/s].
    pub v: [[f64; L]; 3],
    /// Effective radius R* [m] and mass m* [kg].
    pub r_eff: [f64; L],
    pub m_eff: [f64; L],
    /// The pair's [`PairConstants`], lane by lane.
    pub k_el: [f64; L],
    pub k_t: [f64; L],
    pub d_n: [f64; L],
    pub d_t: [f64; L],
    pub mu_s: [f64; L],
    pub non_attractive: [bool; L],
    /// History in and out: tangential spring [m] and dashpot predictor
    /// [m/s] ([`KernelHistory`]), and whether it is carried from the last
    /// step.
    pub spring: [[f64; L]; 3],
    pub predictor: [f64; L],
    pub carried: [bool; L],
    /// Out: total force on i [N], signed normal force [N], elastic normal
    /// force [N], and whether the contact slides.
    pub force: [[f64; L]; 3],
    pub normal_force: [f64; L],
    pub elastic_normal_force: [f64; L],
    pub sliding: [bool; L],
}

impl<const L: usize> Default for KernelLanes<L> {
    fn default() -> Self {
        let z = [0.0; L];
        KernelLanes {
            n: [z; 3],
            overlap: z,
            v: [z; 3],
            r_eff: z,
            m_eff: z,
            k_el: z,
            k_t: z,
            d_n: z,
            d_t: z,
            mu_s: z,
            non_attractive: [false; L],
            spring: [z; 3],
            predictor: z,
            carried: [false; L],
            force: [z; 3],
            normal_force: z,
            elastic_normal_force: z,
            sliding: [false; L],
        }
    }
}

impl<const L: usize> KernelLanes<L> {
    /// Puts the constants of `c` into lane `l`.
    #[inline(always)]
    pub fn set_constants(&mut self, l: usize, c: &PairConstants) {
        self.k_el[l] = c.k_el;
        self.k_t[l] = c.k_t;
        self.d_n[l] = c.d_n;
        self.d_t[l] = c.d_t;
        self.mu_s[l] = c.mu_s;
        self.non_attractive[l] = c.non_attractive;
    }
}

/// Hertz-Mindlin force of one contact for a velocity-Verlet caller: the
/// overlap is that of step `n+1`, `relative_velocity` that of the half step
/// `n+1/2`, `dt` [s] the step. [`contact_force_lanes`] with one lane.
#[inline(always)]
pub fn contact_force(
    c: &PairConstants,
    inp: &ContactKinematics,
    hist: &mut KernelHistory,
    carried: bool,
    dt: f64,
) -> KernelOutput {
    contact_force_with::<LibmSqrt>(c, inp, hist, carried, dt)
}

/// [`contact_force`] with a chosen square root.
#[inline(always)]
pub fn contact_force_with<S: Sqrt>(
    c: &PairConstants,
    inp: &ContactKinematics,
    hist: &mut KernelHistory,
    carried: bool,
    dt: f64,
) -> KernelOutput {
    let mut k = KernelLanes::<1>::default();
    for d in 0..3 {
        k.n[d][0] = inp.normal[d];
        k.v[d][0] = inp.relative_velocity[d];
        k.spring[d][0] = hist.spring[d];
    }
    k.overlap[0] = inp.overlap;
    k.r_eff[0] = inp.r_eff;
    k.m_eff[0] = inp.m_eff;
    k.set_constants(0, c);
    k.predictor[0] = hist.predictor;
    k.carried[0] = carried;
    contact_force_lanes::<S, 1>(&mut k, dt);
    hist.spring = Vec3::new(k.spring[0][0], k.spring[1][0], k.spring[2][0]);
    hist.predictor = k.predictor[0];
    KernelOutput {
        force: Vec3::new(k.force[0][0], k.force[1][0], k.force[2][0]),
        normal_force: k.normal_force[0],
        elastic_normal_force: k.elastic_normal_force[0],
        sliding: k.sliding[0],
    }
}

/// Hertz-Mindlin force of `L` contacts at once, each lane as
/// [`contact_force`] describes; the one kernel of the simulator.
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
/// kept in the predictor. At rest every velocity is zero and
/// `q = -dt F_n/m*`: the dashpot then carries nothing and the contact holds
/// exactly its elastic load (leaving `a_ext` out, as the earlier predictor
/// did, made a resting contact carry `F_el / (1 + h c_n / m*)`, 2.4 % under
/// its load at e = 0.1). In a two-body impact `a_ext = 0` and the scheme
/// is the implicit one: the restitution error at 20 steps per contact is
/// -0.1 % (e = 0.1) where the half-step velocity alone gives -11.6 %.
/// A contact that is new this step (`carried = false`) takes `a_ext = 0`.
///
/// The tangential spring is rotated into the current tangent plane
/// (keeping its length), advanced by `v_t dt` with the half-step velocity,
/// and at the Coulomb limit rescaled to carry the limit force with the
/// tangential damping dropped (LIGGGHTS convention); `mu_s = 0` gives no
/// tangential force and no spring.
///
/// NOTE: the lanes are written as straight loops of selects, no branches,
/// so that the compiler turns them into vector instructions where the
/// processor has them; every lane's arithmetic is the same sequence of
/// correctly rounded operations (no fused multiply-add), so a vectorised
/// build gives the bits of a scalar one.
#[inline(always)]
pub fn contact_force_lanes<S: Sqrt, const L: usize>(k: &mut KernelLanes<L>, dt: f64) {
    let h = 0.5 * dt;
    let mut root = [0.0; L];
    let mut sq = [0.0; L];
    let mut v_n = [0.0; L];
    let mut kk = [0.0; L];
    for l in 0..L {
        root[l] = S::sqrt(k.r_eff[l] * k.overlap[l]);
        k.elastic_normal_force[l] = k.k_el[l] * root[l] * k.overlap[l];
        sq[l] = S::sqrt(root[l] * k.m_eff[l]);
        v_n[l] = k.v[0][l] * k.n[0][l] + k.v[1][l] * k.n[1][l] + k.v[2][l] * k.n[2][l];
        kk[l] = h / k.m_eff[l];
    }
    for l in 0..L {
        let c_n = k.d_n[l] * sq[l];
        let ext = if k.carried[l] {
            0.5 * (v_n[l] - k.predictor[l])
        } else {
            0.0
        };
        let v_damp = (v_n[l] + ext - kk[l] * k.elastic_normal_force[l]) / (1.0 + kk[l] * c_n);
        let f = k.elastic_normal_force[l] + c_n * v_damp;
        let f = if k.non_attractive[l] && f < 0.0 {
            0.0
        } else {
            f
        };
        k.normal_force[l] = f;
        k.predictor[l] = v_n[l] - 2.0 * kk[l] * f;
    }
    // Tangential part.
    let mut vt = [[0.0; L]; 3];
    let mut s = [[0.0; L]; 3];
    for l in 0..L {
        let (nx, ny, nz) = (k.n[0][l], k.n[1][l], k.n[2][l]);
        let (sx, sy, sz) = (k.spring[0][l], k.spring[1][l], k.spring[2][l]);
        vt[0][l] = k.v[0][l] - nx * v_n[l];
        vt[1][l] = k.v[1][l] - ny * v_n[l];
        vt[2][l] = k.v[2][l] - nz * v_n[l];
        let old2 = sx * sx + sy * sy + sz * sz;
        let ns = nx * sx + ny * sy + nz * sz;
        let (px, py, pz) = (sx - nx * ns, sy - ny * ns, sz - nz * ns);
        let new2 = px * px + py * py + pz * pz;
        let scale = if new2 > 0.0 {
            S::sqrt(old2 / if new2 > 0.0 { new2 } else { 1.0 })
        } else {
            0.0
        };
        s[0][l] = px * scale + vt[0][l] * dt;
        s[1][l] = py * scale + vt[1][l] * dt;
        s[2][l] = pz * scale + vt[2][l] * dt;
    }
    for l in 0..L {
        let s_t = k.k_t[l] * root[l];
        let c_t = k.d_t[l] * sq[l];
        let mut f = [0.0; 3];
        for d in 0..3 {
            f[d] = -(s[d][l] * s_t) - vt[d][l] * c_t;
        }
        let f_max = k.mu_s[l] * k.normal_force[l].max(0.0);
        let len2 = f[0] * f[0] + f[1] * f[1] + f[2] * f[2];
        let sliding = len2 > f_max * f_max;
        let len = S::sqrt(len2);
        let ratio = f_max / if sliding { len } else { 1.0 };
        let inv_st = 1.0 / if s_t > 0.0 { s_t } else { 1.0 };
        for d in 0..3 {
            let ft = if sliding { f[d] * ratio } else { f[d] };
            let sd = if sliding {
                if s_t > 0.0 { -ft * inv_st } else { 0.0 }
            } else {
                s[d][l]
            };
            k.spring[d][l] = sd;
            k.force[d][l] = ft - k.n[d][l] * k.normal_force[l];
        }
        k.sliding[l] = sliding;
    }
}

//! The contact laws of `hoogoven_core::contact` against physics.md sections
//! 1 and 2: golden values at their printed digits, and the properties every
//! contact law must have (zero force at zero overlap, continuity at onset,
//! action = reaction, the Coulomb limit, the rolling caps).
//!
//! Golden values are physics.md's printed numbers, not this code's output.
//! The beta goldens are printed to 1e-6, so they are compared to 1e-6
//! absolute (physics.md's "1e-5" cannot be relative: beta(0.9) = -0.0335184
//! rounds to the printed -0.033518, 1.3e-5 relative away); the other goldens
//! to half a unit of their last printed digit (~1e-3 relative).

use hoogoven_core::Vec3;
use hoogoven_core::contact::*;

const PI: f64 = core::f64::consts::PI;

/// physics.md section 1 material: E = 1e8 Pa, nu = 0.25, R = 5 mm, rho = 3000.
const E: f64 = 1e8;
const NU: f64 = 0.25;
const R: f64 = 5e-3;
const RHO: f64 = 3000.0;

fn mass() -> f64 {
    RHO * 4.0 / 3.0 * PI * R * R * R
}

/// |got - want| <= tol |want|.
fn close(got: f64, want: f64, tol: f64) -> bool {
    (got - want).abs() <= tol * want.abs()
}

/// Within half a unit of the last of `digits` significant printed digits.
fn matches_printed(got: f64, printed: f64, digits: i32) -> bool {
    let unit = 10f64.powi(printed.abs().log10().floor() as i32 - (digits - 1));
    (got - printed).abs() <= 0.5 * unit
}

/// Deterministic pseudo-random numbers in [-1, 1) (64-bit LCG, fixed seed).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64) / ((1u64 << 53) as f64) * 2.0 - 1.0
    }
    fn vec(&mut self) -> Vec3 {
        Vec3::new(self.next(), self.next(), self.next())
    }
    fn unit(&mut self) -> Vec3 {
        loop {
            let v = self.vec();
            let n = v.norm();
            if n > 0.1 && n <= 1.0 {
                return v / n;
            }
        }
    }
}

fn soft_params(restitution: f64, mu_s: f64) -> HertzMindlinParams {
    HertzMindlinParams {
        e_star: effective_youngs_modulus(E, NU, E, NU),
        g_star: effective_shear_modulus(E, NU, E, NU),
        beta: damping_ratio_from_restitution(restitution),
        mu_s,
        limit: NormalForceLimit::None,
    }
}

fn kinematics(normal: Vec3, overlap: f64, relative_velocity: Vec3) -> ContactKinematics {
    ContactKinematics {
        normal,
        overlap,
        relative_velocity,
        r_eff: 0.5 * R,
        m_eff: 0.5 * mass(),
    }
}

#[test]
fn damping_ratio_matches_golden_values() {
    for (e, beta) in [
        (0.1, -0.591155),
        (0.3, -0.357857),
        (0.5, -0.215454),
        (0.7, -0.112808),
        (0.9, -0.033518),
    ] {
        let got = damping_ratio_from_restitution(e);
        assert!(
            (got - beta).abs() <= 1e-6,
            "beta({e}) = {got}, golden {beta}"
        );
    }
}

#[test]
fn damping_ratio_limits_and_monotonicity() {
    assert_eq!(damping_ratio_from_restitution(1.0), 0.0);
    assert_eq!(damping_ratio_from_restitution(1.5), 0.0);
    assert_eq!(damping_ratio_from_restitution(0.0), -1.0);
    assert_eq!(damping_ratio_from_restitution(-0.5), -1.0);
    // Continuous at both ends and increasing in e.
    assert!(damping_ratio_from_restitution(1e-300) < -0.99);
    assert!(damping_ratio_from_restitution(1.0 - 1e-12) > -1e-11);
    let mut prev = -1.0;
    for k in 1..100 {
        let b = damping_ratio_from_restitution(k as f64 / 100.0);
        assert!(b > prev && b < 0.0);
        prev = b;
    }
}

#[test]
fn effective_properties_match_golden_values() {
    let m = mass();
    assert!(matches_printed(
        effective_youngs_modulus(E, NU, E, NU),
        5.333e7,
        4
    ));
    assert!(matches_printed(harmonic_pair(R, R), 2.5e-3, 2));
    assert!(matches_printed(harmonic_pair(m, m), 7.854e-4, 4));
    // A wall side (infinite radius and mass) gives the sphere's own value.
    assert!(close(harmonic_pair(R, f64::INFINITY), R, 1e-15));
    assert!(close(harmonic_pair(f64::INFINITY, m), m, 1e-15));
    // G* in its two forms: 2(2-nu)(1+nu)/E = (2-nu)/G with G = E / (2 (1 + nu)).
    let (e_j, nu_j) = (7.0e10, 0.33);
    let g_i = E / (2.0 * (1.0 + NU));
    let g_j = e_j / (2.0 * (1.0 + nu_j));
    let g_star = 1.0 / ((2.0 - NU) / g_i + (2.0 - nu_j) / g_j);
    assert!(close(
        effective_shear_modulus(E, NU, e_j, nu_j),
        g_star,
        1e-12
    ));
    let e_star = 1.0 / ((1.0 - NU * NU) / E + (1.0 - nu_j * nu_j) / e_j);
    assert!(close(
        effective_youngs_modulus(E, NU, e_j, nu_j),
        e_star,
        1e-12
    ));
    // Symmetric in the two sides.
    assert_eq!(
        effective_shear_modulus(E, NU, e_j, nu_j),
        effective_shear_modulus(e_j, nu_j, E, NU)
    );
    assert!(close(youngs_modulus(g_i, NU), E, 1e-12));
}

#[test]
fn time_scales_match_golden_values() {
    let m_eff = harmonic_pair(mass(), mass());
    let r_eff = harmonic_pair(R, R);
    let e_star = effective_youngs_modulus(E, NU, E, NU);
    let g = E / (2.0 * (1.0 + NU));
    assert!(matches_printed(rayleigh_time(R, RHO, g, NU), 1.483e-4, 4));
    assert!(matches_printed(
        hertz_contact_time(m_eff, r_eff, e_star, 1.0),
        4.418e-4,
        4
    ));
    assert!(matches_printed(
        hertz_max_overlap(m_eff, r_eff, e_star, 1.0),
        1.501e-4,
        4
    ));
}

#[test]
fn hertz_impact_scales_are_consistent_with_energy_and_exact_contact_time() {
    // At the largest overlap the kinetic energy 1/2 m* v^2 is all stored:
    // int_0^d 4/3 E* sqrt(R*) x^1.5 dx = 8/15 E* sqrt(R*) d^2.5.
    let m_eff = harmonic_pair(mass(), mass());
    let r_eff = harmonic_pair(R, R);
    let e_star = effective_youngs_modulus(E, NU, E, NU);
    for v in [0.1, 1.0, 5.0] {
        let d = hertz_max_overlap(m_eff, r_eff, e_star, v);
        let stored = 8.0 / 15.0 * e_star * libm::sqrt(r_eff) * d * d * libm::sqrt(d);
        assert!(close(stored, 0.5 * m_eff * v * v, 1e-12));
        let f = hertz_max_force(m_eff, r_eff, e_star, v);
        assert!(close(f, hertz_normal_force(e_star, r_eff, d), 1e-12));
        // t_c = 2 (d / v) int_0^1 (1 - x^2.5)^-0.5 dx = (4/5) B(2/5, 1/2) d / v;
        // the 2.868 of Johnson's formula is rounded to 4 digits.
        let exact = 0.8 * libm::tgamma(0.4) * libm::tgamma(0.5) / libm::tgamma(0.9) * d / v;
        assert!(close(
            hertz_contact_time(m_eff, r_eff, e_star, v),
            exact,
            1e-3
        ));
    }
}

#[test]
fn zero_force_at_zero_and_negative_overlap() {
    let p = soft_params(0.5, 0.5);
    for overlap in [0.0, -1e-6, -1.0] {
        let mut spring = Vec3::new(1e-6, 0.0, 0.0);
        let kin = kinematics(Vec3::z(), overlap, Vec3::new(0.3, -0.2, 1.0));
        let cf = hertz_mindlin_force(&p, &kin, &mut spring, 1e-6);
        assert_eq!(cf.force, Vec3::zeros());
        assert_eq!(cf.normal_force, 0.0);
        assert!(!cf.sliding);
        assert_eq!(
            spring,
            Vec3::zeros(),
            "the spring must be reset when the contact ends"
        );
        assert_eq!(hertz_normal_force(p.e_star, 0.5 * R, overlap), 0.0);
    }
}

#[test]
fn force_vanishes_continuously_at_contact_onset() {
    // Approaching and sliding, with damping: every term scales with a
    // positive power of the overlap (elastic delta^1.5, dashpots delta^0.25,
    // first tangential spring step delta^0.5), so the slowest, the dashpot,
    // bounds the approach to zero: |F| <= C delta^0.25.
    let p = soft_params(0.3, 0.5);
    let v = Vec3::new(0.4, 0.1, 1.0);
    let force_at = |overlap: f64| {
        let mut spring = Vec3::zeros();
        hertz_mindlin_force(&p, &kinematics(Vec3::z(), overlap, v), &mut spring, 1e-7)
            .force
            .norm()
    };
    let f_ref = force_at(1e-7);
    let c = f_ref / libm::pow(1e-7, 0.25);
    let mut prev = f_ref;
    for k in 8..=30 {
        let overlap = 10f64.powi(-k);
        let f = force_at(overlap);
        assert!(f < prev, "not decreasing at overlap {overlap}");
        assert!(
            f <= c * libm::pow(overlap, 0.25) * (1.0 + 1e-9),
            "above C delta^0.25 at {overlap}"
        );
        prev = f;
    }
    assert!(prev < 1e-5 * f_ref, "force at 1e-30 m overlap: {prev} N");
    // The elastic part alone goes as delta^1.5.
    let e_star = p.e_star;
    assert!(
        hertz_normal_force(e_star, 0.5 * R, 1e-12)
            < 1e-12 * hertz_normal_force(e_star, 0.5 * R, 1e-4)
    );
}

#[test]
fn normal_force_is_hertz_plus_tsuji_damping() {
    let p = soft_params(0.5, 0.5);
    let (r_eff, m_eff) = (0.5 * R, 0.5 * mass());
    let overlap = 5e-5;
    for v_n in [-0.7, 0.0, 0.4] {
        let mut spring = Vec3::zeros();
        let n = Vec3::new(1.0, 2.0, -2.0) / 3.0;
        let cf = hertz_mindlin_force(&p, &kinematics(n, overlap, n * v_n), &mut spring, 1e-7);
        let elastic = 4.0 / 3.0 * p.e_star * libm::sqrt(r_eff) * libm::pow(overlap, 1.5);
        let s_n = 2.0 * p.e_star * libm::sqrt(r_eff * overlap);
        let damping = -2.0 * libm::sqrt(5.0 / 6.0) * p.beta * libm::sqrt(s_n * m_eff) * v_n;
        assert!(close(cf.elastic_normal_force, elastic, 1e-12));
        assert!(close(cf.normal_stiffness, s_n, 1e-12));
        assert!((cf.normal_force - (elastic + damping)).abs() <= 1e-12 * elastic);
        // Repulsive force on i is along -n.
        assert!((cf.force + n * cf.normal_force).norm() <= 1e-12 * elastic);
    }
}

#[test]
fn tangential_spring_force_is_mindlin_stiffness_times_displacement() {
    // No relative velocity: F_t = -S_t delta_t, S_t = 8 G* sqrt(R* delta).
    let p = soft_params(0.5, 10.0);
    let overlap = 5e-5;
    let stored = Vec3::new(2e-6, -1e-6, 0.0);
    let mut spring = stored;
    let cf = hertz_mindlin_force(
        &p,
        &kinematics(Vec3::z(), overlap, Vec3::zeros()),
        &mut spring,
        1e-7,
    );
    let s_t = 8.0 * p.g_star * libm::sqrt(0.5 * R * overlap);
    let f_t = cf.force - Vec3::z() * cf.force.z;
    assert!((f_t + stored * s_t).norm() <= 1e-12 * s_t * stored.norm());
    assert!(!cf.sliding);
    assert!((spring - stored).norm() <= 1e-20);
    assert!(close(
        mindlin_tangential_stiffness(p.g_star, 0.5 * R, overlap),
        s_t,
        1e-12
    ));
}

#[test]
fn action_equals_reaction_over_a_contact_history() {
    // The same contact evaluated from j's side (normal -n, velocity -v,
    // spring -s) gives the opposite force and keeps the opposite spring,
    // step after step, sliding or not.
    let mut rng = Lcg(0x5EED_0001);
    for case in 0..50 {
        let restitution = 0.05 + 0.9 * (0.5 + 0.5 * rng.next());
        let mut p = soft_params(restitution, 0.2 + 0.3 * (0.5 + 0.5 * rng.next()));
        if case % 2 == 1 {
            p.limit = NormalForceLimit::NonAttractive;
        }
        let mut n = rng.unit();
        let (mut s_i, mut s_j) = (Vec3::zeros(), Vec3::zeros());
        for step in 0..20 {
            let overlap = 1e-5 * (1.0 + (step as f64 * 0.3).sin().abs());
            let v = rng.vec() * 0.5;
            let cf_i = hertz_mindlin_force(&p, &kinematics(n, overlap, v), &mut s_i, 1e-6);
            let cf_j = hertz_mindlin_force(&p, &kinematics(-n, overlap, -v), &mut s_j, 1e-6);
            let scale = cf_i.force.norm().max(1e-30);
            assert!(
                (cf_i.force + cf_j.force).norm() <= 1e-12 * scale,
                "case {case} step {step}"
            );
            assert!((s_i + s_j).norm() <= 1e-12 * s_i.norm().max(1e-30));
            assert_eq!(cf_i.sliding, cf_j.sliding);
            assert_eq!(cf_i.normal_force, cf_j.normal_force);
            // The contact plane turns a little every step.
            n = (n + rng.vec() * 0.05).normalize();
        }
    }
}

#[test]
fn coulomb_limit_is_never_exceeded_and_sliding_rescales_the_spring() {
    let mut rng = Lcg(0x5EED_0002);
    let mut slid = 0;
    let mut stuck = 0;
    for case in 0..200 {
        let mu_s = 0.1 + 0.5 * (0.5 + 0.5 * rng.next());
        let mut p = soft_params(0.1 + 0.8 * (0.5 + 0.5 * rng.next()), mu_s);
        if case % 3 == 0 {
            p.limit = NormalForceLimit::NonAttractive;
        }
        let n = rng.unit();
        let overlap = 1e-6 + 1e-4 * (0.5 + 0.5 * rng.next());
        let old = rng.vec() * 1e-5;
        let mut spring = old;
        let v = rng.vec() * if case % 2 == 0 { 2.0 } else { 0.01 };
        let dt = 1e-6;
        let cf = hertz_mindlin_force(&p, &kinematics(n, overlap, v), &mut spring, dt);
        let f_t = cf.force + n * cf.normal_force;
        let limit = mu_s * cf.normal_force.max(0.0);
        assert!(
            f_t.dot(&n).abs() <= 1e-9 * cf.force.norm().max(1e-30),
            "tangential part must lie in the plane"
        );
        assert!(
            f_t.norm() <= limit * (1.0 + 1e-12) + 1e-300,
            "case {case}: |F_t| {} > {limit}",
            f_t.norm()
        );
        let s_t = mindlin_tangential_stiffness(p.g_star, 0.5 * R, overlap);
        if cf.sliding {
            slid += 1;
            // At the limit, and the stored spring reproduces it next step.
            assert!(close(f_t.norm(), limit, 1e-9));
            assert!((spring * s_t + f_t).norm() <= 1e-9 * limit.max(1e-30));
        } else {
            stuck += 1;
            // Spring rotated into the plane (length kept), advanced by v_t dt.
            let v_t = v - n * n.dot(&v);
            let want = rotate_into_tangent_plane(old, &n) + v_t * dt;
            assert!((spring - want).norm() <= 1e-12 * want.norm().max(1e-30));
        }
    }
    assert!(
        slid > 20 && stuck > 20,
        "the cases must cover both regimes ({slid} slid, {stuck} stuck)"
    );
}

#[test]
fn tangential_spring_rotation_keeps_its_length() {
    let mut rng = Lcg(0x5EED_0003);
    for _ in 0..100 {
        let n = rng.unit();
        let stored = rng.vec() * 1e-5;
        let rotated = rotate_into_tangent_plane(stored, &n);
        if stored.cross(&n).norm() > 1e-3 * stored.norm() {
            assert!(close(rotated.norm(), stored.norm(), 1e-12));
            assert!(rotated.dot(&n).abs() <= 1e-12 * stored.norm());
        }
    }
    assert_eq!(
        rotate_into_tangent_plane(Vec3::zeros(), &Vec3::z()),
        Vec3::zeros()
    );
    assert_eq!(
        rotate_into_tangent_plane(Vec3::new(0.0, 0.0, 2.0), &Vec3::z()),
        Vec3::zeros()
    );
    // Inside the force law: the plane turns, no tangential motion, no slip:
    // the spring keeps its length and follows the plane.
    let p = soft_params(0.5, 10.0);
    let mut spring = Vec3::new(1e-6, 0.0, 0.0);
    let mut n = Vec3::z();
    for k in 1..=10 {
        let a = 0.05 * k as f64;
        n = Vec3::new(libm::sin(a), 0.0, libm::cos(a));
        hertz_mindlin_force(&p, &kinematics(n, 5e-5, Vec3::zeros()), &mut spring, 1e-6);
        assert!(close(spring.norm(), 1e-6, 1e-12));
        assert!(spring.dot(&n).abs() <= 1e-18);
    }
    assert!(n.x > 0.4);
}

#[test]
fn epsd_stiffness_and_inertia_follow_ai_et_al() {
    let (k_n, mu_r, r_eff) = (3.0e5, 0.1, 2.5e-3);
    assert!(close(
        epsd_rolling_stiffness(k_n, mu_r, r_eff),
        2.25 * k_n * mu_r * mu_r * r_eff * r_eff,
        1e-12
    ));
    let m = mass();
    // Equal spheres: 1.4 (mR^2)^2 / (2 mR^2) = 0.7 m R^2; a wall: 1.4 m R^2.
    assert!(close(
        epsd_rolling_inertia(m, R, m, R),
        0.7 * m * R * R,
        1e-12
    ));
    assert!(close(
        epsd_rolling_inertia(m, R, f64::INFINITY, f64::INFINITY),
        1.4 * m * R * R,
        1e-12
    ));
    assert!(close(
        epsd_rolling_inertia(f64::INFINITY, f64::INFINITY, m, R),
        1.4 * m * R * R,
        1e-12
    ));
}

fn epsd_contact(normal_force: f64) -> EpsdContact {
    let (mu_r, r_eff, overlap) = (0.1, 2.5e-3, 5e-5);
    let e_star = effective_youngs_modulus(E, NU, E, NU);
    let k_n = 4.0 / 3.0 * e_star * libm::sqrt(r_eff * overlap);
    EpsdContact {
        mu_r,
        damping_ratio: 0.3,
        r_eff,
        stiffness: epsd_rolling_stiffness(k_n, mu_r, r_eff),
        inertia: epsd_rolling_inertia(mass(), R, mass(), R),
        normal_force,
    }
}

#[test]
fn epsd_torque_below_the_cap_is_spring_plus_dashpot_and_opposes_rolling() {
    let c = epsd_contact(2.0);
    let n = Vec3::z();
    let w = Vec3::new(0.3, -0.4, 5.0); // the z part (twist) does not roll
    let w_r = Vec3::new(0.3, -0.4, 0.0);
    let dt = 1e-6;
    let mut spring = Vec3::zeros();
    let m = epsd_rolling_torque(&c, &n, &w, &mut spring, dt);
    let want_spring = -w_r * (c.stiffness * dt);
    let want = want_spring - w_r * (c.damping_ratio * 2.0 * libm::sqrt(c.inertia * c.stiffness));
    assert!(
        want_spring.norm() < c.mu_r * c.r_eff * c.normal_force,
        "case must be below the cap"
    );
    assert!((spring - want_spring).norm() <= 1e-12 * want_spring.norm());
    assert!((m - want).norm() <= 1e-12 * want.norm());
    assert!(m.dot(&w_r) < 0.0);
    assert!(m.dot(&n).abs() <= 1e-15);
}

#[test]
fn epsd_torque_is_capped_at_mu_r_r_eff_normal_force() {
    for normal_force in [2.0, -2.0] {
        let c = epsd_contact(normal_force);
        let cap = c.mu_r * c.r_eff * libm::fabs(normal_force);
        let n = Vec3::z();
        let w = Vec3::new(0.0, 50.0, 0.0);
        let mut spring = Vec3::zeros();
        let mut m = Vec3::zeros();
        for _ in 0..1000 {
            m = epsd_rolling_torque(&c, &n, &w, &mut spring, 1e-5);
            // The spring torque never exceeds the cap (the dashpot adds to
            // it only below the cap, as in Ai et al. model C).
            assert!(
                spring.norm() <= cap * (1.0 + 1e-12),
                "F_n {normal_force}: |M_k| {} > {cap}",
                spring.norm()
            );
        }
        // Fully mobilised: at the cap, opposing the rolling, no dashpot.
        assert!(close(m.norm(), cap, 1e-12));
        assert!(m.y < 0.0);
        assert!((spring - m).norm() <= 1e-15 * cap);
    }
}

#[test]
fn epsd_torque_action_equals_reaction() {
    let c = epsd_contact(3.0);
    let mut rng = Lcg(0x5EED_0004);
    let mut n = rng.unit();
    let (mut s_i, mut s_j) = (Vec3::zeros(), Vec3::zeros());
    for _ in 0..50 {
        let w = rng.vec() * 20.0;
        let m_i = epsd_rolling_torque(&c, &n, &w, &mut s_i, 1e-5);
        let m_j = epsd_rolling_torque(&c, &(-n), &(-w), &mut s_j, 1e-5);
        assert!((m_i + m_j).norm() <= 1e-12 * m_i.norm().max(1e-30));
        n = (n + rng.vec() * 0.05).normalize();
    }
}

#[test]
fn cdt_torque_opposes_spin_and_never_exceeds_stop_torque() {
    let mut rng = Lcg(0x5EED_0005);
    let (mu_r, lever) = (0.2, 4.9e-3);
    for _ in 0..200 {
        let w = rng.vec() * 10.0;
        let f_n = 5.0 * (0.5 + 0.5 * rng.next());
        let stop = 1e-2 * (0.5 + 0.5 * rng.next());
        let tau = cdt_rolling_torque(mu_r, f_n, lever, &w, stop);
        let want = (mu_r * f_n * lever).min(stop);
        assert!(close(tau.norm(), want, 1e-12));
        assert!(tau.norm() <= stop * (1.0 + 1e-12));
        // Antiparallel to the spin.
        assert!((tau / tau.norm() + w / w.norm()).norm() <= 1e-12);
    }
    let w = Vec3::new(0.0, 1.0, 0.0);
    assert_eq!(
        cdt_rolling_torque(mu_r, 1.0, lever, &Vec3::zeros(), 1.0),
        Vec3::zeros()
    );
    assert_eq!(cdt_rolling_torque(mu_r, 0.0, lever, &w, 1.0), Vec3::zeros());
    assert_eq!(
        cdt_rolling_torque(mu_r, -1.0, lever, &w, 1.0),
        Vec3::zeros()
    );
    assert_eq!(
        cdt_rolling_torque(mu_r, 1.0, lever, &w, -1.0),
        Vec3::zeros()
    );
    // Far from the stop limit it is the EDEM torque mu_r F_n R_i.
    let tau = cdt_rolling_torque(mu_r, 2.0, lever, &Vec3::new(3.0, 0.0, 4.0), 1.0);
    assert!((tau - Vec3::new(-0.6, 0.0, -0.8) * (mu_r * 2.0 * lever)).norm() <= 1e-15);
}

/// Head-on sphere-plate impact integrated by plain velocity Verlet, the
/// half-step velocity fed to the law (as the engine does), the contact
/// starting at `phase` of a step; returns rebound / impact speed.
fn verlet_plate_restitution(
    e: f64,
    steps_per_contact: f64,
    phase: f64,
    half_step_law: bool,
) -> f64 {
    let p = soft_params(e, 0.5);
    let m = mass();
    let v0 = 1.0;
    let dt = hertz_contact_time(m, R, p.e_star, v0) / steps_per_contact;
    let mut z = R + phase * v0 * dt;
    let (mut v, mut f) = (-v0, 0.0);
    let mut spring = Vec3::zeros();
    let mut touched = false;
    for _ in 0..100_000 {
        v += 0.5 * dt * f / m;
        z += v * dt;
        f = 0.0;
        if z < R {
            touched = true;
            let kin = ContactKinematics {
                normal: -Vec3::z(),
                overlap: R - z,
                relative_velocity: Vec3::new(0.0, 0.0, v),
                r_eff: R,
                m_eff: m,
            };
            let cf = if half_step_law {
                hertz_mindlin_force_half_step(&p, &kin, &mut spring, dt)
            } else {
                hertz_mindlin_force(&p, &kin, &mut spring, dt)
            };
            f = cf.force.z;
        } else if touched {
            return v / v0;
        }
        v += 0.5 * dt * f / m;
    }
    panic!("the impact did not end");
}

/// Issue 7: the half-step law gives the requested restitution at the
/// engine's coarse step (23 steps per impact) where the plain law fed the
/// half-step velocity is 11 % low at e = 0.1; and at e -> 0 it stays
/// bounded (the implicit dashpot cannot make it unstable).
#[test]
fn issue7_half_step_dashpot_gives_the_requested_restitution() {
    let phases = [0.1, 0.3, 0.5, 0.7, 0.9];
    let mean = |e: f64, n: f64, half: bool| {
        phases
            .iter()
            .map(|&ph| verlet_plate_restitution(e, n, ph, half))
            .sum::<f64>()
            / phases.len() as f64
    };
    for e in [0.1, 0.5, 0.9] {
        let got = mean(e, 23.0, true);
        assert!(
            close(got, e, 0.02),
            "half-step law, e = {e}: {got:.5} (tolerance 2 %)"
        );
    }
    // The plain law with the half-step velocity lags: well below at e = 0.1.
    let lagged = mean(0.1, 23.0, false);
    assert!(
        lagged < 0.95 * 0.1,
        "plain law fed the half-step velocity: {lagged:.5}, expected the known lag below 0.095"
    );
    // e = 1e-4 at 10 steps per impact: finite, never more than the requested
    // restitution plus the discretisation of the start (rebound within
    // [0, 0.05 v0]).
    for &ph in &phases {
        let got = verlet_plate_restitution(1e-4, 10.0, ph, true);
        assert!(
            got.is_finite() && (0.0..0.05).contains(&got),
            "e = 1e-4: {got}"
        );
    }
}

#[test]
fn half_step_law_keeps_the_tangential_spring_and_tends_to_the_plain_law() {
    let p = soft_params(0.3, 0.5);
    let n = Vec3::new(0.0, 0.6, 0.8);
    let v = Vec3::new(1e-3, 0.18, 0.24);
    let kin = kinematics(n, 2e-5, v);
    let (mut s_plain, mut s_half) = (Vec3::new(1e-7, 0.0, 0.0), Vec3::new(1e-7, 0.0, 0.0));
    let plain = hertz_mindlin_force(&p, &kin, &mut s_plain, 1e-6);
    let half = hertz_mindlin_force_half_step(&p, &kin, &mut s_half, 1e-6);
    // Below the Coulomb limit the spring increment is v_t dt either way.
    assert!(!plain.sliding && !half.sliding);
    assert!((s_plain - s_half).norm() <= 1e-15 * s_plain.norm());
    // Elastic part identical; the damped force differs by O(dt).
    assert_eq!(plain.elastic_normal_force, half.elastic_normal_force);
    // The damped force differs from the plain law's by O(dt): first order,
    // and vanishing as dt -> 0.
    let diff = |dt: f64| {
        let (mut s1, mut s2) = (Vec3::zeros(), Vec3::zeros());
        let a = hertz_mindlin_force(&p, &kin, &mut s1, dt).normal_force;
        let b = hertz_mindlin_force_half_step(&p, &kin, &mut s2, dt).normal_force;
        (b - a).abs() / a.abs()
    };
    let (d7, d6) = (diff(1e-7), diff(1e-6));
    assert!(d7 < 1e-3, "dt = 1e-7 s: relative difference {d7:.2e}");
    assert!(
        (8.0..12.0).contains(&(d6 / d7)),
        "first order in dt: ratio {:.3} for a 10x step",
        d6 / d7
    );
}

/// Issue 7: the implicitly resolved constant torque holds a body whose
/// other torques it can balance, never exceeds its limit, and never
/// reverses the spin.
#[test]
fn issue7_implicit_constant_torque_holds_or_opposes_without_reversing() {
    let mut rng = Lcg(0x5EED_0007);
    let dt = 1e-4;
    for _ in 0..500 {
        let l = rng.vec() * 1e-6;
        let inertia = Vec3::new(1.0, 1.5, 2.0) * 1e-6 * (1.0 + 0.5 * rng.next());
        let spin = Vec3::new(l.x / inertia.x, l.y / inertia.y, l.z / inertia.z);
        let limit = 1e-2 * (0.5 + 0.5 * rng.next());
        let tau = cdt_rolling_torque_implicit(limit, &l, &spin, dt);
        assert!(tau.norm() <= limit * (1.0 + 1e-12));
        let after = l + tau * dt;
        if l.norm() <= limit * dt {
            assert!(
                after.norm() <= 1e-12 * l.norm(),
                "held: the momentum must vanish"
            );
        } else {
            assert!(close(tau.norm(), limit, 1e-12));
            assert!(tau.dot(&spin) < 0.0, "opposes the spin");
            assert!(after.dot(&l) >= 0.0, "never reverses");
        }
    }
    assert_eq!(
        cdt_rolling_torque_implicit(0.0, &Vec3::x(), &Vec3::x(), dt),
        Vec3::zeros()
    );
    assert_eq!(
        cdt_rolling_torque_implicit(f64::NAN, &Vec3::x(), &Vec3::x(), dt),
        Vec3::zeros()
    );
}

/// The simulator's kernel (`contact_force`, per-pair constants) is the law
/// of `hertz_mindlin_force_half_step` for a contact new this step, to
/// round-off, in the normal, stick and gross-slip regimes, and its lanes
/// give the bits of the one-lane form.
#[test]
fn kernel_matches_the_reference_law_and_its_lanes_agree() {
    let p = soft_params(0.3, 0.4);
    let c = PairConstants::new(&p, 0.0);
    let dt = 1e-5;
    let cases = [
        (
            Vec3::new(0.0, 0.0, 1.0),
            1e-4,
            Vec3::new(0.0, 0.0, 0.5),
            Vec3::zeros(),
        ),
        (
            Vec3::new(0.6, 0.0, 0.8),
            3e-5,
            Vec3::new(0.1, 0.02, 0.3),
            Vec3::new(1e-6, 0.0, -0.75e-6),
        ),
        (
            Vec3::new(0.0, 1.0, 0.0),
            2e-4,
            Vec3::new(2.0, -0.1, 0.05),
            Vec3::new(3e-5, 0.0, 1e-5),
        ),
    ];
    let mut lanes = KernelLanes::<4>::default();
    let mut singles = Vec::new();
    for (l, (n, overlap, v, spring)) in cases.iter().enumerate() {
        let kin = kinematics(*n, *overlap, *v);
        let mut s_ref = *spring;
        let want = hertz_mindlin_force_half_step(&p, &kin, &mut s_ref, dt);
        let inp = ContactKinematics {
            normal: *n,
            overlap: *overlap,
            relative_velocity: *v,
            r_eff: kin.r_eff,
            m_eff: kin.m_eff,
        };
        let mut h = KernelHistory {
            spring: *spring,
            predictor: 0.0,
        };
        let got = contact_force(&c, &inp, &mut h, false, dt);
        let scale = want.force.norm();
        assert!(
            (got.force - want.force).norm() <= 1e-12 * scale,
            "case {l}: kernel {:?} against the law {:?}",
            got.force,
            want.force
        );
        assert!((h.spring - s_ref).norm() <= 1e-12 * s_ref.norm().max(1e-30));
        assert_eq!(got.sliding, want.sliding, "case {l}: sliding");
        singles.push((got, h));
        for d in 0..3 {
            lanes.n[d][l] = n[d];
            lanes.v[d][l] = v[d];
            lanes.spring[d][l] = spring[d];
        }
        lanes.overlap[l] = *overlap;
        lanes.r_eff[l] = kin.r_eff;
        lanes.m_eff[l] = kin.m_eff;
        lanes.set_constants(l, &c);
    }
    // The fourth lane repeats the first.
    for d in 0..3 {
        lanes.n[d][3] = lanes.n[d][0];
        lanes.v[d][3] = lanes.v[d][0];
        lanes.spring[d][3] = lanes.spring[d][0];
    }
    lanes.overlap[3] = lanes.overlap[0];
    lanes.r_eff[3] = lanes.r_eff[0];
    lanes.m_eff[3] = lanes.m_eff[0];
    lanes.set_constants(3, &c);
    contact_force_lanes::<LibmSqrt, 4>(&mut lanes, dt);
    for (l, (got, h)) in singles.iter().enumerate() {
        for d in 0..3 {
            assert_eq!(
                lanes.force[d][l].to_bits(),
                got.force[d].to_bits(),
                "lane {l}"
            );
            assert_eq!(
                lanes.spring[d][l].to_bits(),
                h.spring[d].to_bits(),
                "lane {l}"
            );
        }
        assert_eq!(lanes.predictor[l].to_bits(), h.predictor.to_bits());
    }
}

/// A carried resting contact: with the predictor of a contact at rest
/// (`v_n = 0`, `q = -dt F_n / m*`), the kernel returns the elastic force
/// exactly: the dashpot carries nothing at rest.
#[test]
fn kernel_resting_contact_carries_its_elastic_load() {
    let p = soft_params(0.1, 0.4);
    let c = PairConstants::new(&p, 0.0);
    let dt = 2e-5;
    let kin = kinematics(Vec3::new(0.0, 0.0, 1.0), 5e-5, Vec3::zeros());
    let inp = ContactKinematics {
        normal: kin.normal,
        overlap: kin.overlap,
        relative_velocity: Vec3::zeros(),
        r_eff: kin.r_eff,
        m_eff: kin.m_eff,
    };
    let f_el = hertz_normal_force(p.e_star, kin.r_eff, kin.overlap);
    let mut h = KernelHistory {
        spring: Vec3::zeros(),
        predictor: -dt * f_el / kin.m_eff,
    };
    let got = contact_force(&c, &inp, &mut h, true, dt);
    assert!(
        (got.normal_force / f_el - 1.0).abs() < 1e-12,
        "resting contact carries {} of its elastic {f_el} N",
        got.normal_force
    );
    // Without the other forces in the predictor (a new contact's), the
    // dashpot takes a share: the bias the kernel removes.
    let mut h0 = KernelHistory::default();
    let biased = contact_force(&c, &inp, &mut h0, false, dt);
    assert!(biased.normal_force < 0.999 * f_el);
}

//! Verification of the gas effect's standard k-epsilon model (issue 5):
//! fully developed turbulent flow in a plane channel against Dean's
//! correlations (R. B. Dean, J. Fluids Eng. 100 (1978) 215), which fit the
//! measured channel data of his survey to a few percent:
//! - skin friction `C_f = 0.073 Re_m^(-1/4)`,
//! - centreline over mean velocity `U_c / U_m = 1.28 Re_m^(-0.0116)`,
//!
//! with `Re_m = U_m H / nu` over the full channel height `H`. The standard
//! model with log-law wall functions is expected within 10 % of `C_f` when
//! the wall cells sit at `y+` 30-300 (here about 80), and within 5 % of
//! the velocity ratio on a grid of ten cells across.

use hoogoven_fullsim::gas::{GasGrid, GasParams, GasSolver, KEpsilon, KEpsilonParams};

struct Channel {
    solver: GasSolver,
    turb: KEpsilon,
    iterations: usize,
    residual: f64,
}

/// Channel between no-slip walls at x = 0 and x = H, uniform inflow at the
/// bottom, pressure outlet at the top, solved to a steady state.
fn channel(h: f64, l: f64, nx: usize, nz: usize, rho: f64, mu: f64, u_in: f64) -> Channel {
    let grid = GasGrid::new(
        [nx, 1, nz],
        [0.0, 0.0, 0.0],
        [h, 0.01, l],
        [false, true, false],
        (2, true),
        &|_| true,
        &|c| if c[2] < 1e-12 { Some(0) } else { None },
    );
    let params = GasParams {
        density: rho,
        viscosity: mu,
        gravity: [0.0; 3],
        relax_velocity: 0.7,
        relax_pressure: 1.0,
        no_slip: true,
        sweeps: 4,
    };
    let turb = KEpsilon::new(
        &grid,
        KEpsilonParams {
            intensity: 0.05,
            length_scale: 0.07 * h,
        },
        u_in,
    );
    let mut s = GasSolver::new(grid, params, 1);
    s.inlet_velocity[0] = u_in;
    s.begin_step();
    let mut ch = Channel {
        solver: s,
        turb,
        iterations: 0,
        residual: 1.0,
    };
    let mut k_change = 1.0;
    while ch.iterations < 20_000 && (ch.residual > 1e-7 || k_change > 1e-7) {
        ch.residual = ch.solver.outer_iteration(f64::INFINITY);
        let k0: f64 = ch.turb.k.iter().sum();
        ch.turb.update(&mut ch.solver, f64::INFINITY);
        let k1: f64 = ch.turb.k.iter().sum();
        k_change = (k1 - k0).abs() / k1.max(1e-300);
        ch.iterations += 1;
    }
    ch
}

#[test]
fn k_epsilon_channel_matches_dean() {
    let (h, l, nx, nz) = (0.1, 6.0, 10usize, 120usize);
    let (rho, mu, u) = (1.2, 1.8e-5, 5.0);
    let re = rho * u * h / mu;
    let ch = channel(h, l, nx, nz, rho, mu, u);
    let s = &ch.solver;
    assert!(
        ch.residual < 1e-6,
        "not converged: mass residual {:e} after {} iterations",
        ch.residual,
        ch.iterations
    );
    assert!(s.finite() && ch.turb.k.iter().all(|k| k.is_finite() && *k > 0.0));
    let g = s.grid.clone();
    // Developed pressure gradient between z = 0.6 L and 0.9 L.
    let (k1, k2) = ((0.6 * nz as f64) as usize, (0.9 * nz as f64) as usize);
    let mean_p = |k: usize| (0..nx).map(|i| s.state.p[g.cell([i, 0, k])]).sum::<f64>() / nx as f64;
    let dpdz = (mean_p(k2) - mean_p(k1)) / ((k2 - k1) as f64 * g.h[2]);
    let tau_w = -dpdz * h / 2.0;
    let cf = tau_w / (0.5 * rho * u * u);
    let cf_dean = 0.073 * re.powf(-0.25);
    // Centreline velocity: the largest cell velocity of the developed row.
    let kc = (0.8 * nz as f64) as usize;
    let uc = (0..nx)
        .map(|i| s.cell_velocity(g.cell([i, 0, kc]))[2])
        .fold(0.0, f64::max);
    let ratio_dean = 1.28 * re.powf(-0.0116);
    let ratio = uc / u;
    let u_tau = (tau_w / rho).sqrt();
    let y_plus = rho * u_tau * (0.5 * h / nx as f64) / mu;
    let laminar = 12.0 * mu * u / (h * h);
    eprintln!(
        "k-epsilon channel, Re_m {re:.0}: {} iterations; C_f {cf:.5} (Dean {cf_dean:.5}, {:+.1} %); U_c/U_m {ratio:.4} (Dean {ratio_dean:.4}, {:+.1} %); wall y+ {y_plus:.0}; -dp/dz {:.3} Pa/m (laminar would be {laminar:.3})",
        ch.iterations,
        100.0 * (cf / cf_dean - 1.0),
        100.0 * (ratio / ratio_dean - 1.0),
        -dpdz
    );
    assert!(
        (30.0..300.0).contains(&y_plus),
        "wall cells at y+ {y_plus:.0}: outside the log layer the comparison says nothing"
    );
    assert!(
        (cf / cf_dean - 1.0).abs() < 0.10,
        "C_f {cf:.5} against Dean's {cf_dean:.5}"
    );
    assert!(
        (ratio / ratio_dean - 1.0).abs() < 0.05,
        "U_c/U_m {ratio:.4} against Dean's {ratio_dean:.4}"
    );
}

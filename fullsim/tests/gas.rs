//! Verification of the gas solver and its coupling (issue 5): the gas alone
//! against plane Poiseuille flow, k-epsilon against Dean's channel
//! correlations, a fixed bed against the force balance and Ergun, the
//! porosity mapping's volume conservation, and scene errors.
//!
//! Every number compared is analytic or a published correlation
//! (physics.md §4-5), at the stated tolerance.

use hoogoven_core::contact::NormalForceLimit;
use hoogoven_core::drag::{
    CouplingModel, DragModel, ergun_pressure_gradient, particle_drag_coefficient,
};
use hoogoven_fullsim::bodies::{BodyInit, clump_mass_properties};
use hoogoven_fullsim::gas::porosity::{build_stencils, porosity, solid_volume};
use hoogoven_fullsim::gas::{
    ClumpDrag, Coupling, FaceKind, GasGrid, GasParams, GasSolver, KEpsilon, KEpsilonParams,
    build_gas,
};
use hoogoven_fullsim::materials::{Interaction, Material, MaterialTable};
use hoogoven_fullsim::particles::{MaterialId, NO_BODY, SphereInit};
use hoogoven_fullsim::scene::parse_scene;
use hoogoven_fullsim::scene::shapes::NamedShape;
use hoogoven_fullsim::walls::WallSet;
use hoogoven_fullsim::world::World;
use hoogoven_fullsim::{Quat, Vec3};

/// Plane Poiseuille flow between no-slip walls at x = 0 and x = H, driven
/// by a uniform inlet at the bottom, outlet at the top; far from the inlet
/// the profile is `w(x) = 6 U (x/H)(1 - x/H)` and `dp/dz = -12 mu U / H^2`.
/// A channel between no-slip walls at x = 0 and x = H (periodic depth),
/// uniform inflow `u_in` at the bottom, pressure outlet at the top, the gas
/// at rest.
fn channel_solver(
    (h, l, nx, nz): (f64, f64, usize, usize),
    (rho, mu, u_in): (f64, f64, f64),
    relax_velocity: f64,
) -> GasSolver {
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
        relax_velocity,
        relax_pressure: 1.0,
        no_slip: true,
        sweeps: 4,
    };
    let mut s = GasSolver::new(grid, params, 1);
    s.inlet_velocity[0] = u_in;
    s.begin_step();
    s
}

#[test]
fn gas_alone_matches_plane_poiseuille() {
    let (h, l, nx, nz) = (0.1, 1.0, 16usize, 40usize);
    let (rho, mu, u_in) = (1.0, 0.01, 0.1); // Re = rho U H / mu = 1
    let mut s = channel_solver((h, l, nx, nz), (rho, mu, u_in), 0.8);
    let mut res = 1.0;
    let mut it = 0;
    while it < 5000 && res > 1e-10 {
        res = s.outer_iteration(f64::INFINITY);
        it += 1;
    }
    assert!(res < 1e-8, "not converged: residual {res:e} after {it}");
    assert!(!hoogoven_fullsim::gas::output::vtr_text(&s).contains("eddy_viscosity"));
    // Mass: what enters leaves.
    assert!((s.inflow() - s.outflow()).abs() < 1e-8 * s.inflow());
    let g = s.grid.clone();
    let k = (0.7 * nz as f64) as usize;
    let mut max_err: f64 = 0.0;
    for i in 0..nx {
        let c = g.cell([i, 0, k]);
        let w = s.cell_velocity(c)[2];
        let x = (i as f64 + 0.5) / nx as f64;
        let exact = 6.0 * u_in * x * (1.0 - x);
        max_err = max_err.max((w - exact).abs());
    }
    let peak = 1.5 * u_in;
    eprintln!("poiseuille: {it} iterations, residual {res:e}, max profile error {max_err:e} m/s");
    assert!(
        max_err < 0.01 * peak,
        "profile error {max_err:e} m/s is more than 1 % of the peak {peak}"
    );
    // Developed pressure gradient between z = 0.5 L and 0.9 L.
    let (k1, k2) = (nz / 2, (0.9 * nz as f64) as usize);
    let mean_p = |k: usize| (0..nx).map(|i| s.state.p[g.cell([i, 0, k])]).sum::<f64>() / nx as f64;
    let dpdz = (mean_p(k2) - mean_p(k1)) / ((k2 - k1) as f64 * g.h[2]);
    let exact = -12.0 * mu * u_in / (h * h);
    eprintln!("poiseuille: dp/dz {dpdz} Pa/m, exact {exact} Pa/m");
    assert!(
        (dpdz - exact).abs() < 0.01 * exact.abs(),
        "dp/dz {dpdz} Pa/m against {exact} Pa/m"
    );
}

fn one_material(density: f64) -> MaterialTable {
    MaterialTable::new(
        vec![Material {
            name: "glass".into(),
            density,
            shear_modulus: 1e7,
            poisson: 0.25,
        }],
        NormalForceLimit::None,
        |_, _| Interaction {
            restitution: 0.5,
            static_friction: 0.5,
            rolling_friction: 0.0,
        },
    )
}

fn sphere(pos: Vec3, d: f64, rho: f64) -> SphereInit {
    SphereInit {
        pos,
        vel: Vec3::zeros(),
        omega: Vec3::zeros(),
        radius: 0.5 * d,
        mass: rho * std::f64::consts::FRAC_PI_6 * d * d * d,
        material: MaterialId(0),
        body: NO_BODY,
        tag: 0,
    }
}

const FIXED_BED: &str = r#"
[scene]
name = "fixed-bed"
[run]
steps = 1
dt = 1e-5
[[materials]]
name = "glass"
density = 2500
shear_modulus = 1e7
poisson = 0.25
[[interactions]]
between = ["*", "*"]
restitution = 0.5
static_friction = 0.5
[[templates]]
name = "s"
material = "glass"
diameter = 0.01
[periodic]
x = [0.0, 0.09]
y = [0.0, 0.09]
[gas]
cells = [3, 3, 12]
min = [0.0, 0.0, 0.0]
max = [0.09, 0.09, 0.36]
density = 1.2
viscosity = 1.8e-5
gravity = false
max_iterations = 4000
tolerance = 1e-11
drag_refresh = 1
relax_velocity = 0.8
relax_pressure = 1.0
[[gas.inlets]]
name = "distributor"
min = [0.0, 0.0, -0.001]
max = [0.09, 0.09, 0.001]
velocity = 1.0
"#;

/// A face-centred cubic bed of 10 mm spheres (lattice 15 mm, porosity
/// 0.3794 in the cells it fills completely) between z = 0.09 and 0.27 m in
/// a box periodic in x and y: the pressure drop over the bed equals the
/// summed drag per unit area (force balance, to the solver's tolerance),
/// and the gradient inside it is within 20 % of Ergun at the bed's own
/// porosity over superficial velocities of 0.05 to 2 m/s (physics.md §5).
#[test]
fn fixed_bed_force_balance_and_ergun() {
    let spec = parse_scene(FIXED_BED, "fixed-bed.toml").unwrap();
    let d = 0.01;
    let a = 0.015;
    let mut world = World::new(
        one_material(2500.0),
        WallSet::default(),
        Vec3::new(0.0, 0.0, -9.81),
        0.5 * d,
    );
    world.set_periodic([Some((0.0, 0.09)), Some((0.0, 0.09)), None]);
    let basis = [
        [0.0, 0.0, 0.0],
        [0.5, 0.5, 0.0],
        [0.5, 0.0, 0.5],
        [0.0, 0.5, 0.5],
    ];
    for iz in 0..12 {
        for iy in 0..6 {
            for ix in 0..6 {
                for b in basis {
                    let p = Vec3::new(
                        (ix as f64 + b[0] + 0.25) * a,
                        (iy as f64 + b[1] + 0.25) * a,
                        0.09 + (iz as f64 + b[2] + 0.25) * a,
                    );
                    world.add_sphere(sphere(p, d, 2500.0));
                }
            }
        }
    }
    let eps_lattice = 1.0 - 4.0 * std::f64::consts::FRAC_PI_6 * d * d * d / (a * a * a);
    let area = 0.09 * 0.09;
    for u in [0.05, 0.3, 1.0, 2.0] {
        let mut g = build_gas(
            spec.gas.as_ref().unwrap(),
            &spec,
            "fixed-bed.toml",
            &world,
            1e-5,
        )
        .unwrap();
        g.inlets[0].velocity = u;
        g.dt_gas = f64::INFINITY;
        g.gas_step(&world, 0.0, false).unwrap();
        let s = &g.solver;
        assert!(
            s.last_residual < 1e-9,
            "U = {u}: residual {:e}",
            s.last_residual
        );
        let grid = &s.grid;
        let row_p = |k: usize| {
            let mut sum = 0.0;
            for j in 0..3 {
                for i in 0..3 {
                    sum += s.state.p[grid.cell([i, j, k])];
                }
            }
            sum / 9.0
        };
        // Interior rows see the lattice porosity exactly.
        let eps_in = s.state.eps[grid.cell([1, 1, 6])];
        assert!(
            (eps_in - eps_lattice).abs() < 1e-12,
            "eps {eps_in} vs {eps_lattice}"
        );
        // Force balance: rows 0 and 11 lie outside every sphere's stencil.
        let dp = row_p(0) - row_p(11);
        let drag = g.last_drag.z;
        assert!(
            (dp * area - drag).abs() < 1e-6 * drag,
            "U = {u}: dp A = {} N, summed drag = {drag} N",
            dp * area
        );
        // Gradient in the interior rows 4..=7 (z = 0.135..0.225 m).
        let grad = (row_p(4) - row_p(7)) / (3.0 * grid.h[2]);
        let ergun = ergun_pressure_gradient(1.2, 1.8e-5, eps_in, d, 1.0, u);
        eprintln!(
            "fixed bed U = {u}: eps {eps_in:.4}, dp A {:.6e} N, drag {drag:.6e} N, dp/L {grad:.3} Pa/m, Ergun {ergun:.3} Pa/m, ratio {:.3}, {} iterations",
            dp * area,
            grad / ergun,
            g.total_iterations
        );
        assert!(
            (grad / ergun - 1.0).abs() < 0.2,
            "U = {u}: dp/L = {grad} Pa/m, Ergun {ergun} Pa/m"
        );
    }
}

/// The mapping conserves the solid volume (to 1e-9 relative) for spheres
/// near masked cells, across a periodic boundary and in the box corners.
#[test]
fn porosity_mapping_conserves_volume() {
    // A slot narrowing with height: cells beyond |x| < 0.3 - 0.05 z masked.
    let half = |z: f64| 0.3 - 0.05 * z;
    let grid = GasGrid::new(
        [12, 2, 20],
        [-0.3, 0.0, 0.0],
        [0.3, 0.06, 2.0],
        [false, true, false],
        (2, true),
        &|c| c[0].abs() < half(c[2]),
        &|_| None,
    );
    let mut pos = Vec::new();
    let mut vol = Vec::new();
    let mut seed: u64 = 12345;
    let mut rnd = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    for _ in 0..2000 {
        let z = 2.0 * rnd();
        let x = (2.0 * rnd() - 1.0) * half(z);
        // Some outside the periodic range: they wrap.
        let y = -0.03 + 0.12 * rnd();
        let r = 0.005 + 0.01 * rnd();
        pos.push(Vec3::new(x, y, z));
        vol.push(4.0 / 3.0 * std::f64::consts::PI * r * r * r);
    }
    let mut st = Default::default();
    build_stencils(&grid, &pos, &vol, &mut st);
    assert_eq!(st.unmapped, 0);
    let mut solid = Vec::new();
    solid_volume(&grid, &st, &vol, &mut solid);
    let total: f64 = vol.iter().sum();
    let mapped: f64 = solid.iter().sum();
    assert!(
        (mapped - total).abs() < 1e-9 * total,
        "mapped {mapped} m^3 vs {total} m^3"
    );
    for (c, &v) in solid.iter().enumerate() {
        if !grid.fluid[c] {
            assert_eq!(v, 0.0, "masked cell {c} got solid volume");
        }
    }
    let mut eps = Vec::new();
    let clamped = porosity(&grid, &solid, 0.2, &mut eps);
    assert!(eps.iter().all(|&e| (0.2..=1.0).contains(&e)));
    let _ = clamped;
    // Faces between fluid and masked cells are walls; the top is the outlet.
    assert!(grid.faces[0].kind.contains(&FaceKind::Wall));
    assert!(grid.faces[2].kind.contains(&FaceKind::Outlet));
}

/// `clump_drag`: with "members" every sphere is sized by its own diameter;
/// with "body" the members of a clump share the drag of the clump's
/// volume-equivalent sphere by volume. A clump of two touching spheres of
/// diameter d has exactly twice a sphere's volume, so its equivalent
/// diameter is 2^(1/3) d and each member takes half; a free sphere is
/// unchanged in both modes.
#[test]
fn clump_drag_sizes_members_or_body() {
    let d = 0.02;
    let rho = 2500.0;
    let mut world = World::new(
        one_material(rho),
        WallSet::default(),
        Vec3::new(0.0, 0.0, -9.81),
        0.5 * d,
    );
    let sphere_volume = std::f64::consts::FRAC_PI_6 * d * d * d;
    let b = BodyInit {
        pos: Vec3::new(0.0, 0.0, 0.1),
        vel: Vec3::zeros(),
        quat: Quat::identity(),
        omega: Vec3::zeros(),
        mass: rho * 2.0 * sphere_volume,
        inertia: Vec3::new(1e-6, 1e-6, 1e-6),
        template: 0,
    };
    let members = [
        (0.5 * d, Vec3::new(-0.5 * d, 0.0, 0.0)),
        (0.5 * d, Vec3::new(0.5 * d, 0.0, 0.0)),
    ];
    world.add_body(&b, &members, MaterialId(0), 0);
    world.add_sphere(sphere(Vec3::new(0.1, 0.0, 0.1), d, rho));
    let n = world.particles.owned();
    assert_eq!(n, 3);
    let mut vol = Vec::new();
    Coupling::volumes(&world, &mut vol);
    let (mut dia, mut share) = (Vec::new(), Vec::new());
    Coupling::drag_sizes(&world, ClumpDrag::Members, &vol, &mut dia, &mut share);
    for s in 0..n {
        assert!(
            (dia[s] - d).abs() < 1e-15,
            "members: sphere {s} sized {}",
            dia[s]
        );
        assert_eq!(share[s], 1.0);
    }
    Coupling::drag_sizes(&world, ClumpDrag::Body, &vol, &mut dia, &mut share);
    let p = &world.particles;
    let d_eq = d * 2f64.cbrt();
    for s in 0..n {
        if p.body[s] == NO_BODY {
            assert!((dia[s] - d).abs() < 1e-15);
            assert_eq!(share[s], 1.0);
        } else {
            assert!(
                (dia[s] - d_eq).abs() < 1e-12 * d,
                "body: member {s} sized {} m, expected {d_eq} m",
                dia[s]
            );
            assert!((share[s] - 0.5).abs() < 1e-12, "share {}", share[s]);
        }
    }
}

/// What `clump_drag` means for the Case III coke (the 6-sphere bi-pyramid,
/// 2.25 member diameters wide, at the reduced scenes' 0.032 m members) in a
/// uniform bed at the runs' porosity 0.447, CO at 1.14 kg/m3 and 1.8e-5
/// Pa s, superficial 1-3.5 m/s: the bed's drag per volume with Di Felice
/// (Model B) on every member ("members") is within 10 % of Ergun's gradient
/// at the clump's volume-equivalent diameter and its sphericity (physics.md
/// §5; the sphericity from the union's exact surface: neighbouring members
/// overlap in lens caps, no three overlap), while the volume-equivalent
/// sphere ("body") gives less than 0.65 of it. So "members" carries the
/// shape's drag and "body" drops it.
#[test]
fn member_drag_of_the_bipyramid_carries_its_shape_as_ergun_with_sphericity() {
    let (d, w) = (0.032, 0.072);
    let r = 0.5 * d;
    let s = 0.5 * (w - d);
    let pi = std::f64::consts::PI;
    // Union of six spheres at the octahedron's vertices, offsets s.
    let gap = s * 2f64.sqrt(); // neighbouring members
    assert!(
        gap < d && 2.0 * s > d,
        "lens caps with four neighbours only"
    );
    assert!(
        (2.0f64 / 3.0).sqrt() * s > r,
        "no point lies in three members"
    );
    let cap_h = r - 0.5 * gap;
    let cap_v = pi * cap_h * cap_h * (3.0 * r - cap_h) / 3.0;
    let volume = 6.0 * 4.0 / 3.0 * pi * r * r * r - 12.0 * 2.0 * cap_v;
    let surface = 6.0 * (4.0 * pi * r * r - 4.0 * 2.0 * pi * r * cap_h);
    let d_eq = (6.0 * volume / pi).cbrt();
    let sphericity = pi * d_eq * d_eq / surface;
    // The scenes' shape, whose outermost centres sit at s from the middle.
    let centres = NamedShape::Bipyramid6.centres(d, w);
    assert!(centres.iter().all(|c| (c.norm() - s).abs() < 1e-15));
    let (mass, _, _, _) = clump_mass_properties(&centres, &[r; 6], 1.0, 96);
    assert!(
        (mass - volume).abs() < 0.01 * volume,
        "lattice volume {mass} against the exact {volume} m^3"
    );
    let (rho, mu, eps) = (1.14, 1.8e-5, 0.447);
    let clumps_per_m3 = (1.0 - eps) / volume;
    let bed = |dia: f64, per_clump: f64, u: f64| {
        let slip = u / eps;
        let beta = particle_drag_coefficient(
            DragModel::DiFelice,
            CouplingModel::B,
            rho,
            mu,
            eps,
            dia,
            slip,
        );
        clumps_per_m3 * per_clump * beta * slip
    };
    for u in [1.0, 2.0, 3.5] {
        let ergun = ergun_pressure_gradient(rho, mu, eps, d_eq, sphericity, u);
        let members = bed(d, 6.0, u);
        let body = bed(d_eq, 1.0, u);
        eprintln!(
            "bi-pyramid bed U = {u}: sphericity {sphericity:.3}, d_eq {d_eq:.4} m, members {members:.0} Pa/m, body {body:.0} Pa/m, Ergun {ergun:.0} Pa/m"
        );
        assert!(
            (members / ergun - 1.0).abs() < 0.1,
            "U = {u}: members {members} Pa/m against Ergun {ergun} Pa/m"
        );
        assert!(
            body / ergun < 0.65,
            "U = {u}: body {body} Pa/m against Ergun {ergun} Pa/m"
        );
    }
}

/// A bad gas section is an error naming the field, never a panic.
#[test]
fn gas_scene_errors_name_the_field() {
    let spec_text = FIXED_BED.replace("velocity = 1.0", "velocity = 1.0\nmass_flow = 2.0");
    let spec = parse_scene(&spec_text, "bad.toml").unwrap();
    let world = World::new(
        one_material(2500.0),
        WallSet::default(),
        Vec3::zeros(),
        0.005,
    );
    let e = build_gas(spec.gas.as_ref().unwrap(), &spec, "bad.toml", &world, 1e-5)
        .err()
        .unwrap();
    assert_eq!(e.field(), Some("gas.inlets[0].velocity/mass_flow"));
    let spec_text = FIXED_BED.replace("max = [0.09, 0.09, 0.36]", "max = [0.08, 0.09, 0.36]");
    let spec = parse_scene(&spec_text, "bad.toml").unwrap();
    let e = build_gas(spec.gas.as_ref().unwrap(), &spec, "bad.toml", &world, 1e-5)
        .err()
        .unwrap();
    assert_eq!(e.field(), Some("gas.min/max"));
    let spec_text = FIXED_BED.replace("cells = [3, 3, 12]", "cells = [3, 3, 12]\nspecies = \"Ar\"");
    let spec = parse_scene(&spec_text, "bad.toml").unwrap();
    let e = build_gas(spec.gas.as_ref().unwrap(), &spec, "bad.toml", &world, 1e-5)
        .err()
        .unwrap();
    assert_eq!(e.field(), Some("gas.species"));
    let spec_text = FIXED_BED.replace(
        "cells = [3, 3, 12]",
        "cells = [3, 3, 12]\nclump_drag = \"shape\"",
    );
    let spec = parse_scene(&spec_text, "bad.toml").unwrap();
    let e = build_gas(spec.gas.as_ref().unwrap(), &spec, "bad.toml", &world, 1e-5)
        .err()
        .unwrap();
    assert_eq!(e.field(), Some("gas.clump_drag"));
    assert!(e.to_string().contains("\"shape\""), "{e}");
    for (table, field) in [
        ("model = \"k_omega\"", "gas.turbulence.model"),
        (
            "model = \"k_epsilon\"\nintensity = 2.0",
            "gas.turbulence.intensity",
        ),
        (
            "model = \"k_epsilon\"\nlength_scale = -1.0",
            "gas.turbulence.length_scale",
        ),
    ] {
        let spec_text = FIXED_BED.replace(
            "[[gas.inlets]]",
            &format!("[gas.turbulence]\n{table}\n[[gas.inlets]]"),
        );
        let spec = parse_scene(&spec_text, "bad.toml").unwrap();
        let e = build_gas(spec.gas.as_ref().unwrap(), &spec, "bad.toml", &world, 1e-5)
            .err()
            .unwrap();
        assert_eq!(e.field(), Some(field));
    }
}

const FLUID_BED: &str = r#"
[scene]
name = "fluidised-bed"
seed = 5
[run]
end_time = 1.0
dt = 5e-5
threads = 1
[contact]
rolling = "none"
[[materials]]
name = "bead"
density = 1000
shear_modulus = 1e6
poisson = 0.25
[[interactions]]
between = ["*", "*"]
restitution = 0.5
static_friction = 0.3
[[templates]]
name = "bead"
material = "bead"
diameter = 0.005
[[walls]]
name = "distributor"
kind = "plane"
material = "bead"
point = [0, 0, 0]
normal = [0, 0, 1]
[periodic]
x = [0.0, 0.02]
y = [0.0, 0.02]
[[insert]]
template = "bead"
method = "lattice"
count = 550
min = [0.0, 0.0, 0.0]
max = [0.02, 0.02, 0.4]
[output]
checkpoint_every = 2000
[gas]
cells = [1, 1, 40]
min = [0.0, 0.0, 0.0]
max = [0.02, 0.02, 0.4]
density = 1.2
viscosity = 1.8e-5
every = 20
start = 0.4
ramp = 0.1
[[gas.inlets]]
name = "distributor"
min = [0.0, 0.0, -0.001]
max = [0.02, 0.02, 0.001]
velocity = U_IN
"#;

/// Ergun's minimum fluidisation velocity [m/s]: the superficial velocity at
/// which the Ergun gradient equals the bed's buoyant weight per volume,
/// `(1 - eps)(rho_p - rho_g) g`, found by bisection (Ergun is increasing).
fn ergun_umf(rho_g: f64, mu: f64, eps: f64, d: f64, rho_p: f64) -> f64 {
    let target = (1.0 - eps) * (rho_p - rho_g) * 9.81;
    let (mut lo, mut hi) = (0.0, 100.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if ergun_pressure_gradient(rho_g, mu, eps, d, 1.0, mid) < target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// The bead bed after 0.4 s of settling (saved at `ckpt` by the first
/// call, loaded by the next), with inlet velocity `u` [m/s]. Returns the
/// settled porosity (spheres centred in z = 0.03..0.12 m), and, when `run`,
/// the mean ratio of summed drag to bed weight over 0.7-1.0 s and the mean
/// centre height before the gas and at the end [m].
fn fluidise(u: f64, ckpt: &std::path::Path, run: bool) -> (f64, f64, f64, f64) {
    use hoogoven_fullsim::io::{load_checkpoint, save_checkpoint};
    use hoogoven_fullsim::scene::build_scene;
    let text = FLUID_BED.replace("U_IN", &format!("{u}"));
    let spec = parse_scene(&text, "fluid.toml").unwrap();
    let mut b = build_scene(spec, "fluid.toml", std::path::Path::new("."), Some(1)).unwrap();
    let dt = b.derived.dt;
    let settle = (0.4 / dt).round() as u64;
    if ckpt.exists() {
        load_checkpoint(ckpt, &mut b.sim, "fluid").unwrap();
    } else {
        b.sim.run_steps(settle).unwrap();
        save_checkpoint(ckpt, &b.sim, "fluid").unwrap();
    }
    let p = &b.sim.world.particles;
    let n = p.owned();
    let mean_z = |p: &hoogoven_fullsim::particles::ParticleSet| {
        (0..n).map(|i| p.pos[i].z).sum::<f64>() / n as f64
    };
    let z0 = mean_z(p);
    let band: f64 = (0..n)
        .filter(|&i| p.pos[i].z > 0.03 && p.pos[i].z < 0.12)
        .map(|i| std::f64::consts::FRAC_PI_6 * (2.0 * p.radius[i]).powi(3))
        .sum();
    let eps = 1.0 - band / (0.02 * 0.02 * 0.09);
    if !run {
        return (eps, 0.0, z0, z0);
    }
    let weight: f64 = (0..n).map(|i| p.mass[i] * 9.81).sum();
    let gas = b
        .sim
        .effect_names()
        .iter()
        .position(|&e| e == "gas")
        .unwrap();
    b.sim.run_steps((0.3 / dt).round() as u64).unwrap();
    let (mut sum, mut k) = (0.0, 0.0);
    let chunk = 20;
    let end = (1.0 / dt).round() as u64;
    while b.sim.clock.step + chunk <= end {
        b.sim.run_steps(chunk).unwrap();
        let r = b.sim.effects()[gas].report();
        sum += r["drag_on_particles_n"][2].as_f64().unwrap() / weight;
        k += 1.0;
    }
    let z1 = mean_z(&b.sim.world.particles);
    (eps, sum / k, z0, z1)
}

/// A 0.15 m bed of 5 mm beads (1000 kg/m^3) on a distributor in a periodic
/// column fluidises near Ergun's minimum fluidisation velocity at its own
/// porosity: at 0.75 U_mf the drag carries part of the weight (Ergun: about
/// 0.58, within 0.2) and the bed stays put; at 1.3 U_mf the drag carries
/// the weight (within 10 %) and the bed expands.
#[test]
fn bed_fluidises_near_ergun_minimum_fluidisation() {
    let dir = std::env::temp_dir().join(format!("hoogoven-fluid-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let ckpt = dir.join("settled.bin");
    let _ = std::fs::remove_file(&ckpt);
    let (eps, _, _, _) = fluidise(0.0, &ckpt, false);
    assert!((0.33..0.5).contains(&eps), "settled porosity {eps}");
    let umf = ergun_umf(1.2, 1.8e-5, eps, 0.005, 1000.0);
    let (_, low, z0l, z1l) = fluidise(0.75 * umf, &ckpt, true);
    let (_, high, z0h, z1h) = fluidise(1.3 * umf, &ckpt, true);
    let _ = std::fs::remove_dir_all(&dir);
    eprintln!(
        "fluidisation: eps {eps:.3}, U_mf {umf:.3} m/s; 0.75 U_mf: drag/weight {low:.3}, mean z {z0l:.4} -> {z1l:.4}; 1.3 U_mf: {high:.3}, {z0h:.4} -> {z1h:.4}"
    );
    let frac_low = {
        let e = |uu: f64| ergun_pressure_gradient(1.2, 1.8e-5, eps, 0.005, 1.0, uu);
        e(0.75 * umf) / e(umf)
    };
    assert!(
        (low - frac_low).abs() < 0.2 && low < 0.85,
        "below U_mf the drag carries {low} of the weight (Ergun: {frac_low})"
    );
    assert!(z1l < 1.02 * z0l, "the fixed bed moved: {z0l} -> {z1l}");
    assert!((high - 1.0).abs() < 0.1, "above U_mf drag/weight = {high}");
    assert!(
        z1h > 1.05 * z0h,
        "the fluidised bed did not expand: {z0h} -> {z1h}"
    );
}

/// The Case III and Case IV scenes with gas build: the grid has fluid cells,
/// every inlet selects faces, and the gas uses the study's settings (CO,
/// one gas step per 50 DEM steps, Di Felice Model B).
#[test]
fn case_iii_and_iv_gas_scenes_build() {
    use hoogoven_fullsim::scene::build_scene;
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
    for name in [
        "case-iii-ebf-slot-20ms.toml",
        "case-iii-ebf-slot-40ms.toml",
        "case-iv-charging-gas.toml",
        "reduced/case-iii-ebf-slot-20ms.toml",
        "reduced/case-iii-ebf-slot-40ms.toml",
        "reduced/case-iv-charging-gas.toml",
    ] {
        let path = root.join(name);
        let text = std::fs::read_to_string(&path).unwrap();
        let spec = parse_scene(&text, name).unwrap();
        let gas = spec.gas.clone().expect("a [gas] section");
        assert_eq!(gas.species, "CO", "{name}");
        assert_eq!(gas.every, 50, "{name}");
        let b = build_scene(spec, name, path.parent().unwrap(), Some(1))
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        let names = b.sim.effect_names();
        let k = names.iter().position(|&e| e == "gas").unwrap();
        let r = b.sim.effects()[k].report();
        assert!(r["grid"]["fluid_cells"].as_u64().unwrap() > 100, "{name}");
        for inl in r["inlets"].as_array().unwrap() {
            assert!(inl["area_m2"].as_f64().unwrap() > 0.0, "{name}: {inl}");
        }
    }
    // Without gas there is no gas effect (and no cost).
    for name in ["case-iii-ebf-slot.toml", "case-iv-charging.toml"] {
        let path = root.join(name);
        let spec = parse_scene(&std::fs::read_to_string(&path).unwrap(), name).unwrap();
        assert!(spec.gas.is_none());
        let b = build_scene(spec, name, path.parent().unwrap(), Some(1))
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(!b.sim.effect_names().contains(&"gas"), "{name}");
    }
}

/// Resuming a gas run from a checkpoint gives the same bits as running on
/// (gas state, drag column and observer are saved with the particles), and
/// two threads give the same bits as one.
#[test]
fn gas_run_resumes_and_threads_to_the_same_bits() {
    resumes_and_threads_to_the_same_bits(FLUID_BED, false);
}

#[test]
fn gas_run_with_k_epsilon_resumes_and_threads_to_the_same_bits() {
    let text = FLUID_BED.replace(
        "[[gas.inlets]]",
        "[gas.turbulence]\nmodel = \"k_epsilon\"\n[[gas.inlets]]",
    );
    resumes_and_threads_to_the_same_bits(&text, true);
}

fn resumes_and_threads_to_the_same_bits(scene: &str, turbulent: bool) {
    use hoogoven_fullsim::io::{load_checkpoint, save_checkpoint};
    use hoogoven_fullsim::scene::build_scene;
    let text = scene
        .replace("U_IN", "1.5")
        .replace("count = 550", "count = 120")
        .replace("start = 0.4", "start = 0.0")
        .replace("checkpoint_every = 2000", "checkpoint_every = 300");
    let build = |threads| {
        let spec = parse_scene(&text, "resume.toml").unwrap();
        build_scene(
            spec,
            "resume.toml",
            std::path::Path::new("."),
            Some(threads),
        )
        .unwrap()
    };
    let dir = std::env::temp_dir().join(format!(
        "hoogoven-gas-resume-{}-{turbulent}",
        std::process::id()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    let ckpt = dir.join("c.bin");
    let mut a = build(1);
    a.sim.run_steps(300).unwrap();
    save_checkpoint(&ckpt, &a.sim, "resume").unwrap();
    a.sim.run_steps(300).unwrap();
    let mut b = build(1);
    load_checkpoint(&ckpt, &mut b.sim, "resume").unwrap();
    b.sim.run_steps(300).unwrap();
    let mut c = build(2);
    c.sim.run_steps(600).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    let bits = |s: &hoogoven_fullsim::sim::Simulation| -> Vec<u64> {
        let p = &s.world.particles;
        (0..p.owned())
            .flat_map(|i| [p.pos[i].x, p.pos[i].y, p.pos[i].z, p.vel[i].z])
            .map(f64::to_bits)
            .collect()
    };
    let gas = a
        .sim
        .effect_names()
        .iter()
        .position(|&e| e == "gas")
        .unwrap();
    let drag = |s: &hoogoven_fullsim::sim::Simulation| {
        s.effects()[gas].report()["drag_on_particles_n"].clone()
    };
    assert!(drag(&a.sim)[2].as_f64().unwrap() > 0.0, "the gas must act");
    let turb = a.sim.effects()[gas].report()["turbulence"].clone();
    if turbulent {
        let k = turb["mean_k_m2_per_s2"].as_f64().unwrap();
        let ratio = turb["max_eddy_viscosity_ratio"].as_f64().unwrap();
        assert!(
            k > 0.0 && k.is_finite() && ratio > 0.0,
            "k-epsilon report: {turb}"
        );
        assert_eq!(
            turb,
            b.sim.effects()[gas].report()["turbulence"],
            "resumed k-epsilon differs"
        );
    } else {
        assert!(turb.is_null(), "laminar gas reports no turbulence: {turb}");
    }
    assert_eq!(bits(&a.sim), bits(&b.sim), "resumed run differs");
    assert_eq!(drag(&a.sim), drag(&b.sim));
    assert_eq!(bits(&a.sim), bits(&c.sim), "two threads differ");
}

/// Iterates the gas and k-epsilon to a steady state (mass residual and the
/// relative change of the summed k both below 1e-7, at most 20 000
/// iterations): the iterations taken and the last mass residual.
fn converge_steady(s: &mut GasSolver, turb: &mut KEpsilon) -> (usize, f64) {
    let (mut iterations, mut residual, mut k_change) = (0, 1.0, 1.0);
    while iterations < 20_000 && (residual > 1e-7 || k_change > 1e-7) {
        residual = s.outer_iteration(f64::INFINITY);
        let k0: f64 = turb.k.iter().sum();
        turb.update(s, f64::INFINITY);
        let k1: f64 = turb.k.iter().sum();
        k_change = (k1 - k0).abs() / k1.max(1e-300);
        iterations += 1;
    }
    (iterations, residual)
}

/// The standard k-epsilon model of the gas effect:
/// fully developed turbulent flow in a plane channel against Dean's
/// correlations (R. B. Dean, J. Fluids Eng. 100 (1978) 215), which fit the
/// measured channel data of his survey to a few percent:
/// - skin friction `C_f = 0.073 Re_m^(-1/4)`,
/// - centreline over mean velocity `U_c / U_m = 1.28 Re_m^(-0.0116)`,
///
/// with `Re_m = U_m H / nu` over the full channel height `H`. The standard
/// model with log-law wall functions is expected within 10 % of `C_f` when
/// the wall cells sit at `y+` 30-300 (here about 80), and within 5 % of
/// the velocity ratio on a grid of ten cells across.
#[test]
fn k_epsilon_channel_matches_dean() {
    let (h, l, nx, nz) = (0.1, 6.0, 10usize, 120usize);
    let (rho, mu, u) = (1.2, 1.8e-5, 5.0);
    let re = rho * u * h / mu;
    let mut s = channel_solver((h, l, nx, nz), (rho, mu, u), 0.7);
    let mut turb = KEpsilon::new(
        &s.grid,
        KEpsilonParams {
            intensity: 0.05,
            length_scale: 0.07 * h,
        },
        u,
    );
    let (iterations, residual) = converge_steady(&mut s, &mut turb);
    assert!(
        residual < 1e-6,
        "not converged: mass residual {residual:e} after {iterations} iterations"
    );
    assert!(s.finite() && turb.k.iter().all(|k| k.is_finite() && *k > 0.0));
    // ParaView frames carry the eddy viscosity when (and only when) the
    // gas is turbulent.
    assert!(hoogoven_fullsim::gas::output::vtr_text(&s).contains("Name=\"eddy_viscosity\""));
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
        iterations,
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

/// A cell the furnace wall cuts: its open fraction is the share of it
/// inside the walls (to the 1/8 resolution of the sampling), and a bed of
/// one solid fraction in the open part gives the same porosity there as in
/// an uncut cell (over the whole cell it would read far more porous).
#[test]
fn a_cell_cut_by_the_wall_has_the_porosity_of_its_open_part() {
    // Cells 0.25 m wide in x; the wall at x = 0.70 m cuts the third column
    // (0.50-0.75 m, centre inside) with 80 % of it inside, the fourth
    // (centre 0.875 m) is masked.
    let grid = GasGrid::new(
        [4, 1, 4],
        [0.0, 0.0, 0.0],
        [1.0, 0.1, 1.0],
        [false, true, false],
        (2, true),
        &|c| c[0] < 0.70,
        &|_| None,
    );
    let v = grid.cell_volume();
    for k in 0..4 {
        let full = grid.cell([1, 0, k]);
        let cut = grid.cell([2, 0, k]);
        let masked = grid.cell([3, 0, k]);
        assert_eq!(grid.open[full], 1.0);
        assert!(
            (grid.open[cut] - 0.8).abs() <= 0.125,
            "open fraction {} of the cut cell, 0.8 inside",
            grid.open[cut]
        );
        assert!(!grid.fluid[masked] && grid.open[masked] == 0.0);
    }
    // Solid fraction 0.6 of what is open in every cell.
    let solid: Vec<f64> = (0..grid.cells()).map(|c| 0.6 * grid.open[c] * v).collect();
    let mut eps = Vec::new();
    porosity(&grid, &solid, 0.1, &mut eps);
    for k in 0..4 {
        let (full, cut) = (grid.cell([1, 0, k]), grid.cell([2, 0, k]));
        assert!((eps[full] - 0.4).abs() < 1e-12, "uncut cell: {}", eps[full]);
        assert!((eps[cut] - 0.4).abs() < 1e-12, "cut cell: {}", eps[cut]);
    }
}

/// A jet into a wider duct (a sudden expansion, the tuyere's situation in
/// miniature): the total pressure `p + rho u^2 / 2` drops by the
/// Borda-Carnot loss `rho (u1 - u2)^2 / 2` (momentum balance between the
/// expansion plane and the mixed-out flow; e.g. White, Fluid Mechanics,
/// 6.9), while the static pressure *rises* by `rho u2 (u1 - u2)`, so the
/// static pressure drop from inlet to outlet is negative. Here a slot a
/// quarter of the duct's width blows 10 m/s (Re 67 000 on the slot) into a
/// duct ten widths long, standard k-epsilon; the wall friction of the duct
/// adds about 1 % (Dean's C_f). Borda-Carnot takes the pressure across the
/// expansion plane as uniform; in the solution the jet's own static
/// pressure (what the observable reads behind the inlet) lies a few
/// percent of `rho u1^2 / 2` below the pressure on the step, which drives
/// the entrainment into the jet. That is not a discretisation error: this
/// grid (16 x 160) gives -6.8 % on the loss and +9.6 % on the rise, twice
/// as fine -9.4 % and +13.5 %. Hence 15 % and 20 %.
#[test]
fn total_pressure_of_a_sudden_expansion_drops_by_borda_carnot() {
    use hoogoven_fullsim::effects::cohesive::RadialCoordinate;
    use hoogoven_fullsim::gas::{GasObserveSettings, GasObserver};
    let (w, l, nx, nz) = (0.4, 4.0, 16usize, 160usize);
    let (rho, mu, u1) = (1.2, 1.8e-5, 10.0);
    let slot = 0.25 * w;
    let grid = GasGrid::new(
        [nx, 1, nz],
        [-0.5 * w, 0.0, 0.0],
        [0.5 * w, 0.01, l],
        [false, true, false],
        (2, true),
        &|_| true,
        &|c| {
            if c[2] < 1e-12 && c[0].abs() < 0.5 * slot {
                Some(0)
            } else {
                None
            }
        },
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
    let mut s = GasSolver::new(grid, params, 1);
    s.inlet_velocity[0] = u1;
    s.begin_step();
    let mut turb = KEpsilon::new(
        &s.grid,
        KEpsilonParams {
            intensity: 0.05,
            length_scale: 0.07 * slot,
        },
        u1,
    );
    let (iterations, residual) = converge_steady(&mut s, &mut turb);
    assert!(
        residual < 1e-6 && s.finite(),
        "not converged: mass residual {residual:e} after {iterations} iterations"
    );
    let cells = s.grid.cells();
    let obs = GasObserver::new(
        GasObserveSettings {
            heights: vec![],
            radial: RadialCoordinate::AbsX,
            centre_radius: None,
            bed_porosity: 0.9,
            average_from: 0.0,
        },
        cells,
        0,
    );
    let sc = obs.scalars(&s);
    let u2 = u1 * slot / w;
    let loss = 0.5 * rho * (u1 - u2) * (u1 - u2);
    let rise = rho * u2 * (u1 - u2);
    eprintln!(
        "sudden expansion, {iterations} iterations: total pressure drop {:.3} Pa (Borda-Carnot {loss:.3} Pa, {:+.1} %), static drop {:.3} Pa (-{rise:.3} Pa expected, {:+.1} %)",
        sc.total_pressure_drop,
        100.0 * (sc.total_pressure_drop / loss - 1.0),
        sc.pressure_drop,
        100.0 * (-sc.pressure_drop / rise - 1.0),
    );
    assert!(
        (sc.total_pressure_drop / loss - 1.0).abs() < 0.15,
        "total pressure drop {} Pa against Borda-Carnot's {loss} Pa",
        sc.total_pressure_drop
    );
    assert!(
        sc.pressure_drop < 0.0 && (-sc.pressure_drop / rise - 1.0).abs() < 0.20,
        "static pressure drop {} Pa: the expansion's static rise is {rise} Pa",
        sc.pressure_drop
    );
}

/// Eight beads under a gas column with no bed above them: the sample's
/// bed-dependent scalars are not defined (NaN). Such a state used to be
/// written as JSON `null` and refused on restore ("invalid type: null,
/// expected f64"), so the run could not resume.
#[test]
fn a_gas_state_with_undefined_scalars_resumes_to_the_same_bits() {
    use hoogoven_fullsim::io::{load_checkpoint, save_checkpoint};
    use hoogoven_fullsim::scene::build_scene;
    let build = || {
        let spec = parse_scene(GAS_COLUMN, "column.toml").unwrap();
        build_scene(spec, "column.toml", std::path::Path::new("."), Some(1)).unwrap()
    };
    let dir = std::env::temp_dir().join(format!("hoogoven-gas-nan-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let ckpt = dir.join("c.bin");
    let mut a = build();
    a.sim.run_steps(150).unwrap();
    let gas = a
        .sim
        .effect_names()
        .iter()
        .position(|&e| e == "gas")
        .unwrap();
    let undefined = a.sim.effects()[gas].report()["observables"]
        .as_object()
        .unwrap()
        .values()
        .any(|v| v.is_null());
    assert!(undefined, "the case needs an undefined scalar to test");
    save_checkpoint(&ckpt, &a.sim, "nan").unwrap();
    a.sim.run_steps(150).unwrap();
    let mut b = build();
    let restored = load_checkpoint(&ckpt, &mut b.sim, "nan");
    let _ = std::fs::remove_dir_all(&dir);
    restored.unwrap();
    b.sim.run_steps(150).unwrap();
    let bits = |s: &hoogoven_fullsim::sim::Simulation| -> Vec<u64> {
        let p = &s.world.particles;
        (0..p.owned())
            .flat_map(|i| [p.pos[i].x, p.pos[i].y, p.pos[i].z, p.vel[i].z])
            .map(f64::to_bits)
            .collect()
    };
    assert_eq!(bits(&a.sim), bits(&b.sim));
    assert_eq!(
        a.sim.effects()[gas].report()["observables"],
        b.sim.effects()[gas].report()["observables"]
    );
}

/// Eight beads at the bottom of a 0.4 m gas column (inlet 0.5 m/s).
const GAS_COLUMN: &str = r#"
[scene]
name = "gas-column"
seed = 1
[run]
steps = 300
impact_speed = 1.0
[[materials]]
name = "glass"
density = 2500
shear_modulus = 1e7
poisson = 0.25
[[interactions]]
between = ["*", "*"]
restitution = 0.5
static_friction = 0.5
[[templates]]
name = "bead"
material = "glass"
diameter = 0.02
[[walls]]
name = "bin"
kind = "box"
material = "glass"
min = [-0.05, 0.0, 0.0]
max = [0.05, 0.1, 0.4]
open = ["+z"]
[[insert]]
template = "bead"
method = "lattice"
count = 8
min = [-0.049, 0.001, 0.001]
max = [0.049, 0.099, 0.2]
[gas]
cells = [2, 1, 8]
min = [-0.05, 0.0, 0.0]
max = [0.05, 0.1, 0.4]
every = 50
[[gas.inlets]]
name = "bottom"
min = [-0.05, -1.0, -0.01]
max = [0.05, 1.0, 0.01]
velocity = 0.5
"#;

/// Issue 24, item 4: averages that begin with the gas hold its start-up.
/// In the column the pressure drop falls from ~4 Pa in the first samples
/// to a steady ~0.015 Pa, and an average from 0 s reported ~1 Pa. The
/// summary now warns, naming the field and both quarter means; averages
/// from 0.05 s (after the start-up) are steady and draw no warning, and
/// their mean is the steady value.
#[test]
fn gas_averages_that_hold_the_start_up_are_warned_about() {
    use hoogoven_fullsim::io::summary::transient_warnings;
    use hoogoven_fullsim::scene::build_scene;
    let run = |average_from: f64| {
        let text = GAS_COLUMN
            .replace("every = 50", "every = 5")
            .replace("steps = 300", "steps = 3000")
            + &format!("[gas.observe]\naverage_from = {average_from}\n");
        let spec = parse_scene(&text, "column.toml").unwrap();
        let mut b = build_scene(spec, "column.toml", std::path::Path::new("."), Some(1)).unwrap();
        b.sim.run_steps(3000).unwrap();
        let gas = b
            .sim
            .effect_names()
            .iter()
            .position(|&e| e == "gas")
            .unwrap();
        let report = b.sim.effects()[gas].report();
        let mut obs = serde_json::Map::new();
        obs.insert("gas".into(), report.clone());
        let mean = report["observables"]["pressure_drop_pa"].as_f64().unwrap();
        let last = report["observables"]["pressure_drop_quarters_pa"][1]
            .as_f64()
            .unwrap();
        (transient_warnings(&obs), mean, last)
    };
    let (w, mean, last) = run(0.0);
    assert_eq!(w.len(), 1, "{w:?}");
    assert!(
        w[0].starts_with("gas.observe.average_from = 0 s"),
        "{}",
        w[0]
    );
    assert!(
        mean > 10.0 * last,
        "the start-up must dominate: {mean} vs {last} Pa"
    );
    let (w, mean, last) = run(0.05);
    assert!(w.is_empty(), "{w:?}");
    assert!(
        (mean / last - 1.0).abs() < 0.01,
        "steady: {mean} vs {last} Pa"
    );
}

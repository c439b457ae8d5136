//! Case Ib of the reference study (Adema 2014, 4.3.1, after Zhou et al.
//! 2005), run from its reduced scene files in `scenes/reduced/` as they are,
//! checked against the study's findings as numbers (issue 4):
//! - "Presence of non-spherical particles has a large influence on the
//!   particle flow [...] Layer curvature at the walls and the W-shape of the
//!   layers become much less pronounced" (4.3.1, Figure 4.4 (a) vs (b)): the
//!   bed charged with alternating clump and sphere layers curves less at the
//!   walls than the bed of sphere layers, compared, as the study does, after
//!   the same solid volume has left;
//! - "The particles become more evenly distributed along the width": the
//!   time-averaged descent next to the walls lags the mean less;
//! - "the spherical particles rotate considerably more than the
//!   non-spherical particles" (4.3.1, Figure 4.3 (a), the mixed bed);
//! - both runs discharge the volume their outlets are set to draw, and the
//!   mass balance closes (initial + charged - removed = bed).
//!
//! The two runs take one core each, about 80-90 s of CPU each (seed 5).

use hoogoven_tests::{FurnaceOutcome, obs_num as num, run_reduced_furnace};

struct Outcome {
    run: FurnaceOutcome,
    /// Tags of the charged clump layers.
    clump_tags: Vec<u64>,
}

impl std::ops::Deref for Outcome {
    type Target = FurnaceOutcome;
    fn deref(&self) -> &FurnaceOutcome {
        &self.run
    }
}

fn run(name: &str) -> Outcome {
    let run = run_reduced_furnace(name, None);
    let c = run.spec.charging.as_ref().expect("scene charges layers");
    let clumpy: Vec<bool> = c
        .layers
        .iter()
        .map(|l| {
            let t = run
                .spec
                .templates
                .iter()
                .find(|t| t.name == l.template)
                .unwrap();
            t.shape != "sphere"
        })
        .collect();
    let first_tag = c.first_tag as u64;
    let clump_tags = (0..200u64)
        .filter(|k| clumpy[*k as usize % clumpy.len()])
        .map(|k| first_tag + k)
        .collect();
    Outcome { run, clump_tags }
}

/// Mean spin [rad/s] of one material.
fn spin(o: &Outcome, material: &str) -> f64 {
    let i = o
        .spec
        .materials
        .iter()
        .position(|m| m.name == material)
        .unwrap();
    o.observe["mean_spin_rad_per_s_by_material"][i]
        .as_f64()
        .unwrap_or_else(|| panic!("no spin of {material}"))
}

/// Mean |wall curvature| [m] of the layers with tags in `tags` (all when None).
fn curvature(o: &Outcome, tags: Option<&[u64]>) -> (f64, usize) {
    let c: Vec<f64> = o.observe["layer_wall_curvature_m"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|l| tags.is_none_or(|t| t.contains(&l["tag"].as_u64().unwrap())))
        .map(|l| num(l, "curvature_m").abs())
        .collect();
    (c.iter().sum::<f64>() / c.len().max(1) as f64, c.len())
}

/// How much slower the bed descends next to the wall than across the width,
/// averaged over the profile heights: 1 - v(outermost bin) / mean v.
fn wall_lag(o: &Outcome) -> f64 {
    let p = o.observe["descent_profiles"].as_array().unwrap();
    let lag: Vec<f64> = p
        .iter()
        .map(|h| {
            let v: Vec<f64> = h["descent_m_per_s"]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().expect("descent in every bin"))
                .collect();
            1.0 - v[v.len() - 1] / (v.iter().sum::<f64>() / v.len() as f64)
        })
        .collect();
    lag.iter().sum::<f64>() / lag.len() as f64
}

#[test]
#[cfg_attr(
    not(feature = "heavy"),
    ignore = "heavy: cargo test --release -p hoogoven-tests --features heavy"
)]
fn clump_layers_curve_less_at_the_walls_than_sphere_layers() {
    let (spheres, mixed) = std::thread::scope(|s| {
        let a = s.spawn(|| run("case-ib-spheres.toml"));
        let b = s.spawn(|| run("case-ib-clumps.toml"));
        (a.join().unwrap(), b.join().unwrap())
    });
    spheres.assert_books("spheres");
    mixed.assert_books("clumps");
    // The study compares the beds after the same volume has left.
    let dv = (mixed.removed_volume - spheres.removed_volume).abs() / spheres.removed_volume;
    assert!(dv < 0.02, "removed volumes differ by {:.1} %", 100.0 * dv);

    let c_spheres = num(&spheres.observe, "mean_layer_wall_curvature_m");
    let c_mixed = num(&mixed.observe, "mean_layer_wall_curvature_m");
    let (c_clump_layers, n_clump_layers) = curvature(&mixed, Some(&mixed.clump_tags));
    let (_, n_sphere_layers) = curvature(&spheres, None);
    let (w_sphere, w_clump) = (spin(&mixed, "glass"), spin(&mixed, "glass-clumps"));
    let (lag_spheres, lag_mixed) = (wall_lag(&spheres), wall_lag(&mixed));
    println!(
        "removed {:.5} / {:.5} m3; mean |wall curvature| spheres {c_spheres:.4} m ({n_sphere_layers} layers), \
         clumps bed {c_mixed:.4} m, its clump layers {c_clump_layers:.4} m ({n_clump_layers}); \
         spin in the clumps bed: spheres {w_sphere:.2}, clumps {w_clump:.2} rad/s (spheres-only bed {:.2}); \
         descent lag at the wall: spheres {lag_spheres:.3}, clumps bed {lag_mixed:.3}",
        spheres.removed_volume,
        mixed.removed_volume,
        spin(&spheres, "glass")
    );
    assert!(
        n_clump_layers >= 4 && n_sphere_layers >= 8,
        "too few layers measured"
    );
    // "much less pronounced": below three quarters of the spheres' value.
    // The standard error of a run's mean over its layers (from the layer to
    // layer scatter) is about 15 % of the spheres' value, so a quarter less
    // is beyond it. (The ratio with the scenes' seed 5 was 0.34; with seeds
    // 6, 7, 8 0.58, 0.76, 0.43: the margin is seed-dependent, the sign is not.)
    assert!(
        c_mixed < 0.75 * c_spheres,
        "wall curvature of the clumps bed {c_mixed:.4} m is not clearly below the spheres' {c_spheres:.4} m"
    );
    // The clump layers alone (6 of them): the criterion, noisier
    // (ratio 0.31, 0.78, 0.91, 0.58 with seeds 5, 6, 7, 8).
    assert!(
        c_clump_layers < c_spheres,
        "clump layers' wall curvature {c_clump_layers:.4} m not below the sphere layers' {c_spheres:.4} m"
    );
    // Seeds 5-8: spheres 0.124, 0.115, 0.125, 0.114; clumps bed 0.051, 0.088,
    // 0.071, 0.070.
    assert!(
        lag_mixed < lag_spheres,
        "descent next to the wall lags by {lag_mixed:.3} in the clumps bed, {lag_spheres:.3} in the spheres'"
    );
    // "considerably more": at least a quarter more (seeds 5-8: 1.55-1.63 x).
    assert!(
        w_sphere > 1.25 * w_clump,
        "spheres spin {w_sphere:.2} rad/s, clumps {w_clump:.2} rad/s"
    );
}

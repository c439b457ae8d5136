//! STL meshes as walls: ASCII and binary files parse to the same triangles,
//! malformed files are errors naming the line, and a sphere dropped on a
//! mesh floor rests on it.
use hoogoven_fullsim::walls::stl::parse_stl;

const ASCII: &str = "solid floor
facet normal 0 0 1
 outer loop
  vertex 0 0 0
  vertex 1000 0 0
  vertex 1000 1000 0
 endloop
endfacet
facet normal 0 0 1
 outer loop
  vertex 0 0 0
  vertex 1000 1000 0
  vertex 0 1000 0
 endloop
endfacet
endsolid floor
";

fn binary(tris: &[[[f32; 3]; 3]]) -> Vec<u8> {
    let mut b = vec![0u8; 80];
    b.extend_from_slice(&(tris.len() as u32).to_le_bytes());
    for t in tris {
        b.extend_from_slice(&[0u8; 12]);
        for v in t {
            for c in v {
                b.extend_from_slice(&c.to_le_bytes());
            }
        }
        b.extend_from_slice(&[0u8; 2]);
    }
    b
}

#[test]
fn ascii_and_binary_give_the_same_triangles_in_metres() {
    let a = parse_stl(ASCII.as_bytes(), 0.001).unwrap();
    let b = parse_stl(
        &binary(&[
            [[0.0, 0.0, 0.0], [1000.0, 0.0, 0.0], [1000.0, 1000.0, 0.0]],
            [[0.0, 0.0, 0.0], [1000.0, 1000.0, 0.0], [0.0, 1000.0, 0.0]],
        ]),
        0.001,
    )
    .unwrap();
    assert_eq!(a.len(), 2);
    assert_eq!(a, b);
    assert!((a[0][1].x - 1.0).abs() < 1e-12, "scaled from mm to m");
}

#[test]
fn malformed_files_are_errors_that_name_the_line() {
    let bad = ASCII.replace("vertex 1000 0 0", "vertex 1000 zero 0");
    let e = parse_stl(bad.as_bytes(), 1.0).unwrap_err();
    assert!(e.contains("line 5") && e.contains("zero"), "{e}");
    let short = ASCII.replace(
        "  vertex 1000 1000 0\n endloop\nendfacet\nfacet",
        " endloop\nendfacet\nfacet",
    );
    let e = parse_stl(short.as_bytes(), 1.0).unwrap_err();
    assert!(e.contains("3 vertices"), "{e}");
    assert!(parse_stl(b"", 1.0).is_err());
    assert!(parse_stl(&[0xff, 0xfe, 0x00, 0x01], 1.0).is_err());
}

/// Issue 24, item 12: a binary STL with a NaN or infinite vertex, or with
/// no triangles, is refused as the ASCII reader refuses it (a NaN triangle
/// used to vanish silently and let spheres fall through).
#[test]
fn binary_stl_with_non_finite_vertices_or_no_triangles_is_refused() {
    let good = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]];
    for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        let e = parse_stl(
            &binary(&[good, [[0.0, 0.0, 0.0], [bad, 0.0, 0.0], [1.0, 1.0, 0.0]]]),
            1.0,
        )
        .unwrap_err();
        assert!(e.contains("triangle 1") && e.contains("finite"), "{e}");
    }
    let e = parse_stl(&binary(&[]), 1.0).unwrap_err();
    assert!(e.contains("no triangles"), "{e}");
    assert!(parse_stl(&binary(&[good]), 1.0).is_ok());
}

#[test]
fn a_sphere_rests_on_a_mesh_floor() {
    let dir = std::env::temp_dir().join(format!("hoogoven-stl-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("floor.stl"), ASCII).unwrap();
    let scene = r#"
[scene]
name = "stl-floor"
[run]
end_time = 0.3
threads = 1
[[materials]]
name = "m"
density = 2500
shear_modulus = 1e7
poisson = 0.25
[[interactions]]
between = ["*", "*"]
restitution = 0.3
static_friction = 0.5
[[templates]]
name = "ball"
material = "m"
diameter = 0.02
[[walls]]
name = "floor"
kind = "stl"
material = "m"
file = "floor.stl"
scale = 0.001
[[insert]]
template = "ball"
method = "lattice"
count = 1
min = [0.4, 0.4, 0.02]
max = [0.45, 0.45, 0.1]
"#;
    let spec = hoogoven_fullsim::scene::parse_scene(scene, "stl.toml").unwrap();
    let mut b = hoogoven_fullsim::scene::build_scene(spec, "stl.toml", &dir, None).unwrap();
    let steps = b.steps;
    b.sim.run_steps(steps).unwrap();
    let p = &b.sim.world.particles;
    // Resting on the mesh: centre one radius above it, within the Hertz
    // static overlap (m g = 4/3 E* sqrt(R) d^1.5 gives d ~ 3e-6 m here).
    assert!((p.pos[0].z - 0.01).abs() < 2e-5, "z = {}", p.pos[0].z);
    assert!(p.vel[0].norm() < 1e-3, "v = {}", p.vel[0].norm());
    std::fs::remove_dir_all(&dir).ok();
}

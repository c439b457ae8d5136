//! A steady-state step allocates nothing: a settled bed stepped between two
//! list rebuilds, on one and two threads, under a counting global
//! allocator. Its own test binary, so that no other test's allocations
//! are counted.

use hoogoven_fullsim::scene::{build_scene, parse_scene};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicU64, Ordering};

struct Counting;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

// SAFETY: forwards to the system allocator; only counts.
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

const BED: &str = r#"
[scene]
name = "alloc-bed"
seed = 3
[run]
steps = 1
dt = 2e-5
skin = 0.002
impact_speed = 1.0
[contact]
rolling = "none"
[[materials]]
name = "m"
density = 2500
shear_modulus = 1e7
poisson = 0.25
[[interactions]]
between = ["*", "*"]
restitution = 0.3
static_friction = 0.5
rolling_friction = 0.0
[[templates]]
name = "ball"
material = "m"
diameter = 0.01
[[walls]]
name = "box"
kind = "box"
material = "m"
min = [0, 0, 0]
max = [0.1, 0.1, 0.4]
open = ["+z"]
[[insert]]
template = "ball"
method = "lattice"
count = 1500
min = [0, 0, 0]
max = [0.1, 0.1, 0.4]
"#;

#[test]
fn a_steady_state_step_allocates_nothing() {
    for threads in [1, 2] {
        let spec = parse_scene(BED, "alloc-bed.toml").unwrap();
        let mut b = build_scene(
            spec,
            "alloc-bed.toml",
            std::path::Path::new("."),
            Some(threads),
        )
        .unwrap();
        // Let the bed settle until the lists stop being rebuilt.
        b.sim.run_steps(20_000).unwrap();
        let (mut quiet, mut tries) = (false, 0);
        while !quiet && tries < 20 {
            let r0 = b.sim.rebuilds;
            let a0 = ALLOCATIONS.load(Ordering::Relaxed);
            b.sim.run_steps(200).unwrap();
            let a1 = ALLOCATIONS.load(Ordering::Relaxed);
            if b.sim.rebuilds == r0 {
                quiet = true;
                assert_eq!(
                    a1 - a0,
                    0,
                    "{threads} thread(s): {} allocations in 200 steps without a rebuild",
                    a1 - a0
                );
            }
            tries += 1;
        }
        assert!(
            quiet,
            "{threads} thread(s): the bed never went 200 steps without a rebuild"
        );
    }
}

//! Periodic boundaries as an effect: wrapping, ghost images, force folding.
//!
//! Owns: wrapping owned spheres and bodies back
//! into the box at rebuilds (counting wraps in the image columns), creating
//! ghost images of spheres near a periodic face, keeping ghosts' kinematics
//! equal to their sources', and folding ghost forces back onto sources.
//! Must not: keep its own copy of the periodic box (the world's
//! `periodic_box` is the one), or exist in a scene without periodic axes.
//!
//! NOTE: ghosts (not the minimum-image rule) make a box thinner than two
//! interaction ranges work: a sphere may touch another and that other's image
//! at once, as in a slot 1.8 particle diameters deep.

use super::{Anomaly, Effect, Stage, StepContext};
use crate::Vec3;
use crate::particles::NO_BODY;

/// Periodic boundaries over the world's `periodic_box`.
#[derive(Clone, Debug)]
pub struct PeriodicEffect {
    /// Distance from a face within which a sphere gets a ghost [m]: at least
    /// the largest pair interaction range (two radii plus the skin).
    pub cut: f64,
    shifts: Vec<Vec3>,
}

impl PeriodicEffect {
    pub fn new(cut: f64) -> Self {
        PeriodicEffect {
            cut,
            shifts: Vec::new(),
        }
    }

    fn wrap(&self, ctx: &mut StepContext) {
        let w = &mut *ctx.world;
        let axes = w.periodic_box();
        let p = &mut w.particles;
        for i in 0..p.owned() {
            if p.body[i] != NO_BODY {
                continue;
            }
            for a in 0..3 {
                if let Some((lo, hi)) = axes[a] {
                    let l = hi - lo;
                    let k = ((p.pos[i][a] - lo) / l).floor();
                    if k != 0.0 {
                        p.pos[i][a] -= k * l;
                        w.images[i][a] += k as i32;
                    }
                }
            }
        }
        let mut moved = false;
        for b in 0..w.bodies.len() {
            for a in 0..3 {
                if let Some((lo, hi)) = axes[a] {
                    let l = hi - lo;
                    let k = ((w.bodies.pos[b][a] - lo) / l).floor();
                    if k != 0.0 {
                        w.bodies.pos[b][a] -= k * l;
                        w.body_images[b][a] += k as i32;
                        moved = true;
                    }
                }
            }
        }
        if moved {
            w.bodies.update_members(&mut w.particles);
        }
        // Members carry their body's wrap count.
        for b in 0..w.bodies.len() {
            for k in w.bodies.members(b) {
                w.images[w.bodies.member_particle[k] as usize] = w.body_images[b];
            }
        }
    }

    fn make_ghosts(&mut self, ctx: &mut StepContext) {
        let w = &mut *ctx.world;
        let axes = w.periodic_box();
        let length = |a: usize| axes[a].map_or(0.0, |(lo, hi)| hi - lo);
        self.shifts.clear();
        let owned = w.particles.owned();
        let periodic: Vec<usize> = (0..3).filter(|&a| axes[a].is_some()).collect();
        // Clump members may sit outside the box (only bodies are wrapped):
        // widen the ghost band by how far any sphere is out, so a sphere
        // facing such a member's image still gets its ghost.
        let mut out = [0.0f64; 3];
        for &a in &periodic {
            let (lo, hi) = axes[a].unwrap_or((0.0, 0.0));
            for x in w.particles.pos[..owned].iter().map(|p| p[a]) {
                out[a] = out[a].max(lo - x).max(x - hi);
            }
        }
        for i in 0..owned {
            // Every non-zero combination of -1/0/+1 over the periodic axes.
            let combos = 3usize.pow(periodic.len() as u32);
            for c in 0..combos {
                let mut code = [0i32; 3];
                let mut t = c;
                let mut ok = true;
                for &a in &periodic {
                    let s = (t % 3) as i32 - 1;
                    t /= 3;
                    code[a] = s;
                    if s != 0 {
                        let (lo, hi) = axes[a].unwrap_or((0.0, 0.0));
                        let x = w.particles.pos[i][a];
                        ok &= if s > 0 {
                            x < lo + self.cut + out[a]
                        } else {
                            x > hi - self.cut - out[a]
                        };
                    }
                }
                if !ok || code == [0; 3] {
                    continue;
                }
                let shift = Vec3::new(
                    code[0] as f64 * length(0),
                    code[1] as f64 * length(1),
                    code[2] as f64 * length(2),
                );
                w.particles.push_ghost(i, shift);
                w.ghost_src.push(i as u32);
                let img = w.images[i];
                w.images
                    .push([img[0] - code[0], img[1] - code[1], img[2] - code[2]]);
                self.shifts.push(shift);
            }
        }
    }
}

impl Effect for PeriodicEffect {
    fn name(&self) -> &'static str {
        "periodic"
    }

    fn stages(&self) -> &'static [Stage] {
        &[
            Stage::PreRebuild,
            Stage::MakeGhosts,
            Stage::PostDrift,
            Stage::PostForce,
        ]
    }

    fn order(&self, stage: Stage) -> i32 {
        // Ghosts follow their sources after clumps placed their members, and
        // ghost forces reach their sources before clumps gather them.
        match stage {
            Stage::PostDrift => 10,
            Stage::PostForce => -10,
            _ => 0,
        }
    }

    fn run(&mut self, stage: Stage, ctx: &mut StepContext) -> Result<(), Anomaly> {
        debug_assert!(
            ctx.world.periodic(),
            "periodic effect on a world without image columns"
        );
        match stage {
            Stage::PreRebuild => self.wrap(ctx),
            Stage::MakeGhosts => self.make_ghosts(ctx),
            Stage::PostDrift => {
                let w = &mut *ctx.world;
                let owned = w.particles.owned();
                let p = &mut w.particles;
                for (g, &src) in w.ghost_src.iter().enumerate() {
                    let (s, d) = (src as usize, owned + g);
                    p.pos[d] = p.pos[s] + self.shifts[g];
                    p.vel[d] = p.vel[s];
                    p.omega[d] = p.omega[s];
                }
            }
            Stage::PostForce => {
                let w = &mut *ctx.world;
                let owned = w.particles.owned();
                let p = &mut w.particles;
                for (g, &src) in w.ghost_src.iter().enumerate() {
                    let (s, d) = (src as usize, owned + g);
                    let (f, t) = (p.force[d], p.torque[d]);
                    p.force[s] += f;
                    p.torque[s] += t;
                }
            }
            _ => {}
        }
        Ok(())
    }
}

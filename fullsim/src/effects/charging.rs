//! Burden charging as an effect: layers dropped on the stock line.
//!
//! Owns: measuring the stock line (the bed surface), deciding when it has
//! fallen below the charging level, and inserting the next layer of the
//! cycle in radial zones (like a rotating chute: counts per zone, ore near
//! the wall, coke across the width), each layer with its own tag.
//! A layer whose count does not fit between `release_z` and the top of the
//! container at once is charged as a stream: what fits is placed, the rest
//! at the following checks as the first part falls clear, like a chute that
//! keeps pouring. No new layer starts while one is still pouring. The
//! first `fill_layers` layers are charged once (an initial fill), the rest
//! repeat.
//! Must not: insert while ghost images exist; it asks for a list rebuild and
//! inserts in the rebuild's `PreRebuild` stage.

use super::observe::finite_or_null;
use super::{Anomaly, Effect, Stage, StepContext};
use crate::Vec3;
use crate::rng::Pcg32;
use crate::scene::insert::{Template, insert_lattice};
use crate::world::Change;

/// One zone of a layer: where and how many.
#[derive(Clone, Debug, PartialEq)]
pub struct ChargeZone {
    /// Radial band [m]: |x| for slots, sqrt(x^2+y^2) for rings.
    pub r_min: f64,
    pub r_max: f64,
    pub count: usize,
}

/// One layer of the charging cycle.
#[derive(Clone, Debug)]
pub struct ChargeLayer {
    pub template: Template,
    pub zones: Vec<ChargeZone>,
}

/// The part of a layer's zone still to be placed: its insertion box and
/// how many instances are left.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
struct Pouring {
    zone: usize,
    lo: [f64; 3],
    hi: [f64; 3],
    left: usize,
}

/// Checks in a row that place nothing of a pouring layer before its
/// remainder is dropped and the layer counted short: 100 checks (2 s at the
/// default interval) is many times the time a released block takes to fall
/// clear of the release box.
const GIVE_UP_CHECKS: u32 = 100;

/// Shape of the charging cross-section.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ChargeGeometry {
    /// A slot: zones are x bands, mirrored to -x when `mirror` (full width),
    /// spanning y in [y0, y1].
    Slot { y0: f64, y1: f64, mirror: bool },
    /// A body of revolution: zones are annuli.
    Ring,
}

/// Charging state and settings.
#[derive(Clone, Debug)]
pub struct ChargingEffect {
    pub layers: Vec<ChargeLayer>,
    pub geometry: ChargeGeometry,
    /// Charge when the stock line is below this height [m].
    pub stock_level: f64,
    /// Layers are released from this height up [m].
    pub release_z: f64,
    /// Release velocity [m/s].
    pub velocity: Vec3,
    /// Radial extent used to measure the stock line [m].
    pub probe_r: (f64, f64),
    /// Check interval in steps.
    pub every: u64,
    /// Stop after this many layers (0: never).
    pub max_layers: u64,
    /// First tag given to a charged layer; layer k gets `first_tag + k`.
    pub first_tag: u32,
    /// The first this many `layers` are charged once each (an initial
    /// fill); the rest repeat.
    pub fill_layers: usize,
    rng: Pcg32,
    charged: u64,
    want: bool,
    last_stock_line: f64,
    /// Time of the first check, after the first layer was charged, that
    /// found the resting burden's stock line at or above `stock_level` [s]:
    /// the bed has filled; NaN until then.
    first_full: f64,
    inserted_particles: u64,
    short_layers: u64,
    /// The layer being poured: its cycle index, tag and what is left.
    pouring: Vec<Pouring>,
    pouring_layer: usize,
    pouring_tag: u32,
    /// Checks in a row at which nothing of `pouring` could be placed.
    idle_checks: u32,
}

impl ChargingEffect {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        layers: Vec<ChargeLayer>,
        geometry: ChargeGeometry,
        stock_level: f64,
        release_z: f64,
        velocity: Vec3,
        probe_r: (f64, f64),
        every: u64,
        max_layers: u64,
        first_tag: u32,
        seed: u64,
    ) -> Self {
        ChargingEffect {
            layers,
            geometry,
            stock_level,
            release_z,
            velocity,
            probe_r,
            every: every.max(1),
            max_layers,
            first_tag,
            fill_layers: 0,
            rng: Pcg32::new(seed, 0x6368_6172),
            charged: 0,
            want: false,
            last_stock_line: f64::NAN,
            first_full: f64::NAN,
            inserted_particles: 0,
            short_layers: 0,
            pouring: Vec::new(),
            pouring_layer: 0,
            pouring_tag: 0,
            idle_checks: 0,
        }
    }

    /// Layers charged so far.
    pub fn charged(&self) -> u64 {
        self.charged
    }

    fn radial(&self, p: &Vec3) -> f64 {
        match self.geometry {
            ChargeGeometry::Slot { .. } => p.x.abs(),
            ChargeGeometry::Ring => (p.x * p.x + p.y * p.y).sqrt(),
        }
    }

    /// The stock line: the mean over radial bins of the highest sphere top
    /// in each bin, within `probe_r` [m]; -inf for an empty bed.
    pub fn stock_line(&self, world: &crate::world::World) -> f64 {
        self.stock_line_of(world, |_| true)
    }

    /// The stock line of the resting burden: as `stock_line`, over spheres
    /// slower than half the release speed (at least 0.1 m/s), so that layers
    /// still falling from the release height do not count as bed.
    fn resting_stock_line(&self, world: &crate::world::World) -> f64 {
        let v = (0.5 * self.velocity.norm()).max(0.1);
        let p = &world.particles;
        self.stock_line_of(world, |i| p.vel[i].norm_squared() < v * v)
    }

    fn stock_line_of(&self, world: &crate::world::World, keep: impl Fn(usize) -> bool) -> f64 {
        const BINS: usize = 16;
        let (r0, r1) = self.probe_r;
        let mut top = [f64::NEG_INFINITY; BINS];
        let p = &world.particles;
        for i in 0..p.owned() {
            if !keep(i) {
                continue;
            }
            let r = self.radial(&p.pos[i]);
            if r < r0 || r >= r1 {
                continue;
            }
            let b = (((r - r0) / (r1 - r0)) * BINS as f64) as usize;
            let b = b.min(BINS - 1);
            top[b] = top[b].max(p.pos[i].z + p.radius[i]);
        }
        let filled: Vec<f64> = top.iter().copied().filter(|t| t.is_finite()).collect();
        if filled.is_empty() {
            f64::NEG_INFINITY
        } else {
            filled.iter().sum::<f64>() / filled.len() as f64
        }
    }

    /// Index into `layers` of the `n`-th charged layer (from 0): the fill
    /// layers once, in order, then the others in a repeating cycle.
    fn layer_index(&self, n: u64) -> usize {
        let fill = self.fill_layers as u64;
        if n < fill {
            n as usize
        } else {
            let cycle = (self.layers.len() - self.fill_layers) as u64;
            (fill + (n - fill) % cycle) as usize
        }
    }

    /// Starts the next layer of the cycle: its zones' boxes and counts
    /// become the pouring remainder, and as much as fits is placed now.
    fn start_layer(&mut self, world: &mut crate::world::World) {
        let k = self.layer_index(self.charged);
        self.pouring_layer = k;
        self.pouring_tag = self.first_tag + self.charged as u32;
        self.pouring.clear();
        self.idle_checks = 0;
        for (z, zone) in self.layers[k].zones.iter().enumerate() {
            let mut push = |lo: Vec3, hi: Vec3, left: usize| {
                if left > 0 {
                    self.pouring.push(Pouring {
                        zone: z,
                        lo: [lo.x, lo.y, lo.z],
                        hi: [hi.x, hi.y, hi.z],
                        left,
                    });
                }
            };
            match self.geometry {
                ChargeGeometry::Slot { y0, y1, mirror } => {
                    let h = 10.0 * (zone.r_max - zone.r_min).max(1.0);
                    let right = (
                        Vec3::new(zone.r_min, y0, self.release_z),
                        Vec3::new(zone.r_max, y1, self.release_z + h),
                    );
                    if mirror {
                        let half = zone.count / 2;
                        push(right.0, right.1, zone.count - half);
                        push(
                            Vec3::new(-zone.r_max, y0, self.release_z),
                            Vec3::new(-zone.r_min, y1, self.release_z + h),
                            half,
                        );
                    } else {
                        push(right.0, right.1, zone.count);
                    }
                }
                ChargeGeometry::Ring => {
                    let h = 10.0 * zone.r_max;
                    push(
                        Vec3::new(-zone.r_max, -zone.r_max, self.release_z),
                        Vec3::new(zone.r_max, zone.r_max, self.release_z + h),
                        zone.count,
                    );
                }
            }
        }
        self.charged += 1;
        self.pour(world);
    }

    /// Places as much of the pouring remainder as fits now; drops it, and
    /// counts the layer short, after `GIVE_UP_CHECKS` checks in a row that
    /// place nothing.
    fn pour(&mut self, world: &mut crate::world::World) {
        let layer = &self.layers[self.pouring_layer];
        // Spheres charged earlier may lie across a periodic face from the
        // release box: the new ones are checked against their images.
        let images = world.periodic_shifts();
        let mass_before = world.total_mass();
        let mut placed = 0;
        for part in &mut self.pouring {
            let lo = Vec3::new(part.lo[0], part.lo[1], part.lo[2]);
            let hi = Vec3::new(part.hi[0], part.hi[1], part.hi[2]);
            let before = world.particle_count();
            let got = match self.geometry {
                ChargeGeometry::Slot { .. } => insert_lattice(
                    world,
                    &layer.template,
                    part.left,
                    lo,
                    hi,
                    self.velocity,
                    self.pouring_tag,
                    &mut self.rng,
                    &images,
                ),
                ChargeGeometry::Ring => insert_ring(
                    world,
                    &layer.template,
                    part.left,
                    &layer.zones[part.zone],
                    lo,
                    hi,
                    self.velocity,
                    self.pouring_tag,
                    &mut self.rng,
                    &images,
                ),
            };
            part.left -= got.placed;
            placed += got.placed;
            self.inserted_particles += (world.particle_count() - before) as u64;
        }
        world.mass_balance.charged += world.total_mass() - mass_before;
        self.pouring.retain(|p| p.left > 0);
        if placed > 0 {
            self.idle_checks = 0;
        } else if !self.pouring.is_empty() {
            self.idle_checks += 1;
            if self.idle_checks >= GIVE_UP_CHECKS {
                self.pouring.clear();
                self.short_layers += 1;
            }
        }
    }
}

/// Lattice insertion restricted to an annulus.
#[allow(clippy::too_many_arguments)]
fn insert_ring(
    world: &mut crate::world::World,
    t: &Template,
    count: usize,
    zone: &ChargeZone,
    lo: Vec3,
    hi: Vec3,
    vel: Vec3,
    tag: u32,
    rng: &mut Pcg32,
    images: &[Vec3],
) -> crate::scene::insert::Inserted {
    // Lattice points of the annulus's bounding box; those whose bounding
    // sphere leaves the annulus are skipped.
    let rb = t.bounding_radius();
    let a = 2.0 * rb * 1.05;
    let mut placed = 0;
    let mut occ = crate::scene::insert::Occupancy::of_world_with_images(
        world,
        2.0 * rb.max(world.max_radius),
        images,
    );
    let nx = ((hi.x - lo.x) / a).floor() as i64;
    let nz = ((hi.z - lo.z) / a).floor() as i64;
    'outer: for iz in 0..nz {
        for iy in 0..nx {
            for ix in 0..nx {
                if placed == count {
                    break 'outer;
                }
                let c = lo + Vec3::new(rb + ix as f64 * a, rb + iy as f64 * a, rb + iz as f64 * a);
                let rho = (c.x * c.x + c.y * c.y).sqrt();
                if rho - rb < zone.r_min || rho + rb > zone.r_max {
                    continue;
                }
                if crate::scene::insert::touches_wall(world, &c, rb) || !occ.is_free(&c, rb) {
                    continue;
                }
                let d = t.draw_diameter(rng);
                let q = if matches!(t.kind, crate::scene::insert::TemplateKind::Clump { .. }) {
                    rng.rotation()
                } else {
                    crate::Quat::identity()
                };
                t.place(world, c, q, vel, d, tag);
                occ.add(c, rb);
                placed += 1;
            }
        }
    }
    crate::scene::insert::Inserted {
        placed,
        requested: count,
    }
}

impl Effect for ChargingEffect {
    fn name(&self) -> &'static str {
        "charging"
    }

    fn stages(&self) -> &'static [Stage] {
        &[Stage::EndStep, Stage::PreRebuild]
    }

    fn order(&self, stage: Stage) -> i32 {
        // Insert before periodic wrapping sees the new spheres.
        if stage == Stage::PreRebuild { -20 } else { 0 }
    }

    fn run(&mut self, stage: Stage, ctx: &mut StepContext) -> Result<(), Anomaly> {
        match stage {
            Stage::EndStep => {
                if ctx.clock.step % self.every != 0 {
                    return Ok(());
                }
                let pouring = !self.pouring.is_empty();
                if !pouring && self.max_layers > 0 && self.charged >= self.max_layers {
                    return Ok(());
                }
                let line = self.stock_line(ctx.world);
                self.last_stock_line = line;
                // Full: the resting burden, after charging began, at the
                // level (an initial fill still settling, or a layer still
                // falling, does not count).
                if self.first_full.is_nan()
                    && self.charged > 0
                    && line >= self.stock_level
                    && self.resting_stock_line(ctx.world) >= self.stock_level
                {
                    self.first_full = ctx.clock.time;
                }
                // While a layer pours, place more of it; otherwise charge
                // the next layer when the line is below the level.
                if (pouring || line < self.stock_level) && !self.want {
                    self.want = true;
                    ctx.world.pending.push(Change::Rebuild);
                }
            }
            Stage::PreRebuild => {
                if self.want {
                    self.want = false;
                    if self.pouring.is_empty() {
                        self.start_layer(ctx.world);
                    } else {
                        self.pour(ctx.world);
                    }
                }
            }
            _ => {}
        }
        Ok(())
    }

    fn report(&self) -> serde_json::Value {
        serde_json::json!({
            "layers_charged": self.charged,
            "particles_charged": self.inserted_particles,
            "layers_short_of_count": self.short_layers,
            "particles_still_pouring": self.pouring.iter().map(|p| p.left).sum::<usize>(),
            "max_layers": self.max_layers,
            "fill_layers": self.fill_layers,
            "stock_line_m": finite_or_null(self.last_stock_line),
            "stock_level_m": self.stock_level,
            "stock_level_first_reached_s": finite_or_null(self.first_full),
        })
    }

    fn save(&self) -> serde_json::Value {
        serde_json::json!({
            "rng": self.rng, "charged": self.charged, "want": self.want,
            "inserted": self.inserted_particles, "short": self.short_layers,
            "first_full": finite_or_null(self.first_full), "last_line": finite_or_null(self.last_stock_line),
            "pouring": self.pouring, "pouring_layer": self.pouring_layer,
            "pouring_tag": self.pouring_tag, "idle_checks": self.idle_checks,
        })
    }

    fn restore(&mut self, s: &serde_json::Value) -> Result<(), String> {
        let get = |k: &str| s.get(k).cloned().ok_or_else(|| format!("missing '{k}'"));
        self.rng = serde_json::from_value(get("rng")?).map_err(|e| e.to_string())?;
        self.charged = serde_json::from_value(get("charged")?).map_err(|e| e.to_string())?;
        self.want = serde_json::from_value(get("want")?).map_err(|e| e.to_string())?;
        self.inserted_particles =
            serde_json::from_value(get("inserted")?).map_err(|e| e.to_string())?;
        self.short_layers = serde_json::from_value(get("short")?).map_err(|e| e.to_string())?;
        // Added later: checkpoints written before have neither (NaN: not
        // yet full, no line measured).
        let opt = |k: &str| {
            s.get(k)
                .and_then(serde_json::Value::as_f64)
                .unwrap_or(f64::NAN)
        };
        self.first_full = opt("first_full");
        self.last_stock_line = opt("last_line");
        // Added later still: older checkpoints were written between layers
        // (a layer was placed whole or short at once), so nothing pours.
        self.pouring = match s.get("pouring") {
            Some(v) => serde_json::from_value(v.clone()).map_err(|e| e.to_string())?,
            None => Vec::new(),
        };
        let int = |k: &str| s.get(k).and_then(serde_json::Value::as_u64).unwrap_or(0);
        self.pouring_layer = int("pouring_layer") as usize;
        self.pouring_tag = int("pouring_tag") as u32;
        self.idle_checks = int("idle_checks") as u32;
        if self.pouring_layer >= self.layers.len()
            || self
                .pouring
                .iter()
                .any(|p| p.zone >= self.layers[self.pouring_layer].zones.len())
        {
            return Err(format!(
                "pouring layer {} does not match the scene's {} charging layers",
                self.pouring_layer,
                self.layers.len()
            ));
        }
        Ok(())
    }
}

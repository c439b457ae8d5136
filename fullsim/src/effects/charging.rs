//! Burden charging as an effect: layers dropped on the stock line.
//!
//! Owns: measuring the stock line (the bed surface), deciding when it has
//! fallen below the charging level, and inserting the next layer of the
//! cycle in radial zones (like a rotating chute: counts per zone, ore near
//! the wall, coke across the width), each layer with its own tag.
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
            rng: Pcg32::new(seed, 0x6368_6172),
            charged: 0,
            want: false,
            last_stock_line: f64::NAN,
            first_full: f64::NAN,
            inserted_particles: 0,
            short_layers: 0,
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

    fn insert_layer(&mut self, world: &mut crate::world::World) {
        let k = (self.charged % self.layers.len() as u64) as usize;
        let tag = self.first_tag + self.charged as u32;
        let layer = self.layers[k].clone();
        let mass_before = world.total_mass();
        let mut short = false;
        for zone in &layer.zones {
            let boxes: Vec<(Vec3, Vec3, usize)> = match self.geometry {
                ChargeGeometry::Slot { y0, y1, mirror } => {
                    let h = 10.0 * (zone.r_max - zone.r_min).max(1.0);
                    let right = (
                        Vec3::new(zone.r_min, y0, self.release_z),
                        Vec3::new(zone.r_max, y1, self.release_z + h),
                    );
                    if mirror {
                        let left = (
                            Vec3::new(-zone.r_max, y0, self.release_z),
                            Vec3::new(-zone.r_min, y1, self.release_z + h),
                        );
                        let half = zone.count / 2;
                        vec![
                            (right.0, right.1, zone.count - half),
                            (left.0, left.1, half),
                        ]
                    } else {
                        vec![(right.0, right.1, zone.count)]
                    }
                }
                ChargeGeometry::Ring => {
                    let h = 10.0 * zone.r_max;
                    vec![(
                        Vec3::new(-zone.r_max, -zone.r_max, self.release_z),
                        Vec3::new(zone.r_max, zone.r_max, self.release_z + h),
                        zone.count,
                    )]
                }
            };
            for (lo, hi, count) in boxes {
                let before = world.particle_count();
                let got = match self.geometry {
                    ChargeGeometry::Slot { .. } => insert_lattice(
                        world,
                        &layer.template,
                        count,
                        lo,
                        hi,
                        self.velocity,
                        tag,
                        &mut self.rng,
                    ),
                    ChargeGeometry::Ring => insert_ring(
                        world,
                        &layer.template,
                        count,
                        zone,
                        lo,
                        hi,
                        self.velocity,
                        tag,
                        &mut self.rng,
                    ),
                };
                short |= got.placed < count;
                self.inserted_particles += (world.particle_count() - before) as u64;
            }
        }
        if short {
            self.short_layers += 1;
        }
        world.mass_balance.charged += world.total_mass() - mass_before;
        self.charged += 1;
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
) -> crate::scene::insert::Inserted {
    // Lattice points of the annulus's bounding box; those whose bounding
    // sphere leaves the annulus are skipped.
    let rb = t.bounding_radius();
    let a = 2.0 * rb * 1.05;
    let mut placed = 0;
    let mut occ = crate::scene::insert::Occupancy::of_world(world, 2.0 * rb.max(world.max_radius));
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
                if ctx.clock.step % self.every != 0
                    || (self.max_layers > 0 && self.charged >= self.max_layers)
                {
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
                if line < self.stock_level && !self.want {
                    self.want = true;
                    ctx.world.pending.push(Change::Rebuild);
                }
            }
            Stage::PreRebuild => {
                if self.want {
                    self.want = false;
                    self.insert_layer(ctx.world);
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
            "max_layers": self.max_layers,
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
        Ok(())
    }
}

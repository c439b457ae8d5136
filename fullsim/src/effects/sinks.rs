//! Sinks as an effect: regions that remove particles.
//!
//! Owns: outlet regions (remove everything that enters), raceway regions
//! (remove a chosen material at a set volumetric rate), and the counting of
//! what each removed. Must not: change the world directly; removals are
//! requested as pending changes and applied at the next list rebuild.

use super::{Anomaly, Effect, Stage, StepContext};
use crate::Vec3;
use crate::particles::{MaterialId, NO_BODY};
use crate::world::{Change, RemovalReason};

/// Where a sink acts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SinkRegion {
    /// Axis-aligned box [m].
    Box { min: Vec3, max: Vec3 },
    /// Annulus about the z axis, `r_in <= rho < r_out`, `z_min <= z < z_max` [m].
    Ring {
        r_in: f64,
        r_out: f64,
        z_min: f64,
        z_max: f64,
    },
}

impl SinkRegion {
    #[inline]
    pub fn contains(&self, p: &Vec3) -> bool {
        match *self {
            SinkRegion::Box { min, max } => {
                p.x >= min.x
                    && p.x < max.x
                    && p.y >= min.y
                    && p.y < max.y
                    && p.z >= min.z
                    && p.z < max.z
            }
            SinkRegion::Ring {
                r_in,
                r_out,
                z_min,
                z_max,
            } => {
                let rho2 = p.x * p.x + p.y * p.y;
                p.z >= z_min && p.z < z_max && rho2 >= r_in * r_in && rho2 < r_out * r_out
            }
        }
    }
}

/// One sink.
#[derive(Clone, Debug)]
pub struct Sink {
    pub name: String,
    pub region: SinkRegion,
    /// Only particles of these materials (empty: all).
    pub materials: Vec<MaterialId>,
    /// Volumetric removal rate [m^3/s]; `None` removes everything inside.
    pub rate: Option<f64>,
    pub reason: RemovalReason,
    /// Acts from this time on [s].
    pub start: f64,
    /// Acts before this time only; `None`: to the end [s].
    pub stop: Option<f64>,
}

impl Sink {
    /// Whether the sink acts at time `t` [s].
    pub fn acts_at(&self, t: f64) -> bool {
        t >= self.start && self.stop.is_none_or(|stop| t < stop)
    }
}

/// All sinks of a scene, checked every `every` steps.
#[derive(Clone, Debug)]
pub struct SinkEffect {
    pub sinks: Vec<Sink>,
    pub every: u64,
    /// Unused removal budget of each rate sink [m^3].
    budget: Vec<f64>,
    /// Particles and volume removed by each sink.
    removed_count: Vec<u64>,
    removed_volume: Vec<f64>,
}

impl SinkEffect {
    pub fn new(sinks: Vec<Sink>, every: u64) -> Self {
        let n = sinks.len();
        SinkEffect {
            sinks,
            every: every.max(1),
            budget: vec![0.0; n],
            removed_count: vec![0; n],
            removed_volume: vec![0.0; n],
        }
    }
}

impl Effect for SinkEffect {
    fn name(&self) -> &'static str {
        "sinks"
    }

    fn stages(&self) -> &'static [Stage] {
        &[Stage::EndStep]
    }

    fn run(&mut self, _stage: Stage, ctx: &mut StepContext) -> Result<(), Anomaly> {
        if ctx.clock.step % self.every != 0 {
            return Ok(());
        }
        let interval = self.every as f64 * ctx.clock.dt;
        let w = &mut *ctx.world;
        let p = &w.particles;
        // Candidates per sink: (lowest first, then id) so a rate sink takes
        // the particles nearest the bottom of its region, deterministically.
        let mut taken = vec![false; p.owned()];
        for (s, sink) in self.sinks.iter().enumerate() {
            if !sink.acts_at(ctx.clock.time) {
                continue;
            }
            let mut cands: Vec<(f64, u64, u32, f64)> = Vec::new();
            for i in 0..p.owned() {
                if taken[i]
                    || (!sink.materials.is_empty() && !sink.materials.contains(&p.material[i]))
                {
                    continue;
                }
                let b = p.body[i];
                // A clump is judged by its centre of mass, once (first member).
                let (centre, volume) = if b == NO_BODY {
                    (
                        p.pos[i],
                        4.0 / 3.0 * std::f64::consts::PI * p.radius[i].powi(3),
                    )
                } else {
                    let b = b as usize;
                    if !w.bodies.is_first_member(b, i) {
                        continue;
                    }
                    let density = w.materials.material(p.material[i]).density;
                    (w.bodies.pos[b], w.bodies.mass[b] / density)
                };
                if sink.region.contains(&centre) {
                    cands.push((centre.z, p.id[i], i as u32, volume));
                }
            }
            cands.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            if let Some(rate) = sink.rate {
                self.budget[s] += rate * interval;
            }
            let largest = cands.iter().map(|c| c.3).fold(0.0, f64::max);
            for (_, _, i, vol) in cands {
                if sink.rate.is_some() {
                    if self.budget[s] < vol {
                        break;
                    }
                    self.budget[s] -= vol;
                }
                taken[i as usize] = true;
                w.pending.push(Change::RemoveSphere {
                    index: i,
                    reason: sink.reason,
                });
                self.removed_count[s] += 1;
                self.removed_volume[s] += vol;
            }
            // NOTE: removal owed while the region is empty is not banked
            // beyond one interval plus one particle, so a void that refills
            // is not emptied in a burst.
            if let Some(rate) = sink.rate {
                self.budget[s] = self.budget[s].min(rate * interval + largest);
            }
        }
        Ok(())
    }

    fn report(&self) -> serde_json::Value {
        let list: Vec<serde_json::Value> = self
            .sinks
            .iter()
            .enumerate()
            .map(|(s, k)| {
                serde_json::json!({
                    "name": k.name,
                    "removed_particles": self.removed_count[s],
                    "removed_volume_m3": self.removed_volume[s],
                })
            })
            .collect();
        serde_json::Value::Array(list)
    }

    fn save(&self) -> serde_json::Value {
        serde_json::json!({ "budget": self.budget, "count": self.removed_count, "volume": self.removed_volume })
    }

    fn restore(&mut self, state: &serde_json::Value) -> Result<(), String> {
        let get = |k: &str| {
            state
                .get(k)
                .cloned()
                .ok_or_else(|| format!("missing '{k}'"))
        };
        self.budget = serde_json::from_value(get("budget")?).map_err(|e| e.to_string())?;
        self.removed_count = serde_json::from_value(get("count")?).map_err(|e| e.to_string())?;
        self.removed_volume = serde_json::from_value(get("volume")?).map_err(|e| e.to_string())?;
        if self.budget.len() != self.sinks.len() {
            return Err(format!(
                "{} sinks saved, scene has {}",
                self.budget.len(),
                self.sinks.len()
            ));
        }
        Ok(())
    }
}

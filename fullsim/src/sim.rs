//! The simulation: one step as a fixed list of stages.
//!
//! Owns: the step sequence (kick-drift, rebuild when needed, contact forces,
//! effect forces, folding, kick, end-of-step effects), the call list of each
//! stage built once from the enabled effects, list rebuild and reordering,
//! wall-time accounting per stage and per effect, and anomaly checks.
//! Must not: parse scenes or write files (see `scene` and `io`).

use crate::Vec3;
use crate::contacts::{CarriedHistory, ContactSet, HistoryMap};
use crate::effects::{Anomaly, Clock, Effect, Stage, StepContext};
use crate::force::{
    ContactStats, ForceInputs, RollingModel, SimdPath, contact_forces, contact_stats,
};
use crate::integrate;
use crate::neighbor::{max_displacement_sq, morton_order};
use crate::world::World;
use std::time::{Duration, Instant};

/// Numerical settings of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct SimSettings {
    /// Time step [s].
    pub dt: f64,
    /// Verlet skin [m]; lists are rebuilt when a sphere moved half of it.
    pub skin: f64,
    /// Reorder spheres along a Morton curve every this many rebuilds (0: never).
    pub sort_every: u64,
    /// Rebuild lists unconditionally at steps that are multiples of this
    /// (0: never). Checkpoints are written only at such steps, so a resumed
    /// run rebuilds exactly where the uninterrupted one did.
    pub rebuild_every: u64,
    pub rolling: RollingModel,
    /// Check for NaN and runaway speeds every this many steps.
    pub check_every: u64,
    /// A speed above this is an anomaly [m/s].
    pub max_speed: f64,
    /// Number of worker threads (0: all cores).
    pub threads: usize,
    /// Instruction set of the force pass (the same bits on every path).
    pub simd: SimdPath,
}

impl Default for SimSettings {
    fn default() -> Self {
        SimSettings {
            dt: 1e-5,
            skin: 1e-3,
            sort_every: 20,
            rebuild_every: 0,
            rolling: RollingModel::None,
            check_every: 100,
            max_speed: 100.0,
            threads: 0,
            simd: SimdPath::detect(),
        }
    }
}

/// Wall time spent per named part of the step.
#[derive(Clone, Debug, Default)]
pub struct Timers {
    pub entries: Vec<(String, Duration)>,
}

impl Timers {
    fn add(&mut self, name: &str, d: Duration) {
        if let Some(e) = self.entries.iter_mut().find(|e| e.0 == name) {
            e.1 += d;
        } else {
            self.entries.push((name.to_string(), d));
        }
    }

    pub fn seconds(&self, name: &str) -> f64 {
        self.entries
            .iter()
            .find(|e| e.0 == name)
            .map_or(0.0, |e| e.1.as_secs_f64())
    }
}

/// A running scene.
pub struct Simulation {
    pub world: World,
    pub contacts: ContactSet,
    pub clock: Clock,
    pub settings: SimSettings,
    effects: Vec<Box<dyn Effect>>,
    calls: [Vec<usize>; 8],
    ref_pos: Vec<Vec3>,
    pub rebuilds: u64,
    /// Wall time spent in list rebuilds (a part of the "neighbor" timer).
    pub rebuild_time: Duration,
    force_rebuild: bool,
    primed: bool,
    /// History handed in by a restore, used by the next rebuild.
    carried_history: Option<HistoryMap>,
    pub timers: Timers,
    pub anomalies: Vec<Anomaly>,
    /// Constant-torque rolling limit per sphere (scratch of the force pass;
    /// empty for the other rolling models).
    rolling_limit: Vec<f64>,
    pool: std::sync::Arc<rayon::ThreadPool>,
}

impl Simulation {
    /// Builds the simulation and the per-stage call lists.
    pub fn new(
        world: World,
        settings: SimSettings,
        effects: Vec<Box<dyn Effect>>,
    ) -> Result<Self, String> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(settings.threads)
            .build()
            .map_err(|e| format!("cannot start {} worker threads: {e}", settings.threads))?;
        let mut calls: [Vec<usize>; 8] = Default::default();
        for stage in Stage::ALL {
            let mut list: Vec<usize> = (0..effects.len())
                .filter(|&e| effects[e].stages().contains(&stage))
                .collect();
            list.sort_by_key(|&e| (effects[e].order(stage), e));
            calls[stage.index()] = list;
        }
        let with_roll = matches!(settings.rolling, RollingModel::Epsd { .. });
        let mut contacts = ContactSet::new(with_roll);
        contacts.with_limit = matches!(settings.rolling, RollingModel::ConstantTorque);
        Ok(Simulation {
            world,
            contacts,
            clock: Clock {
                step: 0,
                time: 0.0,
                dt: settings.dt,
            },
            settings,
            effects,
            calls,
            ref_pos: Vec::new(),
            rebuilds: 0,
            rebuild_time: Duration::ZERO,
            force_rebuild: true,
            primed: false,
            carried_history: None,
            timers: Timers::default(),
            anomalies: Vec::new(),
            rolling_limit: Vec::new(),
            pool: std::sync::Arc::new(pool),
        })
    }

    /// Names of the effects on, in registration order.
    pub fn effect_names(&self) -> Vec<&'static str> {
        self.effects.iter().map(|e| e.name()).collect()
    }

    pub fn effects(&self) -> &[Box<dyn Effect>] {
        &self.effects
    }

    pub fn effects_mut(&mut self) -> &mut [Box<dyn Effect>] {
        &mut self.effects
    }

    /// Asks for a list rebuild at the next step (after an external change).
    pub fn request_rebuild(&mut self) {
        self.force_rebuild = true;
    }

    /// Advances `n` steps (stops at the first anomaly that stops the run).
    pub fn run_steps(&mut self, n: u64) -> Result<(), Anomaly> {
        let pool = std::sync::Arc::clone(&self.pool);
        pool.install(|| {
            for _ in 0..n {
                self.step_inner()?;
            }
            Ok(())
        })
    }

    /// Advances one step.
    pub fn step(&mut self) -> Result<(), Anomaly> {
        self.run_steps(1)
    }

    fn run_stage(&mut self, stage: Stage) -> Result<(), Anomaly> {
        for k in 0..self.calls[stage.index()].len() {
            let e = self.calls[stage.index()][k];
            let t = Instant::now();
            let mut ctx = StepContext {
                world: &mut self.world,
                contacts: &self.contacts,
                clock: self.clock,
            };
            let r = self.effects[e].run(stage, &mut ctx);
            self.timers.add(self.effects[e].name(), t.elapsed());
            r?;
        }
        Ok(())
    }

    /// Computes the forces of the current state (first step, or after a restore
    /// that did not carry them).
    fn prime(&mut self) -> Result<(), Anomaly> {
        self.rebuild(None)?;
        self.forces()?;
        self.primed = true;
        Ok(())
    }

    fn step_inner(&mut self) -> Result<(), Anomaly> {
        if !self.primed {
            self.prime()?;
        }
        let dt = self.settings.dt;
        self.run_stage(Stage::PreStep)?;
        let t = Instant::now();
        integrate::kick_drift(&mut self.world.particles, dt, &self.world.gravity);
        self.timers.add("integrate", t.elapsed());
        self.run_stage(Stage::PostDrift)?;

        let t = Instant::now();
        let half = 0.5 * self.settings.skin;
        let owned = self.world.particles.owned();
        let scheduled =
            self.settings.rebuild_every > 0 && self.clock.step % self.settings.rebuild_every == 0;
        let moved = self.ref_pos.len() != owned
            || max_displacement_sq(&self.world.particles.pos[..owned], &self.ref_pos) > half * half;
        self.timers.add("neighbor", t.elapsed());
        if self.force_rebuild || scheduled || moved || !self.world.pending.is_empty() {
            let t = Instant::now();
            self.rebuild(None)?;
            self.rebuild_time += t.elapsed();
        }
        self.forces()?;
        let t = Instant::now();
        integrate::kick(&mut self.world.particles, dt, &self.world.gravity);
        self.timers.add("integrate", t.elapsed());
        self.run_stage(Stage::PostKick)?;
        self.clock.step += 1;
        self.clock.time = self.clock.step as f64 * dt;
        self.run_stage(Stage::EndStep)?;
        if self.settings.check_every > 0 && self.clock.step % self.settings.check_every == 0 {
            self.check()?;
        }
        Ok(())
    }

    fn forces(&mut self) -> Result<(), Anomaly> {
        let t = Instant::now();
        let mut force = std::mem::take(&mut self.world.particles.force);
        let mut torque = std::mem::take(&mut self.world.particles.torque);
        let inp = ForceInputs {
            particles: &self.world.particles,
            walls: &self.world.walls,
            materials: &self.world.materials,
            rolling: self.settings.rolling,
            dt: self.settings.dt,
            simd: SimdPath::available(self.settings.simd),
        };
        let mut limit = std::mem::take(&mut self.rolling_limit);
        if self.contacts.with_limit {
            limit.resize(self.world.particles.len(), 0.0);
        }
        contact_forces(
            &inp,
            &mut self.contacts,
            &mut force,
            &mut torque,
            &mut limit,
        );
        self.world.particles.force = force;
        self.world.particles.torque = torque;
        self.timers.add("contact", t.elapsed());
        self.run_stage(Stage::Force)?;
        self.run_stage(Stage::PostForce)?;
        if self.contacts.with_limit {
            let t = Instant::now();
            // Ghost limits onto their sources, in ghost order (deterministic).
            let owned = self.world.particles.owned();
            for (g, &src) in self.world.ghost_src.iter().enumerate() {
                limit[src as usize] += limit[owned + g];
            }
            let dt = self.settings.dt;
            integrate::resolve_constant_torque(&mut self.world.particles, &limit, dt);
            if !self.world.bodies.is_empty() {
                self.world.bodies.resolve_constant_torque(&limit, dt);
            }
            self.timers.add("contact", t.elapsed());
        }
        self.rolling_limit = limit;
        Ok(())
    }

    /// Contact statistics of the current state (a pass over the lists;
    /// read them at output steps).
    pub fn stats(&self) -> ContactStats {
        contact_stats(
            &self.world.particles,
            &self.world.walls,
            &self.world.materials,
            &self.contacts,
        )
    }

    /// Rebuilds every list: carries history by identity, applies pending
    /// changes, wraps and reorders, makes ghosts, and rebuilds the lists.
    /// `history` replaces the carried history (restart).
    fn rebuild(&mut self, history: Option<HistoryMap>) -> Result<(), Anomaly> {
        let t = Instant::now();
        // The live history by row of the spheres as they are now; `old_of`
        // follows every sphere from here to its index after the rebuild.
        let carried = match history.or_else(|| self.carried_history.take()) {
            Some(map) => {
                self.world.clear_ghosts();
                CarriedHistory::from_map(&map, &self.world.particles)
            }
            None if self.contacts.list.rows() == 0 => CarriedHistory::default(),
            None => self.contacts.carry(
                &self.world.particles,
                &self.world.ghost_src,
                &self.world.images,
            ),
        };
        self.world.clear_ghosts();
        let before = self.world.particles.owned();
        let mut old_of: Vec<u32> = (0..before as u32).collect();
        if let Some(map) = self.world.apply_pending() {
            let mut next = vec![u32::MAX; self.world.particles.owned()];
            for (o, &now) in map.iter().enumerate() {
                if now != u32::MAX {
                    next[now as usize] = old_of[o];
                }
            }
            old_of = next;
            for e in &mut self.effects {
                e.on_retain(&map);
            }
        }
        debug_assert!(self.world.particles.owned() <= before);
        self.timers.add("neighbor", t.elapsed());
        let n1 = self.world.particles.owned();
        self.run_stage(Stage::PreRebuild)?;
        let n2 = self.world.particles.owned();
        if n2 > n1 {
            for e in &mut self.effects {
                e.on_insert(n1, n2 - n1);
            }
        }
        old_of.resize(n2, u32::MAX);
        let t = Instant::now();
        if self.settings.sort_every > 0 && self.rebuilds % self.settings.sort_every == 0 {
            let owned = self.world.particles.owned();
            let order = morton_order(
                &self.world.particles.pos[..owned],
                2.0 * self.world.max_radius + self.settings.skin,
            );
            self.world.permute(&order);
            for e in &mut self.effects {
                e.on_permute(&order);
            }
            old_of = order.iter().map(|&c| old_of[c as usize]).collect();
        }
        self.timers.add("neighbor", t.elapsed());
        self.run_stage(Stage::MakeGhosts)?;
        self.check_positions()?;
        let t = Instant::now();
        self.contacts.rebuild(
            &self.world.particles,
            &self.world.walls,
            &self.world.ghost_src,
            &self.world.images,
            self.settings.skin,
            self.world.max_radius,
            &carried,
            &old_of,
        );
        crate::force::reserve_touching(&self.contacts.list);
        let owned = self.world.particles.owned();
        self.ref_pos.clear();
        self.ref_pos
            .extend_from_slice(&self.world.particles.pos[..owned]);
        self.rebuilds += 1;
        self.force_rebuild = false;
        self.timers.add("neighbor", t.elapsed());
        Ok(())
    }

    /// A sphere that is not finite or far beyond any furnace (1e6 m) is an
    /// anomaly: binning it would need an absurd grid.
    fn check_positions(&mut self) -> Result<(), Anomaly> {
        let p = &self.world.particles;
        let bad =
            (0..p.len()).find(|&i| !(p.pos[i].iter().all(|c| c.is_finite() && c.abs() < 1e6)));
        if let Some(i) = bad {
            let a = Anomaly {
                step: self.clock.step,
                time: self.clock.time,
                kind: "non_finite".into(),
                detail: format!(
                    "sphere id {} is at {:?} m, outside any sensible domain",
                    p.id[i],
                    [p.pos[i].x, p.pos[i].y, p.pos[i].z]
                ),
                particle: Some(p.id[i]),
                position: Some(p.pos[i].into()),
            };
            self.anomalies.push(a.clone());
            return Err(a);
        }
        Ok(())
    }

    fn check(&mut self) -> Result<(), Anomaly> {
        let p = &self.world.particles;
        let vmax2 = self.settings.max_speed * self.settings.max_speed;
        for i in 0..p.owned() {
            let bad_pos =
                !(p.pos[i].x.is_finite() && p.pos[i].y.is_finite() && p.pos[i].z.is_finite());
            let v2 = p.vel[i].norm_squared();
            if bad_pos || !v2.is_finite() || v2 > vmax2 {
                let a = Anomaly {
                    step: self.clock.step,
                    time: self.clock.time,
                    kind: if bad_pos || !v2.is_finite() {
                        "non_finite"
                    } else {
                        "runaway_speed"
                    }
                    .into(),
                    detail: format!(
                        "sphere id {} at step {}: speed {:.4e} m/s (limit {} m/s)",
                        p.id[i],
                        self.clock.step,
                        v2.sqrt(),
                        self.settings.max_speed
                    ),
                    particle: Some(p.id[i]),
                    position: Some(p.pos[i].into()),
                };
                self.anomalies.push(a.clone());
                return Err(a);
            }
        }
        Ok(())
    }

    /// History of every contact by identity (for checkpoints).
    pub fn history(&self) -> HistoryMap {
        match &self.carried_history {
            Some(h) => h.clone(),
            None => self
                .contacts
                .history(&self.world.particles, &self.world.images),
        }
    }

    /// Restores the dynamic state written by a checkpoint: the world must
    /// hold the checkpoint's spheres, bodies and forces.
    ///
    /// NOTE: nothing is rebuilt here. The lists are rebuilt inside the next
    /// step, after its drift, exactly where the uninterrupted run rebuilds
    /// (checkpoints are written at steps `rebuild_every` divides), so wraps,
    /// reorders, insertions and pending changes happen at the same point.
    pub fn restore(&mut self, clock: Clock, rebuilds: u64, history: HistoryMap) {
        self.clock = clock;
        self.rebuilds = rebuilds;
        let with_limit = self.contacts.with_limit;
        self.contacts = ContactSet::new(self.contacts.with_roll);
        self.contacts.with_limit = with_limit;
        self.world.clear_ghosts();
        self.ref_pos.clear();
        self.carried_history = Some(history);
        self.force_rebuild = true;
        self.primed = true;
    }
}

//! Checkpoints: the dynamic state of a run, to resume it to the same bits.
//!
//! Owns: the binary checkpoint format (below), saving a `Simulation` into it
//! atomically, and loading it back into a freshly built `Simulation` of the
//! same scene, after checking that the file is whole (length, checksum),
//! belongs to this scene (scene hash) and fits the scene (materials, body
//! and member indices, effects).
//! Must not: rebuild the scene (the caller builds the `Simulation` from the
//! scene file first), or write anywhere but the given path.
//!
//! # Format (version 2), all numbers little-endian
//!
//! ```text
//! header   magic "HOOGCKPT" (8 bytes) | version u32 | flags u32 (0)
//!          | payload length u64 | FNV-1a 64 of the payload u64
//! payload  scene hash: str
//!          clock: step u64, time f64, dt f64 | rebuilds u64 | primed u8
//!          next_id u64
//!          spheres: n u64, then column after column (owned spheres only):
//!            id u64, pos 3 f64, vel 3 f64, omega 3 f64, force 3 f64,
//!            torque 3 f64, radius f64, mass f64, material u16, body u32, tag u32
//!          bodies: m u64, then id u64, pos, vel, quat (w, i, j, k f64),
//!            ang_mom, omega, inertia (3 f64 each), mass f64, force, torque,
//!            template u16; member_start: len u64 + u32s; member_particle:
//!            len u64 + u32s; member_offset: len u64 + 3 f64 each
//!          images: len u64 + 3 i32 each | body_images: len u64 + 3 i32 each
//!          mass balance: charged, initial, removed_outlet, removed_raceway,
//!            removed_cohesive, removed_out_of_domain f64, removed_count u64
//!          pending changes: len u64, each tag u8 (0 remove: index u32,
//!            reason u8; 1 resize: index u32, radius f64)
//!          history: pairs len u64, each a u64, b u64, image 3 i32,
//!            spring 3 f64, roll 3 f64, predictor f64; walls len u64, each
//!            id u64, prim u32, spring 3 f64, roll 3 f64, predictor f64
//!          effects: len u64, each name str, state json
//! str      len u64 + UTF-8 bytes
//! json     tag u8: 0 null, 1 bool (u8), 2 u64, 3 i64, 4 f64, 5 str,
//!          6 array (len u64 + items), 7 object (len u64 + (key str, value))
//! ```
//!
//! Every f64 is stored as its bits, effect states included (they are encoded
//! from the `serde_json::Value` tree, not through JSON text).

use crate::Quat;
use crate::Vec3;
use crate::bodies::BodySet;
use crate::contacts::{History, HistoryMap, PairKey, WallKey};
use crate::effects::Clock;
use crate::io::atomic::{AtomicWriteError, write_atomic};
use crate::particles::{MaterialId, NO_BODY, ParticleSet, SphereInit};
use crate::sim::{SimSettings, Simulation};
use crate::world::{Change, MassBalance, RemovalReason};
use nalgebra::Quaternion;
use serde_json::{Map, Number, Value};
use std::path::{Path, PathBuf};

/// Version of the format written by `save_checkpoint`.
pub const CHECKPOINT_VERSION: u32 = 2;

const MAGIC: &[u8; 8] = b"HOOGCKPT";
const HEADER_LEN: usize = 32;
/// Largest coordinate accepted on load [m]: far beyond any furnace, and far
/// below where the neighbor grid's cell counts would overflow.
const MAX_COORDINATE: f64 = 1e9;
/// Deepest nesting of an effect's state accepted on load.
const MAX_JSON_DEPTH: usize = 128;

/// Why a checkpoint could not be written or loaded.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    #[error(transparent)]
    Write(#[from] AtomicWriteError),
    #[error("cannot read checkpoint {path}: {source}")]
    Read {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path} is not a hoogoven checkpoint (its first bytes are not \"HOOGCKPT\")")]
    NotACheckpoint { path: PathBuf },
    #[error("{path}: checkpoint format version {found}, this hoogoven reads version {expected}")]
    Version {
        path: PathBuf,
        found: u32,
        expected: u32,
    },
    #[error("{path} is truncated: {what}")]
    Truncated { path: PathBuf, what: String },
    #[error("{path} is corrupt: {what}")]
    Corrupt { path: PathBuf, what: String },
    #[error(
        "{path} is a checkpoint of another scene: its scene hash is {checkpoint}, the scene being run has hash {scene}"
    )]
    SceneMismatch {
        path: PathBuf,
        checkpoint: String,
        scene: String,
    },
    #[error("{path} does not fit the scene being run: {what}")]
    Mismatch { path: PathBuf, what: String },
    #[error("{path}: effect '{effect}' cannot restore its state: {what}")]
    Effect {
        path: PathBuf,
        effect: String,
        what: String,
    },
}

/// Whether a checkpoint written now resumes to the same bits: the lists must
/// be rebuilt at the next step in both runs, which `rebuild_every` ensures
/// at the steps it divides.
pub fn resumes_exactly(settings: &SimSettings, step: u64) -> bool {
    settings.rebuild_every > 0 && step.is_multiple_of(settings.rebuild_every)
}

/// Writes the dynamic state of `sim` to `path` atomically. `scene_hash`
/// identifies the scene; `load_checkpoint` refuses a checkpoint of another.
///
/// Only checkpoints written where [`resumes_exactly`] holds continue to the
/// same bits; others resume correctly but not bit for bit.
pub fn save_checkpoint(
    path: &Path,
    sim: &Simulation,
    scene_hash: &str,
) -> Result<(), CheckpointError> {
    let payload = encode_payload(sim, scene_hash).map_err(|what| CheckpointError::Mismatch {
        path: path.into(),
        what,
    })?;
    let mut bytes = Vec::with_capacity(HEADER_LEN + payload.len());
    bytes.extend_from_slice(MAGIC);
    bytes.extend_from_slice(&CHECKPOINT_VERSION.to_le_bytes());
    bytes.extend_from_slice(&0u32.to_le_bytes());
    bytes.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    bytes.extend_from_slice(&fnv1a64(&payload).to_le_bytes());
    bytes.extend_from_slice(&payload);
    write_atomic(path, &bytes)?;
    Ok(())
}

/// Loads the checkpoint at `path` into `sim`, a `Simulation` freshly built
/// from the same scene (its spheres, bodies and effect states are replaced).
///
/// The file is checked whole before `sim` is touched: a file that is not a
/// checkpoint, of another version, truncated, corrupt (checksum), of another
/// scene (`scene_hash`), or that does not fit the scene (materials, effects,
/// indices) leaves `sim` unchanged. Only an effect refusing its own state
/// fails after the world was replaced; `sim` must be dropped then.
pub fn load_checkpoint(
    path: &Path,
    sim: &mut Simulation,
    scene_hash: &str,
) -> Result<(), CheckpointError> {
    let bytes = std::fs::read(path).map_err(|source| CheckpointError::Read {
        path: path.into(),
        source,
    })?;
    let payload = check_header(path, &bytes)?;
    let mut d = Decoder {
        buf: payload,
        pos: 0,
    };
    let stored_hash = d.str("scene hash").map_err(|e| e.into_error(path))?;
    if stored_hash != scene_hash {
        return Err(CheckpointError::SceneMismatch {
            path: path.into(),
            checkpoint: stored_hash,
            scene: scene_hash.into(),
        });
    }
    let state = State::decode(&mut d).map_err(|e| e.into_error(path))?;
    if d.pos != d.buf.len() {
        return Err(CheckpointError::Corrupt {
            path: path.into(),
            what: format!("{} bytes after the last field", d.buf.len() - d.pos),
        });
    }
    state
        .check_fits(sim)
        .map_err(|what| CheckpointError::Mismatch {
            path: path.into(),
            what,
        })?;
    state.apply(path, sim)
}

/// Splits off and checks the header; returns the payload.
fn check_header<'a>(path: &Path, bytes: &'a [u8]) -> Result<&'a [u8], CheckpointError> {
    if bytes.len() < MAGIC.len() || &bytes[..MAGIC.len()] != MAGIC {
        if bytes.len() < MAGIC.len() && MAGIC.starts_with(bytes) {
            return Err(CheckpointError::Truncated {
                path: path.into(),
                what: format!("{} bytes in all", bytes.len()),
            });
        }
        return Err(CheckpointError::NotACheckpoint { path: path.into() });
    }
    if bytes.len() < HEADER_LEN {
        return Err(CheckpointError::Truncated {
            path: path.into(),
            what: format!(
                "{} bytes, shorter than the {HEADER_LEN}-byte header",
                bytes.len()
            ),
        });
    }
    let u32_at = |k: usize| u32::from_le_bytes(bytes[k..k + 4].try_into().unwrap_or_default());
    let u64_at = |k: usize| u64::from_le_bytes(bytes[k..k + 8].try_into().unwrap_or_default());
    let version = u32_at(8);
    if version != CHECKPOINT_VERSION {
        return Err(CheckpointError::Version {
            path: path.into(),
            found: version,
            expected: CHECKPOINT_VERSION,
        });
    }
    let declared = u64_at(16);
    let stored_sum = u64_at(24);
    let payload = &bytes[HEADER_LEN..];
    if (payload.len() as u64) < declared {
        return Err(CheckpointError::Truncated {
            path: path.into(),
            what: format!(
                "the header announces {declared} bytes of data, the file holds {}",
                payload.len()
            ),
        });
    }
    if payload.len() as u64 > declared {
        return Err(CheckpointError::Corrupt {
            path: path.into(),
            what: format!(
                "the header announces {declared} bytes of data, the file holds {}",
                payload.len()
            ),
        });
    }
    let sum = fnv1a64(payload);
    if sum != stored_sum {
        return Err(CheckpointError::Corrupt {
            path: path.into(),
            what: format!(
                "checksum {sum:016x} of the data differs from the stored {stored_sum:016x}"
            ),
        });
    }
    Ok(payload)
}

/// FNV-1a, 64 bit.
fn fnv1a64(data: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in data {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Everything a checkpoint holds after the scene hash.
struct State {
    clock: Clock,
    rebuilds: u64,
    primed: bool,
    next_id: u64,
    particles: ParticleSet,
    bodies: BodySet,
    images: Vec<[i32; 3]>,
    body_images: Vec<[i32; 3]>,
    mass_balance: MassBalance,
    pending: Vec<Change>,
    history: HistoryMap,
    effects: Vec<(String, Value)>,
}

fn encode_payload(sim: &Simulation, scene_hash: &str) -> Result<Vec<u8>, String> {
    let w = &sim.world;
    let p = &w.particles;
    let n = p.owned();
    let b = &w.bodies;
    let mut e = Encoder {
        buf: Vec::with_capacity(256 + n * 160),
    };
    e.str(scene_hash);
    e.u64(sim.clock.step);
    e.f64(sim.clock.time);
    e.f64(sim.clock.dt);
    e.u64(sim.rebuilds);
    // NOTE: a simulation that has not stepped has not computed its forces;
    // its restore must let the first step do it as the original run does.
    e.u8(u8::from(sim.rebuilds > 0));
    e.u64(w.next_id);

    e.u64(n as u64);
    p.id[..n].iter().for_each(|&v| e.u64(v));
    for col in [&p.pos, &p.vel, &p.omega, &p.force, &p.torque] {
        col[..n].iter().for_each(|v| e.vec3(v));
    }
    p.radius[..n].iter().for_each(|&v| e.f64(v));
    p.mass[..n].iter().for_each(|&v| e.f64(v));
    p.material[..n].iter().for_each(|m| e.u16(m.0));
    p.body[..n].iter().for_each(|&v| e.u32(v));
    p.tag[..n].iter().for_each(|&v| e.u32(v));

    let m = b.len();
    e.u64(m as u64);
    b.id.iter().for_each(|&v| e.u64(v));
    b.pos.iter().for_each(|v| e.vec3(v));
    b.vel.iter().for_each(|v| e.vec3(v));
    for q in &b.quat {
        [q.w, q.i, q.j, q.k].into_iter().for_each(|c| e.f64(c));
    }
    for col in [&b.ang_mom, &b.omega, &b.inertia] {
        col.iter().for_each(|v| e.vec3(v));
    }
    b.mass.iter().for_each(|&v| e.f64(v));
    b.force.iter().for_each(|v| e.vec3(v));
    b.torque.iter().for_each(|v| e.vec3(v));
    b.template.iter().for_each(|&v| e.u16(v));
    e.u64(b.member_start.len() as u64);
    b.member_start.iter().for_each(|&v| e.u32(v));
    e.u64(b.member_particle.len() as u64);
    b.member_particle.iter().for_each(|&v| e.u32(v));
    e.u64(b.member_offset.len() as u64);
    b.member_offset.iter().for_each(|v| e.vec3(v));

    // Owned entries only: ghost codes are rebuilt with the ghosts.
    let images = if w.images.is_empty() {
        &w.images[..]
    } else {
        &w.images[..n.min(w.images.len())]
    };
    e.u64(images.len() as u64);
    images.iter().for_each(|c| e.code(c));
    e.u64(w.body_images.len() as u64);
    w.body_images.iter().for_each(|c| e.code(c));

    let mb = &w.mass_balance;
    for v in [
        mb.charged,
        mb.initial,
        mb.removed_outlet,
        mb.removed_raceway,
        mb.removed_cohesive,
        mb.removed_out_of_domain,
    ] {
        e.f64(v);
    }
    e.u64(mb.removed_count);

    e.u64(w.pending.len() as u64);
    for ch in &w.pending {
        match *ch {
            Change::RemoveSphere { index, reason } => {
                e.u8(0);
                e.u32(index);
                e.u8(match reason {
                    RemovalReason::Outlet => 0,
                    RemovalReason::Raceway => 1,
                    RemovalReason::CohesiveZone => 2,
                    RemovalReason::OutOfDomain => 3,
                });
            }
            Change::Resize { index, radius } => {
                e.u8(1);
                e.u32(index);
                e.f64(radius);
            }
            Change::Rebuild => e.u8(2),
        }
    }

    let h = sim.history();
    e.u64(h.pairs.len() as u64);
    for (k, v) in &h.pairs {
        e.u64(k.a);
        e.u64(k.b);
        e.code(&k.image);
        e.history(v);
    }
    e.u64(h.walls.len() as u64);
    for (k, v) in &h.walls {
        e.u64(k.id);
        e.u32(k.prim);
        e.history(v);
    }

    e.u64(sim.effects().len() as u64);
    for fx in sim.effects() {
        e.str(fx.name());
        e.json(&fx.save(), 0)
            .map_err(|what| format!("state of effect '{}': {what}", fx.name()))?;
    }
    Ok(e.buf)
}

impl State {
    fn decode(d: &mut Decoder) -> Result<State, DecodeError> {
        let clock = Clock {
            step: d.u64("clock step")?,
            time: d.f64("clock time")?,
            dt: d.f64("clock dt")?,
        };
        let rebuilds = d.u64("rebuild count")?;
        let primed = match d.u8("primed flag")? {
            0 => false,
            1 => true,
            v => {
                return Err(DecodeError::Corrupt(format!(
                    "primed flag {v} is neither 0 nor 1"
                )));
            }
        };
        let next_id = d.u64("next id")?;

        let n = d.count("sphere count", 8 + 5 * 24 + 8 + 8 + 2 + 4 + 4)?;
        let id = d.many(n, "sphere ids", Decoder::u64)?;
        let pos = d.many(n, "sphere positions", Decoder::vec3)?;
        let vel = d.many(n, "sphere velocities", Decoder::vec3)?;
        let omega = d.many(n, "sphere angular velocities", Decoder::vec3)?;
        let force = d.many(n, "sphere forces", Decoder::vec3)?;
        let torque = d.many(n, "sphere torques", Decoder::vec3)?;
        let radius = d.many(n, "sphere radii", Decoder::f64)?;
        let mass = d.many(n, "sphere masses", Decoder::f64)?;
        let material = d.many(n, "sphere materials", Decoder::u16)?;
        let body = d.many(n, "sphere bodies", Decoder::u32)?;
        let tag = d.many(n, "sphere tags", Decoder::u32)?;
        let mut particles = ParticleSet::default();
        for i in 0..n {
            let s = SphereInit {
                pos: pos[i],
                vel: vel[i],
                omega: omega[i],
                radius: radius[i],
                mass: mass[i],
                material: MaterialId(material[i]),
                body: body[i],
                tag: tag[i],
            };
            particles.push(id[i], s);
        }
        particles.force = force;
        particles.torque = torque;

        let m = d.count("body count", 8 + 24 * 2 + 32 + 24 * 3 + 8 + 24 * 2 + 2)?;
        let bodies = BodySet {
            id: d.many(m, "body ids", Decoder::u64)?,
            pos: d.many(m, "body positions", Decoder::vec3)?,
            vel: d.many(m, "body velocities", Decoder::vec3)?,
            quat: d.many(m, "body orientations", Decoder::quat)?,
            ang_mom: d.many(m, "body angular momenta", Decoder::vec3)?,
            omega: d.many(m, "body angular velocities", Decoder::vec3)?,
            inertia: d.many(m, "body inertias", Decoder::vec3)?,
            mass: d.many(m, "body masses", Decoder::f64)?,
            force: d.many(m, "body forces", Decoder::vec3)?,
            torque: d.many(m, "body torques", Decoder::vec3)?,
            template: d.many(m, "body templates", Decoder::u16)?,
            member_start: {
                let k = d.count("member start count", 4)?;
                d.many(k, "member starts", Decoder::u32)?
            },
            member_particle: {
                let k = d.count("member count", 4)?;
                d.many(k, "member particles", Decoder::u32)?
            },
            member_offset: {
                let k = d.count("member offset count", 24)?;
                d.many(k, "member offsets", Decoder::vec3)?
            },
        };
        let k = d.count("image count", 12)?;
        let images = d.many(k, "image codes", Decoder::code)?;
        let k = d.count("body image count", 12)?;
        let body_images = d.many(k, "body image codes", Decoder::code)?;

        let mass_balance = MassBalance {
            charged: d.f64("mass balance")?,
            initial: d.f64("mass balance")?,
            removed_outlet: d.f64("mass balance")?,
            removed_raceway: d.f64("mass balance")?,
            removed_cohesive: d.f64("mass balance")?,
            removed_out_of_domain: d.f64("mass balance")?,
            removed_count: d.u64("mass balance")?,
        };

        let k = d.count("pending change count", 6)?;
        let mut pending = Vec::with_capacity(k);
        for _ in 0..k {
            let change = match d.u8("pending change")? {
                0 => {
                    let index = d.u32("pending removal")?;
                    let reason = match d.u8("pending removal")? {
                        0 => RemovalReason::Outlet,
                        1 => RemovalReason::Raceway,
                        2 => RemovalReason::CohesiveZone,
                        3 => RemovalReason::OutOfDomain,
                        v => {
                            return Err(DecodeError::Corrupt(format!(
                                "removal reason {v} is unknown"
                            )));
                        }
                    };
                    Change::RemoveSphere { index, reason }
                }
                1 => Change::Resize {
                    index: d.u32("pending resize")?,
                    radius: d.f64("pending resize")?,
                },
                2 => Change::Rebuild,
                v => {
                    return Err(DecodeError::Corrupt(format!(
                        "pending change kind {v} is unknown"
                    )));
                }
            };
            pending.push(change);
        }

        let k = d.count("pair history count", 16 + 12 + 56)?;
        let mut pairs = Vec::with_capacity(k);
        for _ in 0..k {
            let key = PairKey {
                a: d.u64("pair history")?,
                b: d.u64("pair history")?,
                image: d.code("pair history")?,
            };
            pairs.push((key, d.history("pair history")?));
        }
        let k = d.count("wall history count", 12 + 56)?;
        let mut walls = Vec::with_capacity(k);
        for _ in 0..k {
            let key = WallKey {
                id: d.u64("wall history")?,
                prim: d.u32("wall history")?,
            };
            walls.push((key, d.history("wall history")?));
        }

        let k = d.count("effect count", 9)?;
        let mut effects = Vec::with_capacity(k);
        for _ in 0..k {
            let name = d.str("effect name")?;
            let state = d.json(0)?;
            effects.push((name, state));
        }
        Ok(State {
            clock,
            rebuilds,
            primed,
            next_id,
            particles,
            bodies,
            images,
            body_images,
            mass_balance,
            pending,
            history: HistoryMap { pairs, walls },
            effects,
        })
    }

    /// Checks everything that would make the restored simulation index out
    /// of bounds or run with other effects.
    fn check_fits(&self, sim: &Simulation) -> Result<(), String> {
        let p = &self.particles;
        let b = &self.bodies;
        let n = p.owned();
        let nb = b.len();
        if self.clock.dt.to_bits() != sim.settings.dt.to_bits() {
            return Err(format!(
                "time step {} s in the checkpoint, {} s in the scene",
                self.clock.dt, sim.settings.dt
            ));
        }
        let materials = sim.world.materials.len();
        if let Some(i) = p.material.iter().position(|m| m.0 as usize >= materials) {
            return Err(format!(
                "sphere id {} has material {}, the scene has {materials} materials",
                p.id[i], p.material[i].0
            ));
        }
        if let Some(i) = p
            .body
            .iter()
            .position(|&v| v != NO_BODY && v as usize >= nb)
        {
            return Err(format!(
                "sphere id {} belongs to body {}, there are {nb} bodies",
                p.id[i], p.body[i]
            ));
        }
        if nb == 0 {
            if b.member_start.len() > 1
                || !b.member_particle.is_empty()
                || !b.member_offset.is_empty()
            {
                return Err("member table without bodies".into());
            }
        } else {
            let ms = &b.member_start;
            if ms.len() != nb + 1 || ms[0] != 0 || ms.windows(2).any(|w| w[0] > w[1]) {
                return Err(format!(
                    "member starts of {nb} bodies are not {} rising offsets from 0",
                    nb + 1
                ));
            }
            let members = ms[nb] as usize;
            if b.member_particle.len() != members || b.member_offset.len() != members {
                return Err(format!(
                    "{members} members announced, {} member particles and {} offsets stored",
                    b.member_particle.len(),
                    b.member_offset.len()
                ));
            }
            for body in 0..nb {
                for k in b.members(body) {
                    let i = b.member_particle[k] as usize;
                    if i >= n || p.body[i] as usize != body {
                        return Err(format!(
                            "member {k} of body {body} names sphere {i}, which is not its member"
                        ));
                    }
                }
            }
        }
        if !self.images.is_empty() && self.images.len() != n {
            return Err(format!("{} image codes for {n} spheres", self.images.len()));
        }
        if !self.body_images.is_empty() && self.body_images.len() != nb {
            return Err(format!(
                "{} body image codes for {nb} bodies",
                self.body_images.len()
            ));
        }
        if self.images.is_empty() && !self.body_images.is_empty() && n > 0 {
            return Err("body image codes without sphere image codes".into());
        }
        self.check_values()?;
        let names = sim.effect_names();
        let stored: Vec<&str> = self.effects.iter().map(|e| e.0.as_str()).collect();
        if names != stored {
            return Err(format!(
                "effects on in the checkpoint: [{}], in the scene: [{}]",
                stored.join(", "),
                names.join(", ")
            ));
        }
        Ok(())
    }

    /// Checks that the state is one a run can have been in: finite values,
    /// positive sizes, unit quaternions, unique ids below `next_id`, the
    /// clock's time equal to step times dt. A file that passes its checksum
    /// but fails these was damaged before it was written or made by hand.
    fn check_values(&self) -> Result<(), String> {
        let c = &self.clock;
        if c.time.to_bits() != (c.step as f64 * c.dt).to_bits() {
            return Err(format!(
                "clock time {} s is not step {} times dt {} s",
                c.time, c.step, c.dt
            ));
        }
        let p = &self.particles;
        let n = p.owned();
        let finite3 = |v: &Vec3| v.x.is_finite() && v.y.is_finite() && v.z.is_finite();
        for i in 0..n {
            let bad = if !finite3(&p.pos[i]) || p.pos[i].amax() > MAX_COORDINATE {
                Some("position")
            } else if !finite3(&p.vel[i]) || !finite3(&p.omega[i]) {
                Some("velocity")
            } else if !finite3(&p.force[i]) || !finite3(&p.torque[i]) {
                Some("force")
            } else if !(p.radius[i] > 0.0 && p.radius[i].is_finite()) {
                Some("radius")
            } else if !(p.mass[i] > 0.0 && p.mass[i].is_finite()) {
                Some("mass")
            } else {
                None
            };
            if let Some(what) = bad {
                return Err(format!(
                    "sphere id {} has {what} out of range (position {:?}, radius {}, mass {}; |x| <= {MAX_COORDINATE:e} m)",
                    p.id[i], p.pos[i], p.radius[i], p.mass[i]
                ));
            }
        }
        let b = &self.bodies;
        for k in 0..b.len() {
            let q = b.quat[k].quaternion();
            let ok = finite3(&b.pos[k])
                && b.pos[k].amax() <= MAX_COORDINATE
                && [
                    &b.vel[k],
                    &b.ang_mom[k],
                    &b.omega[k],
                    &b.force[k],
                    &b.torque[k],
                ]
                .iter()
                .all(|v| finite3(v))
                && b.inertia[k].iter().all(|&v| v > 0.0 && v.is_finite())
                && b.mass[k] > 0.0
                && b.mass[k].is_finite()
                && (q.norm() - 1.0).abs() <= 1e-9;
            if !ok {
                return Err(format!(
                    "body id {} has a position, velocity, mass, inertia or orientation out of range",
                    b.id[k]
                ));
            }
        }
        if let Some(k) = b
            .member_offset
            .iter()
            .position(|v| !finite3(v) || v.amax() > MAX_COORDINATE)
        {
            return Err(format!("member offset {k} is out of range"));
        }
        let mut ids: Vec<u64> = p.id[..n].iter().chain(&b.id).copied().collect();
        ids.sort_unstable();
        if let Some(w) = ids.windows(2).find(|w| w[0] == w[1]) {
            return Err(format!("id {} is used twice", w[0]));
        }
        if let Some(&max) = ids.last()
            && max >= self.next_id
        {
            return Err(format!(
                "next id {} is not above the largest id in use, {max}",
                self.next_id
            ));
        }
        let h = &self.history;
        let finite = |h: &History| {
            h.spring.iter().chain(&h.roll).all(|v| v.is_finite()) && h.predictor.is_finite()
        };
        if !h.pairs.iter().all(|e| finite(&e.1)) || !h.walls.iter().all(|e| finite(&e.1)) {
            return Err("contact history holds a non-finite spring".into());
        }
        Ok(())
    }

    fn apply(self, path: &Path, sim: &mut Simulation) -> Result<(), CheckpointError> {
        let w = &mut sim.world;
        w.particles = self.particles;
        w.bodies = self.bodies;
        w.next_id = self.next_id;
        w.ghost_src.clear();
        w.images = self.images;
        w.body_images = self.body_images;
        w.mass_balance = self.mass_balance;
        w.pending.clear();
        for (fx, (name, state)) in sim.effects_mut().iter_mut().zip(&self.effects) {
            fx.restore(state).map_err(|what| CheckpointError::Effect {
                path: path.into(),
                effect: name.clone(),
                what,
            })?;
        }
        if !self.primed {
            // The original run had not stepped: the first step primes the
            // forces in both runs.
            sim.clock = self.clock;
            sim.rebuilds = self.rebuilds;
            sim.world.pending = self.pending;
            sim.request_rebuild();
            return Ok(());
        }
        // NOTE: `Simulation::restore` rebuilds the lists at once, before the
        // next step's drift, and counts that rebuild. The original run does
        // its next rebuild inside the next step, after the drift. So that the
        // resumed run reorders and applies changes where the original did:
        // - the restore's rebuild is given a count at which it does not
        //   reorder (impossible when every rebuild reorders, sort_every = 1),
        //   and the true count is put back afterwards;
        // - pending changes are put back after it, so the next step's rebuild
        //   applies them after the drift, as the original run does.
        let sort_every = sim.settings.sort_every;
        let count_for_restore = if sort_every > 1 && self.rebuilds.is_multiple_of(sort_every) {
            self.rebuilds + 1
        } else {
            self.rebuilds
        };
        sim.restore(self.clock, count_for_restore, self.history);
        sim.rebuilds = self.rebuilds;
        sim.world.pending = self.pending;
        Ok(())
    }
}

/// Appends little-endian fields.
struct Encoder {
    buf: Vec<u8>,
}

impl Encoder {
    fn u8(&mut self, v: u8) {
        self.buf.push(v);
    }
    fn u16(&mut self, v: u16) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    fn u32(&mut self, v: u32) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.buf.extend_from_slice(&v.to_le_bytes());
    }
    fn f64(&mut self, v: f64) {
        self.buf.extend_from_slice(&v.to_bits().to_le_bytes());
    }
    fn vec3(&mut self, v: &Vec3) {
        self.f64(v.x);
        self.f64(v.y);
        self.f64(v.z);
    }
    fn code(&mut self, c: &[i32; 3]) {
        for v in c {
            self.buf.extend_from_slice(&v.to_le_bytes());
        }
    }
    fn history(&mut self, h: &History) {
        h.spring.iter().chain(&h.roll).for_each(|&v| self.f64(v));
        self.f64(h.predictor);
    }
    fn str(&mut self, s: &str) {
        self.u64(s.len() as u64);
        self.buf.extend_from_slice(s.as_bytes());
    }
    fn json(&mut self, v: &Value, depth: usize) -> Result<(), String> {
        if depth > MAX_JSON_DEPTH {
            return Err(format!("nested deeper than {MAX_JSON_DEPTH} levels"));
        }
        match v {
            Value::Null => self.u8(0),
            Value::Bool(b) => {
                self.u8(1);
                self.u8(u8::from(*b));
            }
            Value::Number(x) => {
                if let Some(u) = x.as_u64() {
                    self.u8(2);
                    self.u64(u);
                } else if let Some(i) = x.as_i64() {
                    self.u8(3);
                    self.buf.extend_from_slice(&i.to_le_bytes());
                } else if let Some(f) = x.as_f64() {
                    self.u8(4);
                    self.f64(f);
                } else {
                    return Err(format!("number {x} is neither an integer nor an f64"));
                }
            }
            Value::String(s) => {
                self.u8(5);
                self.str(s);
            }
            Value::Array(items) => {
                self.u8(6);
                self.u64(items.len() as u64);
                for item in items {
                    self.json(item, depth + 1)?;
                }
            }
            Value::Object(map) => {
                self.u8(7);
                self.u64(map.len() as u64);
                for (k, item) in map {
                    self.str(k);
                    self.json(item, depth + 1)?;
                }
            }
        }
        Ok(())
    }
}

/// What went wrong while decoding, before the path is known.
enum DecodeError {
    Truncated(String),
    Corrupt(String),
}

impl DecodeError {
    fn into_error(self, path: &Path) -> CheckpointError {
        match self {
            DecodeError::Truncated(what) => CheckpointError::Truncated {
                path: path.into(),
                what,
            },
            DecodeError::Corrupt(what) => CheckpointError::Corrupt {
                path: path.into(),
                what,
            },
        }
    }
}

/// Reads little-endian fields, never past the end.
struct Decoder<'a> {
    buf: &'a [u8],
    pos: usize,
}

impl Decoder<'_> {
    fn take<const N: usize>(&mut self, what: &str) -> Result<[u8; N], DecodeError> {
        let end = self.pos.checked_add(N).filter(|&e| e <= self.buf.len());
        let Some(end) = end else {
            return Err(DecodeError::Truncated(format!(
                "ends inside {what} (at byte {})",
                self.pos
            )));
        };
        let mut out = [0u8; N];
        out.copy_from_slice(&self.buf[self.pos..end]);
        self.pos = end;
        Ok(out)
    }
    fn u8(&mut self, what: &str) -> Result<u8, DecodeError> {
        Ok(self.take::<1>(what)?[0])
    }
    fn u16(&mut self, what: &str) -> Result<u16, DecodeError> {
        Ok(u16::from_le_bytes(self.take(what)?))
    }
    fn u32(&mut self, what: &str) -> Result<u32, DecodeError> {
        Ok(u32::from_le_bytes(self.take(what)?))
    }
    fn u64(&mut self, what: &str) -> Result<u64, DecodeError> {
        Ok(u64::from_le_bytes(self.take(what)?))
    }
    fn i32(&mut self, what: &str) -> Result<i32, DecodeError> {
        Ok(i32::from_le_bytes(self.take(what)?))
    }
    fn f64(&mut self, what: &str) -> Result<f64, DecodeError> {
        Ok(f64::from_bits(self.u64(what)?))
    }
    fn vec3(&mut self, what: &str) -> Result<Vec3, DecodeError> {
        Ok(Vec3::new(self.f64(what)?, self.f64(what)?, self.f64(what)?))
    }
    fn quat(&mut self, what: &str) -> Result<Quat, DecodeError> {
        let (w, i, j, k) = (
            self.f64(what)?,
            self.f64(what)?,
            self.f64(what)?,
            self.f64(what)?,
        );
        // NOTE: no renormalisation: the stored bits are the state.
        Ok(Quat::new_unchecked(Quaternion::new(w, i, j, k)))
    }
    fn code(&mut self, what: &str) -> Result<[i32; 3], DecodeError> {
        Ok([self.i32(what)?, self.i32(what)?, self.i32(what)?])
    }
    fn history(&mut self, what: &str) -> Result<History, DecodeError> {
        let mut h = History::default();
        for v in h.spring.iter_mut().chain(h.roll.iter_mut()) {
            *v = self.f64(what)?;
        }
        h.predictor = self.f64(what)?;
        Ok(h)
    }
    /// A count of items of at least `min_size` bytes each, checked against
    /// the bytes left so that a corrupt count cannot ask for a huge buffer.
    fn count(&mut self, what: &str, min_size: usize) -> Result<usize, DecodeError> {
        let k = self.u64(what)?;
        let left = (self.buf.len() - self.pos) as u64;
        if k.saturating_mul(min_size as u64) > left {
            return Err(DecodeError::Truncated(format!(
                "{what} {k} needs more than the {left} bytes left"
            )));
        }
        Ok(k as usize)
    }
    fn many<T>(
        &mut self,
        k: usize,
        what: &str,
        mut one: impl FnMut(&mut Self, &str) -> Result<T, DecodeError>,
    ) -> Result<Vec<T>, DecodeError> {
        let mut out = Vec::with_capacity(k.min(self.buf.len() - self.pos));
        for _ in 0..k {
            out.push(one(self, what)?);
        }
        Ok(out)
    }
    fn str(&mut self, what: &str) -> Result<String, DecodeError> {
        let k = self.count(what, 1)?;
        let bytes = &self.buf[self.pos..self.pos + k];
        self.pos += k;
        String::from_utf8(bytes.to_vec())
            .map_err(|_| DecodeError::Corrupt(format!("{what} is not UTF-8")))
    }
    fn json(&mut self, depth: usize) -> Result<Value, DecodeError> {
        if depth > MAX_JSON_DEPTH {
            return Err(DecodeError::Corrupt(format!(
                "effect state nested deeper than {MAX_JSON_DEPTH} levels"
            )));
        }
        let what = "effect state";
        Ok(match self.u8(what)? {
            0 => Value::Null,
            1 => Value::Bool(self.u8(what)? != 0),
            2 => Value::Number(self.u64(what)?.into()),
            3 => Value::Number(i64::from_le_bytes(self.take(what)?).into()),
            4 => {
                let f = self.f64(what)?;
                Value::Number(Number::from_f64(f).ok_or_else(|| {
                    DecodeError::Corrupt(format!("{what} holds the non-finite {f}"))
                })?)
            }
            5 => Value::String(self.str(what)?),
            6 => {
                let k = self.count(what, 1)?;
                let mut items = Vec::with_capacity(k);
                for _ in 0..k {
                    items.push(self.json(depth + 1)?);
                }
                Value::Array(items)
            }
            7 => {
                let k = self.count(what, 9)?;
                let mut map = Map::new();
                for _ in 0..k {
                    let key = self.str(what)?;
                    map.insert(key, self.json(depth + 1)?);
                }
                Value::Object(map)
            }
            t => return Err(DecodeError::Corrupt(format!("{what} has unknown kind {t}"))),
        })
    }
}

//! From a scene description to a running simulation: validation, derived
//! figures, and construction of the sets and effects the scene enables.
//!
//! Owns: every range check of a scene (errors name file, field, value and
//! the valid range), the choice of step and skin, the material table, walls,
//! templates, initial insertion, and which effects are registered.
//! Must not: step the simulation or write output.

use super::error::SceneError;
use super::insert::{
    Template, TemplateKind, insert_lattice, insert_random, lammps_data_atom_count, read_lammps_data,
};
use super::shapes::NamedShape;
use super::{SceneFile, WallSpec};
use crate::Vec3;
use crate::effects::Effect;
use crate::effects::charging::{ChargeGeometry, ChargeLayer, ChargeZone, ChargingEffect};
use crate::effects::clumps::ClumpEffect;
use crate::effects::cohesive::{CohesiveZoneEffect, RadialCoordinate};
use crate::effects::observe::{ObserveEffect, ObserveSettings};
use crate::effects::periodic::PeriodicEffect;
use crate::effects::sinks::{Sink, SinkEffect, SinkRegion};
use crate::force::RollingModel;
use crate::materials::{Interaction, Material, MaterialTable};
use crate::particles::MaterialId;
use crate::rng::Pcg32;
use crate::sim::{SimSettings, Simulation};
use crate::walls::{Container, WallSet, WallShape, rectangle};
use crate::world::RemovalReason;
use crate::world::World;
use hoogoven_core::contact::{
    NormalForceLimit, effective_youngs_modulus, hertz_contact_time, rayleigh_time, youngs_modulus,
};
use hoogoven_core::geometry::{ProfileSegment, SlotSide};
use std::path::Path;

/// Figures derived from a scene, printed by `hoogoven check`.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Derived {
    /// Smallest Rayleigh time of any template [s].
    pub rayleigh_time: f64,
    /// Shortest Hertz contact time of any pair of templates or template and
    /// wall, lightest instances, at `impact_speed` [s].
    pub contact_time: f64,
    /// [m/s]
    pub impact_speed: f64,
    /// Step used [s].
    pub dt: f64,
    /// `dt / rayleigh_time`.
    pub dt_over_rayleigh: f64,
    /// Contact time divided by the step (steps per impact).
    pub steps_per_contact: f64,
    /// Verlet skin [m].
    pub skin: f64,
    pub steps: u64,
    pub end_time: f64,
    /// Particles (free spheres plus clumps) the scene starts with.
    pub particles: usize,
    /// Spheres including clump members.
    pub spheres: usize,
    /// Estimated memory of the run [bytes].
    pub memory_bytes: usize,
    /// Estimated memory from the scene's counts before anything is built:
    /// inserted and charged particles with their clump members [bytes].
    /// The scene is refused when it exceeds `memory_limit_bytes`.
    pub memory_estimate_bytes: u64,
    /// The limit the estimate was held to [bytes].
    pub memory_limit_bytes: u64,
    /// Where the limit comes from.
    pub memory_limit_source: String,
    /// Effects the scene enables, in stage order of registration.
    pub effects: Vec<String>,
    pub warnings: Vec<String>,
}

/// A validated scene, ready to run.
pub struct BuiltScene {
    pub sim: Simulation,
    pub derived: Derived,
    pub templates: Vec<Template>,
    pub spec: SceneFile,
    pub steps: u64,
    pub rng: Pcg32,
}

/// A number as an error shows it: plain where that is short, in exponent
/// form beyond (1e308 is not written as 309 digits).
fn short(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-4..1e9).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// Largest step accepted, as a fraction of the Rayleigh time.
pub const MAX_DT_OVER_RAYLEIGH: f64 = 0.5;
/// Fewest steps accepted per Hertz impact at the expected impact speed.
pub const MIN_STEPS_PER_CONTACT: f64 = 5.0;
/// Most steps a run may take (`run.steps`, or `run.end_time` / dt): beyond
/// it a step count no longer describes a run that ends (1e12 steps of a
/// single sphere are days of wall time), and near `u64::MAX` it would
/// saturate instead of counting.
pub const MAX_STEPS: u64 = 1_000_000_000_000;
/// Most worker threads per core accepted (`run.threads`, `--threads`).
pub const MAX_THREADS_PER_CORE: usize = 8;

/// Most worker threads a scene may ask for on this machine:
/// [`MAX_THREADS_PER_CORE`] times its available parallelism.
pub fn max_threads() -> usize {
    MAX_THREADS_PER_CORE * std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Refuses a thread count above [`max_threads`]; `None` when it is accepted,
/// else what would be valid.
pub fn threads_refusal(n: usize) -> Option<String> {
    let max = max_threads();
    (n > max).then(|| {
        format!(
            "must be 0 (all cores) or at most {max} ({MAX_THREADS_PER_CORE} x the {} cores of this machine)",
            max / MAX_THREADS_PER_CORE
        )
    })
}

struct Ctx<'a> {
    file: &'a str,
}

impl Ctx<'_> {
    fn err(
        &self,
        field: impl Into<String>,
        value: impl std::fmt::Display,
        expected: impl Into<String>,
    ) -> SceneError {
        SceneError::invalid(self.file, field, value, expected)
    }

    fn positive(&self, field: &str, v: f64, unit: &str) -> Result<f64, SceneError> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(self.err(
                field,
                short(v),
                format!("must be a finite number > 0 {unit}"),
            ))
        }
    }

    fn in_range(
        &self,
        field: &str,
        v: f64,
        lo: f64,
        hi: f64,
        what: &str,
    ) -> Result<f64, SceneError> {
        if v.is_finite() && v >= lo && v <= hi {
            Ok(v)
        } else {
            Err(self.err(
                field,
                short(v),
                format!("must be in [{}, {}] ({what})", short(lo), short(hi)),
            ))
        }
    }

    fn vec(&self, field: &str, v: [f64; 3]) -> Result<Vec3, SceneError> {
        if v.iter().all(|x| x.is_finite()) {
            Ok(Vec3::from(v))
        } else {
            Err(self.err(field, format!("{v:?}"), "must be three finite numbers [m]"))
        }
    }

    fn need<T: Clone>(&self, field: &str, v: &Option<T>, what: &str) -> Result<T, SceneError> {
        v.clone()
            .ok_or_else(|| self.err(field, "(missing)", format!("is required: {what}")))
    }
}

fn material_id(
    ctx: &Ctx,
    field: &str,
    name: &str,
    spec: &SceneFile,
) -> Result<MaterialId, SceneError> {
    spec.materials
        .iter()
        .position(|m| m.name == name)
        .map(|i| MaterialId(i as u16))
        .ok_or_else(|| {
            let names: Vec<&str> = spec.materials.iter().map(|m| m.name.as_str()).collect();
            ctx.err(
                field,
                format!("\"{name}\""),
                format!("must name a material, one of {names:?}"),
            )
        })
}

/// The memory limit where none is given and `/proc/meminfo` cannot be
/// read [bytes] (16 GiB).
pub const FALLBACK_MEMORY_LIMIT: u64 = 16 << 30;

/// The machine's physical memory (`MemTotal` of `/proc/meminfo`) [bytes].
pub fn physical_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kib.checked_mul(1024).filter(|&b| b > 0)
}

/// The memory limit a scene is held to and where it comes from: `given`
/// (`--max-memory`), else the machine's physical memory, else
/// [`FALLBACK_MEMORY_LIMIT`].
pub fn memory_limit(given: Option<u64>) -> (u64, String) {
    match (given, physical_memory()) {
        (Some(b), _) => (b, "--max-memory".into()),
        (None, Some(b)) => (
            b,
            "this machine's physical memory, MemTotal in /proc/meminfo".into(),
        ),
        (None, None) => (
            FALLBACK_MEMORY_LIMIT,
            "the default where /proc/meminfo cannot be read".into(),
        ),
    }
}

/// A byte count for people: "12.3 MiB", "1.5 TiB".
pub fn format_bytes(b: u64) -> String {
    let units = ["B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
    let mut x = b as f64;
    let mut u = 0;
    while x >= 1024.0 && u + 1 < units.len() {
        x /= 1024.0;
        u += 1;
    }
    if u == 0 {
        format!("{b} B")
    } else {
        format!("{x:.1} {}", units[u])
    }
}

/// What the scene's counts imply before anything is built: spheres and
/// clump bodies of every insert and charged layer, their bytes, and the
/// field that asks for the most (named when the scene is refused).
struct MemoryEstimate {
    spheres: u128,
    bytes: u128,
    largest: Option<(String, String, u128)>,
}

/// Bytes of one clump body (its columns in `BodySet`).
const BODY_BYTES: u128 = 8 + 24 * 8 + 32 + 2 + 4;
/// Bytes per clump member on top of the sphere's own (member index, offset).
const MEMBER_BYTES: u128 = 4 + 24;

/// Estimates the memory of a scene from its counts: `[[insert]]` counts
/// (a data file's atoms from its header), the charged layers (all
/// `charging.max_layers` of them; with no limit, the fill and one cycle,
/// so at least what one charge adds), each instance with its clump members.
/// Allocates nothing per particle.
fn estimate_scene_memory(
    spec: &SceneFile,
    templates: &[Template],
    base_dir: &Path,
) -> MemoryEstimate {
    let per_sphere = estimate_memory(
        1,
        if spec.contact.rolling == "epsd" {
            RollingModel::Epsd { damping_ratio: 0.0 }
        } else {
            RollingModel::None
        },
        [spec.periodic.x, spec.periodic.y, spec.periodic.z]
            .iter()
            .any(Option::is_some),
    ) as u128;
    let bytes_of = |t: Option<&Template>, n: u128| -> (u128, u128) {
        let members = t.map_or(1, Template::spheres_per_particle) as u128;
        let clump = t.is_some_and(|t| matches!(t.kind, TemplateKind::Clump { .. }));
        let spheres = n.saturating_mul(members);
        let mut bytes = spheres.saturating_mul(per_sphere);
        if clump {
            bytes = bytes
                .saturating_add(n.saturating_mul(BODY_BYTES))
                .saturating_add(spheres.saturating_mul(MEMBER_BYTES));
        }
        (spheres, bytes)
    };
    let template = |name: &Option<String>| {
        name.as_ref()
            .and_then(|n| templates.iter().find(|t| &t.name == n))
    };
    let mut est = MemoryEstimate {
        spheres: 0,
        bytes: 0,
        largest: None,
    };
    let mut add = |field: String, value: String, t: Option<&Template>, n: u128| {
        let (spheres, bytes) = bytes_of(t, n);
        est.spheres = est.spheres.saturating_add(spheres);
        est.bytes = est.bytes.saturating_add(bytes);
        if est.largest.as_ref().is_none_or(|l| bytes > l.2) {
            est.largest = Some((field, value, bytes));
        }
    };
    for (i, ins) in spec.insert.iter().enumerate() {
        match ins.method.as_str() {
            "file" => {
                let n = ins
                    .file
                    .as_ref()
                    .and_then(|f| lammps_data_atom_count(&base_dir.join(f)))
                    .unwrap_or(0);
                let t = ins
                    .templates_by_type
                    .first()
                    .and_then(|n| templates.iter().find(|t| &t.name == n));
                let file = ins.file.clone().unwrap_or_default();
                add(
                    format!("insert[{i}].file"),
                    format!("{file} ({n} atoms)"),
                    t,
                    n as u128,
                );
            }
            _ => {
                let n = ins.count.unwrap_or(0);
                add(
                    format!("insert[{i}].count"),
                    n.to_string(),
                    template(&ins.template),
                    n as u128,
                );
            }
        }
    }
    if let Some(c) = &spec.charging {
        let fill = c.fill_layers.min(c.layers.len());
        let cycle = c.layers.len() - fill;
        // How often each layer is charged: the fill layers once, then the
        // cycle in turn, until max_layers (0: no end; counted once each).
        let n = c.max_layers as u128;
        let times = |k: usize| -> u128 {
            if n == 0 {
                1
            } else if k < fill {
                u128::from(n > k as u128)
            } else {
                let rest = n.saturating_sub(fill as u128);
                let cycle = cycle.max(1) as u128;
                rest / cycle + u128::from(((k - fill) as u128) < rest % cycle)
            }
        };
        for (k, l) in c.layers.iter().enumerate() {
            let t = templates.iter().find(|t| t.name == l.template);
            for (z, zone) in l.zones.iter().enumerate() {
                let times = times(k);
                let value = if times == 1 {
                    zone.count.to_string()
                } else {
                    format!("{} (charged {times} times)", zone.count)
                };
                add(
                    format!("charging.layers[{k}].zones[{z}].count"),
                    value,
                    t,
                    (zone.count as u128).saturating_mul(times),
                );
            }
        }
    }
    est
}

/// Validates and builds a scene. `base_dir` resolves files the scene names;
/// `threads` overrides `run.threads` when given. The scene's memory is
/// held to the default limit ([`memory_limit`]).
pub fn build_scene(
    spec: SceneFile,
    file: &str,
    base_dir: &Path,
    threads: Option<usize>,
) -> Result<BuiltScene, SceneError> {
    build_scene_within(spec, file, base_dir, threads, None)
}

/// [`build_scene`] with the memory limit `max_memory` [bytes] (`None`: the
/// default, [`memory_limit`]). The estimate from the scene's counts is
/// made before anything that allocates per particle, and a scene above
/// the limit is refused naming the field that asks for the most, the
/// figure and the limit.
pub fn build_scene_within(
    spec: SceneFile,
    file: &str,
    base_dir: &Path,
    threads: Option<usize>,
    max_memory: Option<u64>,
) -> Result<BuiltScene, SceneError> {
    let ctx = Ctx { file };
    // NOTE: both are checked before anything is allocated; `check` builds
    // on one thread but still refuses a scene that could not run.
    if let Some(expected) = threads_refusal(spec.run.threads) {
        return Err(ctx.err("run.threads", spec.run.threads, expected));
    }
    if let Some(n) = threads
        && let Some(expected) = threads_refusal(n)
    {
        return Err(ctx.err("--threads", n, expected));
    }
    let table = build_materials(&ctx, &spec)?;
    let templates = build_templates(&ctx, &spec, &table)?;
    // NOTE: before the walls, the world and the insertion: nothing is
    // allocated per particle yet (a count of 1e9 used to be inserted, and
    // the machine's memory exhausted, before any figure was printed).
    let (limit, limit_source) = memory_limit(max_memory);
    let estimate = estimate_scene_memory(&spec, &templates, base_dir);
    let estimate_bytes = u64::try_from(estimate.bytes).unwrap_or(u64::MAX);
    if estimate.bytes > u128::from(limit) {
        let (field, value, _) = estimate.largest.unwrap_or_default();
        return Err(ctx.err(
            field,
            value,
            format!(
                "the scene's particles need about {} ({} spheres with their clump members, \
                 from the insert counts and charged layers), above the memory limit of {} \
                 ({limit_source}); lower the count, or give a higher limit with --max-memory",
                format_bytes(estimate_bytes),
                estimate.spheres,
                format_bytes(limit)
            ),
        ));
    }
    let walls = build_walls(&ctx, &spec, base_dir)?;
    let gravity = ctx.vec("gravity", spec.gravity)?;
    let max_radius = templates
        .iter()
        .map(Template::max_sphere_radius)
        .fold(0.0, f64::max);
    let derived0 = derive_numerics(&ctx, &spec, &table, &templates, gravity)?;
    let mut world = World::new(table, walls, gravity, max_radius);

    // Periodic axes.
    let skin = derived0.skin;
    let cut = 2.0 * max_radius + skin;
    let mut axes = [None; 3];
    for (a, (name, v)) in [
        ("x", spec.periodic.x),
        ("y", spec.periodic.y),
        ("z", spec.periodic.z),
    ]
    .into_iter()
    .enumerate()
    {
        if let Some([lo, hi]) = v {
            let field = format!("periodic.{name}");
            if !(lo.is_finite() && hi.is_finite() && hi > lo) {
                return Err(ctx.err(
                    field,
                    format!("[{lo}, {hi}]"),
                    "must be [lo, hi] with lo < hi [m]",
                ));
            }
            let clump = 2.0
                * templates
                    .iter()
                    .map(Template::bounding_radius)
                    .fold(0.0, f64::max)
                + skin;
            if hi - lo < cut.max(clump) {
                return Err(ctx.err(
                    field,
                    format!("[{lo}, {hi}]"),
                    format!("the periodic length {} m must be at least the largest particle's diameter plus the skin ({:.4} m)", hi - lo, cut.max(clump)),
                ));
            }
            axes[a] = Some((lo, hi));
        }
    }
    let periodic = axes.iter().any(Option::is_some);
    if periodic {
        // Image columns exist only with periodic boundaries.
        world.set_periodic(axes);
    }

    let mut rng = Pcg32::new(spec.scene.seed, 0x686f_6f67);
    insert_all(&ctx, &spec, &templates, &mut world, &mut rng, base_dir)?;

    let rolling = match spec.contact.rolling.as_str() {
        "none" => RollingModel::None,
        "constant_torque" => RollingModel::ConstantTorque,
        "epsd" => RollingModel::Epsd {
            damping_ratio: ctx.in_range(
                "contact.rolling_damping",
                spec.contact.rolling_damping,
                0.0,
                10.0,
                "dashpot damping ratio",
            )?,
        },
        other => {
            return Err(ctx.err(
                "contact.rolling",
                format!("\"{other}\""),
                "must be \"none\", \"constant_torque\" or \"epsd\"",
            ));
        }
    };

    let mut effects: Vec<Box<dyn Effect>> = Vec::new();
    if templates
        .iter()
        .any(|t| matches!(t.kind, TemplateKind::Clump { .. }))
    {
        effects.push(Box::new(ClumpEffect));
    }
    if periodic {
        effects.push(Box::new(PeriodicEffect::new(cut)));
    }
    if !spec.sinks.is_empty() {
        effects.push(Box::new(build_sinks(&ctx, &spec, derived0.dt)?));
    }
    if let Some(c) = &spec.charging {
        effects.push(Box::new(build_charging(
            &ctx,
            &spec,
            c,
            &templates,
            derived0.dt,
        )?));
    }
    if let Some(c) = &spec.cohesive_zone {
        effects.push(Box::new(build_cohesive(&ctx, &spec, c, derived0.dt)?));
    }
    if let Some(o) = &spec.observe {
        effects.push(Box::new(build_observe(
            &ctx,
            &spec,
            o,
            derived0.dt,
            world.particles.owned(),
            world.walls.names.clone(),
        )?));
    }
    if let Some(g) = &spec.gas {
        effects.push(crate::gas::build_effect(
            g,
            &spec,
            file,
            &world,
            derived0.dt,
        )?);
    }
    let settings = SimSettings {
        dt: derived0.dt,
        skin,
        sort_every: spec.run.sort_every,
        rebuild_every: spec.output.checkpoint_every,
        rolling,
        check_every: 100,
        max_speed: match spec.run.max_speed {
            Some(v) => ctx.positive("run.max_speed", v, "m/s")?,
            None => 50.0,
        },
        threads: threads.unwrap_or(spec.run.threads),
        simd: crate::force::SimdPath::detect(),
    };
    let particles = world.particle_count();
    let spheres = world.particles.owned();
    let mut derived = derived0;
    derived.particles = particles;
    derived.spheres = spheres;
    derived.memory_bytes = estimate_memory(spheres, rolling, periodic);
    derived.memory_estimate_bytes = estimate_bytes;
    derived.memory_limit_bytes = limit;
    derived.memory_limit_source = limit_source;
    let sim = Simulation::new(world, settings, effects)
        .map_err(|e| ctx.err("run.threads", spec.run.threads, e))?;
    derived.effects = effect_list(&sim, rolling);
    // The gas effect carries its turbulence model as an option, not an
    // effect of its own: name it where the effects are listed.
    if spec.gas.as_ref().is_some_and(|g| g.turbulence.is_some()) {
        for e in derived.effects.iter_mut().filter(|e| *e == "gas") {
            *e = "gas + k-epsilon".into();
        }
    }
    let steps = derived.steps;
    Ok(BuiltScene {
        sim,
        derived,
        templates,
        spec,
        steps,
        rng,
    })
}

/// Figures of a scene without building it (what `check` prints).
pub fn derive(spec: SceneFile, file: &str, base_dir: &Path) -> Result<Derived, SceneError> {
    build_scene(spec, file, base_dir, Some(1)).map(|b| b.derived)
}

fn effect_list(sim: &Simulation, rolling: RollingModel) -> Vec<String> {
    let mut v = vec![format!(
        "contact: hertz_mindlin{}",
        match rolling {
            RollingModel::None => "",
            RollingModel::ConstantTorque => " + rolling constant_torque",
            RollingModel::Epsd { .. } => " + rolling epsd",
        }
    )];
    v.extend(sim.effect_names().iter().map(|s| s.to_string()));
    v
}

/// Bytes per sphere: columns, reference positions, about 8 list slots with
/// history and force buffers, a few wall slots.
fn estimate_memory(spheres: usize, rolling: RollingModel, periodic: bool) -> usize {
    let columns = 8 + 5 * 24 + 8 + 8 + 2 + 4 + 4 + 24;
    let slot = 4
        + 4
        + 3 * 24
        + if matches!(rolling, RollingModel::Epsd { .. }) {
            24
        } else {
            0
        };
    let per = columns + 8 * slot + 12 + if periodic { 12 } else { 0 };
    spheres * per
}

fn build_materials(ctx: &Ctx, spec: &SceneFile) -> Result<MaterialTable, SceneError> {
    if spec.materials.is_empty() {
        return Err(ctx.err("materials", "[]", "needs at least one [[materials]] entry"));
    }
    let mut mats = Vec::new();
    for (i, m) in spec.materials.iter().enumerate() {
        let f = |s: &str| format!("materials[{i}].{s}");
        if spec.materials[..i].iter().any(|o| o.name == m.name) {
            return Err(ctx.err(f("name"), format!("\"{}\"", m.name), "must be unique"));
        }
        // Any solid, and density-scaled ones far beyond (1e9 kg/m^3); an
        // absurd density gives steps of seconds that no check below sees.
        ctx.in_range(&f("density"), m.density, 1e-3, 1e9, "kg/m^3")?;
        ctx.positive(&f("shear_modulus"), m.shear_modulus, "Pa")?;
        if !(m.poisson.is_finite() && m.poisson > -1.0 && m.poisson <= 0.5) {
            return Err(ctx.err(f("poisson"), m.poisson, "must be in (-1, 0.5]"));
        }
        mats.push(Material {
            name: m.name.clone(),
            density: m.density,
            shear_modulus: m.shear_modulus,
            poisson: m.poisson,
        });
    }
    let mut list = Vec::new();
    for (i, it) in spec.interactions.iter().enumerate() {
        let f = |s: &str| format!("interactions[{i}].{s}");
        for (k, name) in it.between.iter().enumerate() {
            if name != "*" {
                material_id(ctx, &format!("interactions[{i}].between[{k}]"), name, spec)?;
            }
        }
        ctx.in_range(
            &f("restitution"),
            it.restitution,
            0.0,
            1.0,
            "coefficient of restitution",
        )?;
        ctx.in_range(
            &f("static_friction"),
            it.static_friction,
            0.0,
            10.0,
            "Coulomb friction coefficient",
        )?;
        ctx.in_range(
            &f("rolling_friction"),
            it.rolling_friction,
            0.0,
            10.0,
            "rolling friction coefficient",
        )?;
        list.push(it);
    }
    let limit = match spec.contact.normal_force_limit.as_str() {
        "none" => NormalForceLimit::None,
        "non_attractive" => NormalForceLimit::NonAttractive,
        other => {
            return Err(ctx.err(
                "contact.normal_force_limit",
                format!("\"{other}\""),
                "must be \"none\" or \"non_attractive\"",
            ));
        }
    };
    let names: Vec<String> = spec.materials.iter().map(|m| m.name.clone()).collect();
    let mut missing = None;
    let table = MaterialTable::new(mats, limit, |a, b| {
        let (na, nb) = (&names[a], &names[b]);
        let exact = list.iter().rev().find(|it| {
            (&it.between[0] == na && &it.between[1] == nb)
                || (&it.between[0] == nb && &it.between[1] == na)
        });
        let partial = || {
            list.iter().rev().find(|it| {
                (&it.between[0] == na || &it.between[0] == nb) && it.between[1] == "*"
                    || (&it.between[1] == na || &it.between[1] == nb) && it.between[0] == "*"
            })
        };
        let any = || {
            list.iter()
                .rev()
                .find(|it| it.between[0] == "*" && it.between[1] == "*")
        };
        match exact.or_else(partial).or_else(any) {
            Some(it) => Interaction {
                restitution: it.restitution,
                static_friction: it.static_friction,
                rolling_friction: it.rolling_friction,
            },
            None => {
                missing.get_or_insert((na.clone(), nb.clone()));
                Interaction {
                    restitution: 1.0,
                    static_friction: 0.0,
                    rolling_friction: 0.0,
                }
            }
        }
    });
    if let Some((a, b)) = missing {
        return Err(ctx.err(
            "interactions",
            format!("(no entry between \"{a}\" and \"{b}\")"),
            "every pair of materials needs an [[interactions]] entry, or a default with between = [\"*\", \"*\"]",
        ));
    }
    Ok(table)
}

fn build_templates(
    ctx: &Ctx,
    spec: &SceneFile,
    table: &MaterialTable,
) -> Result<Vec<Template>, SceneError> {
    if spec.templates.is_empty() {
        return Err(ctx.err("templates", "[]", "needs at least one [[templates]] entry"));
    }
    let mut out = Vec::new();
    for (i, t) in spec.templates.iter().enumerate() {
        let f = |s: &str| format!("templates[{i}].{s}");
        if spec.templates[..i].iter().any(|o| o.name == t.name) {
            return Err(ctx.err(f("name"), format!("\"{}\"", t.name), "must be unique"));
        }
        let mat = material_id(ctx, &f("material"), &t.material, spec)?;
        let density = table.material(mat).density;
        let tpl = match t.shape.as_str() {
            "sphere" => {
                let d = ctx.positive(
                    &f("diameter"),
                    ctx.need(&f("diameter"), &t.diameter, "sphere diameter [m]")?,
                    "m",
                )?;
                let dmax = t.diameter_max.unwrap_or(d);
                if !(dmax.is_finite() && dmax >= d) {
                    return Err(ctx.err(
                        f("diameter_max"),
                        dmax,
                        format!("must be >= diameter ({d} m)"),
                    ));
                }
                Template {
                    name: t.name.clone(),
                    material: mat,
                    density,
                    kind: TemplateKind::Sphere {
                        d_min: d,
                        d_max: dmax,
                    },
                }
            }
            "clump" => {
                if t.spheres.is_empty() {
                    return Err(ctx.err(
                        f("spheres"),
                        "[]",
                        "a clump needs member spheres [[x, y, z, diameter], ...]",
                    ));
                }
                let mut centres = Vec::new();
                let mut radii = Vec::new();
                for (k, s) in t.spheres.iter().enumerate() {
                    let fs = format!("templates[{i}].spheres[{k}]");
                    ctx.vec(&fs, [s[0], s[1], s[2]])?;
                    ctx.positive(&format!("{fs}[3]"), s[3], "m (diameter)")?;
                    centres.push(Vec3::new(s[0], s[1], s[2]));
                    radii.push(0.5 * s[3]);
                }
                Template::clump(&t.name, mat, density, &centres, &radii)
            }
            other => {
                let shape = NamedShape::parse(other).ok_or_else(|| {
                    ctx.err(
                        f("shape"),
                        format!("\"{other}\""),
                        "must be \"sphere\", \"clump\", \"cube8\", \"bipyramid6\", \"pyramid4\" or \"elongated3\"",
                    )
                })?;
                let d = ctx.positive(
                    &f("diameter"),
                    ctx.need(&f("diameter"), &t.diameter, "member sphere diameter [m]")?,
                    "m",
                )?;
                let w = match (t.width, t.overlap, shape) {
                    (Some(w), _, _) => w,
                    (None, Some(o), NamedShape::Cube8) => {
                        if !(o.is_finite() && o >= 0.0 && o < d) {
                            return Err(ctx.err(f("overlap"), o, format!("must be in [0, {d}) m")));
                        }
                        2.0 * d - o
                    }
                    _ => {
                        return Err(ctx.err(
                            f("width"),
                            "(missing)",
                            "a named clump needs its overall width [m] (cube8: or overlap)",
                        ));
                    }
                };
                let w_max = shape.max_width(d);
                if !(w.is_finite() && w > d && w <= w_max) {
                    return Err(ctx.err(
                        f("width"),
                        w,
                        format!("must be in (diameter, {w_max:.6}] m: wider than one member, and narrow enough that neighbouring members touch"),
                    ));
                }
                let centres = shape.centres(d, w);
                let radii = vec![0.5 * d; centres.len()];
                Template::clump(&t.name, mat, density, &centres, &radii)
            }
        };
        out.push(tpl);
    }
    Ok(out)
}

fn build_walls(ctx: &Ctx, spec: &SceneFile, base_dir: &Path) -> Result<WallSet, SceneError> {
    let mut walls = WallSet::default();
    for (i, w) in spec.walls.iter().enumerate() {
        if spec.walls[..i].iter().any(|o| o.name == w.name)
            || walls.names.iter().any(|n| n == &w.name)
        {
            return Err(ctx.err(
                format!("walls[{i}].name"),
                format!("\"{}\"", w.name),
                "must be unique among walls (including generated NAME-axis / NAME-sides)",
            ));
        }
        let mat = material_id(ctx, &format!("walls[{i}].material"), &w.material, spec)?;
        let shapes = wall_shapes(ctx, spec, i, w, base_dir, &mut walls)?;
        walls.add_wall(&w.name, mat, shapes);
    }
    Ok(walls)
}

fn unit_vec(ctx: &Ctx, field: &str, v: [f64; 3]) -> Result<Vec3, SceneError> {
    let v = ctx.vec(field, v)?;
    let n = v.norm();
    if n > 0.0 {
        Ok(v / n)
    } else {
        Err(ctx.err(
            field,
            format!("{:?}", [v.x, v.y, v.z]),
            "must be a non-zero vector",
        ))
    }
}

fn wall_shapes(
    ctx: &Ctx,
    spec: &SceneFile,
    i: usize,
    w: &WallSpec,
    base_dir: &Path,
    walls: &mut WallSet,
) -> Result<Vec<WallShape>, SceneError> {
    let f = |s: &str| format!("walls[{i}].{s}");
    let mut shapes = Vec::new();
    match w.kind.as_str() {
        "plane" => {
            let point = ctx.vec(
                &f("point"),
                ctx.need(&f("point"), &w.point, "a point on the plane [m]")?,
            )?;
            let normal = unit_vec(
                ctx,
                &f("normal"),
                ctx.need(&f("normal"), &w.normal, "the normal towards the particles")?,
            )?;
            shapes.push(WallShape::Plane { point, normal });
            walls
                .containers
                .push(Container::HalfSpace { point, normal });
        }
        "box" => {
            let lo = ctx.vec(&f("min"), ctx.need(&f("min"), &w.min, "lower corner [m]")?)?;
            let hi = ctx.vec(&f("max"), ctx.need(&f("max"), &w.max, "upper corner [m]")?)?;
            if !(hi.x > lo.x && hi.y > lo.y && hi.z > lo.z) {
                return Err(ctx.err(
                    f("max"),
                    format!("{:?}", [hi.x, hi.y, hi.z]),
                    "must exceed min on every axis",
                ));
            }
            let faces = ["-x", "+x", "-y", "+y", "-z", "+z"];
            for (k, o) in w.open.iter().enumerate() {
                if !faces.contains(&o.as_str()) {
                    return Err(ctx.err(
                        format!("walls[{i}].open[{k}]"),
                        format!("\"{o}\""),
                        format!("must be one of {faces:?}"),
                    ));
                }
            }
            for (k, face) in faces.iter().enumerate() {
                if w.open.iter().any(|o| o == face) {
                    continue;
                }
                let axis = k / 2;
                let mut normal = Vec3::zeros();
                let point = if k % 2 == 0 {
                    normal[axis] = 1.0;
                    lo
                } else {
                    normal[axis] = -1.0;
                    hi
                };
                shapes.push(WallShape::Plane { point, normal });
            }
        }
        "rectangle" => {
            let o = ctx.vec(
                &f("origin"),
                ctx.need(&f("origin"), &w.origin, "a corner [m]")?,
            )?;
            let u = ctx.vec(&f("u"), ctx.need(&f("u"), &w.u, "first edge vector [m]")?)?;
            let v = ctx.vec(&f("v"), ctx.need(&f("v"), &w.v, "second edge vector [m]")?)?;
            if u.cross(&v).norm() <= 1e-12 * u.norm() * v.norm() || u.norm() == 0.0 {
                return Err(ctx.err(
                    f("v"),
                    format!("{:?}", [v.x, v.y, v.z]),
                    "edges u and v must be non-zero and not parallel",
                ));
            }
            shapes.extend(rectangle(o, u, v));
        }
        "profile" => {
            let mode = ctx.need(
                &f("mode"),
                &w.mode,
                "\"revolution\", \"slot\", \"half_slot\" or \"pie_slice\"",
            )?;
            if w.points.len() < 2 {
                return Err(ctx.err(
                    f("points"),
                    format!("{} point(s)", w.points.len()),
                    "a profile needs at least 2 points [[r, z], ...]",
                ));
            }
            if !w.points_left.is_empty() && mode != "slot" {
                return Err(ctx.err(
                    f("points_left"),
                    format!("{} point(s)", w.points_left.len()),
                    "only a profile in mode \"slot\" has a separate left side",
                ));
            }
            if !w.points_left.is_empty() && w.points_left.len() < 2 {
                return Err(ctx.err(
                    f("points_left"),
                    format!("{} point(s)", w.points_left.len()),
                    "a profile side needs at least 2 points [[half_width, z], ...]",
                ));
            }
            for (field, pts) in [("points", &w.points), ("points_left", &w.points_left)] {
                for (k, p) in pts.iter().enumerate() {
                    if !(p[0].is_finite() && p[1].is_finite() && p[0] > 0.0) {
                        return Err(ctx.err(
                            format!("walls[{i}].{field}[{k}]"),
                            format!("{p:?}"),
                            "radius must be > 0 and both finite [m]",
                        ));
                    }
                    if k > 0 && pts[k - 1] == *p {
                        return Err(ctx.err(
                            format!("walls[{i}].{field}[{k}]"),
                            format!("{p:?}"),
                            "repeats the previous point",
                        ));
                    }
                }
            }
            let to_segs = |pts: &[[f64; 2]]| -> Vec<ProfileSegment> {
                pts.windows(2)
                    .map(|s| ProfileSegment {
                        r0: s[0][0],
                        z0: s[0][1],
                        r1: s[1][0],
                        z1: s[1][1],
                    })
                    .collect()
            };
            let segs = to_segs(&w.points);
            let left_points = if w.points_left.is_empty() {
                w.points.clone()
            } else {
                w.points_left.clone()
            };
            let left_segs = to_segs(&left_points);
            let side_material = |what: &str| -> Result<MaterialId, SceneError> {
                let name = w
                    .side_material
                    .clone()
                    .unwrap_or_else(|| w.material.clone());
                material_id(ctx, &f(what), &name, spec)
            };
            walls.containers.push(match mode.as_str() {
                "half_slot" => Container::HalfSlot(w.points.clone()),
                "revolution" | "pie_slice" => Container::Revolution(w.points.clone()),
                _ => Container::Slot {
                    right: w.points.clone(),
                    left: left_points.clone(),
                },
            });
            match mode.as_str() {
                "revolution" => shapes.extend(segs.iter().map(|s| WallShape::Revolution(*s))),
                "slot" => {
                    shapes.extend(segs.iter().map(|s| WallShape::Slot(*s, SlotSide::Right)));
                    shapes.extend(
                        left_segs
                            .iter()
                            .map(|s| WallShape::Slot(*s, SlotSide::Left)),
                    );
                }
                "half_slot" => {
                    shapes.extend(segs.iter().map(|s| WallShape::Slot(*s, SlotSide::Right)));
                    let m = side_material("side_material")?;
                    let axis = WallShape::Plane {
                        point: Vec3::zeros(),
                        normal: Vec3::x(),
                    };
                    walls.add_wall(&format!("{}-axis", w.name), m, [axis]);
                }
                "pie_slice" => {
                    let ang = ctx.in_range(
                        &f("angle_deg"),
                        ctx.need(&f("angle_deg"), &w.angle_deg, "opening angle [deg]")?,
                        0.1,
                        180.0,
                        "degrees",
                    )?;
                    shapes.extend(segs.iter().map(|s| WallShape::Revolution(*s)));
                    let a = 0.5 * ang.to_radians();
                    let m = side_material("side_material")?;
                    let mut sides = vec![
                        WallShape::Plane {
                            point: Vec3::zeros(),
                            normal: Vec3::new(a.sin(), -a.cos(), 0.0),
                        },
                        WallShape::Plane {
                            point: Vec3::zeros(),
                            normal: Vec3::new(a.sin(), a.cos(), 0.0),
                        },
                    ];
                    if let Some(cut) = w.tip_cut {
                        ctx.positive(&f("tip_cut"), cut, "m")?;
                        sides.push(WallShape::Plane {
                            point: Vec3::new(cut, 0.0, 0.0),
                            normal: Vec3::x(),
                        });
                    }
                    walls.add_wall(&format!("{}-sides", w.name), m, sides);
                }
                other => {
                    return Err(ctx.err(
                        f("mode"),
                        format!("\"{other}\""),
                        "must be \"revolution\", \"slot\", \"half_slot\" or \"pie_slice\"",
                    ));
                }
            }
        }
        "stl" => {
            let rel = ctx.need(
                &f("file"),
                &w.file,
                "path of an STL mesh, relative to the scene file",
            )?;
            ctx.positive(&f("scale"), w.scale, "(factor to metres)")?;
            let path = base_dir.join(&rel);
            let tris = crate::walls::stl::read_stl(&path, w.scale).map_err(|e| SceneError::Io {
                file: ctx.file.into(),
                field: f("file"),
                message: e.to_string(),
            })?;
            shapes.extend(
                tris.into_iter()
                    .map(|[a, b, c]| WallShape::Triangle { a, b, c }),
            );
        }
        other => {
            return Err(ctx.err(
                f("kind"),
                format!("\"{other}\""),
                "must be \"plane\", \"box\", \"rectangle\", \"profile\" or \"stl\"",
            ));
        }
    }
    Ok(shapes)
}

fn insert_all(
    ctx: &Ctx,
    spec: &SceneFile,
    templates: &[Template],
    world: &mut World,
    rng: &mut Pcg32,
    base_dir: &Path,
) -> Result<(), SceneError> {
    for (i, ins) in spec.insert.iter().enumerate() {
        let f = |s: &str| format!("insert[{i}].{s}");
        let find = |field: &str, name: &str| {
            templates
                .iter()
                .position(|t| t.name == name)
                .ok_or_else(|| {
                    let names: Vec<&str> = templates.iter().map(|t| t.name.as_str()).collect();
                    ctx.err(
                        field,
                        format!("\"{name}\""),
                        format!("must name a template, one of {names:?}"),
                    )
                })
        };
        let vel = ctx.vec(&f("velocity"), ins.velocity)?;
        match ins.method.as_str() {
            "lattice" | "random" => {
                let t = &templates[find(
                    &f("template"),
                    &ctx.need(&f("template"), &ins.template, "template name")?,
                )?];
                let count = ctx.need(&f("count"), &ins.count, "number of particles")?;
                let lo = ctx.vec(
                    &f("min"),
                    ctx.need(&f("min"), &ins.min, "lower corner of the region [m]")?,
                )?;
                let hi = ctx.vec(
                    &f("max"),
                    ctx.need(&f("max"), &ins.max, "upper corner of the region [m]")?,
                )?;
                let d = 2.0 * t.bounding_radius();
                if !(hi.x - lo.x >= d && hi.y - lo.y >= d && hi.z - lo.z >= d) {
                    return Err(ctx.err(
                        f("max"),
                        format!("{:?}", [hi.x, hi.y, hi.z]),
                        format!(
                            "the region must be at least one particle ({d} m) wide on every axis"
                        ),
                    ));
                }
                let got = if ins.method == "lattice" {
                    insert_lattice(world, t, count, lo, hi, vel, ins.tag, rng, &[])
                } else {
                    insert_random(world, t, count, lo, hi, vel, ins.tag, rng)
                };
                if got.placed < got.requested {
                    return Err(ctx.err(
                        f("count"),
                        count,
                        format!("only {} fit in the region without overlaps; enlarge min/max or lower count", got.placed),
                    ));
                }
            }
            "file" => {
                let rel = ctx.need(
                    &f("file"),
                    &ins.file,
                    "LAMMPS data file (atom style sphere)",
                )?;
                let path = base_dir.join(&rel);
                let text = std::fs::read_to_string(&path).map_err(|e| SceneError::Io {
                    file: ctx.file.into(),
                    field: f("file"),
                    message: format!("{}: {e}", path.display()),
                })?;
                let atoms = read_lammps_data(&text).map_err(|m| SceneError::Io {
                    file: ctx.file.into(),
                    field: f("file"),
                    message: format!("{}: {m}", path.display()),
                })?;
                if ins.templates_by_type.is_empty() {
                    return Err(ctx.err(
                        f("templates_by_type"),
                        "[]",
                        "name the template of each atom type, e.g. [\"sphere\"]",
                    ));
                }
                let by_type: Vec<usize> = ins
                    .templates_by_type
                    .iter()
                    .enumerate()
                    .map(|(k, n)| find(&format!("insert[{i}].templates_by_type[{k}]"), n))
                    .collect::<Result<_, _>>()?;
                for a in atoms {
                    let t = by_type.get(a.atom_type.wrapping_sub(1)).ok_or_else(|| {
                        ctx.err(
                            f("templates_by_type"),
                            format!("{} entries", by_type.len()),
                            format!(
                                "atom {} has type {}; give a template for every type",
                                a.id, a.atom_type
                            ),
                        )
                    })?;
                    let tpl = &templates[*t];
                    let TemplateKind::Sphere { d_min, d_max } = tpl.kind else {
                        return Err(ctx.err(
                            f("templates_by_type"),
                            format!("\"{}\"", tpl.name),
                            "data files place spheres: use a sphere template",
                        ));
                    };
                    // The step, skin, cells and periodic cut come from the
                    // templates, so a file sphere must lie within its range.
                    let tol = 1e-9 * d_max;
                    if !(a.diameter >= d_min - tol && a.diameter <= d_max + tol) {
                        return Err(ctx.err(
                            f("file"),
                            format!("atom {} diameter {}", a.id, a.diameter),
                            format!("must lie in template \"{}\"'s [diameter, diameter_max] = [{d_min}, {d_max}] m", tpl.name),
                        ));
                    }
                    if !(a.density.is_finite() && a.density > 0.0) {
                        return Err(ctx.err(
                            f("file"),
                            format!("atom {} density {}", a.id, a.density),
                            "must be > 0 kg/m^3",
                        ));
                    }
                    let idx = tpl.place(
                        world,
                        a.pos,
                        crate::Quat::identity(),
                        vel,
                        a.diameter,
                        ins.tag,
                    );
                    // The file's own density wins over the template's.
                    let r = 0.5 * a.diameter;
                    world.particles.mass[idx] =
                        a.density * 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
                }
            }
            other => {
                return Err(ctx.err(
                    f("method"),
                    format!("\"{other}\""),
                    "must be \"lattice\", \"random\" or \"file\"",
                ));
            }
        }
    }
    world.mass_balance.initial = world.total_mass();
    Ok(())
}

fn derive_numerics(
    ctx: &Ctx,
    spec: &SceneFile,
    table: &MaterialTable,
    templates: &[Template],
    gravity: Vec3,
) -> Result<Derived, SceneError> {
    let mut t_r = f64::INFINITY;
    let mut t_c = f64::INFINITY;
    // Height over which particles may fall, for the default impact speed.
    let mut zs: Vec<f64> = Vec::new();
    for ins in &spec.insert {
        if let (Some(lo), Some(hi)) = (ins.min, ins.max) {
            zs.push(lo[2]);
            zs.push(hi[2]);
        }
    }
    for w in &spec.walls {
        if let Some(p) = w.point {
            zs.push(p[2]);
        }
        if let (Some(lo), Some(hi)) = (w.min, w.max) {
            zs.push(lo[2]);
            zs.push(hi[2]);
        }
        zs.extend(w.points.iter().map(|p| p[1]));
    }
    let height = if zs.is_empty() {
        0.0
    } else {
        zs.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
            - zs.iter().cloned().fold(f64::INFINITY, f64::min)
    };
    let impact = match spec.run.impact_speed {
        Some(v) => ctx.in_range("run.impact_speed", v, 1e-6, 1e4, "m/s")?,
        None => (2.0 * gravity.norm() * height).sqrt().max(1.0),
    };
    // Which material sets each time scale, for the refusals below.
    let mut t_r_from = MaterialId(0);
    let mut t_c_from = MaterialId(0);
    for t in templates {
        let m = table.material(t.material);
        let t_t = rayleigh_time(t.min_sphere_radius(), m.density, m.shear_modulus, m.poisson);
        if !(t_t >= t_r) {
            t_r_from = t.material;
        }
        t_r = t_r.min(t_t);
    }
    // Pellets shrunk by a drawn cohesive zone are the smallest spheres.
    if let Some(cz) = &spec.cohesive_zone
        && let Some(m) = spec.materials.iter().find(|m| m.name == cz.material)
    {
        for d in cz.diameters.iter().filter(|d| d.is_finite() && **d > 0.0) {
            t_r = t_r.min(rayleigh_time(
                0.5 * d,
                m.density,
                m.shear_modulus,
                m.poisson,
            ));
        }
    }
    // Lightest instances of every pair of templates, and each against the
    // stiffest wall material.
    let lightest = |t: &Template| match &t.kind {
        TemplateKind::Sphere { d_min, .. } => {
            table.material(t.material).density * std::f64::consts::PI / 6.0 * d_min.powi(3)
        }
        TemplateKind::Clump { mass, .. } => *mass,
    };
    let e_nu = |m: MaterialId| {
        let mat = table.material(m);
        (youngs_modulus(mat.shear_modulus, mat.poisson), mat.poisson)
    };
    for (a, ta) in templates.iter().enumerate() {
        for tb in &templates[a..] {
            let ((ea, na), (eb, nb)) = (e_nu(ta.material), e_nu(tb.material));
            let e_star = effective_youngs_modulus(ea, na, eb, nb);
            let (ma, mb) = (lightest(ta), lightest(tb));
            let (ra, rb) = (ta.min_sphere_radius(), tb.min_sphere_radius());
            let t_p = hertz_contact_time(ma * mb / (ma + mb), ra * rb / (ra + rb), e_star, impact);
            if !(t_p >= t_c) {
                t_c_from = ta.material;
            }
            t_c = t_c.min(t_p);
        }
        for w in &spec.walls {
            if let Some(k) = spec.materials.iter().position(|m| m.name == w.material) {
                let ((ea, na), (ew, nw)) = (e_nu(ta.material), e_nu(MaterialId(k as u16)));
                let e_star = effective_youngs_modulus(ea, na, ew, nw);
                let t_w = hertz_contact_time(lightest(ta), ta.min_sphere_radius(), e_star, impact);
                if !(t_w >= t_c) {
                    t_c_from = ta.material;
                }
                t_c = t_c.min(t_w);
            }
        }
    }
    // NOTE: extreme but finite material figures (density 1e-308, a modulus
    // of 1e308) give time scales that underflow to 0 or overflow to inf;
    // every comparison below would pass them, so they are refused here,
    // naming the material that sets them.
    for (what, t, from) in [
        ("Rayleigh time", t_r, t_r_from),
        ("Hertz contact time", t_c, t_c_from),
    ] {
        if !(t.is_normal() && t > 0.0) {
            let k = usize::from(from.0);
            let m = table.material(from);
            return Err(ctx.err(
                format!("materials[{k}]"),
                format!(
                    "\"{}\" (density {:e} kg/m^3, shear_modulus {:e} Pa)",
                    m.name, m.density, m.shear_modulus
                ),
                format!(
                    "its {what} comes out as {t:e} s, not a usable time scale: \
                     give a density and shear modulus whose ratio and size are those of a solid \
                     (e.g. density 100-20000 kg/m^3, shear_modulus 1e5-1e12 Pa)"
                ),
            ));
        }
    }
    let dt = match spec.run.dt {
        Some(dt) => ctx.positive("run.dt", dt, "s")?,
        None => {
            let frac = ctx.in_range(
                "run.dt_fraction",
                spec.run.dt_fraction,
                1e-4,
                MAX_DT_OVER_RAYLEIGH,
                "fraction of the Rayleigh time",
            )?;
            (frac * t_r).min(t_c / 20.0)
        }
    };
    if !dt.is_normal() {
        return Err(ctx.err(
            "run.dt",
            format!("{dt:e}"),
            format!(
                "the step must be a normal positive number of seconds (t_R = {t_r:e} s, t_c = {t_c:e} s)"
            ),
        ));
    }
    let mut warnings = Vec::new();
    if dt > MAX_DT_OVER_RAYLEIGH * t_r || dt > t_c / MIN_STEPS_PER_CONTACT {
        return Err(ctx.err(
            "run.dt",
            format!("{dt:e}"),
            format!(
                "above the stable limit: the step must be <= {MAX_DT_OVER_RAYLEIGH} x Rayleigh time ({:.3e} s) and <= Hertz contact time / {MIN_STEPS_PER_CONTACT} ({:.3e} s at impact speed {impact:.2} m/s); this step is {:.3} x Rayleigh and resolves an impact in {:.1} steps",
                MAX_DT_OVER_RAYLEIGH * t_r,
                t_c / MIN_STEPS_PER_CONTACT,
                dt / t_r,
                t_c / dt
            ),
        ));
    }
    if dt > 0.3 * t_r {
        warnings.push(format!(
            "the step is {:.2} x the Rayleigh time (0.1-0.3 is usual)",
            dt / t_r
        ));
    }
    let min_d = 2.0
        * templates
            .iter()
            .map(Template::min_sphere_radius)
            .fold(f64::INFINITY, f64::min);
    let skin = match spec.run.skin {
        Some(s) => ctx.positive("run.skin", s, "m")?,
        None => 0.2 * min_d,
    };
    let (steps, end_time) = match (spec.run.steps, spec.run.end_time) {
        (Some(_), Some(_)) => {
            return Err(ctx.err(
                "run.steps",
                "(both given)",
                "give either run.steps or run.end_time, not both",
            ));
        }
        (Some(n), None) => {
            if n > MAX_STEPS {
                return Err(ctx.err(
                    "run.steps",
                    n,
                    format!("at most {MAX_STEPS:e} steps (dt = {dt:.4e} s)"),
                ));
            }
            (n, n as f64 * dt)
        }
        (None, Some(t)) => {
            ctx.positive("run.end_time", t, "s")?;
            // NOTE: compared as a float: `as u64` would saturate.
            let n = (t / dt).ceil();
            if !(n <= MAX_STEPS as f64) {
                // t / dt may overflow to inf: its size from the logarithms.
                let exp = t.log10() - dt.log10();
                return Err(ctx.err(
                    "run.end_time",
                    format!("{t:e}"),
                    format!(
                        "{:.2}e{} steps of dt = {dt:.4e} s; at most {MAX_STEPS:e} steps are accepted: \
                         an end time <= {:.4e} s at this step",
                        10f64.powf(exp.fract()),
                        exp.trunc(),
                        MAX_STEPS as f64 * dt
                    ),
                ));
            }
            let n = (n as u64).max(1);
            (n, n as f64 * dt)
        }
        (None, None) => {
            return Err(ctx.err(
                "run.end_time",
                "(missing)",
                "give run.end_time [s] or run.steps",
            ));
        }
    };
    // An average that starts at or after the end leaves every time-averaged
    // observable empty: worth saying before hours of running.
    let late_average = |field: &str, from: f64, what: &str| {
        format!(
            "{field} = {from} s is at or after the run's end ({end_time:.6} s): {what} will stay empty; average from a time before the end"
        )
    };
    if let Some(o) = &spec.observe
        && o.average_from >= end_time
    {
        warnings.push(late_average(
            "observe.average_from",
            o.average_from,
            "the time-averaged observables (descent profiles, deadman, layers' ore share, forces)",
        ));
    }
    if let Some(g) = &spec.gas
        && g.observe.average_from >= end_time
    {
        warnings.push(late_average(
            "gas.observe.average_from",
            g.observe.average_from,
            "the time-averaged gas observables (profiles, centre share, pressure drops)",
        ));
    }
    if !(spec.output.series_every.is_finite() && spec.output.series_every >= 0.0) {
        return Err(ctx.err(
            "output.series_every",
            spec.output.series_every,
            "must be >= 0 s",
        ));
    }
    if !(spec.output.particles_every.is_finite() && spec.output.particles_every >= 0.0) {
        return Err(ctx.err(
            "output.particles_every",
            spec.output.particles_every,
            "must be >= 0 s",
        ));
    }
    Ok(Derived {
        rayleigh_time: t_r,
        contact_time: t_c,
        impact_speed: impact,
        dt,
        dt_over_rayleigh: dt / t_r,
        steps_per_contact: t_c / dt,
        skin,
        steps,
        end_time,
        particles: 0,
        spheres: 0,
        memory_bytes: 0,
        memory_estimate_bytes: 0,
        memory_limit_bytes: 0,
        memory_limit_source: String::new(),
        effects: Vec::new(),
        warnings,
    })
}

fn build_sinks(ctx: &Ctx, spec: &SceneFile, dt: f64) -> Result<SinkEffect, SceneError> {
    let mut sinks = Vec::new();
    let mut every = u64::MAX;
    for (i, k) in spec.sinks.iter().enumerate() {
        let f = |s: &str| format!("sinks[{i}].{s}");
        let region = match k.kind.as_str() {
            "box" => {
                let lo = ctx.vec(&f("min"), ctx.need(&f("min"), &k.min, "lower corner [m]")?)?;
                let hi = ctx.vec(&f("max"), ctx.need(&f("max"), &k.max, "upper corner [m]")?)?;
                if !(hi.x > lo.x && hi.y > lo.y && hi.z > lo.z) {
                    return Err(ctx.err(
                        f("max"),
                        format!("{:?}", [hi.x, hi.y, hi.z]),
                        "must exceed min on every axis",
                    ));
                }
                SinkRegion::Box { min: lo, max: hi }
            }
            "ring" => {
                let r_in = ctx.need(&f("r_in"), &k.r_in, "inner radius [m]")?;
                let r_out = ctx.need(&f("r_out"), &k.r_out, "outer radius [m]")?;
                let z_min = ctx.need(&f("z_min"), &k.z_min, "bottom [m]")?;
                let z_max = ctx.need(&f("z_max"), &k.z_max, "top [m]")?;
                if !(r_in.is_finite() && r_in >= 0.0 && r_out > r_in) {
                    return Err(ctx.err(
                        f("r_out"),
                        r_out,
                        format!("must exceed r_in = {r_in} >= 0 m"),
                    ));
                }
                if !(z_min.is_finite() && z_max > z_min) {
                    return Err(ctx.err(
                        f("z_max"),
                        z_max,
                        format!("must exceed z_min = {z_min} m"),
                    ));
                }
                SinkRegion::Ring {
                    r_in,
                    r_out,
                    z_min,
                    z_max,
                }
            }
            other => {
                return Err(ctx.err(
                    f("kind"),
                    format!("\"{other}\""),
                    "must be \"box\" or \"ring\"",
                ));
            }
        };
        let materials = k
            .materials
            .iter()
            .enumerate()
            .map(|(m, n)| material_id(ctx, &format!("sinks[{i}].materials[{m}]"), n, spec))
            .collect::<Result<Vec<_>, _>>()?;
        let rate = match k.rate {
            Some(r) => Some(ctx.positive(&f("rate"), r, "m^3/s")?),
            None => None,
        };
        let reason = match k.reason.as_str() {
            "outlet" => RemovalReason::Outlet,
            "raceway" => RemovalReason::Raceway,
            "cohesive_zone" => RemovalReason::CohesiveZone,
            "out_of_domain" => RemovalReason::OutOfDomain,
            other => {
                return Err(ctx.err(
                    f("reason"),
                    format!("\"{other}\""),
                    "must be \"outlet\", \"raceway\", \"cohesive_zone\" or \"out_of_domain\"",
                ));
            }
        };
        let e = ctx.positive(&f("every"), k.every, "s")?;
        every = every.min(((e / dt).round() as u64).max(1));
        if !(k.start.is_finite() && k.start >= 0.0) {
            return Err(ctx.err(f("start"), k.start, "must be a time >= 0 [s]"));
        }
        if let Some(stop) = k.stop
            && !(stop.is_finite() && stop > k.start)
        {
            return Err(ctx.err(
                f("stop"),
                stop,
                format!("must be a time after start = {} s [s]", k.start),
            ));
        }
        sinks.push(Sink {
            name: k.name.clone(),
            region,
            materials,
            rate,
            reason,
            start: k.start,
            stop: k.stop,
        });
    }
    Ok(SinkEffect::new(sinks, every))
}

fn build_charging(
    ctx: &Ctx,
    spec: &SceneFile,
    c: &super::ChargingSpec,
    templates: &[Template],
    dt: f64,
) -> Result<ChargingEffect, SceneError> {
    let f = |s: &str| format!("charging.{s}");
    if !c.stock_level.is_finite() {
        return Err(ctx.err(
            f("stock_level"),
            c.stock_level,
            "must be a finite height [m]",
        ));
    }
    if !(c.release_z.is_finite() && c.release_z >= c.stock_level) {
        return Err(ctx.err(
            f("release_z"),
            c.release_z,
            format!("must be >= stock_level ({} m)", c.stock_level),
        ));
    }
    let geometry = match c.geometry.as_str() {
        "slot" => {
            let [y0, y1] = match (c.y, spec.periodic.y) {
                (Some(y), _) | (None, Some(y)) => y,
                (None, None) => {
                    return Err(ctx.err(
                        f("y"),
                        "(missing)",
                        "give the slot's depth range [y0, y1] (or make y periodic)",
                    ));
                }
            };
            if !(y1 > y0) {
                return Err(ctx.err(
                    f("y"),
                    format!("[{y0}, {y1}]"),
                    "must be [y0, y1] with y0 < y1 [m]",
                ));
            }
            ChargeGeometry::Slot {
                y0,
                y1,
                mirror: c.mirror,
            }
        }
        "ring" => ChargeGeometry::Ring,
        other => {
            return Err(ctx.err(
                f("geometry"),
                format!("\"{other}\""),
                "must be \"slot\" or \"ring\"",
            ));
        }
    };
    if c.layers.is_empty() {
        return Err(ctx.err(
            f("layers"),
            "[]",
            "needs at least one [[charging.layers]] entry",
        ));
    }
    if c.fill_layers >= c.layers.len() {
        return Err(ctx.err(
            f("fill_layers"),
            c.fill_layers,
            format!(
                "must be smaller than the number of [[charging.layers]] entries ({}): at least one layer must repeat after the fill",
                c.layers.len()
            ),
        ));
    }
    let mut layers = Vec::new();
    let mut r_hi: f64 = 0.0;
    for (k, l) in c.layers.iter().enumerate() {
        let t = templates
            .iter()
            .find(|t| t.name == l.template)
            .ok_or_else(|| {
                let names: Vec<&str> = templates.iter().map(|t| t.name.as_str()).collect();
                ctx.err(
                    format!("charging.layers[{k}].template"),
                    format!("\"{}\"", l.template),
                    format!("must name a template, one of {names:?}"),
                )
            })?;
        if l.zones.is_empty() {
            return Err(ctx.err(
                format!("charging.layers[{k}].zones"),
                "[]",
                "needs at least one zone {{ r_min, r_max, count }}",
            ));
        }
        let mut zones = Vec::new();
        for (z, zone) in l.zones.iter().enumerate() {
            let fz = |s: &str| format!("charging.layers[{k}].zones[{z}].{s}");
            if !(zone.r_min.is_finite() && zone.r_min >= 0.0) {
                return Err(ctx.err(fz("r_min"), zone.r_min, "must be >= 0 m"));
            }
            if !(zone.r_max - zone.r_min >= 2.0 * t.bounding_radius()) {
                return Err(ctx.err(
                    fz("r_max"),
                    zone.r_max,
                    format!(
                        "must exceed r_min by at least one particle ({} m)",
                        2.0 * t.bounding_radius()
                    ),
                ));
            }
            r_hi = r_hi.max(zone.r_max);
            zones.push(ChargeZone {
                r_min: zone.r_min,
                r_max: zone.r_max,
                count: zone.count,
            });
        }
        layers.push(ChargeLayer {
            template: t.clone(),
            zones,
        });
    }
    let probe = match c.probe {
        Some([a, b]) if a.is_finite() && b > a && a >= 0.0 => (a, b),
        Some(p) => {
            return Err(ctx.err(
                f("probe"),
                format!("{p:?}"),
                "must be [r0, r1] with 0 <= r0 < r1 [m]",
            ));
        }
        None => (0.0, r_hi),
    };
    let every = ((ctx.positive(&f("every"), c.every, "s")? / dt).round() as u64).max(1);
    let mut charging = ChargingEffect::new(
        layers,
        geometry,
        c.stock_level,
        c.release_z,
        ctx.vec(&f("velocity"), c.velocity)?,
        probe,
        every,
        c.max_layers,
        c.first_tag,
        spec.scene.seed,
    );
    charging.fill_layers = c.fill_layers;
    Ok(charging)
}

fn build_cohesive(
    ctx: &Ctx,
    spec: &SceneFile,
    c: &super::CohesiveZoneSpec,
    dt: f64,
) -> Result<CohesiveZoneEffect, SceneError> {
    let f = |s: &str| format!("cohesive_zone.{s}");
    let material = material_id(ctx, &f("material"), &c.material, spec)?;
    if c.lines.is_empty() {
        return Err(ctx.err(
            f("lines"),
            "[]",
            "needs at least one line (the last removes)",
        ));
    }
    if c.diameters.len() + 1 != c.lines.len() {
        return Err(ctx.err(
            f("diameters"),
            format!("{} value(s)", c.diameters.len()),
            format!(
                "needs one diameter per line but the last: {} for {} lines",
                c.lines.len() - 1,
                c.lines.len()
            ),
        ));
    }
    for (k, line) in c.lines.iter().enumerate() {
        if line.is_empty() {
            return Err(ctx.err(
                format!("cohesive_zone.lines[{k}]"),
                "[]",
                "needs (r, z) points",
            ));
        }
        for (j, p) in line.iter().enumerate() {
            if !(p[0].is_finite() && p[1].is_finite() && p[0] >= 0.0)
                || (j > 0 && p[0] < line[j - 1][0])
            {
                return Err(ctx.err(
                    format!("cohesive_zone.lines[{k}][{j}]"),
                    format!("{p:?}"),
                    "points need r >= 0, finite, r not decreasing [m]",
                ));
            }
        }
    }
    let mut prev = f64::INFINITY;
    let mut radii = Vec::new();
    for (k, d) in c.diameters.iter().enumerate() {
        let d = ctx.positive(&format!("cohesive_zone.diameters[{k}]"), *d, "m")?;
        if d >= prev {
            return Err(ctx.err(
                format!("cohesive_zone.diameters[{k}]"),
                d,
                format!("must be smaller than the previous ({prev} m)"),
            ));
        }
        prev = d;
        radii.push(0.5 * d);
    }
    let radial = match c.radial.as_str() {
        "abs_x" => RadialCoordinate::AbsX,
        "cylindrical" => RadialCoordinate::Cylindrical,
        other => {
            return Err(ctx.err(
                f("radial"),
                format!("\"{other}\""),
                "must be \"abs_x\" or \"cylindrical\"",
            ));
        }
    };
    let every = ((ctx.positive(&f("every"), c.every, "s")? / dt).round() as u64).max(1);
    Ok(CohesiveZoneEffect::new(
        material,
        c.lines.clone(),
        radii,
        radial,
        every,
    ))
}

fn build_observe(
    ctx: &Ctx,
    spec: &SceneFile,
    o: &super::ObserveSpec,
    dt: f64,
    owned: usize,
    wall_names: Vec<String>,
) -> Result<ObserveEffect, SceneError> {
    let f = |s: &str| format!("observe.{s}");
    let radial = match o.radial.as_str() {
        "abs_x" => RadialCoordinate::AbsX,
        "cylindrical" => RadialCoordinate::Cylindrical,
        other => {
            return Err(ctx.err(
                f("radial"),
                format!("\"{other}\""),
                "must be \"abs_x\" or \"cylindrical\"",
            ));
        }
    };
    ctx.positive(&f("r_max"), o.r_max, "m")?;
    if !(o.r_min >= 0.0 && o.r_min < o.r_max) {
        return Err(ctx.err(
            f("r_min"),
            o.r_min,
            format!("must lie in [0, r_max = {} m) [m]", o.r_max),
        ));
    }
    if !(o.z_min.is_finite() && o.z_max > o.z_min) {
        return Err(ctx.err(
            f("z_max"),
            o.z_max,
            format!("must exceed z_min = {} m", o.z_min),
        ));
    }
    if o.nr == 0 || o.nz == 0 || o.nr * o.nz > 1_000_000 {
        return Err(ctx.err(
            f("nr"),
            format!("{} x {}", o.nr, o.nz),
            "grid cells nr, nz must be >= 1 with nr * nz <= 1e6",
        ));
    }
    if !(o.shaft[0].is_finite() && o.shaft[1] > o.shaft[0]) {
        return Err(ctx.err(
            f("shaft"),
            format!("{:?}", o.shaft),
            "must be [z0, z1] with z0 < z1 [m]",
        ));
    }
    ctx.in_range(
        &f("deadman_fraction"),
        o.deadman_fraction,
        0.0,
        1.0,
        "fraction of the shaft mean descent speed",
    )?;
    ctx.positive(&f("band"), o.band, "m")?;
    let ore = match &o.ore {
        Some(n) => Some(material_id(ctx, &f("ore"), n, spec)?),
        None => None,
    };
    let every = ((ctx.positive(&f("every"), o.every, "s")? / dt).round() as u64).max(1);
    let depth = spec.periodic.y.map_or(0.0, |[a, b]| b - a);
    let hearth = match o.hearth {
        Some([a, b]) if a.is_finite() && b > a => Some((a, b)),
        Some(h) => {
            return Err(ctx.err(
                f("hearth"),
                format!("{h:?}"),
                "must be [z0, z1] with z0 < z1 [m]",
            ));
        }
        None => None,
    };
    let wall_sides = if spec
        .walls
        .iter()
        .any(|w| w.kind == "profile" && w.mode.as_deref() == Some("half_slot"))
    {
        1.0
    } else {
        2.0
    };
    Ok(ObserveEffect::new(
        ObserveSettings {
            radial,
            r_min: o.r_min,
            r_max: o.r_max,
            z_min: o.z_min,
            z_max: o.z_max,
            nr: o.nr,
            nz: o.nz,
            profile_heights: o.profile_heights.clone(),
            band: o.band,
            shaft: (o.shaft[0], o.shaft[1]),
            deadman_fraction: o.deadman_fraction,
            ore,
            average_from: o.average_from,
            every,
            depth,
            hearth,
            wall_sides,
        },
        spec.materials.len(),
        owned,
        wall_names,
    ))
}

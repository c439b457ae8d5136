//! Scene description: what a TOML scene file says, before validation.
//!
//! Owns: the serde structures of a scene (materials, interactions, particle
//! templates, walls, periodic axes, insertion, run control, output) and
//! parsing with errors that name the file and place. Must not: hold runtime
//! state; `build` turns a validated scene into a `Simulation`.
//!
//! Every field is documented in `docs/scene-reference.md`.

pub mod build;
pub mod error;
pub mod insert;
pub mod shapes;

pub mod overrides;

pub use build::{
    BuiltScene, Derived, FALLBACK_MEMORY_LIMIT, MAX_STEPS, MAX_THREADS_PER_CORE, build_scene,
    build_scene_within, derive, format_bytes, max_threads, memory_limit, physical_memory,
    threads_refusal,
};
pub use error::SceneError;

use serde::Deserialize;

/// A whole scene file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    pub scene: SceneMeta,
    pub run: RunSpec,
    #[serde(default)]
    pub contact: ContactSpec,
    /// [m/s^2]
    #[serde(default = "default_gravity")]
    pub gravity: [f64; 3],
    pub materials: Vec<MaterialSpec>,
    pub interactions: Vec<InteractionSpec>,
    pub templates: Vec<TemplateSpec>,
    #[serde(default)]
    pub walls: Vec<WallSpec>,
    #[serde(default)]
    pub periodic: PeriodicSpec,
    #[serde(default)]
    pub insert: Vec<InsertSpec>,
    #[serde(default)]
    pub sinks: Vec<SinkSpec>,
    pub charging: Option<ChargingSpec>,
    pub cohesive_zone: Option<CohesiveZoneSpec>,
    pub observe: Option<ObserveSpec>,
    /// Gas through the burden (effect `gas`).
    pub gas: Option<crate::gas::GasSpec>,
    #[serde(default)]
    pub output: OutputSpec,
}

/// Layers charged on the stock line.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChargingSpec {
    /// Charge the next layer when the stock line falls below this [m].
    pub stock_level: f64,
    /// Layers are released from this height up [m].
    pub release_z: f64,
    /// "slot" (zones are x bands) or "ring" (annuli about the z axis).
    #[serde(default = "default_charge_geometry")]
    pub geometry: String,
    /// slot: depth range [m]; default the periodic y range.
    pub y: Option<[f64; 2]>,
    /// slot: mirror every zone to -x (a full-width slot).
    #[serde(default = "yes")]
    pub mirror: bool,
    /// Release velocity [m/s].
    #[serde(default)]
    pub velocity: [f64; 3],
    /// Radial range where the stock line is measured [m]; default all zones.
    pub probe: Option<[f64; 2]>,
    /// Check interval [s].
    #[serde(default = "default_charge_every")]
    pub every: f64,
    /// Stop after this many layers (0: never).
    #[serde(default)]
    pub max_layers: u64,
    /// Tag of the first charged layer; each further layer adds one.
    #[serde(default = "default_first_tag")]
    pub first_tag: u32,
    /// The first this many `layers` are charged once each, in order, before
    /// the rest repeat (an initial fill).
    #[serde(default)]
    pub fill_layers: usize,
    /// The fill layers, then the cycle of layers, repeated.
    pub layers: Vec<ChargeLayerSpec>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChargeLayerSpec {
    pub template: String,
    pub zones: Vec<ChargeZoneSpec>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChargeZoneSpec {
    pub r_min: f64,
    pub r_max: f64,
    pub count: usize,
}

fn default_charge_geometry() -> String {
    "slot".into()
}
fn yes() -> bool {
    true
}
fn default_charge_every() -> f64 {
    0.02
}
fn default_first_tag() -> u32 {
    100
}

/// A drawn cohesive zone: shrink lines from the top of the zone down.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CohesiveZoneSpec {
    /// Material that shrinks (pellets).
    pub material: String,
    /// Polylines of (radius, z) points, r increasing, ordered top to bottom [m].
    pub lines: Vec<Vec<[f64; 2]>>,
    /// Diameter after each line but the last (which removes) [m].
    pub diameters: Vec<f64>,
    /// "abs_x" (slots) or "cylindrical".
    #[serde(default = "default_radial")]
    pub radial: String,
    /// Check interval [s].
    #[serde(default = "default_sink_every")]
    pub every: f64,
}

fn default_radial() -> String {
    "abs_x".into()
}

/// Burden-flow observables on a (radius, z) grid.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObserveSpec {
    /// "abs_x" (slots) or "cylindrical".
    #[serde(default = "default_radial")]
    pub radial: String,
    /// Grid extent: radius r_min..r_max and z_min..z_max [m], and cells.
    /// `r_min` (default 0) starts the radial bins off the axis, for a slice
    /// whose tip is cut away.
    #[serde(default)]
    pub r_min: f64,
    pub r_max: f64,
    pub z_min: f64,
    pub z_max: f64,
    #[serde(default = "default_nr")]
    pub nr: usize,
    #[serde(default = "default_nz")]
    pub nz: usize,
    /// Heights of descent-velocity profiles [m].
    #[serde(default)]
    pub profile_heights: Vec<f64>,
    /// Half-height of the band around each profile height [m].
    #[serde(default = "default_band")]
    pub band: f64,
    /// Shaft band [z0, z1]: reference descent speed and ore share [m].
    pub shaft: [f64; 2],
    /// Deadman: slower than this fraction of the shaft mean descent.
    #[serde(default = "default_deadman")]
    pub deadman_fraction: f64,
    /// Ore material name, for the ore share by radius.
    pub ore: Option<String>,
    /// Start of the averaging window [s].
    #[serde(default)]
    pub average_from: f64,
    /// Sampling interval [s].
    #[serde(default = "default_observe_every")]
    pub every: f64,
    /// Hearth band [z0, z1] for the mean compressive force [m].
    pub hearth: Option<[f64; 2]>,
}

fn default_nr() -> usize {
    10
}
fn default_nz() -> usize {
    40
}
fn default_band() -> f64 {
    0.05
}
fn default_deadman() -> f64 {
    0.2
}
fn default_observe_every() -> f64 {
    0.02
}

/// A region that removes particles: an outlet (everything that enters) or a
/// raceway (a material at a set volumetric rate).
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SinkSpec {
    pub name: String,
    /// "box" or "ring" (annulus about the z axis).
    pub kind: String,
    /// box: corners [m].
    pub min: Option<[f64; 3]>,
    pub max: Option<[f64; 3]>,
    /// ring: radii and heights [m].
    pub r_in: Option<f64>,
    pub r_out: Option<f64>,
    pub z_min: Option<f64>,
    pub z_max: Option<f64>,
    /// Only these materials (empty: all).
    #[serde(default)]
    pub materials: Vec<String>,
    /// Volumetric removal rate [m^3/s]; omitted: remove all that enter.
    pub rate: Option<f64>,
    /// "outlet", "raceway", "cohesive_zone" or "out_of_domain" (mass balance).
    #[serde(default = "default_reason")]
    pub reason: String,
    /// Check interval [s].
    #[serde(default = "default_sink_every")]
    pub every: f64,
    /// The sink acts from this time on (e.g. outlets opened after a fill) [s].
    #[serde(default)]
    pub start: f64,
    /// The sink stops acting at this time; omitted: it acts to the end [s].
    pub stop: Option<f64>,
}

fn default_reason() -> String {
    "outlet".into()
}
fn default_sink_every() -> f64 {
    0.005
}

fn default_gravity() -> [f64; 3] {
    [0.0, 0.0, -9.81]
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneMeta {
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// Seed of every random choice (insertion, size distributions).
    #[serde(default = "one")]
    pub seed: u64,
}

fn one() -> u64 {
    1
}

/// Run control and numerics.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSpec {
    /// Simulated time to reach [s].
    pub end_time: Option<f64>,
    /// Or a number of steps.
    pub steps: Option<u64>,
    /// Time step [s]; default `dt_fraction` of the Rayleigh time.
    pub dt: Option<f64>,
    /// Step as a fraction of the smallest Rayleigh time when `dt` is not given.
    #[serde(default = "default_dt_fraction")]
    pub dt_fraction: f64,
    /// Largest normal impact speed expected [m/s]; bounds the step by the
    /// Hertz contact time. Default: free fall over the scene's height.
    pub impact_speed: Option<f64>,
    /// Verlet skin [m]; default 0.2 of the smallest sphere diameter.
    pub skin: Option<f64>,
    /// Worker threads (0: all cores).
    #[serde(default)]
    pub threads: usize,
    /// A speed above this stops the run as an anomaly [m/s]; default 50.
    pub max_speed: Option<f64>,
    /// Reorder spheres along a Morton curve every this many list rebuilds.
    #[serde(default = "default_sort_every")]
    pub sort_every: u64,
}

fn default_dt_fraction() -> f64 {
    0.2
}
fn default_sort_every() -> u64 {
    20
}

/// Contact sub-models.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ContactSpec {
    /// "none", "constant_torque" (EDEM standard) or "epsd" (Ai et al. type C).
    #[serde(default = "default_rolling")]
    pub rolling: String,
    /// Damping ratio of the EPSD rolling dashpot.
    #[serde(default = "default_rolling_damping")]
    pub rolling_damping: f64,
    /// "none" (damped force may pull; exact restitution) or "non_attractive".
    #[serde(default = "default_limit")]
    pub normal_force_limit: String,
}

impl Default for ContactSpec {
    fn default() -> Self {
        ContactSpec {
            rolling: default_rolling(),
            rolling_damping: default_rolling_damping(),
            normal_force_limit: default_limit(),
        }
    }
}

fn default_rolling() -> String {
    "epsd".into()
}
fn default_rolling_damping() -> f64 {
    0.3
}
fn default_limit() -> String {
    "none".into()
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    pub name: String,
    /// [kg/m^3]
    pub density: f64,
    /// [Pa]
    pub shear_modulus: f64,
    pub poisson: f64,
}

/// Coefficients between two materials; `between = ["*", "*"]` is the
/// default for pairs not listed.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InteractionSpec {
    pub between: [String; 2],
    pub restitution: f64,
    pub static_friction: f64,
    #[serde(default)]
    pub rolling_friction: f64,
}

/// A particle template: a sphere with a size distribution, or a rigid clump.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TemplateSpec {
    pub name: String,
    pub material: String,
    /// "sphere", "cube8", "bipyramid6", "pyramid4", "elongated3" or "clump".
    #[serde(default = "default_shape")]
    pub shape: String,
    /// Sphere diameter, or member sphere diameter of a named clump [m].
    pub diameter: Option<f64>,
    /// Upper end of a uniform diameter distribution (spheres) [m].
    pub diameter_max: Option<f64>,
    /// Overall width of a named clump (largest extent along its axes) [m].
    pub width: Option<f64>,
    /// Overlap of neighbouring members of `cube8` [m] (alternative to width).
    pub overlap: Option<f64>,
    /// Members of a `clump`: `[x, y, z, diameter]` in metres.
    #[serde(default)]
    pub spheres: Vec<[f64; 4]>,
}

fn default_shape() -> String {
    "sphere".into()
}

/// A wall.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallSpec {
    pub name: String,
    pub material: String,
    /// "plane", "box", "rectangle", "profile" or "stl".
    pub kind: String,
    /// plane: a point on it [m].
    pub point: Option<[f64; 3]>,
    /// plane: unit normal towards the particles.
    pub normal: Option<[f64; 3]>,
    /// box: corners [m].
    pub min: Option<[f64; 3]>,
    pub max: Option<[f64; 3]>,
    /// box: faces left open, from "-x", "+x", "-y", "+y", "-z", "+z".
    #[serde(default)]
    pub open: Vec<String>,
    /// rectangle: a corner and two edges [m].
    pub origin: Option<[f64; 3]>,
    pub u: Option<[f64; 3]>,
    pub v: Option<[f64; 3]>,
    /// profile: "revolution", "slot", "half_slot" or "pie_slice".
    pub mode: Option<String>,
    /// profile: polyline of (radius or half-width, z) from bottom to top [m].
    #[serde(default)]
    pub points: Vec<[f64; 2]>,
    /// slot: the -x side's half-widths when it differs from `points`
    /// (accretions, wear) [m].
    #[serde(default)]
    pub points_left: Vec<[f64; 2]>,
    /// pie_slice: opening angle [deg].
    pub angle_deg: Option<f64>,
    /// half_slot / pie_slice: material of the axis wall or the side planes.
    pub side_material: Option<String>,
    /// pie_slice: the tip at the axis is cut by a plane at this radius [m].
    pub tip_cut: Option<f64>,
    /// stl: mesh file (relative to the scene file) and scale to metres.
    pub file: Option<String>,
    #[serde(default = "unit")]
    pub scale: f64,
}

fn unit() -> f64 {
    1.0
}

/// Periodic axes: `y = [lo, hi]` makes y periodic over that range [m].
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PeriodicSpec {
    pub x: Option<[f64; 2]>,
    pub y: Option<[f64; 2]>,
    pub z: Option<[f64; 2]>,
}

/// Initial filling.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InsertSpec {
    pub template: Option<String>,
    /// "lattice" (jittered cubic lattice), "random" (random sequential
    /// addition without overlaps) or "file" (LAMMPS data: id type diameter
    /// density x y z).
    pub method: String,
    /// Particles to insert (lattice, random).
    pub count: Option<usize>,
    /// Box to fill [m].
    pub min: Option<[f64; 3]>,
    pub max: Option<[f64; 3]>,
    /// Initial velocity [m/s].
    #[serde(default)]
    pub velocity: [f64; 3],
    #[serde(default)]
    pub tag: u32,
    /// file: path relative to the scene file.
    pub file: Option<String>,
    /// file: template per LAMMPS atom type, in type order.
    #[serde(default)]
    pub templates_by_type: Vec<String>,
}

/// Output control.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Interval of time-series rows [s].
    #[serde(default = "default_series")]
    pub series_every: f64,
    /// Interval of particle frames (.vtp) [s]; 0 writes only the last.
    #[serde(default)]
    pub particles_every: f64,
    /// Checkpoint every this many steps (0: only at the end).
    #[serde(default = "default_checkpoint")]
    pub checkpoint_every: u64,
    /// Draw PNG pictures (`hoogoven run`'s pictures, the gas pictures);
    /// `false` writes the data files only. A picture that cannot be drawn
    /// is a warning, never the end of a run.
    #[serde(default = "default_pictures")]
    pub pictures: bool,
}

impl Default for OutputSpec {
    fn default() -> Self {
        OutputSpec {
            series_every: default_series(),
            particles_every: 0.0,
            checkpoint_every: default_checkpoint(),
            pictures: default_pictures(),
        }
    }
}

fn default_pictures() -> bool {
    true
}

fn default_series() -> f64 {
    0.01
}
fn default_checkpoint() -> u64 {
    10_000
}

/// Parses scene text; `file` names it in errors.
pub fn parse_scene(text: &str, file: &str) -> Result<SceneFile, SceneError> {
    let de = toml::Deserializer::parse(text).map_err(|e| SceneError::parse(file, text, &e))?;
    serde_path_to_error::deserialize(de).map_err(|e| {
        let path = e.path().to_string();
        let mut err = SceneError::parse(file, text, e.inner());
        // The field's path in the scene ("contact.rolling",
        // "materials[0].density"), where serde knows it.
        if let SceneError::Parse { message, .. } = &mut err
            && path != "."
            && !path.is_empty()
        {
            *message = format!("{path}: {message}");
        }
        err
    })
}

/// Stable hash of the scene text (FNV-1a 64), shown in summaries and checked
/// by checkpoints.
pub fn scene_hash(text: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

//! `hoogoven render`: PNG pictures of the frames a run saved, one per frame
//! (or every n-th), as OUT/pictures/<colour>-NNNNNNNN.png (NNNNNNNN the
//! step of the frame), so a sequence over time can be paged through or
//! turned into a film.
//!
//! Owns: choosing the frames, the colouring named on the command line, the
//! bounds and colour range shared by every picture of a sequence, the wall
//! outlines from the run's scene, file names.
//! Must not: draw (hoogoven_fullsim::render does) or change the run's files.

use hoogoven_fullsim::render::{
    Axis, Bounds, ColourMap, Colouring, FrameData, Overlay, ScalarRange, SliceView, list_frames,
    read_spheres_vtp, render_spheres_png, slice_bounds, wall_polylines,
};
use hoogoven_fullsim::walls::WallSet;
use std::path::{Path, PathBuf};

use crate::run::{DEFAULT_SCENE as DEMO_SCENE, DEFAULT_SCENE_FILE as DEMO_SCENE_FILE};

/// Draw PNG pictures of the saved frames of a run: slices of the bed
/// coloured by layer tag, material or any value of the frames, with a
/// legend or colour bar, a scale bar and the walls of the scene, written to
/// OUT/pictures/<colour>-<step>.png.
#[derive(clap::Args, Debug, Clone)]
pub struct RenderArgs {
    /// Output folder of a run (holds particles.pvd or particles/*.vtp).
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Colour by: tag (layers), material, speed, velocity_x, velocity_y,
    /// velocity_z, or any column of the frames by name (radius, mass, ...;
    /// a vector column as NAME_x, NAME_y, NAME_z or NAME_magnitude).
    #[arg(long = "colour-by", visible_alias = "color-by", default_value = "tag")]
    pub colour_by: String,
    /// Render every N-th frame (the last frame is always rendered).
    #[arg(long, default_value_t = 1)]
    pub every: usize,
    /// Render only the last frame.
    #[arg(long)]
    pub last: bool,
    /// Image width [px].
    #[arg(long, default_value_t = 1200)]
    pub width: u32,
    /// Plane of the pictures, horizontal axis then vertical: xz, yz or xy.
    #[arg(long, default_value = "xz")]
    pub plane: String,
    /// Draw only spheres that reach into the slab MIN MAX [m] of the depth
    /// coordinate (default: project the whole depth, as for a thin slot).
    #[arg(long, num_args = 2, value_names = ["MIN", "MAX"], allow_negative_numbers = true)]
    pub slab: Option<Vec<f64>>,
    /// Colour range MIN MAX (default: over all rendered frames, symmetric
    /// about zero for a velocity component).
    #[arg(long, num_args = 2, value_names = ["MIN", "MAX"], allow_negative_numbers = true)]
    pub range: Option<Vec<f64>>,
    /// Scene whose walls are outlined and whose material names label the
    /// legend (default: the scene named in OUT/summary.json, when found).
    #[arg(long)]
    pub scene: Option<PathBuf>,
    /// Do not outline the walls.
    #[arg(long)]
    pub no_walls: bool,
    /// Instead of particles, draw a time-averaged field of the observables
    /// grid from OUT/summary.json: `descent` (descent speed over the shaft
    /// mean; the deadman is where it is below the scene's fraction) or
    /// `age` (mean residence time so far) [needs [observe] in the scene].
    #[arg(long, value_parser = ["descent", "age"])]
    pub field: Option<String>,
}

/// What the pictures are coloured by.
enum Kind {
    Tag,
    Material,
    Scalar { label: String, signed: bool },
}

/// The parts of the run's scene a picture uses.
#[derive(Default)]
struct SceneParts {
    name: Option<String>,
    walls: Option<WallSet>,
    materials: Vec<String>,
}

pub fn run(args: &RenderArgs) -> Result<(), String> {
    if let Some(field) = &args.field {
        return draw_observed_field(args, field);
    }
    let out = args.out.as_path();
    if !out.join("particles.pvd").is_file() && !out.join("particles").is_dir() {
        return Err(format!(
            "{}: no particles.pvd or particles/ folder here; give --out the output folder of a run",
            out.display()
        ));
    }
    let frames = list_frames(out).map_err(|e| e.to_string())?;
    if frames.is_empty() {
        return Err(format!(
            "{}: no frames (particles.pvd or particles/*.vtp); a run saves them when output.particles_every > 0",
            out.display()
        ));
    }
    if args.every == 0 {
        return Err("--every 0: give 1 to render every frame, or N for every N-th".into());
    }
    let mut selected: Vec<usize> = if args.last {
        Vec::new()
    } else {
        (0..frames.len()).step_by(args.every).collect()
    };
    if selected.last() != Some(&(frames.len() - 1)) {
        selected.push(frames.len() - 1);
    }
    let view = slice_view(args)?;
    let kind = colour_kind(&args.colour_by);
    let scene = scene_parts(args, out)?;

    // Pass 1: bounds and colour range shared by the whole sequence.
    let depth = match view.slab {
        Some([a, b]) => 0.5 * (a + b),
        None => depth_middle(&read_frame(&frames[selected[0]].1)?, &view),
    };
    let profile = match &scene.walls {
        Some(w) => wall_polylines(w, &view, &Bounds::empty(), depth),
        None => Vec::new(),
    };
    let mut bounds = Bounds::empty();
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &k in &selected {
        let frame = read_frame(&frames[k].1)?;
        let radius = radius_of(&frame, &frames[k].1)?;
        let lines = Overlay {
            polylines: profile.clone(),
            ..Overlay::default()
        };
        bounds = bounds.union(&slice_bounds(&frame.pos, radius, &view, &lines));
        if let Kind::Scalar { .. } = &kind
            && args.range.is_none()
        {
            for v in scalar_of(&frame, &args.colour_by, &frames[k].1)?
                .into_iter()
                .filter(|v| v.is_finite())
            {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
    }
    let range = match (&args.range, &kind) {
        (Some(r), _) if r.len() == 2 && r[0].is_finite() && r[1].is_finite() && r[1] > r[0] => {
            ScalarRange::Given(r[0], r[1])
        }
        (Some(r), _) => {
            return Err(format!(
                "--range {r:?}: give MIN MAX, two finite numbers with MAX > MIN"
            ));
        }
        (None, Kind::Scalar { signed, .. }) if lo <= hi => {
            // One range for the whole sequence, so colours compare over time.
            let auto = if *signed {
                ScalarRange::SymmetricAuto
            } else {
                ScalarRange::Auto
            };
            let (a, b) = auto.resolve([lo, hi].into_iter());
            ScalarRange::Given(a, b)
        }
        (None, _) => ScalarRange::Auto,
    };
    let view = SliceView {
        bounds: Some(bounds),
        ..view
    };
    let walls = match &scene.walls {
        Some(w) => wall_polylines(w, &view, &bounds, depth),
        None => Vec::new(),
    };

    // Pass 2: the pictures.
    let dir = out.join("pictures");
    std::fs::create_dir_all(&dir)
        .map_err(|e| format!("{}: cannot create the folder: {e}", dir.display()))?;
    let title_name = scene.name.clone().unwrap_or_else(|| {
        out.file_name().map_or_else(
            || out.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        )
    });
    let colour_name: String = args
        .colour_by
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect();
    let mut written: Vec<PathBuf> = Vec::new();
    for (n, &k) in selected.iter().enumerate() {
        let (time, file) = &frames[k];
        let frame = read_frame(file)?;
        let radius = radius_of(&frame, file)?;
        let step = file
            .file_stem()
            .and_then(|s| s.to_str())
            .filter(|s| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit()));
        let stem = step.map_or_else(|| format!("{k:08}"), str::to_string);
        let mut info = Vec::new();
        if let Some(t) = time {
            info.push(format!("t = {t:.3} s"));
        }
        if let Some(s) = step {
            info.push(format!(
                "step {}",
                s.trim_start_matches('0').parse::<u64>().unwrap_or(0)
            ));
        }
        info.push(format!("{} spheres", frame.len()));
        let (heading, tags, materials, values);
        let colouring = match &kind {
            Kind::Tag => {
                tags = frame.tag.clone().ok_or_else(|| missing(file, "tag"))?;
                heading = "layer tag";
                Colouring::categorical(&tags, heading)
            }
            Kind::Material => {
                materials = frame
                    .material
                    .as_ref()
                    .ok_or_else(|| missing(file, "material"))?
                    .iter()
                    .map(|&m| u32::from(m))
                    .collect::<Vec<u32>>();
                heading = "material";
                let names = scene
                    .materials
                    .iter()
                    .enumerate()
                    .map(|(i, n)| (i as u32, n.clone()))
                    .collect();
                Colouring::categorical(&materials, heading).with_names(names)
            }
            Kind::Scalar { label, signed } => {
                values = scalar_of(&frame, &args.colour_by, file)?;
                heading = label.as_str();
                let c = Colouring::scalar(&values, label).with_range(range);
                if *signed {
                    c.with_map(ColourMap::CoolWarm)
                } else {
                    c
                }
            }
        };
        let overlay = Overlay {
            polylines: walls.clone(),
            title: format!("{title_name}: {heading}"),
            lines: vec![info.join("   ")],
            scale_bar: true,
        };
        let path = dir.join(format!("{colour_name}-{stem}.png"));
        render_spheres_png(&path, &frame.pos, radius, &view, &colouring, &overlay)
            .map_err(|e| picture_failure(&path, args.width, &e))?;
        written.push(path);
        if selected.len() > 1 && (n + 1) % 20 == 0 {
            eprintln!("rendered {} / {} frames", n + 1, selected.len());
        }
    }
    match written.as_slice() {
        [one] => eprintln!("wrote {}", one.display()),
        [first, .., last] => eprintln!(
            "wrote {} pictures to {}: {} ... {}",
            written.len(),
            dir.display(),
            file_name(first),
            file_name(last)
        ),
        [] => {}
    }
    Ok(())
}

/// Why the picture `path` was not drawn, with advice in this command's own
/// options (the renderer's speaks of its `width_px` and bounds).
fn picture_failure(path: &Path, width: u32, e: &hoogoven_fullsim::render::RenderError) -> String {
    use hoogoven_fullsim::render::{MAX_HEIGHT, RenderError};
    let why = match e {
        RenderError::BadView {
            field: "bounds",
            value,
            ..
        } => format!(
            "the section shown, {value}, is taller than a picture may be ({MAX_HEIGHT} px) at \
             --width {width}: give a smaller --width, or --plane with a wider horizontal axis"
        ),
        RenderError::BadView {
            field: "width_px", ..
        } => format!(
            "--width {width} leaves too little room for the plot beside its legend: give 600 or more"
        ),
        other => other.to_string(),
    };
    format!("{}: not drawn: {why}", path.display())
}

fn file_name(p: &Path) -> String {
    p.file_name()
        .map_or_else(String::new, |n| n.to_string_lossy().into_owned())
}

fn missing(file: &Path, column: &str) -> String {
    format!("{}: the frame has no '{column}' column", file.display())
}

fn read_frame(path: &Path) -> Result<FrameData, String> {
    read_spheres_vtp(path).map_err(|e| e.to_string())
}

fn radius_of<'f>(frame: &'f FrameData, file: &Path) -> Result<&'f [f64], String> {
    frame
        .radius
        .as_deref()
        .ok_or_else(|| missing(file, "radius"))
}

fn scalar_of(frame: &FrameData, name: &str, file: &Path) -> Result<Vec<f64>, String> {
    frame.scalar(name).ok_or_else(|| {
        format!(
            "{}: no value '{name}' in the frame; --colour-by takes tag, material or one of: {}",
            file.display(),
            frame.scalar_names().join(", ")
        )
    })
}

/// Middle of the depth coordinate of a frame's spheres (where planes and
/// triangles are cut).
fn depth_middle(frame: &FrameData, view: &SliceView) -> f64 {
    let d = view.depth().index();
    let (lo, hi) = frame
        .pos
        .iter()
        .map(|p| p[d])
        .filter(|x| x.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
    if lo <= hi { 0.5 * (lo + hi) } else { 0.0 }
}

fn slice_view(args: &RenderArgs) -> Result<SliceView, String> {
    let axis = |c: char| match c {
        'x' => Some(Axis::X),
        'y' => Some(Axis::Y),
        'z' => Some(Axis::Z),
        _ => None,
    };
    let p: Vec<char> = args.plane.to_ascii_lowercase().chars().collect();
    let (h, v) = match p.as_slice() {
        [a, b] if a != b => (axis(*a), axis(*b)),
        _ => (None, None),
    };
    let (Some(horizontal), Some(vertical)) = (h, v) else {
        return Err(format!(
            "--plane {}: give two different axes, horizontal then vertical: xz, yz or xy",
            args.plane
        ));
    };
    let slab = match &args.slab {
        None => None,
        Some(s) if s.len() == 2 && s[0].is_finite() && s[1].is_finite() && s[1] >= s[0] => {
            Some([s[0], s[1]])
        }
        Some(s) => {
            return Err(format!(
                "--slab {s:?}: give MIN MAX [m], two finite numbers with MAX >= MIN"
            ));
        }
    };
    let view = SliceView {
        horizontal,
        vertical,
        slab,
        width_px: args.width,
        ..SliceView::default()
    };
    view.validate()
        .map_err(|e| format!("{e} (--width is in [240, 12000])"))?;
    Ok(view)
}

fn colour_kind(name: &str) -> Kind {
    match name {
        "tag" => Kind::Tag,
        "material" => Kind::Material,
        _ => {
            let (base, suffix) = name.rsplit_once('_').unwrap_or((name, ""));
            let component = matches!(suffix, "x" | "y" | "z");
            let base = if component || suffix == "magnitude" {
                base
            } else {
                name
            };
            let unit = match base {
                "speed" | "velocity" => "m/s",
                "angular_velocity" => "rad/s",
                "radius" => "m",
                "mass" => "kg",
                "temperature" => "K",
                "force" | "contact_force" | "compressive_force" => "N",
                "residence_time" | "age" => "s",
                _ => "",
            };
            let text = name.replace('_', " ");
            let label = if unit.is_empty() {
                text
            } else {
                format!("{text} [{unit}]")
            };
            Kind::Scalar {
                label,
                signed: component,
            }
        }
    }
}

/// Walls, material names and name of the run's scene: `--scene`, else the
/// scene named in OUT/summary.json (a warning, not an error, when it cannot
/// be found or built).
fn scene_parts(args: &RenderArgs, out: &Path) -> Result<SceneParts, String> {
    if let Some(path) = &args.scene {
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("{}: cannot read the scene: {e}", path.display()))?;
        let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
        return build_parts(&text, &path.display().to_string(), &base, args.no_walls);
    }
    let summary_path = out.join("summary.json");
    let Ok(summary) = std::fs::read_to_string(&summary_path) else {
        return Ok(SceneParts::default());
    };
    let Ok(json) = serde_json::from_str::<serde_json::Value>(&summary) else {
        eprintln!(
            "warning: {}: not JSON; no walls drawn",
            summary_path.display()
        );
        return Ok(SceneParts::default());
    };
    let name = json
        .get("scene")
        .and_then(|v| v.as_str())
        .map(str::to_string);
    let file = json
        .get("scene_file")
        .and_then(|v| v.as_str())
        .unwrap_or_default();
    let parts = if file == DEMO_SCENE_FILE {
        build_parts(DEMO_SCENE, file, Path::new("."), args.no_walls)
    } else {
        match std::fs::read_to_string(file) {
            Ok(text) => {
                let base = Path::new(file)
                    .parent()
                    .map(Path::to_path_buf)
                    .unwrap_or_default();
                build_parts(&text, file, &base, args.no_walls)
            }
            Err(e) => Err(format!(
                "{file}: cannot read the scene named in {}: {e}",
                summary_path.display()
            )),
        }
    };
    match parts {
        Ok(p) => Ok(SceneParts {
            name: name.or(p.name),
            ..p
        }),
        Err(e) => {
            if !args.no_walls {
                eprintln!("warning: {e}; no walls drawn (give --scene)");
            }
            Ok(SceneParts {
                name,
                ..SceneParts::default()
            })
        }
    }
}

fn build_parts(text: &str, file: &str, base: &Path, no_walls: bool) -> Result<SceneParts, String> {
    let spec = hoogoven_fullsim::scene::parse_scene(text, file).map_err(|e| e.to_string())?;
    let name = Some(spec.scene.name.clone());
    let materials = spec.materials.iter().map(|m| m.name.clone()).collect();
    let walls = if no_walls {
        None
    } else {
        let built = hoogoven_fullsim::scene::build_scene(spec, file, base, Some(1))
            .map_err(|e| e.to_string())?;
        Some(built.sim.world.walls)
    };
    Ok(SceneParts {
        name,
        walls,
        materials,
    })
}

/// Draws a field of the observables grid (`summary.json`,
/// `observables.observe`) as OUT/pictures/field-<name>.png.
fn draw_observed_field(args: &RenderArgs, name: &str) -> Result<(), String> {
    use hoogoven_fullsim::render::{FieldView, render_field_png};
    let path = args.out.join("summary.json");
    let text = std::fs::read_to_string(&path)
        .map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
    let summary: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    let obs = summary.pointer("/observables/observe").ok_or_else(|| {
        format!(
            "{}: no observables.observe (the scene has no [observe])",
            path.display()
        )
    })?;
    let grid = obs.get("grid").ok_or_else(|| {
        format!(
            "{}: observables.observe.grid missing (a run of an older hoogoven)",
            path.display()
        )
    })?;
    let num = |v: &serde_json::Value, k: &str| {
        v.get(k)
            .and_then(serde_json::Value::as_f64)
            .ok_or_else(|| format!("{}: observables.observe.{k} missing", path.display()))
    };
    let nr = num(grid, "nr")? as usize;
    let nz = num(grid, "nz")? as usize;
    // Summaries written before observe had r_min start the grid at the axis.
    let r_min = grid
        .get("r_min_m")
        .and_then(serde_json::Value::as_f64)
        .unwrap_or(0.0);
    let (r_max, z0, z1) = (
        num(grid, "r_max_m")?,
        num(grid, "z_min_m")?,
        num(grid, "z_max_m")?,
    );
    let key = if name == "descent" {
        "descent_field_m_per_s"
    } else {
        "age_field_s"
    };
    let raw: Vec<f64> = obs
        .get(key)
        .and_then(serde_json::Value::as_array)
        .ok_or_else(|| format!("{}: observables.observe.{key} missing", path.display()))?
        .iter()
        .map(|v| v.as_f64().unwrap_or(f64::NAN))
        .collect();
    if raw.len() != nr * nz {
        return Err(format!(
            "{}: {key} has {} values for a {nr} x {nz} grid",
            path.display(),
            raw.len()
        ));
    }
    let (values, label) = if name == "descent" {
        let shaft = num(obs, "shaft_mean_descent_m_per_s")?;
        (
            raw.iter().map(|v| v / shaft).collect::<Vec<f64>>(),
            format!(
                "descent speed / shaft mean [-] (deadman below {})",
                obs.get("deadman_fraction")
                    .and_then(serde_json::Value::as_f64)
                    .unwrap_or(f64::NAN)
            ),
        )
    } else {
        (raw, "mean residence time so far [s]".to_string())
    };
    let mut view = FieldView::new(
        nr,
        nz,
        Bounds::new([r_min, r_max], [z0, z1]),
        &values,
        &label,
    );
    view.width_px = args.width;
    if name == "descent" {
        view.range = ScalarRange::Given(0.0, 1.5);
    }
    view.overlay.title = format!(
        "{}: {name} field",
        summary
            .get("scene")
            .and_then(serde_json::Value::as_str)
            .unwrap_or("run")
    );
    view.overlay.lines = vec![format!(
        "time-averaged from {} s; radius from the axis",
        obs.get("average_from_s")
            .and_then(serde_json::Value::as_f64)
            .unwrap_or(0.0)
    )];
    let dir = args.out.join("pictures");
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let file = dir.join(format!("field-{name}.png"));
    render_field_png(&file, &view).map_err(|e| picture_failure(&file, args.width, &e))?;
    eprintln!("wrote {}", file.display());
    Ok(())
}

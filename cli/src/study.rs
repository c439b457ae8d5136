//! `hoogoven study accuracy SCENE`: what each speed-up costs in accuracy.
//!
//! Owns: the list of settings a study runs (step as a fraction of the
//! Rayleigh time, shear-modulus reduction, particle coarse graining, and
//! with `[gas]` the grid and the coupling interval, plus a second seed of
//! the reference as the noise floor), applying a setting to the parsed
//! scene, running each to its end while timing it, the errors of its
//! observables against the finest setting, the Pareto front, and the
//! Markdown/CSV tables and the PNG plot. Must not: hold physics (every run
//! is an ordinary scene built and stepped by the simulator).

mod plot;

use hoogoven_fullsim::scene::{BuiltScene, SceneFile, build_scene, parse_scene};
use serde_json::Value;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `hoogoven study`.
#[derive(clap::Args)]
pub struct StudyArgs {
    /// What to study (only `accuracy` exists).
    pub what: String,
    /// Base scene (TOML); its own settings are varied one knob at a time.
    pub scene: PathBuf,
    /// Output folder (accuracy.md, accuracy.csv, accuracy.png, runs/).
    #[arg(long, default_value = "out/study")]
    pub out: PathBuf,
    /// Fewer settings (two per knob) for a fast look.
    #[arg(long)]
    pub quick: bool,
    /// Worker threads of every run (1: timings comparable and the bits
    /// reproducible).
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Simulated time of every run instead of the scene's [s].
    #[arg(long)]
    pub end_time: Option<f64>,
}

/// Step of the reference (finest) setting, as a fraction of the Rayleigh time.
const REFERENCE_DT_FRACTION: f64 = 0.05;

/// One change to the base scene.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Knob {
    /// The finest setting: step `REFERENCE_DT_FRACTION` t_R, nothing else changed.
    Reference,
    /// The reference with the next seed: the chaotic spread of the observables.
    Seed,
    /// Step as this fraction of the Rayleigh time (explicit `run.dt`).
    Step(f64),
    /// Every shear modulus times this factor, at the scene's default step.
    Shear(f64),
    /// Particle sizes times this factor, counts divided by its cube, at the
    /// scene's default step.
    Coarse(f64),
    /// Gas cells along the non-periodic axes divided by this factor.
    GasGrid(f64),
    /// DEM steps per gas step times this factor.
    GasEvery(u64),
}

impl Knob {
    fn name(self) -> &'static str {
        match self {
            Knob::Reference => "reference",
            Knob::Seed => "seed",
            Knob::Step(_) => "step",
            Knob::Shear(_) => "shear modulus",
            Knob::Coarse(_) => "coarse graining",
            Knob::GasGrid(_) => "gas grid",
            Knob::GasEvery(_) => "coupling interval",
        }
    }

    fn label(self) -> String {
        match self {
            Knob::Reference => format!("dt {REFERENCE_DT_FRACTION} t_R (reference)"),
            Knob::Seed => "reference, next seed".into(),
            Knob::Step(f) => format!("dt {f} t_R"),
            Knob::Shear(f) => format!("G x {f}"),
            Knob::Coarse(f) => format!("d x {f}"),
            Knob::GasGrid(f) => format!("gas cells / {f}"),
            Knob::GasEvery(k) => format!("gas every x {k}"),
        }
    }

    fn value(self) -> f64 {
        match self {
            Knob::Reference | Knob::Seed => REFERENCE_DT_FRACTION,
            Knob::Step(f) | Knob::Shear(f) | Knob::Coarse(f) | Knob::GasGrid(f) => f,
            Knob::GasEvery(k) => k as f64,
        }
    }
}

fn settings(quick: bool, gas: bool) -> Vec<Knob> {
    let mut v = vec![Knob::Reference, Knob::Seed];
    let steps: &[f64] = if quick {
        &[0.15, 0.4]
    } else {
        &[0.1, 0.2, 0.3, 0.45]
    };
    v.extend(steps.iter().map(|&f| Knob::Step(f)));
    let shear: &[f64] = if quick { &[0.1] } else { &[0.3, 0.1, 0.03] };
    v.extend(shear.iter().map(|&f| Knob::Shear(f)));
    let coarse: &[f64] = if quick { &[1.5] } else { &[1.25, 1.5] };
    v.extend(coarse.iter().map(|&f| Knob::Coarse(f)));
    if gas {
        v.push(Knob::GasGrid(2.0));
        v.extend([2u64, 4].iter().map(|&k| Knob::GasEvery(k)));
    }
    v
}

/// Applies `knob` to a copy of the base scene. `t_r` is the base scene's
/// Rayleigh time [s].
fn apply(base: &SceneFile, knob: Knob, t_r: f64) -> SceneFile {
    let mut s = base.clone();
    match knob {
        Knob::Reference => s.run.dt = Some(REFERENCE_DT_FRACTION * t_r),
        Knob::Seed => {
            s.run.dt = Some(REFERENCE_DT_FRACTION * t_r);
            s.scene.seed = s.scene.seed.wrapping_add(1);
        }
        Knob::Step(f) => s.run.dt = Some(f * t_r),
        Knob::Shear(f) => {
            for m in &mut s.materials {
                m.shear_modulus *= f;
            }
        }
        Knob::Coarse(f) => coarse_grain(&mut s, f),
        Knob::GasGrid(f) => {
            let periodic = [
                s.periodic.x.is_some(),
                s.periodic.y.is_some(),
                s.periodic.z.is_some(),
            ];
            if let Some(g) = s.gas.as_mut() {
                for a in 0..3 {
                    if !periodic[a] && g.cells[a] > 1 {
                        g.cells[a] = ((g.cells[a] as f64 / f).round() as usize).max(1);
                    }
                }
            }
        }
        Knob::GasEvery(k) => {
            if let Some(g) = s.gas.as_mut() {
                g.every = (g.every * k).max(1);
            }
        }
    }
    s
}

/// Coarse graining by `f`: every particle length (sphere and member
/// diameters, clump widths, overlaps and member offsets, shrink-line
/// diameters, the skin when given) times `f`. In a slot (exactly one
/// periodic axis, its depth) the depth is scaled by `f` too, so the slot
/// stays as many particles deep (insert regions along it scaled with it),
/// every count (insert entries, charging zones) divided by `f^2` and the
/// sink rates multiplied by `f`: the solid fraction, the mass per unit
/// depth and the descent speed are kept. Otherwise counts are divided by
/// `f^3`. Kept: materials, friction, restitution, walls, observation grid.
/// Not kept: how many particles fit across the other narrow parts
/// (raceway, layer thickness in diameters).
fn coarse_grain(s: &mut SceneFile, f: f64) {
    let axes = [s.periodic.x, s.periodic.y, s.periodic.z];
    let periodic: Vec<usize> = (0..3).filter(|&a| axes[a].is_some()).collect();
    let depth = (periodic.len() == 1).then(|| periodic[0]);
    let count_factor = if depth.is_some() { f * f } else { f * f * f };
    if let Some(a) = depth {
        let [lo, hi] = axes[a].expect("periodic axis");
        let stretch = |x: f64| lo + (x - lo) * f;
        let range = Some([lo, stretch(hi)]);
        match a {
            0 => s.periodic.x = range,
            1 => s.periodic.y = range,
            _ => s.periodic.z = range,
        }
        for i in &mut s.insert {
            if let (Some(mn), Some(mx)) = (i.min.as_mut(), i.max.as_mut()) {
                mn[a] = stretch(mn[a]);
                mx[a] = stretch(mx[a]);
            }
        }
        for k in &mut s.sinks {
            k.rate = k.rate.map(|r| r * f);
        }
        if let Some(g) = s.gas.as_mut() {
            g.min[a] = stretch(g.min[a]);
            g.max[a] = stretch(g.max[a]);
        }
    }
    for t in &mut s.templates {
        t.diameter = t.diameter.map(|d| d * f);
        t.diameter_max = t.diameter_max.map(|d| d * f);
        t.width = t.width.map(|d| d * f);
        t.overlap = t.overlap.map(|d| d * f);
        for m in &mut t.spheres {
            for c in m.iter_mut() {
                *c *= f;
            }
        }
    }
    for i in &mut s.insert {
        i.count = i
            .count
            .map(|c| ((c as f64 / count_factor).round() as usize).max(usize::from(c > 0)));
    }
    if let Some(ch) = s.charging.as_mut() {
        for l in &mut ch.layers {
            for z in &mut l.zones {
                z.count = ((z.count as f64 / count_factor).round() as usize).max(1);
            }
        }
        if let Some(y) = ch.y.as_mut() {
            if let Some(a) = depth.filter(|&a| a == 1) {
                let lo = axes[a].expect("periodic axis")[0];
                y[0] = lo + (y[0] - lo) * f;
                y[1] = lo + (y[1] - lo) * f;
            }
        }
    }
    if let Some(cz) = s.cohesive_zone.as_mut() {
        for d in &mut cz.diameters {
            *d *= f;
        }
    }
    s.run.skin = s.run.skin.map(|k| k * f);
}

/// What one run gave.
#[derive(Clone, Debug, Default)]
struct Outcome {
    knob: Option<Knob>,
    /// Why it did not run to its end (refused by the builder, anomaly).
    failure: Option<String>,
    dt: f64,
    dt_over_rayleigh: f64,
    spheres: usize,
    steps: u64,
    wall_time: f64,
    /// CPU time of the run [s] (the wall time when /proc is missing): on a
    /// shared machine the wall time of the same run varies twofold, the CPU
    /// time much less.
    cpu_time: f64,
    /// Descent profiles concatenated [m/s] (NaN where a bin is empty).
    descent: Vec<f64>,
    deadman_area: f64,
    ore_share: Vec<f64>,
    /// Mean kinetic energy over the averaging window [J].
    kinetic: f64,
    /// Largest overlap / radius over the run [-].
    max_overlap: f64,
}

/// CPU time of this process so far [s] (user + system, all threads, from
/// `/proc/self/stat` in ticks of 1/100 s); `None` where there is no /proc.
fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    let rest = stat.rsplit_once(')')?.1;
    let f: Vec<&str> = rest.split_whitespace().collect();
    let utime: f64 = f.get(11)?.parse().ok()?;
    let stime: f64 = f.get(12)?.parse().ok()?;
    Some((utime + stime) / 100.0)
}

fn numbers(v: Option<&Value>) -> Vec<f64> {
    v.and_then(Value::as_array)
        .map(|a| a.iter().map(|x| x.as_f64().unwrap_or(f64::NAN)).collect())
        .unwrap_or_default()
}

fn run_one(spec: SceneFile, file: &str, dir: &Path, threads: usize, knob: Knob) -> Outcome {
    let mut out = Outcome {
        knob: Some(knob),
        ..Default::default()
    };
    let average_from = spec.observe.as_ref().map(|o| o.average_from);
    let built: BuiltScene = match build_scene(spec, file, dir, Some(threads)) {
        Ok(b) => b,
        Err(e) => {
            out.failure = Some(format!("refused: {e}"));
            return out;
        }
    };
    let BuiltScene {
        mut sim,
        steps,
        derived,
        ..
    } = built;
    out.dt = derived.dt;
    out.dt_over_rayleigh = derived.dt_over_rayleigh;
    out.spheres = derived.spheres;
    out.steps = steps;
    let window_start = average_from.unwrap_or(0.5 * steps as f64 * derived.dt);
    let chunk = 100u64;
    let (mut ke_sum, mut ke_n) = (0.0, 0u64);
    let t0 = Instant::now();
    let c0 = cpu_seconds();
    let mut done = 0u64;
    while done < steps {
        let n = chunk.min(steps - done);
        if let Err(a) = sim.run_steps(n) {
            out.failure = Some(format!(
                "anomaly at t = {:.4} s: {} {}",
                a.time, a.kind, a.detail
            ));
            out.wall_time = t0.elapsed().as_secs_f64();
            return out;
        }
        done += n;
        out.max_overlap = out.max_overlap.max(sim.stats().max_overlap_ratio);
        if sim.clock.time >= window_start {
            ke_sum += sim.world.kinetic_energy();
            ke_n += 1;
        }
    }
    out.wall_time = t0.elapsed().as_secs_f64();
    out.cpu_time = match (c0, cpu_seconds()) {
        (Some(a), Some(b)) => b - a,
        _ => out.wall_time,
    };
    out.kinetic = if ke_n > 0 {
        ke_sum / ke_n as f64
    } else {
        f64::NAN
    };
    if let Some(obs) = sim.effects().iter().find(|e| e.name() == "observe") {
        let r = obs.report();
        if let Some(profiles) = r.get("descent_profiles").and_then(Value::as_array) {
            for p in profiles {
                out.descent.extend(numbers(p.get("descent_m_per_s")));
            }
        }
        out.deadman_area = r
            .get("deadman_area_m2")
            .and_then(Value::as_f64)
            .unwrap_or(f64::NAN);
        out.ore_share = numbers(r.get("ore_share_by_radius"));
    }
    out
}

/// Relative L2 error of `x` against `r` over the entries finite in both;
/// NaN when there are none.
fn rel_l2(x: &[f64], r: &[f64]) -> f64 {
    let (mut num, mut den) = (0.0, 0.0);
    for (a, b) in x.iter().zip(r) {
        if a.is_finite() && b.is_finite() {
            num += (a - b) * (a - b);
            den += b * b;
        }
    }
    if den > 0.0 {
        (num / den).sqrt()
    } else {
        f64::NAN
    }
}

/// Relative error of a scalar, with `floor` as the smallest denominator.
fn rel(x: f64, r: f64, floor: f64) -> f64 {
    if x.is_finite() && r.is_finite() {
        (x - r).abs() / r.abs().max(floor)
    } else {
        f64::NAN
    }
}

/// Errors of one outcome against the reference, in the table's order.
const ERROR_NAMES: [&str; 5] = [
    "descent",
    "deadman",
    "ore share",
    "kinetic energy",
    "max overlap",
];

fn errors(o: &Outcome, r: &Outcome, area_floor: f64) -> [f64; 5] {
    [
        rel_l2(&o.descent, &r.descent),
        rel(o.deadman_area, r.deadman_area, area_floor),
        rel_l2(&o.ore_share, &r.ore_share),
        rel(o.kinetic, r.kinetic, 0.0),
        rel(o.max_overlap, r.max_overlap, 0.0),
    ]
}

/// The worst finite error of the flow observables (descent, deadman and ore
/// share when the scene has `[observe]`, and the kinetic energy). The
/// largest overlap is reported beside it but left out: it follows the
/// stiffness by design (a softer material overlaps more, that is the
/// trade), and would make every shear-modulus setting look bad whatever
/// the flow does.
fn worst(e: &[f64; 5]) -> f64 {
    e[..4]
        .iter()
        .copied()
        .filter(|x| x.is_finite())
        .fold(0.0, f64::max)
}

pub fn run(args: &StudyArgs) -> Result<(), String> {
    if args.what != "accuracy" {
        return Err(format!(
            "hoogoven study {}: unknown study (valid: accuracy)",
            args.what
        ));
    }
    let file = args.scene.display().to_string();
    let text = std::fs::read_to_string(&args.scene).map_err(|e| format!("{file}: {e}"))?;
    let mut base = parse_scene(&text, &file).map_err(|e| e.to_string())?;
    if let Some(t) = args.end_time {
        if !(t.is_finite() && t > 0.0) {
            return Err(format!("--end-time {t}: a finite time > 0 s"));
        }
        base.run.end_time = Some(t);
        base.run.steps = None;
    }
    let dir = args
        .scene
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default();
    let derived = build_scene(base.clone(), &file, &dir, Some(1))
        .map_err(|e| e.to_string())?
        .derived;
    let t_r = derived.rayleigh_time;
    let area_floor = base
        .observe
        .as_ref()
        .map_or(0.0, |o| 0.05 * o.r_max * (o.z_max - o.z_min));
    std::fs::create_dir_all(&args.out).map_err(|e| format!("{}: {e}", args.out.display()))?;

    let knobs = settings(args.quick, base.gas.is_some());
    let mut outcomes = Vec::new();
    for (k, &knob) in knobs.iter().enumerate() {
        eprint!("[{}/{}] {:<28}", k + 1, knobs.len(), knob.label());
        let o = run_one(apply(&base, knob, t_r), &file, &dir, args.threads, knob);
        match &o.failure {
            Some(f) => eprintln!(" {f}"),
            None => eprintln!(
                " {:>8} steps, {:>6} spheres, {:>7.1} s CPU, {:>7.1} s wall",
                o.steps, o.spheres, o.cpu_time, o.wall_time
            ),
        }
        outcomes.push(o);
    }
    let reference = outcomes[0].clone();
    if let Some(f) = &reference.failure {
        return Err(format!("the reference setting did not run: {f}"));
    }
    let rows: Vec<Row> = outcomes
        .iter()
        .map(|o| {
            let e = if o.failure.is_none() {
                errors(o, &reference, area_floor)
            } else {
                [f64::NAN; 5]
            };
            Row {
                o: o.clone(),
                errors: e,
                worst: if o.failure.is_none() {
                    worst(&e)
                } else {
                    f64::INFINITY
                },
                pareto: false,
            }
        })
        .collect();
    let rows = mark_pareto(rows);
    let noise = rows[1].worst;

    let csv = csv_table(&rows);
    let md = markdown(&rows, &file, &derived, t_r, noise, args);
    write(&args.out.join("accuracy.csv"), &csv)?;
    write(&args.out.join("accuracy.md"), &md)?;
    let points: Vec<plot::Point> = rows
        .iter()
        .filter(|r| r.o.failure.is_none() && r.o.knob != Some(Knob::Reference))
        .map(|r| plot::Point {
            time: r.o.cpu_time,
            error: r.worst,
            label: r.o.knob.map(Knob::label).unwrap_or_default(),
            group: r.o.knob.map(Knob::name).unwrap_or_default(),
            pareto: r.pareto,
        })
        .collect();
    plot::error_vs_time(
        &args.out.join("accuracy.png"),
        &points,
        reference.cpu_time,
        noise,
        &format!("hoogoven study accuracy: {}", base.scene.name),
    )?;
    println!("{md}");
    println!(
        "wrote {}/accuracy.md, accuracy.csv, accuracy.png",
        args.out.display()
    );
    Ok(())
}

#[derive(Clone, Debug)]
struct Row {
    o: Outcome,
    errors: [f64; 5],
    worst: f64,
    pareto: bool,
}

/// Marks the rows no other row beats in both wall time and worst error
/// (the reference, with zero error, is on the front by definition).
fn mark_pareto(mut rows: Vec<Row>) -> Vec<Row> {
    let pts: Vec<(f64, f64)> = rows
        .iter()
        .map(|r| {
            let e = if r.o.knob == Some(Knob::Reference) {
                0.0
            } else {
                r.worst
            };
            (r.o.cpu_time, e)
        })
        .collect();
    for (i, r) in rows.iter_mut().enumerate() {
        if r.o.failure.is_some() || r.o.knob == Some(Knob::Seed) {
            continue;
        }
        let (t, e) = pts[i];
        r.pareto = !pts
            .iter()
            .enumerate()
            .any(|(j, &(tj, ej))| j != i && j != 1 && tj <= t && ej <= e && (tj < t || ej < e));
    }
    rows
}

fn fmt_err(x: f64) -> String {
    if x.is_finite() {
        format!("{:.3}", x)
    } else {
        "-".into()
    }
}

fn csv_table(rows: &[Row]) -> String {
    let mut s = String::from(
        "knob,setting,value,dt_s,dt_over_rayleigh,spheres,steps,cpu_time_s,wall_time_s,err_descent,err_deadman,err_ore_share,err_kinetic_energy,err_max_overlap,worst_error,pareto,failure\n",
    );
    for r in rows {
        let k = r.o.knob.unwrap_or(Knob::Reference);
        let _ = writeln!(
            s,
            "{},\"{}\",{},{:.6e},{:.4},{},{},{:.3},{:.3},{},{},{},{},{},{},{},\"{}\"",
            k.name(),
            k.label(),
            k.value(),
            r.o.dt,
            r.o.dt_over_rayleigh,
            r.o.spheres,
            r.o.steps,
            r.o.cpu_time,
            r.o.wall_time,
            r.errors[0],
            r.errors[1],
            r.errors[2],
            r.errors[3],
            r.errors[4],
            r.worst,
            r.pareto,
            r.o.failure.clone().unwrap_or_default().replace('"', "'")
        );
    }
    s
}

fn markdown(
    rows: &[Row],
    file: &str,
    d: &hoogoven_fullsim::scene::Derived,
    t_r: f64,
    noise: f64,
    args: &StudyArgs,
) -> String {
    let reference = &rows[0].o;
    let mut s = String::new();
    let _ = writeln!(s, "# Accuracy study: {file}\n");
    let _ = writeln!(
        s,
        "`hoogoven study accuracy {file}{}` ({} thread{}); Rayleigh time {t_r:.3e} s, scene default step {:.3e} s ({:.3} t_R). \
         Errors are relative to the reference (step {REFERENCE_DT_FRACTION} t_R, nothing else changed), times are CPU seconds of each run: L2 over the bins for the \
         descent profiles and the ore share by radius, |x - x_ref| / x_ref for the deadman area (floor 5 % of the observed \
         region), the mean kinetic energy over the averaging window and the largest overlap. `worst (flow)` is the largest but the overlap's (the overlap follows the stiffness by design); \
         `noise` (the reference with the next seed) is the chaotic spread any setting shows: errors below it are not \
         resolved.\n",
        if args.quick { " --quick" } else { "" },
        args.threads,
        if args.threads == 1 { "" } else { "s" },
        d.dt,
        d.dt_over_rayleigh,
    );
    let _ = writeln!(
        s,
        "| knob | setting | dt/t_R | spheres | CPU time [s] | wall time [s] | speed-up (CPU) | {} | worst (flow) | Pareto |",
        ERROR_NAMES.join(" | ")
    );
    let _ = writeln!(
        s,
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for r in rows {
        let k = r.o.knob.unwrap_or(Knob::Reference);
        if let Some(f) = &r.o.failure {
            let _ = writeln!(
                s,
                "| {} | {} | {:.3} | {} | {:.1} | {:.1} | - | {} | - | - | - | - | failed | |",
                k.name(),
                k.label(),
                r.o.dt_over_rayleigh,
                r.o.spheres,
                r.o.cpu_time,
                r.o.wall_time,
                f.replace('|', "/").replace('\n', " ")
            );
            continue;
        }
        let _ = writeln!(
            s,
            "| {} | {} | {:.3} | {} | {:.1} | {:.1} | {:.1}x | {} | {} | {} |",
            k.name(),
            k.label(),
            r.o.dt_over_rayleigh,
            r.o.spheres,
            r.o.cpu_time,
            r.o.wall_time,
            reference.cpu_time / r.o.cpu_time.max(1e-9),
            r.errors.map(fmt_err).join(" | "),
            if k == Knob::Reference {
                "0".into()
            } else {
                fmt_err(r.worst)
            },
            if r.pareto { "yes" } else { "" }
        );
    }
    let _ = writeln!(
        s,
        "\nNoise floor (reference, next seed): worst error {}.",
        fmt_err(noise)
    );
    s
}

fn write(path: &Path, text: &str) -> Result<(), String> {
    std::fs::write(path, text).map_err(|e| format!("{}: {e}", path.display()))
}

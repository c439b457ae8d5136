//! The study's plot: worst relative error against wall time (both on log
//! axes), one colour per knob, the Pareto front drawn as a staircase through
//! its points, the reference's wall time and the noise floor as dashed
//! guides (times are CPU seconds). Drawn with the project's own canvas (no plotting dependency).
//!
//! Owns: layout, log-axis ticks and labels, the legend. Must not: compute
//! errors or decide the front (the study does).

use hoogoven_fullsim::render::{Canvas, HAlign, Rgb, VAlign, write_png};
use std::path::Path;

/// One setting on the plot.
pub struct Point {
    /// CPU time of the run [s].
    pub time: f64,
    /// Worst relative error [-].
    pub error: f64,
    pub label: String,
    /// Knob name (colour).
    pub group: &'static str,
    pub pareto: bool,
}

const W: u32 = 1000;
const H: u32 = 680;
const LEFT: f64 = 90.0;
const RIGHT: f64 = 250.0;
const TOP: f64 = 50.0;
const BOTTOM: f64 = 70.0;
const INK: Rgb = [30, 30, 30];
const GRID: Rgb = [225, 225, 225];
const FRONT: Rgb = [200, 30, 30];

fn colour(group: &str) -> Rgb {
    match group {
        "step" => [31, 119, 180],
        "shear modulus" => [44, 160, 44],
        "coarse graining" => [148, 103, 189],
        "gas grid" => [255, 127, 14],
        "coupling interval" => [140, 86, 75],
        "seed" => [127, 127, 127],
        _ => [0, 0, 0],
    }
}

/// Decades spanning `lo..hi` (at least one).
fn decades(lo: f64, hi: f64) -> (f64, f64) {
    let a = lo.log10().floor();
    let b = hi.log10().ceil().max(a + 1.0);
    (a, b)
}

fn dashed(c: &mut Canvas, a: (f64, f64), b: (f64, f64), col: Rgb) {
    let n = 40;
    for k in (0..n).step_by(2) {
        let t0 = k as f64 / n as f64;
        let t1 = (k + 1) as f64 / n as f64;
        let p = |t: f64| (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
        c.polyline(&[p(t0), p(t1)], 1.5, col);
    }
}

/// Writes the plot to `path` (PNG).
pub fn error_vs_time(
    path: &Path,
    points: &[Point],
    reference_time: f64,
    noise: f64,
    title: &str,
) -> Result<(), String> {
    let floor = 1e-4;
    let err = |e: f64| e.max(floor);
    let times = points
        .iter()
        .map(|p| p.time)
        .chain([reference_time])
        .filter(|t| *t > 0.0);
    let (tmin, tmax) = times.fold((f64::INFINITY, 0.0f64), |(a, b), t| (a.min(t), b.max(t)));
    let (emin, emax) = points
        .iter()
        .map(|p| err(p.error))
        .chain([err(noise)])
        .filter(|e| e.is_finite())
        .fold((f64::INFINITY, 0.0f64), |(a, b), e| (a.min(e), b.max(e)));
    if !(tmin.is_finite() && emin.is_finite()) {
        return Err("nothing to plot: no setting ran".into());
    }
    let (tx0, tx1) = decades(tmin, tmax);
    let (ey0, ey1) = decades(emin, emax);
    let (pw, ph) = (W as f64 - LEFT - RIGHT, H as f64 - TOP - BOTTOM);
    let x_of = |t: f64| LEFT + (t.log10() - tx0) / (tx1 - tx0) * pw;
    let y_of = |e: f64| TOP + ph - (err(e).log10() - ey0) / (ey1 - ey0) * ph;

    let mut c = Canvas::new(W, H, [255, 255, 255]);
    // Grid and ticks.
    for d in (tx0 as i32)..=(tx1 as i32) {
        let x = x_of(10f64.powi(d));
        c.fill_rect(x - 0.5, TOP, x + 0.5, TOP + ph, GRID);
        c.text(
            x,
            TOP + ph + 10.0,
            14.0,
            &tick(d),
            INK,
            (HAlign::Centre, VAlign::Top),
        );
    }
    for d in (ey0 as i32)..=(ey1 as i32) {
        let y = y_of(10f64.powi(d));
        c.fill_rect(LEFT, y - 0.5, LEFT + pw, y + 0.5, GRID);
        c.text(
            LEFT - 8.0,
            y,
            14.0,
            &tick(d),
            INK,
            (HAlign::Right, VAlign::Middle),
        );
    }
    c.stroke_rect(LEFT, TOP, LEFT + pw, TOP + ph, 1.5, INK);
    c.text(
        LEFT + 0.5 * pw,
        H as f64 - 22.0,
        16.0,
        "CPU time of the run [s]",
        INK,
        (HAlign::Centre, VAlign::Baseline),
    );
    c.text(
        10.0,
        TOP - 16.0,
        16.0,
        "worst relative error of the observables [-]",
        INK,
        (HAlign::Left, VAlign::Baseline),
    );
    c.text(
        LEFT + 0.5 * pw,
        22.0,
        17.0,
        title,
        INK,
        (HAlign::Centre, VAlign::Baseline),
    );
    // Guides: the reference's time, the noise floor.
    let xr = x_of(reference_time);
    dashed(&mut c, (xr, TOP), (xr, TOP + ph), [90, 90, 90]);
    c.text(
        xr + 4.0,
        TOP + 6.0,
        12.0,
        "reference",
        [90, 90, 90],
        (HAlign::Left, VAlign::Top),
    );
    if noise.is_finite() {
        let yn = y_of(noise);
        dashed(&mut c, (LEFT, yn), (LEFT + pw, yn), [127, 127, 127]);
        c.text(
            LEFT + pw - 4.0,
            yn - 4.0,
            12.0,
            "noise floor (next seed)",
            [90, 90, 90],
            (HAlign::Right, VAlign::Baseline),
        );
    }
    // Pareto front as a staircase, from the fastest point.
    let mut front: Vec<&Point> = points.iter().filter(|p| p.pareto).collect();
    front.sort_by(|a, b| a.time.total_cmp(&b.time));
    if !front.is_empty() {
        let mut pts = Vec::new();
        for (k, p) in front.iter().enumerate() {
            let (x, y) = (x_of(p.time), y_of(p.error));
            if k > 0 {
                pts.push((x, pts.last().map_or(y, |q: &(f64, f64)| q.1)));
            }
            pts.push((x, y));
        }
        pts.push((xr, pts.last().map_or(TOP + ph, |q| q.1)));
        c.polyline(&pts, 2.5, FRONT);
    }
    for p in points {
        let (x, y) = (x_of(p.time), y_of(p.error));
        if p.pareto {
            c.fill_disc(x, y, 10.0, [255, 255, 255], Some((FRONT, 2.5)));
        }
        c.fill_disc(x, y, 6.0, colour(p.group), None);
        c.text(
            x + 9.0,
            y - 7.0,
            12.0,
            &p.label,
            INK,
            (HAlign::Left, VAlign::Baseline),
        );
    }
    // Legend.
    let lx = LEFT + pw + 20.0;
    let mut ly = TOP + 10.0;
    let mut groups: Vec<&str> = Vec::new();
    for p in points {
        if !groups.contains(&p.group) {
            groups.push(p.group);
        }
    }
    for g in groups {
        c.fill_disc(lx + 6.0, ly, 6.0, colour(g), None);
        c.text(lx + 18.0, ly, 14.0, g, INK, (HAlign::Left, VAlign::Middle));
        ly += 24.0;
    }
    c.fill_disc(lx + 6.0, ly, 10.0, [255, 255, 255], Some((FRONT, 2.5)));
    c.text(
        lx + 18.0,
        ly,
        14.0,
        "Pareto front",
        INK,
        (HAlign::Left, VAlign::Middle),
    );
    ly += 24.0;
    c.text(
        lx,
        ly + 6.0,
        12.0,
        &format!("errors below {floor:.0e} drawn at {floor:.0e}"),
        [90, 90, 90],
        (HAlign::Left, VAlign::Top),
    );
    write_png(path, &c.finish()).map_err(|e| format!("{}: {e}", path.display()))
}

fn tick(d: i32) -> String {
    match d {
        0 => "1".into(),
        1 => "10".into(),
        2 => "100".into(),
        -1 => "0.1".into(),
        -2 => "0.01".into(),
        _ => format!("1e{d}"),
    }
}

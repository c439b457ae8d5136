//! Gas output: the grid fields as VTK rectilinear grids (.vtr, with a .pvd
//! series) for ParaView, and PNG pictures of gas speed with vectors and of
//! the solid fraction, like the reference study's figures 4.13.
//!
//! Owns: the .vtr text (cell data, ASCII), the series file of the gas frames
//! and the two pictures. Must not: change the flow; every file is written
//! atomically.

use super::solver::GasSolver;
use crate::io::atomic::write_atomic;
use crate::render::{Arrows, Bounds, ColourMap, FieldView, ScalarRange, render_field_png};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The .vtr text of the solver's fields.
pub fn vtr_text(sol: &GasSolver) -> String {
    let g = &sol.grid;
    let mut s = String::new();
    let ext = format!("0 {} 0 {} 0 {}", g.n[0], g.n[1], g.n[2]);
    let _ = writeln!(s, "<?xml version=\"1.0\"?>");
    let _ = writeln!(
        s,
        "<VTKFile type=\"RectilinearGrid\" version=\"0.1\" byte_order=\"LittleEndian\">"
    );
    let _ = writeln!(s, "<RectilinearGrid WholeExtent=\"{ext}\">");
    let _ = writeln!(s, "<Piece Extent=\"{ext}\">");
    let _ = writeln!(s, "<Coordinates>");
    for (a, name) in ["x", "y", "z"].iter().enumerate() {
        let _ = write!(
            s,
            "<DataArray type=\"Float64\" Name=\"{name}\" format=\"ascii\">"
        );
        for i in 0..=g.n[a] {
            let _ = write!(s, "{} ", g.min[a] + i as f64 * g.h[a]);
        }
        let _ = writeln!(s, "</DataArray>");
    }
    let _ = writeln!(s, "</Coordinates>");
    let _ = writeln!(s, "<CellData Scalars=\"pressure\" Vectors=\"velocity\">");
    let cells = g.cells();
    let scalar = |s: &mut String, name: &str, f: &dyn Fn(usize) -> f64| {
        let _ = write!(
            s,
            "<DataArray type=\"Float64\" Name=\"{name}\" format=\"ascii\">"
        );
        for c in 0..cells {
            let _ = write!(s, "{} ", f(c));
        }
        let _ = writeln!(s, "</DataArray>");
    };
    scalar(&mut s, "pressure", &|c| sol.state.p[c]);
    scalar(&mut s, "porosity", &|c| sol.state.eps[c]);
    scalar(&mut s, "solid_fraction", &|c| {
        if g.fluid[c] {
            1.0 - sol.state.eps[c]
        } else {
            0.0
        }
    });
    scalar(&mut s, "fluid", &|c| if g.fluid[c] { 1.0 } else { 0.0 });
    scalar(&mut s, "drag_coefficient", &|c| sol.state.drag_b[c]);
    if let Some(eddy) = &sol.eddy {
        scalar(&mut s, "eddy_viscosity", &|c| eddy.mu_t[c]);
    }
    for (name, sup) in [("velocity", false), ("superficial_velocity", true)] {
        let _ = write!(
            s,
            "<DataArray type=\"Float64\" Name=\"{name}\" NumberOfComponents=\"3\" format=\"ascii\">"
        );
        for c in 0..cells {
            let u = sol.cell_velocity(c);
            let k = if sup { sol.state.eps[c] } else { 1.0 };
            let _ = write!(s, "{} {} {} ", k * u[0], k * u[1], k * u[2]);
        }
        let _ = writeln!(s, "</DataArray>");
    }
    let _ = writeln!(s, "</CellData>");
    let _ = writeln!(s, "</Piece>");
    let _ = writeln!(s, "</RectilinearGrid>");
    let _ = writeln!(s, "</VTKFile>");
    s
}

/// Writes `gas/STEP.vtr`, rewrites `gas.pvd` from the frames present, and
/// draws `pictures/gas-speed.png` and `pictures/solid-fraction.png`.
/// Returns the files written, relative to `out`.
pub fn write_gas_frame(
    out: &Path,
    sol: &GasSolver,
    step: u64,
    dt: f64,
    time: f64,
) -> std::io::Result<Vec<PathBuf>> {
    let dir = out.join("gas");
    std::fs::create_dir_all(&dir)?;
    let name = format!("{step:08}.vtr");
    write_atomic(&dir.join(&name), vtr_text(sol).as_bytes()).map_err(std::io::Error::other)?;
    // The series: every frame in the folder, by step.
    let mut frames: Vec<(u64, String)> = std::fs::read_dir(&dir)?
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            let n = e.file_name().to_string_lossy().to_string();
            let step = n.strip_suffix(".vtr")?.parse::<u64>().ok()?;
            Some((step, n))
        })
        .collect();
    frames.sort();
    let mut pvd = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n",
    );
    for (s, n) in &frames {
        let _ = writeln!(
            pvd,
            "<DataSet timestep=\"{}\" part=\"0\" file=\"gas/{n}\"/>",
            *s as f64 * dt
        );
    }
    pvd.push_str("</Collection>\n</VTKFile>\n");
    write_atomic(&out.join("gas.pvd"), pvd.as_bytes()).map_err(std::io::Error::other)?;
    let pics = out.join("pictures");
    std::fs::create_dir_all(&pics)?;
    let g = &sol.grid;
    let bounds = Bounds::new([g.min[0], g.max[0]], [g.min[2], g.max[2]]);
    let speed = super::observe::GasObserver::plane(g, &|c| {
        let u = sol.cell_velocity(c);
        (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt()
    });
    let ux = super::observe::GasObserver::plane(g, &|c| sol.state.eps[c] * sol.cell_velocity(c)[0]);
    let uz = super::observe::GasObserver::plane(g, &|c| sol.state.eps[c] * sol.cell_velocity(c)[2]);
    let arrows: Vec<[f64; 2]> = ux.iter().zip(&uz).map(|(a, b)| [*a, *b]).collect();
    let title = format!("gas at t = {time:.3} s");
    let mut f = FieldView::new(
        g.n[0],
        g.n[2],
        bounds,
        &speed,
        "interstitial gas speed [m/s]",
    );
    f.arrows = Some(Arrows {
        values: &arrows,
        every: 0,
        unit: "m/s (superficial)".into(),
    });
    f.overlay.title = title.clone();
    let mut written = vec![PathBuf::from("gas").join(&name), PathBuf::from("gas.pvd")];
    let p1 = pics.join("gas-speed.png");
    render_field_png(&p1, &f).map_err(std::io::Error::other)?;
    written.push(PathBuf::from("pictures/gas-speed.png"));
    let solid = super::observe::GasObserver::plane(g, &|c| 1.0 - sol.state.eps[c]);
    let mut f = FieldView::new(g.n[0], g.n[2], bounds, &solid, "solid fraction [-]");
    f.map = ColourMap::Viridis;
    f.range = ScalarRange::Given(0.0, 1.0);
    f.overlay.title = title;
    let p2 = pics.join("solid-fraction.png");
    render_field_png(&p2, &f).map_err(std::io::Error::other)?;
    written.push(PathBuf::from("pictures/solid-fraction.png"));
    Ok(written)
}

//! Volume-averaged gas flow through the burden (effect `gas`).
//!
//! Owns: the `GasEffect` (one gas step every `every` DEM steps in the force
//! stage, the drag force column added to the spheres at every DEM step, its
//! alignment on reorders, removals and insertions, timers per part, the
//! report, checkpoints and frames) and the validation of the `[gas]` scene
//! section. Must not: step the particles, or cost anything in a scene
//! without `[gas]` (the effect is then never built).
//!
//! Parts: `grid` (cells, faces, mask), `porosity` (volume-conserving
//! mapping), `solver` (SIMPLEC, Model B momentum with implicit drag),
//! `coupling` (drag on every sphere, reaction on the gas), `observe` (gas
//! distribution figures), `output` (VTK and PNG).
//!
//! Turbulence: laminar unless the scene asks for the standard k-epsilon
//! model (`[gas.turbulence]`, module `turbulence`), as the study did.
//!
//! Not modelled (documented in `docs/gas.md`): gas compressibility and
//! heat, the transient of the porosity in continuity (particles move orders
//! of magnitude slower than the gas).

pub mod coupling;
pub mod grid;
pub mod observe;
pub mod output;
pub mod porosity;
pub mod solver;
pub mod spec;
pub mod turbulence;

pub use coupling::{ClumpDrag, Coupling, CouplingParams};
pub use grid::{FaceKind, GasGrid};
pub use observe::{GasObserveSettings, GasObserver, GasScalars};
pub use solver::{GasParams, GasSolver, GasState};
pub use spec::GasSpec;
pub use turbulence::{KEpsilon, KEpsilonParams};

use crate::Vec3;
use crate::effects::cohesive::RadialCoordinate;
use crate::effects::{Anomaly, Clock, Effect, Stage, StepContext};
use crate::particles::permute_column;
use crate::scene::{SceneError, SceneFile};
use crate::world::World;
use hoogoven_core::drag::{CouplingModel, DragModel};
use hoogoven_core::gas::{Species, ideal_gas_density};
use std::time::{Duration, Instant};

/// One inlet as built.
#[derive(Clone, Debug, PartialEq)]
pub struct InletDef {
    pub name: String,
    /// Full superficial velocity [m/s] (after `ramp`).
    pub velocity: f64,
    /// Total face area [m^2].
    pub area: f64,
}

/// Wall time of the gas effect's parts.
#[derive(Clone, Copy, Debug, Default)]
pub struct GasTimers {
    pub mapping: Duration,
    pub solve: Duration,
    pub drag: Duration,
    /// k-epsilon updates (zero when laminar).
    pub turbulence: Duration,
}

/// The gas effect.
pub struct GasEffect {
    pub solver: GasSolver,
    /// Standard k-epsilon, when the scene asks for it.
    pub turbulence: Option<KEpsilon>,
    pub coupling: Coupling,
    pub cparams: CouplingParams,
    pub inlets: Vec<InletDef>,
    /// DEM steps per gas step.
    pub every: u64,
    /// Gas step [s].
    pub dt_gas: f64,
    pub start: f64,
    pub ramp: f64,
    pub max_iterations: usize,
    pub tolerance: f64,
    /// Outer iterations between refreshes of the drag coefficients.
    pub drag_refresh: usize,
    pub observer: GasObserver,
    pub timers: GasTimers,
    pub gas_steps: u64,
    pub unconverged_steps: u64,
    pub total_iterations: u64,
    /// Sum of the drag forces on the spheres at the last gas step [N].
    pub last_drag: Vec3,
    /// Relative difference of mapped solid volume and sphere volume at the
    /// last mapping [-].
    pub volume_error: f64,
    pub material_names: Vec<String>,
    pub species: String,
    /// Steps at which frames were last written (for `write_frame`).
    dt: f64,
}

impl GasEffect {
    /// Ramp factor of the inlets at `time` [-].
    fn ramp_factor(&self, time: f64) -> f64 {
        if self.ramp > 0.0 {
            ((time - self.start) / self.ramp).clamp(0.0, 1.0)
        } else {
            1.0
        }
    }

    /// What the k-epsilon model reports (`null` when laminar).
    fn turbulence_report(&self) -> serde_json::Value {
        let Some(t) = &self.turbulence else {
            return serde_json::Value::Null;
        };
        let g = &self.solver.grid;
        let mu = self.solver.params.viscosity;
        let fluid: Vec<usize> = (0..g.cells()).filter(|&c| g.fluid[c]).collect();
        let n = fluid.len().max(1) as f64;
        let mean_k = fluid.iter().map(|&c| t.k[c]).sum::<f64>() / n;
        let max_ratio = self.solver.eddy.as_ref().map_or(0.0, |e| {
            fluid.iter().map(|&c| e.mu_t[c] / mu).fold(0.0, f64::max)
        });
        serde_json::json!({
            "model": "k_epsilon",
            "inlet_intensity": t.params.intensity,
            "inlet_length_scale_m": t.params.length_scale,
            "mean_k_m2_per_s2": mean_k,
            "max_eddy_viscosity_ratio": max_ratio,
            "capped_cells": t.capped_cells,
        })
    }

    /// One gas step on the world as it is: porosity, SIMPLEC iterations with
    /// drag updated every iteration, the drag forces. `sample` adds an
    /// observer sample.
    pub fn gas_step(&mut self, world: &World, time: f64, sample: bool) -> Result<(), String> {
        let t = Instant::now();
        self.coupling.map(world, &mut self.solver, &self.cparams);
        let vol: f64 = self.coupling.volume.iter().sum();
        let mapped = self.coupling.mapped_volume() + self.coupling.stencils.unmapped_volume;
        self.volume_error = if vol > 0.0 {
            (mapped - vol).abs() / vol
        } else {
            0.0
        };
        self.timers.mapping += t.elapsed();
        let k = self.ramp_factor(time);
        for (i, inl) in self.inlets.iter().enumerate() {
            self.solver.inlet_velocity[i] = k * inl.velocity;
        }
        self.solver.begin_step();
        if let Some(t) = &mut self.turbulence {
            t.begin_step();
        }
        let mut iters = 0;
        let mut converged = false;
        for it in 0..self.max_iterations {
            if it % self.drag_refresh == 0 {
                let t = Instant::now();
                self.coupling
                    .update_drag(world, &mut self.solver, &self.cparams);
                self.timers.drag += t.elapsed();
            }
            let t = Instant::now();
            let res = self.solver.outer_iteration(self.dt_gas);
            self.timers.solve += t.elapsed();
            if let Some(turb) = &mut self.turbulence {
                let t = Instant::now();
                turb.update(&mut self.solver, self.dt_gas);
                self.timers.turbulence += t.elapsed();
            }
            iters = it + 1;
            if !self.solver.finite() {
                return Err(format!(
                    "the gas solution is not finite after {iters} iterations of gas step {}",
                    self.gas_steps
                ));
            }
            if res < self.tolerance && it > 0 {
                converged = true;
                break;
            }
        }
        let t = Instant::now();
        self.last_drag = self.coupling.update_forces(world, &self.solver);
        self.timers.drag += t.elapsed();
        self.gas_steps += 1;
        self.total_iterations += iters as u64;
        if !converged {
            self.unconverged_steps += 1;
        }
        if sample {
            let mut by_mat = vec![(0.0, 0.0); self.material_names.len()];
            let p = &world.particles;
            for s in 0..self.coupling.eps.len() {
                let m = p.material[s].0 as usize;
                if m < by_mat.len() {
                    by_mat[m].0 += self.coupling.eps[s];
                    by_mat[m].1 += 1.0;
                }
            }
            self.observer.sample(&self.solver, &by_mat);
        }
        Ok(())
    }
}

impl Effect for GasEffect {
    fn name(&self) -> &'static str {
        "gas"
    }

    fn stages(&self) -> &'static [Stage] {
        &[Stage::Force]
    }

    fn run(&mut self, _stage: Stage, ctx: &mut StepContext) -> Result<(), Anomaly> {
        let clock = ctx.clock;
        let owned = ctx.world.particles.owned();
        if clock.step.is_multiple_of(self.every) && clock.time >= self.start - 0.5 * clock.dt {
            let sample = clock.time >= self.observer.s.as_ref().map_or(0.0, |s| s.average_from);
            if let Err(detail) = self.gas_step(ctx.world, clock.time, sample) {
                return Err(Anomaly {
                    step: clock.step,
                    time: clock.time,
                    kind: "gas_diverged".into(),
                    detail,
                    particle: None,
                    position: None,
                });
            }
        }
        if self.coupling.force.len() != owned {
            self.coupling.force.resize(owned, Vec3::zeros());
        }
        let f = &mut ctx.world.particles.force;
        for (fi, d) in f[..owned].iter_mut().zip(&self.coupling.force) {
            *fi += d;
        }
        Ok(())
    }

    fn on_permute(&mut self, order: &[u32]) {
        if self.coupling.force.len() == order.len() {
            permute_column(&mut self.coupling.force, order);
        } else {
            self.coupling.force.clear();
        }
    }

    fn on_retain(&mut self, old_to_new: &[u32]) {
        let f = &mut self.coupling.force;
        if f.len() != old_to_new.len() {
            f.clear();
            return;
        }
        let mut w = 0;
        for r in 0..old_to_new.len() {
            if old_to_new[r] != u32::MAX {
                f[w] = f[r];
                w += 1;
            }
        }
        f.truncate(w);
    }

    fn on_insert(&mut self, first: usize, count: usize) {
        let f = &mut self.coupling.force;
        if f.len() == first {
            f.resize(first + count, Vec3::zeros());
        }
    }

    fn report(&self) -> serde_json::Value {
        let g = &self.solver.grid;
        serde_json::json!({
            "species": self.species,
            "density_kg_per_m3": self.solver.params.density,
            "viscosity_pa_s": self.solver.params.viscosity,
            "grid": { "cells": g.n, "fluid_cells": g.fluid_cells(), "min_m": g.min, "max_m": g.max },
            "every_dem_steps": self.every,
            "gas_step_s": self.dt_gas,
            "gas_steps": self.gas_steps,
            "mean_iterations": if self.gas_steps > 0 { self.total_iterations as f64 / self.gas_steps as f64 } else { 0.0 },
            "unconverged_steps": self.unconverged_steps,
            "last_mass_residual": self.solver.last_residual,
            "inflow_kg_per_s": self.solver.inflow(),
            "outflow_kg_per_s": self.solver.outflow(),
            "inlets": self.inlets.iter().map(|i| serde_json::json!({"name": i.name, "superficial_velocity_m_per_s": i.velocity, "area_m2": i.area})).collect::<Vec<_>>(),
            "porosity_min": self.cparams.porosity_min,
            "clump_drag": self.cparams.clump_drag.name(),
            "clamped_cells": self.coupling.clamped_cells,
            "unmapped_spheres": self.coupling.stencils.unmapped,
            "solid_volume_relative_error": self.volume_error,
            "drag_on_particles_n": [self.last_drag.x, self.last_drag.y, self.last_drag.z],
            "wall_time_s": {
                "porosity_mapping": self.timers.mapping.as_secs_f64(),
                "gas_solve": self.timers.solve.as_secs_f64(),
                "drag": self.timers.drag.as_secs_f64(),
                "turbulence": self.timers.turbulence.as_secs_f64(),
            },
            "turbulence": self.turbulence_report(),
            "observables": self.observer.report(&self.solver, &self.material_names),
        })
    }

    fn save(&self) -> serde_json::Value {
        let st = &self.solver.state;
        let force: Vec<[f64; 3]> = self
            .coupling
            .force
            .iter()
            .map(|f| [f.x, f.y, f.z])
            .collect();
        serde_json::json!({
            "u": st.u, "p": st.p, "force": force,
            "gas_steps": self.gas_steps, "unconverged": self.unconverged_steps,
            "iterations": self.total_iterations, "observer": self.observer,
            "turbulence": self.turbulence.as_ref().map(KEpsilon::save),
        })
    }

    fn restore(&mut self, s: &serde_json::Value) -> Result<(), String> {
        let get = |k: &str| {
            s.get(k)
                .cloned()
                .ok_or_else(|| format!("gas: missing '{k}'"))
        };
        let e = |x: serde_json::Error| format!("gas: {x}");
        let u: [Vec<f64>; 3] = serde_json::from_value(get("u")?).map_err(e)?;
        let p: Vec<f64> = serde_json::from_value(get("p")?).map_err(e)?;
        for a in 0..3 {
            if u[a].len() != self.solver.state.u[a].len() {
                return Err("gas: the checkpoint's grid differs from the scene's".into());
            }
        }
        if p.len() != self.solver.state.p.len() {
            return Err("gas: the checkpoint's grid differs from the scene's".into());
        }
        self.solver.state.u = u;
        self.solver.state.p = p;
        if let Some(t) = &mut self.turbulence {
            let v = s.get("turbulence").filter(|v| !v.is_null()).ok_or(
                "gas: the checkpoint has no turbulence state but the scene asks for k-epsilon",
            )?;
            t.restore(v)?;
            t.refresh_eddy(&mut self.solver);
        }
        let f: Vec<[f64; 3]> = serde_json::from_value(get("force")?).map_err(e)?;
        self.coupling.force = f.into_iter().map(Vec3::from).collect();
        self.gas_steps = serde_json::from_value(get("gas_steps")?).map_err(e)?;
        self.unconverged_steps = serde_json::from_value(get("unconverged")?).map_err(e)?;
        self.total_iterations = serde_json::from_value(get("iterations")?).map_err(e)?;
        let settings = self.observer.s.take();
        self.observer = serde_json::from_value(get("observer")?).map_err(e)?;
        self.observer.s = settings;
        Ok(())
    }

    fn write_frame(
        &self,
        out: &std::path::Path,
        clock: Clock,
    ) -> std::io::Result<Vec<std::path::PathBuf>> {
        let dt = if clock.dt > 0.0 { clock.dt } else { self.dt };
        output::write_gas_frame(out, &self.solver, clock.step, dt, clock.time)
    }
}

fn vec3(v: [f64; 3]) -> String {
    format!("[{}, {}, {}]", v[0], v[1], v[2])
}

/// Builds the gas effect for `gas`; `file` names the scene in errors.
pub fn build_effect(
    gas: &GasSpec,
    scene: &SceneFile,
    file: &str,
    world: &World,
    dt: f64,
) -> Result<Box<dyn Effect>, SceneError> {
    Ok(Box::new(build_gas(gas, scene, file, world, dt)?))
}

/// Builds the gas effect itself (tests drive it directly).
pub fn build_gas(
    gas: &GasSpec,
    scene: &SceneFile,
    file: &str,
    world: &World,
    dt: f64,
) -> Result<GasEffect, SceneError> {
    let err = |field: &str, value: String, expected: &str| {
        SceneError::invalid(file, format!("gas.{field}"), value, expected)
    };
    for a in 0..3 {
        if gas.cells[a] == 0 || gas.cells[a] > 100_000 {
            return Err(err(
                "cells",
                format!("{:?}", gas.cells),
                "must be three cell counts from 1 to 100000",
            ));
        }
        if !(gas.min[a].is_finite() && gas.max[a].is_finite() && gas.max[a] > gas.min[a]) {
            return Err(err(
                "min/max",
                format!("{} .. {}", vec3(gas.min), vec3(gas.max)),
                "must be finite corners with max > min on every axis [m]",
            ));
        }
    }
    let cells: usize = gas.cells.iter().product();
    if cells > 20_000_000 {
        return Err(err(
            "cells",
            format!("{:?}", gas.cells),
            "at most 20 million cells in all",
        ));
    }
    let species = Species::ALL
        .into_iter()
        .find(|s| format!("{s:?}") == gas.species)
        .ok_or_else(|| {
            err(
                "species",
                format!("\"{}\"", gas.species),
                "must be one of \"N2\", \"CO\", \"CO2\", \"H2\", \"O2\", \"H2O\"",
            )
        })?;
    let pos = |field: &str, v: f64, unit: &str| -> Result<f64, SceneError> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(err(
                field,
                v.to_string(),
                &format!("must be a finite number > 0 {unit}"),
            ))
        }
    };
    let temperature = pos("temperature", gas.temperature, "[K]")?;
    let pressure = pos("pressure", gas.pressure, "[Pa] (absolute)")?;
    let density = match gas.density {
        Some(d) => pos("density", d, "[kg/m^3]")?,
        None => ideal_gas_density(pressure, species.molar_mass(), temperature),
    };
    let viscosity = match gas.viscosity {
        Some(m) => pos("viscosity", m, "[Pa s]")?,
        None => species.viscosity(temperature),
    };
    if gas.every == 0 {
        return Err(err(
            "every",
            "0".into(),
            "must be at least 1 (DEM steps per gas step)",
        ));
    }
    if !(gas.start.is_finite() && gas.start >= 0.0) {
        return Err(err("start", gas.start.to_string(), "must be >= 0 [s]"));
    }
    if !(gas.ramp.is_finite() && gas.ramp >= 0.0) {
        return Err(err("ramp", gas.ramp.to_string(), "must be >= 0 [s]"));
    }
    if !(gas.porosity_min > 0.0 && gas.porosity_min < 1.0) {
        return Err(err(
            "porosity_min",
            gas.porosity_min.to_string(),
            "must be in (0, 1)",
        ));
    }
    let drag = match gas.drag.as_str() {
        "di_felice" => DragModel::DiFelice,
        "wen_yu" => DragModel::WenYu,
        "gidaspow" => DragModel::Gidaspow,
        o => {
            return Err(err(
                "drag",
                format!("\"{o}\""),
                "must be \"di_felice\", \"wen_yu\" or \"gidaspow\"",
            ));
        }
    };
    let clump_drag = match gas.clump_drag.as_str() {
        "members" => ClumpDrag::Members,
        "body" => ClumpDrag::Body,
        o => {
            return Err(err(
                "clump_drag",
                format!("\"{o}\""),
                "must be \"members\" (each member sphere at its own diameter) or \"body\" (the clump's volume-equivalent sphere, shared by volume)",
            ));
        }
    };
    let coupling = match gas.coupling.as_str() {
        "b" | "B" => CouplingModel::B,
        "a" | "A" => CouplingModel::A,
        o => {
            return Err(err(
                "coupling",
                format!("\"{o}\""),
                "must be \"b\" (Model B) or \"a\"",
            ));
        }
    };
    if coupling == CouplingModel::A {
        return Err(err(
            "coupling",
            "\"a\"".into(),
            "Model A needs the pressure-gradient force on the particles, which is not built; use \"b\" (the study's choice)",
        ));
    }
    let no_slip = match gas.walls.as_str() {
        "no_slip" => true,
        "free_slip" => false,
        o => {
            return Err(err(
                "walls",
                format!("\"{o}\""),
                "must be \"no_slip\" or \"free_slip\"",
            ));
        }
    };
    let outlet = match gas.outlet.as_str() {
        "+x" => (0, true),
        "-x" => (0, false),
        "+y" => (1, true),
        "-y" => (1, false),
        "+z" => (2, true),
        "-z" => (2, false),
        o => {
            return Err(err(
                "outlet",
                format!("\"{o}\""),
                "must be one of \"+x\", \"-x\", \"+y\", \"-y\", \"+z\", \"-z\"",
            ));
        }
    };
    if gas.max_iterations == 0 || gas.max_iterations > 10_000 {
        return Err(err(
            "max_iterations",
            gas.max_iterations.to_string(),
            "must be from 1 to 10000",
        ));
    }
    if gas.drag_refresh == 0 {
        return Err(err(
            "drag_refresh",
            "0".into(),
            "must be at least 1 (outer iterations between drag refreshes)",
        ));
    }
    if !(gas.tolerance > 0.0 && gas.tolerance < 1.0) {
        return Err(err(
            "tolerance",
            gas.tolerance.to_string(),
            "must be in (0, 1)",
        ));
    }
    for (f, v) in [
        ("relax_velocity", gas.relax_velocity),
        ("relax_pressure", gas.relax_pressure),
    ] {
        if !(v > 0.0 && v <= 1.0) {
            return Err(err(f, v.to_string(), "must be in (0, 1]"));
        }
    }
    // Periodic axes of the scene: the grid must span them.
    let mut periodic = [false; 3];
    for (a, (name, r)) in [
        ("x", scene.periodic.x),
        ("y", scene.periodic.y),
        ("z", scene.periodic.z),
    ]
    .into_iter()
    .enumerate()
    {
        if let Some([lo, hi]) = r {
            if (gas.min[a] - lo).abs() > 1e-9 || (gas.max[a] - hi).abs() > 1e-9 {
                return Err(err(
                    "min/max",
                    format!("{} .. {}", gas.min[a], gas.max[a]),
                    &format!(
                        "must span the periodic range periodic.{name} = [{lo}, {hi}] exactly along {name}"
                    ),
                ));
            }
            periodic[a] = true;
        }
    }
    if periodic[outlet.0] {
        return Err(err(
            "outlet",
            format!("\"{}\"", gas.outlet),
            "the outlet side must not be on a periodic axis",
        ));
    }
    // Inlets.
    for (k, inl) in gas.inlets.iter().enumerate() {
        let f = |x: &str| format!("inlets[{k}].{x}");
        if !(inl.min.iter().chain(&inl.max).all(|x| x.is_finite())
            && (0..3).all(|a| inl.max[a] >= inl.min[a]))
        {
            return Err(err(
                &f("min/max"),
                format!("{} .. {}", vec3(inl.min), vec3(inl.max)),
                "must be finite corners with max >= min [m]",
            ));
        }
        match (inl.velocity, inl.mass_flow) {
            (Some(v), None) if v.is_finite() && v >= 0.0 => {}
            (None, Some(m)) if m.is_finite() && m >= 0.0 => {}
            (v, m) => {
                return Err(err(
                    &f("velocity/mass_flow"),
                    format!("{v:?} / {m:?}"),
                    "give exactly one of velocity [m/s] or mass_flow [kg/s], >= 0",
                ));
            }
        }
    }
    let inside = |c: [f64; 3]| world.walls.inside(&Vec3::from(c));
    let inlet_of = |c: [f64; 3]| -> Option<u16> {
        gas.inlets
            .iter()
            .position(|i| (0..3).all(|a| c[a] >= i.min[a] - 1e-12 && c[a] <= i.max[a] + 1e-12))
            .map(|k| k as u16)
    };
    let grid = GasGrid::new(
        gas.cells, gas.min, gas.max, periodic, outlet, &inside, &inlet_of,
    );
    if grid.fluid_cells() == 0 {
        return Err(err(
            "min/max",
            format!("{} .. {}", vec3(gas.min), vec3(gas.max)),
            "no cell centre of the grid lies inside the furnace walls",
        ));
    }
    let mut areas = vec![0.0; gas.inlets.len()];
    let mut outlet_faces = 0;
    for a in 0..3 {
        for &k in &grid.faces[a].kind {
            match k {
                FaceKind::Inlet(i) => areas[i as usize] += grid.face_area(a),
                FaceKind::Outlet => outlet_faces += 1,
                _ => {}
            }
        }
    }
    if outlet_faces == 0 {
        return Err(err(
            "outlet",
            format!("\"{}\"", gas.outlet),
            "no fluid cell touches that side of the grid box; the gas needs an outlet",
        ));
    }
    let mut inlets = Vec::new();
    for (k, inl) in gas.inlets.iter().enumerate() {
        if areas[k] == 0.0 {
            return Err(err(
                &format!("inlets[{k}].min/max"),
                format!("{} .. {}", vec3(inl.min), vec3(inl.max)),
                "selects no boundary face between a fluid cell and a wall or the box edge",
            ));
        }
        let velocity = match (inl.velocity, inl.mass_flow) {
            (Some(v), _) => v,
            (_, Some(m)) => m / (density * areas[k]),
            _ => 0.0,
        };
        inlets.push(InletDef {
            name: inl.name.clone(),
            velocity,
            area: areas[k],
        });
    }
    let obs = &gas.observe;
    let radial = match obs.radial.as_str() {
        "abs_x" => RadialCoordinate::AbsX,
        "cylindrical" => RadialCoordinate::Cylindrical,
        o => {
            return Err(err(
                "observe.radial",
                format!("\"{o}\""),
                "must be \"abs_x\" or \"cylindrical\"",
            ));
        }
    };
    if let Some(r) = obs.centre_radius
        && !(r.is_finite() && r > 0.0)
    {
        return Err(err(
            "observe.centre_radius",
            r.to_string(),
            "must be > 0 [m]",
        ));
    }
    if !(obs.bed_porosity > 0.0 && obs.bed_porosity <= 1.0) {
        return Err(err(
            "observe.bed_porosity",
            obs.bed_porosity.to_string(),
            "must be in (0, 1]",
        ));
    }
    let gravity = if gas.gravity {
        [world.gravity.x, world.gravity.y, world.gravity.z]
    } else {
        [0.0; 3]
    };
    let params = GasParams {
        density,
        viscosity,
        gravity,
        relax_velocity: gas.relax_velocity,
        relax_pressure: gas.relax_pressure,
        no_slip,
        sweeps: 2,
    };
    let ncells = grid.cells();
    let turbulence = match &gas.turbulence {
        None => None,
        Some(t) => {
            if t.model != "k_epsilon" {
                return Err(err(
                    "turbulence.model",
                    format!("\"{}\"", t.model),
                    "must be \"k_epsilon\" (omit [gas.turbulence] for laminar gas)",
                ));
            }
            if !(t.intensity.is_finite() && t.intensity > 0.0 && t.intensity <= 1.0) {
                return Err(err(
                    "turbulence.intensity",
                    t.intensity.to_string(),
                    "must be in (0, 1] (5 % is usual for a pipe inflow)",
                ));
            }
            let length_scale = t
                .length_scale
                .unwrap_or(0.07 * grid.h.iter().cloned().fold(0.0, f64::max));
            if !(length_scale.is_finite() && length_scale > 0.0) {
                return Err(err(
                    "turbulence.length_scale",
                    length_scale.to_string(),
                    "must be > 0 [m]",
                ));
            }
            let u_ref = inlets.iter().map(|i| i.velocity.abs()).fold(0.0, f64::max);
            Some(KEpsilon::new(
                &grid,
                KEpsilonParams {
                    intensity: t.intensity,
                    length_scale,
                },
                u_ref,
            ))
        }
    };
    let solver = GasSolver::new(grid, params, inlets.len());
    let material_names: Vec<String> = world
        .materials
        .materials
        .iter()
        .map(|m| m.name.clone())
        .collect();
    let observer = GasObserver::new(
        GasObserveSettings {
            heights: obs.heights.clone(),
            radial,
            centre_radius: obs.centre_radius,
            bed_porosity: obs.bed_porosity,
            average_from: obs.average_from,
        },
        ncells,
        material_names.len(),
    );
    Ok(GasEffect {
        solver,
        turbulence,
        coupling: Coupling::default(),
        cparams: CouplingParams {
            drag,
            coupling,
            porosity_min: gas.porosity_min,
            clump_drag,
        },
        inlets,
        every: gas.every,
        dt_gas: gas.every as f64 * dt,
        start: gas.start,
        ramp: gas.ramp,
        max_iterations: gas.max_iterations,
        tolerance: gas.tolerance,
        drag_refresh: gas.drag_refresh,
        observer,
        timers: GasTimers::default(),
        gas_steps: 0,
        unconverged_steps: 0,
        total_iterations: 0,
        last_drag: Vec3::zeros(),
        volume_error: 0.0,
        material_names,
        species: gas.species.clone(),
        dt,
    })
}

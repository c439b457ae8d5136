//! Gas observables: what the gas distribution looks like, time-averaged
//! over gas steps after a start time.
//!
//! Owns: the averaged cell fields (pressure, porosity, interstitial and
//! superficial velocity) and the derived figures: radial profiles of the
//! vertical gas velocity at set heights and just above the burden, the
//! share of the upward gas flow through the centre, the pressure drop from
//! the inlets to the outlet (static, and total: static plus the dynamic
//! head, mass-flow weighted), wall pressure taps by height, the mean gas
//! speed in the bed, and the mean porosity around each material's spheres.
//! Must not: change the flow or the particles.
//!
//! Conventions: heights are z; the radial coordinate is |x| (slots) or
//! sqrt(x^2 + y^2); "in the bed" means a cell porosity below
//! `bed_porosity`; "above the burden" is the first cell row above the
//! highest row whose mean porosity is below `bed_porosity`.

use super::grid::{FaceKind, GasGrid};
use super::solver::GasSolver;
use crate::effects::cohesive::RadialCoordinate;
use serde_json::{Value, json};

/// Settings of the gas observables.
#[derive(Clone, Debug)]
pub struct GasObserveSettings {
    pub heights: Vec<f64>,
    pub radial: RadialCoordinate,
    /// Radius of the centre [m]; `None`: a fifth of the largest radius.
    pub centre_radius: Option<f64>,
    pub bed_porosity: f64,
    pub average_from: f64,
}

/// An f64 that may be NaN ("not defined in this sample") through serde:
/// written as `null` (JSON has no NaN, and effect state reaches the
/// checkpoint as a JSON tree), read back from `null` as NaN.
mod nan_as_null {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        if x.is_nan() {
            s.serialize_none()
        } else {
            s.serialize_f64(*x)
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }
}

/// Scalars of one sample; a scalar the sample does not define is NaN.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GasScalars {
    /// Share of the upward gas mass flow through the centre, above the
    /// burden [-] (NaN when nothing flows up).
    #[serde(with = "nan_as_null")]
    pub centre_share: f64,
    /// Mean gauge pressure at the inlets (the pressure drop to the outlet) [Pa].
    #[serde(with = "nan_as_null")]
    pub pressure_drop: f64,
    /// Drop of the total pressure `p + rho u^2 / 2` (interstitial `u`, the
    /// gas's mechanical energy per volume) from the inlets to the outlet,
    /// each side weighted by its mass flow [Pa]. In a steady flow it is the
    /// energy the drag and friction take from each cubic metre of gas, so
    /// never negative; the static `pressure_drop` leaves out the jets'
    /// dynamic head and goes negative behind fast inlets.
    #[serde(default, with = "nan_as_null")]
    pub total_pressure_drop: f64,
    /// Mean interstitial gas speed in bed cells [m/s].
    #[serde(with = "nan_as_null")]
    pub bed_gas_speed: f64,
    /// Mean superficial gas speed in bed cells [m/s].
    #[serde(with = "nan_as_null")]
    pub bed_superficial_speed: f64,
    /// Height of the burden top (upper edge of the highest bed row) [m].
    #[serde(with = "nan_as_null")]
    pub burden_top: f64,
}

/// Accumulated samples.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct GasObserver {
    #[serde(skip)]
    pub s: Option<GasObserveSettings>,
    pub samples: u64,
    pub sum_p: Vec<f64>,
    pub sum_eps: Vec<f64>,
    pub sum_u: Vec<[f64; 3]>,
    pub sum_us: Vec<[f64; 3]>,
    pub sum_scalars: [f64; 5],
    /// Sum of the total pressure drop (kept apart from `sum_scalars` so that
    /// checkpoints written before it still load).
    #[serde(default)]
    pub sum_total_pressure_drop: f64,
    /// Samples in which the centre share was defined.
    pub share_samples: u64,
    /// Samples in which each of the other scalars was defined: pressure
    /// drop, bed gas speed, bed superficial speed, burden top, total
    /// pressure drop. `None` in a checkpoint written before these were
    /// counted: those counted every sample (see [`Self::defined_counts`]).
    #[serde(default)]
    pub defined: Option<[u64; 5]>,
    /// Per material: sum of the porosity its spheres see, and their count.
    pub sum_eps_material: Vec<(f64, f64)>,
    pub last: GasScalars,
    /// The pressure drop of every sample that defined it, in order [Pa], so
    /// that the report can tell a window that holds a transient (the gas
    /// start-up, a bed still settling) from a steady one.
    #[serde(default)]
    pub pressure_drops: Vec<f64>,
}

impl GasObserver {
    pub fn new(s: GasObserveSettings, cells: usize, materials: usize) -> Self {
        GasObserver {
            s: Some(s),
            sum_p: vec![0.0; cells],
            sum_eps: vec![0.0; cells],
            sum_u: vec![[0.0; 3]; cells],
            sum_us: vec![[0.0; 3]; cells],
            sum_eps_material: vec![(0.0, 0.0); materials],
            ..Default::default()
        }
    }

    fn settings(&self) -> &GasObserveSettings {
        self.s.as_ref().expect("observer settings are set at build")
    }

    /// Radial coordinate of a point [m].
    fn radius_of(&self, x: [f64; 3]) -> f64 {
        self.settings().radial.of(&crate::Vec3::from(x))
    }

    fn centre_radius(&self, g: &GasGrid) -> f64 {
        self.settings().centre_radius.unwrap_or_else(|| {
            let corners = [g.min[0].abs(), g.max[0].abs()];
            0.2 * corners[0].max(corners[1])
        })
    }

    /// Row of cells holding height `z`, if inside the grid.
    fn row_of(g: &GasGrid, z: f64) -> Option<usize> {
        if z < g.min[2] || z >= g.max[2] {
            None
        } else {
            Some(g.locate(2, z))
        }
    }

    /// Mean porosity of the fluid cells of row `k`, or NaN for none.
    fn row_porosity(g: &GasGrid, eps: &[f64], k: usize) -> f64 {
        let mut s = 0.0;
        let mut n = 0.0;
        for j in 0..g.n[1] {
            for i in 0..g.n[0] {
                let c = g.cell([i, j, k]);
                if g.fluid[c] {
                    s += eps[c];
                    n += 1.0;
                }
            }
        }
        if n > 0.0 { s / n } else { f64::NAN }
    }

    /// Row of the burden top (highest bed row), if any.
    fn bed_top_row(&self, g: &GasGrid, eps: &[f64]) -> Option<usize> {
        let lim = self.settings().bed_porosity;
        (0..g.n[2])
            .rev()
            .find(|&k| Self::row_porosity(g, eps, k) < lim)
    }

    /// The scalars of the solver's current state.
    pub fn scalars(&self, sol: &GasSolver) -> GasScalars {
        let g = &sol.grid;
        let st = &sol.state;
        let rho = sol.params.density;
        // Above the burden: z-faces on top of the row after the bed top.
        let top = self.bed_top_row(g, &st.eps);
        let row = match top {
            Some(k) if k + 1 < g.n[2] => k + 1,
            Some(k) => k,
            None => g.n[2] - 1,
        };
        let burden_top = top.map_or(g.min[2], |k| g.min[2] + (k + 1) as f64 * g.h[2]);
        let rc = self.centre_radius(g);
        let area = g.face_area(2);
        let (mut up_all, mut up_centre) = (0.0, 0.0);
        for j in 0..g.n[1] {
            for i in 0..g.n[0] {
                let f = [i, j, row + 1];
                let fi = g.faces[2].index(f);
                if !matches!(g.faces[2].kind[fi], FaceKind::Interior | FaceKind::Outlet) {
                    continue;
                }
                let flux = rho * sol.face_porosity(2, f) * st.u[2][fi] * area;
                if flux <= 0.0 {
                    continue;
                }
                up_all += flux;
                if self.radius_of(g.face_centre(2, f)) < rc {
                    up_centre += flux;
                }
            }
        }
        let centre_share = if up_all > 0.0 {
            up_centre / up_all
        } else {
            f64::NAN
        };
        // Pressure at the inlets: mean over the fluid cells behind inlet
        // faces, weighted by face area.
        let (mut pw, mut ww) = (0.0, 0.0);
        for a in 0..3 {
            for fi in 0..g.faces[a].len() {
                if let FaceKind::Inlet(_) = g.faces[a].kind[fi] {
                    let f = g.faces[a].position(fi);
                    let (lo, up) = g.face_cells(a, f);
                    for c in [lo, up].into_iter().flatten() {
                        if g.fluid[c] {
                            pw += st.p[c] * g.face_area(a);
                            ww += g.face_area(a);
                        }
                    }
                }
            }
        }
        let pressure_drop = if ww > 0.0 { pw / ww } else { f64::NAN };
        let total_pressure_drop = Self::total_pressure_drop(sol);
        let lim = self.settings().bed_porosity;
        let (mut su, mut sus, mut n) = (0.0, 0.0, 0.0);
        for c in 0..g.cells() {
            if g.fluid[c] && st.eps[c] < lim {
                let u = sol.cell_velocity(c);
                let s = (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
                su += s;
                sus += st.eps[c] * s;
                n += 1.0;
            }
        }
        GasScalars {
            centre_share,
            pressure_drop,
            total_pressure_drop,
            bed_gas_speed: if n > 0.0 { su / n } else { f64::NAN },
            bed_superficial_speed: if n > 0.0 { sus / n } else { f64::NAN },
            burden_top,
        }
    }

    /// Mass-flow-weighted total pressure at the inlets (the pressure of the
    /// cell behind each inlet face plus the face's dynamic head) minus that
    /// at the outlet (zero gauge pressure plus the faces' dynamic head, net
    /// of any backflow) [Pa]; NaN without inflow or outflow.
    fn total_pressure_drop(sol: &GasSolver) -> f64 {
        let g = &sol.grid;
        let st = &sol.state;
        let rho = sol.params.density;
        let (mut m_in, mut e_in) = (0.0, 0.0);
        for a in 0..3 {
            let area = g.face_area(a);
            for fi in 0..g.faces[a].len() {
                if let FaceKind::Inlet(_) = g.faces[a].kind[fi] {
                    let f = g.faces[a].position(fi);
                    let (lo, up) = g.face_cells(a, f);
                    let Some(c) = [up, lo].into_iter().flatten().find(|&c| g.fluid[c]) else {
                        continue;
                    };
                    let u = st.u[a][fi];
                    let m = rho * sol.face_porosity(a, f) * u.abs() * area;
                    m_in += m;
                    e_in += m * (st.p[c] + 0.5 * rho * u * u);
                }
            }
        }
        let (oa, upper) = g.outlet;
        let sign = if upper { 1.0 } else { -1.0 };
        let area = g.face_area(oa);
        let (mut m_out, mut e_out) = (0.0, 0.0);
        for fi in 0..g.faces[oa].len() {
            if g.faces[oa].kind[fi] == FaceKind::Outlet {
                let f = g.faces[oa].position(fi);
                let u = st.u[oa][fi];
                let m = rho * sol.face_porosity(oa, f) * u * sign * area;
                m_out += m;
                e_out += m * 0.5 * rho * u * u;
            }
        }
        if m_in > 0.0 && m_out > 0.0 {
            e_in / m_in - e_out / m_out
        } else {
            f64::NAN
        }
    }

    /// Adds one sample of the solver state; `eps_by_material` is, per
    /// material, the sum of the porosity its spheres see and their count.
    pub fn sample(&mut self, sol: &GasSolver, eps_by_material: &[(f64, f64)]) {
        let sc = self.scalars(sol);
        self.last = sc;
        self.add_scalars(&sc);
        if sc.pressure_drop.is_finite() {
            self.pressure_drops.push(sc.pressure_drop);
        }
        let g = &sol.grid;
        self.samples += 1;
        for c in 0..g.cells() {
            let u = sol.cell_velocity(c);
            let e = sol.state.eps[c];
            self.sum_p[c] += sol.state.p[c];
            self.sum_eps[c] += e;
            for a in 0..3 {
                self.sum_u[c][a] += u[a];
                self.sum_us[c][a] += e * u[a];
            }
        }
        for (s, e) in self.sum_eps_material.iter_mut().zip(eps_by_material) {
            s.0 += e.0;
            s.1 += e.1;
        }
    }

    /// Adds one sample's scalars to their sums (before `samples` counts the
    /// sample). A scalar that is undefined in this sample (NaN: no inflow,
    /// no bed yet) is left out of its sum and of its count, so its mean is
    /// over the samples that define it.
    fn add_scalars(&mut self, sc: &GasScalars) {
        let mut counts = self.defined_counts();
        let v = [
            sc.centre_share,
            sc.pressure_drop,
            sc.bed_gas_speed,
            sc.bed_superficial_speed,
            sc.burden_top,
        ];
        if sc.centre_share.is_finite() {
            self.share_samples += 1;
        }
        if sc.total_pressure_drop.is_finite() {
            self.sum_total_pressure_drop += sc.total_pressure_drop;
            counts[4] += 1;
        }
        for (k, (s, x)) in self.sum_scalars.iter_mut().zip(v).enumerate() {
            if x.is_finite() {
                *s += x;
                if k > 0 {
                    counts[k - 1] += 1;
                }
            }
        }
        self.defined = Some(counts);
    }

    /// Samples that defined the pressure drop, bed gas speed, bed
    /// superficial speed, burden top and total pressure drop. The sums of a
    /// checkpoint from before these were counted hold every sample (an
    /// undefined one added nothing), and are read that way.
    fn defined_counts(&self) -> [u64; 5] {
        self.defined.unwrap_or([self.samples; 5])
    }

    /// Mean pressure drop of the first and of the last quarter of the
    /// samples [Pa] (None below 8 samples).
    pub fn pressure_drop_quarters(&self) -> Option<(f64, f64)> {
        let n = self.pressure_drops.len();
        if n < 8 {
            return None;
        }
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
        Some((
            mean(&self.pressure_drops[..n / 4]),
            mean(&self.pressure_drops[n - n / 4..]),
        ))
    }

    /// Averaged scalars (NaN where no sample defined one).
    pub fn mean_scalars(&self) -> GasScalars {
        let counts = self.defined_counts();
        let mean = |sum: f64, n: u64| if n > 0 { sum / n as f64 } else { f64::NAN };
        GasScalars {
            centre_share: mean(self.sum_scalars[0], self.share_samples),
            pressure_drop: mean(self.sum_scalars[1], counts[0]),
            total_pressure_drop: mean(self.sum_total_pressure_drop, counts[4]),
            bed_gas_speed: mean(self.sum_scalars[2], counts[1]),
            bed_superficial_speed: mean(self.sum_scalars[3], counts[2]),
            burden_top: mean(self.sum_scalars[4], counts[3]),
        }
    }

    /// Mean porosity around each material's spheres (NaN for none) [-].
    pub fn porosity_by_material(&self) -> Vec<f64> {
        self.sum_eps_material
            .iter()
            .map(|&(s, n)| if n > 0.0 { s / n } else { f64::NAN })
            .collect()
    }

    /// Share of the time-averaged upward superficial gas flow in cell row
    /// `k` that passes within the centre radius [-] (NaN when nothing flows
    /// up there). Unlike the above-burden `centre_share`, which averages
    /// each gas step's share, this is the share of the averaged flow.
    pub fn row_centre_share(&self, g: &GasGrid, k: usize) -> f64 {
        let n = self.samples.max(1) as f64;
        let rc = self.centre_radius(g);
        let (mut all, mut centre) = (0.0, 0.0);
        for j in 0..g.n[1] {
            for i in 0..g.n[0] {
                let c = g.cell([i, j, k]);
                let w = self.sum_us[c][2] / n;
                if !g.fluid[c] || w <= 0.0 {
                    continue;
                }
                all += w;
                if self.radius_of(g.cell_centre(c)) < rc {
                    centre += w;
                }
            }
        }
        if all > 0.0 { centre / all } else { f64::NAN }
    }

    /// Averaged cell field `f` (y-averaged onto the x-z plane, NaN where
    /// masked): `(nx * nz values, cell (i, k) at i + nx k)`.
    pub fn plane(g: &GasGrid, value: &dyn Fn(usize) -> f64) -> Vec<f64> {
        let mut out = vec![f64::NAN; g.n[0] * g.n[2]];
        for k in 0..g.n[2] {
            for i in 0..g.n[0] {
                let (mut s, mut n) = (0.0, 0.0);
                for j in 0..g.n[1] {
                    let c = g.cell([i, j, k]);
                    if g.fluid[c] {
                        s += value(c);
                        n += 1.0;
                    }
                }
                if n > 0.0 {
                    out[i + g.n[0] * k] = s / n;
                }
            }
        }
        out
    }

    /// The report for `summary.json`.
    pub fn report(&self, sol: &GasSolver, material_names: &[String]) -> Value {
        let g = &sol.grid;
        let n = self.samples.max(1) as f64;
        let have = self.samples > 0;
        let avg_w = |c: usize| self.sum_u[c][2] / n;
        let avg_ws = |c: usize| self.sum_us[c][2] / n;
        let avg_p = |c: usize| self.sum_p[c] / n;
        let xs: Vec<f64> = (0..g.n[0])
            .map(|i| g.min[0] + (i as f64 + 0.5) * g.h[0])
            .collect();
        let w_plane = Self::plane(g, &avg_w);
        let ws_plane = Self::plane(g, &avg_ws);
        let p_plane = Self::plane(g, &avg_p);
        let row_profile = |k: usize| -> Value {
            let take = |pl: &[f64]| -> Vec<Value> {
                (0..g.n[0])
                    .map(|i| num(pl[i + g.n[0] * k]))
                    .collect::<Vec<_>>()
            };
            json!({
                "z_m": g.min[2] + (k as f64 + 0.5) * g.h[2],
                "superficial_vertical_m_per_s": take(&ws_plane),
                "interstitial_vertical_m_per_s": take(&w_plane),
                "centre_share": if have { num(self.row_centre_share(g, k)) } else { Value::Null },
            })
        };
        let heights: Vec<Value> = self
            .settings()
            .heights
            .iter()
            .filter_map(|&z| Self::row_of(g, z).map(row_profile))
            .collect();
        let eps_mean: Vec<f64> = (0..g.cells()).map(|c| self.sum_eps[c] / n).collect();
        let above = match self.bed_top_row(g, &eps_mean) {
            Some(k) if k + 1 < g.n[2] => Some(k + 1),
            Some(_) => None,
            None => Some(0),
        };
        // Wall taps: the fluid cell next to the +x wall in every row.
        let mut taps_z = Vec::new();
        let mut taps_p = Vec::new();
        for k in 0..g.n[2] {
            if let Some(i) = (0..g.n[0])
                .rev()
                .find(|&i| !p_plane[i + g.n[0] * k].is_nan())
            {
                taps_z.push(g.min[2] + (k as f64 + 0.5) * g.h[2]);
                taps_p.push(p_plane[i + g.n[0] * k]);
            }
        }
        let sc = self.mean_scalars();
        let eps_mat: serde_json::Map<String, Value> = material_names
            .iter()
            .zip(self.porosity_by_material())
            .map(|(m, e)| (m.clone(), num(e)))
            .collect();
        json!({
            "samples": self.samples,
            "average_from_s": self.settings().average_from,
            "x_m": xs,
            "profiles": heights,
            "above_burden": above.map(row_profile),
            "centre_radius_m": self.centre_radius(g),
            "centre_share": if have { num(sc.centre_share) } else { Value::Null },
            "pressure_drop_pa": if have { num(sc.pressure_drop) } else { Value::Null },
            "pressure_drop_quarters_pa": self.pressure_drop_quarters().map(|(a, b)| [num(a), num(b)]),
            "total_pressure_drop_pa": if have { num(sc.total_pressure_drop) } else { Value::Null },
            "bed_mean_gas_speed_m_per_s": if have { num(sc.bed_gas_speed) } else { Value::Null },
            "bed_mean_superficial_speed_m_per_s": if have { num(sc.bed_superficial_speed) } else { Value::Null },
            "burden_top_m": if have { num(sc.burden_top) } else { Value::Null },
            "wall_taps": { "z_m": taps_z, "pressure_pa": taps_p.into_iter().map(num).collect::<Vec<_>>() },
            "porosity_by_material": eps_mat,
        })
    }
}

/// A finite number, or JSON null.
fn num(x: f64) -> Value {
    if x.is_finite() { json!(x) } else { Value::Null }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scalars(x: f64) -> GasScalars {
        GasScalars {
            centre_share: x,
            pressure_drop: x,
            total_pressure_drop: x,
            bed_gas_speed: x,
            bed_superficial_speed: x,
            burden_top: x,
        }
    }

    /// Each scalar's mean is over the samples that define it: two samples of
    /// 2 and 4 with an undefined one between give 3, not 2.
    #[test]
    fn an_undefined_sample_is_left_out_of_the_mean() {
        let mut o = GasObserver::default();
        for x in [2.0, f64::NAN, 4.0] {
            o.add_scalars(&scalars(x));
            o.samples += 1;
        }
        assert_eq!(o.mean_scalars(), scalars(3.0));
        let none = GasObserver::default().mean_scalars();
        assert!(none.pressure_drop.is_nan() && none.centre_share.is_nan());
    }

    /// A checkpoint written before the counts existed (`defined` absent)
    /// holds sums over every sample: read that way, and counted on from
    /// there when the run continues.
    #[test]
    fn an_older_checkpoint_counts_every_sample_it_holds() {
        let mut o = GasObserver::default();
        o.add_scalars(&scalars(2.0));
        o.samples += 1;
        let mut json = serde_json::to_value(&o).unwrap();
        json.as_object_mut().unwrap().remove("defined");
        let mut old: GasObserver = serde_json::from_value(json).unwrap();
        assert_eq!(old.defined, None);
        assert_eq!(old.mean_scalars(), scalars(2.0));
        old.add_scalars(&scalars(4.0));
        old.samples += 1;
        assert_eq!(old.mean_scalars(), scalars(3.0));
    }
}

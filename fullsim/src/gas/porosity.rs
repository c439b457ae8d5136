//! Porosity from particles: a volume-conserving mapping of every sphere's
//! solid volume onto the fluid cells of the gas grid.
//!
//! Owns: the per-sphere stencils (cloud-in-cell weights to the nearest cell
//! centres, masked cells dropped and the rest renormalised, so the weights
//! of every mapped sphere sum to one), the solid volume per cell and the
//! porosity with its clamp. Must not: evaluate drag or step the gas.
//!
//! The same stencil carries the gas velocity and porosity to a sphere and
//! the sphere's drag back to the cells, so the momentum the gas loses is
//! exactly what the spheres gain (see `coupling`).
//!
//! Conservation: the mapped solid volume equals the spheres' volume except
//! for spheres with no fluid cell within two cells of theirs (outside the
//! furnace); those are counted as unmapped and reported.

use super::grid::GasGrid;
use crate::Vec3;

/// Cloud-in-cell stencils of all spheres, flattened.
#[derive(Clone, Debug, Default)]
pub struct Stencils {
    /// Sphere `s` uses entries `start[s]..start[s + 1]`.
    pub start: Vec<u32>,
    pub cell: Vec<u32>,
    /// Weights, summing to one per mapped sphere [-].
    pub weight: Vec<f64>,
    /// Spheres with no fluid cell near them (not mapped).
    pub unmapped: usize,
    /// Their volume [m^3].
    pub unmapped_volume: f64,
}

impl Stencils {
    #[inline]
    pub fn range(&self, s: usize) -> std::ops::Range<usize> {
        self.start[s] as usize..self.start[s + 1] as usize
    }
}

/// Builds the stencil of every position into `st` (cleared first).
/// `volume[s]` is only used to account unmapped volume [m^3].
pub fn build_stencils(grid: &GasGrid, pos: &[Vec3], volume: &[f64], st: &mut Stencils) {
    st.start.clear();
    st.cell.clear();
    st.weight.clear();
    st.unmapped = 0;
    st.unmapped_volume = 0.0;
    st.start.push(0);
    let mut tmp: Vec<(u32, f64)> = Vec::with_capacity(8);
    for (s, p) in pos.iter().enumerate() {
        tmp.clear();
        let x = [p.x, p.y, p.z];
        // Per axis: two cells and their weights.
        let mut idx = [[0usize; 2]; 3];
        let mut w = [[0f64; 2]; 3];
        for a in 0..3 {
            let n = grid.n[a];
            if n == 1 {
                idx[a] = [0, 0];
                w[a] = [1.0, 0.0];
                continue;
            }
            let t = (x[a] - grid.min[a]) / grid.h[a] - 0.5;
            let t = if t.is_finite() { t } else { 0.0 };
            let i0 = t.floor();
            let f = t - i0;
            let i0 = i0 as i64;
            let fix = |i: i64| -> usize {
                if grid.periodic[a] {
                    i.rem_euclid(n as i64) as usize
                } else {
                    i.clamp(0, n as i64 - 1) as usize
                }
            };
            idx[a] = [fix(i0), fix(i0 + 1)];
            w[a] = [1.0 - f, f];
        }
        let mut total = 0.0;
        for kz in 0..2 {
            for ky in 0..2 {
                for kx in 0..2 {
                    let wt = w[0][kx] * w[1][ky] * w[2][kz];
                    if wt <= 0.0 {
                        continue;
                    }
                    let c = grid.cell([idx[0][kx], idx[1][ky], idx[2][kz]]);
                    if grid.fluid[c] {
                        tmp.push((c as u32, wt));
                        total += wt;
                    }
                }
            }
        }
        if total > 0.0 {
            for &(c, wt) in &tmp {
                st.cell.push(c);
                st.weight.push(wt / total);
            }
        } else if let Some(c) = nearest_fluid(grid, &x) {
            st.cell.push(c as u32);
            st.weight.push(1.0);
        } else {
            st.unmapped += 1;
            st.unmapped_volume += volume[s];
        }
        st.start.push(st.cell.len() as u32);
    }
}

/// The fluid cell nearest to `x` within two cells of the cell holding it
/// (ties: lowest index), if any.
fn nearest_fluid(grid: &GasGrid, x: &[f64; 3]) -> Option<usize> {
    let home = [0, 1, 2].map(|a| grid.locate(a, x[a]) as i64);
    let mut best: Option<(f64, usize)> = None;
    let reach = [0, 1, 2].map(|a| if grid.n[a] == 1 { 0 } else { 2i64 });
    for dz in -reach[2]..=reach[2] {
        for dy in -reach[1]..=reach[1] {
            for dx in -reach[0]..=reach[0] {
                let d = [dx, dy, dz];
                let mut c = [0usize; 3];
                let mut ok = true;
                for a in 0..3 {
                    let v = home[a] + d[a];
                    let n = grid.n[a] as i64;
                    if v < 0 || v >= n {
                        if grid.periodic[a] {
                            c[a] = v.rem_euclid(n) as usize;
                        } else {
                            ok = false;
                        }
                    } else {
                        c[a] = v as usize;
                    }
                }
                if !ok {
                    continue;
                }
                let ci = grid.cell(c);
                if !grid.fluid[ci] {
                    continue;
                }
                let cc = grid.cell_centre(ci);
                let r2: f64 = (0..3)
                    .map(|a| {
                        let mut dd = cc[a] - x[a];
                        if grid.periodic[a] {
                            let l = grid.max[a] - grid.min[a];
                            dd -= l * (dd / l).round();
                        }
                        dd * dd
                    })
                    .sum();
                if best.is_none_or(|(b, bi)| r2 < b || (r2 == b && ci < bi)) {
                    best = Some((r2, ci));
                }
            }
        }
    }
    best.map(|b| b.1)
}

/// Solid volume per cell [m^3] from the stencils and sphere volumes.
pub fn solid_volume(grid: &GasGrid, st: &Stencils, volume: &[f64], out: &mut Vec<f64>) {
    out.clear();
    out.resize(grid.cells(), 0.0);
    for (s, &v) in volume.iter().enumerate() {
        for k in st.range(s) {
            out[st.cell[k] as usize] += st.weight[k] * v;
        }
    }
}

/// Porosity of every cell from its solid volume, clamped below at
/// `eps_min`; masked cells get 1. Returns the number of clamped cells.
///
/// A cell the furnace wall cuts holds burden only in its open part, so its
/// porosity is that of the open part, 1 - solid / (open x V): over the
/// whole cell the wall's side would count as void, and the gas would
/// channel along a sloping wall through cells half empty of burden.
pub fn porosity(grid: &GasGrid, solid: &[f64], eps_min: f64, eps: &mut Vec<f64>) -> usize {
    let v = grid.cell_volume();
    eps.clear();
    eps.resize(grid.cells(), 1.0);
    let mut clamped = 0;
    for c in 0..grid.cells() {
        if !grid.fluid[c] {
            continue;
        }
        let e = 1.0 - solid[c] / (v * grid.open[c]);
        if e < eps_min {
            clamped += 1;
            eps[c] = eps_min;
        } else {
            eps[c] = e.min(1.0);
        }
    }
    clamped
}

//! Neighbor search: linked cells, the Verlet list with a skin in slab
//! order, and the locality ordering of spheres.
//!
//! Owns: binning spheres into cells of at least the largest interaction
//! range, the slabs of the force pass, building the list of candidate pairs
//! (each once, in the row of its first member in slab order), excluding
//! pairs of one body, and the Morton order used to renumber spheres at
//! rebuilds.
//! Must not: compute forces or touch history (the contact set carries
//! history across rebuilds).

use crate::Vec3;
use crate::particles::{NO_BODY, ParticleSet};
use rayon::prelude::*;

/// Uniform grid of cells over the bounding box of a set of points.
///
/// Dense (one entry per cell of the box) while the box needs at most
/// `4 n + 64` cells; sparse otherwise (only the occupied cells, in order,
/// found by binary search), so that spheres spread over a large, mostly
/// empty box cost in proportion to their number, never to the box.
#[derive(Clone, Debug, Default)]
pub struct CellGrid {
    origin: Vec3,
    inv_size: f64,
    dims: [usize; 3],
    /// Items of cell `c`: `items[start[c]..start[c+1]]` (dense: `c` the
    /// cell index; sparse: `c` the position in `keys`).
    start: Vec<u32>,
    items: Vec<u32>,
    /// Sparse grids: the occupied cells' keys ([`CellGrid::key`]), in order.
    keys: Vec<u64>,
    /// Position and radius of `items[k]` at `packed[k]` (cell order), when
    /// built by [`CellGrid::build_packed`]; empty otherwise.
    packed: Vec<[f64; 4]>,
}

/// Cells per axis of a sparse grid at most (21 bits of a key).
const SPARSE_AXIS: usize = 1 << 21;

impl CellGrid {
    /// Bins `points` into cubic cells of edge `min_size` [m] (more only
    /// beyond 2^21 cells along an axis). Points of one cell are in index
    /// order; cells in (z, y, x) order.
    pub fn build(points: &[Vec3], min_size: f64) -> Self {
        let (mut lo, mut hi) = bounding_box(points);
        if points.is_empty() {
            lo = Vec3::zeros();
            hi = Vec3::zeros();
        }
        let extent = hi - lo;
        let mut size = min_size.max(1e-12);
        let dims_for = |s: f64| {
            [
                (extent.x / s).floor() as usize + 1,
                (extent.y / s).floor() as usize + 1,
                (extent.z / s).floor() as usize + 1,
            ]
        };
        let mut dims = dims_for(size);
        while dims.iter().any(|&d| d > SPARSE_AXIS) {
            size *= 2.0;
            dims = dims_for(size);
        }
        let inv_size = 1.0 / size;
        let mut g = CellGrid {
            origin: lo,
            inv_size,
            dims,
            ..Default::default()
        };
        let budget = 4 * points.len() + 64;
        let cells = dims[0].saturating_mul(dims[1]).saturating_mul(dims[2]);
        if cells <= budget {
            let [nx, ny, _] = dims;
            let index: Vec<u32> = points
                .iter()
                .map(|p| {
                    let [x, y, z] = g.coords(p);
                    ((z * ny + y) * nx + x) as u32
                })
                .collect();
            let mut count = vec![0u32; cells + 1];
            for &c in &index {
                count[c as usize + 1] += 1;
            }
            for c in 0..cells {
                count[c + 1] += count[c];
            }
            let mut fill = count.clone();
            let mut items = vec![0u32; points.len()];
            for (i, &c) in index.iter().enumerate() {
                items[fill[c as usize] as usize] = i as u32;
                fill[c as usize] += 1;
            }
            g.start = count;
            g.items = items;
        } else {
            let mut keyed: Vec<(u64, u32)> = points
                .iter()
                .enumerate()
                .map(|(i, p)| (Self::key(g.coords(p)), i as u32))
                .collect();
            keyed.sort_unstable();
            for (k, &(key, i)) in keyed.iter().enumerate() {
                if g.keys.last() != Some(&key) {
                    g.keys.push(key);
                    g.start.push(k as u32);
                }
                g.items.push(i);
            }
            g.start.push(points.len() as u32);
        }
        g
    }

    /// Key of a sparse grid's cell: z, y, x in 21 bits each, so keys sort
    /// in the dense grid's cell order.
    #[inline]
    fn key([x, y, z]: [usize; 3]) -> u64 {
        (z as u64) << 42 | (y as u64) << 21 | x as u64
    }

    /// The items of the cells `x0..=x1` of the x-row (y, z), as a range of
    /// `items` (consecutive cells of a row are consecutive in both layouts).
    #[inline]
    fn row_items(&self, z: usize, y: usize, x0: usize, x1: usize) -> core::ops::Range<usize> {
        if self.keys.is_empty() {
            let row = (z * self.dims[1] + y) * self.dims[0];
            self.start[row + x0] as usize..self.start[row + x1 + 1] as usize
        } else {
            let a = self.keys.partition_point(|&k| k < Self::key([x0, y, z]));
            let b = self.keys.partition_point(|&k| k <= Self::key([x1, y, z]));
            self.start[a] as usize..self.start[b] as usize
        }
    }

    /// Number of cells held (at most `4 n + 64` for `n` points, whatever
    /// the box they span).
    pub fn cell_count(&self) -> usize {
        self.start.len().saturating_sub(1)
    }

    /// As [`CellGrid::build`], keeping every point's position and radius in
    /// cell order, for [`CellGrid::for_each_run`].
    pub fn build_packed(points: &[Vec3], radius: &[f64], min_size: f64) -> Self {
        let mut g = Self::build(points, min_size);
        g.packed = g
            .items
            .iter()
            .map(|&i| {
                let (p, r) = (points[i as usize], radius[i as usize]);
                [p.x, p.y, p.z, r]
            })
            .collect();
        g
    }

    /// Calls `f(items, packed)` for the runs of consecutive cells that make
    /// up the 27 cells around `p` (x-rows of up to three cells), in a fixed
    /// order, leaving out the cells whose coordinate along `axis` is below
    /// `min`; `packed` holds the items' positions and radii (the grid must
    /// be built by [`CellGrid::build_packed`]).
    #[inline]
    pub fn for_each_run(
        &self,
        p: &Vec3,
        (axis, min): (usize, usize),
        mut f: impl FnMut(&[u32], &[[f64; 4]]),
    ) {
        let c = self.coords(p);
        let lo = |k: usize| {
            let l = c[k].saturating_sub(1);
            if k == axis { l.max(min) } else { l }
        };
        let [cx, cy, cz] = c;
        let [nx, ny, nz] = self.dims;
        for z in lo(2)..=(cz + 1).min(nz - 1) {
            for y in lo(1)..=(cy + 1).min(ny - 1) {
                let x1 = (cx + 1).min(nx - 1);
                if lo(0) > x1 {
                    continue;
                }
                let r = self.row_items(z, y, lo(0), x1);
                f(&self.items[r.clone()], &self.packed[r]);
            }
        }
    }

    #[inline]
    fn coords(&self, p: &Vec3) -> [usize; 3] {
        let c = |v: f64, l: f64, n: usize| {
            let f = (v - l) * self.inv_size;
            if f <= 0.0 { 0 } else { (f as usize).min(n - 1) }
        };
        [
            c(p.x, self.origin.x, self.dims[0]),
            c(p.y, self.origin.y, self.dims[1]),
            c(p.z, self.origin.z, self.dims[2]),
        ]
    }

    /// Calls `f(j)` for every binned point in the 27 cells around `p`, cell by
    /// cell in a fixed order.
    #[inline]
    pub fn for_each_near(&self, p: &Vec3, mut f: impl FnMut(u32)) {
        let [cx, cy, cz] = self.coords(p);
        let [nx, ny, nz] = self.dims;
        for z in cz.saturating_sub(1)..=(cz + 1).min(nz - 1) {
            for y in cy.saturating_sub(1)..=(cy + 1).min(ny - 1) {
                let r = self.row_items(z, y, cx.saturating_sub(1), (cx + 1).min(nx - 1));
                for &j in &self.items[r] {
                    f(j);
                }
            }
        }
    }

    /// Calls `f(j)` for every binned point whose cell overlaps the box [lo, hi].
    pub fn for_each_in_box(&self, lo: &Vec3, hi: &Vec3, mut f: impl FnMut(u32)) {
        let a = self.coords(lo);
        let b = self.coords(hi);
        for z in a[2]..=b[2] {
            for y in a[1]..=b[1] {
                for &j in &self.items[self.row_items(z, y, a[0], b[0])] {
                    f(j);
                }
            }
        }
    }
}

/// Axis-aligned bounding box of `points` (inverted box when empty).
pub fn bounding_box(points: &[Vec3]) -> (Vec3, Vec3) {
    let mut lo = Vec3::repeat(f64::INFINITY);
    let mut hi = Vec3::repeat(f64::NEG_INFINITY);
    for p in points {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    (lo, hi)
}

/// The slabs of the force pass: the domain cut across its longest axis
/// into slabs at least one interaction range wide, so that every candidate
/// pair joins spheres of one slab or of two neighbouring slabs.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Slabs {
    /// Axis the slabs are cut across (0, 1, 2).
    pub axis: usize,
    origin: f64,
    inv_width: f64,
    /// Number of slabs (>= 1).
    pub count: usize,
}

impl Slabs {
    /// Slabs over the bounding box of `points`, each at least `range` [m]
    /// wide. Depends only on the points, never on the thread count.
    pub fn new(points: &[Vec3], range: f64) -> Self {
        if points.is_empty() {
            return Slabs {
                count: 1,
                ..Default::default()
            };
        }
        let (lo, hi) = bounding_box(points);
        let ext = hi - lo;
        let axis = if ext.x >= ext.y && ext.x >= ext.z {
            0
        } else if ext.y >= ext.z {
            1
        } else {
            2
        };
        let count = ((ext[axis] / range.max(1e-12)).floor() as usize).clamp(1, 1 << 20);
        Slabs {
            axis,
            origin: lo[axis],
            inv_width: count as f64 / ext[axis].max(1e-300),
            count,
        }
    }

    /// Slab of a point (points outside the box go to the end slabs).
    #[inline]
    pub fn of(&self, p: &Vec3) -> u32 {
        let f = (p[self.axis] - self.origin) * self.inv_width;
        if f <= 0.0 {
            0
        } else {
            (f as usize).min(self.count - 1) as u32
        }
    }
}

/// Neighbor list in compressed rows, one row per sphere (owned and ghost),
/// the rows laid out slab by slab (and by index within a slab), so that a
/// slab's slots are one contiguous range. Each pair is listed once, in the
/// row of the member that comes first in slab order (slab, then index): a
/// row writes only to spheres of its own slab and of the next one, and the
/// force pass can process even slabs, then odd slabs, in parallel without
/// two threads writing one sphere.
#[derive(Clone, Debug, Default)]
pub struct NeighborList {
    /// Slots of row position `r`: `nbr[start[r]..start[r+1]]`.
    pub start: Vec<u32>,
    pub nbr: Vec<u32>,
    /// The slabs the list was built for.
    pub slabs: Slabs,
    /// Sphere of each row position (slab by slab, increasing index within).
    pub slab_rows: Vec<u32>,
    /// Row positions of slab `s`: `slab_start[s]..slab_start[s+1]`.
    pub slab_start: Vec<u32>,
    /// Row position of each sphere.
    pub row_of: Vec<u32>,
}

impl NeighborList {
    pub fn slots(&self) -> usize {
        self.nbr.len()
    }

    /// Number of rows (spheres, owned and ghost, when the list was built).
    pub fn rows(&self) -> usize {
        self.row_of.len()
    }

    /// Candidate slots of sphere `a`.
    #[inline]
    pub fn range(&self, a: usize) -> core::ops::Range<usize> {
        let r = self.row_of[a] as usize;
        self.start[r] as usize..self.start[r + 1] as usize
    }

    /// Row positions of slab `s`.
    #[inline]
    pub fn slab(&self, s: usize) -> core::ops::Range<usize> {
        self.slab_start[s] as usize..self.slab_start[s + 1] as usize
    }
}

/// Builds the list. A pair is a candidate when the gap between the spheres
/// is below `skin` [m] and they are not members of one body. Owned spheres
/// pair with each other; `ghost_src[g]` is the owned source of ghost
/// `owned + g`, and a ghost pairs with owned sphere `i` only when
/// `i < src`, so each physical pair through a periodic face appears once.
pub fn build_neighbor_list(
    particles: &ParticleSet,
    ghost_src: &[u32],
    skin: f64,
    max_radius: f64,
) -> NeighborList {
    let mut list = NeighborList::default();
    rebuild_neighbor_list(&mut list, particles, ghost_src, skin, max_radius);
    list
}

/// [`build_neighbor_list`] into an existing list, reusing its buffers.
pub fn rebuild_neighbor_list(
    list: &mut NeighborList,
    particles: &ParticleSet,
    ghost_src: &[u32],
    skin: f64,
    max_radius: f64,
) {
    let owned = particles.owned();
    let total = particles.len();
    let range = 2.0 * max_radius + skin;
    let grid = CellGrid::build_packed(&particles.pos, &particles.radius, range);
    let slabs = Slabs::new(&particles.pos, range);
    // A slab's width in cell edges (grid and slabs share the bounding box).
    let cells_per_slab = grid.inv_size / slabs.inv_width;
    let pos = &particles.pos;
    let radius = &particles.radius;
    let body = &particles.body;
    let slab: Vec<u32> = pos
        .par_iter()
        .with_min_len(4096)
        .map(|p| slabs.of(p))
        .collect();
    // Row positions: a counting sort on the slab, index order within.
    list.slabs = slabs;
    list.slab_start.clear();
    list.slab_start.resize(slabs.count + 1, 0);
    for &s in &slab {
        list.slab_start[s as usize + 1] += 1;
    }
    for s in 0..slabs.count {
        list.slab_start[s + 1] += list.slab_start[s];
    }
    list.slab_rows.clear();
    list.slab_rows.resize(total, 0);
    list.row_of.clear();
    list.row_of.resize(total, 0);
    let mut fill: Vec<u32> = list.slab_start[..slabs.count].to_vec();
    for (a, &s) in slab.iter().enumerate() {
        let r = fill[s as usize];
        list.slab_rows[r as usize] = a as u32;
        list.row_of[a] = r;
        fill[s as usize] += 1;
    }
    let src = |a: usize| {
        if a < owned {
            a
        } else {
            ghost_src[a - owned] as usize
        }
    };
    let rows = &list.slab_rows;
    const BLOCK: usize = 1024;
    let blocks: Vec<(Vec<u32>, Vec<u32>)> = (0..total.div_ceil(BLOCK))
        .into_par_iter()
        .map(|blk| {
            let lo = blk * BLOCK;
            let hi = (lo + BLOCK).min(total);
            let mut counts = Vec::with_capacity(hi - lo);
            let mut nbr = Vec::with_capacity((hi - lo) * 8);
            const RUN: usize = 64;
            let mut near = [0u32; RUN];
            for &a in &rows[lo..hi] {
                let a = a as usize;
                let before = nbr.len();
                let (xa, ra, ba, sa) = (pos[a], radius[a], body[a], slab[a]);
                let (a_ghost, a_src) = (a >= owned, src(a));
                // Cells that hold only spheres of slabs before this one's
                // are skipped (their pairs are listed in the other row).
                let first_cell = (f64::from(sa) * cells_per_slab * (1.0 - 1e-9)).floor() as usize;
                grid.for_each_run(&xa, (slabs.axis, first_cell), |items, packed| {
                    // PERF: the distance test first, over the run's packed
                    // records without a branch (about one in six passes),
                    // in chunks of a stack buffer; the other rules only for
                    // those that pass.
                    for (items, packed) in items.chunks(RUN).zip(packed.chunks(RUN)) {
                        let mut m = 0usize;
                        for (&j, q) in items.iter().zip(packed) {
                            let reach = ra + q[3] + skin;
                            let d = [q[0] - xa.x, q[1] - xa.y, q[2] - xa.z];
                            near[m % RUN] = j;
                            m += (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < reach * reach) as usize;
                        }
                        for &j in &near[..m] {
                            let b = j as usize;
                            // Which pairs exist: owned-owned, and owned-ghost
                            // when the owned index is below the ghost's source.
                            let exists = match (a_ghost, b >= owned) {
                                (false, false) => b != a,
                                (false, true) => a < src(b),
                                (true, false) => b < a_src,
                                (true, true) => false,
                            };
                            // Listed in the row that comes first in slab order.
                            if !exists || (slab[b], j) < (sa, a as u32) {
                                continue;
                            }
                            if ba != NO_BODY && body[b] == ba {
                                continue;
                            }
                            nbr.push(j);
                        }
                    }
                });
                // Sorted candidates: memory order of j, and a slot order that
                // does not depend on the cell layout.
                nbr[before..].sort_unstable();
                counts.push((nbr.len() - before) as u32);
            }
            (counts, nbr)
        })
        .collect();
    list.start.clear();
    list.start.reserve(total + 1);
    list.start.push(0u32);
    list.nbr.clear();
    list.nbr.reserve(blocks.iter().map(|b| b.1.len()).sum());
    for (counts, l) in blocks {
        for c in counts {
            list.start.push(list.start.last().unwrap() + c);
        }
        list.nbr.extend_from_slice(&l);
    }
}

/// Order of `points` slab by slab ([`Slabs`] of edge `cell` [m], the force
/// pass's), along a Morton (Z-order) curve over cells of edge `cell` within
/// each slab: `order[k]` is the old index of the point that goes to `k`.
/// Ties keep their old order, so the result is deterministic.
pub fn morton_order(points: &[Vec3], cell: f64) -> Vec<u32> {
    let (lo, _) = bounding_box(points);
    let slabs = Slabs::new(points, cell);
    let inv = 1.0 / cell.max(1e-12);
    let mut keyed: Vec<(u32, u64, u32)> = points
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let c = |v: f64, l: f64| (((v - l) * inv).max(0.0) as u64).min((1 << 21) - 1);
            (
                slabs.of(p),
                interleave3(c(p.x, lo.x))
                    | interleave3(c(p.y, lo.y)) << 1
                    | interleave3(c(p.z, lo.z)) << 2,
                i as u32,
            )
        })
        .collect();
    keyed.sort_unstable();
    keyed.into_iter().map(|(_, _, i)| i).collect()
}

/// Spreads the low 21 bits of `v` to every third bit.
fn interleave3(v: u64) -> u64 {
    let mut x = v & 0x1f_ffff;
    x = (x | x << 32) & 0x1f00000000ffff;
    x = (x | x << 16) & 0x1f0000ff0000ff;
    x = (x | x << 8) & 0x100f00f00f00f00f;
    x = (x | x << 4) & 0x10c30c30c30c30c3;
    x = (x | x << 2) & 0x1249249249249249;
    x
}

/// Largest squared displacement of any owned sphere since `reference` [m^2].
pub fn max_displacement_sq(pos: &[Vec3], reference: &[Vec3]) -> f64 {
    pos.par_iter()
        .with_min_len(4096)
        .zip(reference.par_iter())
        .map(|(a, b)| (a - b).norm_squared())
        .reduce(|| 0.0, f64::max)
}

//! The gas grid: a uniform structured box of cells, staggered faces, the
//! mask of cells outside the furnace and the kind of every face.
//!
//! Owns: indexing of cells `(i, j, k)` and of the faces normal to each axis
//! (face `f` along axis `a` lies between cells `f - 1` and `f`; a periodic
//! axis has as many faces as cells, wrapping), the fluid mask, and the face
//! kinds (interior, wall, inlet, outlet, dead). Must not: hold the flow
//! state or know particles.

/// What a face is to the solver.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FaceKind {
    /// No fluid cell on either side.
    Dead,
    /// Fluid on both sides: the velocity is solved.
    Interior,
    /// Fluid on one side: the normal velocity is zero.
    Wall,
    /// Fluid on one side: the normal velocity is set by inlet `n`.
    Inlet(u16),
    /// On the outlet side of the box, fluid inside: the velocity is solved
    /// against the fixed outlet pressure.
    Outlet,
}

impl FaceKind {
    /// Whether the face velocity is an unknown of the momentum equations.
    #[inline]
    pub fn solved(self) -> bool {
        matches!(self, FaceKind::Interior | FaceKind::Outlet)
    }
}

/// Faces normal to one axis.
#[derive(Clone, Debug)]
pub struct FaceSet {
    /// Number of faces along each axis (`n` or `n + 1` along the normal).
    pub dims: [usize; 3],
    pub kind: Vec<FaceKind>,
}

impl FaceSet {
    #[inline]
    pub fn index(&self, f: [usize; 3]) -> usize {
        f[0] + self.dims[0] * (f[1] + self.dims[1] * f[2])
    }

    #[inline]
    pub fn len(&self) -> usize {
        self.kind.len()
    }

    pub fn is_empty(&self) -> bool {
        self.kind.is_empty()
    }

    /// Position `(i, j, k)` of face `index`.
    #[inline]
    pub fn position(&self, index: usize) -> [usize; 3] {
        let i = index % self.dims[0];
        let r = index / self.dims[0];
        [i, r % self.dims[1], r / self.dims[1]]
    }
}

/// Sample points per axis of a cell's open fraction (`GasGrid::open`).
pub const OPEN_SAMPLES: usize = 8;

/// The structured grid.
#[derive(Clone, Debug)]
pub struct GasGrid {
    /// Cells along x, y, z.
    pub n: [usize; 3],
    /// Box corners [m].
    pub min: [f64; 3],
    pub max: [f64; 3],
    /// Cell size [m].
    pub h: [f64; 3],
    pub periodic: [bool; 3],
    /// Whether each cell is inside the furnace (its centre is).
    pub fluid: Vec<bool>,
    /// Share of each fluid cell's volume inside the furnace, from
    /// `OPEN_SAMPLES` points per cut axis (1 for cells the walls do not
    /// cut; 0 for masked cells). The porosity of a cell the furnace wall
    /// cuts is that of its open part.
    pub open: Vec<f64>,
    /// Faces normal to x, y, z.
    pub faces: [FaceSet; 3],
    /// Outlet side: axis and whether it is the upper end.
    pub outlet: (usize, bool),
}

impl GasGrid {
    /// Builds the grid; `inside(centre)` tells whether a cell centre lies in
    /// the furnace, `inlet(face centre)` which inlet (if any) a boundary
    /// face belongs to.
    pub fn new(
        n: [usize; 3],
        min: [f64; 3],
        max: [f64; 3],
        periodic: [bool; 3],
        outlet: (usize, bool),
        inside: &dyn Fn([f64; 3]) -> bool,
        inlet: &dyn Fn([f64; 3]) -> Option<u16>,
    ) -> GasGrid {
        let h = [
            (max[0] - min[0]) / n[0] as f64,
            (max[1] - min[1]) / n[1] as f64,
            (max[2] - min[2]) / n[2] as f64,
        ];
        let empty = FaceSet {
            dims: [0; 3],
            kind: Vec::new(),
        };
        let mut g = GasGrid {
            n,
            min,
            max,
            h,
            periodic,
            fluid: Vec::new(),
            open: Vec::new(),
            faces: [empty.clone(), empty.clone(), empty],
            outlet,
        };
        let cells = n[0] * n[1] * n[2];
        g.fluid = (0..cells).map(|c| inside(g.cell_centre(c))).collect();
        g.open = (0..cells)
            .map(|c| {
                if g.fluid[c] {
                    g.open_fraction(c, inside)
                } else {
                    0.0
                }
            })
            .collect();
        for a in 0..3 {
            let mut dims = n;
            if !periodic[a] {
                dims[a] += 1;
            }
            let mut fs = FaceSet {
                dims,
                kind: vec![FaceKind::Dead; dims[0] * dims[1] * dims[2]],
            };
            for idx in 0..fs.len() {
                let f = fs.position(idx);
                let (lo, up) = g.face_cells(a, f);
                let lf = lo.is_some_and(|c| g.fluid[c]);
                let uf = up.is_some_and(|c| g.fluid[c]);
                fs.kind[idx] = match (lf, uf) {
                    (true, true) => FaceKind::Interior,
                    (false, false) => FaceKind::Dead,
                    _ => {
                        let centre = g.face_centre(a, f);
                        if let Some(k) = inlet(centre) {
                            FaceKind::Inlet(k)
                        } else if a == outlet.0
                            && ((outlet.1 && up.is_none()) || (!outlet.1 && lo.is_none()))
                        {
                            FaceKind::Outlet
                        } else {
                            FaceKind::Wall
                        }
                    }
                };
            }
            g.faces[a] = fs;
        }
        g
    }

    /// Share of cell `c` inside the furnace: the share of a regular lattice
    /// of sample points (`OPEN_SAMPLES` per axis with more than one cell,
    /// one across a one-cell-deep axis) that `inside` accepts; at least one
    /// sample's worth, since the centre is inside.
    fn open_fraction(&self, c: usize, inside: &dyn Fn([f64; 3]) -> bool) -> f64 {
        let p = self.cell_position(c);
        let m = self.n.map(|n| if n > 1 { OPEN_SAMPLES } else { 1 });
        let (mut hit, mut all) = (0usize, 0usize);
        for k in 0..m[2] {
            for j in 0..m[1] {
                for i in 0..m[0] {
                    let q = [i, j, k];
                    let x = [0, 1, 2].map(|a| {
                        self.min[a] + (p[a] as f64 + (q[a] as f64 + 0.5) / m[a] as f64) * self.h[a]
                    });
                    all += 1;
                    if inside(x) {
                        hit += 1;
                    }
                }
            }
        }
        hit.max(1) as f64 / all as f64
    }

    /// Number of cells.
    #[inline]
    pub fn cells(&self) -> usize {
        self.fluid.len()
    }

    /// Volume of a cell [m^3].
    #[inline]
    pub fn cell_volume(&self) -> f64 {
        self.h[0] * self.h[1] * self.h[2]
    }

    /// Area of a face normal to axis `a` [m^2].
    #[inline]
    pub fn face_area(&self, a: usize) -> f64 {
        self.h[(a + 1) % 3] * self.h[(a + 2) % 3]
    }

    #[inline]
    pub fn cell(&self, c: [usize; 3]) -> usize {
        c[0] + self.n[0] * (c[1] + self.n[1] * c[2])
    }

    #[inline]
    pub fn cell_position(&self, c: usize) -> [usize; 3] {
        let i = c % self.n[0];
        let r = c / self.n[0];
        [i, r % self.n[1], r / self.n[1]]
    }

    /// Centre of cell `c` [m].
    pub fn cell_centre(&self, c: usize) -> [f64; 3] {
        let p = self.cell_position(c);
        [0, 1, 2].map(|a| self.min[a] + (p[a] as f64 + 0.5) * self.h[a])
    }

    /// Centre of face `f` normal to axis `a` [m].
    pub fn face_centre(&self, a: usize, f: [usize; 3]) -> [f64; 3] {
        [0, 1, 2].map(|b| {
            if b == a {
                self.min[b] + f[b] as f64 * self.h[b]
            } else {
                self.min[b] + (f[b] as f64 + 0.5) * self.h[b]
            }
        })
    }

    /// Cells below and above face `f` along axis `a` (`None` beyond a
    /// non-periodic end).
    #[inline]
    pub fn face_cells(&self, a: usize, f: [usize; 3]) -> (Option<usize>, Option<usize>) {
        let na = self.n[a];
        let lower = if f[a] == 0 {
            if self.periodic[a] {
                let mut c = f;
                c[a] = na - 1;
                Some(self.cell(c))
            } else {
                None
            }
        } else {
            let mut c = f;
            c[a] -= 1;
            Some(self.cell(c))
        };
        let upper = if f[a] >= na { None } else { Some(self.cell(f)) };
        (lower, upper)
    }

    /// Lower and upper face (along axis `a`) of cell position `c`.
    #[inline]
    pub fn cell_faces(&self, a: usize, c: [usize; 3]) -> (usize, usize) {
        let fs = &self.faces[a];
        let lo = fs.index(c);
        let mut u = c;
        u[a] += 1;
        if u[a] == self.n[a] && self.periodic[a] {
            u[a] = 0;
        }
        (lo, fs.index(u))
    }

    /// Shifts a position index by `d` (-1 or +1) along axis `b`, wrapping
    /// on a periodic axis; `None` past a non-periodic end of `len`.
    #[inline]
    pub fn shift(&self, b: usize, mut p: [usize; 3], d: i64, len: usize) -> Option<[usize; 3]> {
        let v = p[b] as i64 + d;
        if v < 0 || v >= len as i64 {
            if self.periodic[b] {
                p[b] = v.rem_euclid(len as i64) as usize;
                Some(p)
            } else {
                None
            }
        } else {
            p[b] = v as usize;
            Some(p)
        }
    }

    /// Index of the cell holding the point `x` along axis `a`, clamped
    /// into the box (wrapped on a periodic axis).
    #[inline]
    pub fn locate(&self, a: usize, x: f64) -> usize {
        let s = ((x - self.min[a]) / self.h[a]).floor();
        let n = self.n[a] as i64;
        let s = if s.is_finite() { s as i64 } else { 0 };
        if self.periodic[a] {
            s.rem_euclid(n) as usize
        } else {
            s.clamp(0, n - 1) as usize
        }
    }

    /// Number of fluid cells.
    pub fn fluid_cells(&self) -> usize {
        self.fluid.iter().filter(|&&f| f).count()
    }
}

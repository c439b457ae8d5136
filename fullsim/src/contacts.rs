//! The contact set: candidate pair and wall lists with their history.
//!
//! Owns: the half neighbor list of sphere pairs and the per-sphere wall
//! candidate lists, the tangential (and, with EPSD rolling, rolling) spring of
//! every slot, the pair-force buffers of the deterministic force pass, and the
//! carrying of history across rebuilds, reorders and removals by pair
//! identity (stable ids, plus the periodic image between the two).
//! Must not: evaluate laws (see `force`), or decide when to rebuild.

use crate::Vec3;
use crate::neighbor::{NeighborList, build_neighbor_list};
use crate::particles::ParticleSet;
use crate::walls::WallSet;
use rayon::prelude::*;
use rustc_hash::FxHashMap;

/// Identity of a sphere pair that survives renumbering: the two stable ids
/// (smaller first) and the periodic image of the second relative to the
/// first, in box lengths.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
pub struct PairKey {
    pub a: u64,
    pub b: u64,
    pub image: [i32; 3],
}

/// Identity of a sphere-wall contact: stable sphere id and primitive index.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize, serde::Deserialize,
)]
pub struct WallKey {
    pub id: u64,
    pub prim: u32,
}

/// History of one contact, oriented from the first member of its key.
#[derive(Clone, Copy, Debug, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct History {
    /// Accumulated tangential displacement [m].
    pub spring: [f64; 3],
    /// Stored EPSD rolling spring torque [N m] (zero without EPSD).
    pub roll: [f64; 3],
}

/// Contact history detached from any list: what a checkpoint stores and what
/// a rebuild carries over.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct HistoryMap {
    pub pairs: Vec<(PairKey, History)>,
    pub walls: Vec<(WallKey, History)>,
}

/// Lists, history and buffers of every candidate contact.
#[derive(Debug, Default)]
pub struct ContactSet {
    pub list: NeighborList,
    /// Tangential spring per pair slot, oriented from i (the owner) [m].
    pub spring: Vec<Vec3>,
    /// EPSD rolling spring per pair slot [N m]; empty unless EPSD is on.
    pub roll: Vec<Vec3>,
    /// Force on the second sphere of each slot, written by the force pass [N].
    pub force_j: Vec<Vec3>,
    /// Torque on the second sphere of each slot [N m].
    pub torque_j: Vec<Vec3>,
    /// Whether the slot's pair touched in the last force pass (its
    /// `force_j`/`torque_j` are valid only then).
    pub active: Vec<u8>,
    /// Wall candidates of owned sphere i: `wall_prim[wall_start[i]..wall_start[i+1]]`.
    pub wall_start: Vec<u32>,
    pub wall_prim: Vec<u32>,
    pub wall_spring: Vec<Vec3>,
    pub wall_roll: Vec<Vec3>,
    /// Whether rolling springs are kept (EPSD on).
    pub with_roll: bool,
    /// Rolling resistance limit `mu_r F_n R_j` of the second sphere of each
    /// slot [N m]; empty unless the constant-torque model is on.
    pub limit_j: Vec<f64>,
    /// Whether `limit_j` is kept (constant-torque rolling on).
    pub with_limit: bool,
}

/// Image code of every sphere (owned and ghost) for pair keys; empty without
/// periodic boundaries.
pub type ImageCodes<'a> = &'a [[i32; 3]];

impl ContactSet {
    pub fn new(with_roll: bool) -> Self {
        ContactSet {
            with_roll,
            ..Default::default()
        }
    }

    /// Detaches the current history (non-zero springs only) by identity.
    pub fn history(&self, particles: &ParticleSet, images: ImageCodes) -> HistoryMap {
        let mut map = HistoryMap::default();
        let owned = self.list.start.len().saturating_sub(1);
        for i in 0..owned {
            for k in self.list.range(i) {
                let s = self.spring[k];
                let r = if self.with_roll {
                    self.roll[k]
                } else {
                    Vec3::zeros()
                };
                if s == Vec3::zeros() && r == Vec3::zeros() {
                    continue;
                }
                let j = self.list.nbr[k] as usize;
                let (key, flip) = pair_key(particles, images, i, j);
                let sign = if flip { -1.0 } else { 1.0 };
                map.pairs.push((
                    key,
                    History {
                        spring: (s * sign).into(),
                        roll: (r * sign).into(),
                    },
                ));
            }
            for k in self.wall_start[i] as usize..self.wall_start[i + 1] as usize {
                let s = self.wall_spring[k];
                let r = if self.with_roll {
                    self.wall_roll[k]
                } else {
                    Vec3::zeros()
                };
                if s == Vec3::zeros() && r == Vec3::zeros() {
                    continue;
                }
                let key = WallKey {
                    id: particles.id[i],
                    prim: self.wall_prim[k],
                };
                map.walls.push((
                    key,
                    History {
                        spring: s.into(),
                        roll: r.into(),
                    },
                ));
            }
        }
        map.pairs.sort_unstable_by(|a, b| a.0.cmp(&b.0));
        map.walls.sort_unstable_by(|a, b| a.0.cmp(&b.0));
        map
    }

    /// Rebuilds every list for the current positions and fills the new slots
    /// from `history`.
    pub fn rebuild(
        &mut self,
        particles: &ParticleSet,
        walls: &WallSet,
        ghost_src: &[u32],
        images: ImageCodes,
        skin: f64,
        max_radius: f64,
        history: &HistoryMap,
    ) {
        self.list = build_neighbor_list(particles, ghost_src, skin, max_radius);
        let slots = self.list.slots();
        self.spring = vec![Vec3::zeros(); slots];
        self.force_j = vec![Vec3::zeros(); slots];
        self.torque_j = vec![Vec3::zeros(); slots];
        self.active = vec![0; slots];
        self.roll = if self.with_roll {
            vec![Vec3::zeros(); slots]
        } else {
            Vec::new()
        };
        self.limit_j = if self.with_limit {
            vec![0.0; slots]
        } else {
            Vec::new()
        };
        self.build_wall_lists(particles, walls, skin);
        if history.pairs.is_empty() && history.walls.is_empty() {
            return;
        }
        let pair_map: FxHashMap<PairKey, History> = history.pairs.iter().copied().collect();
        let owned = particles.owned();
        for i in 0..owned {
            for k in self.list.range(i) {
                let j = self.list.nbr[k] as usize;
                let (key, flip) = pair_key(particles, images, i, j);
                if let Some(h) = pair_map.get(&key) {
                    let sign = if flip { -1.0 } else { 1.0 };
                    // Marked active so the next pass clears the history if
                    // the pair has separated since.
                    self.active[k] = 1;
                    self.spring[k] = Vec3::from(h.spring) * sign;
                    if self.with_roll {
                        self.roll[k] = Vec3::from(h.roll) * sign;
                    }
                }
            }
        }
        let wall_map: FxHashMap<WallKey, History> = history.walls.iter().copied().collect();
        for i in 0..owned {
            for k in self.wall_start[i] as usize..self.wall_start[i + 1] as usize {
                let key = WallKey {
                    id: particles.id[i],
                    prim: self.wall_prim[k],
                };
                if let Some(h) = wall_map.get(&key) {
                    self.wall_spring[k] = Vec3::from(h.spring);
                    if self.with_roll {
                        self.wall_roll[k] = Vec3::from(h.roll);
                    }
                }
            }
        }
    }

    fn build_wall_lists(&mut self, particles: &ParticleSet, walls: &WallSet, skin: f64) {
        let owned = particles.owned();
        // PERF: every primitive is tested against every sphere at a rebuild;
        // fine for planes and profiles (tens of primitives). Large STL meshes
        // would want the primitives binned in the cell grid.
        let per: Vec<Vec<u32>> = (0..owned)
            .into_par_iter()
            .with_min_len(1024)
            .map(|i| {
                let (c, r) = (particles.pos[i], particles.radius[i] + skin);
                (0..walls.prims.len())
                    .filter(|&p| walls.contact(p, &c, r).is_some())
                    .map(|p| p as u32)
                    .collect()
            })
            .collect();
        self.wall_start = Vec::with_capacity(owned + 1);
        self.wall_start.push(0);
        self.wall_prim.clear();
        for list in &per {
            self.wall_prim.extend_from_slice(list);
            self.wall_start.push(self.wall_prim.len() as u32);
        }
        let n = self.wall_prim.len();
        self.wall_spring = vec![Vec3::zeros(); n];
        self.wall_roll = if self.with_roll {
            vec![Vec3::zeros(); n]
        } else {
            Vec::new()
        };
    }

    /// Bytes held by the lists and history per owned sphere (for `check`).
    pub fn bytes(&self) -> usize {
        let v = std::mem::size_of::<Vec3>();
        self.list.nbr.len()
            * (4 + 4
                + 3 * v
                + if self.with_roll { v } else { 0 }
                + if self.with_limit { 8 } else { 0 })
            + self.list.start.len() * 4
            + self.list.rev_start.len() * 4
            + self.wall_prim.len() * (4 + v + if self.with_roll { v } else { 0 })
            + self.wall_start.len() * 4
    }
}

/// Key of the pair (i, j) and whether i is the second member of the key.
#[inline]
fn pair_key(particles: &ParticleSet, images: ImageCodes, i: usize, j: usize) -> (PairKey, bool) {
    let (ia, ja) = (particles.id[i], particles.id[j]);
    let m = if images.is_empty() {
        [0; 3]
    } else {
        let (ci, cj) = (images[i], images[j]);
        [ci[0] - cj[0], ci[1] - cj[1], ci[2] - cj[2]]
    };
    if ia < ja {
        (
            PairKey {
                a: ia,
                b: ja,
                image: m,
            },
            false,
        )
    } else {
        (
            PairKey {
                a: ja,
                b: ia,
                image: [-m[0], -m[1], -m[2]],
            },
            true,
        )
    }
}

//! The contact set: candidate pair and wall lists with their history.
//!
//! Owns: the neighbor list of sphere pairs and the per-sphere wall
//! candidate lists, the tangential (and, with EPSD rolling, rolling) spring
//! and the dashpot predictor of every slot, the scatter buffers of the
//! force pass, and the carrying of history across rebuilds, reorders and
//! removals by pair identity (stable ids, plus the periodic image between
//! the two).
//! Must not: evaluate laws (see `force`), or decide when to rebuild.

use crate::Vec3;
use crate::neighbor::{NeighborList, rebuild_neighbor_list};
use crate::particles::ParticleSet;
use crate::walls::WallSet;
use rayon::prelude::*;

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
    /// Dashpot predictor state of the last step, `v_n - dt F_n / m*` [m/s]
    /// (see `hoogoven_core::contact::contact_force`); the same from either
    /// member.
    #[serde(default)]
    pub predictor: f64,
}

/// Contact history detached from any list: what a checkpoint stores.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct HistoryMap {
    pub pairs: Vec<(PairKey, History)>,
    pub walls: Vec<(WallKey, History)>,
}

/// Contact history carried across a rebuild, by row: the contacts of the
/// pair member with the smaller stable id sit in that member's row (its
/// owned index before the rebuild), so a new slot finds its history by
/// searching one short row, as LAMMPS `fix neigh/history` does.
#[derive(Clone, Debug, Default)]
pub struct CarriedHistory {
    /// Pair records of old owned sphere `o`: `pairs[start[o]..start[o+1]]`,
    /// each the partner's stable id, the key's image and the history
    /// oriented as the key.
    start: Vec<u32>,
    pairs: Vec<(u64, [i32; 3], History)>,
    /// Wall records of old owned sphere `o`: primitive and history.
    wall_start: Vec<u32>,
    walls: Vec<(u32, History)>,
}

impl CarriedHistory {
    fn is_empty(&self) -> bool {
        self.pairs.is_empty() && self.walls.is_empty()
    }

    /// Groups keyed records by the owned index `home(id)` of their first
    /// member (a counting sort; records of ids not present are dropped).
    fn from_records(
        owned: usize,
        pairs: impl Iterator<Item = (usize, u64, [i32; 3], History)> + Clone,
        walls: impl Iterator<Item = (usize, u32, History)> + Clone,
    ) -> Self {
        let mut c = CarriedHistory {
            start: vec![0; owned + 1],
            wall_start: vec![0; owned + 1],
            ..Default::default()
        };
        for (o, ..) in pairs.clone() {
            c.start[o + 1] += 1;
        }
        for (o, ..) in walls.clone() {
            c.wall_start[o + 1] += 1;
        }
        for o in 0..owned {
            c.start[o + 1] += c.start[o];
            c.wall_start[o + 1] += c.wall_start[o];
        }
        let none = (0, [0; 3], History::default());
        c.pairs = vec![none; c.start[owned] as usize];
        c.walls = vec![(0, History::default()); c.wall_start[owned] as usize];
        let mut fill = c.start.clone();
        for (o, b, img, h) in pairs {
            c.pairs[fill[o] as usize] = (b, img, h);
            fill[o] += 1;
        }
        let mut fill = c.wall_start.clone();
        for (o, prim, h) in walls {
            c.walls[fill[o] as usize] = (prim, h);
            fill[o] += 1;
        }
        c
    }

    /// The carried history of a checkpoint, for the spheres as they are now
    /// (before the rebuild that reads it).
    pub fn from_map(map: &HistoryMap, particles: &ParticleSet) -> Self {
        let owned = particles.owned();
        let mut by_id: Vec<(u64, u32)> = (0..owned).map(|i| (particles.id[i], i as u32)).collect();
        by_id.sort_unstable();
        let home = |id: u64| {
            by_id
                .binary_search_by_key(&id, |e| e.0)
                .ok()
                .map(|k| by_id[k].1 as usize)
        };
        CarriedHistory::from_records(
            owned,
            map.pairs
                .iter()
                .filter_map(|(k, h)| home(k.a).map(|o| (o, k.b, k.image, *h))),
            map.walls
                .iter()
                .filter_map(|(k, h)| home(k.id).map(|o| (o, k.prim, *h))),
        )
    }

    fn pair(&self, old: u32, partner: u64, image: [i32; 3]) -> Option<&History> {
        let o = old as usize;
        if o + 1 >= self.start.len() {
            return None;
        }
        self.pairs[self.start[o] as usize..self.start[o + 1] as usize]
            .iter()
            .find(|e| e.0 == partner && e.1 == image)
            .map(|e| &e.2)
    }

    fn wall(&self, old: u32, prim: u32) -> Option<&History> {
        let o = old as usize;
        if o + 1 >= self.wall_start.len() {
            return None;
        }
        self.walls[self.wall_start[o] as usize..self.wall_start[o + 1] as usize]
            .iter()
            .find(|e| e.0 == prim)
            .map(|e| &e.1)
    }
}

/// Slot flags of the force pass.
pub mod flag {
    /// The pair touched in the last force pass (its history is live).
    pub const TOUCH: u8 = 1;
    /// The contact sat at the Coulomb limit in the last pass.
    pub const SLIDING: u8 = 2;
}

/// Lists, history and scatter buffers of every candidate contact.
#[derive(Debug, Default)]
pub struct ContactSet {
    pub list: NeighborList,
    /// Tangential spring per pair slot, oriented from the row's sphere [m].
    pub spring: Vec<Vec3>,
    /// Dashpot predictor state per pair slot [m/s].
    pub predictor: Vec<f64>,
    /// EPSD rolling spring per pair slot [N m]; empty unless EPSD is on.
    pub roll: Vec<Vec3>,
    /// [`flag`]s of each pair slot.
    pub active: Vec<u8>,
    /// Wall candidates of row position `r` (the list's row layout; ghost
    /// rows have none): `wall_prim[wall_start[r]..wall_start[r+1]]`.
    pub wall_start: Vec<u32>,
    pub wall_prim: Vec<u32>,
    pub wall_spring: Vec<Vec3>,
    pub wall_predictor: Vec<f64>,
    pub wall_roll: Vec<Vec3>,
    /// [`flag`]s of each wall slot.
    pub wall_active: Vec<u8>,
    /// Normal force the last force pass applied through each wall slot
    /// [N] (elastic and damping; 0 where the slot did not touch, or its
    /// contact was merged into another of the same wall).
    pub wall_normal: Vec<f64>,
    /// Whether rolling springs are kept (EPSD on).
    pub with_roll: bool,
    /// Whether constant-torque rolling limits are gathered.
    pub with_limit: bool,
    /// Per-sphere force, torque and rolling limit written by the force pass.
    pub(crate) scatter: Vec<crate::force::Scatter>,
    /// Per-sphere records the pass reads, packed from the columns.
    pub(crate) near: Vec<crate::force::Near>,
    pub(crate) kin: Vec<crate::force::Kin>,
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

    /// Wall slots of sphere `a` (empty for a ghost).
    #[inline]
    pub fn wall_range(&self, a: usize) -> core::ops::Range<usize> {
        match self.list.row_of.get(a) {
            Some(&r) if (r as usize) + 1 < self.wall_start.len() => {
                self.wall_start[r as usize] as usize..self.wall_start[r as usize + 1] as usize
            }
            _ => 0..0,
        }
    }

    fn slot_history(&self, k: usize, sign: f64) -> History {
        let r = if self.with_roll {
            self.roll[k]
        } else {
            Vec3::zeros()
        };
        History {
            spring: (self.spring[k] * sign).into(),
            roll: (r * sign).into(),
            predictor: self.predictor[k],
        }
    }

    fn wall_history(&self, k: usize) -> History {
        History {
            spring: self.wall_spring[k].into(),
            roll: if self.with_roll {
                self.wall_roll[k].into()
            } else {
                [0.0; 3]
            },
            predictor: self.wall_predictor[k],
        }
    }

    /// Detaches the live history (contacts touching in the last pass) by
    /// identity, sorted by key (for checkpoints).
    pub fn history(&self, particles: &ParticleSet, images: ImageCodes) -> HistoryMap {
        let mut map = HistoryMap::default();
        let rows = self.list.rows().min(particles.len());
        for a in 0..rows {
            for k in self.list.range(a) {
                if self.active[k] & flag::TOUCH == 0 {
                    continue;
                }
                let b = self.list.nbr[k] as usize;
                let (key, flip) = pair_key(particles, images, a, b);
                map.pairs
                    .push((key, self.slot_history(k, if flip { -1.0 } else { 1.0 })));
            }
        }
        let owned = self.list.rows().min(particles.owned());
        for i in 0..owned {
            for k in self.wall_range(i) {
                if self.wall_active[k] & flag::TOUCH == 0 {
                    continue;
                }
                let key = WallKey {
                    id: particles.id[i],
                    prim: self.wall_prim[k],
                };
                map.walls.push((key, self.wall_history(k)));
            }
        }
        map.pairs.sort_unstable_by(|a, b| a.0.cmp(&b.0));
        map.walls.sort_unstable_by(|a, b| a.0.cmp(&b.0));
        map
    }

    /// Detaches the live history by row of its first member's owned index,
    /// for the rebuild that follows (no sorting, no hashing).
    pub fn carry(
        &self,
        particles: &ParticleSet,
        ghost_src: &[u32],
        images: ImageCodes,
    ) -> CarriedHistory {
        let owned = particles.owned();
        let rows = self.list.rows().min(particles.len());
        let src = |a: usize| {
            if a < owned {
                a
            } else {
                ghost_src[a - owned] as usize
            }
        };
        let pairs = (0..rows).flat_map(|a| {
            self.list
                .range(a)
                .filter(|&k| self.active[k] & flag::TOUCH != 0)
                .map(move |k| {
                    let b = self.list.nbr[k] as usize;
                    let (key, flip) = pair_key(particles, images, a, b);
                    let home = if flip { b } else { a };
                    let h = self.slot_history(k, if flip { -1.0 } else { 1.0 });
                    (src(home), key.b, key.image, h)
                })
        });
        let wrows = rows.min(owned);
        let walls = (0..wrows).flat_map(|i| {
            self.wall_range(i)
                .filter(|&k| self.wall_active[k] & flag::TOUCH != 0)
                .map(move |k| (i, self.wall_prim[k], self.wall_history(k)))
        });
        CarriedHistory::from_records(owned, pairs, walls)
    }

    /// Rebuilds every list for the current positions and fills the new slots
    /// from `history`, whose rows are indexed by the owned index before the
    /// rebuild's changes: `old_of[i]` is that index of today's owned sphere
    /// `i` (`u32::MAX` for a sphere new since).
    #[allow(clippy::too_many_arguments)]
    pub fn rebuild(
        &mut self,
        particles: &ParticleSet,
        walls: &WallSet,
        ghost_src: &[u32],
        images: ImageCodes,
        skin: f64,
        max_radius: f64,
        history: &CarriedHistory,
        old_of: &[u32],
    ) {
        rebuild_neighbor_list(&mut self.list, particles, ghost_src, skin, max_radius);
        let slots = self.list.slots();
        let reset = |v: &mut Vec<Vec3>, n: usize, on: bool| {
            v.clear();
            if on {
                v.resize(n, Vec3::zeros());
            }
        };
        reset(&mut self.spring, slots, true);
        reset(&mut self.roll, slots, self.with_roll);
        self.predictor.clear();
        self.predictor.resize(slots, 0.0);
        self.active.clear();
        self.active.resize(slots, 0);
        self.build_wall_lists(particles, walls, skin);
        let total = particles.len();
        self.scatter.resize_with(total, Default::default);
        self.near.resize(total, Default::default());
        self.kin.resize(total, Default::default());
        if history.is_empty() {
            return;
        }
        let owned = particles.owned();
        let src = |a: usize| {
            if a < owned {
                a
            } else {
                ghost_src[a - owned] as usize
            }
        };
        let old = |a: usize| old_of.get(src(a)).copied().unwrap_or(u32::MAX);
        // Fill the pair slots row by row, in parallel (each row's slots are
        // its own).
        let list = &self.list;
        let with_roll = self.with_roll;
        let mut rows: Vec<(usize, &mut [Vec3], &mut [f64], &mut [u8], &mut [Vec3])> =
            Vec::with_capacity(total);
        {
            let (mut sp, mut pr, mut ac, mut ro) = (
                &mut self.spring[..],
                &mut self.predictor[..],
                &mut self.active[..],
                &mut self.roll[..],
            );
            for &a in &list.slab_rows {
                let a = a as usize;
                let n = list.range(a).len();
                let (s1, s2) = sp.split_at_mut(n);
                let (p1, p2) = pr.split_at_mut(n);
                let (a1, a2) = ac.split_at_mut(n);
                let (r1, r2) = ro.split_at_mut(if with_roll { n } else { 0 });
                rows.push((a, s1, p1, a1, r1));
                (sp, pr, ac, ro) = (s2, p2, a2, r2);
            }
        }
        rows.into_par_iter()
            .with_min_len(512)
            .for_each(|(a, sp, pr, ac, ro)| {
                for (s, k) in list.range(a).enumerate() {
                    let b = list.nbr[k] as usize;
                    let (key, flip) = pair_key(particles, images, a, b);
                    let home = if flip { b } else { a };
                    let o = old(home);
                    if o == u32::MAX {
                        continue;
                    }
                    if let Some(h) = history.pair(o, key.b, key.image) {
                        let sign = if flip { -1.0 } else { 1.0 };
                        // Marked touching so the next pass clears the history
                        // if the pair has separated since.
                        ac[s] = flag::TOUCH;
                        sp[s] = Vec3::from(h.spring) * sign;
                        pr[s] = h.predictor;
                        if with_roll {
                            ro[s] = Vec3::from(h.roll) * sign;
                        }
                    }
                }
            });
        for i in 0..owned {
            let o = old(i);
            if o == u32::MAX {
                continue;
            }
            for k in self.wall_range(i) {
                if let Some(h) = history.wall(o, self.wall_prim[k]) {
                    self.wall_active[k] = flag::TOUCH;
                    self.wall_spring[k] = Vec3::from(h.spring);
                    self.wall_predictor[k] = h.predictor;
                    if self.with_roll {
                        self.wall_roll[k] = Vec3::from(h.roll);
                    }
                }
            }
        }
    }

    fn build_wall_lists(&mut self, particles: &ParticleSet, walls: &WallSet, skin: f64) {
        let owned = particles.owned();
        let rows = &self.list.slab_rows;
        self.wall_start.clear();
        self.wall_start.push(0);
        self.wall_prim.clear();
        if !walls.prims.is_empty() {
            // PERF: every primitive is tested against every sphere at a
            // rebuild; fine for planes and profiles (tens of primitives).
            // Large STL meshes would want the primitives binned in the cell
            // grid.
            let per: Vec<Vec<u32>> = rows
                .par_iter()
                .with_min_len(1024)
                .map(|&i| {
                    let i = i as usize;
                    if i >= owned {
                        return Vec::new();
                    }
                    let (c, r) = (particles.pos[i], particles.radius[i] + skin);
                    (0..walls.prims.len())
                        .filter(|&p| walls.contact(p, &c, r).is_some())
                        .map(|p| p as u32)
                        .collect()
                })
                .collect();
            for list in &per {
                self.wall_prim.extend_from_slice(list);
                self.wall_start.push(self.wall_prim.len() as u32);
            }
        } else {
            self.wall_start.resize(rows.len() + 1, 0);
        }
        let n = self.wall_prim.len();
        self.wall_spring.clear();
        self.wall_spring.resize(n, Vec3::zeros());
        self.wall_predictor.clear();
        self.wall_predictor.resize(n, 0.0);
        self.wall_active.clear();
        self.wall_active.resize(n, 0);
        self.wall_normal.clear();
        self.wall_normal.resize(n, 0.0);
        self.wall_roll.clear();
        if self.with_roll {
            self.wall_roll.resize(n, Vec3::zeros());
        }
    }

    /// Bytes held by the lists and history (for `check` and `bench`).
    pub fn bytes(&self) -> usize {
        let v = std::mem::size_of::<Vec3>();
        let roll = if self.with_roll { v } else { 0 };
        self.list.nbr.len() * (4 + v + 8 + 1 + roll)
            + self.list.start.len() * 4
            + self.list.slab_rows.len() * 4
            + self.wall_prim.len() * (4 + v + 8 + 1 + roll)
            + self.wall_start.len() * 4
            + self.list.row_of.len() * 4
    }

    /// Bytes of the pass's per-sphere records (force scatter, and the
    /// packed position and velocity records it reads; working columns of
    /// the pass, not list or history).
    pub fn pass_record_bytes(&self) -> usize {
        self.scatter.len() * std::mem::size_of::<crate::force::Scatter>()
            + self.near.len() * std::mem::size_of::<crate::force::Near>()
            + self.kin.len() * std::mem::size_of::<crate::force::Kin>()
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

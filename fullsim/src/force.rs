//! The contact force pass: every candidate pair and wall contact evaluated
//! with the one kernel of `hoogoven-core`, forces scattered straight onto
//! both spheres, in parallel, with the same bits for any thread count.
//!
//! Owns: contact kinematics (normal, overlap, contact-point velocity, lever
//! arms), the rolling-resistance slot (monomorphised once per run), the
//! grouping of a sphere's contacts with one wall, the slab-coloured scatter
//! of forces, and the contact statistics computed on demand.
//! Must not: integrate, rebuild lists, or allocate in a step.
//!
//! NOTE: determinism. The list puts each pair in the row of the member that
//! comes first in slab order, and slabs are at least one interaction range
//! wide, so a row writes only to spheres of its own slab and the next. Even
//! slabs run in parallel, then odd slabs; within a slab the rows run in
//! index order. So every sphere's force is summed in an order fixed by the
//! positions at the last rebuild (its own slab's rows in index order, then
//! the previous slab's), never by the scheduler or the thread count. The
//! scatter goes through relaxed atomic loads and stores (plain moves on
//! x86): no two threads ever touch one sphere within a colour, and the
//! colours are separated by a join.

use crate::Vec3;
use crate::contacts::{ContactSet, flag};
use crate::materials::MaterialTable;
use crate::particles::{MaterialId, NO_BODY, ParticleSet};
use crate::walls::{PrimitiveContact, WallSet};
use hoogoven_core::contact::{
    ContactKinematics, EpsdContact, KernelHistory, KernelLanes, PairConstants, Sqrt,
    contact_force_lanes, contact_force_with, epsd_rolling_inertia, epsd_rolling_stiffness,
    hertz_normal_force,
};
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering::Relaxed};

/// Rolling resistance sub-model (a contact slot with a real "none").
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "model", rename_all = "snake_case")]
pub enum RollingModel {
    /// No rolling resistance: no rolling torque and no rolling history.
    None,
    /// EDEM standard constant directional torque.
    ConstantTorque,
    /// Elastic-plastic spring-dashpot (Ai et al. 2011, type C).
    Epsd {
        /// Rolling dashpot damping ratio eta [-].
        damping_ratio: f64,
    },
}

/// Diagnostics of the contacts of the current state.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactStats {
    /// Pair contacts in touch.
    pub pair_contacts: u64,
    /// Wall contacts in touch.
    pub wall_contacts: u64,
    /// Contacts at the Coulomb limit in the last pass.
    pub sliding: u64,
    /// Largest overlap divided by the smaller radius of its contact [-].
    pub max_overlap_ratio: f64,
    /// Elastic energy stored in the normal springs, `2/5 F_el delta` [J].
    pub elastic_energy: f64,
}

impl ContactStats {
    fn merge(mut self, o: ContactStats) -> Self {
        self.pair_contacts += o.pair_contacts;
        self.wall_contacts += o.wall_contacts;
        self.sliding += o.sliding;
        self.max_overlap_ratio = self.max_overlap_ratio.max(o.max_overlap_ratio);
        self.elastic_energy += o.elastic_energy;
        self
    }
}

/// One sphere's scatter record: force (3), torque (3) and constant-torque
/// rolling limit (1), as f64 bits, on one cache line.
#[derive(Debug, Default)]
#[repr(align(64))]
pub struct Scatter([AtomicU64; 8]);

impl Scatter {
    #[inline(always)]
    fn add(&self, k: usize, x: f64) {
        let c = &self.0[k];
        c.store((f64::from_bits(c.load(Relaxed)) + x).to_bits(), Relaxed);
    }

    #[inline(always)]
    fn add3(&self, k: usize, v: &Vec3) {
        self.add(k, v.x);
        self.add(k + 1, v.y);
        self.add(k + 2, v.z);
    }

    /// Reads and clears the record (a load and a store: no locked
    /// read-modify-write, the pass owns the record here).
    #[inline(always)]
    fn take(&self, k: usize) -> f64 {
        let v = self.0[k].load(Relaxed);
        self.0[k].store(0, Relaxed);
        f64::from_bits(v)
    }
}

/// What the distance filter reads of a sphere: position and radius, half a
/// cache line (packed at the start of every pass from the sphere columns).
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(32))]
pub struct Near {
    pos: [f64; 3],
    radius: f64,
}

/// What the kernel reads of a sphere besides [`Near`]: velocity, mass, spin,
/// material and whether it is a free sphere (no clump), one cache line.
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(64))]
pub struct Kin {
    vel: [f64; 3],
    mass: f64,
    omega: [f64; 3],
    material: MaterialId,
    free: bool,
}

/// Fills the pass's sphere records from the columns of `p`.
fn pack(p: &ParticleSet, near: &mut [Near], kin: &mut [Kin]) {
    const CHUNK: usize = 2048;
    let n = p.len();
    near[..n]
        .par_chunks_mut(CHUNK)
        .zip(kin[..n].par_chunks_mut(CHUNK))
        .enumerate()
        .for_each(|(c, (near, kin))| {
            let i0 = c * CHUNK;
            for (k, (nr, kn)) in near.iter_mut().zip(kin.iter_mut()).enumerate() {
                let i = i0 + k;
                let (x, v, w) = (p.pos[i], p.vel[i], p.omega[i]);
                *nr = Near {
                    pos: [x.x, x.y, x.z],
                    radius: p.radius[i],
                };
                *kn = Kin {
                    vel: [v.x, v.y, v.z],
                    mass: p.mass[i],
                    omega: [w.x, w.y, w.z],
                    material: p.material[i],
                    free: p.body[i] == NO_BODY,
                };
            }
        });
}

/// Asks the processor to bring `r`'s cache line into L1 (a hint: no bits
/// change, nothing is read architecturally).
#[inline(always)]
fn prefetch<T>(r: &T) {
    #[cfg(target_arch = "x86_64")]
    prefetch_hint::<{ core::arch::x86_64::_MM_HINT_T0 }, T>(r);
    #[cfg(not(target_arch = "x86_64"))]
    let _ = r;
}

/// As [`prefetch`], into L2.
#[inline(always)]
fn prefetch_l2<T>(r: &T) {
    #[cfg(target_arch = "x86_64")]
    prefetch_hint::<{ core::arch::x86_64::_MM_HINT_T1 }, T>(r);
    #[cfg(not(target_arch = "x86_64"))]
    let _ = r;
}

#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn prefetch_hint<const HINT: i32, T>(r: &T) {
    // SAFETY: a prefetch of a valid reference's address cannot fault and
    // has no architectural effect.
    #[allow(unsafe_code)]
    unsafe {
        core::arch::x86_64::_mm_prefetch::<HINT>((r as *const T).cast::<i8>());
    }
}

/// Everything the pass reads.
pub struct ForceInputs<'a> {
    pub particles: &'a ParticleSet,
    pub walls: &'a WallSet,
    pub materials: &'a MaterialTable,
    pub rolling: RollingModel,
    pub dt: f64,
    /// Instruction set of the pass ([`SimdPath::available`]).
    pub simd: SimdPath,
}

/// The rolling-resistance slot, chosen once per pass.
trait Rolling: Sync {
    /// Whether constant-torque limits are gathered.
    const LIMIT: bool;
    /// Rolling torque on i of one contact (`j = None`: a wall); none by
    /// default.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn torque(
        &self,
        _mu_r: f64,
        _out: &hoogoven_core::contact::KernelOutput,
        _overlap: f64,
        _r_eff: f64,
        _n: &Vec3,
        _i: Side,
        _j: Option<Side>,
        _spring: &mut Vec3,
        _dt: f64,
    ) -> Vec3 {
        Vec3::zeros()
    }
}

/// One body of a contact, as the rolling models see it.
#[derive(Clone, Copy)]
struct Side {
    omega: Vec3,
    mass: f64,
    radius: f64,
}

struct NoRolling;
impl Rolling for NoRolling {
    const LIMIT: bool = false;
}

/// NOTE: the constant torque is resolved per body after the pass from the
/// gathered limits ([`crate::integrate::resolve_constant_torque`]).
struct ConstantTorque;
impl Rolling for ConstantTorque {
    const LIMIT: bool = true;
}

struct Epsd(f64);
impl Rolling for Epsd {
    const LIMIT: bool = false;
    #[inline(always)]
    fn torque(
        &self,
        mu_r: f64,
        out: &hoogoven_core::contact::KernelOutput,
        overlap: f64,
        r_eff: f64,
        n: &Vec3,
        i: Side,
        j: Option<Side>,
        spring: &mut Vec3,
        dt: f64,
    ) -> Vec3 {
        let (mj, rj, wj) = j.map_or((f64::INFINITY, f64::INFINITY, Vec3::zeros()), |s| {
            (s.mass, s.radius, s.omega)
        });
        let ec = EpsdContact {
            mu_r,
            damping_ratio: self.0,
            r_eff,
            stiffness: epsd_rolling_stiffness(out.elastic_normal_force / overlap, mu_r, r_eff),
            inertia: epsd_rolling_inertia(i.mass, i.radius, mj, rj),
            normal_force: out.normal_force,
        };
        hoogoven_core::contact::epsd_rolling_torque(&ec, n, &(i.omega - wj), spring, dt)
    }
}

/// Evaluates every contact and writes the total contact force and torque of
/// every sphere (owned and ghost) into `force` / `torque` (overwritten).
///
/// With the constant-torque rolling model the rolling torque is not in
/// `torque`: each sphere's limit `sum mu_r F_n R_i` over its contacts is
/// written into `rolling_limit` (one per sphere, owned and ghost; empty for
/// the other models) and resolved per body once every other torque is known
/// ([`crate::integrate::resolve_constant_torque`]).
pub fn contact_forces(
    inp: &ForceInputs,
    contacts: &mut ContactSet,
    force: &mut [Vec3],
    torque: &mut [Vec3],
    rolling_limit: &mut [f64],
) {
    match inp.rolling {
        RollingModel::None => pass(inp, contacts, &NoRolling),
        RollingModel::ConstantTorque => pass(inp, contacts, &ConstantTorque),
        RollingModel::Epsd { damping_ratio } => pass(inp, contacts, &Epsd(damping_ratio)),
    }
    let total = inp.particles.len();
    let scatter = &contacts.scatter[..total];
    const CHUNK: usize = 2048;
    force[..total]
        .par_chunks_mut(CHUNK)
        .zip(torque[..total].par_chunks_mut(CHUNK))
        .zip(scatter.par_chunks(CHUNK))
        .for_each(|((f, t), s)| {
            for ((f, t), s) in f.iter_mut().zip(t.iter_mut()).zip(s) {
                *f = Vec3::new(s.take(0), s.take(1), s.take(2));
                *t = Vec3::new(s.take(3), s.take(4), s.take(5));
            }
        });
    if contacts.with_limit {
        rolling_limit[..total]
            .par_chunks_mut(CHUNK)
            .zip(scatter.par_chunks(CHUNK))
            .for_each(|(l, s)| {
                for (l, s) in l.iter_mut().zip(s) {
                    *l = s.take(6);
                }
            });
    }
}

/// Per-slot columns of a run of rows, as one `&mut` bundle.
struct Slots<'a> {
    spring: &'a mut [Vec3],
    predictor: &'a mut [f64],
    active: &'a mut [u8],
    roll: &'a mut [Vec3],
    /// Normal force the last pass applied per slot [N] (wall slots only;
    /// empty for pairs).
    normal: &'a mut [f64],
}

impl<'a> Slots<'a> {
    /// Splits off the first `n` slots.
    fn split(self, n: usize) -> (Slots<'a>, Slots<'a>) {
        let (s1, s2) = self.spring.split_at_mut(n);
        let (p1, p2) = self.predictor.split_at_mut(n);
        let (a1, a2) = self.active.split_at_mut(n);
        let (r1, r2) = self
            .roll
            .split_at_mut(if self.roll.is_empty() { 0 } else { n });
        let (n1, n2) = self
            .normal
            .split_at_mut(if self.normal.is_empty() { 0 } else { n });
        (
            Slots {
                spring: s1,
                predictor: p1,
                active: a1,
                roll: r1,
                normal: n1,
            },
            Slots {
                spring: s2,
                predictor: p2,
                active: a2,
                roll: r2,
                normal: n2,
            },
        )
    }

    /// The slots `a..b` of a bundle that starts at slot `base`.
    fn sub(&mut self, base: usize, a: usize, b: usize) -> Slots<'_> {
        let (a, b) = (a - base, b - base);
        Slots {
            spring: &mut self.spring[a..b],
            predictor: &mut self.predictor[a..b],
            active: &mut self.active[a..b],
            roll: if self.roll.is_empty() {
                &mut []
            } else {
                &mut self.roll[a..b]
            },
            normal: if self.normal.is_empty() {
                &mut []
            } else {
                &mut self.normal[a..b]
            },
        }
    }
}

/// What every slab task reads.
struct PassCtx<'a, R> {
    inp: &'a ForceInputs<'a>,
    rolling: &'a R,
    list: &'a crate::neighbor::NeighborList,
    wall_start: &'a [u32],
    wall_prim: &'a [u32],
    scatter: &'a [Scatter],
    near: &'a [Near],
    kin: &'a [Kin],
    owned: usize,
    path: SimdPath,
}

/// The instruction set of the force pass: the portable path, or AVX2 where
/// the processor has it. Both give the same bits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SimdPath {
    /// Baseline x86-64 / any processor.
    #[default]
    Portable,
    /// 256-bit vectors (x86-64 with AVX2).
    Avx2,
}

impl SimdPath {
    /// The widest path this processor runs.
    pub fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            return SimdPath::Avx2;
        }
        SimdPath::Portable
    }

    /// `requested`, or the portable path where the processor lacks it.
    pub fn available(requested: SimdPath) -> Self {
        match requested {
            SimdPath::Avx2 if SimdPath::detect() == SimdPath::Avx2 => SimdPath::Avx2,
            _ => SimdPath::Portable,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            SimdPath::Portable => "portable",
            SimdPath::Avx2 => "avx2",
        }
    }
}

fn pass<R: Rolling>(inp: &ForceInputs, contacts: &mut ContactSet, rolling: &R) {
    let ContactSet {
        list,
        spring,
        predictor,
        roll,
        active,
        wall_start,
        wall_prim,
        wall_spring,
        wall_predictor,
        wall_roll,
        wall_active,
        wall_normal,
        with_roll,
        scatter,
        near,
        kin,
        ..
    } = contacts;
    let nslab = list.slab_start.len().saturating_sub(1);
    if nslab == 0 {
        return;
    }
    pack(inp.particles, near, kin);
    let ctx = PassCtx {
        inp,
        rolling,
        list,
        wall_start,
        wall_prim,
        scatter,
        near,
        kin,
        owned: inp.particles.owned(),
        path: inp.simd,
    };
    for colour in 0..2 {
        let pairs = Slots {
            spring: &mut spring[..],
            predictor: &mut predictor[..],
            active: &mut active[..],
            roll: if *with_roll { &mut roll[..] } else { &mut [] },
            normal: &mut [],
        };
        let walls = Slots {
            spring: &mut wall_spring[..],
            predictor: &mut wall_predictor[..],
            active: &mut wall_active[..],
            roll: if *with_roll {
                &mut wall_roll[..]
            } else {
                &mut []
            },
            normal: &mut wall_normal[..],
        };
        slabs(&ctx, 0, nslab, colour, pairs, walls);
    }
}

/// Processes the slabs `lo..hi` of one colour, splitting the range (and
/// the slot columns with it) in halves run by `rayon::join`.
fn slabs<R: Rolling>(
    ctx: &PassCtx<R>,
    lo: usize,
    hi: usize,
    colour: usize,
    pairs: Slots,
    walls: Slots,
) {
    let list = ctx.list;
    // PERF: below this many rows a range's slabs run on the calling thread
    // (a join costs about a microsecond; small scenes have many thin slabs).
    const MIN_ROWS: u32 = 2048;
    if hi - lo == 1 || list.slab_start[hi] - list.slab_start[lo] < MIN_ROWS {
        let (mut pairs, mut walls) = (pairs, walls);
        for s in lo..hi {
            let r = list.slab(s);
            let np = list.start[r.end] as usize - list.start[r.start] as usize;
            let nw = ctx.wall_start[r.end] as usize - ctx.wall_start[r.start] as usize;
            let (p1, p2) = pairs.split(np);
            let (w1, w2) = walls.split(nw);
            if s % 2 == colour {
                slab(ctx, s, p1, w1);
            }
            (pairs, walls) = (p2, w2);
        }
        return;
    }
    let mid = (lo + hi) / 2;
    let (r_lo, r_mid) = (list.slab_start[lo] as usize, list.slab_start[mid] as usize);
    let (p1, p2) = pairs.split(list.start[r_mid] as usize - list.start[r_lo] as usize);
    let (w1, w2) = walls.split(ctx.wall_start[r_mid] as usize - ctx.wall_start[r_lo] as usize);
    rayon::join(
        || slabs(ctx, lo, mid, colour, p1, w1),
        || slabs(ctx, mid, hi, colour, p2, w2),
    );
}

/// The rows of slab `s`, in index order, on the vector path where the
/// processor has one (chosen once per pass; the same bits either way).
fn slab<R: Rolling>(ctx: &PassCtx<R>, s: usize, pairs: Slots, walls: Slots) {
    #[cfg(target_arch = "x86_64")]
    if ctx.path == SimdPath::Avx2 {
        // SAFETY: `SimdPath::Avx2` is chosen only where
        // `is_x86_feature_detected!("avx2")` holds (`SimdPath::detect`).
        #[allow(unsafe_code)]
        unsafe {
            return slab_avx2(ctx, s, pairs, walls);
        }
    }
    slab_body::<R>(ctx, s, pairs, walls)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn slab_avx2<R: Rolling>(ctx: &PassCtx<R>, s: usize, pairs: Slots, walls: Slots) {
    slab_body::<R>(ctx, s, pairs, walls)
}

/// Square root by the processor's instruction (vectorisable).
struct StdSqrt;
impl Sqrt for StdSqrt {
    #[inline(always)]
    fn sqrt(x: f64) -> f64 {
        x.sqrt()
    }
}

/// Contacts evaluated side by side. PERF: 8 lanes are two AVX2 vectors,
/// enough independent work to hide the latency of the square roots and
/// divisions (bench: `hoogoven bench`, dense phase).
const LANES: usize = 8;

/// Touching pair slots waiting for the kernel: slot (relative to the
/// slab's first), first and second sphere.
struct Batch {
    n: usize,
    slot: [usize; LANES],
    a: [usize; LANES],
    b: [usize; LANES],
}

std::thread_local! {
    /// The touching pairs of the slab in hand: slot, first and second
    /// sphere. Kept per worker thread and reused, so no step allocates
    /// once it has grown to the largest slab.
    static TOUCHING: std::cell::RefCell<Vec<[u32; 3]>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// Gives every worker thread of the current pool a touching-pair buffer
/// for the largest slab of `list`, so that no step allocates one (called
/// at list rebuilds).
pub(crate) fn reserve_touching(list: &crate::neighbor::NeighborList) {
    let nslab = list.slab_start.len().saturating_sub(1);
    let largest = (0..nslab)
        .map(|s| {
            let r = list.slab(s);
            list.start[r.end] as usize - list.start[r.start] as usize
        })
        .max()
        .unwrap_or(0);
    rayon::broadcast(|_| {
        TOUCHING.with_borrow_mut(|t| {
            t.clear();
            t.reserve(largest);
        })
    });
}

#[inline(always)]
fn slab_body<R: Rolling>(ctx: &PassCtx<R>, s: usize, mut pairs: Slots, mut walls: Slots) {
    let list = ctx.list;
    let rows = list.slab(s);
    let (p_base, w_base) = (
        list.start[rows.start] as usize,
        ctx.wall_start[rows.start] as usize,
    );
    // NOTE: the buffer is taken out of the thread-local and put back, not
    // used inside a closure: a closure would not inherit this function's
    // target features (the AVX2 path).
    // PERF: the records of this slab's spheres and of the next slab's (the
    // partners) are asked into L2 before the filter reads them in list
    // order, which is random within a slab (cuts the filter's misses).
    let next_end = list.slab_start[(s + 2).min(list.slab_start.len() - 1)] as usize;
    for &a in &list.slab_rows[rows.start..next_end] {
        let a = a as usize;
        prefetch_l2(&ctx.near[a]);
        prefetch_l2(&ctx.kin[a]);
        prefetch_l2(&ctx.scatter[a]);
    }
    let mut touching = TOUCHING.with_borrow_mut(std::mem::take);
    touching.clear();
    touching.resize(list.start[rows.end] as usize - p_base, [0; 3]);
    let n = touching_pairs(ctx, rows.clone(), p_base, &mut pairs, &mut touching);
    // Every lane of every field is written before the kernel reads it.
    let mut lanes = KernelLanes::<LANES>::default();
    let mut batch = Batch {
        n: 0,
        slot: [0; LANES],
        a: [0; LANES],
        b: [0; LANES],
    };
    for chunk in touching[..n].chunks(LANES) {
        batch.n = chunk.len();
        for (l, e) in chunk.iter().enumerate() {
            batch.slot[l] = e[0] as usize;
            batch.a[l] = e[1] as usize;
            batch.b[l] = e[2] as usize;
        }
        pair_batch(ctx, &batch, &mut pairs, &mut lanes);
    }
    TOUCHING.with_borrow_mut(|t| *t = touching);
    for r in rows {
        let (w0, w1) = (ctx.wall_start[r] as usize, ctx.wall_start[r + 1] as usize);
        let a = list.slab_rows[r] as usize;
        if a < ctx.owned && w1 > w0 {
            let mut ws = walls.sub(w_base, w0, w1);
            wall_contacts(ctx, a, w0, &mut ws);
        }
    }
}

/// The touching slots of the rows `rows` into `out` (slot relative to
/// `p_base`, first and second sphere), in slot order; returns how many.
/// A slot out of contact clears its history once.
#[inline(always)]
fn touching_pairs<R: Rolling>(
    ctx: &PassCtx<R>,
    rows: core::ops::Range<usize>,
    p_base: usize,
    pairs: &mut Slots,
    out: &mut [[u32; 3]],
) -> usize {
    let list = ctx.list;
    let near = ctx.near;
    let mut n = 0usize;
    for r in rows {
        let a = list.slab_rows[r] as usize;
        let sa = near[a];
        let (k0, k1) = (list.start[r] as usize, list.start[r + 1] as usize);
        let active = &mut pairs.active[k0 - p_base..k1 - p_base];
        let mut stale = false;
        for (s, (&b, act)) in list.nbr[k0..k1].iter().zip(active.iter_mut()).enumerate() {
            let bu = b as usize;
            let sb = &near[bu];
            let rsum = sa.radius + sb.radius;
            let d = [
                sb.pos[0] - sa.pos[0],
                sb.pos[1] - sa.pos[1],
                sb.pos[2] - sa.pos[2],
            ];
            let touch = d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < rsum * rsum;
            // PERF: the kernel reads the partner's other record and its
            // scatter record once the slab is filtered: asked for now.
            prefetch(&ctx.kin[bu]);
            prefetch(&ctx.scatter[bu]);
            // PERF: queued without a branch (about half the candidates
            // touch, at random).
            out[n] = [(k0 - p_base + s) as u32, a as u32, b];
            n += touch as usize;
            if !touch && *act != 0 {
                *act = 0;
                stale = true;
            }
        }
        if stale {
            for ks in k0 - p_base..k1 - p_base {
                if pairs.active[ks] == 0 {
                    pairs.spring[ks] = Vec3::zeros();
                    pairs.predictor[ks] = 0.0;
                    if !pairs.roll.is_empty() {
                        pairs.roll[ks] = Vec3::zeros();
                    }
                }
            }
        }
    }
    n
}

/// Evaluates a batch of touching pairs and scatters their forces, lane by
/// lane in order. Lanes past `batch.n` repeat lane 0 and are dropped.
#[inline(always)]
fn pair_batch<R: Rolling>(
    ctx: &PassCtx<R>,
    batch: &Batch,
    pairs: &mut Slots,
    k: &mut KernelLanes<LANES>,
) {
    let inp = ctx.inp;
    let p = inp.particles;
    let dt = inp.dt;
    let mut d = [[0.0; LANES]; 3];
    let (mut ra, mut rb) = ([0.0; LANES], [0.0; LANES]);
    let (mut wa, mut wb) = ([[0.0; LANES]; 3], [[0.0; LANES]; 3]);
    let (mut ma, mut mb) = ([0.0; LANES], [0.0; LANES]);
    for l in 0..LANES {
        let m = if l < batch.n { l } else { 0 };
        let (a, b, ks) = (batch.a[m], batch.b[m], batch.slot[m]);
        let (na, nb) = (&ctx.near[a], &ctx.near[b]);
        let (ka, kb) = (&ctx.kin[a], &ctx.kin[b]);
        for c in 0..3 {
            d[c][l] = nb.pos[c] - na.pos[c];
            k.v[c][l] = ka.vel[c] - kb.vel[c];
            wa[c][l] = ka.omega[c];
            wb[c][l] = kb.omega[c];
            k.spring[c][l] = pairs.spring[ks][c];
        }
        ra[l] = na.radius;
        rb[l] = nb.radius;
        ma[l] = ka.mass;
        mb[l] = kb.mass;
        k.predictor[l] = pairs.predictor[ks];
        // NOTE: the predictor's estimate of the other forces takes this
        // contact's own share as `F_n / m*`, exact for spheres; a clump
        // member's contact point also moves by the body's rotation, which
        // that share leaves out, so clump contacts predict from their own
        // force alone (and keep the old static bias, see docs/performance.md).
        k.carried[l] = pairs.active[ks] & flag::TOUCH != 0 && ka.free && kb.free;
        k.set_constants(l, inp.materials.constants(ka.material, kb.material));
    }
    // Geometry: normal, overlap, lever arms, contact-point velocity.
    let (mut arm_a, mut arm_b) = ([0.0; LANES], [0.0; LANES]);
    for l in 0..LANES {
        let dist2 = d[0][l] * d[0][l] + d[1][l] * d[1][l] + d[2][l] * d[2][l];
        let dist = dist2.sqrt();
        let inv = 1.0 / if dist > 0.0 { dist } else { 1.0 };
        k.n[0][l] = if dist > 0.0 { d[0][l] * inv } else { 0.0 };
        k.n[1][l] = if dist > 0.0 { d[1][l] * inv } else { 0.0 };
        k.n[2][l] = if dist > 0.0 { d[2][l] * inv } else { 1.0 };
        let rsum = ra[l] + rb[l];
        let overlap = rsum - dist;
        k.overlap[l] = overlap;
        arm_a[l] = ra[l] - 0.5 * overlap;
        arm_b[l] = rb[l] - 0.5 * overlap;
        k.r_eff[l] = ra[l] * rb[l] / rsum;
        k.m_eff[l] = ma[l] * mb[l] / (ma[l] + mb[l]);
        // (w_a arm_a + w_b arm_b) x n
        let w = [
            wa[0][l] * arm_a[l] + wb[0][l] * arm_b[l],
            wa[1][l] * arm_a[l] + wb[1][l] * arm_b[l],
            wa[2][l] * arm_a[l] + wb[2][l] * arm_b[l],
        ];
        let (nx, ny, nz) = (k.n[0][l], k.n[1][l], k.n[2][l]);
        k.v[0][l] += w[1] * nz - w[2] * ny;
        k.v[1][l] += w[2] * nx - w[0] * nz;
        k.v[2][l] += w[0] * ny - w[1] * nx;
    }
    contact_force_lanes::<StdSqrt, LANES>(k, dt);
    // Torques: (n arm) x F on both (the force on b is -F at -n arm_b).
    let (mut ta, mut tb) = ([[0.0; LANES]; 3], [[0.0; LANES]; 3]);
    for l in 0..LANES {
        let (nx, ny, nz) = (k.n[0][l], k.n[1][l], k.n[2][l]);
        let (fx, fy, fz) = (k.force[0][l], k.force[1][l], k.force[2][l]);
        let cx = ny * fz - nz * fy;
        let cy = nz * fx - nx * fz;
        let cz = nx * fy - ny * fx;
        ta[0][l] = cx * arm_a[l];
        ta[1][l] = cy * arm_a[l];
        ta[2][l] = cz * arm_a[l];
        tb[0][l] = cx * arm_b[l];
        tb[1][l] = cy * arm_b[l];
        tb[2][l] = cz * arm_b[l];
    }
    // Consecutive lanes of one row share their first sphere: its sums stay
    // in registers until the row changes.
    let (mut cur, mut fa, mut tqa_sum, mut la) = (batch.a[0], Vec3::zeros(), Vec3::zeros(), 0.0);
    for l in 0..batch.n {
        let (a, b, ks) = (batch.a[l], batch.b[l], batch.slot[l]);
        if a != cur {
            let sa = &ctx.scatter[cur];
            sa.add3(0, &fa);
            sa.add3(3, &tqa_sum);
            if R::LIMIT {
                sa.add(6, la);
            }
            (cur, fa, tqa_sum, la) = (a, Vec3::zeros(), Vec3::zeros(), 0.0);
        }
        pairs.spring[ks] = Vec3::new(k.spring[0][l], k.spring[1][l], k.spring[2][l]);
        pairs.predictor[ks] = k.predictor[l];
        pairs.active[ks] = flag::TOUCH | if k.sliding[l] { flag::SLIDING } else { 0 };
        let f = Vec3::new(k.force[0][l], k.force[1][l], k.force[2][l]);
        let mut tqa = Vec3::new(ta[0][l], ta[1][l], ta[2][l]);
        let mut tqb = Vec3::new(tb[0][l], tb[1][l], tb[2][l]);
        if !pairs.roll.is_empty() {
            let n = Vec3::new(k.n[0][l], k.n[1][l], k.n[2][l]);
            let out = hoogoven_core::contact::KernelOutput {
                force: f,
                normal_force: k.normal_force[l],
                elastic_normal_force: k.elastic_normal_force[l],
                sliding: k.sliding[l],
            };
            let m = ctx.rolling.torque(
                inp.materials.constants(p.material[a], p.material[b]).mu_r,
                &out,
                k.overlap[l],
                k.r_eff[l],
                &n,
                Side {
                    omega: p.omega[a],
                    mass: ma[l],
                    radius: ra[l],
                },
                Some(Side {
                    omega: p.omega[b],
                    mass: mb[l],
                    radius: rb[l],
                }),
                &mut pairs.roll[ks],
                dt,
            );
            tqa += m;
            tqb -= m;
        }
        fa += f;
        tqa_sum += tqa;
        let sb = &ctx.scatter[b];
        sb.add3(0, &-f);
        sb.add3(3, &tqb);
        if R::LIMIT {
            let m = inp.materials.constants(p.material[a], p.material[b]).mu_r
                * k.normal_force[l].max(0.0);
            la += m * arm_a[l];
            sb.add(6, m * arm_b[l]);
        }
    }
    let sa = &ctx.scatter[cur];
    sa.add3(0, &fa);
    sa.add3(3, &tqa_sum);
    if R::LIMIT {
        sa.add(6, la);
    }
}

/// Most touching primitives of one sphere taken into account.
const MAX_FOUND: usize = 16;
/// Contacts of one wall closer than this in normal direction are one
/// contact (cos 10 deg).
const SAME_NORMAL: f64 = 0.984_807_753;

/// Clears the history of wall slot `ks`.
#[inline(always)]
fn clear_wall_slot(ws: &mut Slots, ks: usize) {
    if ws.active[ks] != 0 {
        ws.active[ks] = 0;
        ws.spring[ks] = Vec3::zeros();
        ws.predictor[ks] = 0.0;
        ws.normal[ks] = 0.0;
        if !ws.roll.is_empty() {
            ws.roll[ks] = Vec3::zeros();
        }
    }
}

/// The wall contacts of owned sphere `a`.
///
/// A sphere on a mesh or polyline can be reported twice: by a face and by
/// the shared edge or vertex of a neighbour. Faces are taken first; an
/// edge or vertex contact of the same wall is dropped when it sits at an
/// accepted contact point or points within 10 deg of an accepted normal
/// (the neighbour's edge just behind a face). Two faces are two contacts.
/// NOTE: issue 24 item 2 is open: a dropped contact's spring is reset, so
/// the tangential history does not follow a sphere from one triangle to the
/// next. Carrying it (the deepest of a group evaluated with the group's
/// history) raised the angle of repose at mu_r = 0.1 from 30 to 44.6 deg,
/// and merging edges by the face's plane moved the Beverloo discharge from
/// -11.7 % to -18.2 %: both want their own study (docs/performance.md).
#[inline(always)]
fn wall_contacts<R: Rolling>(ctx: &PassCtx<R>, a: usize, w0: usize, ws: &mut Slots) {
    let inp = ctx.inp;
    let rolling = ctx.rolling;
    let wall_prim = ctx.wall_prim;
    let (mut fa, mut ta, mut la) = (Vec3::zeros(), Vec3::zeros(), 0.0);
    let n_slots = ws.active.len();
    if n_slots == 0 {
        return;
    }
    let p = inp.particles;
    let (xa, va, wa, ra, ma, mata) = (
        p.pos[a],
        p.vel[a],
        p.omega[a],
        p.radius[a],
        p.mass[a],
        p.material[a],
    );
    let dt = inp.dt;
    // Touching primitives, faces first; an edge or vertex contact of a wall
    // is dropped (and its history cleared) when it sits at an accepted
    // contact's point or within 10 deg of an accepted normal of that wall.
    // PERF: uninitialised small vectors; most spheres touch no wall.
    let mut found: heapless::Vec<(usize, PrimitiveContact), MAX_FOUND> = heapless::Vec::new();
    for ks in 0..n_slots {
        let prim = wall_prim[w0 + ks] as usize;
        match inp.walls.contact(prim, &xa, ra) {
            Some(pc) => {
                if found.push((ks, pc)).is_err() {
                    // More than MAX_FOUND touching primitives: the rest are
                    // dropped.
                    clear_wall_slot(ws, ks);
                }
            }
            None => clear_wall_slot(ws, ks),
        }
    }
    let mut groups: heapless::Vec<(usize, PrimitiveContact), MAX_FOUND> = heapless::Vec::new();
    let tol2 = (1e-9 * ra) * (1e-9 * ra) + 1e-24;
    for shared_pass in [false, true] {
        for &(ks, pc) in &found {
            if pc.shared_feature != shared_pass {
                continue;
            }
            let wall = inp.walls.prims[wall_prim[w0 + ks] as usize].wall;
            if shared_pass {
                let duplicate = groups.iter().any(|(k, g)| {
                    inp.walls.prims[wall_prim[w0 + k] as usize].wall == wall
                        && ((g.contact.point - pc.contact.point).norm_squared() <= tol2
                            || g.contact.normal.dot(&pc.contact.normal) > SAME_NORMAL)
                });
                if duplicate {
                    clear_wall_slot(ws, ks);
                    continue;
                }
            }
            let _ = groups.push((ks, pc));
        }
    }
    for &(ks, pc) in &groups {
        let prim = wall_prim[w0 + ks] as usize;
        let c = pc.contact;
        let n = c.normal;
        let arm = (c.point - xa).norm();
        let kin = ContactKinematics {
            normal: n,
            overlap: c.overlap,
            relative_velocity: va + (wa * arm).cross(&n),
            r_eff: ra,
            m_eff: ma,
        };
        let k = inp
            .materials
            .constants(mata, inp.walls.prims[prim].material);
        let carried = ws.active[ks] & flag::TOUCH != 0 && p.body[a] == NO_BODY;
        let mut h = KernelHistory {
            spring: ws.spring[ks],
            predictor: ws.predictor[ks],
        };
        let out = contact_force_with::<StdSqrt>(k, &kin, &mut h, carried, dt);
        ws.spring[ks] = h.spring;
        ws.predictor[ks] = h.predictor;
        ws.active[ks] = flag::TOUCH | if out.sliding { flag::SLIDING } else { 0 };
        ws.normal[ks] = out.normal_force;
        let mut tq = (n * arm).cross(&out.force);
        if !ws.roll.is_empty() {
            tq += rolling.torque(
                k.mu_r,
                &out,
                c.overlap,
                ra,
                &n,
                Side {
                    omega: wa,
                    mass: ma,
                    radius: ra,
                },
                None,
                &mut ws.roll[ks],
                dt,
            );
        }
        if R::LIMIT {
            la += k.mu_r * out.normal_force.max(0.0) * arm;
        }
        fa += out.force;
        ta += tq;
    }
    let sa = &ctx.scatter[a];
    sa.add3(0, &fa);
    sa.add3(3, &ta);
    if R::LIMIT {
        sa.add(6, la);
    }
}

/// Contact statistics of the current state: contacts touching in the last
/// pass, their overlaps and elastic energy from the positions, and how
/// many slid. Costs a pass over the lists; called at output steps only.
pub fn contact_stats(
    particles: &ParticleSet,
    walls: &WallSet,
    materials: &MaterialTable,
    contacts: &ContactSet,
) -> ContactStats {
    let list = &contacts.list;
    let rows = list.rows().min(particles.len());
    let p = particles;
    let pairs = (0..rows)
        .into_par_iter()
        .with_min_len(1024)
        .map(|a| {
            let mut st = ContactStats::default();
            for k in list.range(a) {
                let f = contacts.active[k];
                if f & flag::TOUCH == 0 {
                    continue;
                }
                let b = list.nbr[k] as usize;
                let rsum = p.radius[a] + p.radius[b];
                let dist = (p.pos[b] - p.pos[a]).norm();
                let overlap = rsum - dist;
                if overlap <= 0.0 {
                    continue;
                }
                let r_eff = p.radius[a] * p.radius[b] / rsum;
                let c: &PairConstants = materials.constants(p.material[a], p.material[b]);
                st.pair_contacts += 1;
                st.sliding += (f & flag::SLIDING != 0) as u64;
                st.max_overlap_ratio = st
                    .max_overlap_ratio
                    .max(overlap / p.radius[a].min(p.radius[b]));
                st.elastic_energy +=
                    0.4 * hertz_normal_force(0.75 * c.k_el, r_eff, overlap) * overlap;
            }
            st
        })
        .reduce(ContactStats::default, ContactStats::merge);
    let owned = list.rows().min(p.owned());
    let walls_st = (0..owned)
        .into_par_iter()
        .with_min_len(1024)
        .map(|i| {
            let mut st = ContactStats::default();
            for k in contacts.wall_range(i) {
                let f = contacts.wall_active[k];
                if f & flag::TOUCH == 0 {
                    continue;
                }
                let prim = contacts.wall_prim[k] as usize;
                let Some(pc) = walls.contact(prim, &p.pos[i], p.radius[i]) else {
                    continue;
                };
                let c = materials.constants(p.material[i], walls.prims[prim].material);
                let overlap = pc.contact.overlap;
                st.wall_contacts += 1;
                st.sliding += (f & flag::SLIDING != 0) as u64;
                st.max_overlap_ratio = st.max_overlap_ratio.max(overlap / p.radius[i]);
                st.elastic_energy +=
                    0.4 * hertz_normal_force(0.75 * c.k_el, p.radius[i], overlap) * overlap;
            }
            st
        })
        .reduce(ContactStats::default, ContactStats::merge);
    pairs.merge(walls_st)
}

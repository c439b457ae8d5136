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
use crate::particles::ParticleSet;
use crate::walls::{PrimitiveContact, WallSet};
use hoogoven_core::contact::{
    EpsdContact, KernelHistory, KernelInput, PairConstants, contact_force, epsd_rolling_inertia,
    epsd_rolling_stiffness, hertz_normal_force,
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

/// Everything the pass reads.
pub struct ForceInputs<'a> {
    pub particles: &'a ParticleSet,
    pub walls: &'a WallSet,
    pub materials: &'a MaterialTable,
    pub rolling: RollingModel,
    pub dt: f64,
}

/// The rolling-resistance slot, chosen once per pass.
trait Rolling: Sync {
    /// Whether constant-torque limits are gathered.
    const LIMIT: bool;
    /// Rolling torque on i of one contact (`j = None`: a wall).
    #[allow(clippy::too_many_arguments)]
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
    ) -> Vec3;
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
    #[inline(always)]
    fn torque(
        &self,
        _: f64,
        _: &hoogoven_core::contact::KernelOutput,
        _: f64,
        _: f64,
        _: &Vec3,
        _: Side,
        _: Option<Side>,
        _: &mut Vec3,
        _: f64,
    ) -> Vec3 {
        Vec3::zeros()
    }
}

/// NOTE: the constant torque is resolved per body after the pass from the
/// gathered limits ([`crate::integrate::resolve_constant_torque`]).
struct ConstantTorque;
impl Rolling for ConstantTorque {
    const LIMIT: bool = true;
    #[inline(always)]
    fn torque(
        &self,
        _: f64,
        _: &hoogoven_core::contact::KernelOutput,
        _: f64,
        _: f64,
        _: &Vec3,
        _: Side,
        _: Option<Side>,
        _: &mut Vec3,
        _: f64,
    ) -> Vec3 {
        Vec3::zeros()
    }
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
}

impl<'a> Slots<'a> {
    /// Splits off the first `n` slots.
    fn split(self, n: usize) -> (Slots<'a>, Slots<'a>) {
        let (s1, s2) = self.spring.split_at_mut(n);
        let (p1, p2) = self.predictor.split_at_mut(n);
        let (a1, a2) = self.active.split_at_mut(n);
        let (r1, r2) = self.roll.split_at_mut(if self.roll.is_empty() { 0 } else { n });
        (
            Slots {
                spring: s1,
                predictor: p1,
                active: a1,
                roll: r1,
            },
            Slots {
                spring: s2,
                predictor: p2,
                active: a2,
                roll: r2,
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
    owned: usize,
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
        with_roll,
        scatter,
        ..
    } = contacts;
    let nslab = list.slab_start.len().saturating_sub(1);
    if nslab == 0 {
        return;
    }
    let ctx = PassCtx {
        inp,
        rolling,
        list,
        wall_start,
        wall_prim,
        scatter,
        owned: inp.particles.owned(),
    };
    for colour in 0..2 {
        let pairs = Slots {
            spring: &mut spring[..],
            predictor: &mut predictor[..],
            active: &mut active[..],
            roll: if *with_roll { &mut roll[..] } else { &mut [] },
        };
        let walls = Slots {
            spring: &mut wall_spring[..],
            predictor: &mut wall_predictor[..],
            active: &mut wall_active[..],
            roll: if *with_roll { &mut wall_roll[..] } else { &mut [] },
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
    if hi - lo == 1 {
        if lo % 2 == colour {
            slab(ctx, lo, pairs, walls);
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

/// The rows of slab `s`, in index order.
fn slab<R: Rolling>(ctx: &PassCtx<R>, s: usize, mut pairs: Slots, mut walls: Slots) {
    let list = ctx.list;
    let rows = list.slab(s);
    let (p_base, w_base) = (
        list.start[rows.start] as usize,
        ctx.wall_start[rows.start] as usize,
    );
    for r in rows {
        let a = list.slab_rows[r] as usize;
        let (p0, p1) = (list.start[r] as usize, list.start[r + 1] as usize);
        let (w0, w1) = (ctx.wall_start[r] as usize, ctx.wall_start[r + 1] as usize);
        let mut ps = pairs.sub(p_base, p0, p1);
        let ws = if a < ctx.owned && w1 > w0 {
            Some((w0, walls.sub(w_base, w0, w1)))
        } else {
            None
        };
        row(
            ctx.inp,
            ctx.rolling,
            list,
            a,
            p0,
            &mut ps,
            ws,
            ctx.wall_prim,
            ctx.scatter,
        );
    }
}

#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn row<R: Rolling>(
    inp: &ForceInputs,
    rolling: &R,
    list: &crate::neighbor::NeighborList,
    a: usize,
    k0: usize,
    slots: &mut Slots,
    walls: Option<(usize, Slots)>,
    wall_prim: &[u32],
    scatter: &[Scatter],
) {
    let p = inp.particles;
    let (pos, vel, omega, radius, mass, material) =
        (&p.pos, &p.vel, &p.omega, &p.radius, &p.mass, &p.material);
    let dt = inp.dt;
    let (xa, va, wa, ra, ma, mata) = (pos[a], vel[a], omega[a], radius[a], mass[a], material[a]);
    let mut fa = Vec3::zeros();
    let mut ta = Vec3::zeros();
    let mut la = 0.0;
    for k in k0..k0 + slots.active.len() {
        let ks = k - k0;
        let b = list.nbr[k] as usize;
        let d = pos[b] - xa;
        let rb = radius[b];
        let rsum = ra + rb;
        let dist2 = d.norm_squared();
        if dist2 >= rsum * rsum {
            // PERF: a slot out of contact reads one byte (and clears its
            // history once).
            if slots.active[ks] != 0 {
                slots.active[ks] = 0;
                slots.spring[ks] = Vec3::zeros();
                slots.predictor[ks] = 0.0;
                if !slots.roll.is_empty() {
                    slots.roll[ks] = Vec3::zeros();
                }
            }
            continue;
        }
        let dist = dist2.sqrt();
        let n = if dist > 0.0 { d * (1.0 / dist) } else { Vec3::z() };
        let overlap = rsum - dist;
        let (arm_a, arm_b) = (ra - 0.5 * overlap, rb - 0.5 * overlap);
        let (wb, mb) = (omega[b], mass[b]);
        let kin = KernelInput {
            normal: n,
            overlap,
            relative_velocity: va - vel[b] + (wa * arm_a + wb * arm_b).cross(&n),
            r_eff: ra * rb / rsum,
            m_eff: ma * mb / (ma + mb),
        };
        let pc = inp.materials.constants(mata, material[b]);
        let carried = slots.active[ks] & flag::TOUCH != 0;
        let mut h = KernelHistory {
            spring: slots.spring[ks],
            predictor: slots.predictor[ks],
        };
        let out = contact_force(pc, &kin, &mut h, carried, dt);
        slots.spring[ks] = h.spring;
        slots.predictor[ks] = h.predictor;
        slots.active[ks] = flag::TOUCH | if out.sliding { flag::SLIDING } else { 0 };
        let f = out.force;
        let mut tq_a = (n * arm_a).cross(&f);
        let mut tq_b = (n * arm_b).cross(&f);
        if !slots.roll.is_empty() {
            let m = rolling.torque(
                pc.mu_r,
                &out,
                overlap,
                kin.r_eff,
                &n,
                Side {
                    omega: wa,
                    mass: ma,
                    radius: ra,
                },
                Some(Side {
                    omega: wb,
                    mass: mb,
                    radius: rb,
                }),
                &mut slots.roll[ks],
                dt,
            );
            tq_a += m;
            tq_b -= m;
        }
        fa += f;
        ta += tq_a;
        let sb = &scatter[b];
        sb.add3(0, &-f);
        sb.add3(3, &tq_b);
        if R::LIMIT {
            let m = pc.mu_r * out.normal_force.max(0.0);
            la += m * arm_a;
            sb.add(6, m * arm_b);
        }
    }
    if let Some((w0, mut ws)) = walls {
        wall_contacts(
            inp, rolling, a, w0, &mut ws, wall_prim, &mut fa, &mut ta, &mut la,
        );
    }
    let sa = &scatter[a];
    sa.add3(0, &fa);
    sa.add3(3, &ta);
    if R::LIMIT {
        sa.add(6, la);
    }
}

/// Most touching primitives of one sphere taken into account.
const MAX_FOUND: usize = 16;
/// Contacts of one wall closer than this in normal direction are one
/// contact (cos 10 deg).
const SAME_NORMAL: f64 = 0.984_807_753;

/// The wall contacts of owned sphere `a`.
///
/// A sphere on a mesh or polyline can be reported by several primitives of
/// one wall at once: by a face and by its neighbours' shared edge or
/// vertex, or by every triangle around a vertex. Contacts of one wall at
/// one point or within 10 deg of one normal are one physical contact: the
/// deepest of them is evaluated (a face before a shared feature when they
/// tie), and it carries the group's history, so the tangential spring
/// follows the sphere from one triangle to the next.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn wall_contacts<R: Rolling>(
    inp: &ForceInputs,
    rolling: &R,
    a: usize,
    w0: usize,
    ws: &mut Slots,
    wall_prim: &[u32],
    fa: &mut Vec3,
    ta: &mut Vec3,
    la: &mut f64,
) {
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
    // Groups: (representative slot, contact, live history slot).
    let mut groups: [(usize, PrimitiveContact, usize); MAX_FOUND] =
        [(0, PrimitiveContact::default(), usize::MAX); MAX_FOUND];
    let mut n_groups = 0usize;
    for ks in 0..n_slots {
        let prim = wall_prim[w0 + ks] as usize;
        let Some(pc) = inp.walls.contact(prim, &xa, ra) else {
            if ws.active[ks] != 0 {
                ws.active[ks] = 0;
                ws.spring[ks] = Vec3::zeros();
                ws.predictor[ks] = 0.0;
                if !ws.roll.is_empty() {
                    ws.roll[ks] = Vec3::zeros();
                }
            }
            continue;
        };
        let wall = inp.walls.prims[prim].wall;
        let live = ws.active[ks] & flag::TOUCH != 0;
        let tol2 = (1e-9 * ra) * (1e-9 * ra) + 1e-24;
        let same = groups[..n_groups].iter().position(|&(k, g, _)| {
            inp.walls.prims[wall_prim[w0 + k] as usize].wall == wall
                && ((g.contact.point - pc.contact.point).norm_squared() <= tol2
                    || g.contact.normal.dot(&pc.contact.normal) > SAME_NORMAL)
        });
        match same {
            Some(g) => {
                let (k, best, hist) = &mut groups[g];
                let deeper = pc.contact.overlap > best.contact.overlap
                    || (pc.contact.overlap == best.contact.overlap
                        && best.shared_feature
                        && !pc.shared_feature);
                if live && *hist == usize::MAX {
                    *hist = ks;
                }
                if deeper {
                    *k = ks;
                    *best = pc;
                }
            }
            None if n_groups < MAX_FOUND => {
                groups[n_groups] = (ks, pc, if live { ks } else { usize::MAX });
                n_groups += 1;
            }
            // More than MAX_FOUND separate contacts: the rest are dropped.
            None => {}
        }
    }
    // Histories of slots that are not their group's representative move to
    // it (or are cleared).
    for &(k, _, hist) in &groups[..n_groups] {
        if hist != usize::MAX && hist != k {
            ws.spring[k] = ws.spring[hist];
            ws.predictor[k] = ws.predictor[hist];
            ws.active[k] = ws.active[hist];
            if !ws.roll.is_empty() {
                ws.roll[k] = ws.roll[hist];
            }
        }
    }
    for ks in 0..n_slots {
        if ws.active[ks] != 0 && !groups[..n_groups].iter().any(|g| g.0 == ks) {
            ws.active[ks] = 0;
            ws.spring[ks] = Vec3::zeros();
            ws.predictor[ks] = 0.0;
            if !ws.roll.is_empty() {
                ws.roll[ks] = Vec3::zeros();
            }
        }
    }
    for &(ks, pc, _) in &groups[..n_groups] {
        let prim = wall_prim[w0 + ks] as usize;
        let c = pc.contact;
        let n = c.normal;
        let arm = (c.point - xa).norm();
        let kin = KernelInput {
            normal: n,
            overlap: c.overlap,
            relative_velocity: va + (wa * arm).cross(&n),
            r_eff: ra,
            m_eff: ma,
        };
        let k = inp.materials.constants(mata, inp.walls.prims[prim].material);
        let carried = ws.active[ks] & flag::TOUCH != 0;
        let mut h = KernelHistory {
            spring: ws.spring[ks],
            predictor: ws.predictor[ks],
        };
        let out = contact_force(k, &kin, &mut h, carried, dt);
        ws.spring[ks] = h.spring;
        ws.predictor[ks] = h.predictor;
        ws.active[ks] = flag::TOUCH | if out.sliding { flag::SLIDING } else { 0 };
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
            *la += k.mu_r * out.normal_force.max(0.0) * arm;
        }
        *fa += out.force;
        *ta += tq;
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
                st.elastic_energy += 0.4 * hertz_normal_force(0.75 * c.k_el, r_eff, overlap) * overlap;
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

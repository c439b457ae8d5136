//! The contact force pass: every candidate pair and wall contact evaluated
//! with the laws of `hoogoven-core`, in parallel, without atomics, with the
//! same bits for any thread count.
//!
//! Owns: contact kinematics (normal, overlap, contact-point velocity, lever
//! arms), the dispatch per sub-model slot, the deterministic reduction of
//! forces onto spheres, and per-step contact diagnostics.
//! Must not: integrate, rebuild lists, or allocate per step beyond the block
//! results.
//!
//! NOTE: determinism. Sphere i sums its own pairs and walls in slot order;
//! the force on the second member j of a pair is written to the pair's slot
//! and gathered afterwards by j in increasing slot order (the transpose
//! list). No sum depends on how the work was split among threads.

use crate::Vec3;
use crate::contacts::ContactSet;
use crate::materials::MaterialTable;
use crate::particles::ParticleSet;
use crate::walls::WallSet;
use hoogoven_core::contact::{
    ContactKinematics, EpsdContact, epsd_rolling_inertia, epsd_rolling_stiffness,
    hertz_mindlin_force_half_step,
};
use rayon::prelude::*;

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

/// Diagnostics of one force pass.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactStats {
    /// Pair contacts in touch.
    pub pair_contacts: u64,
    /// Wall contacts in touch.
    pub wall_contacts: u64,
    /// Contacts at the Coulomb limit.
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

/// Spheres per parallel block.
const BLOCK: usize = 512;

/// Everything the pass reads.
pub struct ForceInputs<'a> {
    pub particles: &'a ParticleSet,
    pub walls: &'a WallSet,
    pub materials: &'a MaterialTable,
    pub rolling: RollingModel,
    pub dt: f64,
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
) -> ContactStats {
    let owned = inp.particles.owned();
    let nblocks = owned.div_ceil(BLOCK);
    let pair_bounds: Vec<usize> = (0..=nblocks)
        .map(|b| contacts.list.start[(b * BLOCK).min(owned)] as usize)
        .collect();
    let wall_bounds: Vec<usize> = (0..=nblocks)
        .map(|b| contacts.wall_start[(b * BLOCK).min(owned)] as usize)
        .collect();
    let sphere_bounds: Vec<usize> = (0..=nblocks).map(|b| (b * BLOCK).min(owned)).collect();

    let with_roll = contacts.with_roll;
    let with_limit = contacts.with_limit;
    debug_assert_eq!(
        with_limit,
        matches!(inp.rolling, RollingModel::ConstantTorque)
    );
    let ContactSet {
        list,
        spring,
        roll,
        force_j,
        torque_j,
        active,
        wall_start,
        wall_prim,
        wall_spring,
        wall_roll,
        limit_j,
        ..
    } = contacts;
    let (own_force, _) = force.split_at_mut(owned);
    let (own_torque, _) = torque.split_at_mut(owned);
    let own_limit: &mut [f64] = if with_limit {
        &mut rolling_limit[..owned]
    } else {
        &mut []
    };

    let blocks = split_by(spring, &pair_bounds)
        .into_iter()
        .zip(split_by(force_j, &pair_bounds))
        .zip(split_by(torque_j, &pair_bounds))
        .zip(split_by(active, &pair_bounds))
        .zip(split_opt(roll, &pair_bounds, with_roll))
        .zip(split_by(wall_spring, &wall_bounds))
        .zip(split_opt(wall_roll, &wall_bounds, with_roll))
        .zip(split_by(own_force, &sphere_bounds))
        .zip(split_by(own_torque, &sphere_bounds))
        .zip(split_opt(limit_j, &pair_bounds, with_limit))
        .zip(split_opt(own_limit, &sphere_bounds, with_limit))
        .enumerate()
        .map(
            |(b, ((((((((((s, fj), tj), act), r), ws), wr), f), t), lj), li))| Block {
                first: b * BLOCK,
                spring: s,
                force_j: fj,
                torque_j: tj,
                active: act,
                roll: r,
                wall_spring: ws,
                wall_roll: wr,
                force: f,
                torque: t,
                limit_j: lj,
                limit: li,
            },
        )
        .collect::<Vec<_>>();

    let list = &*list;
    let wall_start = &wall_start[..];
    let wall_prim = &wall_prim[..];
    let stats = blocks
        .into_par_iter()
        .map(|mut blk| block_pass(inp, list, wall_start, wall_prim, &mut blk))
        .collect::<Vec<_>>()
        .into_iter()
        .fold(ContactStats::default(), ContactStats::merge);

    // Second members: gather in slot order.
    let total = inp.particles.len();
    let rev_start = &list.rev_start;
    let rev_slot = &list.rev_slot;
    let fj = &contacts.force_j;
    let tj = &contacts.torque_j;
    let active = &contacts.active;
    if with_limit {
        let lj = &contacts.limit_j;
        rolling_limit[..total]
            .par_iter_mut()
            .enumerate()
            .with_min_len(4096)
            .for_each(|(p, l)| {
                let mut ls = if p < owned { *l } else { 0.0 };
                for &k in &rev_slot[rev_start[p] as usize..rev_start[p + 1] as usize] {
                    if active[k as usize] != 0 {
                        ls += lj[k as usize];
                    }
                }
                *l = ls;
            });
    }
    force[..total]
        .par_iter_mut()
        .zip(torque[..total].par_iter_mut())
        .enumerate()
        .with_min_len(4096)
        .for_each(|(p, (f, t))| {
            let (mut fs, mut ts) = if p < owned {
                (*f, *t)
            } else {
                (Vec3::zeros(), Vec3::zeros())
            };
            for &k in &rev_slot[rev_start[p] as usize..rev_start[p + 1] as usize] {
                if active[k as usize] != 0 {
                    fs += fj[k as usize];
                    ts += tj[k as usize];
                }
            }
            *f = fs;
            *t = ts;
        });
    stats
}

struct Block<'a> {
    first: usize,
    spring: &'a mut [Vec3],
    force_j: &'a mut [Vec3],
    torque_j: &'a mut [Vec3],
    active: &'a mut [u8],
    roll: &'a mut [Vec3],
    wall_spring: &'a mut [Vec3],
    wall_roll: &'a mut [Vec3],
    force: &'a mut [Vec3],
    torque: &'a mut [Vec3],
    /// Constant-torque rolling limits (empty for the other models).
    limit_j: &'a mut [f64],
    limit: &'a mut [f64],
}

fn block_pass(
    inp: &ForceInputs,
    list: &crate::neighbor::NeighborList,
    wall_start: &[u32],
    wall_prim: &[u32],
    blk: &mut Block,
) -> ContactStats {
    let p = inp.particles;
    let (pos, vel, omega, radius, mass, material) =
        (&p.pos, &p.vel, &p.omega, &p.radius, &p.mass, &p.material);
    let dt = inp.dt;
    let mut st = ContactStats::default();
    let slot0 = list.start[blk.first] as usize;
    let wslot0 = wall_start[blk.first] as usize;
    for (li, (fi_out, ti_out)) in blk.force.iter_mut().zip(blk.torque.iter_mut()).enumerate() {
        let i = blk.first + li;
        let (xi, vi, wi, ri, mi, mati) =
            (pos[i], vel[i], omega[i], radius[i], mass[i], material[i]);
        let mut fi = Vec3::zeros();
        let mut ti = Vec3::zeros();
        let mut li_sum = 0.0;
        for k in list.range(i) {
            let j = list.nbr[k] as usize;
            let ks = k - slot0;
            let d = pos[j] - xi;
            let rj = radius[j];
            let rsum = ri + rj;
            let dist2 = d.norm_squared();
            if dist2 >= rsum * rsum {
                // PERF: a slot out of contact writes one byte (and clears its
                // history once); the gather skips it (bench: hoogoven bench).
                if blk.active[ks] != 0 {
                    blk.active[ks] = 0;
                    blk.spring[ks] = Vec3::zeros();
                    if !blk.roll.is_empty() {
                        blk.roll[ks] = Vec3::zeros();
                    }
                }
                continue;
            }
            blk.active[ks] = 1;
            let dist = dist2.sqrt();
            let n = if dist > 0.0 { d / dist } else { Vec3::z() };
            let overlap = rsum - dist;
            let (ai, aj) = (ri - 0.5 * overlap, rj - 0.5 * overlap);
            let (wj, mj) = (omega[j], mass[j]);
            let kin = ContactKinematics {
                normal: n,
                overlap,
                relative_velocity: vi - vel[j] + (wi * ai + wj * aj).cross(&n),
                r_eff: ri * rj / rsum,
                m_eff: mi * mj / (mi + mj),
            };
            let pair = inp.materials.pair(mati, material[j]);
            let cf = hertz_mindlin_force_half_step(&pair.hm, &kin, &mut blk.spring[ks], dt);
            let arm_i = n * ai;
            let mut tq_i = arm_i.cross(&cf.force);
            let mut tq_j = (n * aj).cross(&cf.force);
            let (ri_tq, rj_tq) = rolling_torques(
                inp.rolling,
                pair.mu_r,
                &cf,
                overlap,
                kin.r_eff,
                &n,
                Side {
                    omega: wi,
                    mass: mi,
                    radius: ri,
                },
                Some(Side {
                    omega: wj,
                    mass: mj,
                    radius: rj,
                }),
                &mut blk.roll,
                ks,
                dt,
            );
            tq_i += ri_tq;
            tq_j += rj_tq;
            if !blk.limit.is_empty() {
                let m = pair.mu_r * cf.normal_force.max(0.0);
                li_sum += m * ai;
                blk.limit_j[ks] = m * aj;
            }
            fi += cf.force;
            ti += tq_i;
            blk.force_j[ks] = -cf.force;
            blk.torque_j[ks] = tq_j;
            st.pair_contacts += 1;
            st.sliding += cf.sliding as u64;
            st.max_overlap_ratio = st.max_overlap_ratio.max(overlap / ri.min(rj));
            st.elastic_energy += 0.4 * cf.elastic_normal_force * overlap;
        }
        // Walls. A sphere on a mesh or polyline can be reported twice: by a
        // face and by the shared edge or vertex of a neighbour. Faces are
        // taken first; an edge or vertex contact of the same wall is dropped
        // when it sits at an accepted contact point or points within 10 deg
        // of an accepted normal (the neighbour's edge just behind a face).
        const MAX_FOUND: usize = 16;
        const SAME_NORMAL: f64 = 0.984_807_753; // cos 10 deg
        let wr = wall_start[i] as usize..wall_start[i + 1] as usize;
        let mut found: [(usize, usize, Option<crate::walls::PrimitiveContact>); MAX_FOUND] =
            [(0, 0, None); MAX_FOUND];
        let mut n_found = 0usize;
        for k in wr {
            let ks = k - wslot0;
            let prim = wall_prim[k] as usize;
            match inp.walls.contact(prim, &xi, ri) {
                None => {
                    blk.wall_spring[ks] = Vec3::zeros();
                    if !blk.wall_roll.is_empty() {
                        blk.wall_roll[ks] = Vec3::zeros();
                    }
                }
                Some(pc) if n_found < MAX_FOUND => {
                    found[n_found] = (ks, prim, Some(pc));
                    n_found += 1;
                }
                // More than MAX_FOUND touching primitives: treated as faces.
                Some(mut pc) => {
                    pc.shared_feature = false;
                    found[MAX_FOUND - 1] = (ks, prim, Some(pc));
                }
            }
        }
        let mut accepted: [(u16, Vec3, Vec3); MAX_FOUND] =
            [(u16::MAX, Vec3::zeros(), Vec3::zeros()); MAX_FOUND];
        let mut n_acc = 0usize;
        for shared_pass in [false, true] {
            for &(ks, prim, pc) in &found[..n_found] {
                let Some(pc) = pc else { continue };
                if pc.shared_feature != shared_pass {
                    continue;
                }
                let wall = inp.walls.prims[prim].wall;
                let c = pc.contact;
                if shared_pass {
                    let tol2 = (1e-9 * ri) * (1e-9 * ri) + 1e-24;
                    let duplicate = accepted[..n_acc].iter().any(|(w, pt, nrm)| {
                        *w == wall
                            && ((pt - c.point).norm_squared() <= tol2
                                || nrm.dot(&c.normal) > SAME_NORMAL)
                    });
                    if duplicate {
                        blk.wall_spring[ks] = Vec3::zeros();
                        if !blk.wall_roll.is_empty() {
                            blk.wall_roll[ks] = Vec3::zeros();
                        }
                        continue;
                    }
                }
                if n_acc < MAX_FOUND {
                    accepted[n_acc] = (wall, c.point, c.normal);
                    n_acc += 1;
                }
                let n = c.normal;
                let ai = (c.point - xi).norm();
                let kin = ContactKinematics {
                    normal: n,
                    overlap: c.overlap,
                    relative_velocity: vi + (wi * ai).cross(&n),
                    r_eff: ri,
                    m_eff: mi,
                };
                let pair = inp.materials.pair(mati, inp.walls.prims[prim].material);
                let cf =
                    hertz_mindlin_force_half_step(&pair.hm, &kin, &mut blk.wall_spring[ks], dt);
                if !blk.limit.is_empty() {
                    li_sum += pair.mu_r * cf.normal_force.max(0.0) * ai;
                }
                let mut tq = (n * ai).cross(&cf.force);
                tq += rolling_torques(
                    inp.rolling,
                    pair.mu_r,
                    &cf,
                    c.overlap,
                    ri,
                    &n,
                    Side {
                        omega: wi,
                        mass: mi,
                        radius: ri,
                    },
                    None,
                    &mut blk.wall_roll,
                    ks,
                    dt,
                )
                .0;
                fi += cf.force;
                ti += tq;
                st.wall_contacts += 1;
                st.sliding += cf.sliding as u64;
                st.max_overlap_ratio = st.max_overlap_ratio.max(c.overlap / ri);
                st.elastic_energy += 0.4 * cf.elastic_normal_force * c.overlap;
            }
        }
        *fi_out = fi;
        *ti_out = ti;
        if !blk.limit.is_empty() {
            blk.limit[li] = li_sum;
        }
    }
    st
}

/// One body of a contact, as the rolling models see it.
#[derive(Clone, Copy)]
struct Side {
    omega: Vec3,
    mass: f64,
    radius: f64,
}

/// Rolling torques on i and j of one contact for the scene's model; `j` is
/// `None` for a wall (infinite mass, at rest). `roll[ks]` is the contact's
/// EPSD spring (the column is empty for the other models).
#[allow(clippy::too_many_arguments)]
#[inline]
fn rolling_torques(
    model: RollingModel,
    mu_r: f64,
    cf: &hoogoven_core::contact::ContactForce,
    overlap: f64,
    r_eff: f64,
    n: &Vec3,
    i: Side,
    j: Option<Side>,
    roll: &mut [Vec3],
    ks: usize,
    dt: f64,
) -> (Vec3, Vec3) {
    match model {
        RollingModel::None => (Vec3::zeros(), Vec3::zeros()),
        // NOTE: the constant torque is resolved per body after the pass
        // (its limits are gathered in `block_pass`), not here.
        RollingModel::ConstantTorque => (Vec3::zeros(), Vec3::zeros()),
        RollingModel::Epsd { damping_ratio } => {
            let (mj, rj, wj) = j.map_or((f64::INFINITY, f64::INFINITY, Vec3::zeros()), |s| {
                (s.mass, s.radius, s.omega)
            });
            let ec = EpsdContact {
                mu_r,
                damping_ratio,
                r_eff,
                stiffness: epsd_rolling_stiffness(cf.elastic_normal_force / overlap, mu_r, r_eff),
                inertia: epsd_rolling_inertia(i.mass, i.radius, mj, rj),
                normal_force: cf.normal_force,
            };
            let m = hoogoven_core::contact::epsd_rolling_torque(
                &ec,
                n,
                &(i.omega - wj),
                &mut roll[ks],
                dt,
            );
            (m, -m)
        }
    }
}

/// Splits `v` at the given absolute bounds (`bounds[0] = 0` .. `bounds[n] = len`).
fn split_by<'a, T>(mut v: &'a mut [T], bounds: &[usize]) -> Vec<&'a mut [T]> {
    let mut out = Vec::with_capacity(bounds.len().saturating_sub(1));
    for w in bounds.windows(2) {
        let (head, tail) = v.split_at_mut(w[1] - w[0]);
        out.push(head);
        v = tail;
    }
    out
}

/// Like [`split_by`] for a column that may be absent (empty slices then).
fn split_opt<'a, T>(v: &'a mut [T], bounds: &[usize], present: bool) -> Vec<&'a mut [T]> {
    if present {
        split_by(v, bounds)
    } else {
        (1..bounds.len()).map(|_| <&mut [T]>::default()).collect()
    }
}

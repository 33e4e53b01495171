//! The DEM pipeline for one time step, top to bottom:
//! kick ½Δt → drift Δt → (rebuild neighbours if needed) → pair forces → per-particle sums with
//! walls, gravity and the coupling's external force → kick ½Δt.

use super::hertz_mindlin::{contact_force, rolling_torque};
use super::neighbour::{NeighbourList, SharedMut};
use super::pair_kernel::{Batch, LawLane, CAP};
use super::{ContactLaw, ContactTable, Particles, PlaneWall, Vec3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// What the pair kernel leaves for particle j of a pair (i, j): the force on j is −`force`.
/// Stored in j's order (`NeighbourList::j_pairs`), so that j's sum reads it contiguously; zero
/// for pairs not in contact.
#[derive(Clone, Copy, Debug, Default)]
pub struct JSide {
    pub force: Vec3,
    pub torque: Vec3,
}

/// The per-particle inputs of the pair kernel packed in one record (refreshed each step), so
/// that a partner costs one or two cache lines instead of one per array.
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(32))]
struct Kin {
    x: Vec3,
    r: f64,
    v: Vec3,
    m: f64,
    w: Vec3,
    inv_inertia: f64,
}

/// Wall-clock seconds spent in each stage of the step (for benchmarks and cost reports).
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
pub struct PhaseTimes {
    pub integrate: f64,
    pub neighbours: f64,
    pub pairs: f64,
    pub sums: f64,
}

impl PhaseTimes {
    pub fn total(&self) -> f64 {
        self.integrate + self.neighbours + self.pairs + self.sums
    }
}

/// Why a step could not go on; the message names the quantity, where and when.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct StepFault(pub String);

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct DemWorld {
    pub particles: Particles,
    pub walls: Vec<PlaneWall>,
    pub laws: ContactTable,
    pub gravity: Vec3,
    pub dt: f64,
    pub time: f64,
    pub steps: u64,
    pub neighbours: NeighbourList,
    /// Mindlin spring of each (particle, wall): `wall_history[i * max(1, walls.len()) + w]`.
    pub wall_history: Vec<Vec3>,
    /// j's share of each pair result, in j's order (see [`JSide`]); rebuilt from the list.
    #[serde(skip)]
    j_side: Vec<JSide>,
    /// Where pair k's j share goes in `j_side`: the inverse of `neighbours.j_pairs`.
    #[serde(skip)]
    j_slot: Vec<u32>,
    #[serde(skip)]
    kin: Vec<Kin>,
    /// Whether `kin` holds the current state (set by the step's first pass).
    #[serde(skip)]
    kin_fresh: bool,
    /// Overlap δ of each pair in the neighbour list (≤ 0: not in contact).
    pub pair_overlap: Vec<f64>,
    /// Per particle, a bit per wall that may touch it before the next neighbour rebuild
    /// (within r + skin at the last build); with more than 64 walls every wall is checked.
    wall_candidates: Vec<u64>,
    /// The box the cell list covers (the domain); particles beyond it are a fault.
    pub bounds_lo: Vec3,
    pub bounds_hi: Vec3,
    /// Fault limit on δ/d.
    pub max_overlap_fraction: f64,
    #[serde(skip)]
    pub phase_times: PhaseTimes,
    forces_ready: bool,
}

impl DemWorld {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        particles: Particles,
        walls: Vec<PlaneWall>,
        laws: ContactTable,
        gravity: Vec3,
        dt: f64,
        bounds_lo: Vec3,
        bounds_hi: Vec3,
        skin: f64,
    ) -> Self {
        let n = particles.len();
        let nw = walls.len();
        DemWorld {
            particles,
            walls,
            laws,
            gravity,
            dt,
            time: 0.0,
            steps: 0,
            neighbours: NeighbourList::new(skin),
            wall_history: vec![Vec3::zeros(); n * nw.max(1)],
            j_side: Vec::new(),
            j_slot: Vec::new(),
            kin: Vec::new(),
            kin_fresh: false,
            pair_overlap: Vec::new(),
            wall_candidates: Vec::new(),
            bounds_lo,
            bounds_hi,
            max_overlap_fraction: 0.1,
            phase_times: PhaseTimes::default(),
            forces_ready: false,
        }
    }

    /// One velocity-Verlet step. The external force/torque in `particles` apply throughout it.
    pub fn step(&mut self) {
        if !self.forces_ready {
            self.compute_forces();
        }
        let half = 0.5 * self.dt;
        let t0 = Instant::now();
        let moved = self.kick_drift_pack(half);
        self.phase_times.integrate += t0.elapsed().as_secs_f64();
        // The second half kick is done in the per-particle sums, once the force is complete.
        self.forces(Some(moved), Some(half));
        self.time += self.dt;
        self.steps += 1;
    }

    /// After the external force and torque were replaced between steps (a coupling exchange):
    /// patches the totals already computed for the next half-kick, so that a particle's impulse
    /// over the following steps is exactly the new external force times their duration. The
    /// fluid receives the opposite for the same duration: Newton's third law holds per exchange,
    /// not only on average.
    pub fn external_replaced(&mut self, old_force: &[Vec3], old_torque: &[Vec3]) {
        if !self.forces_ready {
            return;
        }
        let p = &mut self.particles;
        let (ef, et) = (&p.external_force, &p.external_torque);
        p.force
            .par_iter_mut()
            .zip(p.torque.par_iter_mut())
            .enumerate()
            .for_each(|(i, (f, t))| {
                *f += ef[i] - old_force[i];
                *t += et[i] - old_torque[i];
            });
    }

    /// First half kick with the prediction of the end-of-step velocity, drift, and the packing of
    /// the pair kernel's inputs, in one pass; the same arithmetic as `kick_and_predict` then
    /// `drift`. Returns whether some particle moved more than half the skin since the last build.
    fn kick_drift_pack(&mut self, half_dt: f64) -> bool {
        let dt = self.dt;
        let p = &mut self.particles;
        let n = p.len();
        self.kin.resize(n, Kin::default());
        let reference = self.neighbours.reference();
        let have_ref = reference.len() == n;
        let half = 0.5 * self.neighbours.skin;
        let limit = half * half;
        let ctx = KickCtx {
            force: &p.force,
            torque: &p.torque,
            inv_m: &p.inv_mass,
            inv_i: &p.inv_inertia,
            r: &p.radius,
            m: &p.mass,
            reference: if have_ref { reference } else { &[] },
            limit,
            half_dt,
            dt,
        };
        let moved = p
            .velocity
            .par_chunks_mut(KICK_CHUNK)
            .zip(p.spin.par_chunks_mut(KICK_CHUNK))
            .zip(p.velocity_predicted.par_chunks_mut(KICK_CHUNK))
            .zip(p.spin_predicted.par_chunks_mut(KICK_CHUNK))
            .zip(p.position.par_chunks_mut(KICK_CHUNK))
            .zip(self.kin.par_chunks_mut(KICK_CHUNK))
            .enumerate()
            .map(|(c, (((((v, w), vp), wp), x), kin))| kick_drift_chunk(&ctx, c * KICK_CHUNK, v, w, vp, wp, x, kin))
            .reduce(|| false, |a, b| a || b);
        self.kin_fresh = true;
        moved || !have_ref
    }

    fn pack(&mut self) {
        let p = &self.particles;
        self.kin.resize(p.len(), Kin::default());
        self.kin
            .par_iter_mut()
            .enumerate()
            .with_min_len(1024)
            .for_each(|(i, k)| {
                *k = Kin {
                    x: p.position[i],
                    r: p.radius[i],
                    v: p.velocity_predicted[i],
                    m: p.mass[i],
                    w: p.spin_predicted[i],
                    inv_inertia: p.inv_inertia[i],
                }
            });
        self.kin_fresh = true;
    }

    /// Forces and torques at the current positions and (half-step) velocities.
    pub fn compute_forces(&mut self) {
        self.forces(None, None);
    }

    /// `moved`: the rebuild test if already done; `kick`: the half step of a final kick to apply
    /// once the forces are summed.
    fn forces(&mut self, moved: Option<bool>, kick: Option<f64>) {
        let t0 = Instant::now();
        if !self.kin_fresh || self.kin.len() != self.particles.len() {
            self.pack();
        }
        let rebuild = match moved {
            Some(m) => m,
            None => self.neighbours.needs_rebuild(&self.particles.position),
        };
        if rebuild {
            // Cells cover the box with a margin, so a particle pushed slightly through a wall is
            // still found; a particle far outside is reported by `check_faults`.
            let margin = Vec3::repeat(2.0 * self.particles.max_radius() + self.neighbours.skin);
            self.neighbours.build(
                &self.particles.position,
                &self.particles.radius,
                &(self.bounds_lo - margin),
                &(self.bounds_hi + margin),
            );
            self.pair_overlap.clear();
            self.pair_overlap.resize(self.neighbours.pair_count(), 0.0);
            self.update_wall_candidates();
            self.refresh_j_side();
        }
        if self.j_side.len() != self.neighbours.pair_count() || self.pair_overlap.len() != self.j_side.len() {
            self.refresh_j_side();
        }
        let t1 = Instant::now();
        self.pair_forces();
        let t2 = Instant::now();
        self.sum_forces(kick);
        self.kin_fresh = false;
        let t3 = Instant::now();
        self.phase_times.neighbours += (t1 - t0).as_secs_f64();
        self.phase_times.pairs += (t2 - t1).as_secs_f64();
        self.phase_times.sums += (t3 - t2).as_secs_f64();
        self.forces_ready = true;
    }

    /// Contacts in the last force evaluation (particle-particle).
    pub fn contact_count(&self) -> usize {
        self.pair_overlap.iter().filter(|&&d| d > 0.0).count()
    }

    /// The j shares of a new list: all zero (the pair kernel fills the contacts), with the slot
    /// of each pair. Also after a restart, where these are not stored.
    fn refresh_j_side(&mut self) {
        let nl = &self.neighbours;
        let np = nl.pair_count();
        self.j_side.clear();
        self.j_side.resize(np, JSide::default());
        self.j_slot.clear();
        self.j_slot.resize(np, 0);
        for (s, &k) in nl.j_pairs.iter().enumerate() {
            self.j_slot[k as usize] = s as u32;
        }
        if self.pair_overlap.len() != np {
            self.pair_overlap.clear();
            self.pair_overlap.resize(np, 0.0);
        }
        if self.wall_candidates.len() != self.particles.len() {
            self.update_wall_candidates();
        }
    }

    fn update_wall_candidates(&mut self) {
        let p = &self.particles;
        let walls = &self.walls;
        let reach = self.neighbours.skin;
        self.wall_candidates.resize(p.len(), 0);
        self.wall_candidates
            .par_iter_mut()
            .enumerate()
            .with_min_len(1024)
            .for_each(|(i, mask)| {
                *mask = if walls.len() > 64 {
                    u64::MAX
                } else {
                    walls
                        .iter()
                        .enumerate()
                        .filter(|(_, w)| w.overlap(&p.position[i], p.radius[i] + reach) > 0.0)
                        .fold(0u64, |m, (k, _)| m | (1u64 << k))
                };
            });
    }

    /// The pair kernel, over chunks of particles i and their own pairs (i, j > i): the contacts
    /// found are evaluated in batches (`pair_kernel`), then i's share of each is summed in list
    /// order onto gravity and the external force (left in `force`/`torque`) and j's share is
    /// written to its slot in `j_side`. The same operations, in the same order, as a result per
    /// pair summed afterwards: the same bits, whatever the chunks, batches or threads.
    fn pair_forces(&mut self) {
        let p = &mut self.particles;
        let nl = &mut self.neighbours;
        let n = self.kin.len();
        let np = nl.pair_j.len();
        assert!(self.j_slot.len() == np && self.j_side.len() == np && self.pair_overlap.len() == np);
        assert!(nl.history.len() == np && nl.pair_i.len() == np && nl.offsets.len() == n + 1);
        assert!(nl.offsets[n] as usize == np && p.material.len() == n && p.force.len() == n);
        let single = self.laws.single();
        let ctx = PairCtx {
            kin: &self.kin,
            pair_i: &nl.pair_i,
            pair_j: &nl.pair_j,
            slot: &self.j_slot,
            offsets: &nl.offsets,
            mat: &p.material,
            ext_f: &p.external_force,
            ext_t: &p.external_torque,
            laws: &self.laws,
            single,
            uniform: single.map(LawLane::new),
            rolling: self.laws.any_rolling_friction(),
            g: self.gravity,
            dt: self.dt,
            j_side: SharedMut(self.j_side.as_mut_ptr()),
            overlaps: SharedMut(self.pair_overlap.as_mut_ptr()),
            springs: SharedMut(nl.history.as_mut_ptr()),
        };
        p.force
            .par_chunks_mut(PAIR_CHUNK)
            .zip(p.torque.par_chunks_mut(PAIR_CHUNK))
            .enumerate()
            .for_each_init(Batch::new, |batch, (chunk, (f_out, t_out))| {
                pair_chunk(&ctx, chunk * PAIR_CHUNK, f_out, t_out, batch)
            });
    }

    /// Completes each particle's force with the j shares of its pairs (in pair order) and the
    /// walls; with `kick`, also applies the final half kick (as `integrator::kick`).
    fn sum_forces(&mut self, kick: Option<f64>) {
        let p = &mut self.particles;
        let n = p.force.len();
        let nl = &self.neighbours;
        assert!(nl.j_offsets.len() == n + 1 && nl.j_offsets[n] as usize == self.j_side.len());
        assert!(self.wall_candidates.len() == n);
        // One slot per particle even with no walls (the history then holds one unused slot).
        let nw = self.walls.len().max(1);
        let ctx = SumCtx {
            x: &p.position,
            r: &p.radius,
            m: &p.mass,
            mat: &p.material,
            vp: &p.velocity_predicted,
            wp: &p.spin_predicted,
            inv_m: &p.inv_mass,
            inv_i: &p.inv_inertia,
            j_off: &nl.j_offsets,
            j_side: &self.j_side,
            candidates: &self.wall_candidates,
            walls: &self.walls,
            laws: &self.laws,
            dt: self.dt,
            kick,
            nw,
        };
        p.force
            .par_chunks_mut(SUM_CHUNK)
            .zip(p.torque.par_chunks_mut(SUM_CHUNK))
            .zip(p.velocity.par_chunks_mut(SUM_CHUNK))
            .zip(p.spin.par_chunks_mut(SUM_CHUNK))
            .zip(self.wall_history.par_chunks_mut(SUM_CHUNK * nw))
            .enumerate()
            .for_each(|(c, ((((f, t), v), w), h))| sum_chunk(&ctx, c * SUM_CHUNK, f, t, v, w, h));
    }

    /// NaN/Inf, particles outside the box, overlaps beyond the limit: the first one found.
    pub fn check_faults(&self) -> Result<(), StepFault> {
        let p = &self.particles;
        let t = self.time;
        let bad = (0..p.len()).into_par_iter().find_first(|&i| {
            !(p.position[i].iter().all(|c| c.is_finite())
                && p.velocity[i].iter().all(|c| c.is_finite())
                && p.spin[i].iter().all(|c| c.is_finite()))
        });
        if let Some(i) = bad {
            return Err(StepFault(format!(
                "particle {i} has a non-finite state at t = {t:.6e} s (position {:?}, velocity {:?}): the time step is probably too large for the contact stiffness; use dt = \"auto\" or a smaller dt",
                p.position[i].as_slice(),
                p.velocity[i].as_slice()
            )));
        }
        let (lo, hi) = (self.bounds_lo, self.bounds_hi);
        let outside = (0..p.len()).into_par_iter().find_first(|&i| {
            let x = p.position[i];
            let tol = p.radius[i];
            (0..3).any(|k| x[k] < lo[k] - tol || x[k] > hi[k] + tol)
        });
        if let Some(i) = outside {
            return Err(StepFault(format!(
                "particle {i} left the domain at t = {t:.6e} s (position {:?}, domain {:?} to {:?}): close the box with walls or enlarge the domain",
                p.position[i].as_slice(),
                lo.as_slice(),
                hi.as_slice()
            )));
        }
        let (worst, where_) = super::diagnostics::max_overlap_fraction(self);
        if worst > self.max_overlap_fraction {
            return Err(StepFault(format!(
                "overlap {:.3} d at {where_} at t = {t:.6e} s exceeds the limit max_overlap = {} d: the contacts are too soft or the particles too fast for this Δt; stiffen the material, lower dt, or raise [dem] max_overlap",
                worst, self.max_overlap_fraction
            )));
        }
        Ok(())
    }
}

/// Particles per task of the pair kernel.
const PAIR_CHUNK: usize = 128;

/// What the pair kernel reads, and the pair arrays it writes through raw pointers (each task
/// only the pairs of its own particles, and their j slots).
struct PairCtx<'a> {
    kin: &'a [Kin],
    pair_i: &'a [u32],
    pair_j: &'a [u32],
    slot: &'a [u32],
    offsets: &'a [u32],
    mat: &'a [u16],
    ext_f: &'a [Vec3],
    ext_t: &'a [Vec3],
    laws: &'a ContactTable,
    single: Option<&'a ContactLaw>,
    uniform: Option<LawLane>,
    rolling: bool,
    g: Vec3,
    dt: f64,
    j_side: SharedMut<JSide>,
    overlaps: SharedMut<f64>,
    springs: SharedMut<Vec3>,
}

/// The pairs of particles i0..i0 + f_out.len(), in list order, as one flat loop: each pair is
/// written into the batch's next slot and the slot kept only if the two touch (no branch on
/// the contact test).
#[inline(never)]
fn pair_chunk(ctx: &PairCtx, i0: usize, f_out: &mut [Vec3], t_out: &mut [Vec3], batch: &mut Batch) {
    let kin = ctx.kin;
    let n = kin.len();
    let i1 = i0 + f_out.len();
    assert!(i1 <= n && t_out.len() == f_out.len() && ctx.ext_f.len() == n && ctx.ext_t.len() == n);
    for (il, (f, t)) in f_out.iter_mut().zip(t_out.iter_mut()).enumerate() {
        *f = ctx.g * kin[i0 + il].m + ctx.ext_f[i0 + il];
        *t = ctx.ext_t[i0 + il];
    }
    let (a, b) = (ctx.offsets[i0] as usize, ctx.offsets[i1] as usize);
    let (pi, pj) = (&ctx.pair_i[a..b], &ctx.pair_j[a..b]);
    batch.len = 0;
    for (k, (&i, &j)) in (a..b).zip(pi.iter().zip(pj)) {
        let (i, j) = (i as usize, j as usize);
        debug_assert!(i0 <= i && i < i1 && j < n);
        // SAFETY: the list holds particle indices < n = kin.len(); pair k (a <= k < b) belongs to
        // particle i of this chunk (pair_i), so its entries of the pair arrays (of length np >=
        // b, checked by the caller) are this task's alone.
        let (ki, kj, overlap, spring) = unsafe {
            (
                kin.get_unchecked(i),
                kin.get_unchecked(j),
                &mut *ctx.overlaps.0.add(k),
                ctx.springs.0.add(k),
            )
        };
        let d = ki.x - kj.x;
        let dist2 = d.norm_squared();
        let sum_r = ki.r + kj.r;
        let apart = dist2 >= sum_r * sum_r;
        // batch.len < CAP here (flushed when it reaches CAP), so the mask changes nothing.
        let c = batch.len & (CAP - 1);
        batch.pair[c] = k as u32;
        batch.i[c] = i as u32;
        batch.j[c] = j as u32;
        batch.len = c + (!apart) as usize;
        if apart && *overlap > 0.0 {
            // The contact ended: its spring and j share go back to zero.
            *overlap = 0.0;
            // SAFETY: as above; j_slot is a permutation of 0..np (the inverse of j_pairs), so
            // slot[k] belongs to this pair alone.
            unsafe {
                *spring = Vec3::zeros();
                *ctx.j_side.0.add(*ctx.slot.get_unchecked(k) as usize) = JSide::default();
            }
        }
        if batch.len == CAP {
            flush(ctx, i0, f_out, t_out, batch);
        }
    }
    if batch.len > 0 {
        flush(ctx, i0, f_out, t_out, batch);
    }
}

/// Gathers the inputs of the batch's contacts, evaluates them and hands out the results, in
/// contact order.
#[inline(never)]
fn flush(ctx: &PairCtx, i0: usize, f_out: &mut [Vec3], t_out: &mut [Vec3], batch: &mut Batch) {
    let len = batch.len.min(CAP);
    let kin = ctx.kin;
    for c in 0..len {
        let (k, i, j) = (batch.pair[c] as usize, batch.i[c] as usize, batch.j[c] as usize);
        let (ki, kj) = (&kin[i], &kin[j]);
        // The same operations as the contact test of `pair_chunk`: the same bits.
        let d = ki.x - kj.x;
        let dist2 = d.norm_squared();
        let (ri, rj) = (ki.r, kj.r);
        let dv = ki.v - kj.v;
        let ws = ki.w * ri + kj.w * rj;
        debug_assert!(k < ctx.slot.len());
        // SAFETY: pair k was added by `pair_chunk` for this chunk: see the argument there.
        let s = unsafe { *ctx.springs.0.add(k) };
        batch.dx[c] = d.x;
        batch.dy[c] = d.y;
        batch.dz[c] = d.z;
        batch.dist2[c] = dist2;
        batch.ri[c] = ri;
        batch.rj[c] = rj;
        batch.mi[c] = ki.m;
        batch.mj[c] = kj.m;
        batch.dvx[c] = dv.x;
        batch.dvy[c] = dv.y;
        batch.dvz[c] = dv.z;
        batch.wsx[c] = ws.x;
        batch.wsy[c] = ws.y;
        batch.wsz[c] = ws.z;
        batch.sx[c] = s.x;
        batch.sy[c] = s.y;
        batch.sz[c] = s.z;
        if ctx.uniform.is_none() {
            batch.law[c] = LawLane::new(ctx.laws.get(ctx.mat[i], ctx.mat[j]));
        }
    }
    batch.compute(ctx.dt, ctx.uniform.as_ref());
    for c in 0..len {
        let (k, i, j) = (batch.pair[c] as usize, batch.i[c] as usize, batch.j[c] as usize);
        let force = Vec3::new(batch.fx[c], batch.fy[c], batch.fz[c]);
        let mut t_i = Vec3::new(batch.tix[c], batch.tiy[c], batch.tiz[c]);
        let mut t_j = Vec3::new(batch.tjx[c], batch.tjy[c], batch.tjz[c]);
        if ctx.rolling {
            let law = match ctx.single {
                Some(l) => l,
                None => ctx.laws.get(ctx.mat[i], ctx.mat[j]),
            };
            if law.rolling_friction > 0.0 {
                let (ki, kj) = (&ctx.kin[i], &ctx.kin[j]);
                let w_rel = ki.w - kj.w;
                let inv = ki.inv_inertia + kj.inv_inertia;
                let t_r = rolling_torque(law, batch.r_eff[c], batch.f_n[c], &w_rel, inv, ctx.dt);
                t_i += t_r;
                t_j -= t_r;
            }
        }
        f_out[i - i0] += force;
        t_out[i - i0] += t_i;
        debug_assert!(k < ctx.slot.len());
        // SAFETY: pair k was added by `pair_chunk` for this chunk: see the argument there.
        unsafe {
            *ctx.springs.0.add(k) = Vec3::new(batch.sx[c], batch.sy[c], batch.sz[c]);
            *ctx.overlaps.0.add(k) = batch.delta[c];
            *ctx.j_side.0.add(*ctx.slot.get_unchecked(k) as usize) = JSide { force, torque: t_j };
        }
    }
    batch.len = 0;
}

/// Particles per task of the first pass and of the per-particle sums.
const KICK_CHUNK: usize = 1024;
const SUM_CHUNK: usize = 256;

struct KickCtx<'a> {
    force: &'a [Vec3],
    torque: &'a [Vec3],
    inv_m: &'a [f64],
    inv_i: &'a [f64],
    r: &'a [f64],
    m: &'a [f64],
    /// Positions at the last build, or empty (then a rebuild is due anyway).
    reference: &'a [Vec3],
    limit: f64,
    half_dt: f64,
    dt: f64,
}

/// `DemWorld::kick_drift_pack` for particles i0..i0 + v.len(); whether one moved too far.
#[allow(clippy::too_many_arguments)]
#[inline(never)]
fn kick_drift_chunk(
    ctx: &KickCtx,
    i0: usize,
    v: &mut [Vec3],
    w: &mut [Vec3],
    vp: &mut [Vec3],
    wp: &mut [Vec3],
    x: &mut [Vec3],
    kin: &mut [Kin],
) -> bool {
    let len = v.len();
    let i1 = i0 + len;
    let (force, torque) = (&ctx.force[i0..i1], &ctx.torque[i0..i1]);
    let (inv_m, inv_i, r, m) = (&ctx.inv_m[i0..i1], &ctx.inv_i[i0..i1], &ctx.r[i0..i1], &ctx.m[i0..i1]);
    assert!(w.len() == len && vp.len() == len && wp.len() == len && x.len() == len && kin.len() == len);
    let (half_dt, dt) = (ctx.half_dt, ctx.dt);
    for k in 0..len {
        let dv = force[k] * (half_dt * inv_m[k]);
        let dw = torque[k] * (half_dt * inv_i[k]);
        v[k] += dv;
        w[k] += dw;
        vp[k] = v[k] + dv;
        wp[k] = w[k] + dw;
        x[k] += v[k] * dt;
        kin[k] = Kin {
            x: x[k],
            r: r[k],
            v: vp[k],
            m: m[k],
            w: wp[k],
            inv_inertia: inv_i[k],
        };
    }
    if ctx.reference.is_empty() {
        return true;
    }
    let reference = &ctx.reference[i0..i1];
    let limit = ctx.limit;
    x.iter()
        .zip(reference)
        .fold(false, |moved, (x, r)| moved | ((x - r).norm_squared() > limit))
}

struct SumCtx<'a> {
    x: &'a [Vec3],
    r: &'a [f64],
    m: &'a [f64],
    mat: &'a [u16],
    vp: &'a [Vec3],
    wp: &'a [Vec3],
    inv_m: &'a [f64],
    inv_i: &'a [f64],
    j_off: &'a [u32],
    j_side: &'a [JSide],
    candidates: &'a [u64],
    walls: &'a [PlaneWall],
    laws: &'a ContactTable,
    dt: f64,
    kick: Option<f64>,
    nw: usize,
}

/// `DemWorld::sum_forces` for particles i0..i0 + f.len().
#[allow(clippy::too_many_arguments)]
#[inline(never)]
fn sum_chunk(
    ctx: &SumCtx,
    i0: usize,
    f_out: &mut [Vec3],
    t_out: &mut [Vec3],
    v_out: &mut [Vec3],
    w_out: &mut [Vec3],
    hist: &mut [Vec3],
) {
    let len = f_out.len();
    let i1 = i0 + len;
    let nw = ctx.nw;
    assert!(t_out.len() == len && v_out.len() == len && w_out.len() == len && hist.len() == len * nw);
    let j_off = &ctx.j_off[i0..i1 + 1];
    let (inv_m, inv_i, cand) = (&ctx.inv_m[i0..i1], &ctx.inv_i[i0..i1], &ctx.candidates[i0..i1]);
    let j_side = ctx.j_side;
    for k in 0..len {
        let mut f = f_out[k];
        let mut t = t_out[k];
        for res in &j_side[j_off[k] as usize..j_off[k + 1] as usize] {
            f -= res.force;
            t += res.torque;
        }
        let mut mask = cand[k];
        if mask != 0 {
            let i = i0 + k;
            let (x, r, m) = (ctx.x[i], ctx.r[i], ctx.m[i]);
            let (v_i, w_i) = (ctx.vp[i], ctx.wp[i]);
            let hist = &mut hist[k * nw..(k + 1) * nw];
            while mask != 0 {
                let w = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                let (Some(wall), Some(spring)) = (ctx.walls.get(w), hist.get_mut(w)) else {
                    break;
                };
                let delta = wall.overlap(&x, r);
                if delta <= 0.0 {
                    *spring = Vec3::zeros();
                    continue;
                }
                let n = wall.normal;
                let v_rel = v_i - (w_i * r).cross(&n);
                let law = ctx.laws.get(ctx.mat[i], wall.material);
                let cf = contact_force(law, r, m, delta, &n, &v_rel, spring, ctx.dt);
                f += n * cf.normal + cf.tangential;
                t -= n.cross(&cf.tangential) * r;
            }
        }
        f_out[k] = f;
        t_out[k] = t;
        if let Some(half_dt) = ctx.kick {
            v_out[k] += f * (half_dt * inv_m[k]);
            w_out[k] += t * (half_dt * inv_i[k]);
        }
    }
}

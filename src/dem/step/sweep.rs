//! The sweep: a member's particles in index order, their list pairs tested and evaluated a
//! batch at a time, each partner given its share at once, and every particle completed as
//! soon as all its pairs are summed (see `step` for the order of the stages).

use super::arrays::{StepArrays, StepCtx};
use super::drift::{larger, Drift, Motion};
use super::near_list::NearStep;
use super::pair_gather::{gather, ContactInputs};
use super::pair_kernel::{Batch, LawLane, CAP};
use super::pair_scatter::{hand_out, keep_pairs};
use super::pair_test::{mode, prefetch as prefetch_line, test_pairs, Ahead, NearOut, PairInputs, Place};
use super::records::{PackedParticle, Share, SUMS};
use super::team;
use crate::dem::hertz_mindlin::rolling_torque;
use crate::dem::Vec3;
use std::ops::Range;

impl StepArrays {
    /// The member's sweep (module doc): its particles' pairs in list order, each partner's
    /// share added to its sum, and each particle neither deferred nor late completed as soon
    /// as its pairs are (`complete`; the late ones after the barrier: `finish_late`). With
    /// `kick`, the final half kick; with `next`, then the next step's first half, and the
    /// largest of what its drift measures (`kick_drift`; else 0). `near` says which list the
    /// contact test walks (the same contacts either way); `stamp` marks the kept shares; `peak`
    /// becomes the larger of itself and the largest overlap over the smaller diameter of the
    /// member's contacts.
    ///
    /// # Safety
    /// `c` is of the state and engine the arrays were taken from, with its split for this
    /// team; every member's particles were drifted and their sums reset before (a barrier
    /// between), and each member calls this once per step. Then a member writes only its own
    /// particles' entries, and the sums of its own not deferred partners (a later member's
    /// partner is deferred); it reads the kernel inputs of partners, which no one writes until
    /// they are completed, after all their pairs.
    pub(super) unsafe fn sweep_of_member(
        &self,
        m: &team::Member,
        c: &StepCtx,
        kick: Option<f64>,
        next: Option<&Drift>,
        near: NearStep,
        stamp: u64,
        peak: &mut f64,
    ) -> Motion {
        assert!(self.pairs_ok);
        let own = c.split.range(m.index);
        // The member's late particles are completed after the barrier (`split`).
        let stop = c.split.late_start(m.index);
        let mut batch = Batch::new();
        let (d, with_next) = match next {
            Some(d) => (d, true),
            None => (&Drift::NONE, false),
        };
        if !self.near_ok {
            let mut none = NearOut {
                k: std::ptr::null_mut(),
                i: std::ptr::null_mut(),
                j: std::ptr::null_mut(),
                len: 0,
                gap: 0.0,
            };
            return match with_next {
                true => {
                    self.sweep::<true, { mode::LIST }>(c, d, kick, own, stop, &mut batch, &mut none, 0, stamp, peak)
                }
                false => {
                    self.sweep::<false, { mode::LIST }>(c, d, kick, own, stop, &mut batch, &mut none, 0, stamp, peak)
                }
            };
        }
        // Member m's entries of the near list start at its first pair of the list (the arrays
        // hold one per list pair and a count per member: `near_ok`).
        let start = c.nl.offsets[own.start] as usize;
        let len = self.near_len.0.add(m.index);
        let mut out = NearOut {
            k: self.near_k.0.add(start),
            i: self.near_i.0.add(start),
            j: self.near_j.0.add(start),
            len: 0,
            gap: 0.0,
        };
        match (near, with_next) {
            (NearStep::Use, true) => {
                self.sweep::<true, { mode::NEAR }>(c, d, kick, own, stop, &mut batch, &mut out, *len, stamp, peak)
            }
            (NearStep::Use, false) => {
                self.sweep::<false, { mode::NEAR }>(c, d, kick, own, stop, &mut batch, &mut out, *len, stamp, peak)
            }
            (NearStep::Build(gap), with_next) => {
                out.gap = gap;
                let motion = if with_next {
                    self.sweep::<true, { mode::LIST_AND_NEAR }>(
                        c, d, kick, own, stop, &mut batch, &mut out, 0, stamp, peak,
                    )
                } else {
                    self.sweep::<false, { mode::LIST_AND_NEAR }>(
                        c, d, kick, own, stop, &mut batch, &mut out, 0, stamp, peak,
                    )
                };
                *len = out.len;
                motion
            }
            (NearStep::List, true) => {
                self.sweep::<true, { mode::LIST }>(c, d, kick, own, stop, &mut batch, &mut out, 0, stamp, peak)
            }
            (NearStep::List, false) => {
                self.sweep::<false, { mode::LIST }>(c, d, kick, own, stop, &mut batch, &mut out, 0, stamp, peak)
            }
        }
    }

    /// The pairs of `own`'s particles in list order, tested a batch at a time (`pair_test`);
    /// after each flush, the particles below the next pair's i have all their pairs done (the
    /// list is sorted by i, and a partner's pairs with lower particles come before) and are
    /// completed. MODE says which list the test walks: the list's pairs of `own`, or the
    /// member's `near_len` entries of the near list (a subset in the same order), or the list
    /// while writing the near list to `near`. A list with image pairs (periodic axes) takes
    /// its own instance, so that the closed box's sweep is the code it always was.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    unsafe fn sweep<const NEXT: bool, const MODE: u8>(
        &self,
        c: &StepCtx,
        d: &Drift,
        kick: Option<f64>,
        own: Range<usize>,
        stop: usize,
        batch: &mut Batch,
        near: &mut NearOut,
        near_len: usize,
        stamp: u64,
        peak: &mut f64,
    ) -> Motion {
        if c.nl.pair_shift.is_empty() {
            self.sweep_closed::<NEXT, MODE>(c, d, kick, own, stop, batch, near, near_len, stamp, peak)
        } else {
            self.sweep_periodic::<NEXT, MODE>(c, d, kick, own, stop, batch, near, near_len, stamp, peak)
        }
    }

    /// `sweep_in` for a closed box.
    #[inline(never)]
    #[allow(clippy::too_many_arguments)]
    unsafe fn sweep_closed<const NEXT: bool, const MODE: u8>(
        &self,
        c: &StepCtx,
        d: &Drift,
        kick: Option<f64>,
        own: Range<usize>,
        stop: usize,
        batch: &mut Batch,
        near: &mut NearOut,
        near_len: usize,
        stamp: u64,
        peak: &mut f64,
    ) -> Motion {
        self.sweep_in::<NEXT, MODE, false>(c, d, kick, own, stop, batch, near, near_len, stamp, peak)
    }

    /// `sweep_in` with image pairs, kept apart from the hot code of the closed box (`cold`
    /// places it elsewhere in the binary; it is as fast when it runs).
    #[cold]
    #[inline(never)]
    #[allow(clippy::too_many_arguments)]
    unsafe fn sweep_periodic<const NEXT: bool, const MODE: u8>(
        &self,
        c: &StepCtx,
        d: &Drift,
        kick: Option<f64>,
        own: Range<usize>,
        stop: usize,
        batch: &mut Batch,
        near: &mut NearOut,
        near_len: usize,
        stamp: u64,
        peak: &mut f64,
    ) -> Motion {
        self.sweep_in::<NEXT, MODE, true>(c, d, kick, own, stop, batch, near, near_len, stamp, peak)
    }

    /// `sweep`, with PERIODIC the contact test of image pairs.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    unsafe fn sweep_in<const NEXT: bool, const MODE: u8, const PERIODIC: bool>(
        &self,
        c: &StepCtx,
        d: &Drift,
        kick: Option<f64>,
        own: Range<usize>,
        stop: usize,
        batch: &mut Batch,
        near: &mut NearOut,
        near_len: usize,
        stamp: u64,
        peak: &mut f64,
    ) -> Motion {
        let nl = c.nl;
        let (a, b) = (nl.offsets[own.start] as usize, nl.offsets[own.end] as usize);
        let mut inp = PairInputs {
            place: self.place.0 as *const Place,
            overlaps: self.overlaps.0 as *const f64,
            pair_i: nl.pair_i.as_ptr(),
            pair_j: nl.pair_j.as_ptr(),
            pair_k: std::ptr::null(),
            kin: self.packed.0 as *const u8,
            kin_size: std::mem::size_of::<PackedParticle>(),
            springs: self.springs.0 as *const u8,
            eff: self.pair_eff.0 as *const u8,
            shift: if PERIODIC {
                nl.pair_shift.as_ptr()
            } else {
                std::ptr::null()
            },
            shifts: if PERIODIC { c.shifts.as_ptr() } else { std::ptr::null() },
        };
        let mut ahead = Ahead::for_pairs(nl.pair_j.len());
        let (a, b) = if MODE == mode::NEAR {
            (inp.pair_i, inp.pair_j, inp.pair_k) = (near.i as *const u32, near.j as *const u32, near.k as *const u32);
            // Entries 0..near_len from the member's start (at most its b − a list pairs).
            (0, near_len.min(b - a))
        } else {
            (a, b)
        };
        let mut done = own.start;
        let mut motion = Motion::default();
        batch.largest = larger(*peak, c.overlap_floor);
        let mut e = a;
        while e < b {
            // SAFETY: entries a..b are this member's and hold pair indices of its pairs and
            // particle indices < n (`pairs_ok`, which also holds the shift codes to one per
            // pair; the near list was written by this member's last build for this list and
            // split); the batch is empty after each flush; `near` has room for the member's
            // pairs.
            e = test_pairs::<MODE, PERIODIC>(&inp, e, b, batch, near, &mut ahead, c.simd);
            self.flush(c, batch, stamp);
            let next_i = if e < b { *inp.pair_i.add(e) as usize } else { own.end };
            let upto = next_i.min(stop);
            motion = motion.max(self.complete::<NEXT>(c, d, kick, done..upto));
            done = done.max(upto);
        }
        *peak = batch.largest;
        motion.max(self.complete::<NEXT>(c, d, kick, done..stop))
    }

    /// The member's late particles (see `split`), after every sweep of the step.
    ///
    /// # Safety
    /// As `finish_deferred`.
    pub(super) unsafe fn finish_late(
        &self,
        m: &team::Member,
        c: &StepCtx,
        kick: Option<f64>,
        next: Option<&Drift>,
    ) -> Motion {
        let late = c.split.late_start(m.index)..c.split.range(m.index).end;
        match next {
            Some(d) => self.complete::<true>(c, d, kick, late),
            None => self.complete::<false>(c, &Drift::NONE, kick, late),
        }
    }

    /// Gathers the rest of the inputs of the batch's contacts, evaluates them and adds the
    /// results to the sums of both particles (or keeps them, for a deferred one), in contact
    /// order: the list's order; `batch.largest` is raised to the largest overlap among them.
    #[inline(never)]
    unsafe fn flush(&self, c: &StepCtx, batch: &mut Batch, stamp: u64) {
        for &k in &batch.ended[..batch.ended_len.min(CAP)] {
            let k = k as usize;
            // SAFETY: pair k was queued by `sweep` for this member: see the argument there.
            *self.overlaps.0.add(k) = 0.0;
            *self.springs.0.add(k) = Vec3::zeros();
        }
        batch.ended_len = 0;
        let len = batch.len.min(CAP);
        let inputs = ContactInputs {
            kin: self.packed.0 as *const f64,
            springs: self.springs.0,
            eff: self.pair_eff.0,
        };
        // SAFETY: the batch's pairs and particles are the list's (see `sweep`).
        gather(&inputs, batch, c.simd);
        if c.uniform.is_none() {
            for s in 0..len {
                let (i, j) = (batch.i[s] as usize, batch.j[s] as usize);
                batch.law[s] = LawLane::new(c.laws.get(c.p.material[i], c.p.material[j]));
            }
        }
        batch.compute(c.dt, c.uniform.as_ref(), c.simd);
        let keep = c.split.any_deferred();
        let deferred = c.split.deferred();
        if c.rolling {
            self.hand_out_rolling(c, batch, stamp);
            batch.len = 0;
            return;
        }
        // The list pairs' springs and overlaps, and the shares of deferred particles (kept for
        // `finish_deferred`, with the torques as the hand-out makes them).
        let mut keep_j = 0u64;
        // SAFETY: the batch's pairs are this member's (see `sweep`).
        keep_pairs(batch, self.springs.0 as *mut f64, self.overlaps.0, c.simd);
        if keep {
            for s in 0..len {
                let (k, i, j) = (batch.pair[s] as usize, batch.i[s] as usize, batch.j[s] as usize);
                let force = Vec3::new(batch.fx[s], batch.fy[s], batch.fz[s]);
                let arm = Vec3::new(batch.cx[s], batch.cy[s], batch.cz[s]);
                if deferred[i] {
                    *self.kept_i.0.add(c.split.kept_i_slot(i, k)) = Share {
                        force,
                        torque: arm * -batch.ri[s],
                        stamp,
                    };
                }
                if deferred[j] {
                    *self.kept_j.0.add(c.split.kept_j_slot(k)) = Share {
                        force,
                        torque: arm * -batch.rj[s],
                        stamp,
                    };
                    keep_j |= 1 << s;
                }
            }
        }
        // SAFETY: i and the partners not kept are this member's particles (a partner of a
        // later member is deferred); a deferred i's sum takes its shares too, unused
        // (`finish_deferred` starts afresh).
        hand_out(batch, (self.packed.0 as *mut f64).add(SUMS), c.simd, keep_j);
        batch.len = 0;
    }

    /// The hand-out with rolling resistance: the rolling torque of each contact added to its
    /// two torques (`rolling_torque`), then both shares as `hand_out` adds them, one contact
    /// at a time (the same order: see `pair_scatter`). The same code at every level.
    unsafe fn hand_out_rolling(&self, c: &StepCtx, batch: &Batch, stamp: u64) {
        let keep = c.split.any_deferred();
        let deferred = c.split.deferred();
        for s in 0..batch.len.min(CAP) {
            let (k, i, j) = (batch.pair[s] as usize, batch.i[s] as usize, batch.j[s] as usize);
            let force = Vec3::new(batch.fx[s], batch.fy[s], batch.fz[s]);
            let arm = Vec3::new(batch.cx[s], batch.cy[s], batch.cz[s]);
            let (mut t_i, mut t_j) = (arm * -batch.ri[s], arm * -batch.rj[s]);
            let law = match c.single {
                Some(l) => l,
                None => c.laws.get(c.p.material[i], c.p.material[j]),
            };
            if law.rolling_friction > 0.0 {
                let (ki, kj) = (&*self.kin_at(i), &*self.kin_at(j));
                let w_rel = ki.w - kj.w;
                let inv = ki.inv_inertia + kj.inv_inertia;
                let t_r = rolling_torque(law, batch.r_eff[s], batch.f_n[s], &w_rel, inv, c.dt);
                t_i += t_r;
                t_j -= t_r;
            }
            // SAFETY: as in `flush`.
            *self.springs.0.add(k) = Vec3::new(batch.sx[s], batch.sy[s], batch.sz[s]);
            *self.overlaps.0.add(k) = batch.delta[s];
            let j_deferred = keep && deferred[j];
            if keep && deferred[i] {
                *self.kept_i.0.add(c.split.kept_i_slot(i, k)) = Share {
                    force,
                    torque: t_i,
                    stamp,
                };
            }
            if j_deferred {
                *self.kept_j.0.add(c.split.kept_j_slot(k)) = Share {
                    force,
                    torque: t_j,
                    stamp,
                };
            } else {
                let sum = &mut *self.sums_at(j);
                sum.f -= force;
                sum.t += t_j;
            }
            let sum = &mut *self.sums_at(i);
            sum.f += force;
            sum.t += t_i;
        }
    }

    /// Completes the particles of `range` that are not deferred: their sums hold every pair.
    #[inline(always)]
    unsafe fn complete<const NEXT: bool>(
        &self,
        c: &StepCtx,
        d: &Drift,
        kick: Option<f64>,
        range: Range<usize>,
    ) -> Motion {
        let keep = c.split.any_deferred();
        let deferred = c.split.deferred();
        let mut motion = Motion::default();
        let n = c.candidates.len();
        for q in range {
            // The wall springs of the particle a few ahead (the next completed, in index
            // order), if it has candidate walls: sparse in a large array, they would miss the
            // cache (a tenth of the completions' time). Else a line at hand is named instead
            // (a select, not a branch: candidates come and go along each row of a bed).
            let ahead = q + WALLS_AHEAD;
            if ahead < n {
                let mask = c.candidates[ahead];
                // A set bit is a wall index below nw (all bits with more than 64 walls).
                let slot = ahead * self.nw + (mask.trailing_zeros() as usize).min(self.nw - 1);
                let line = if mask != 0 {
                    self.wall_history.0.add(slot) as *const u8
                } else {
                    self.sums_at(q) as *const u8
                };
                prefetch_line(line);
            }
            if keep && deferred[q] {
                continue;
            }
            let sum = *self.sums_at(q);
            motion = motion.max(self.finish::<NEXT>(c, d, kick, q, sum.f, sum.t));
        }
        motion
    }

    /// The member's deferred particles, after every sweep: the sum of the kept results of
    /// their contacts in list order (partners below first, then their own pairs), as the sweep
    /// would have added them; then as `complete`.
    ///
    /// # Safety
    /// As `sweep_of_member`, and every member's sweep of the step is done.
    pub(super) unsafe fn finish_deferred(
        &self,
        m: &team::Member,
        c: &StepCtx,
        kick: Option<f64>,
        next: Option<&Drift>,
        stamp: u64,
    ) -> Motion {
        assert!(self.pairs_ok);
        let nl = c.nl;
        let mut motion = Motion::default();
        let list = c.split.deferred_of(m.index);
        for (x, &q) in list.iter().enumerate() {
            let q = q as usize;
            // The shares of a deferred particle a few ahead: many were written by the member
            // below, in its cache, and one particle's lines are too few for the hardware to
            // run ahead of them.
            if let Some(&ahead) = list.get(x + DEFERRED_AHEAD) {
                let a = ahead as usize;
                for pos in nl.j_offsets[a] as usize..nl.j_offsets[a + 1] as usize {
                    prefetch_line(self.kept_j.0.add(c.split.kept_j_slot_at(a, pos)) as *const u8);
                }
                for k in nl.offsets[a] as usize..nl.offsets[a + 1] as usize {
                    prefetch_line(self.kept_i.0.add(c.split.kept_i_slot(a, k)) as *const u8);
                }
            }
            let (mut f, mut t) = c.base(q);
            // Every list pair's share is read and taken where this sweep wrote it (the pair
            // touches), without a branch (a test per pair would mispredict on about every
            // other one); the others are stale or default, never used. Both runs are contiguous.
            for pos in nl.j_offsets[q] as usize..nl.j_offsets[q + 1] as usize {
                let r = &*self.kept_j.0.add(c.split.kept_j_slot_at(q, pos));
                let on = r.stamp == stamp;
                f = pick(on, f - r.force, f);
                t = pick(on, t + r.torque, t);
            }
            for k in nl.offsets[q] as usize..nl.offsets[q + 1] as usize {
                let r = &*self.kept_i.0.add(c.split.kept_i_slot(q, k));
                let on = r.stamp == stamp;
                f = pick(on, f + r.force, f);
                t = pick(on, t + r.torque, t);
            }
            motion = motion.max(match next {
                Some(d) => self.finish::<true>(c, d, kick, q, f, t),
                None => self.finish::<false>(c, &Drift::NONE, kick, q, f, t),
            });
        }
        motion
    }
}

/// How many particles ahead `complete` asks for the wall springs.
const WALLS_AHEAD: usize = 8;

/// How many deferred particles ahead `finish_deferred` asks for the shares.
const DEFERRED_AHEAD: usize = 4;

/// `a` if `on`, else `b`, per component as selects (no branch).
#[inline(always)]
fn pick(on: bool, a: Vec3, b: Vec3) -> Vec3 {
    let mask = if on { u64::MAX } else { 0 };
    let one = |x: f64, y: f64| f64::from_bits((x.to_bits() & mask) | (y.to_bits() & !mask));
    Vec3::new(one(a.x, b.x), one(a.y, b.y), one(a.z, b.z))
}

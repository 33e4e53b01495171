//! A region of steps: `run_steps` cuts the steps into parallel regions (see `team`), each
//! running until a neighbour rebuild is due or `REGION_STEPS` have passed, the team's
//! threads woken once per region instead of once per step.

use super::arrays::{StepArrays, StepCtx};
use super::drift::{larger, Drift, DriftBound, Motion};
use super::engine::{PhaseTimes, StepEngine};
use super::team;
use crate::dem::DemState;
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

impl StepEngine {
    /// `k` velocity-Verlet steps with the external force/torque unchanged: as `k` calls of
    /// `step` (the same bits), but in one parallel region until a neighbour rebuild is due, so
    /// the pool's threads wake once per region, not once per step (see `team`).
    pub(crate) fn run_steps(&mut self, state: &mut DemState, k: u64) {
        let half = 0.5 * state.dt;
        let mut left = k;
        while left > 0 {
            if !state.forces_ready {
                self.forces(state, None, None);
            }
            let (mut done, kicked) = self.steps_in_one_region(state, left.min(REGION_STEPS), half);
            if kicked {
                // The drift left some particle more than half the skin from where the list was
                // built (or the pair arrays are to be set up after a restart): rebuild, then
                // the forces and the second half kick of that step.
                self.forces(state, None, Some(half));
                done += 1;
            }
            for _ in 0..done {
                state.time += state.dt;
                state.steps += 1;
            }
            left -= done;
        }
    }

    /// Up to `k` steps in one parallel region (see `team`). Each member first gives its
    /// particles the first half kick with the prediction of the end-of-step velocity, the drift
    /// and the packing of the pair kernel's inputs; then, unless some particle moved more than
    /// half the skin since the last build, every step is one sweep (module doc): pair forces,
    /// sums with the final half kick, and the next step's first half, particle by particle.
    /// Returns the steps completed and whether one more was kicked and drifted but awaits a
    /// rebuild and its forces.
    fn steps_in_one_region(&mut self, state: &mut DemState, k: u64, half_dt: f64) -> (u64, bool) {
        let dt = state.dt;
        let n = state.particles.len();
        self.fit_packed(state);
        let have_ref = state.neighbours.reference().len() == n && state.neighbours.offsets.len() == n + 1;
        if have_ref {
            // After a restart or a change of team size: the split and kept results are not stored.
            self.prepare_pair_arrays(state);
        }
        // Without a list, the region stops after the first drift and the caller builds one.
        let lists_ok = have_ref && self.pair_arrays_match(state);
        let half = 0.5 * state.neighbours.skin;
        let limit = half * half;
        let near_start = self.near_state(state);
        // Step s's sweep is stamped first_stamp + s.
        let first_stamp = self.sweeps + 1;
        self.sweeps += k;
        let arrays = StepArrays::new(state, self);
        let ctx = StepCtx::new(state, self);
        let reference = state.neighbours.reference();
        let reference = if have_ref { reference } else { &[] };
        // The first step whose drift calls for a rebuild (only ever lowered, so a member that
        // reads it for step s sees every member's verdict on s, and no later one matters).
        let moved = AtomicU64::new(if lists_ok { u64::MAX } else { 0 });
        let times = std::sync::Mutex::new(PhaseTimes::default());
        let drift = Drift {
            reference,
            half_dt,
            dt,
            exact: true,
        };
        let split = &self.split;
        let members = rayon::current_num_threads();
        // Per member, the seconds of its sweeps, deferred sums and late particles (for
        // `Split::rebalance` and `rebalance_late`).
        let busy: Vec<[AtomicU64; 3]> = (0..members).map(|_| Default::default()).collect();
        let near_end = std::sync::Mutex::new(near_start);
        // Per member and step parity, the largest displacement of its particles in the drift
        // into the step (f64 bits): written before the barrier of step s, in slot s % 2, read
        // after it by every member; slot s % 2 is written again only after the barrier of s + 1.
        let step_max: Vec<[AtomicU64; 2]> = (0..members).map(|_| Default::default()).collect();
        // Per member, the largest overlap over the smaller diameter of its contacts (f64 bits).
        let peaks: Vec<AtomicU64> = (0..members).map(|_| AtomicU64::new(0)).collect();
        team::run(|m| {
            let mut local = PhaseTimes::default();
            let mut peak_here: f64 = 0.0;
            let (mut busy_here, mut deferred_here, mut late_here) = (0.0, 0.0, 0.0);
            let t0 = Instant::now();
            let own = if lists_ok { split.range(m.index) } else { m.share(n) };
            // SAFETY: each member writes only its own particles' entries of the per-particle
            // arrays, and reads force/torque there, which only its own `sync_sums` wrote.
            let first = unsafe { arrays.kick_drift_range(&ctx, own.clone(), &drift) };
            let d2 = first.measure;
            let mut moved_here = d2 > limit || reference.is_empty();
            let mut bound = DriftBound::new(d2, half);
            let mut near = near_start;
            let publish = |s: u64, motion: &Motion| {
                if let Some(slots) = step_max.get(m.index) {
                    slots[(s % 2) as usize].store((motion.speed2.sqrt() * dt).to_bits(), Ordering::Relaxed);
                }
            };
            publish(0, &first);
            local.integrate += t0.elapsed().as_secs_f64();
            for s in 0..k {
                if moved_here {
                    moved.fetch_min(s, Ordering::Relaxed);
                }
                let t0 = Instant::now();
                m.sync();
                let t1 = Instant::now();
                local.integrate += (t1 - t0).as_secs_f64();
                if moved.load(Ordering::Relaxed) <= s {
                    break;
                }
                let this = Drift {
                    exact: bound.exact,
                    ..drift
                };
                let next = (s + 1 < k).then_some(&this);
                let largest = step_max
                    .iter()
                    .map(|slots| f64::from_bits(slots[(s % 2) as usize].load(Ordering::Relaxed)))
                    .fold(0.0, larger);
                let near_step = near.step(largest);
                // SAFETY: every member's drift is done (the barrier above), and the split is
                // this list's (`lists_ok`): see `sweep_of_member`.
                let stamp = first_stamp + s;
                let mut motion =
                    unsafe { arrays.sweep_of_member(m, &ctx, Some(half_dt), next, near_step, stamp, &mut peak_here) };
                let t2 = Instant::now();
                local.pairs += (t2 - t1).as_secs_f64();
                busy_here += (t2 - t1).as_secs_f64();
                if split.any_deferred() {
                    m.sync();
                    let t3 = Instant::now();
                    // SAFETY: every sweep is done (the barrier above).
                    motion = motion.max(unsafe { arrays.finish_deferred(m, &ctx, Some(half_dt), next, stamp) });
                    let t4 = Instant::now();
                    motion = motion.max(unsafe { arrays.finish_late(m, &ctx, Some(half_dt), next) });
                    let t5 = Instant::now();
                    deferred_here += (t4 - t3).as_secs_f64();
                    late_here += (t5 - t4).as_secs_f64();
                    local.sums += (t5 - t2).as_secs_f64();
                }
                if next.is_some() {
                    publish(s + 1, &motion);
                    // SAFETY: the member's own particles, all drifted (sweep and finish above).
                    moved_here = bound.moved(motion.measure, dt, limit, || unsafe {
                        arrays.distance2(own.clone(), reference)
                    });
                }
            }
            if let Some(p) = peaks.get(m.index) {
                p.store(peak_here.to_bits(), Ordering::Relaxed);
            }
            if let Some(b) = busy.get(m.index) {
                b[0].store(busy_here.to_bits(), Ordering::Relaxed);
                b[1].store(deferred_here.to_bits(), Ordering::Relaxed);
                b[2].store(late_here.to_bits(), Ordering::Relaxed);
            }
            // SAFETY: the member's own particles; the last drift of theirs is done (a member
            // leaves the loop only after its last sweep and finish, or at the barrier after
            // the drift of the first half-step).
            unsafe { arrays.sync_particles(own) };
            if m.index == 0 {
                *times.lock().unwrap() = local;
                *near_end.lock().unwrap() = near;
            }
        });
        self.near.keep(near_end.into_inner().unwrap());
        self.fold_largest_overlap(state, &peaks);
        let t = times.into_inner().unwrap();
        self.phase_times.integrate += t.integrate;
        self.phase_times.pairs += t.pairs;
        self.phase_times.sums += t.sums;
        if lists_ok {
            let seconds = |i: usize| -> Vec<f64> {
                busy.iter()
                    .map(|b| f64::from_bits(b[i].load(Ordering::Relaxed)))
                    .collect()
            };
            let (sweeps, deferred, late) = (seconds(0), seconds(1), seconds(2));
            self.split.rebalance(&sweeps);
            self.split.rebalance_late(&deferred, &late, &sweeps);
            if self.split.wants_new_plan() {
                self.split.expire();
            }
        }
        let moved = moved.into_inner();
        if moved < k {
            self.kin_fresh = true;
            return (moved, true);
        }
        self.kin_fresh = false;
        state.forces_ready = true;
        (k, false)
    }
}

/// The most steps in one region: the split learns from each region's sweep times
/// (`Split::rebalance`) and is cut again only between regions, and in a settled bed a region
/// would otherwise last until the next list build (thousands of steps). Ending one costs a
/// wake-up of the team and a pass over the particles, a thousandth of this many steps.
const REGION_STEPS: u64 = 1000;

impl StepEngine {
    /// `DemState::largest_overlap` with every member's largest pair overlap (`peaks`, f64
    /// bits) and every particle's largest wall overlap over its diameter (the largest δ over
    /// 2r: division by a positive number keeps the order, so this is the largest ratio).
    pub(super) fn fold_largest_overlap(&self, state: &mut DemState, peaks: &[AtomicU64]) {
        let pairs = peaks.iter().map(|p| f64::from_bits(p.load(Ordering::Relaxed)));
        let radius = &state.particles.radius;
        let walls = (self.packed.par_iter().zip(radius.par_iter()))
            .with_min_len(4096)
            .map(|(record, r)| record.wall_peak / (2.0 * r))
            .reduce(|| 0.0, larger);
        state.largest_overlap = pairs.fold(larger(state.largest_overlap, walls), larger);
    }
}

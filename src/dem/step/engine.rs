//! The step engine: the workspace a step uses beside the saved [`DemState`] — the packed
//! per-particle records, the thread split, the near list, the kept shares of deferred
//! particles, the list pairs' effective values, each particle's candidate walls, the timers
//! and the instruction set. All of it is derived from the state (or a choice, like the SIMD
//! level), so an engine can be dropped and rebuilt at any time with the same bits.

use super::arrays::{StepArrays, StepCtx};
use super::near_list::{NearList, NearState};
use super::pair_test::Place;
use super::records::{Kin, PackedParticle, Share};
use super::split::Split;
use super::team;
use crate::dem::effective::effective;
use crate::dem::{huge_pages, periodic, DemState, SimdLevel, Vec3};
use rayon::prelude::*;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

/// Wall-clock seconds spent in each stage of the step (for benchmarks and cost reports).
#[derive(Clone, Copy, Debug, Default)]
pub struct PhaseTimes {
    /// The first half-step of a region and the waits at the barrier before each sweep.
    pub integrate: f64,
    pub neighbours: f64,
    /// The sweeps: pair forces, sums, final kick and the next first half-step.
    pub pairs: f64,
    /// The deferred particles' sums, with the wait for the other members' sweeps before them.
    pub sums: f64,
}

impl PhaseTimes {
    pub fn total(&self) -> f64 {
        self.integrate + self.neighbours + self.pairs + self.sums
    }
}

#[derive(Debug)]
pub struct StepEngine {
    /// The shares of deferred particles (see `split`), theirs only: as i in list order, as j
    /// in the list's j order (`NeighbourList::j_pairs`), at the split's slots. An entry is
    /// taken only in the sweep that wrote it (`Share::stamp`), so never cleared.
    pub(super) kept_i: Vec<Share>,
    pub(super) kept_j: Vec<Share>,
    /// Sweeps of the whole team so far (steps and force evaluations): the stamp of the shares.
    pub(super) sweeps: u64,
    /// Each list pair's effective radius and mass (`effective`), made with the list
    /// (particles' radii and masses are fixed for their life), for `pair_eff_key`.
    pub(super) pair_eff: Vec<[f64; 2]>,
    pair_eff_key: Option<(u64, usize)>,
    /// Who sweeps which particles, made for the list and the team size.
    pub(super) split: Split,
    /// The pairs of the list near contact (see `near_list`).
    pub(super) near: NearList,
    /// Whether steps may test the near list instead of the whole list (the same bits either
    /// way; off, to check that or to compare the cost).
    pub near_list: bool,
    pub(super) packed: Vec<PackedParticle>,
    pub(super) place: Vec<Place>,
    /// Whether `packed` holds the current kernel inputs (set by the step's first pass).
    pub(super) kin_fresh: bool,
    /// Per particle, a bit per wall that may touch it before the next neighbour rebuild
    /// (within r + skin at the last build or since); with more than 64 walls every wall is
    /// checked. Made again from the current positions after a restart: a wall that can touch
    /// a particle before the next rebuild is within r + skin of it now as well.
    pub(super) wall_candidates: Vec<u64>,
    pub phase_times: PhaseTimes,
    /// The instruction set of the hot loops (the same bits at every level).
    pub(super) simd: SimdLevel,
    /// The shift of each periodic shift code for the state's box (`periodic::shift_table`),
    /// set with the packed arrays.
    pub(super) shifts: [[f64; 4]; 27],
}

impl Default for StepEngine {
    fn default() -> Self {
        StepEngine {
            kept_i: Vec::new(),
            kept_j: Vec::new(),
            sweeps: 0,
            pair_eff: Vec::new(),
            pair_eff_key: None,
            split: Split::default(),
            near: NearList::default(),
            near_list: true,
            packed: Vec::new(),
            place: Vec::new(),
            kin_fresh: false,
            wall_candidates: Vec::new(),
            phase_times: PhaseTimes::default(),
            simd: SimdLevel::best(),
            shifts: [[0.0; 4]; 27],
        }
    }
}

impl StepEngine {
    /// The workspace's arrays (all derived from the state: see the module doc).
    pub(crate) fn memory(&self, r: &mut crate::dem::MemoryReport) {
        use crate::dem::memory::bytes;
        r.add("packed records", bytes(&self.packed) + bytes(&self.place));
        r.add(
            "kept shares of deferred particles",
            bytes(&self.kept_i) + bytes(&self.kept_j),
        );
        r.add("pair effective values", bytes(&self.pair_eff));
        r.add("thread split", self.split.memory());
        r.add("near list", self.near.memory());
        r.add("wall candidates", bytes(&self.wall_candidates));
    }

    /// A new engine with this one's choices (instruction set, near list) and timers, for a
    /// state whose particles changed (everything else is derived again from the state).
    pub(crate) fn fresh(&self) -> StepEngine {
        StepEngine {
            near_list: self.near_list,
            phase_times: self.phase_times,
            simd: self.simd,
            ..StepEngine::default()
        }
    }

    pub(crate) fn set_simd(&mut self, level: SimdLevel) -> Result<(), String> {
        if !level.available() {
            return Err(format!("this CPU cannot run the DEM's {level} kernels"));
        }
        self.simd = level;
        Ok(())
    }

    /// The packed per-particle arrays (`packed`, `place`) at the particle count, and the shifts
    /// of the box.
    pub(super) fn fit_packed(&mut self, state: &mut DemState) {
        let n = state.particles.len();
        if self.packed.len() != n {
            // A new or restored world: its particle arrays, made elsewhere, move onto huge pages
            // (see `huge_pages`), once.
            let p = &mut state.particles;
            let vectors = [
                &mut p.position,
                &mut p.velocity,
                &mut p.spin,
                &mut p.force,
                &mut p.torque,
                &mut p.velocity_predicted,
                &mut p.spin_predicted,
                &mut state.wall_history,
            ];
            vectors.into_iter().for_each(huge_pages::rehome);
            huge_pages::rehome(&mut p.inv_mass);
        }
        huge_pages::resize_exact(&mut self.packed, n, PackedParticle::default());
        huge_pages::resize_exact(&mut self.place, n, Place::default());
        self.shifts = periodic::shift_table(&state.bounds_lo, &state.bounds_hi);
    }

    fn pack(&mut self, state: &mut DemState) {
        self.fit_packed(state);
        let p = &state.particles;
        self.packed
            .par_iter_mut()
            .zip(self.place.par_iter_mut())
            .enumerate()
            .with_min_len(1024)
            .for_each(|(i, (b, pl))| {
                *pl = Place {
                    x: p.position[i],
                    r: p.radius[i],
                };
                b.kin = Kin {
                    v: p.velocity_predicted[i],
                    m: p.mass[i],
                    w: p.spin_predicted[i],
                    inv_inertia: p.inv_inertia[i],
                };
                b.inv_mass = p.inv_mass[i];
            });
        self.kin_fresh = true;
    }

    /// `moved`: the rebuild test if already done; `kick`: the half step of a final kick to apply
    /// once the forces are summed.
    pub(crate) fn forces(&mut self, state: &mut DemState, moved: Option<bool>, kick: Option<f64>) {
        let t0 = Instant::now();
        let rebuild = match moved {
            Some(m) => m,
            None => state.neighbours.needs_rebuild(&state.particles.position),
        };
        if rebuild && state.sort_due() {
            state.put_in_spatial_order();
            // All else the engine derived is of the old order (as after an insertion). The
            // split's learnt shares of the work are of the threads, not of the order: kept,
            // and cut again for the list built below.
            let mut split = std::mem::take(&mut self.split);
            split.expire();
            *self = self.fresh();
            self.split = split;
        }
        if !self.kin_fresh || self.packed.len() != state.particles.len() || self.place.len() != state.particles.len() {
            self.pack(state);
        }
        if rebuild {
            // Cells cover the box with a margin, so a particle pushed slightly through a wall is
            // still found; a particle far outside is reported by `check_faults`.
            let mut margin = Vec3::repeat(2.0 * state.particles.max_radius() + state.neighbours.skin);
            if periodic::any(state.periodic) {
                // A periodic axis has no margin: its cells tile the period, and the particles
                // that drifted past a face since the last build come back into it (with the
                // packed positions the contact test reads).
                for k in 0..3 {
                    if state.periodic[k] {
                        margin[k] = 0.0;
                    }
                }
                self.wrap_positions(state);
            }
            state.neighbours.build_periodic(
                &state.particles.position,
                &state.particles.radius,
                &(state.bounds_lo - margin),
                &(state.bounds_hi + margin),
                state.periodic,
            );
            // A pair whose spring carried over was in contact: a positive overlap makes the
            // pair kernel reset the spring if the two are apart now (else it would wait, stale,
            // for their next contact). Real overlaps replace it in the sweep.
            let history = &state.neighbours.history;
            state.pair_overlap.clear();
            huge_pages::resize(&mut state.pair_overlap, history.len(), 0.0);
            for (o, s) in state.pair_overlap.iter_mut().zip(history) {
                if *s != Vec3::zeros() {
                    *o = f64::MIN_POSITIVE;
                }
            }
            self.update_wall_candidates(state);
        }
        self.prepare_pair_arrays(state);
        self.fit_packed(state);
        let t1 = Instant::now();
        self.phase_times.neighbours += (t1 - t0).as_secs_f64();
        // The whole list is tested: the near list is built at these positions.
        let mut near = self.near_state(state);
        let near_step = near.rebuild();
        self.near.keep(near);
        self.sweeps += 1;
        let stamp = self.sweeps;
        let arrays = StepArrays::new(state, self);
        let ctx = StepCtx::new(state, self);
        let split = &self.split;
        let times = std::sync::Mutex::new(PhaseTimes::default());
        let peaks: Vec<AtomicU64> = (0..rayon::current_num_threads()).map(|_| AtomicU64::new(0)).collect();
        team::run(|m| {
            let t1 = Instant::now();
            // SAFETY: the split is this list's (`prepare_pair_arrays`); each member resets only
            // its own particles, and nothing writes kin, positions or velocities before the
            // sweeps, which follow as in a step.
            let mut peak = 0.0;
            unsafe {
                arrays.reset_sums(&ctx, split.range(m.index));
                arrays.sweep_of_member(m, &ctx, kick, None, near_step, stamp, &mut peak);
            }
            let t2 = Instant::now();
            if split.any_deferred() {
                m.sync();
                // SAFETY: every sweep is done (the barrier above).
                unsafe {
                    arrays.finish_deferred(m, &ctx, kick, None, stamp);
                    arrays.finish_late(m, &ctx, kick, None);
                }
            }
            if let Some(p) = peaks.get(m.index) {
                p.store(peak.to_bits(), Ordering::Relaxed);
            }
            // SAFETY: the member's own particles (its deferred ones among them), all summed.
            unsafe { arrays.sync_sums(split.range(m.index)) };
            if m.index == 0 {
                let mut t = times.lock().unwrap();
                t.pairs += (t2 - t1).as_secs_f64();
                t.sums += t2.elapsed().as_secs_f64();
            }
        });
        self.fold_largest_overlap(state, &peaks);
        let t = times.into_inner().unwrap();
        self.phase_times.pairs += t.pairs;
        self.phase_times.sums += t.sums;
        self.kin_fresh = false;
        state.forces_ready = true;
    }

    /// The near list's state for this split (so this list) and team (sized for the list).
    pub(super) fn near_state(&mut self, state: &DemState) -> NearState {
        let key = (
            self.split.generation(),
            state.particles.len(),
            rayon::current_num_threads(),
        );
        let pairs = state.neighbours.pair_count();
        self.near.start(key, pairs, state.neighbours.skin, self.near_list)
    }

    /// Near lists built so far, and the pairs of the one in use (0: none; see `near_list`).
    pub(crate) fn near_list_report(&self) -> (u64, usize) {
        self.near.report()
    }

    /// Per member, the particles it completes after the barrier (see `split`).
    pub(crate) fn late_particles(&self) -> Vec<usize> {
        (0..self.split.members())
            .map(|m| self.split.range(m).end - self.split.late_start(m))
            .collect()
    }

    /// Particles summed after the barrier in the last step (see `split`); 0 with one thread.
    pub(crate) fn deferred_particles(&self) -> usize {
        self.split.deferred_count()
    }

    /// Whether the per-pair arrays and the split derived from the list match it and the team.
    pub(super) fn pair_arrays_match(&self, state: &DemState) -> bool {
        let (n, np) = (state.particles.len(), state.neighbours.pair_count());
        state.pair_overlap.len() == np
            && self.pair_eff.len() == np
            && self.pair_eff_key == Some((state.neighbours.builds, n))
            && self.wall_candidates.len() == n
            && self.split.is_for(&state.neighbours, n, rayon::current_num_threads())
            && (!self.split.any_deferred() || {
                let [ki, kj] = self.split.kept_len();
                self.kept_i.len() >= ki && self.kept_j.len() >= kj
            })
    }

    /// Makes what `pair_arrays_match` checks: after a build, a restart (none of it is stored
    /// but the overlaps) or a change of team size.
    pub(super) fn prepare_pair_arrays(&mut self, state: &mut DemState) {
        let (n, np) = (state.particles.len(), state.neighbours.pair_count());
        if state.pair_overlap.len() != np {
            state.pair_overlap.clear();
            huge_pages::resize(&mut state.pair_overlap, np, 0.0);
        }
        if self.wall_candidates.len() != n {
            self.update_wall_candidates(state);
        }
        let members = rayon::current_num_threads();
        if !self.split.is_for(&state.neighbours, n, members) {
            self.split.plan(&state.neighbours, n, members, PAIR_WORK_PER_PARTICLE);
        }
        let key = Some((state.neighbours.builds, n));
        if self.pair_eff_key != key || self.pair_eff.len() != np {
            let (p, nl) = (&state.particles, &state.neighbours);
            let (ri, rj) = (&nl.pair_i, &nl.pair_j);
            self.pair_eff.clear();
            huge_pages::resize(&mut self.pair_eff, np, [0.0; 2]);
            self.pair_eff
                .par_iter_mut()
                .enumerate()
                .with_min_len(4096)
                .for_each(|(k, e)| {
                    let (i, j) = (ri[k] as usize, rj[k] as usize);
                    *e = [effective(p.radius[i], p.radius[j]), effective(p.mass[i], p.mass[j])];
                });
            self.pair_eff_key = key;
        }
        let [ki, kj] = self.split.kept_len();
        if self.split.any_deferred() && (self.kept_i.len() < ki || self.kept_j.len() < kj) {
            huge_pages::resize(&mut self.kept_i, ki, Share::default());
            huge_pages::resize(&mut self.kept_j, kj, Share::default());
        }
    }

    /// Wraps the positions into the box along the periodic axes, in `Particles` and in the
    /// packed records (which hold them when a region ends), before a list build.
    fn wrap_positions(&mut self, state: &mut DemState) {
        let (lo, hi, axes) = (state.bounds_lo, state.bounds_hi, state.periodic);
        let p = &mut state.particles;
        p.position
            .par_iter_mut()
            .with_min_len(4096)
            .for_each(|x| *x = periodic::wrap(x, &lo, &hi, axes));
        if self.place.len() == p.len() {
            self.place
                .par_iter_mut()
                .zip(p.position.par_iter())
                .with_min_len(4096)
                .for_each(|(pl, x)| pl.x = *x);
        }
    }

    fn update_wall_candidates(&mut self, state: &DemState) {
        let p = &state.particles;
        let walls = &state.walls;
        let reach = state.neighbours.skin;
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
}

/// The split's balance at first: a particle's work is its list pairs plus this (its own sum).
const PAIR_WORK_PER_PARTICLE: u64 = 2;

//! The DEM pipeline for one time step, top to bottom:
//! kick ½Δt → drift Δt → (rebuild neighbours if needed) → pair forces → per-particle sums with
//! walls, gravity and the coupling's external force → kick ½Δt.
//!
//! After the first drift, those stages run as one sweep over the particles in index order: the
//! contacts of a few particles are evaluated (in batches, `pair_kernel`), each partner j > i
//! takes its share at once, and every particle whose pairs are all done is summed, kicked, and
//! kicked and drifted into the next step, while its data and its partners' are still in cache.
//! Three passes over the arrays per step became one, and the per-pair store of j's share became
//! an add to j's running sum (see `split` for what that means with several threads).

use super::hertz_mindlin::{contact_force, rolling_torque};
use super::huge_pages;
use super::near_list::{NearList, NearState, NearStep};
use super::neighbour::{NeighbourList, SharedMut};
use super::pair_gather::{self, gather, ContactInputs};
use super::pair_kernel::{effective, Batch, LawLane, CAP};
use super::pair_scatter::{hand_out, keep_pairs};
use super::pair_test::{mode, prefetch as prefetch_line, test_pairs, Ahead, NearOut, PairInputs, Place};
use super::split::Split;
use super::team;
use super::{ContactLaw, ContactTable, Particles, PlaneWall, SimdLevel, Vec3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::ops::Range;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

/// One side's share of a contact, kept for a deferred particle (see `split`): i's share is
/// +`force` and its torque, j's is −`force` and its torque. One line each, so that a deferred
/// particle's shares are read as two short streams (`finish_deferred`).
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(64))]
struct Share {
    force: Vec3,
    torque: Vec3,
    /// The sweep that wrote it (`DemWorld::sweeps`): taken only in that sweep's step, so a
    /// pair that no longer touches leaves nothing to clear (0: never written).
    stamp: u64,
}

/// A particle's running force and torque sums inside a region, side by side (48 bytes).
/// As two arrays (`Particles::force`, `torque`), allocated alike, torque[j] sat 4096·k bytes
/// past force[j]'s last component (seen: 16 bytes apart modulo 4096), so that loading the one
/// after storing the other in a partner's share can wait on a false dependency (4K aliasing);
/// the gain was within this host's noise, the layout is kept as the one without the hazard.
/// `sync_particles` copies them out.
#[derive(Clone, Copy, Debug, Default)]
#[repr(C)]
struct Sums {
    f: Vec3,
    t: Vec3,
}

/// The per-particle inputs of the pair kernel, packed (refreshed each step) so that a partner
/// costs one cache line per record instead of one per array, and split in two: the contact
/// test of every list pair reads only `Place` (`pair_test`, half a line), the contacts found read `Kin`
/// (one line). Whole, the record was 96 bytes: the test touched a third of what it loaded.
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(64))]
struct Kin {
    v: Vec3,
    m: f64,
    w: Vec3,
    inv_inertia: f64,
}

/// A particle's `Kin` and `Sums` in one 128-byte-aligned record, the two lines side by side: a
/// partner's kernel inputs (read when a batch is flushed) and its sum (which then takes its
/// share) are one pair of lines, which the cache's adjacent-line prefetch brings in together
/// after the contact test's prefetch of the first.
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(128))]
struct Body {
    kin: Kin,
    sums: Sums,
    /// 1/m, beside the sums it scales (one stream fewer than `Particles::inv_mass`; set by
    /// `pack` and by the region's first half-step, constant for the particle's life).
    inv_mass: f64,
    /// Always +0.0: `pair_scatter` adds a share to the whole 64-byte line of the sums, and
    /// +0.0 to this slot and to `inv_mass` (so the record has no padding it would read).
    spare: f64,
}

const _: () = assert!(std::mem::size_of::<Body>() == 128 && std::mem::size_of::<Kin>() == 64);
// What `pair_gather` reads of a record: its size, and where v and ω sit in it.
const _: () = assert!(
    std::mem::size_of::<Body>() == 8 << pair_gather::RECORD_SHIFT
        && std::mem::offset_of!(Body, kin) == 0
        && std::mem::offset_of!(Kin, v) == 8 * pair_gather::V
        && std::mem::offset_of!(Kin, w) == 8 * pair_gather::W
);
// What `pair_scatter` adds to: the sums at f64 offset `SUMS`, force then torque, in the
// record's second line, whose other two slots stay as they are under +0.0.
const SUMS: usize = 8;
const _: () = assert!(
    std::mem::offset_of!(Body, sums) == 8 * SUMS
        && std::mem::offset_of!(Sums, f) == 0
        && std::mem::offset_of!(Sums, t) == 24
        && std::mem::offset_of!(Body, inv_mass) == 8 * (SUMS + 6)
        && std::mem::offset_of!(Body, spare) == 8 * (SUMS + 7)
);

/// Wall-clock seconds spent in each stage of the step (for benchmarks and cost reports).
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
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
    /// The shares of deferred particles (see `split`): as i by list pair, as j by position in
    /// the list's j order (`NeighbourList::j_pairs`). At least as long as the list; an entry
    /// is taken only in the sweep that wrote it (`Share::stamp`), so never cleared.
    #[serde(skip)]
    kept_i: Vec<Share>,
    #[serde(skip)]
    kept_j: Vec<Share>,
    /// Sweeps of the whole team so far (steps and force evaluations): the stamp of the shares.
    #[serde(skip)]
    sweeps: u64,
    /// Each list pair's effective radius and mass (`pair_kernel::effective`), made with the
    /// list (particles' radii and masses are fixed for their life), for `pair_eff_key`.
    #[serde(skip)]
    pair_eff: Vec<[f64; 2]>,
    #[serde(skip)]
    pair_eff_key: Option<(u64, usize)>,
    /// Who sweeps which particles, made for the list and the team size.
    #[serde(skip)]
    split: Split,
    /// The pairs of the list near contact (see `near_list`).
    #[serde(skip)]
    near: NearList,
    /// Whether steps may test the near list instead of the whole list (the same bits either
    /// way; off, to check that or to compare the cost).
    #[serde(skip, default = "yes")]
    pub near_list: bool,
    #[serde(skip)]
    bodies: Vec<Body>,
    #[serde(skip)]
    place: Vec<Place>,
    /// Whether `bodies` hold the current kernel inputs (set by the step's first pass).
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
    /// The instruction set of the hot loops (the same bits at every level).
    #[serde(skip)]
    simd: SimdLevel,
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
            wall_history: {
                let mut h = Vec::new();
                huge_pages::resize(&mut h, n * nw.max(1), Vec3::zeros());
                h
            },
            kept_i: Vec::new(),
            kept_j: Vec::new(),
            sweeps: 0,
            pair_eff: Vec::new(),
            pair_eff_key: None,
            split: Split::default(),
            near: NearList::default(),
            near_list: true,
            bodies: Vec::new(),
            place: Vec::new(),
            kin_fresh: false,
            pair_overlap: Vec::new(),
            wall_candidates: Vec::new(),
            bounds_lo,
            bounds_hi,
            max_overlap_fraction: 0.1,
            phase_times: PhaseTimes::default(),
            forces_ready: false,
            simd: SimdLevel::best(),
        }
    }

    /// Runs the hot loops at `level` instead of the widest this CPU has (to compare levels:
    /// the results are the same bits). An error names the level this CPU lacks.
    pub fn set_simd(&mut self, level: SimdLevel) -> Result<(), String> {
        if !level.available() {
            return Err(format!("this CPU cannot run the DEM's {level} kernels"));
        }
        self.simd = level;
        Ok(())
    }

    /// One velocity-Verlet step. The external force/torque in `particles` apply throughout it.
    pub fn step(&mut self) {
        self.run_steps(1);
    }

    /// `k` velocity-Verlet steps with the external force/torque unchanged: as `k` calls of
    /// `step` (the same bits), but in one parallel region until a neighbour rebuild is due, so
    /// the pool's threads wake once per region, not once per step (see `team`).
    pub fn run_steps(&mut self, k: u64) {
        let half = 0.5 * self.dt;
        let mut left = k;
        while left > 0 {
            if !self.forces_ready {
                self.compute_forces();
            }
            let (mut done, kicked) = self.steps_in_one_region(left.min(REGION_STEPS), half);
            if kicked {
                // The drift left some particle more than half the skin from where the list was
                // built (or the pair arrays are to be set up after a restart): rebuild, then
                // the forces and the second half kick of that step.
                self.forces(None, Some(half));
                done += 1;
            }
            for _ in 0..done {
                self.time += self.dt;
                self.steps += 1;
            }
            left -= done;
        }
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

    /// Up to `k` steps in one parallel region (see `team`). Each member first gives its
    /// particles the first half kick with the prediction of the end-of-step velocity, the drift
    /// and the packing of the pair kernel's inputs; then, unless some particle moved more than
    /// half the skin since the last build, every step is one sweep (module doc): pair forces,
    /// sums with the final half kick, and the next step's first half, particle by particle.
    /// Returns the steps completed and whether one more was kicked and drifted but awaits a
    /// rebuild and its forces.
    fn steps_in_one_region(&mut self, k: u64, half_dt: f64) -> (u64, bool) {
        let dt = self.dt;
        let n = self.particles.len();
        self.fit_packed();
        let have_ref = self.neighbours.reference().len() == n && self.neighbours.offsets.len() == n + 1;
        if have_ref {
            // After a restart or a change of team size: the split and kept results are not stored.
            self.prepare_pair_arrays();
        }
        // Without a list, the region stops after the first drift and the caller builds one.
        let lists_ok = have_ref && self.pair_arrays_match();
        let half = 0.5 * self.neighbours.skin;
        let limit = half * half;
        let near_start = self.near_state();
        // Step s's sweep is stamped first_stamp + s.
        let first_stamp = self.sweeps + 1;
        self.sweeps += k;
        let arrays = StepArrays::new(self);
        let ctx = StepCtx::new(self);
        let reference = self.neighbours.reference();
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
        team::run(|m| {
            let mut local = PhaseTimes::default();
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
                let mut motion = unsafe { arrays.sweep_of_member(m, &ctx, Some(half_dt), next, near_step, stamp) };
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
        self.forces_ready = true;
        (k, false)
    }

    /// The world's packed per-particle arrays (`bodies`, `place`) at the particle count.
    fn fit_packed(&mut self) {
        let n = self.particles.len();
        if self.bodies.len() != n {
            // A new or restored world: its particle arrays, made elsewhere, move onto huge pages
            // (see `huge_pages`), once.
            let p = &mut self.particles;
            let vectors = [
                &mut p.position,
                &mut p.velocity,
                &mut p.spin,
                &mut p.force,
                &mut p.torque,
                &mut p.velocity_predicted,
                &mut p.spin_predicted,
                &mut self.wall_history,
            ];
            vectors.into_iter().for_each(huge_pages::rehome);
            huge_pages::rehome(&mut p.inv_mass);
        }
        huge_pages::resize(&mut self.bodies, n, Body::default());
        huge_pages::resize(&mut self.place, n, Place::default());
    }

    fn pack(&mut self) {
        self.fit_packed();
        let p = &self.particles;
        self.bodies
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

    /// Forces and torques at the current positions and (half-step) velocities.
    pub fn compute_forces(&mut self) {
        self.forces(None, None);
    }

    /// `moved`: the rebuild test if already done; `kick`: the half step of a final kick to apply
    /// once the forces are summed.
    fn forces(&mut self, moved: Option<bool>, kick: Option<f64>) {
        let t0 = Instant::now();
        if !self.kin_fresh || self.bodies.len() != self.particles.len() || self.place.len() != self.particles.len() {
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
            // A pair whose spring carried over was in contact: a positive overlap makes the
            // pair kernel reset the spring if the two are apart now (else it would wait, stale,
            // for their next contact). Real overlaps replace it in the sweep.
            let history = &self.neighbours.history;
            self.pair_overlap.clear();
            huge_pages::resize(&mut self.pair_overlap, history.len(), 0.0);
            for (o, s) in self.pair_overlap.iter_mut().zip(history) {
                if *s != Vec3::zeros() {
                    *o = f64::MIN_POSITIVE;
                }
            }
            self.update_wall_candidates();
        }
        self.prepare_pair_arrays();
        self.fit_packed();
        let t1 = Instant::now();
        self.phase_times.neighbours += (t1 - t0).as_secs_f64();
        // The whole list is tested: the near list is built at these positions.
        let mut near = self.near_state();
        let near_step = near.rebuild();
        self.near.keep(near);
        self.sweeps += 1;
        let stamp = self.sweeps;
        let arrays = StepArrays::new(self);
        let ctx = StepCtx::new(self);
        let split = &self.split;
        let times = std::sync::Mutex::new(PhaseTimes::default());
        team::run(|m| {
            let t1 = Instant::now();
            // SAFETY: the split is this list's (`prepare_pair_arrays`); each member resets only
            // its own particles, and nothing writes kin, positions or velocities before the
            // sweeps, which follow as in a step.
            unsafe {
                arrays.reset_sums(&ctx, split.range(m.index));
                arrays.sweep_of_member(m, &ctx, kick, None, near_step, stamp);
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
            // SAFETY: the member's own particles (its deferred ones among them), all summed.
            unsafe { arrays.sync_sums(split.range(m.index)) };
            if m.index == 0 {
                let mut t = times.lock().unwrap();
                t.pairs += (t2 - t1).as_secs_f64();
                t.sums += t2.elapsed().as_secs_f64();
            }
        });
        let t = times.into_inner().unwrap();
        self.phase_times.pairs += t.pairs;
        self.phase_times.sums += t.sums;
        self.kin_fresh = false;
        self.forces_ready = true;
    }

    /// The near list's state for this split (so this list) and team (sized for the list).
    fn near_state(&mut self) -> NearState {
        let key = (
            self.split.generation(),
            self.particles.len(),
            rayon::current_num_threads(),
        );
        let pairs = self.neighbours.pair_count();
        self.near.start(key, pairs, self.neighbours.skin, self.near_list)
    }

    /// Near lists built so far, and the pairs of the one in use (0: none; see `near_list`).
    pub fn near_list_report(&self) -> (u64, usize) {
        self.near.report()
    }

    /// Per member, the particles it completes after the barrier (see `split`).
    pub fn late_particles(&self) -> Vec<usize> {
        (0..self.split.members())
            .map(|m| self.split.range(m).end - self.split.late_start(m))
            .collect()
    }

    /// Particles summed after the barrier in the last step (see `split`); 0 with one thread.
    pub fn deferred_particles(&self) -> usize {
        self.split.deferred_count()
    }

    /// Contacts in the last force evaluation (particle-particle).
    pub fn contact_count(&self) -> usize {
        self.pair_overlap.iter().filter(|&&d| d > 0.0).count()
    }

    /// Whether the per-pair arrays and the split derived from the list match it and the team.
    fn pair_arrays_match(&self) -> bool {
        let (n, np) = (self.particles.len(), self.neighbours.pair_count());
        self.pair_overlap.len() == np
            && self.pair_eff.len() == np
            && self.pair_eff_key == Some((self.neighbours.builds, n))
            && self.wall_candidates.len() == n
            && self.split.is_for(&self.neighbours, n, rayon::current_num_threads())
            && (!self.split.any_deferred() || (self.kept_i.len() >= np && self.kept_j.len() >= np))
    }

    /// Makes what `pair_arrays_match` checks: after a build, a restart (none of it is stored
    /// but the overlaps) or a change of team size.
    fn prepare_pair_arrays(&mut self) {
        let (n, np) = (self.particles.len(), self.neighbours.pair_count());
        if self.pair_overlap.len() != np {
            self.pair_overlap.clear();
            huge_pages::resize(&mut self.pair_overlap, np, 0.0);
        }
        if self.wall_candidates.len() != n {
            self.update_wall_candidates();
        }
        let members = rayon::current_num_threads();
        if !self.split.is_for(&self.neighbours, n, members) {
            self.split.plan(&self.neighbours, n, members, PAIR_WORK_PER_PARTICLE);
        }
        let key = Some((self.neighbours.builds, n));
        if self.pair_eff_key != key || self.pair_eff.len() != np {
            let (p, nl) = (&self.particles, &self.neighbours);
            let (ri, rj) = (&nl.pair_i, &nl.pair_j);
            self.pair_eff.clear();
            huge_pages::resize(&mut self.pair_eff, np, [0.0; 2]);
            self.pair_eff
                .par_iter_mut()
                .enumerate()
                .with_min_len(4096)
                .for_each(|(k, e)| {
                    let (i, j) = (ri[k] as usize, rj[k] as usize);
                    *e = effective(p.radius[i], p.radius[j], p.mass[i], p.mass[j]);
                });
            self.pair_eff_key = key;
        }
        if self.split.any_deferred() && (self.kept_i.len() < np || self.kept_j.len() < np) {
            huge_pages::resize(&mut self.kept_i, np, Share::default());
            huge_pages::resize(&mut self.kept_j, np, Share::default());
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

/// The arrays a step writes, as raw pointers: in a `team` region each member writes only its
/// own particles' entries (and its own pairs'), and reads other members' entries only where no
/// one writes them in that phase; the methods state which.
struct StepArrays {
    /// Whether the list and the per-pair arrays are consistent (else only the kick may run).
    pairs_ok: bool,
    nw: usize,
    force: SharedMut<Vec3>,
    torque: SharedMut<Vec3>,
    velocity: SharedMut<Vec3>,
    spin: SharedMut<Vec3>,
    velocity_predicted: SharedMut<Vec3>,
    spin_predicted: SharedMut<Vec3>,
    position: SharedMut<Vec3>,
    body: SharedMut<Body>,
    place: SharedMut<Place>,
    wall_history: SharedMut<Vec3>,
    kept_i: SharedMut<Share>,
    kept_j: SharedMut<Share>,
    overlaps: SharedMut<f64>,
    springs: SharedMut<Vec3>,
    pair_eff: SharedMut<[f64; 2]>,
    /// The near list (`near_list`): entries and each member's count.
    near_k: SharedMut<u32>,
    near_i: SharedMut<u32>,
    near_j: SharedMut<u32>,
    near_len: SharedMut<usize>,
    /// Whether the near arrays hold an entry per list pair and a count per member.
    near_ok: bool,
}

/// What a step reads and no one writes during it.
struct StepCtx<'a> {
    p: &'a Particles,
    nl: &'a NeighbourList,
    split: &'a Split,
    walls: &'a [PlaneWall],
    laws: &'a ContactTable,
    candidates: &'a [u64],
    single: Option<&'a ContactLaw>,
    uniform: Option<LawLane>,
    rolling: bool,
    g: Vec3,
    dt: f64,
    simd: SimdLevel,
    /// Whether some external force or torque is not +0.0 (else a dry run's sums need not
    /// read those two arrays, a tenth of a step's memory traffic).
    external: bool,
}

impl<'a> StepCtx<'a> {
    fn new(w: &'a DemWorld) -> Self {
        let single = w.laws.single();
        StepCtx {
            p: &w.particles,
            nl: &w.neighbours,
            split: &w.split,
            walls: &w.walls,
            laws: &w.laws,
            candidates: &w.wall_candidates,
            single,
            uniform: single.map(LawLane::new),
            rolling: w.laws.any_rolling_friction(),
            g: w.gravity,
            dt: w.dt,
            simd: w.simd,
            // Once per region (the external arrays change only between calls).
            external: [&w.particles.external_force, &w.particles.external_torque]
                .iter()
                .any(|a| a.iter().any(|v| v.iter().any(|c| c.to_bits() != 0))),
        }
    }

    /// What particle q's sum starts from: gravity and the external force and torque.
    #[inline(always)]
    fn base(&self, q: usize) -> (Vec3, Vec3) {
        self.base_with_mass(q, self.p.mass[q])
    }

    /// As `base`, with q's mass `m` from where the caller has it. Without external forces the
    /// same +0.0 is added as from the arrays (the same bits: x + 0.0 is not x for x = −0.0).
    #[inline(always)]
    fn base_with_mass(&self, q: usize, m: f64) -> (Vec3, Vec3) {
        if self.external {
            (self.g * m + self.p.external_force[q], self.p.external_torque[q])
        } else {
            (self.g * m + Vec3::zeros(), Vec3::zeros())
        }
    }
}

impl StepArrays {
    /// Particle q's kernel inputs (q < n).
    #[inline(always)]
    unsafe fn kin_at(&self, q: usize) -> *mut Kin {
        &raw mut (*self.body.0.add(q)).kin
    }

    /// Particle q's running sums (q < n).
    #[inline(always)]
    unsafe fn sums_at(&self, q: usize) -> *mut Sums {
        &raw mut (*self.body.0.add(q)).sums
    }

    /// Checks every length the sweeps rely on, once (they assert `pairs_ok`).
    fn new(w: &mut DemWorld) -> Self {
        let p = &mut w.particles;
        let nl = &mut w.neighbours;
        let n = p.len();
        let np = nl.pair_j.len();
        let nw = w.walls.len().max(1);
        assert!(
            w.bodies.len() == n
                && w.place.len() == n
                && p.force.len() == n
                && p.torque.len() == n
                && p.velocity.len() == n
        );
        assert!(p.spin.len() == n && p.velocity_predicted.len() == n && p.spin_predicted.len() == n);
        assert!(p.position.len() == n && p.material.len() == n && p.external_force.len() == n);
        assert!(p.external_torque.len() == n && w.wall_history.len() == n * nw);
        assert!(p.mass.len() == n && p.inv_mass.len() == n && p.inv_inertia.len() == n && p.radius.len() == n);
        let pairs_ok = w.pair_overlap.len() == np
            && w.pair_eff.len() == np
            && nl.history.len() == np
            && nl.pair_i.len() == np
            && nl.offsets.len() == n + 1
            && nl.offsets[n] as usize == np
            && nl.j_offsets.len() == n + 1
            && nl.j_offsets[n] as usize == np
            && nl.j_pairs.len() == np
            && w.wall_candidates.len() == n
            && w.split.is_for(nl, n, rayon::current_num_threads())
            && (!w.split.any_deferred() || (w.kept_i.len() >= np && w.kept_j.len() >= np));
        StepArrays {
            pairs_ok,
            nw,
            force: SharedMut(p.force.as_mut_ptr()),
            torque: SharedMut(p.torque.as_mut_ptr()),
            velocity: SharedMut(p.velocity.as_mut_ptr()),
            spin: SharedMut(p.spin.as_mut_ptr()),
            velocity_predicted: SharedMut(p.velocity_predicted.as_mut_ptr()),
            spin_predicted: SharedMut(p.spin_predicted.as_mut_ptr()),
            position: SharedMut(p.position.as_mut_ptr()),
            body: SharedMut(w.bodies.as_mut_ptr()),
            place: SharedMut(w.place.as_mut_ptr()),
            wall_history: SharedMut(w.wall_history.as_mut_ptr()),
            kept_i: SharedMut(w.kept_i.as_mut_ptr()),
            kept_j: SharedMut(w.kept_j.as_mut_ptr()),
            overlaps: SharedMut(w.pair_overlap.as_mut_ptr()),
            springs: SharedMut(nl.history.as_mut_ptr()),
            pair_eff: SharedMut(w.pair_eff.as_mut_ptr()),
            near_ok: w.near.fits(np, rayon::current_num_threads()),
            near_k: SharedMut(w.near.k.as_mut_ptr()),
            near_i: SharedMut(w.near.i.as_mut_ptr()),
            near_j: SharedMut(w.near.j.as_mut_ptr()),
            near_len: SharedMut(w.near.len.as_mut_ptr()),
        }
    }

    /// The first half of a step for the particles of `own`: half kick with the prediction of
    /// the end-of-step velocity, drift, the packing of the pair kernel's inputs, and the sums
    /// set back to their start (`StepCtx::base`). The largest of what `drift` measures (see
    /// `kick_drift`).
    ///
    /// # Safety
    /// `c` is of the world the arrays were taken from; no other member touches these particles.
    unsafe fn kick_drift_range(&self, c: &StepCtx, own: Range<usize>, drift: &Drift) -> Motion {
        let mut motion = Motion::default();
        for q in own {
            let (f, t) = (*self.force.0.add(q), *self.torque.0.add(q));
            let (v, w) = (*self.velocity.0.add(q), *self.spin.0.add(q));
            motion = motion.max(self.kick_drift::<true>(c, drift, q, f, t, v, w));
        }
        motion
    }

    /// Sets the sums of `own` to their start (before a sweep that follows no drift).
    ///
    /// # Safety
    /// As `kick_drift_range`.
    unsafe fn reset_sums(&self, c: &StepCtx, own: Range<usize>) {
        for q in own {
            let (f, t) = c.base(q);
            *self.sums_at(q) = Sums { f, t };
        }
    }

    /// The member's sweep (module doc): its particles' pairs in list order, each partner's
    /// share added to its sum, and each particle neither deferred nor late completed as soon
    /// as its pairs are (`complete`; the late ones after the barrier: `finish_late`). With
    /// `kick`, the final half kick; with `next`, then the next step's first half, and the
    /// largest of what its drift measures (`kick_drift`; else 0). `near` says which list the
    /// contact test walks (the same contacts either way); `stamp` marks the kept shares.
    ///
    /// # Safety
    /// `c` is of the world the arrays were taken from, with its split for this team; every
    /// member's particles were drifted and their sums reset before (a barrier between), and
    /// each member calls this once per step. Then a member writes only its own particles'
    /// entries, and the sums of its own not deferred partners (a later member's partner is
    /// deferred); it reads the kernel inputs of partners, which no one writes until they are
    /// completed, after all their pairs.
    unsafe fn sweep_of_member(
        &self,
        m: &team::Member,
        c: &StepCtx,
        kick: Option<f64>,
        next: Option<&Drift>,
        near: NearStep,
        stamp: u64,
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
                true => self.sweep::<true, { mode::LIST }>(c, d, kick, own, stop, &mut batch, &mut none, 0, stamp),
                false => self.sweep::<false, { mode::LIST }>(c, d, kick, own, stop, &mut batch, &mut none, 0, stamp),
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
                self.sweep::<true, { mode::NEAR }>(c, d, kick, own, stop, &mut batch, &mut out, *len, stamp)
            }
            (NearStep::Use, false) => {
                self.sweep::<false, { mode::NEAR }>(c, d, kick, own, stop, &mut batch, &mut out, *len, stamp)
            }
            (NearStep::Build(gap), with_next) => {
                out.gap = gap;
                let motion = if with_next {
                    self.sweep::<true, { mode::LIST_AND_NEAR }>(c, d, kick, own, stop, &mut batch, &mut out, 0, stamp)
                } else {
                    self.sweep::<false, { mode::LIST_AND_NEAR }>(c, d, kick, own, stop, &mut batch, &mut out, 0, stamp)
                };
                *len = out.len;
                motion
            }
            (NearStep::List, true) => {
                self.sweep::<true, { mode::LIST }>(c, d, kick, own, stop, &mut batch, &mut out, 0, stamp)
            }
            (NearStep::List, false) => {
                self.sweep::<false, { mode::LIST }>(c, d, kick, own, stop, &mut batch, &mut out, 0, stamp)
            }
        }
    }

    /// The pairs of `own`'s particles in list order, tested a batch at a time (`pair_test`);
    /// after each flush, the particles below the next pair's i have all their pairs done (the
    /// list is sorted by i, and a partner's pairs with lower particles come before) and are
    /// completed. MODE says which list the test walks: the list's pairs of `own`, or the
    /// member's `near_len` entries of the near list (a subset in the same order), or the list
    /// while writing the near list to `near`.
    #[inline(never)]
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
    ) -> Motion {
        let nl = c.nl;
        let (a, b) = (nl.offsets[own.start] as usize, nl.offsets[own.end] as usize);
        let mut inp = PairInputs {
            place: self.place.0 as *const Place,
            overlaps: self.overlaps.0 as *const f64,
            pair_i: nl.pair_i.as_ptr(),
            pair_j: nl.pair_j.as_ptr(),
            pair_k: std::ptr::null(),
            kin: self.body.0 as *const u8,
            kin_size: std::mem::size_of::<Body>(),
            springs: self.springs.0 as *const u8,
            eff: self.pair_eff.0 as *const u8,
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
        let mut e = a;
        while e < b {
            // SAFETY: entries a..b are this member's and hold pair indices of its pairs and
            // particle indices < n (`pairs_ok`; the near list was written by this member's
            // last build for this list and split); the batch is empty after each flush;
            // `near` has room for the member's pairs.
            e = test_pairs::<MODE>(&inp, e, b, batch, near, &mut ahead, c.simd);
            self.flush(c, batch, stamp);
            let next_i = if e < b { *inp.pair_i.add(e) as usize } else { own.end };
            let upto = next_i.min(stop);
            motion = motion.max(self.complete::<NEXT>(c, d, kick, done..upto));
            done = done.max(upto);
        }
        motion.max(self.complete::<NEXT>(c, d, kick, done..stop))
    }

    /// The member's late particles (see `split`), after every sweep of the step.
    ///
    /// # Safety
    /// As `finish_deferred`.
    unsafe fn finish_late(&self, m: &team::Member, c: &StepCtx, kick: Option<f64>, next: Option<&Drift>) -> Motion {
        let late = c.split.late_start(m.index)..c.split.range(m.index).end;
        match next {
            Some(d) => self.complete::<true>(c, d, kick, late),
            None => self.complete::<false>(c, &Drift::NONE, kick, late),
        }
    }

    /// Gathers the rest of the inputs of the batch's contacts, evaluates them and adds the
    /// results to the sums of both particles (or keeps them, for a deferred one), in contact
    /// order: the list's order.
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
            kin: self.body.0 as *const f64,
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
                    *self.kept_i.0.add(k) = Share {
                        force,
                        torque: arm * -batch.ri[s],
                        stamp,
                    };
                }
                if deferred[j] {
                    *self.kept_j.0.add(c.split.j_position(k)) = Share {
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
        hand_out(batch, (self.body.0 as *mut f64).add(SUMS), c.simd, keep_j);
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
                *self.kept_i.0.add(k) = Share {
                    force,
                    torque: t_i,
                    stamp,
                };
            }
            if j_deferred {
                *self.kept_j.0.add(c.split.j_position(k)) = Share {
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
            // order), if it has candidate walls: sparse in a large array, they missed the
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
    unsafe fn finish_deferred(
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
                    prefetch_line(self.kept_j.0.add(pos) as *const u8);
                }
                for k in nl.offsets[a] as usize..nl.offsets[a + 1] as usize {
                    prefetch_line(self.kept_i.0.add(k) as *const u8);
                }
            }
            let (mut f, mut t) = c.base(q);
            // Every list pair's share is read and taken where this sweep wrote it (the pair
            // touches), without a branch (a test per pair mispredicted on about every other
            // one); the others are stale or default, never used. Both runs are contiguous.
            for pos in nl.j_offsets[q] as usize..nl.j_offsets[q + 1] as usize {
                let r = &*self.kept_j.0.add(pos);
                let on = r.stamp == stamp;
                f = pick(on, f - r.force, f);
                t = pick(on, t + r.torque, t);
            }
            for k in nl.offsets[q] as usize..nl.offsets[q + 1] as usize {
                let r = &*self.kept_i.0.add(k);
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

    /// Particle q with the sum of its pairs `f`, `t`: the walls, then with `kick` the final
    /// half kick (as `integrator::kick`), then with NEXT the next step's first half, which sets
    /// its sums back to the start; without, its `Sums` keep the totals (`sync_sums` copies
    /// them to `Particles`).
    #[inline(always)]
    unsafe fn finish<const NEXT: bool>(
        &self,
        c: &StepCtx,
        d: &Drift,
        kick: Option<f64>,
        q: usize,
        mut f: Vec3,
        mut t: Vec3,
    ) -> Motion {
        let p = c.p;
        let mut mask = c.candidates[q];
        if mask != 0 {
            // The packed records hold this step's position and predicted velocities (and the
            // sweep reads nothing of q's from `Particles` that a region changes).
            let (place, kin) = (&*self.place.0.add(q), &*self.kin_at(q));
            let (xq, r, m) = (place.x, place.r, kin.m);
            let (v_q, w_q) = (kin.v, kin.w);
            let hist = self.wall_history.slice(q * self.nw, self.nw);
            while mask != 0 {
                let w = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                let (Some(wall), Some(spring)) = (c.walls.get(w), hist.get_mut(w)) else {
                    break;
                };
                let delta = wall.overlap(&xq, r);
                if delta <= 0.0 {
                    *spring = Vec3::zeros();
                    continue;
                }
                let n = wall.normal;
                let v_rel = v_q - (w_q * r).cross(&n);
                let law = c.laws.get(p.material[q], wall.material);
                let cf = contact_force(law, r, m, delta, &n, &v_rel, spring, c.dt);
                f += n * cf.normal + cf.tangential;
                t -= n.cross(&cf.tangential) * r;
            }
        }
        // The kicked velocities stay in registers for the next first half (stored once).
        let (mut v, mut w) = (*self.velocity.0.add(q), *self.spin.0.add(q));
        if let Some(half_dt) = kick {
            // The record's copies of 1/m and 1/I (`pack`, `kick_drift`): the same values.
            let body = &*self.body.0.add(q);
            v += f * (half_dt * body.inv_mass);
            w += t * (half_dt * body.kin.inv_inertia);
        }
        if NEXT {
            self.kick_drift::<false>(c, d, q, f, t, v, w)
        } else {
            *self.velocity.0.add(q) = v;
            *self.spin.0.add(q) = w;
            *self.sums_at(q) = Sums { f, t };
            Motion::default()
        }
    }

    /// Half kick of particle q, whose velocity and spin are `v0`, `w0`, with its total force `f`,
    /// torque `t` and the prediction of the end-of-step velocity, drift, the packing of its
    /// pair-kernel inputs, and its sums set back to the start. Returns the square of the speed it
    /// drifted with (for the near list) and, as `d.exact`, its distance² from where the list
    /// was built (0 without a list) or again that speed² (for `DriftBound`).
    ///
    /// Inside a region the packed records are the state: position and predicted velocities
    /// go only to `place` and `kin` (read back from there, and the constants with them, in the
    /// lines the stores fetch anyway), and `sync_particles` copies them out when the region
    /// ends. That is three streams written and one read fewer per particle and step. FIRST
    /// (the region's first half-step) reads the `Particles` arrays, which hold the state then.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    unsafe fn kick_drift<const FIRST: bool>(
        &self,
        c: &StepCtx,
        d: &Drift,
        q: usize,
        f: Vec3,
        t: Vec3,
        v0: Vec3,
        w0: Vec3,
    ) -> Motion {
        let p = c.p;
        let (place, body) = (&mut *self.place.0.add(q), &mut *self.body.0.add(q));
        let (x0, r, m, inv_i, inv_m) = if FIRST {
            body.inv_mass = p.inv_mass[q];
            (
                *self.position.0.add(q),
                p.radius[q],
                p.mass[q],
                p.inv_inertia[q],
                body.inv_mass,
            )
        } else {
            (place.x, place.r, body.kin.m, body.kin.inv_inertia, body.inv_mass)
        };
        let kin = &mut body.kin;
        let dv = f * (d.half_dt * inv_m);
        let dw = t * (d.half_dt * inv_i);
        // In registers from here: read back after the stores below (which the compiler must
        // assume may alias), v missed the store forwarding (loaded across two stores).
        let v = v0 + dv;
        let w = w0 + dw;
        *self.velocity.0.add(q) = v;
        *self.spin.0.add(q) = w;
        let x = x0 + v * d.dt;
        *place = Place { x, r };
        *kin = Kin {
            v: v + dv,
            m,
            w: w + dw,
            inv_inertia: inv_i,
        };
        let (f0, t0) = c.base_with_mass(q, m);
        *self.sums_at(q) = Sums { f: f0, t: t0 };
        let speed2 = v.norm_squared();
        let measure = if d.exact {
            d.reference.get(q).map_or(0.0, |r| (x - r).norm_squared())
        } else {
            speed2
        };
        Motion { measure, speed2 }
    }

    /// The largest distance² of `range`'s particles from where the list was built.
    ///
    /// # Safety
    /// After their drift, before anyone's next; `range` the member's own particles.
    unsafe fn distance2(&self, range: Range<usize>, reference: &[Vec3]) -> f64 {
        range.fold(0.0, |d2: f64, q| match reference.get(q) {
            Some(r) => larger(d2, ((*self.place.0.add(q)).x - r).norm_squared()),
            None => d2,
        })
    }

    /// The state the region kept in `place` and `kin` back into `Particles` (see
    /// `kick_drift`).
    ///
    /// # Safety
    /// After the region's last drift, `range` the member's own particles.
    unsafe fn sync_particles(&self, range: Range<usize>) {
        for q in range.clone() {
            let (place, kin) = (&*self.place.0.add(q), &*self.kin_at(q));
            *self.position.0.add(q) = place.x;
            *self.velocity_predicted.0.add(q) = kin.v;
            *self.spin_predicted.0.add(q) = kin.w;
        }
        self.sync_sums(range);
    }

    /// The totals of `range` from the region's sums into `Particles::force`, `torque`.
    ///
    /// # Safety
    /// After their last sums of the region (or evaluation), `range` the member's own particles.
    unsafe fn sync_sums(&self, range: Range<usize>) {
        for q in range {
            let sum = &*self.sums_at(q);
            *self.force.0.add(q) = sum.f;
            *self.torque.0.add(q) = sum.t;
        }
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

fn yes() -> bool {
    true
}

/// The most steps in one region: the split learns from each region's sweep times
/// (`Split::rebalance`) and is cut again only between regions, and in a settled bed a region
/// would otherwise last until the next list build (thousands of steps). Ending one costs a
/// wake-up of the team and a pass over the particles, a thousandth of this many steps.
const REGION_STEPS: u64 = 1000;

/// The split's balance at first: a particle's work is its list pairs plus this (its own sum).
const PAIR_WORK_PER_PARTICLE: u64 = 2;

/// The larger of `a` and `b`, a NaN `b` ignored (as `f64::max`, in one instruction: the folds
/// of `motion` run once per particle and step).
#[inline(always)]
fn larger(a: f64, b: f64) -> f64 {
    if b > a {
        b
    } else {
        a
    }
}

/// What the drifts of a step measured, the largest over particles: `measure` for the list's
/// rebuild test (distance² from the reference, or speed², as `Drift::exact`), `speed2` the
/// largest speed² (for the near list).
#[derive(Clone, Copy, Debug, Default)]
struct Motion {
    measure: f64,
    speed2: f64,
}

impl Motion {
    #[inline(always)]
    fn max(self, other: Motion) -> Motion {
        Motion {
            measure: larger(self.measure, other.measure),
            speed2: larger(self.speed2, other.speed2),
        }
    }
}

/// The scalars of a step's first half, and the positions at the last build (or empty: then a
/// rebuild is due anyway).
#[derive(Clone, Copy)]
struct Drift<'a> {
    reference: &'a [Vec3],
    half_dt: f64,
    dt: f64,
    /// Whether each particle's distance from `reference` is measured (else its speed: see
    /// `DriftBound`).
    exact: bool,
}

impl Drift<'_> {
    const NONE: Drift<'static> = Drift {
        reference: &[],
        half_dt: 0.0,
        dt: 0.0,
        exact: false,
    };
}

/// A member's bound on how far any of its particles is from where the list was built, so that
/// a step need not read every particle's reference position (a twentieth of a step's memory
/// traffic): the largest distance when last measured plus the largest speed times Δt of each
/// step since. While it stays below `SAFE` × half the skin, no particle can be half the skin
/// away; when it reaches that, the distances are measured again. The verdict is the measured
/// one at every step (the same rebuilds, so the same bits): the margin of 1 − `SAFE` is far
/// above the rounding of the drifts (a few ulp of the position per step).
struct DriftBound {
    bound: f64,
    /// Measure every step (a measurement left less than `HEADROOM` of the way to `SAFE` free:
    /// the bound would reach it again within a few steps).
    exact: bool,
    safe: f64,
}

impl DriftBound {
    const SAFE: f64 = 0.9;
    const HEADROOM: f64 = 0.25;

    /// From the measured largest distance² `d2` and half the skin.
    fn new(d2: f64, half_skin: f64) -> Self {
        let mut b = DriftBound {
            bound: 0.0,
            exact: false,
            safe: Self::SAFE * half_skin,
        };
        b.measured(d2);
        b
    }

    fn measured(&mut self, d2: f64) {
        self.bound = d2.sqrt();
        // Also when the distance is NaN: then measure (and so fault) as before.
        self.exact = self.bound.is_nan() || self.bound >= (1.0 - Self::HEADROOM) * self.safe;
    }

    /// After a step's drift whose largest measure was `motion` (distance² if `exact`, else
    /// speed²): whether a particle is more than half the skin away (`limit` its square).
    /// `measure` gives the largest distance² of the member's particles.
    fn moved(&mut self, motion: f64, dt: f64, limit: f64, measure: impl FnOnce() -> f64) -> bool {
        if self.exact {
            return motion > limit;
        }
        self.bound += motion.sqrt() * dt;
        if self.bound < self.safe {
            return false;
        }
        let d2 = measure();
        self.measured(d2);
        d2 > limit
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bound's verdict equals measuring every particle every step, at every step: 40
    /// particles oscillating (which the bound, summing speeds, overestimates without limit) and
    /// one drifting off at 1 mm/s, with Δt = 10 µs and half a skin of 0.1 mm, drifted as the
    /// step drifts them (x + v Δt) until the drifting one is half the skin away.
    #[test]
    fn drift_bound_gives_the_measured_verdict_every_step() {
        let (half, dt) = (1e-4, 1e-5);
        let limit = half * half;
        let n = 41;
        let reference: Vec<Vec3> = (0..n).map(|q| Vec3::new(q as f64 * 1e-3, 0.5e-3, 0.25e-3)).collect();
        let mut x = reference.clone();
        let mut bound = DriftBound::new(0.0, half);
        let (mut measures, mut steps) = (0usize, 0usize);
        let mut found = false;
        for s in 0..100_000 {
            let t = s as f64 * dt;
            let (mut v2, mut d2) = (0.0f64, 0.0f64);
            for (q, xq) in x.iter_mut().enumerate() {
                let w = 20.0 * (q + 1) as f64;
                let v = if q == 7 {
                    Vec3::new(0.0, 0.0, 1e-3)
                } else {
                    Vec3::new(
                        1e-3 * (w * t).cos(),
                        -0.5e-3 * (w * t).sin(),
                        0.7e-3 * (1.3 * w * t).cos(),
                    )
                };
                *xq += v * dt;
                v2 = larger(v2, v.norm_squared());
                d2 = larger(d2, (*xq - reference[q]).norm_squared());
            }
            let motion = if bound.exact { d2 } else { v2 };
            let verdict = bound.moved(motion, dt, limit, || {
                measures += 1;
                d2
            });
            assert_eq!(
                verdict,
                d2 > limit,
                "step {s}: bound {} against distance {}",
                bound.bound,
                d2.sqrt()
            );
            steps += 1;
            if verdict {
                found = true;
                break;
            }
        }
        // 0.1 mm at 1 mm/s: after 10,000 steps.
        assert!(found && (9_990..10_010).contains(&steps), "moved after {steps} steps");
        assert!(measures * 20 < steps, "{measures} measurements in {steps} steps");
    }
}

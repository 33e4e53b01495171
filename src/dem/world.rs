//! The DEM pipeline for one time step, top to bottom:
//! kick ½Δt → drift Δt → (rebuild neighbours if needed) → pair forces → per-particle sums with
//! walls, gravity and the coupling's external force → kick ½Δt.

use super::hertz_mindlin::{contact_force, rolling_torque};
use super::neighbour::{NeighbourList, SharedMut};
use super::pair_kernel::{Batch, LawLane, CAP};
use super::team;
use super::{ContactLaw, ContactTable, Particles, PlaneWall, Vec3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

/// What the pair kernel leaves for particle j of a pair (i, j): the force on j is −`force`.
/// Stored in j's order (`NeighbourList::j_pairs`), so that j's sum reads it contiguously; zero
/// for pairs not in contact.
#[derive(Clone, Copy, Debug, Default)]
pub struct JSide {
    pub force: Vec3,
    pub torque: Vec3,
}

/// The per-particle inputs of the pair kernel, packed (refreshed each step) so that a partner
/// costs one cache line per record instead of one per array, and split in two: the contact
/// test of every list pair reads only `Place` (half a line), the contacts found read `Kin`
/// (one line). Whole, the record was 96 bytes: the test touched a third of what it loaded.
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(32))]
struct Place {
    x: Vec3,
    r: f64,
}

#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(64))]
struct Kin {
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
    #[serde(skip)]
    place: Vec<Place>,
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
            place: Vec::new(),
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
            let (mut done, kicked) = self.steps_in_one_region(left, half);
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

    /// Up to `k` steps in one parallel region (see `team`). Each: first half kick with the
    /// prediction of the end-of-step velocity, drift and the packing of the pair kernel's inputs
    /// (the same arithmetic as `kick_and_predict` then `drift`); then, unless some particle
    /// moved more than half the skin since the last build, the pair forces and the sums with
    /// the final half kick. The sums pass also runs each particle's first half of the next step
    /// right after its sum (one sweep over the particle arrays between two pair phases, not two:
    /// +4 to +15 % at 100,000 particles). Returns the steps completed and whether one more was
    /// kicked and drifted but awaits a rebuild and its forces.
    fn steps_in_one_region(&mut self, k: u64, half_dt: f64) -> (u64, bool) {
        let dt = self.dt;
        let n = self.particles.len();
        self.kin.resize(n, Kin::default());
        self.place.resize(n, Place::default());
        let have_ref = self.neighbours.reference().len() == n && self.neighbours.offsets.len() == n + 1;
        if have_ref && !self.pair_arrays_match() {
            // After a restart: the j shares and slots are not stored.
            self.refresh_j_side();
        }
        // Without a list, the region stops after the first drift and the caller builds one.
        let lists_ok = have_ref && self.pair_arrays_match();
        let half = 0.5 * self.neighbours.skin;
        let limit = half * half;
        let arrays = StepArrays::new(self);
        let p = &self.particles;
        let reference = self.neighbours.reference();
        let reference = if have_ref { reference } else { &[] };
        // The first step whose drift calls for a rebuild (only ever lowered, so a member that
        // reads it for step s sees every member's verdict on s, and no later one matters).
        let moved = AtomicU64::new(if lists_ok { u64::MAX } else { 0 });
        let times = std::sync::Mutex::new(PhaseTimes::default());
        let nl = &self.neighbours;
        let (walls, laws, gravity) = (&self.walls, &self.laws, self.gravity);
        let drift = Drift {
            reference,
            limit,
            half_dt,
            dt,
        };
        team::run(|m| {
            let mut local = PhaseTimes::default();
            let t0 = Instant::now();
            // SAFETY: each member writes only its own particle range of the per-particle arrays,
            // and reads force/torque there, which only its own sums wrote.
            let mut moved_here = unsafe { arrays.kick_drift_of_member(m, p, &drift) };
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
                // SAFETY: the drift is done (the barrier above): kin, positions and predicted
                // velocities are only read until this member's next drift, which comes after
                // the next barrier every member reaches only after its pairs.
                unsafe { arrays.pairs_of_member(m, p, nl, laws, gravity, dt) };
                m.sync();
                let t2 = Instant::now();
                // SAFETY: the pair results are complete (the barrier above). The next step's
                // kick and drift of the member's own particles follow each one's sum: the other
                // members read none of them (nor kin) until the barrier after that drift.
                let next = (s + 1 < k).then_some(&drift);
                moved_here = unsafe { arrays.sums_of_member(m, p, nl, walls, laws, dt, Some(half_dt), next) };
                local.pairs += (t2 - t1).as_secs_f64();
                local.sums += t2.elapsed().as_secs_f64();
            }
            if m.index == 0 {
                *times.lock().unwrap() = local;
            }
        });
        let t = times.into_inner().unwrap();
        self.phase_times.integrate += t.integrate;
        self.phase_times.pairs += t.pairs;
        self.phase_times.sums += t.sums;
        let moved = moved.into_inner();
        if moved < k {
            self.kin_fresh = true;
            return (moved, true);
        }
        self.kin_fresh = false;
        self.forces_ready = true;
        (k, false)
    }

    fn pack(&mut self) {
        let p = &self.particles;
        self.kin.resize(p.len(), Kin::default());
        self.place.resize(p.len(), Place::default());
        self.kin
            .par_iter_mut()
            .zip(self.place.par_iter_mut())
            .enumerate()
            .with_min_len(1024)
            .for_each(|(i, (k, pl))| {
                *pl = Place {
                    x: p.position[i],
                    r: p.radius[i],
                };
                *k = Kin {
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
        if !self.kin_fresh || self.kin.len() != self.particles.len() || self.place.len() != self.particles.len() {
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
        if !self.pair_arrays_match() {
            self.refresh_j_side();
        }
        let t1 = Instant::now();
        self.phase_times.neighbours += (t1 - t0).as_secs_f64();
        let arrays = StepArrays::new(self);
        let (p, nl) = (&self.particles, &self.neighbours);
        let (walls, laws, gravity, dt) = (&self.walls, &self.laws, self.gravity, self.dt);
        let times = std::sync::Mutex::new(PhaseTimes::default());
        team::run(|m| {
            let t1 = Instant::now();
            // SAFETY: nothing writes kin, positions or predicted velocities in this region.
            unsafe { arrays.pairs_of_member(m, p, nl, laws, gravity, dt) };
            m.sync();
            let t2 = Instant::now();
            // SAFETY: the pair results are complete (the barrier above).
            unsafe { arrays.sums_of_member(m, p, nl, walls, laws, dt, kick, None) };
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

    /// Contacts in the last force evaluation (particle-particle).
    pub fn contact_count(&self) -> usize {
        self.pair_overlap.iter().filter(|&&d| d > 0.0).count()
    }

    /// Whether the per-pair arrays derived from the list (not stored in checkpoints) match it.
    fn pair_arrays_match(&self) -> bool {
        let np = self.neighbours.pair_count();
        self.j_side.len() == np
            && self.j_slot.len() == np
            && self.pair_overlap.len() == np
            && self.wall_candidates.len() == self.particles.len()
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

/// The arrays the phases of a step write, as raw pointers: each phase of a `team` region makes
/// of them, per member, the slices it may touch (its own particles' entries, or for the
/// per-pair arrays its own pairs'), and shared slices of what no one writes in that phase.
struct StepArrays {
    /// Whether the list and the per-pair arrays are consistent (else only the kick may run).
    pairs_ok: bool,
    n: usize,
    np: usize,
    nw: usize,
    force: SharedMut<Vec3>,
    torque: SharedMut<Vec3>,
    velocity: SharedMut<Vec3>,
    spin: SharedMut<Vec3>,
    velocity_predicted: SharedMut<Vec3>,
    spin_predicted: SharedMut<Vec3>,
    position: SharedMut<Vec3>,
    kin: SharedMut<Kin>,
    place: SharedMut<Place>,
    wall_history: SharedMut<Vec3>,
    j_side: SharedMut<JSide>,
    j_slot: SharedMut<u32>,
    overlaps: SharedMut<f64>,
    springs: SharedMut<Vec3>,
    candidates: SharedMut<u64>,
}

impl StepArrays {
    /// Checks every length the phases rely on, once (the pair phases assert `pairs_ok`).
    fn new(w: &mut DemWorld) -> Self {
        let p = &mut w.particles;
        let nl = &mut w.neighbours;
        let n = p.len();
        let np = nl.pair_j.len();
        let nw = w.walls.len().max(1);
        assert!(
            w.kin.len() == n
                && w.place.len() == n
                && p.force.len() == n
                && p.torque.len() == n
                && p.velocity.len() == n
        );
        assert!(p.spin.len() == n && p.velocity_predicted.len() == n && p.spin_predicted.len() == n);
        assert!(p.position.len() == n && p.material.len() == n && p.external_force.len() == n);
        assert!(p.external_torque.len() == n && w.wall_history.len() == n * nw);
        let pairs_ok = w.j_slot.len() == np
            && w.j_side.len() == np
            && w.pair_overlap.len() == np
            && nl.history.len() == np
            && nl.pair_i.len() == np
            && nl.offsets.len() == n + 1
            && nl.offsets[n] as usize == np
            && nl.j_offsets.len() == n + 1
            && nl.j_offsets[n] as usize == np
            && w.wall_candidates.len() == n;
        StepArrays {
            pairs_ok,
            n,
            np,
            nw,
            force: SharedMut(p.force.as_mut_ptr()),
            torque: SharedMut(p.torque.as_mut_ptr()),
            velocity: SharedMut(p.velocity.as_mut_ptr()),
            spin: SharedMut(p.spin.as_mut_ptr()),
            velocity_predicted: SharedMut(p.velocity_predicted.as_mut_ptr()),
            spin_predicted: SharedMut(p.spin_predicted.as_mut_ptr()),
            position: SharedMut(p.position.as_mut_ptr()),
            kin: SharedMut(w.kin.as_mut_ptr()),
            place: SharedMut(w.place.as_mut_ptr()),
            wall_history: SharedMut(w.wall_history.as_mut_ptr()),
            j_side: SharedMut(w.j_side.as_mut_ptr()),
            j_slot: SharedMut(w.j_slot.as_mut_ptr()),
            overlaps: SharedMut(w.pair_overlap.as_mut_ptr()),
            springs: SharedMut(nl.history.as_mut_ptr()),
            candidates: SharedMut(w.wall_candidates.as_mut_ptr()),
        }
    }

    /// The pair kernel for the member's particles i (balanced by pair count) and their own
    /// pairs (i, j > i): the contacts found are evaluated in batches (`pair_kernel`), then i's
    /// share of each is summed in list order onto gravity and the external force (left in
    /// `force`/`torque`) and j's share is written to its slot in `j_side`. The same operations,
    /// in the same order, as a result per pair summed afterwards: the same bits, whatever the
    /// split into members and batches.
    ///
    /// # Safety
    /// `p`, `nl` are the world's (the arrays were taken from them); no one writes kin during the
    /// phase, and each member calls this once per phase.
    #[allow(clippy::too_many_arguments)]
    unsafe fn pairs_of_member(
        &self,
        m: &team::Member,
        p: &Particles,
        nl: &NeighbourList,
        laws: &ContactTable,
        gravity: Vec3,
        dt: f64,
    ) {
        let (n, np) = (self.n, self.np);
        assert!(self.pairs_ok);
        let single = laws.single();
        let ctx = PairCtx {
            kin: self.kin.view(0, n),
            place: self.place.view(0, n),
            pair_i: &nl.pair_i,
            pair_j: &nl.pair_j,
            slot: self.j_slot.view(0, np),
            offsets: &nl.offsets,
            mat: &p.material,
            ext_f: &p.external_force,
            ext_t: &p.external_torque,
            laws,
            single,
            uniform: single.map(LawLane::new),
            rolling: laws.any_rolling_friction(),
            g: gravity,
            dt,
            j_side: self.j_side,
            overlaps: self.overlaps,
            springs: self.springs,
        };
        let r = m.share_weighted(&nl.offsets, PAIR_WORK_PER_PARTICLE);
        let mut batch = Batch::new();
        pair_chunk(
            &ctx,
            r.start,
            self.force.slice(r.start, r.len()),
            self.torque.slice(r.start, r.len()),
            &mut batch,
        );
    }

    /// The first half of a step for the member's particles: half kick with the prediction of
    /// the end-of-step velocity, drift, and the packing of the pair kernel's inputs. Whether one
    /// moved more than half the skin from where the list was built.
    ///
    /// # Safety
    /// `p` is the world's; no other member touches this member's particles in the phase.
    unsafe fn kick_drift_of_member(&self, m: &team::Member, p: &Particles, drift: &Drift) -> bool {
        let r = m.share(self.n);
        let (a, len) = (r.start, r.len());
        let mut moved = false;
        let own = Own::new(p, a, len);
        let (force, torque) = (self.force.view(a, len), self.torque.view(a, len));
        let (v, w) = (self.velocity.slice(a, len), self.spin.slice(a, len));
        let (vp, wp) = (self.velocity_predicted.slice(a, len), self.spin_predicted.slice(a, len));
        let (x, kin) = (self.position.slice(a, len), self.kin.slice(a, len));
        let place = self.place.slice(a, len);
        assert!(force.len() == len && torque.len() == len);
        for k in 0..len {
            moved |= kick_drift(
                &own,
                drift,
                a,
                k,
                force[k],
                torque[k],
                &mut v[k],
                &mut w[k],
                &mut vp[k],
                &mut wp[k],
                &mut x[k],
                &mut kin[k],
                &mut place[k],
            );
        }
        moved | drift.reference.is_empty()
    }

    /// Completes each of the member's particles' force with the j shares of its pairs (in pair
    /// order) and the walls; with `kick`, also applies the final half kick (as
    /// `integrator::kick`); with `next`, then the next step's first half as
    /// `kick_drift_of_member` (in the same pass over the particles), and returns whether one
    /// moved too far.
    ///
    /// # Safety
    /// As `pairs_of_member`, and the pair phase is complete.
    #[allow(clippy::too_many_arguments)]
    unsafe fn sums_of_member(
        &self,
        m: &team::Member,
        p: &Particles,
        nl: &NeighbourList,
        walls: &[PlaneWall],
        laws: &ContactTable,
        dt: f64,
        kick: Option<f64>,
        next: Option<&Drift>,
    ) -> bool {
        let (n, np, nw) = (self.n, self.np, self.nw);
        assert!(self.pairs_ok);
        let r = m.share(n);
        let (a, len) = (r.start, r.len());
        let ctx = SumCtx {
            mat: &p.material,
            j_off: &nl.j_offsets,
            j_side: self.j_side.view(0, np),
            candidates: self.candidates.view(0, n),
            walls,
            laws,
            dt,
            kick,
            nw,
        };
        let out = SumOut {
            f: self.force.slice(a, len),
            t: self.torque.slice(a, len),
            v: self.velocity.slice(a, len),
            w: self.spin.slice(a, len),
            hist: self.wall_history.slice(a * nw, len * nw),
            x: self.position.slice(a, len),
            vp: self.velocity_predicted.slice(a, len),
            wp: self.spin_predicted.slice(a, len),
            kin: self.kin.slice(a, len),
            place: self.place.slice(a, len),
        };
        match next {
            Some(d) => sum_chunk::<true>(&ctx, &Own::new(p, a, len), d, a, out) | d.reference.is_empty(),
            None => sum_chunk::<false>(&ctx, &Own::new(p, a, len), &Drift::NONE, a, out),
        }
    }
}

/// The pair phase's balance: a particle's work is its list pairs plus this (its own sums).
const PAIR_WORK_PER_PARTICLE: u64 = 2;

/// What the pair kernel reads, and the pair arrays it writes through raw pointers (each task
/// only the pairs of its own particles, and their j slots).
struct PairCtx<'a> {
    kin: &'a [Kin],
    place: &'a [Place],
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
/// written into the batch's next slot (with the distance and radii the contact test computed)
/// and the slot kept only if the two touch (no branch on the contact test).
#[inline(never)]
fn pair_chunk(ctx: &PairCtx, i0: usize, f_out: &mut [Vec3], t_out: &mut [Vec3], batch: &mut Batch) {
    let (kin, place) = (ctx.kin, ctx.place);
    let n = kin.len();
    let i1 = i0 + f_out.len();
    assert!(i1 <= n && place.len() == n && t_out.len() == f_out.len() && ctx.ext_f.len() == n && ctx.ext_t.len() == n);
    for (il, (f, t)) in f_out.iter_mut().zip(t_out.iter_mut()).enumerate() {
        *f = ctx.g * kin[i0 + il].m + ctx.ext_f[i0 + il];
        *t = ctx.ext_t[i0 + il];
    }
    let (a, b) = (ctx.offsets[i0] as usize, ctx.offsets[i1] as usize);
    let (pi, pj) = (&ctx.pair_i[a..b], &ctx.pair_j[a..b]);
    // The batch's counts live in registers through the loop (kept in the struct, each step
    // would wait for the store of the one before).
    let mut len = 0usize;
    let mut ended_len = 0usize;
    for (k, (&i, &j)) in (a..b).zip(pi.iter().zip(pj)) {
        let (i, j) = (i as usize, j as usize);
        debug_assert!(i0 <= i && i < i1 && j < n);
        // SAFETY: the list holds particle indices < n = place.len(); pair k (a <= k < b) belongs
        // to particle i of this chunk (pair_i), so its entries of the pair arrays (of length np
        // >= b, checked by the caller) are this task's alone.
        let (ki, kj, overlap) = unsafe { (place.get_unchecked(i), place.get_unchecked(j), *ctx.overlaps.0.add(k)) };
        let d = ki.x - kj.x;
        let dist2 = d.norm_squared();
        let sum_r = ki.r + kj.r;
        let apart = dist2 >= sum_r * sum_r;
        // len < CAP here (flushed when it reaches CAP), so the mask changes nothing.
        let c = len & (CAP - 1);
        batch.pair[c] = k as u32;
        batch.i[c] = i as u32;
        batch.j[c] = j as u32;
        batch.dx[c] = d.x;
        batch.dy[c] = d.y;
        batch.dz[c] = d.z;
        batch.dist2[c] = dist2;
        batch.ri[c] = ki.r;
        batch.rj[c] = kj.r;
        len = c + (!apart) as usize;
        // A contact that ended is queued for `flush` (its spring and j share go back to zero)
        // the same branch-free way: a branch on `apart` would mispredict half the time.
        let ended = apart & (overlap > 0.0);
        let e = ended_len & (CAP - 1);
        batch.ended[e] = k as u32;
        ended_len = e + ended as usize;
        if (len == CAP) | (ended_len == CAP) {
            batch.len = len;
            batch.ended_len = ended_len;
            flush(ctx, i0, f_out, t_out, batch);
            len = 0;
            ended_len = 0;
        }
    }
    if (len > 0) | (ended_len > 0) {
        batch.len = len;
        batch.ended_len = ended_len;
        flush(ctx, i0, f_out, t_out, batch);
    }
}

/// Gathers the rest of the inputs of the batch's contacts, evaluates them and hands out the
/// results, in contact order.
#[inline(never)]
fn flush(ctx: &PairCtx, i0: usize, f_out: &mut [Vec3], t_out: &mut [Vec3], batch: &mut Batch) {
    for &k in &batch.ended[..batch.ended_len.min(CAP)] {
        let k = k as usize;
        debug_assert!(k < ctx.slot.len());
        // SAFETY: pair k was queued by `pair_chunk` for this chunk: see the argument there;
        // j_slot is a permutation of 0..np (the inverse of j_pairs), so slot[k] is this pair's.
        unsafe {
            *ctx.overlaps.0.add(k) = 0.0;
            *ctx.springs.0.add(k) = Vec3::zeros();
            *ctx.j_side.0.add(*ctx.slot.get_unchecked(k) as usize) = JSide::default();
        }
    }
    batch.ended_len = 0;
    let len = batch.len.min(CAP);
    let kin = ctx.kin;
    for c in 0..len {
        let (k, i, j) = (batch.pair[c] as usize, batch.i[c] as usize, batch.j[c] as usize);
        let (ki, kj) = (&kin[i], &kin[j]);
        let dv = ki.v - kj.v;
        let ws = ki.w * batch.ri[c] + kj.w * batch.rj[c];
        debug_assert!(k < ctx.slot.len());
        // SAFETY: pair k was added by `pair_chunk` for this chunk: see the argument there.
        let s = unsafe { *ctx.springs.0.add(k) };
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
    // i's share is summed in registers over a run of the same i (the batch is in list order,
    // grouped by i), in the same order as adding each to f_out: the same bits.
    let mut cur = usize::MAX;
    let (mut f_i, mut t_i_sum) = (Vec3::zeros(), Vec3::zeros());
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
        if i != cur {
            if cur != usize::MAX {
                f_out[cur - i0] = f_i;
                t_out[cur - i0] = t_i_sum;
            }
            cur = i;
            f_i = f_out[i - i0];
            t_i_sum = t_out[i - i0];
        }
        f_i += force;
        t_i_sum += t_i;
        debug_assert!(k < ctx.slot.len());
        // SAFETY: pair k was added by `pair_chunk` for this chunk: see the argument there.
        unsafe {
            *ctx.springs.0.add(k) = Vec3::new(batch.sx[c], batch.sy[c], batch.sz[c]);
            *ctx.overlaps.0.add(k) = batch.delta[c];
            *ctx.j_side.0.add(*ctx.slot.get_unchecked(k) as usize) = JSide { force, torque: t_j };
        }
    }
    if cur != usize::MAX {
        f_out[cur - i0] = f_i;
        t_out[cur - i0] = t_i_sum;
    }
    batch.len = 0;
}

/// The scalars of a step's first half, and the positions at the last build (or empty: then a
/// rebuild is due anyway).
struct Drift<'a> {
    reference: &'a [Vec3],
    limit: f64,
    half_dt: f64,
    dt: f64,
}

impl Drift<'_> {
    const NONE: Drift<'static> = Drift {
        reference: &[],
        limit: 0.0,
        half_dt: 0.0,
        dt: 0.0,
    };
}

/// The constant per-particle arrays of a member's range.
struct Own<'a> {
    inv_m: &'a [f64],
    inv_i: &'a [f64],
    r: &'a [f64],
    m: &'a [f64],
}

impl<'a> Own<'a> {
    fn new(p: &'a Particles, a: usize, len: usize) -> Self {
        let range = a..a + len;
        Own {
            inv_m: &p.inv_mass[range.clone()],
            inv_i: &p.inv_inertia[range.clone()],
            r: &p.radius[range.clone()],
            m: &p.mass[range],
        }
    }
}

/// Half kick of particle `a + k` with the prediction of the end-of-step velocity, drift and the
/// packing of its pair-kernel inputs; whether it moved more than half the skin since the build.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn kick_drift(
    own: &Own,
    d: &Drift,
    a: usize,
    k: usize,
    force: Vec3,
    torque: Vec3,
    v: &mut Vec3,
    w: &mut Vec3,
    vp: &mut Vec3,
    wp: &mut Vec3,
    x: &mut Vec3,
    kin: &mut Kin,
    place: &mut Place,
) -> bool {
    let dv = force * (d.half_dt * own.inv_m[k]);
    let dw = torque * (d.half_dt * own.inv_i[k]);
    *v += dv;
    *w += dw;
    *vp = *v + dv;
    *wp = *w + dw;
    *x += *v * d.dt;
    *place = Place { x: *x, r: own.r[k] };
    *kin = Kin {
        v: *vp,
        m: own.m[k],
        w: *wp,
        inv_inertia: own.inv_i[k],
    };
    match d.reference.get(a + k) {
        Some(r) => (*x - r).norm_squared() > d.limit,
        None => false,
    }
}

struct SumCtx<'a> {
    mat: &'a [u16],
    j_off: &'a [u32],
    j_side: &'a [JSide],
    candidates: &'a [u64],
    walls: &'a [PlaneWall],
    laws: &'a ContactTable,
    dt: f64,
    kick: Option<f64>,
    nw: usize,
}

/// The member's own entries of the arrays the sums (and the next step's first half) write.
struct SumOut<'a> {
    f: &'a mut [Vec3],
    t: &'a mut [Vec3],
    v: &'a mut [Vec3],
    w: &'a mut [Vec3],
    hist: &'a mut [Vec3],
    x: &'a mut [Vec3],
    vp: &'a mut [Vec3],
    wp: &'a mut [Vec3],
    kin: &'a mut [Kin],
    place: &'a mut [Place],
}

/// `DemWorld::sum_forces` for particles i0..i0 + len, each followed (NEXT) by its first half of
/// the next step; whether one moved too far.
#[inline(never)]
fn sum_chunk<const NEXT: bool>(ctx: &SumCtx, own: &Own, drift: &Drift, i0: usize, o: SumOut) -> bool {
    let len = o.f.len();
    let i1 = i0 + len;
    let nw = ctx.nw;
    let SumOut {
        f: f_out,
        t: t_out,
        v: v_out,
        w: w_out,
        hist,
        x,
        vp,
        wp,
        kin,
        place,
    } = o;
    assert!(t_out.len() == len && v_out.len() == len && w_out.len() == len && hist.len() == len * nw);
    assert!(x.len() == len && vp.len() == len && wp.len() == len && kin.len() == len && place.len() == len);
    assert!(own.inv_m.len() == len && own.inv_i.len() == len && own.r.len() == len && own.m.len() == len);
    let j_off = &ctx.j_off[i0..i1 + 1];
    let cand = &ctx.candidates[i0..i1];
    let j_side = ctx.j_side;
    let mut moved = false;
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
            let (xk, r, m) = (x[k], own.r[k], own.m[k]);
            let (v_i, w_i) = (vp[k], wp[k]);
            let hist = &mut hist[k * nw..(k + 1) * nw];
            while mask != 0 {
                let w = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                let (Some(wall), Some(spring)) = (ctx.walls.get(w), hist.get_mut(w)) else {
                    break;
                };
                let delta = wall.overlap(&xk, r);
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
            v_out[k] += f * (half_dt * own.inv_m[k]);
            w_out[k] += t * (half_dt * own.inv_i[k]);
        }
        if NEXT {
            moved |= kick_drift(
                own,
                drift,
                i0,
                k,
                f,
                t,
                &mut v_out[k],
                &mut w_out[k],
                &mut vp[k],
                &mut wp[k],
                &mut x[k],
                &mut kin[k],
                &mut place[k],
            );
        }
    }
    moved
}

//! The DEM as callers use it: the saved [`DemState`] and the [`StepEngine`] that advances it.
//! The engine holds only what it derives from the state (packed records, thread split, near
//! list, kept shares, timers): dropped and rebuilt at any time, it gives the same bits, so a
//! checkpoint holds the state alone.

use super::faults::{self, StepFault};
use super::periodic::Axes;
use super::step::{PhaseTimes, StepEngine};
use super::{BoxFace, ContactTable, DemState, NewParticle, Outflow, Particles, PlaneWall, SimdLevel, Vec3};
use rayon::prelude::*;
use std::ops::Range;

#[derive(Debug)]
pub struct DemWorld {
    pub state: DemState,
    engine: StepEngine,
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
        DemWorld::from_state(DemState::new(
            particles, walls, laws, gravity, dt, bounds_lo, bounds_hi, skin,
        ))
    }

    /// Continues from a saved state (a checkpoint) with a fresh engine.
    pub fn from_state(mut state: DemState) -> Self {
        state.particles.ensure_ids();
        DemWorld {
            state,
            engine: StepEngine::default(),
        }
    }

    /// Runs the hot loops at `level` instead of the widest this CPU has (to compare levels:
    /// the results are the same bits). An error names the level this CPU lacks.
    pub fn set_simd(&mut self, level: SimdLevel) -> Result<(), String> {
        self.engine.set_simd(level)
    }

    /// Whether steps may test the near list instead of the whole neighbour list (the same bits
    /// either way; off, to check that or to compare the cost).
    pub fn use_near_list(&mut self, on: bool) {
        self.engine.near_list = on;
    }

    /// One velocity-Verlet step. The external force/torque in `particles` apply throughout it.
    pub fn step(&mut self) {
        self.run_steps(1);
    }

    /// `k` velocity-Verlet steps with the external force/torque unchanged: as `k` calls of
    /// `step` (the same bits), with the engine's threads woken once per region of steps.
    pub fn run_steps(&mut self, k: u64) {
        self.engine.run_steps(&mut self.state, k);
    }

    /// Forces and torques at the current positions and (half-step) velocities.
    pub fn compute_forces(&mut self) {
        self.engine.forces(&mut self.state, None, None);
    }

    /// After the external force and torque were replaced between steps (a coupling exchange):
    /// patches the totals already computed for the next half-kick, so that a particle's impulse
    /// over the following steps is exactly the new external force times their duration. The
    /// fluid receives the opposite for the same duration: Newton's third law holds per exchange,
    /// not only on average.
    pub fn external_replaced(&mut self, old_force: &[Vec3], old_torque: &[Vec3]) {
        if !self.state.forces_ready {
            return;
        }
        let p = &mut self.state.particles;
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

    /// Makes the axes of `axes` periodic over the box (`DemState::set_periodic`).
    pub fn set_periodic(&mut self, axes: Axes) -> Result<(), String> {
        self.state.set_periodic(axes)?;
        self.engine = self.engine.fresh();
        Ok(())
    }

    /// Removes every particle whose centre has passed one of the open `faces`, between steps
    /// (`DemState::remove_past`: what left, per material).
    pub fn remove_past(&mut self, faces: &[BoxFace]) -> Outflow {
        let out = self.state.remove_past(faces);
        if !out.removed.is_empty() {
            // Its records, split, near list and kept shares are of the old particles.
            self.engine = self.engine.fresh();
        }
        out
    }

    /// Appends new particles between steps (`DemState::insert`); returns their indices.
    pub fn insert(&mut self, new: &[NewParticle]) -> Result<Range<usize>, String> {
        let added = self.state.insert(new)?;
        if !added.is_empty() {
            self.engine = self.engine.fresh();
        }
        Ok(added)
    }

    /// NaN/Inf, particles outside the box, overlaps beyond the limit: the first one found.
    pub fn check_faults(&self) -> Result<(), StepFault> {
        faults::check(&self.state)
    }

    /// Wall seconds in each stage of the steps so far (since the last `reset_phase_times`).
    pub fn phase_times(&self) -> PhaseTimes {
        self.engine.phase_times
    }

    pub fn reset_phase_times(&mut self) {
        self.engine.phase_times = PhaseTimes::default();
    }

    /// The heap bytes of the state and of the step engine's workspace, by part.
    pub fn memory(&self) -> super::MemoryReport {
        let mut r = super::MemoryReport::default();
        self.state.memory(&mut r);
        self.engine.memory(&mut r);
        r
    }

    /// Near lists built so far, and the pairs of the one in use (0: none; see `step::near_list`).
    pub fn near_list_report(&self) -> (u64, usize) {
        self.engine.near_list_report()
    }

    /// Per thread, the particles it completes after the barrier (see `step::split`).
    pub fn late_particles(&self) -> Vec<usize> {
        self.engine.late_particles()
    }

    /// Particles summed after the barrier in the last step (see `step::split`); 0 with one thread.
    pub fn deferred_particles(&self) -> usize {
        self.engine.deferred_particles()
    }
}

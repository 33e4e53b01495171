//! A plain reference stepper, used only as a test oracle: one velocity-Verlet step as
//! `DemWorld` defines it, written as directly as possible (scalar, every pair tested, one thread),
//! so that the fast engine can be held to it. Not for production runs: O(n²) per step.
//!
//! The step: kick ½Δt with the prediction v + ½Δt a of the end-of-step velocities, drift Δt,
//! forces at the new positions and the predicted velocities, kick ½Δt. The forces are gravity
//! and the external force, every particle pair in contact (`hertz_mindlin::contact_force`, and
//! `rolling_torque`) and every (particle, wall) in contact, with the same conventions as the
//! pair kernel: n points from j to i (i < j), the relative surface velocity is
//! (v_i − v_j) − (ω_i r_i + ω_j r_j) × n, i takes +F and −r_i n × F_t, j takes −F and
//! −r_j n × F_t, and the rolling torque goes +T_r to i and −T_r to j.
//!
//! Pairs are found by testing all of them: the oracle must not share a failure mode with the
//! engine's neighbour and near lists, and the systems it checks (up to a few thousand spheres)
//! cost a few million distance tests per step.
//!
//! With periodic axes (`ReferenceStepper::periodic`) each pair is taken at its nearest image
//! (`periodic::nearest_image_shift`, the distance vector x_i − (x_j + t) as the engine forms
//! it), and every particle is wrapped into the box after each drift (the engine wraps at its
//! list builds only: compare positions modulo the period).

use super::hertz_mindlin::{contact_force, rolling_torque};
use super::periodic::{self, Axes};
use super::{ContactTable, Particles, PlaneWall, Vec3};
use std::collections::HashMap;

/// The contact history of a reference run: the tangential springs of the contacts of the last
/// force evaluation. A pair or (particle, wall) not in contact has no entry (the engine resets
/// its spring to zero), so the maps also count the contacts.
#[derive(Clone, Debug, Default)]
pub struct ReferenceStepper {
    /// Spring of each particle pair (i, j), i < j, in contact.
    pub springs: HashMap<(usize, usize), Vec3>,
    /// Spring of each (particle, wall index) in contact.
    pub wall_springs: HashMap<(usize, usize), Vec3>,
    /// Particle pairs whose tangential force was at the Coulomb limit (sliding or capped) in
    /// the last evaluation, so that a test can show it reaches that branch.
    pub sliding: usize,
    /// Whether `Particles::force` and `torque` hold the forces of the current state: as in
    /// `DemWorld::run_steps`, the first step computes them before its first kick.
    forces_ready: bool,
    /// The periodic axes and the box they wrap in (none: a closed box).
    periodic: Axes,
    lo: Vec3,
    hi: Vec3,
}

impl ReferenceStepper {
    pub fn new() -> Self {
        Self::default()
    }

    /// A stepper for a box `lo..hi` periodic along `axes` (as `DemState::periodic`).
    pub fn periodic(lo: Vec3, hi: Vec3, axes: Axes) -> Self {
        ReferenceStepper {
            periodic: axes,
            lo,
            hi,
            ..Self::default()
        }
    }

    /// Particle-particle contacts in the last force evaluation.
    pub fn contact_count(&self) -> usize {
        self.springs.len()
    }

    /// One velocity-Verlet step of `p` (the external force and torque apply throughout it).
    pub fn step(&mut self, p: &mut Particles, walls: &[PlaneWall], laws: &ContactTable, gravity: Vec3, dt: f64) {
        if !self.forces_ready {
            self.compute_forces(p, walls, laws, gravity, dt);
        }
        let half_dt = 0.5 * dt;
        for i in 0..p.len() {
            let dv = p.force[i] * (half_dt * p.inv_mass[i]);
            let dw = p.torque[i] * (half_dt * p.inv_inertia[i]);
            p.velocity[i] += dv;
            p.spin[i] += dw;
            p.velocity_predicted[i] = p.velocity[i] + dv;
            p.spin_predicted[i] = p.spin[i] + dw;
            p.position[i] += p.velocity[i] * dt;
            p.position[i] = periodic::wrap(&p.position[i], &self.lo, &self.hi, self.periodic);
        }
        self.compute_forces(p, walls, laws, gravity, dt);
        for i in 0..p.len() {
            p.velocity[i] += p.force[i] * (half_dt * p.inv_mass[i]);
            p.spin[i] += p.torque[i] * (half_dt * p.inv_inertia[i]);
        }
    }

    /// Forces and torques at the current positions and predicted velocities into
    /// `p.force`, `p.torque`; the springs of the contacts advance by one step, as the engine's.
    pub fn compute_forces(
        &mut self,
        p: &mut Particles,
        walls: &[PlaneWall],
        laws: &ContactTable,
        gravity: Vec3,
        dt: f64,
    ) {
        let n = p.len();
        for i in 0..n {
            p.force[i] = gravity * p.mass[i] + p.external_force[i];
            p.torque[i] = p.external_torque[i];
        }
        let mut springs = HashMap::new();
        self.sliding = 0;
        let table = periodic::shift_table(&self.lo, &self.hi);
        for i in 0..n {
            for j in i + 1..n {
                let mut d = p.position[i] - p.position[j];
                if periodic::any(self.periodic) {
                    let s = periodic::nearest_image_shift(&d, &self.lo, &self.hi, self.periodic);
                    let t = table[periodic::shift_code(s) as usize];
                    let xj = p.position[j];
                    d = p.position[i] - Vec3::new(xj.x + t[0], xj.y + t[1], xj.z + t[2]);
                }
                let sum_r = p.radius[i] + p.radius[j];
                if d.norm_squared() >= sum_r * sum_r {
                    continue;
                }
                let dist = d.norm();
                let normal = d / dist;
                let (ri, rj) = (p.radius[i], p.radius[j]);
                let v_rel = (p.velocity_predicted[i] - p.velocity_predicted[j])
                    - (p.spin_predicted[i] * ri + p.spin_predicted[j] * rj).cross(&normal);
                let r_eff = ri * rj / (ri + rj);
                let m_eff = p.mass[i] * p.mass[j] / (p.mass[i] + p.mass[j]);
                let law = laws.get(p.material[i], p.material[j]);
                let mut spring = self.springs.get(&(i, j)).copied().unwrap_or_else(Vec3::zeros);
                let cf = contact_force(law, r_eff, m_eff, sum_r - dist, &normal, &v_rel, &mut spring, dt);
                springs.insert((i, j), spring);
                let limit = law.friction * cf.normal.abs();
                if limit > 0.0 && cf.tangential.norm() >= limit * (1.0 - 1e-9) {
                    self.sliding += 1;
                }
                let force = normal * cf.normal + cf.tangential;
                let arm = normal.cross(&cf.tangential);
                let w_rel = p.spin_predicted[i] - p.spin_predicted[j];
                let inv_inertia_sum = p.inv_inertia[i] + p.inv_inertia[j];
                let rolling = rolling_torque(law, r_eff, cf.normal, &w_rel, inv_inertia_sum, dt);
                p.force[i] += force;
                p.force[j] -= force;
                p.torque[i] += -arm * ri + rolling;
                p.torque[j] += -arm * rj - rolling;
            }
        }
        self.springs = springs;
        // A wall is a sphere of infinite radius and mass: R* = r, m* = m, no rolling torque.
        let mut wall_springs = HashMap::new();
        for i in 0..n {
            let r = p.radius[i];
            for (w, wall) in walls.iter().enumerate() {
                let delta = wall.overlap(&p.position[i], r);
                if delta <= 0.0 {
                    continue;
                }
                let normal = wall.normal;
                let v_rel = p.velocity_predicted[i] - (p.spin_predicted[i] * r).cross(&normal);
                let law = laws.get(p.material[i], wall.material);
                let mut spring = self.wall_springs.get(&(i, w)).copied().unwrap_or_else(Vec3::zeros);
                let cf = contact_force(law, r, p.mass[i], delta, &normal, &v_rel, &mut spring, dt);
                wall_springs.insert((i, w), spring);
                p.force[i] += normal * cf.normal + cf.tangential;
                p.torque[i] -= normal.cross(&cf.tangential) * r;
            }
        }
        self.wall_springs = wall_springs;
        self.forces_ready = true;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::ContactLaw;
    use crate::scene::{DampingModel, PairProps};

    /// The oracle on its own, against physics rather than the engine: two equal spheres meeting
    /// head-on rebound with the restitution the exact damping model is calibrated for (to 0.5 %,
    /// at ~180 steps per contact), momentum is kept to rounding, and the ended contact leaves no
    /// spring behind.
    #[test]
    fn a_head_on_impact_rebounds_with_the_restitution_and_keeps_momentum() {
        let props = PairProps {
            restitution: 0.7,
            friction: 0.5,
            rolling_friction: 0.0,
        };
        let laws = ContactTable::uniform(ContactLaw::from_moduli(3.0e6, 1.2e6, props, DampingModel::Exact));
        let mut p = Particles::default();
        let (r, v) = (0.5e-3, Vec3::new(0.1, 0.0, 0.0));
        p.push(Vec3::new(-0.55e-3, 0.0, 0.0), v, Vec3::zeros(), r, 2500.0, 0);
        p.push(Vec3::new(0.55e-3, 0.0, 0.0), -v, Vec3::zeros(), r, 2500.0, 0);
        let mut stepper = ReferenceStepper::new();
        let mut touched = false;
        for _ in 0..1000 {
            stepper.step(&mut p, &[], &laws, Vec3::zeros(), 1e-6);
            touched |= stepper.contact_count() == 1;
        }
        let ratio = (p.velocity[1] - p.velocity[0]).x / (2.0 * v.x);
        assert!(touched && (ratio - 0.7).abs() < 0.005 * 0.7, "rebound ratio {ratio}");
        let momentum = (p.velocity[0] + p.velocity[1]).norm() * p.mass[0];
        assert!(momentum < 1e-12 * p.mass[0] * v.x, "momentum {momentum:e}");
        assert!(stepper.springs.is_empty() && p.position[1].x - p.position[0].x > 2.0 * r);
    }
}

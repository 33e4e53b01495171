//! Velocity Verlet for translation and rotation (spheres: isotropic inertia, no gyroscopic term).
//! kick(½Δt) → drift(Δt) → forces → kick(½Δt): second order, symplectic for conservative forces.
//! `DemWorld::step` performs the same arithmetic fused with other passes (the first kick with the
//! drift and the packing of the pair kernel's inputs, the second kick with the force sums).

use super::{Particles, Vec3};
use rayon::prelude::*;

/// First half kick; also predicts the end-of-step velocity v + ½Δt a for the force evaluation.
pub fn kick_and_predict(p: &mut Particles, half_dt: f64) {
    let (force, torque, inv_m, inv_i) = (&p.force, &p.torque, &p.inv_mass, &p.inv_inertia);
    p.velocity
        .par_iter_mut()
        .zip(p.spin.par_iter_mut())
        .zip(p.velocity_predicted.par_iter_mut().zip(p.spin_predicted.par_iter_mut()))
        .enumerate()
        .with_min_len(1024)
        .for_each(|(i, ((v, w), (vp, wp)))| {
            let dv = force[i] * (half_dt * inv_m[i]);
            let dw = torque[i] * (half_dt * inv_i[i]);
            *v += dv;
            *w += dw;
            *vp = *v + dv;
            *wp = *w + dw;
        });
}

/// Second half kick.
pub fn kick(p: &mut Particles, half_dt: f64) {
    let (force, torque, inv_m, inv_i) = (&p.force, &p.torque, &p.inv_mass, &p.inv_inertia);
    p.velocity
        .par_iter_mut()
        .zip(p.spin.par_iter_mut())
        .enumerate()
        .with_min_len(1024)
        .for_each(|(i, (v, w))| {
            *v += force[i] * (half_dt * inv_m[i]);
            *w += torque[i] * (half_dt * inv_i[i]);
        });
}

pub fn drift(p: &mut Particles, dt: f64) {
    p.position
        .par_iter_mut()
        .zip(p.velocity.par_iter())
        .with_min_len(1024)
        .for_each(|(x, v): (&mut Vec3, &Vec3)| *x += v * dt);
}

//! Velocity Verlet for translation and rotation (spheres: isotropic inertia, no gyroscopic term).
//! kick(½Δt) → drift(Δt) → forces → kick(½Δt): second order, symplectic for conservative forces.

use super::{Particles, Vec3};
use rayon::prelude::*;

pub fn kick(p: &mut Particles, half_dt: f64) {
    let (force, torque, inv_m, inv_i) = (&p.force, &p.torque, &p.inv_mass, &p.inv_inertia);
    p.velocity
        .par_iter_mut()
        .zip(p.spin.par_iter_mut())
        .enumerate()
        .for_each(|(i, (v, w))| {
            *v += force[i] * (half_dt * inv_m[i]);
            *w += torque[i] * (half_dt * inv_i[i]);
        });
}

pub fn drift(p: &mut Particles, dt: f64) {
    p.position
        .par_iter_mut()
        .zip(p.velocity.par_iter())
        .for_each(|(x, v): (&mut Vec3, &Vec3)| *x += v * dt);
}

//! Moving the coupling's fields into a rank's loaned step message (scatter) and out of its reply
//! (gather), in place in shared memory.
//!
//! Why its own module and parallel: at 10^5 cells these copies, not the transport (tens of µs),
//! are nearly all of the exchange's cost (milliseconds), and they are pure memory traffic. The
//! scatter reads the global arrays through the rank's cell map, so each chunk of message cells
//! is independent; the gather writes global cells, which is only free of races where the map is
//! the identity (one rank), so several ranks gather one after another.

use crate::mesh::Vec3;
use crate::transport::{ReplyView, StepFieldsMut};
use rayon::prelude::*;

/// Cells per parallel task: large enough that a task outweighs its scheduling (~µs).
const CHUNK: usize = 8192;

/// The coupling's fields on the global mesh; empty exchange slices mean zero (not set yet).
pub struct Outgoing<'a> {
    pub eps: &'a [f64],
    pub force_density: &'a [Vec3],
    pub implicit_coefficient: &'a [f64],
    pub particle_velocity: &'a [Vec3],
}

/// The solver's fields on the global mesh.
pub struct Incoming<'a> {
    pub velocity: &'a mut [Vec3],
    pub grad_p: &'a mut [Vec3],
    pub div_tau: &'a mut [Vec3],
    pub pressure: &'a mut [f64],
}

pub fn scatter(cells: &[usize], src: &Outgoing, dst: StepFieldsMut) {
    let StepFieldsMut {
        void_fraction,
        force_density,
        implicit_coefficient,
        particle_velocity,
    } = dst;
    let zero = Vec3::zeros();
    let (fd_set, k_set, vp_set) = (
        !src.force_density.is_empty(),
        !src.implicit_coefficient.is_empty(),
        !src.particle_velocity.is_empty(),
    );
    cells
        .par_chunks(CHUNK)
        .zip(void_fraction.par_chunks_mut(CHUNK))
        .zip(force_density.par_chunks_mut(3 * CHUNK))
        .zip(implicit_coefficient.par_chunks_mut(CHUNK))
        .zip(particle_velocity.par_chunks_mut(3 * CHUNK))
        .for_each(|((((cells, eps), fd), k), vp)| {
            for (c, &g) in cells.iter().enumerate() {
                eps[c] = src.eps[g];
                let f = if fd_set { &src.force_density[g] } else { &zero };
                let v = if vp_set { &src.particle_velocity[g] } else { &zero };
                fd[3 * c..3 * c + 3].copy_from_slice(f.as_slice());
                k[c] = if k_set { src.implicit_coefficient[g] } else { 0.0 };
                vp[3 * c..3 * c + 3].copy_from_slice(v.as_slice());
            }
        });
}

fn v3(a: &[f64], c: usize) -> Vec3 {
    Vec3::new(a[3 * c], a[3 * c + 1], a[3 * c + 2])
}

/// A rank's reply onto the global mesh. `identity`: the rank holds the global cells 0..n in
/// order (one rank), so chunks of the global arrays can be filled in parallel.
pub fn gather(cells: &[usize], identity: bool, r: &ReplyView, dst: &mut Incoming) {
    if identity {
        dst.velocity
            .par_chunks_mut(CHUNK)
            .zip(dst.grad_p.par_chunks_mut(CHUNK))
            .zip(dst.div_tau.par_chunks_mut(CHUNK))
            .zip(dst.pressure.par_chunks_mut(CHUNK))
            .enumerate()
            .for_each(|(t, (((u, gp), dt), p))| {
                let first = t * CHUNK;
                for l in 0..u.len() {
                    let c = first + l;
                    u[l] = v3(r.velocity, c);
                    gp[l] = v3(r.pressure_gradient, c);
                    dt[l] = v3(r.viscous_stress_divergence, c);
                    p[l] = r.pressure[c];
                }
            });
        return;
    }
    for (c, &g) in cells.iter().enumerate() {
        dst.velocity[g] = v3(r.velocity, c);
        dst.grad_p[g] = v3(r.pressure_gradient, c);
        dst.div_tau[g] = v3(r.viscous_stress_divergence, c);
        dst.pressure[g] = r.pressure[c];
    }
}

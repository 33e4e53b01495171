//! The coupling's cell fields moved to the momentum faces, once per `set_exchange`.
//!
//! A face takes the mean of its two cells (equal volumes on the uniform grid), so the source summed
//! over faces equals the source summed over cells, except on wall-normal faces, which the wall takes:
//! a force pushing fluid into a wall is carried by the wall. The implicit drag −K_c (u − v̄_c) becomes
//! −K_f u + S_f per face with K_f = mean K and S_f = mean (K v̄), the same average as the explicit part.

use super::grid::Grid;
use crate::fluid::{ExchangeFields, FluidError};

#[derive(Clone, Debug)]
pub(crate) struct FaceExchange {
    pub force: [Vec<f64>; 3],
    pub k: [Vec<f64>; 3],
    pub s: [Vec<f64>; 3],
    /// Any K > 0: the update kernel skips the implicit step otherwise.
    pub has_drag: bool,
    /// −G, the imposed mean pressure gradient as a force per volume on every face of its
    /// (periodic) axes, added to the coupling's.
    drive: [f64; 3],
}

impl FaceExchange {
    pub fn new(g: &Grid) -> Self {
        let z = || [vec![0.0; g.len], vec![0.0; g.len], vec![0.0; g.len]];
        FaceExchange {
            force: z(),
            k: z(),
            s: z(),
            has_drag: false,
            drive: [0.0; 3],
        }
    }

    /// Sets the drive −G on every face of the axes where it is not zero (periodic axes: the
    /// configuration checks it), before and after every `set`.
    pub fn set_drive(&mut self, g: &Grid, drive: [f64; 3]) {
        self.drive = drive;
        g.for_cells(|_, f| {
            for a in 0..3 {
                if drive[a] != 0.0 {
                    self.force[a][f] = drive[a];
                }
            }
        });
    }

    pub fn set(&mut self, g: &Grid, periodic: [bool; 3], ex: &ExchangeFields) -> Result<(), FluidError> {
        let n = g.n_cells();
        let lens = [
            ("force_density", ex.force_density.len()),
            ("implicit_coefficient", ex.implicit_coefficient.len()),
            ("particle_velocity", ex.particle_velocity.len()),
        ];
        for (name, len) in lens {
            if len != n {
                return Err(FluidError::InvalidInput(format!(
                    "exchange {name} has {len} values, the mesh has {n} cells"
                )));
            }
        }
        for c in 0..n {
            let ok = ex.force_density[c].iter().all(|v| v.is_finite())
                && ex.particle_velocity[c].iter().all(|v| v.is_finite())
                && ex.implicit_coefficient[c].is_finite()
                && ex.implicit_coefficient[c] >= 0.0;
            if !ok {
                let ijk = [c % g.n[0], (c / g.n[0]) % g.n[1], c / (g.n[0] * g.n[1])];
                return Err(FluidError::InvalidInput(format!(
                    "exchange fields in cell ({}, {}, {}) are non-finite or K < 0",
                    ijk[0], ijk[1], ijk[2]
                )));
            }
        }
        let compact = [1, g.n[0], g.n[0] * g.n[1]];
        let mut has_drag = false;
        g.for_cells(|c, f| {
            let ijk = [c % g.n[0], (c / g.n[0]) % g.n[1], c / (g.n[0] * g.n[1])];
            for a in 0..3 {
                // The face on the low side of cell c; its other cell is the low neighbour, or one
                // period away; a wall face is left at zero (never updated).
                let left = if ijk[a] > 0 {
                    c - compact[a]
                } else if periodic[a] {
                    c + (g.n[a] - 1) * compact[a]
                } else {
                    continue;
                };
                let (kl, kr) = (ex.implicit_coefficient[left], ex.implicit_coefficient[c]);
                self.force[a][f] = 0.5 * (ex.force_density[left][a] + ex.force_density[c][a]);
                if self.drive[a] != 0.0 {
                    self.force[a][f] += self.drive[a];
                }
                self.k[a][f] = 0.5 * (kl + kr);
                self.s[a][f] = 0.5 * (kl * ex.particle_velocity[left][a] + kr * ex.particle_velocity[c][a]);
                has_drag |= kl > 0.0 || kr > 0.0;
            }
        });
        self.has_drag = has_drag;
        Ok(())
    }
}

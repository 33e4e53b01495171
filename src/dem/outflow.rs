//! Particles leaving through open faces of the box: `DemState::remove_past` takes out every
//! particle whose centre has passed one of the faces it is given and says what left (count and
//! mass per material, momentum), keeping everything that remains consistent: the particle
//! arrays in their order, the neighbour list with every remaining pair's spring, shift and
//! overlap, and every remaining particle's wall springs.
//!
//! Removal happens between two steps, where each particle's force of the last evaluation is
//! kept for the next step's first half kick. A remaining particle that touched a removed one
//! keeps that contact's share for this half kick (it is not evaluated again: that would advance
//! every spring a second time); the removed particle took the opposite share in its last half
//! kick, and `Outflow::momentum` counts the half kick it would have had next. So momentum is
//! accounted for exactly: after the next step the remaining particles' momentum is the total
//! before minus `momentum`, plus the external impulses.

use super::{DemState, Vec3};
use serde::{Deserialize, Serialize};

/// A face of the box (`DemState::bounds_lo` .. `bounds_hi`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BoxFace {
    XMin,
    XMax,
    YMin,
    YMax,
    ZMin,
    ZMax,
}

impl BoxFace {
    pub const ALL: [BoxFace; 6] = [
        BoxFace::XMin,
        BoxFace::XMax,
        BoxFace::YMin,
        BoxFace::YMax,
        BoxFace::ZMin,
        BoxFace::ZMax,
    ];

    /// 0, 1, 2 for x, y, z.
    pub fn axis(self) -> usize {
        self as usize / 2
    }

    /// Whether it is the face at `bounds_hi` (else at `bounds_lo`).
    pub fn is_max(self) -> bool {
        self as usize % 2 == 1
    }

    /// Whether a centre at `x` has passed the face (is strictly beyond its plane).
    pub fn passed(self, x: &Vec3, lo: &Vec3, hi: &Vec3) -> bool {
        let k = self.axis();
        if self.is_max() {
            x[k] > hi[k]
        } else {
            x[k] < lo[k]
        }
    }
}

/// What `remove_past` took out.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Outflow {
    /// Per material index (`ContactTable::materials()` entries): particles removed.
    pub count: Vec<usize>,
    /// Per material index: their mass, kg.
    pub mass: Vec<f64>,
    /// Σ m v of the removed particles, with v their velocity after the half kick they would
    /// have had next (v + ½Δt F/m, F their force of the last evaluation; just v before any).
    pub momentum: Vec3,
    /// The indices the removed particles had, ascending (the remaining ones keep their order:
    /// particle i becomes i minus the removed below it).
    pub removed: Vec<usize>,
}

impl Outflow {
    /// Particles removed, all materials.
    pub fn total(&self) -> usize {
        self.count.iter().sum()
    }

    /// Their mass, all materials, kg.
    pub fn total_mass(&self) -> f64 {
        self.mass.iter().sum()
    }
}

impl DemState {
    /// Removes every particle whose centre has passed one of `faces` (see the module doc).
    /// A face of a periodic axis removes nothing (particles pass it into the box's other side).
    /// Use through `DemWorld::remove_past`, which also drops its step engine.
    pub fn remove_past(&mut self, faces: &[BoxFace]) -> Outflow {
        let (lo, hi) = (self.bounds_lo, self.bounds_hi);
        let faces: Vec<BoxFace> = faces.iter().copied().filter(|f| !self.periodic[f.axis()]).collect();
        let p = &self.particles;
        let n = p.len();
        let materials = self
            .laws
            .materials()
            .max(1 + p.material.iter().copied().max().unwrap_or(0) as usize);
        let mut out = Outflow {
            count: vec![0; materials],
            mass: vec![0.0; materials],
            ..Default::default()
        };
        let keep: Vec<bool> = (0..n)
            .map(|i| !faces.iter().any(|f| f.passed(&p.position[i], &lo, &hi)))
            .collect();
        let half_dt = 0.5 * self.dt;
        for i in (0..n).filter(|&i| !keep[i]) {
            let m = p.material[i] as usize;
            out.count[m] += 1;
            out.mass[m] += p.mass[i];
            let v = if self.forces_ready {
                p.velocity[i] + p.force[i] * (half_dt * p.inv_mass[i])
            } else {
                p.velocity[i]
            };
            out.momentum += v * p.mass[i];
            out.removed.push(i);
        }
        if out.removed.is_empty() {
            return out;
        }
        let mut new_index = vec![u32::MAX; n];
        let mut next = 0u32;
        for i in 0..n {
            if keep[i] {
                new_index[i] = next;
                next += 1;
            }
        }
        let nw = self.walls.len().max(1);
        if self.wall_history.len() == n * nw {
            let mut slot = 0;
            self.wall_history.retain(|_| {
                slot += 1;
                keep[(slot - 1) / nw]
            });
        }
        self.neighbours.retain_particles(&new_index, &mut self.pair_overlap);
        self.particles.retain(&keep);
        out
    }
}

//! Global quantities of the particle state: energies, momentum, contacts, overlaps.
//! Sums are taken in fixed-size chunks and added in order, so they do not depend on the
//! number of threads.

use super::effective::effective;
use super::hertz_mindlin::normal_elastic_energy;
use super::{DemState, Vec3};
use rayon::prelude::*;
use serde::Serialize;

const CHUNK: usize = 4096;

/// Deterministic parallel sum of `f(i)` over `0..n`.
pub fn det_sum<F: Fn(usize) -> f64 + Sync>(n: usize, f: F) -> f64 {
    let parts: Vec<f64> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| (c * CHUNK..((c + 1) * CHUNK).min(n)).map(&f).sum::<f64>())
        .collect();
    parts.iter().sum()
}

pub fn det_sum_vec<F: Fn(usize) -> Vec3 + Sync>(n: usize, f: F) -> Vec3 {
    let parts: Vec<Vec3> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| {
            (c * CHUNK..((c + 1) * CHUNK).min(n))
                .map(&f)
                .fold(Vec3::zeros(), |a, b| a + b)
        })
        .collect();
    parts.iter().fold(Vec3::zeros(), |a, b| a + b)
}

/// The particles of one material: how many, their mean height (z of the centres) and mean
/// vertical velocity, for settling studies.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct MaterialMeans {
    pub count: usize,
    pub mean_z: f64,
    pub mean_vz: f64,
}

#[derive(Clone, Debug, Default, Serialize)]
pub struct Diagnostics {
    pub time: f64,
    pub kinetic_translational: f64,
    pub kinetic_rotational: f64,
    /// −Σ m g·x (relative to the origin).
    pub potential_gravity: f64,
    /// Energy stored in the normal Hertz springs (particle-particle and particle-wall).
    pub elastic: f64,
    pub momentum: [f64; 3],
    pub contacts: usize,
    pub wall_contacts: usize,
    pub max_overlap_over_d: f64,
    /// The particles' mean velocity (each particle counted once), m/s.
    pub mean_velocity: [f64; 3],
    /// Per material index of the contact table (walls' materials included, with no particles).
    pub materials: Vec<MaterialMeans>,
}

impl Diagnostics {
    pub fn total_energy(&self) -> f64 {
        self.kinetic_translational + self.kinetic_rotational + self.potential_gravity + self.elastic
    }
}

pub fn diagnostics(state: &DemState) -> Diagnostics {
    let p = &state.particles;
    let n = p.len();
    let g = state.gravity;
    let kt = det_sum(n, |i| 0.5 * p.mass[i] * p.velocity[i].norm_squared());
    let kr = det_sum(n, |i| 0.5 / p.inv_inertia[i] * p.spin[i].norm_squared());
    let pg = det_sum(n, |i| -p.mass[i] * g.dot(&p.position[i]));
    let mom = det_sum_vec(n, |i| p.velocity[i] * p.mass[i]);
    let nl = &state.neighbours;
    let res = &state.pair_overlap;
    let pair_elastic = det_sum(res.len(), |k| {
        let d = res[k];
        if d <= 0.0 {
            return 0.0;
        }
        let (i, j) = (nl.pair_i[k] as usize, nl.pair_j[k] as usize);
        let r_eff = effective(p.radius[i], p.radius[j]);
        normal_elastic_energy(state.laws.get(p.material[i], p.material[j]), r_eff, d)
    });
    let wall_elastic = det_sum(n, |i| {
        state
            .walls
            .iter()
            .map(|w| {
                let d = w.overlap(&p.position[i], p.radius[i]);
                if d > 0.0 {
                    normal_elastic_energy(state.laws.get(p.material[i], w.material), p.radius[i], d)
                } else {
                    0.0
                }
            })
            .sum()
    });
    let contacts = res.par_iter().filter(|&&d| d > 0.0).count();
    let wall_contacts = (0..n)
        .into_par_iter()
        .map(|i| {
            state
                .walls
                .iter()
                .filter(|w| w.overlap(&p.position[i], p.radius[i]) > 0.0)
                .count()
        })
        .sum();
    let mean_v = det_sum_vec(n, |i| p.velocity[i]) / n.max(1) as f64;
    let materials = (0..state.laws.materials())
        .map(|m| {
            let of = |i: usize| p.material[i] as usize == m;
            let count = (0..n).into_par_iter().filter(|&i| of(i)).count();
            let mean = |f: &(dyn Fn(usize) -> f64 + Sync)| {
                det_sum(n, |i| if of(i) { f(i) } else { 0.0 }) / count.max(1) as f64
            };
            MaterialMeans {
                count,
                mean_z: mean(&|i| p.position[i].z),
                mean_vz: mean(&|i| p.velocity[i].z),
            }
        })
        .collect();
    Diagnostics {
        time: state.time,
        kinetic_translational: kt,
        kinetic_rotational: kr,
        potential_gravity: pg,
        elastic: pair_elastic + wall_elastic,
        momentum: [mom.x, mom.y, mom.z],
        contacts,
        wall_contacts,
        max_overlap_over_d: max_overlap_fraction(state).0,
        mean_velocity: [mean_v.x, mean_v.y, mean_v.z],
        materials,
    }
}

/// Largest overlap as a fraction of the smaller diameter in contact, and where it is.
pub fn max_overlap_fraction(state: &DemState) -> (f64, String) {
    let p = &state.particles;
    let nl = &state.neighbours;
    let res = &state.pair_overlap;
    let pair = (0..res.len())
        .into_par_iter()
        .map(|k| {
            let (i, j) = (nl.pair_i[k] as usize, nl.pair_j[k] as usize);
            (res[k] / (2.0 * p.radius[i].min(p.radius[j])), k)
        })
        .reduce(
            || (0.0, usize::MAX),
            |a, b| {
                if b.0 > a.0 || (b.0 == a.0 && b.1 < a.1) {
                    b
                } else {
                    a
                }
            },
        );
    let wall = (0..p.len())
        .into_par_iter()
        .flat_map_iter(|i| {
            state
                .walls
                .iter()
                .enumerate()
                .map(move |(w, wall)| (wall.overlap(&p.position[i], p.radius[i]) / (2.0 * p.radius[i]), i, w))
        })
        .reduce(
            || (0.0, usize::MAX, 0),
            |a, b| {
                if b.0 > a.0 || (b.0 == a.0 && b.1 < a.1) {
                    b
                } else {
                    a
                }
            },
        );
    if wall.0 > pair.0 {
        (wall.0, format!("particle {} on wall {}", wall.1, wall.2))
    } else if pair.1 != usize::MAX {
        (
            pair.0,
            format!("particles {} and {}", nl.pair_i[pair.1], nl.pair_j[pair.1]),
        )
    } else {
        (0.0, "no contact".into())
    }
}

//! The DEM pipeline for one time step, top to bottom:
//! kick ½Δt → drift Δt → (rebuild neighbours if needed) → pair forces → per-particle sums with
//! walls, gravity and the coupling's external force → kick ½Δt.

use super::hertz_mindlin::{contact_force, rolling_torque};
use super::integrator::{drift, kick, kick_and_predict};
use super::neighbour::{NeighbourList, SharedMut};
use super::{ContactTable, Particles, PlaneWall, Vec3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// The result of one pair contact, written by the pair kernel and read by the per-particle sums
/// (meaningful only where `pair_overlap` > 0: the sums skip the rest reading 8 bytes a pair).
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
pub struct PairResult {
    /// Force on i (j gets −force).
    pub force: Vec3,
    pub torque_i: Vec3,
    pub torque_j: Vec3,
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
    pub pair_results: Vec<PairResult>,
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
            pair_results: Vec::new(),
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
        if !self.forces_ready {
            self.compute_forces();
        }
        let half = 0.5 * self.dt;
        let t0 = Instant::now();
        kick_and_predict(&mut self.particles, half);
        drift(&mut self.particles, self.dt);
        self.phase_times.integrate += t0.elapsed().as_secs_f64();
        self.compute_forces();
        let t1 = Instant::now();
        kick(&mut self.particles, half);
        self.phase_times.integrate += t1.elapsed().as_secs_f64();
        self.time += self.dt;
        self.steps += 1;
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

    /// Forces and torques at the current positions and (half-step) velocities.
    pub fn compute_forces(&mut self) {
        let t0 = Instant::now();
        if self.neighbours.needs_rebuild(&self.particles.position) {
            // Cells cover the box with a margin, so a particle pushed slightly through a wall is
            // still found; a particle far outside is reported by `check_faults`.
            let margin = Vec3::repeat(2.0 * self.particles.max_radius() + self.neighbours.skin);
            self.neighbours.build(
                &self.particles.position,
                &self.particles.radius,
                &(self.bounds_lo - margin),
                &(self.bounds_hi + margin),
            );
            // Results of pairs not in contact stay zero, so the per-particle sums need no branch.
            self.pair_results.clear();
            self.pair_results
                .resize(self.neighbours.pair_count(), PairResult::default());
            self.pair_overlap.clear();
            self.pair_overlap.resize(self.neighbours.pair_count(), 0.0);
            self.update_wall_candidates();
        }
        let t1 = Instant::now();
        self.pair_forces();
        let t2 = Instant::now();
        self.sum_forces();
        let t3 = Instant::now();
        self.phase_times.neighbours += (t1 - t0).as_secs_f64();
        self.phase_times.pairs += (t2 - t1).as_secs_f64();
        self.phase_times.sums += (t3 - t2).as_secs_f64();
        self.forces_ready = true;
    }

    /// Contacts in the last force evaluation (particle-particle).
    pub fn contact_count(&self) -> usize {
        self.pair_overlap.iter().filter(|&&d| d > 0.0).count()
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

    fn pair_forces(&mut self) {
        let p = &self.particles;
        let (x, r, m, inv_i, mat) = (&p.position, &p.radius, &p.mass, &p.inv_inertia, &p.material);
        let (v, w) = (&p.velocity_predicted, &p.spin_predicted);
        let nl = &mut self.neighbours;
        let offsets = &nl.offsets;
        let pj = &nl.pair_j;
        let laws = &self.laws;
        let dt = self.dt;
        let n = p.len();
        let results = SharedMut(self.pair_results.as_mut_ptr());
        let overlaps = SharedMut(self.pair_overlap.as_mut_ptr());
        let springs = SharedMut(nl.history.as_mut_ptr());
        // One task per particle i over its own pairs (i, j > i): i's data is loaded once, and each
        // task writes only its own range of the pair arrays.
        (0..n).into_par_iter().with_min_len(128).for_each(|i| {
            let (a, b) = (offsets[i] as usize, offsets[i + 1] as usize);
            let (results, overlaps, springs) = (results, overlaps, springs);
            // SAFETY: the CSR ranges a..b of different i are disjoint and inside the arrays, which
            // the neighbour build sized to the pair count.
            let (out_seg, ov_seg, sp_seg) = unsafe {
                (
                    std::slice::from_raw_parts_mut(results.0.add(a), b - a),
                    std::slice::from_raw_parts_mut(overlaps.0.add(a), b - a),
                    std::slice::from_raw_parts_mut(springs.0.add(a), b - a),
                )
            };
            let (xi, ri, mi, vi, wi, mat_i, inv_ii) = (x[i], r[i], m[i], v[i], w[i], mat[i], inv_i[i]);
            for (k, &j) in pj[a..b].iter().enumerate() {
                let j = j as usize;
                debug_assert!(j < n);
                // SAFETY: the neighbour list only holds particle indices < n.
                let (xj, rj) = unsafe { (*x.get_unchecked(j), *r.get_unchecked(j)) };
                let d = xi - xj;
                let dist2 = d.norm_squared();
                let sum_r = ri + rj;
                let overlap = &mut ov_seg[k];
                if dist2 >= sum_r * sum_r {
                    if *overlap > 0.0 {
                        sp_seg[k] = Vec3::zeros();
                        *overlap = 0.0;
                        out_seg[k] = PairResult::default();
                    }
                    continue;
                }
                let (mj, vj, wj, mat_j) = unsafe {
                    (
                        *m.get_unchecked(j),
                        *v.get_unchecked(j),
                        *w.get_unchecked(j),
                        *mat.get_unchecked(j),
                    )
                };
                let dist = dist2.sqrt();
                let n = d * (1.0 / dist);
                let delta = sum_r - dist;
                *overlap = delta;
                let v_rel = (vi - vj) - (wi * ri + wj * rj).cross(&n);
                let r_eff = ri * rj / sum_r;
                let m_eff = mi * mj / (mi + mj);
                let law = laws.get(mat_i, mat_j);
                let cf = contact_force(law, r_eff, m_eff, delta, &n, &v_rel, &mut sp_seg[k], dt);
                let n_x_ft = n.cross(&cf.tangential);
                let mut t_i = n_x_ft * (-ri);
                let mut t_j = n_x_ft * (-rj);
                if law.rolling_friction > 0.0 {
                    let inv_ij = unsafe { *inv_i.get_unchecked(j) };
                    let t_r = rolling_torque(law, r_eff, cf.normal, &(wi - wj), inv_ii + inv_ij, dt);
                    t_i += t_r;
                    t_j -= t_r;
                }
                out_seg[k] = PairResult {
                    force: n * cf.normal + cf.tangential,
                    torque_i: t_i,
                    torque_j: t_j,
                };
            }
        });
    }

    fn sum_forces(&mut self) {
        let p = &mut self.particles;
        let (x, r, m, mat) = (&p.position, &p.radius, &p.mass, &p.material);
        let (vp, wp) = (&p.velocity_predicted, &p.spin_predicted);
        let (ext_f, ext_t) = (&p.external_force, &p.external_torque);
        let nl = &self.neighbours;
        let results = &self.pair_results;
        let candidates = &self.wall_candidates;
        let walls = &self.walls;
        let laws = &self.laws;
        let g = self.gravity;
        let dt = self.dt;
        // One chunk per particle even with no walls (the history then holds one unused slot).
        let nw = walls.len().max(1);
        let wall_hist = &mut self.wall_history;
        p.force
            .par_iter_mut()
            .zip(p.torque.par_iter_mut())
            .zip(wall_hist.par_chunks_mut(nw))
            .enumerate()
            .with_min_len(256)
            .for_each(|(i, ((f_out, t_out), hist))| {
                let (v_i, w_i) = (vp[i], wp[i]);
                let mut f = g * m[i] + ext_f[i];
                let mut t = ext_t[i];
                for res in &results[nl.offsets[i] as usize..nl.offsets[i + 1] as usize] {
                    f += res.force;
                    t += res.torque_i;
                }
                for &k in &nl.j_pairs[nl.j_offsets[i] as usize..nl.j_offsets[i + 1] as usize] {
                    let res = &results[k as usize];
                    f -= res.force;
                    t += res.torque_j;
                }
                let mut mask = candidates[i];
                while mask != 0 {
                    let w = mask.trailing_zeros() as usize;
                    mask &= mask - 1;
                    let Some(wall) = walls.get(w) else { break };
                    let spring = &mut hist[w];
                    let delta = wall.overlap(&x[i], r[i]);
                    if delta <= 0.0 {
                        *spring = Vec3::zeros();
                        continue;
                    }
                    let n = wall.normal;
                    let v_rel = v_i - (w_i * r[i]).cross(&n);
                    let law = laws.get(mat[i], wall.material);
                    let cf = contact_force(law, r[i], m[i], delta, &n, &v_rel, spring, dt);
                    f += n * cf.normal + cf.tangential;
                    t -= n.cross(&cf.tangential) * r[i];
                }
                *f_out = f;
                *t_out = t;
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

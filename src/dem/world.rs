//! The DEM pipeline for one time step, top to bottom:
//! kick ½Δt → drift Δt → (rebuild neighbours if needed) → pair forces → per-particle sums with
//! walls, gravity and the coupling's external force → kick ½Δt.

use super::hertz_mindlin::{contact_force, rolling_torque};
use super::integrator::{drift, kick, kick_and_predict};
use super::neighbour::NeighbourList;
use super::{ContactTable, Particles, PlaneWall, Vec3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// The result of one pair contact, written by the pair kernel and read by the per-particle sums.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
pub struct PairResult {
    /// Force on i (j gets −force).
    pub force: Vec3,
    pub torque_i: Vec3,
    pub torque_j: Vec3,
    /// Overlap δ (≤ 0: not in contact).
    pub overlap: f64,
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
            self.pair_results
                .resize(self.neighbours.pair_count(), PairResult::default());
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

    fn pair_forces(&mut self) {
        let p = &self.particles;
        let (x, r, m, inv_i, mat) = (&p.position, &p.radius, &p.mass, &p.inv_inertia, &p.material);
        let (v, w) = (&p.velocity_predicted, &p.spin_predicted);
        let nl = &mut self.neighbours;
        let (pi, pj) = (&nl.pair_i, &nl.pair_j);
        let laws = &self.laws;
        let dt = self.dt;
        self.pair_results
            .par_iter_mut()
            .zip(nl.history.par_iter_mut())
            .enumerate()
            .with_min_len(512)
            .for_each(|(k, (out, spring))| {
                let i = pi[k] as usize;
                let j = pj[k] as usize;
                let d = x[i] - x[j];
                let dist2 = d.norm_squared();
                let sum_r = r[i] + r[j];
                if dist2 >= sum_r * sum_r {
                    *spring = Vec3::zeros();
                    out.overlap = 0.0;
                    return;
                }
                let dist = dist2.sqrt();
                let n = d / dist;
                let delta = sum_r - dist;
                let (wi, wj) = (w[i], w[j]);
                let v_rel = (v[i] - v[j]) - (wi * r[i] + wj * r[j]).cross(&n);
                let r_eff = r[i] * r[j] / sum_r;
                let m_eff = m[i] * m[j] / (m[i] + m[j]);
                let law = laws.get(mat[i], mat[j]);
                let cf = contact_force(law, r_eff, m_eff, delta, &n, &v_rel, spring, dt);
                let n_x_ft = n.cross(&cf.tangential);
                let mut t_i = n_x_ft * (-r[i]);
                let mut t_j = n_x_ft * (-r[j]);
                if law.rolling_friction > 0.0 {
                    let t_r =
                        rolling_torque(law, r_eff, cf.normal, &(wi - wj), inv_i[i] + inv_i[j], dt);
                    t_i += t_r;
                    t_j -= t_r;
                }
                *out = PairResult {
                    force: n * cf.normal + cf.tangential,
                    torque_i: t_i,
                    torque_j: t_j,
                    overlap: delta,
                };
            });
    }

    fn sum_forces(&mut self) {
        let p = &mut self.particles;
        let (x, r, m, mat) = (&p.position, &p.radius, &p.mass, &p.material);
        let (vp, wp) = (&p.velocity_predicted, &p.spin_predicted);
        let (ext_f, ext_t) = (&p.external_force, &p.external_torque);
        let nl = &self.neighbours;
        let results = &self.pair_results;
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
                    if res.overlap > 0.0 {
                        f += res.force;
                        t += res.torque_i;
                    }
                }
                for &k in &nl.j_pairs[nl.j_offsets[i] as usize..nl.j_offsets[i + 1] as usize] {
                    let res = &results[k as usize];
                    if res.overlap > 0.0 {
                        f -= res.force;
                        t += res.torque_j;
                    }
                }
                for (wall, spring) in walls.iter().zip(hist.iter_mut()) {
                    let delta = wall.overlap(&x[i], r[i]);
                    if delta <= 0.0 {
                        if *spring != Vec3::zeros() {
                            *spring = Vec3::zeros();
                        }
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

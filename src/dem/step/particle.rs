//! A particle's own stages, once its pairs are summed: its walls, the final half kick, and the
//! next step's first half kick, drift and packing (`kick_drift`); and the copies between the
//! packed records and `Particles` at a region's ends.

use super::arrays::{StepArrays, StepCtx};
use super::drift::{larger, Drift, Motion};
use super::pair_test::Place;
use super::records::{Kin, Sums};
use crate::dem::{integrator, Vec3};
use std::ops::Range;

impl StepArrays {
    /// The first half of a step for the particles of `own`: half kick with the prediction of
    /// the end-of-step velocity, drift, the packing of the pair kernel's inputs, and the sums
    /// set back to their start (`StepCtx::base`). The largest of what `drift` measures (see
    /// `kick_drift`).
    ///
    /// # Safety
    /// `c` is of the state and engine the arrays were taken from; no other member touches these
    /// particles.
    pub(super) unsafe fn kick_drift_range(&self, c: &StepCtx, own: Range<usize>, drift: &Drift) -> Motion {
        let mut motion = Motion::default();
        for q in own {
            let (f, t) = (*self.force.0.add(q), *self.torque.0.add(q));
            let (v, w) = (*self.velocity.0.add(q), *self.spin.0.add(q));
            motion = motion.max(self.kick_drift::<true>(c, drift, q, f, t, v, w));
        }
        motion
    }

    /// Sets the sums of `own` to their start (before a sweep that follows no drift).
    ///
    /// # Safety
    /// As `kick_drift_range`.
    pub(super) unsafe fn reset_sums(&self, c: &StepCtx, own: Range<usize>) {
        for q in own {
            let (f, t) = c.base(q);
            *self.sums_at(q) = Sums { f, t };
        }
    }

    /// Particle q with the sum of its pairs `f`, `t`: the walls, then with `kick` the final
    /// half kick, then with NEXT the next step's first half, which sets
    /// its sums back to the start; without, its `Sums` keep the totals (`sync_sums` copies
    /// them to `Particles`).
    #[inline(always)]
    pub(super) unsafe fn finish<const NEXT: bool>(
        &self,
        c: &StepCtx,
        d: &Drift,
        kick: Option<f64>,
        q: usize,
        mut f: Vec3,
        mut t: Vec3,
    ) -> Motion {
        let p = c.p;
        let mut mask = c.candidates[q];
        if mask != 0 {
            // The packed records hold this step's position and predicted velocities (and the
            // sweep reads nothing of q's from `Particles` that a region changes).
            let (place, kin) = (&*self.place.0.add(q), &*self.kin_at(q));
            let (xq, r, m) = (place.x, place.r, kin.m);
            let (v_q, w_q) = (kin.v, kin.w);
            let hist = self.wall_history.slice(q * self.nw, self.nw);
            while mask != 0 {
                let w = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                let (Some(wall), Some(spring)) = (c.walls.get(w), hist.get_mut(w)) else {
                    break;
                };
                if let Some(contact) = wall.contact(c.laws, p.material[q], xq, r, m, v_q, w_q, spring, c.dt) {
                    f += contact.force;
                    t -= contact.moment;
                    // In the record's line the sums are in; δ, not δ/d: the fold divides once.
                    let record = &mut *self.packed.0.add(q);
                    record.wall_peak = larger(record.wall_peak, contact.overlap);
                }
            }
        }
        // The kicked velocities stay in registers for the next first half (stored once).
        let (mut v, mut w) = (*self.velocity.0.add(q), *self.spin.0.add(q));
        if let Some(half_dt) = kick {
            // The record's copies of 1/m and 1/I (`pack`, `kick_drift`): the same values.
            let body = &*self.packed.0.add(q);
            v += integrator::half_kick(f, half_dt, body.inv_mass);
            w += integrator::half_kick(t, half_dt, body.kin.inv_inertia);
        }
        if NEXT {
            self.kick_drift::<false>(c, d, q, f, t, v, w)
        } else {
            *self.velocity.0.add(q) = v;
            *self.spin.0.add(q) = w;
            *self.sums_at(q) = Sums { f, t };
            Motion::default()
        }
    }

    /// Half kick of particle q, whose velocity and spin are `v0`, `w0`, with its total force `f`,
    /// torque `t` and the prediction of the end-of-step velocity, drift, the packing of its
    /// pair-kernel inputs, and its sums set back to the start. Returns the square of the speed it
    /// drifted with (for the near list) and, as `d.exact`, its distance² from where the list
    /// was built (0 without a list) or again that speed² (for `DriftBound`).
    ///
    /// Inside a region the packed records are the state: position and predicted velocities
    /// go only to `place` and `kin` (read back from there, and the constants with them, in the
    /// lines the stores fetch anyway), and `sync_particles` copies them out when the region
    /// ends. That is three streams written and one read fewer per particle and step. FIRST
    /// (the region's first half-step) reads the `Particles` arrays, which hold the state then.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    unsafe fn kick_drift<const FIRST: bool>(
        &self,
        c: &StepCtx,
        d: &Drift,
        q: usize,
        f: Vec3,
        t: Vec3,
        v0: Vec3,
        w0: Vec3,
    ) -> Motion {
        let p = c.p;
        let (place, body) = (&mut *self.place.0.add(q), &mut *self.packed.0.add(q));
        let (x0, r, m, inv_i, inv_m) = if FIRST {
            body.inv_mass = p.inv_mass[q];
            (
                *self.position.0.add(q),
                p.radius[q],
                p.mass[q],
                p.inv_inertia[q],
                body.inv_mass,
            )
        } else {
            (place.x, place.r, body.kin.m, body.kin.inv_inertia, body.inv_mass)
        };
        let kin = &mut body.kin;
        // In registers from here: read back after the stores below (which the compiler must
        // assume may alias), v would miss the store forwarding (loaded across two stores).
        let (v, v_pred) = integrator::kick_and_predict(v0, integrator::half_kick(f, d.half_dt, inv_m));
        let (w, w_pred) = integrator::kick_and_predict(w0, integrator::half_kick(t, d.half_dt, inv_i));
        *self.velocity.0.add(q) = v;
        *self.spin.0.add(q) = w;
        let x = integrator::drift(x0, v, d.dt);
        *place = Place { x, r };
        *kin = Kin {
            v: v_pred,
            m,
            w: w_pred,
            inv_inertia: inv_i,
        };
        let (f0, t0) = c.base_with_mass(q, m);
        *self.sums_at(q) = Sums { f: f0, t: t0 };
        let speed2 = v.norm_squared();
        let measure = if d.exact {
            d.reference.get(q).map_or(0.0, |r| (x - r).norm_squared())
        } else {
            speed2
        };
        Motion { measure, speed2 }
    }

    /// The largest distance² of `range`'s particles from where the list was built.
    ///
    /// # Safety
    /// After their drift, before anyone's next; `range` the member's own particles.
    pub(super) unsafe fn distance2(&self, range: Range<usize>, reference: &[Vec3]) -> f64 {
        range.fold(0.0, |d2: f64, q| match reference.get(q) {
            Some(r) => larger(d2, ((*self.place.0.add(q)).x - r).norm_squared()),
            None => d2,
        })
    }

    /// The state the region kept in `place` and `kin` back into `Particles` (see
    /// `kick_drift`).
    ///
    /// # Safety
    /// After the region's last drift, `range` the member's own particles.
    pub(super) unsafe fn sync_particles(&self, range: Range<usize>) {
        for q in range.clone() {
            let (place, kin) = (&*self.place.0.add(q), &*self.kin_at(q));
            *self.position.0.add(q) = place.x;
            *self.velocity_predicted.0.add(q) = kin.v;
            *self.spin_predicted.0.add(q) = kin.w;
        }
        self.sync_sums(range);
    }

    /// The totals of `range` from the region's sums into `Particles::force`, `torque`.
    ///
    /// # Safety
    /// After their last sums of the region (or evaluation), `range` the member's own particles.
    pub(super) unsafe fn sync_sums(&self, range: Range<usize>) {
        for q in range {
            let sum = &*self.sums_at(q);
            *self.force.0.add(q) = sum.f;
            *self.torque.0.add(q) = sum.t;
        }
    }
}

//! How far the particles moved since the neighbour list was built, step by step, without
//! reading every particle's reference position each step: the drift's scalars (`Drift`), what
//! the drifts measured (`Motion`) and a member's bound on the distance (`DriftBound`).

use crate::dem::Vec3;

/// The larger of `a` and `b`, a NaN `b` ignored (as `f64::max`, in one instruction: the folds
/// of `motion` run once per particle and step).
#[inline(always)]
pub(super) fn larger(a: f64, b: f64) -> f64 {
    if b > a {
        b
    } else {
        a
    }
}

/// What the drifts of a step measured, the largest over particles: `measure` for the list's
/// rebuild test (distance² from the reference, or speed², as `Drift::exact`), `speed2` the
/// largest speed² (for the near list).
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Motion {
    pub(super) measure: f64,
    pub(super) speed2: f64,
}

impl Motion {
    #[inline(always)]
    pub(super) fn max(self, other: Motion) -> Motion {
        Motion {
            measure: larger(self.measure, other.measure),
            speed2: larger(self.speed2, other.speed2),
        }
    }
}

/// The scalars of a step's first half, and the positions at the last build (or empty: then a
/// rebuild is due anyway).
#[derive(Clone, Copy)]
pub(super) struct Drift<'a> {
    pub(super) reference: &'a [Vec3],
    pub(super) half_dt: f64,
    pub(super) dt: f64,
    /// Whether each particle's distance from `reference` is measured (else its speed: see
    /// `DriftBound`).
    pub(super) exact: bool,
}

impl Drift<'_> {
    pub(super) const NONE: Drift<'static> = Drift {
        reference: &[],
        half_dt: 0.0,
        dt: 0.0,
        exact: false,
    };
}

/// A member's bound on how far any of its particles is from where the list was built, so that
/// a step need not read every particle's reference position (a twentieth of a step's memory
/// traffic): the largest distance when last measured plus the largest speed times Δt of each
/// step since. While it stays below `SAFE` × half the skin, no particle can be half the skin
/// away; when it reaches that, the distances are measured again. The verdict is the measured
/// one at every step (the same rebuilds, so the same bits): the margin of 1 − `SAFE` is far
/// above the rounding of the drifts (a few ulp of the position per step).
pub(super) struct DriftBound {
    bound: f64,
    /// Measure every step (a measurement left less than `HEADROOM` of the way to `SAFE` free:
    /// the bound would reach it again within a few steps).
    pub(super) exact: bool,
    safe: f64,
}

impl DriftBound {
    const SAFE: f64 = 0.9;
    const HEADROOM: f64 = 0.25;

    /// From the measured largest distance² `d2` and half the skin.
    pub(super) fn new(d2: f64, half_skin: f64) -> Self {
        let mut b = DriftBound {
            bound: 0.0,
            exact: false,
            safe: Self::SAFE * half_skin,
        };
        b.measured(d2);
        b
    }

    fn measured(&mut self, d2: f64) {
        self.bound = d2.sqrt();
        // Also when the distance is NaN: then every step measures (and so faults), as without
        // the bound.
        self.exact = self.bound.is_nan() || self.bound >= (1.0 - Self::HEADROOM) * self.safe;
    }

    /// After a step's drift whose largest measure was `motion` (distance² if `exact`, else
    /// speed²): whether a particle is more than half the skin away (`limit` its square).
    /// `measure` gives the largest distance² of the member's particles.
    pub(super) fn moved(&mut self, motion: f64, dt: f64, limit: f64, measure: impl FnOnce() -> f64) -> bool {
        if self.exact {
            return motion > limit;
        }
        self.bound += motion.sqrt() * dt;
        if self.bound < self.safe {
            return false;
        }
        let d2 = measure();
        self.measured(d2);
        d2 > limit
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bound's verdict equals measuring every particle every step, at every step: 40
    /// particles oscillating (which the bound, summing speeds, overestimates without limit) and
    /// one drifting off at 1 mm/s, with Δt = 10 µs and half a skin of 0.1 mm, drifted as the
    /// step drifts them (x + v Δt) until the drifting one is half the skin away.
    #[test]
    fn drift_bound_gives_the_measured_verdict_every_step() {
        let (half, dt) = (1e-4, 1e-5);
        let limit = half * half;
        let n = 41;
        let reference: Vec<Vec3> = (0..n).map(|q| Vec3::new(q as f64 * 1e-3, 0.5e-3, 0.25e-3)).collect();
        let mut x = reference.clone();
        let mut bound = DriftBound::new(0.0, half);
        let (mut measures, mut steps) = (0usize, 0usize);
        let mut found = false;
        for s in 0..100_000 {
            let t = s as f64 * dt;
            let (mut v2, mut d2) = (0.0f64, 0.0f64);
            for (q, xq) in x.iter_mut().enumerate() {
                let w = 20.0 * (q + 1) as f64;
                let v = if q == 7 {
                    Vec3::new(0.0, 0.0, 1e-3)
                } else {
                    Vec3::new(
                        1e-3 * (w * t).cos(),
                        -0.5e-3 * (w * t).sin(),
                        0.7e-3 * (1.3 * w * t).cos(),
                    )
                };
                *xq += v * dt;
                v2 = larger(v2, v.norm_squared());
                d2 = larger(d2, (*xq - reference[q]).norm_squared());
            }
            let motion = if bound.exact { d2 } else { v2 };
            let verdict = bound.moved(motion, dt, limit, || {
                measures += 1;
                d2
            });
            assert_eq!(
                verdict,
                d2 > limit,
                "step {s}: bound {} against distance {}",
                bound.bound,
                d2.sqrt()
            );
            steps += 1;
            if verdict {
                found = true;
                break;
            }
        }
        // 0.1 mm at 1 mm/s: after 10,000 steps.
        assert!(found && (9_990..10_010).contains(&steps), "moved after {steps} steps");
        assert!(measures * 20 < steps, "{measures} measurements in {steps} steps");
    }
}

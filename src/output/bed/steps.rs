//! The velocity steps of an inlet schedule: the intervals over which a bed's figures are averaged.
//!
//! With `between = "step"` each row holds until the next, so each row's interval is a step (the
//! first from t = 0, the last until the end of the run). With `"linear"` the rows are ramps:
//! only the plateaus are steps, i.e. consecutive rows of the same velocity and the hold after
//! the last row; a ramp is not, its average would mix velocities.

use serde::{Deserialize, Serialize};

/// The share of a step, at its end, that its figures are averaged over: the bed has settled by
/// then after the change of velocity at its start.
pub const AVERAGED_SHARE: f64 = 0.25;

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct VelocityStep {
    pub start: f64,
    pub end: f64,
    /// The inlet's superficial velocity during the step, m/s (its normal component).
    pub velocity: f64,
}

impl VelocityStep {
    /// Where the averaging begins: the last quarter of the step.
    pub fn averaged_from(&self) -> f64 {
        self.end - AVERAGED_SHARE * (self.end - self.start)
    }

    /// Whether a sample at `t` is in the averaged part. The end itself belongs to the next step
    /// (the inlet has just changed there), except for the run's last step; `tol` absorbs the
    /// round-off of times summed from DEM steps.
    pub fn averages(&self, t: f64, last: bool) -> bool {
        let tol = 1e-9 * (self.end - self.start);
        t >= self.averaged_from() - tol && (t < self.end - tol || (last && t <= self.end + tol))
    }
}

/// The steps of a schedule of (t, U) rows (t increasing) for a run that ends at `end`; steps
/// that begin at or after the end are left out.
pub fn velocity_steps(rows: &[(f64, f64)], linear: bool, end: f64) -> Vec<VelocityStep> {
    let mut steps = Vec::new();
    for (k, &(t, u)) in rows.iter().enumerate() {
        let next = rows.get(k + 1).map_or(end, |r| r.0.min(end));
        let start = if k == 0 && !linear { 0.0 } else { t };
        let plateau = !linear || rows.get(k + 1).is_none_or(|r| r.1 == u);
        if plateau && next > start && start < end {
            steps.push(VelocityStep {
                start,
                end: next,
                velocity: u,
            });
        }
    }
    steps
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_row_is_a_step_and_the_last_lasts_until_the_end() {
        let s = velocity_steps(&[(0.5, 0.0), (1.0, 0.03), (2.0, 0.02)], false, 3.0);
        let v: Vec<(f64, f64, f64)> = s.iter().map(|s| (s.start, s.end, s.velocity)).collect();
        assert_eq!(v, vec![(0.0, 1.0, 0.0), (1.0, 2.0, 0.03), (2.0, 3.0, 0.02)]);
        assert_eq!(s[2].averaged_from(), 2.75);
        // A run that ends early cuts the steps.
        assert_eq!(
            velocity_steps(&[(0.0, 0.0), (1.0, 0.03), (2.0, 0.02)], false, 1.5).len(),
            2
        );
    }

    #[test]
    fn a_ramped_schedule_has_its_plateaus_as_steps() {
        // Ramp 0 → 0.03 over [0, 1], hold to 2, ramp down to 0.01 by 2.5, hold to the end 4.
        let rows = [(0.0, 0.0), (1.0, 0.03), (2.0, 0.03), (2.5, 0.01)];
        let s = velocity_steps(&rows, true, 4.0);
        let v: Vec<(f64, f64, f64)> = s.iter().map(|s| (s.start, s.end, s.velocity)).collect();
        assert_eq!(v, vec![(1.0, 2.0, 0.03), (2.5, 4.0, 0.01)]);
    }

    #[test]
    fn the_step_end_belongs_to_the_next_step_except_at_the_end_of_the_run() {
        let s = VelocityStep {
            start: 1.0,
            end: 2.0,
            velocity: 0.01,
        };
        assert!(!s.averages(1.7, false));
        assert!(s.averages(1.75, false) && s.averages(1.99, false));
        assert!(!s.averages(2.0, false));
        assert!(s.averages(2.0, true));
    }
}

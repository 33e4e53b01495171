//! The checks that stop a run: a state no further step can be trusted from. Each message names
//! the quantity, where and when, and what to change.

use super::state::DemState;
use rayon::prelude::*;

/// Why a step could not go on; the message names the quantity, where and when.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct StepFault(pub String);

/// NaN/Inf, particles outside the box, overlaps beyond the limit: the first one found.
pub fn check(state: &DemState) -> Result<(), StepFault> {
    let p = &state.particles;
    let t = state.time;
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
    let (lo, hi) = (state.bounds_lo, state.bounds_hi);
    // Past a periodic face a particle is wrapped at the next list build, so it may be up to
    // half the skin beyond it before.
    let slack = state
        .periodic
        .map(|p| if p { 0.5 * state.neighbours.skin } else { 0.0 });
    let outside = (0..p.len()).into_par_iter().find_first(|&i| {
        let x = p.position[i];
        let tol = p.radius[i];
        (0..3).any(|k| x[k] < lo[k] - tol - slack[k] || x[k] > hi[k] + tol + slack[k])
    });
    if let Some(i) = outside {
        return Err(StepFault(format!(
            "particle {i} left the domain at t = {t:.6e} s (position {:?}, domain {:?} to {:?}): close the box with walls or enlarge the domain",
            p.position[i].as_slice(),
            lo.as_slice(),
            hi.as_slice()
        )));
    }
    let (worst, where_) = super::diagnostics::max_overlap_fraction(state);
    if worst > state.max_overlap_fraction {
        return Err(StepFault(format!(
            "overlap {:.3} d at {where_} at t = {t:.6e} s exceeds the limit max_overlap = {} d: the contacts are too soft or the particles too fast for this Δt; stiffen the material, lower dt, or raise [dem] max_overlap",
            worst, state.max_overlap_fraction
        )));
    }
    Ok(())
}

//! The unbounded (ε = 1) terminal settling velocity of a sphere from a drag law alone: the speed
//! at which |D| balances the net weight (ρp − ρf) V g. Used to check drag laws against
//! docs/physics.md §4.1 and to pick time steps and Mach numbers before a run.

use super::drag::{DragInput, DragLaw};
use super::Vec3;
use std::f64::consts::PI;

/// Relative width of the final bisection bracket.
const TOLERANCE: f64 = 1e-12;

/// Terminal velocity along g (m/s): positive when the sphere sinks (ρp > ρf), negative when it
/// rises, 0 when neutrally buoyant. `g` is the magnitude of gravity. Solved by bracketing
/// (doubling) and bisection to a relative bracket of 1e-12, which needs only that |D| grows
/// with the speed. Returns NaN for inputs with no meaningful answer (non-finite, d ≤ 0, μ ≤ 0, or a
/// law whose drag never reaches the weight).
pub fn terminal_velocity(law: &dyn DragLaw, d: f64, rho_p: f64, rho_f: f64, mu: f64, g: f64) -> f64 {
    suspension_slip(law, d, rho_p, rho_f, mu, g, 1.0)
}

/// The slip velocity (fluid minus particle, along g: positive when the particles sink) of a
/// uniform suspension at void fraction `eps` whose weight the mean pressure gradient carries
/// (∇p = ρ_mix g, as at the bottom of a container or imposed on a periodic box): there the
/// drag balances the particle's weight less the mixture's pressure force, ε (ρp − ρf) V g
/// (model A, docs/physics.md §2). At ε = 1 it is the terminal velocity. Solved as
/// `terminal_velocity` is.
pub fn suspension_slip(law: &dyn DragLaw, d: f64, rho_p: f64, rho_f: f64, mu: f64, g: f64, eps: f64) -> f64 {
    let inputs_ok =
        [d, rho_p, rho_f, mu, g, eps].iter().all(|v| v.is_finite()) && d > 0.0 && mu > 0.0 && eps > 0.0 && eps <= 1.0;
    if !inputs_ok {
        return f64::NAN;
    }
    let weight = eps * (rho_p - rho_f) * PI * d * d * d / 6.0 * g;
    if weight == 0.0 {
        return 0.0;
    }
    let target = weight.abs();
    // The drag magnitude at speed u through the fluid at rest (ε = 1, slip along one axis).
    let drag = |u: f64| {
        law.drag(&DragInput {
            diameter: d,
            rho_f,
            mu,
            eps,
            slip: Vec3::new(0.0, 0.0, u),
        })
        .force
        .z
    };
    let mut lo = 0.0;
    let mut hi: f64 = 1e-3;
    let mut bracketed = false;
    for _ in 0..2100 {
        if !hi.is_finite() {
            break;
        }
        if drag(hi) >= target {
            bracketed = true;
            break;
        }
        lo = hi;
        hi *= 2.0;
    }
    if !bracketed {
        return f64::NAN;
    }
    for _ in 0..400 {
        let mid = 0.5 * (lo + hi);
        if drag(mid) >= target {
            hi = mid;
        } else {
            lo = mid;
        }
        if hi - lo <= TOLERANCE * hi {
            break;
        }
    }
    0.5 * (lo + hi) * weight.signum()
}

/// The void fraction of a homogeneous bed that the law fluidises at superficial velocity `u`:
/// the particles at rest carry their weight when the interstitial velocity u/ε is the
/// suspension slip at ε, so u = ε · `suspension_slip`(ε), solved for ε by bisection (ε · slip
/// grows with ε). Returns `eps_min` when u is below the bed's at `eps_min` (a packed bed) and 1
/// when u reaches the terminal velocity (the bed is carried away); NaN as `suspension_slip`.
#[allow(clippy::too_many_arguments)]
pub fn fluidised_void_fraction(
    law: &dyn DragLaw,
    d: f64,
    rho_p: f64,
    rho_f: f64,
    mu: f64,
    g: f64,
    u: f64,
    eps_min: f64,
) -> f64 {
    let superficial = |eps: f64| eps * suspension_slip(law, d, rho_p, rho_f, mu, g, eps);
    let (lo_u, hi_u) = (superficial(eps_min), superficial(1.0));
    if !(lo_u.is_finite() && hi_u.is_finite() && u.is_finite()) {
        return f64::NAN;
    }
    if u <= lo_u {
        return eps_min;
    }
    if u >= hi_u {
        return 1.0;
    }
    let (mut lo, mut hi) = (eps_min, 1.0);
    while hi - lo > TOLERANCE {
        let mid = 0.5 * (lo + hi);
        if superficial(mid) < u {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::coupling::drag::DiFelice;

    #[test]
    fn a_fluidised_bed_carries_its_weight_at_the_void_fraction_found() {
        let (d, rp, rf, mu, g) = (1e-3, 2500.0, 1000.0, 1e-3, 9.81);
        let law = DiFelice;
        for u in [0.02, 0.05, 0.1] {
            let eps = fluidised_void_fraction(&law, d, rp, rf, mu, g, u, 0.4);
            // At ε the drag of the interstitial flow u/ε balances ε (ρp − ρf) V g.
            let drag = law
                .drag(&DragInput {
                    diameter: d,
                    rho_f: rf,
                    mu,
                    eps,
                    slip: Vec3::new(0.0, 0.0, u / eps),
                })
                .force
                .z;
            let weight = eps * (rp - rf) * PI * d * d * d / 6.0 * g;
            assert!(
                (drag / weight - 1.0).abs() < 1e-9,
                "u = {u}: ε = {eps}, {drag} vs {weight}"
            );
        }
        // Below the packed bed's velocity the bed stays packed; at u_t it is carried away.
        assert_eq!(fluidised_void_fraction(&law, d, rp, rf, mu, g, 1e-5, 0.4), 0.4);
        let u_t = terminal_velocity(&law, d, rp, rf, mu, g);
        assert_eq!(fluidised_void_fraction(&law, d, rp, rf, mu, g, u_t, 0.4), 1.0);
    }
}

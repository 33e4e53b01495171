//! From the coefficient of restitution e to the damping of the Hertz contact.
//!
//! The damping force is −2√(5/6) β √(S_n m*) v_n with S_n = 2E*√(R*δ), so it grows like δ^¼.
//! Scaling the overlap by (m* v0²/k)^(2/5) turns the impact into
//!     x'' = −(x^{3/2} + α x^{1/4} x'),   x(0) = 0, x'(0) = 1,   α = −2√(5/6) β √(3/2),
//! which holds no impact speed: the rebound ratio depends on β alone (Tsuji et al. 1992).
//!
//! Two models:
//! - `Exact` (default): the normal force never pulls (non-cohesive spheres: the contact lets go
//!   when the force reaches zero, which also keeps the Coulomb limit μ|F_n| meaningful to the
//!   end of an impact). With that clamp the linear-spring β(e) = ln e/√(ln² e + π²) gives the
//!   wrong rebound (0.25 for e = 0.1), so β is found by integrating the scaled equation and
//!   inverting it by bisection, once per material pair: the user gets the e they set over
//!   0 < e ≤ 1.
//! - `Liggghts`: β(e) in closed form and tension allowed until δ = 0, as LIGGGHTS 3.8 does by
//!   default. In continuous time this pairing also rebounds at exactly e (the test below shows
//!   it, and an independent integrator agrees): the √(5/6) of Tsuji's form makes it so. The
//!   0.0987-for-0.1 that LIGGGHTS shows (docs/physics.md §3.4) is therefore its time discretisation,
//!   not the formula; our own discretisation error is measured by the impact tests.

/// β of the linear spring-dashpot (LIGGGHTS, EDEM).
pub fn liggghts_beta(e: f64) -> f64 {
    if e >= 1.0 {
        return 0.0;
    }
    let l = e.ln();
    l / (l * l + std::f64::consts::PI.powi(2)).sqrt()
}

/// The scaled damping α of β.
pub fn alpha_of_beta(beta: f64) -> f64 {
    -2.0 * (5.0f64 / 6.0).sqrt() * beta * 1.5f64.sqrt()
}

pub fn beta_of_alpha(alpha: f64) -> f64 {
    -alpha / (2.0 * (5.0f64 / 6.0).sqrt() * 1.5f64.sqrt())
}

/// Rebound ratio of the scaled damped Hertz impact, integrated with RK4.
/// `allow_tension`: whether the normal force may become attractive before δ returns to 0.
pub fn rebound_ratio(alpha: f64, allow_tension: bool) -> f64 {
    if alpha == 0.0 {
        return 1.0;
    }
    let accel = |x: f64, v: f64| -> f64 {
        if x <= 0.0 {
            return 0.0;
        }
        let f = x * x.sqrt() + alpha * x.sqrt().sqrt() * v;
        if allow_tension {
            -f
        } else {
            -f.max(0.0)
        }
    };
    // The undamped contact lasts 3.2 scaled units; a fine fixed step keeps the error ≪ 1e-5.
    // Near x = 0 the x^{1/4} term is not smooth, which is why the step is small rather than adaptive.
    let h = 5.0e-5;
    let (mut x, mut v) = (0.0f64, 1.0f64);
    let mut t = 0.0;
    loop {
        let (k1x, k1v) = (v, accel(x, v));
        let (k2x, k2v) = (v + 0.5 * h * k1v, accel(x + 0.5 * h * k1x, v + 0.5 * h * k1v));
        let (k3x, k3v) = (v + 0.5 * h * k2v, accel(x + 0.5 * h * k2x, v + 0.5 * h * k2v));
        let (k4x, k4v) = (v + h * k3v, accel(x + h * k3x, v + h * k3v));
        let xn = x + h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
        let vn = v + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        t += h;
        if xn <= 0.0 && t > h {
            // Linear interpolation of v at the crossing; v is nearly constant there.
            return -(v + (vn - v) * x / (x - xn).max(f64::MIN_POSITIVE));
        }
        if !allow_tension && vn < 0.0 {
            // Force has let go when it would turn attractive: the particle then leaves at vn.
            let f = xn * xn.sqrt() + alpha * xn.sqrt().sqrt() * vn;
            if f <= 0.0 {
                return -vn;
            }
        }
        x = xn;
        v = vn;
        if t > 1.0e4 {
            // Overdamped beyond any e of interest: the sphere creeps out with no speed.
            return 0.0;
        }
    }
}

/// β that makes the damped Hertz impact (no tension) rebound with ratio `e`, 0 < e ≤ 1.
pub fn exact_beta(e: f64) -> f64 {
    if e >= 1.0 {
        return 0.0;
    }
    // e(α) falls monotonically from 1 at α = 0; bracket, then bisect.
    let mut lo = 0.0;
    let mut hi = 1.0;
    while rebound_ratio(hi, false) > e {
        lo = hi;
        hi *= 2.0;
        if hi > 1.0e6 {
            break;
        }
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if rebound_ratio(mid, false) > e {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-9 * hi {
            break;
        }
    }
    beta_of_alpha(0.5 * (lo + hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn elastic_is_one() {
        assert_eq!(rebound_ratio(0.0, false), 1.0);
        assert_eq!(exact_beta(1.0), 0.0);
    }

    #[test]
    fn exact_beta_inverts_the_scaled_impact() {
        for &e in &[0.01, 0.05, 0.1, 0.3, 0.5, 0.7, 0.9, 0.95] {
            let b = exact_beta(e);
            let got = rebound_ratio(alpha_of_beta(b), false);
            assert!((got - e).abs() < 1e-6 * e.max(0.1), "e={e}: got {got}");
        }
    }

    #[test]
    fn liggghts_form_with_tension_rebounds_at_e_in_continuous_time() {
        for &e in &[0.01, 0.1, 0.3, 0.5, 0.9] {
            let r = rebound_ratio(alpha_of_beta(liggghts_beta(e)), true);
            assert!((r - e).abs() < 2e-5, "e={e}: {r}");
        }
    }

    #[test]
    fn linear_beta_with_clamp_is_not_exact() {
        // The reason the exact model needs its own β: clamped, the closed form rebounds too fast.
        let r = rebound_ratio(alpha_of_beta(liggghts_beta(0.1)), false);
        assert!(r > 0.2, "{r}");
    }
}

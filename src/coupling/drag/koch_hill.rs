//! Koch & Hill (2001), Annu. Rev. Fluid Mech. 33:619, from the lattice-Boltzmann simulations of
//! Hill, Koch & Ladd (2001), in the form CFD-DEM codes use (van Buijtenen et al. 2011, CES
//! 66:2368; CFDEM's KochHillDrag): with φ = 1 − ε and Re = ε ρ d |slip| / μ,
//!   β = 18 μ ε² φ / d² · (F0 + ½ F3 Re),  D = β V_p / φ · slip = 3π μ d ε² (F0 + ½ F3 Re) · slip
//!   F0 = (1 + 3√(φ/2) + (135/64) φ ln φ + 16.14 φ) / (1 + 0.681 φ − 8.48 φ² + 8.16 φ³),  φ < 0.4
//!   F0 = 10 φ / ε³,  φ ≥ 0.4
//!   F3 = 0.0673 + 0.212 φ + 0.0232 / ε⁵
//! The ½ turns Koch & Hill's Re, defined with the radius, into the diameter's. The slip is
//! interstitial (u − v); D is the model-A drag (the pressure-gradient part excluded). At ε → 1,
//! Re → 0: F0 → 1, D → 3π μ d slip (Stokes); φ ln φ → 0 is taken as its limit at φ = 0.

use super::{sanitise, DragInput, DragLaw, DragOutput};
use std::f64::consts::PI;

#[derive(Clone, Copy, Debug, Default)]
pub struct KochHill;

/// Below this solid fraction F0 is the dilute fit, above it the Carman-Kozeny-like 10 φ / ε³.
pub const KOCH_HILL_DENSE: f64 = 0.4;

/// F0 + ½ F3 Re above.
pub fn koch_hill_f(eps: f64, re: f64) -> f64 {
    let phi = 1.0 - eps;
    let f0 = if phi < KOCH_HILL_DENSE {
        let phi_ln_phi = if phi > 0.0 { phi * phi.ln() } else { 0.0 };
        (1.0 + 3.0 * (0.5 * phi).sqrt() + 135.0 / 64.0 * phi_ln_phi + 16.14 * phi)
            / (1.0 + 0.681 * phi - 8.48 * phi * phi + 8.16 * phi * phi * phi)
    } else {
        10.0 * phi / (eps * eps * eps)
    };
    let f3 = 0.0673 + 0.212 * phi + 0.0232 / eps.powi(5);
    f0 + 0.5 * f3 * re.max(0.0)
}

impl DragLaw for KochHill {
    fn name(&self) -> &'static str {
        "koch_hill"
    }

    fn drag(&self, q: &DragInput) -> DragOutput {
        let Some((d, rho, mu, eps, speed)) = sanitise(q) else {
            return DragOutput::zero();
        };
        let re = eps * rho * d * speed / mu;
        let beta = 3.0 * PI * mu * d * eps * eps * koch_hill_f(eps, re);
        DragOutput::from_coefficient(beta, q.slip)
    }
}

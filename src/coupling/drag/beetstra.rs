//! Beetstra, van der Hoef & Kuipers (2007), AIChE J. 53:489, for monodisperse arrays.
//!
//! Normalisation used here: D = 3π μ d ε F(φ, Re) · slip with φ = 1 − ε, the slip interstitial
//! (u − v) and Re = ε ρ d |slip| / μ (based on the superficial slip ε|u − v|), i.e. F is the
//! drag normalised by the Stokes drag at the superficial velocity, 3π μ d ε|u − v| (the same as
//! OpenFOAM's `Beetstra` CdRe = 24 ε F). D is the model-A drag (pressure-gradient part excluded).
//!   F = 10φ/ε² + ε²(1 + 1.5√φ)
//!     + 0.413 Re / (24 ε²) · [1/ε + 3εφ + 8.4 Re^−0.343] / [1 + 10^(3φ) Re^−(1+4φ)/2]
//! At ε → 1, Re → 0: F → 1, D → 3π μ d slip (Stokes).

use super::{sanitise, DragInput, DragLaw, DragOutput};
use std::f64::consts::PI;

#[derive(Clone, Copy, Debug, Default)]
pub struct Beetstra;

/// The normalised drag F(φ, Re) above.
pub fn beetstra_f(eps: f64, re: f64) -> f64 {
    let phi = 1.0 - eps;
    let f0 = 10.0 * phi / (eps * eps) + eps * eps * (1.0 + 1.5 * phi.sqrt());
    let re = re.max(0.0);
    // The inertial term multiplied through by Re^((1+4φ)/2) so that it is finite (zero) at
    // Re = 0 instead of 0·∞.
    let p = 0.5 * (1.0 + 4.0 * phi);
    let rp = re.powf(p);
    let num = (1.0 / eps + 3.0 * eps * phi) * re + 8.4 * re.powf(0.657);
    let den = rp + 10f64.powf(3.0 * phi);
    let f1 = 0.413 / (24.0 * eps * eps) * num * rp / den;
    f0 + f1
}

impl DragLaw for Beetstra {
    fn name(&self) -> &'static str {
        "beetstra"
    }

    fn drag(&self, q: &DragInput) -> DragOutput {
        let Some((d, rho, mu, eps, speed)) = sanitise(q) else {
            return DragOutput::zero();
        };
        let re = eps * rho * d * speed / mu;
        let beta = 3.0 * PI * mu * d * eps * beetstra_f(eps, re);
        DragOutput::from_coefficient(beta, q.slip)
    }
}

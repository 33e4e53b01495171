//! Rong, Dong & Yu (2013), Chem. Eng. Sci. 99:44, from lattice-Boltzmann flow through packed
//! beds of uniform spheres (ε 0.37–0.9, Re up to 1000): Di Felice's form with an exponent that
//! depends on the void fraction as well as on Re = ε ρ d |slip| / μ,
//!   D = ½ C_D ρ (π d²/4) ε² |slip| slip · ε^−χ,  C_D = (0.63 + 4.8/√Re)²
//!   χ = 2.65 (ε + 1) − (5.3 − 3.5 ε) ε² exp(−(1.5 − log10 Re)² / 2)
//! the slip interstitial (u − v). At Re → 0, χ → 2.65 (ε + 1); at ε = 1 the drag is Di Felice's
//! single sphere (0.96 × Stokes as Re → 0, see di_felice.rs).

use super::di_felice::voidage_beta;
use super::{sanitise, DragInput, DragLaw, DragOutput};

#[derive(Clone, Copy, Debug, Default)]
pub struct Rong;

/// χ(ε, Re) above; its Re → 0 limit (log10 Re → −∞) is 2.65 (ε + 1).
pub fn rong_chi(eps: f64, re: f64) -> f64 {
    let dense = 2.65 * (eps + 1.0);
    if re > 0.0 && re.is_finite() {
        let l = 1.5 - re.log10();
        dense - (5.3 - 3.5 * eps) * eps * eps * (-0.5 * l * l).exp()
    } else {
        dense
    }
}

impl DragLaw for Rong {
    fn name(&self) -> &'static str {
        "rong"
    }

    fn drag(&self, q: &DragInput) -> DragOutput {
        let Some((d, rho, mu, eps, speed)) = sanitise(q) else {
            return DragOutput::zero();
        };
        let re = rho * d * eps * speed / mu;
        DragOutput::from_coefficient(voidage_beta(d, mu, eps, re, rong_chi(eps, re)), q.slip)
    }
}

//! Di Felice (1994), docs/physics.md eqs. (5)–(8), with Re = ρ d ε |u − v| / μ (eq. 8).
//!
//! D = ε f_d = ½ C_D ρ (π d²/4) ε^(2−χ) |slip| slip, so the net power of ε is 2 − χ.
//! C_D = (0.63 + 4.8/√Re)² does not tend to 24/Re as Re → 0: C_D·Re → 4.8² = 23.04, so at ε = 1
//! the drag tends to 0.96 × Stokes (3πμ d slip), and approaches it only slowly (the cross term
//! 2·0.63·4.8·√Re).

use super::{sanitise, DragInput, DragLaw, DragOutput};

#[derive(Clone, Copy, Debug, Default)]
pub struct DiFelice;

/// χ(Re) of eq. (7); its Re → 0 limit (log10 Re → −∞) is 3.7.
pub fn di_felice_chi(re: f64) -> f64 {
    if re > 0.0 && re.is_finite() {
        let l = 1.5 - re.log10();
        3.7 - 0.65 * (-0.5 * l * l).exp()
    } else {
        3.7
    }
}

impl DragLaw for DiFelice {
    fn name(&self) -> &'static str {
        "di_felice"
    }

    fn drag(&self, q: &DragInput) -> DragOutput {
        let Some((d, rho, mu, eps, speed)) = sanitise(q) else {
            return DragOutput::zero();
        };
        let re = rho * d * eps * speed / mu;
        DragOutput::from_coefficient(voidage_beta(d, mu, eps, re, di_felice_chi(re)), q.slip)
    }
}

/// β of a law of Di Felice's form, D = ½ C_D ρ (π d²/4) ε^(2−χ) |slip| slip with
/// C_D = (0.63 + 4.8/√Re)², for the exponent `chi` (Di Felice's, or Rong's).
/// C_D = (0.63√Re + 4.8)²/Re is rewritten so that β stays finite at Re = 0 (a particle at rest
/// relative to the fluid still has a finite β).
pub(super) fn voidage_beta(d: f64, mu: f64, eps: f64, re: f64, chi: f64) -> f64 {
    let a = 0.63 * re.sqrt() + 4.8;
    std::f64::consts::PI * d * mu / 8.0 * a * a * eps.powf(1.0 - chi)
}

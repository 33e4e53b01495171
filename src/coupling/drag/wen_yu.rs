//! Wen & Yu (1966), Chem. Eng. Prog. Symp. Ser. 62:100, on its own: the dilute branch of
//! Gidaspow used at every void fraction, as fluidised-bed studies use it for ε well below 0.8.
//!   β_gas = ¾ C_D ε (1−ε) ρ |slip| / d · ε^−2.65,  C_D Schiller-Naumann at Re = ε ρ d |slip| / μ
//! and per particle D = β_gas V_p / (1−ε) · slip, the slip interstitial (u − v). The 1/(1−ε) is
//! cancelled analytically (never divided), so ε = 1 is safe: there D is the Schiller-Naumann drag.

use super::schiller_naumann::schiller_naumann_cd_re;
use super::{sanitise, DragInput, DragLaw, DragOutput};
use std::f64::consts::PI;

#[derive(Clone, Copy, Debug, Default)]
pub struct WenYu;

/// β_gas / (1 − ε) of Wen & Yu, N s/m⁴: ¾ C_D ε ρ |slip| / d · ε^−2.65 with C_D |slip| written
/// as C_D Re · μ/(ε ρ d), so that it stays finite at zero slip.
pub fn wen_yu_beta_over_solid(d: f64, mu: f64, eps: f64, re: f64) -> f64 {
    0.75 * schiller_naumann_cd_re(re) * mu / (d * d) * eps.powf(-2.65)
}

impl DragLaw for WenYu {
    fn name(&self) -> &'static str {
        "wen_yu"
    }

    fn drag(&self, q: &DragInput) -> DragOutput {
        let Some((d, rho, mu, eps, speed)) = sanitise(q) else {
            return DragOutput::zero();
        };
        let vp = PI * d * d * d / 6.0;
        let re = eps * rho * d * speed / mu;
        DragOutput::from_coefficient(vp * wen_yu_beta_over_solid(d, mu, eps, re), q.slip)
    }
}

//! Gidaspow (1994): Ergun (1952) for ε ≤ 0.8, Wen & Yu (1966) above, as the volumetric
//! interphase coefficient β_gas (N s/m⁴):
//!   Ergun:   β_gas = 150 (1−ε)² μ / (ε d²) + 1.75 (1−ε) ρ |slip| / d
//!   Wen-Yu:  β_gas = ¾ C_D ε (1−ε) ρ |slip| / d · ε^−2.65,  C_D Schiller-Naumann at Re = ε ρ d |slip|/μ
//! and per particle D = β_gas V_p / (1−ε) · slip. The slip is interstitial (u − v): in a fixed bed
//! at superficial velocity U it is U/ε, which is how the Ergun branch reproduces Ergun's ΔP/L.
//! The 1/(1−ε) is cancelled analytically (never divided), so ε = 1 is safe (Wen-Yu branch).

use super::wen_yu::wen_yu_beta_over_solid;
use super::{sanitise, DragInput, DragLaw, DragOutput};
use std::f64::consts::PI;

#[derive(Clone, Copy, Debug, Default)]
pub struct Gidaspow;

/// The switch between Ergun and Wen-Yu.
pub const GIDASPOW_EPS_SWITCH: f64 = 0.8;

impl DragLaw for Gidaspow {
    fn name(&self) -> &'static str {
        "gidaspow"
    }

    fn drag(&self, q: &DragInput) -> DragOutput {
        let Some((d, rho, mu, eps, speed)) = sanitise(q) else {
            return DragOutput::zero();
        };
        let vp = PI * d * d * d / 6.0;
        // β_gas / (1 − ε), per branch.
        let beta_over_solid = if eps <= GIDASPOW_EPS_SWITCH {
            150.0 * (1.0 - eps) * mu / (eps * d * d) + 1.75 * rho * speed / d
        } else {
            let re = eps * rho * d * speed / mu;
            wen_yu_beta_over_solid(d, mu, eps, re)
        };
        DragOutput::from_coefficient(vp * beta_over_solid, q.slip)
    }
}

//! A packed and fluidised bed's figures against the correlations (docs/beds.md): the fixed
//! bed's ΔP(U) against Ergun (1952) with L = bed_height and ε = bed_void_fraction of the same
//! step, the fluidised plateau against the buoyant weight per area, and the minimum
//! fluidisation velocity from the measured curve against Ergun's at the measured ε_mf, with
//! Wen & Yu (1966) beside it. One function, so that the test and VALIDATION.md give the same
//! numbers.
//!
//! Which steps are which is decided by the velocity, not by the pressure drop (that would make
//! the plateau hold by construction): on the defluidisation curve (the steps from the highest
//! velocity on), steps at or below 0.7 U_mf(Wen-Yu) are the fixed bed, steps at or above
//! 2 U_mf(Wen-Yu) the fluidised plateau; those between are reported but not used.

use super::step_figures::StepFigures;
use serde::Serialize;

/// Fixed-bed steps: at or below this share of the Wen-Yu U_mf.
pub const FIXED_BELOW: f64 = 0.7;
/// Fluidised steps: at or above this multiple of the Wen-Yu U_mf.
pub const FLUIDISED_ABOVE: f64 = 2.0;

/// The liquid and the (monodisperse or Sauter-mean) particles of a bed.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct BedProperties {
    pub diameter: f64,
    pub particle_density: f64,
    pub fluid_density: f64,
    pub viscosity: f64,
    pub gravity: f64,
}

impl BedProperties {
    /// 1 mm glass spheres (2500 kg/m³) in water (1000 kg/m³, 1 mPa s) under 9.81 m/s²: the
    /// shipped bed cases' particles and liquid.
    pub const GLASS_IN_WATER: BedProperties = BedProperties {
        diameter: 1e-3,
        particle_density: 2500.0,
        fluid_density: 1000.0,
        viscosity: 1e-3,
        gravity: 9.81,
    };
}

/// Ergun's coefficients (a, b) of ΔP/L = a U + b U²: 150 μ (1−ε)²/(ε³ d²) and 1.75 ρ (1−ε)/(ε³ d).
fn ergun_coefficients(eps: f64, p: &BedProperties) -> (f64, f64) {
    let (phi, e3, d) = (1.0 - eps, eps.powi(3), p.diameter);
    (
        150.0 * p.viscosity * phi * phi / (e3 * d * d),
        1.75 * p.fluid_density * phi / (e3 * d),
    )
}

/// Ergun's pressure gradient ΔP/L (Pa/m) at superficial velocity `u` and void fraction `eps`.
pub fn ergun_gradient(u: f64, eps: f64, p: &BedProperties) -> f64 {
    let (a, b) = ergun_coefficients(eps, p);
    a * u + b * u * u
}

/// The positive U with a U + b U² = g (the stable form of the quadratic's root).
fn ergun_velocity(a: f64, b: f64, g: f64) -> f64 {
    2.0 * g / (a + (a * a + 4.0 * b * g).sqrt())
}

/// Ergun's minimum fluidisation velocity at ε_mf: ΔP/L = (1 − ε)(ρp − ρf) g.
pub fn ergun_umf(eps: f64, p: &BedProperties) -> f64 {
    let (a, b) = ergun_coefficients(eps, p);
    ergun_velocity(a, b, (1.0 - eps) * (p.particle_density - p.fluid_density) * p.gravity)
}

/// Archimedes number d³ ρf (ρp − ρf) g / μ².
pub fn archimedes(p: &BedProperties) -> f64 {
    p.diameter.powi(3) * p.fluid_density * (p.particle_density - p.fluid_density) * p.gravity
        / (p.viscosity * p.viscosity)
}

/// Wen & Yu: Re_mf = √(33.7² + 0.0408 Ar) − 33.7, U_mf = Re_mf μ / (ρf d).
pub fn wen_yu_umf(p: &BedProperties) -> f64 {
    let re = (33.7f64 * 33.7 + 0.0408 * archimedes(p)).sqrt() - 33.7;
    re * p.viscosity / (p.fluid_density * p.diameter)
}

/// One fixed-bed step against Ergun.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct FixedBedPoint {
    pub inlet_velocity: f64,
    pub pressure_drop: f64,
    /// Ergun's ΔP/L at the step's U and ε, times its bed height.
    pub ergun: f64,
    /// pressure_drop / ergun − 1.
    pub deviation: f64,
}

/// One fluidised step against the buoyant weight per area.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PlateauPoint {
    pub inlet_velocity: f64,
    pub pressure_drop: f64,
    pub buoyant_weight: f64,
    pub deviation: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BedEvaluation {
    pub fixed_bed: Vec<FixedBedPoint>,
    /// The largest |deviation| of the fixed-bed steps.
    pub fixed_bed_max_deviation: f64,
    /// s of the fixed-bed fit ΔP = s · Ergun (least squares).
    pub fixed_bed_fit: f64,
    pub plateau: Vec<PlateauPoint>,
    /// Mean pressure drop of the fluidised steps, Pa, and its mean buoyant weight per area.
    pub plateau_pressure_drop: f64,
    pub buoyant_weight: f64,
    /// plateau_pressure_drop / buoyant_weight − 1.
    pub plateau_deviation: f64,
    /// ε and bed height of the fixed step nearest U_mf (the loosest packed bed).
    pub void_fraction_mf: f64,
    pub bed_height_mf: f64,
    /// Where the fixed-bed fit meets the plateau, m/s.
    pub umf_measured: f64,
    /// Ergun at ε_mf (its gradient equal to the buoyant weight per bed volume), m/s.
    pub umf_ergun: f64,
    /// umf_measured / umf_ergun − 1.
    pub umf_deviation: f64,
    pub umf_wen_yu: f64,
}

/// The evaluation of a sweep's steps, or None when the defluidisation curve lacks fixed-bed or
/// fluidised steps.
pub fn evaluate(steps: &[StepFigures], p: &BedProperties) -> Option<BedEvaluation> {
    let steps: Vec<&StepFigures> = steps.iter().filter(|s| s.samples > 0).collect();
    let top = steps.iter().map(|s| s.inlet_velocity).fold(f64::NEG_INFINITY, f64::max);
    let first_top = steps.iter().position(|s| s.inlet_velocity == top)?;
    let down = &steps[first_top..];
    let u_wy = wen_yu_umf(p);
    let fixed: Vec<&StepFigures> = down
        .iter()
        .copied()
        .filter(|s| s.inlet_velocity > 0.0 && s.inlet_velocity <= FIXED_BELOW * u_wy)
        .collect();
    let fluidised: Vec<&StepFigures> = down
        .iter()
        .copied()
        .filter(|s| s.inlet_velocity >= FLUIDISED_ABOVE * u_wy)
        .collect();
    if fixed.is_empty() || fluidised.is_empty() {
        return None;
    }
    let fixed_bed: Vec<FixedBedPoint> = fixed
        .iter()
        .map(|s| {
            let ergun = ergun_gradient(s.inlet_velocity, s.bed_void_fraction, p) * s.bed_height;
            FixedBedPoint {
                inlet_velocity: s.inlet_velocity,
                pressure_drop: s.pressure_drop,
                ergun,
                deviation: s.pressure_drop / ergun - 1.0,
            }
        })
        .collect();
    let fit = fixed_bed.iter().map(|f| f.pressure_drop * f.ergun).sum::<f64>()
        / fixed_bed.iter().map(|f| f.ergun * f.ergun).sum::<f64>();
    let plateau: Vec<PlateauPoint> = fluidised
        .iter()
        .map(|s| PlateauPoint {
            inlet_velocity: s.inlet_velocity,
            pressure_drop: s.pressure_drop,
            buoyant_weight: s.buoyant_weight,
            deviation: s.pressure_drop / s.buoyant_weight - 1.0,
        })
        .collect();
    let mean = |f: fn(&PlateauPoint) -> f64| plateau.iter().map(f).sum::<f64>() / plateau.len() as f64;
    let (plateau_dp, weight) = (mean(|q| q.pressure_drop), mean(|q| q.buoyant_weight));
    let mf = fixed
        .iter()
        .max_by(|a, b| a.inlet_velocity.total_cmp(&b.inlet_velocity))
        .expect("not empty");
    let (eps_mf, l_mf) = (mf.bed_void_fraction, mf.bed_height);
    let (a, b) = ergun_coefficients(eps_mf, p);
    let umf_measured = ergun_velocity(fit * a * l_mf, fit * b * l_mf, plateau_dp);
    let umf_ergun = ergun_velocity(a * l_mf, b * l_mf, mf.buoyant_weight);
    Some(BedEvaluation {
        fixed_bed_max_deviation: fixed_bed.iter().map(|f| f.deviation.abs()).fold(0.0, f64::max),
        fixed_bed,
        fixed_bed_fit: fit,
        plateau,
        plateau_pressure_drop: plateau_dp,
        buoyant_weight: weight,
        plateau_deviation: plateau_dp / weight - 1.0,
        void_fraction_mf: eps_mf,
        bed_height_mf: l_mf,
        umf_measured,
        umf_ergun,
        umf_deviation: umf_measured / umf_ergun - 1.0,
        umf_wen_yu: u_wy,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const GLASS_IN_WATER: BedProperties = BedProperties::GLASS_IN_WATER;

    #[test]
    fn the_correlations_give_the_figures_of_the_case_notes() {
        let p = GLASS_IN_WATER;
        // Ar = 1e-9 · 1000 · 1500 · 9.81 / 1e-6 = 1.4715e4; Wen-Yu ≈ 8.0 mm/s (cases.md).
        assert!((archimedes(&p) - 14715.0).abs() < 1e-9);
        assert!((wen_yu_umf(&p) - 7.97e-3).abs() < 0.01e-3, "{}", wen_yu_umf(&p));
        // Ergun at ε = 0.4, U = 3 mm/s: 150 · 1e-3 · 0.36 · 3e-3 / (0.064 · 1e-6)
        // + 1.75 · 1000 · 0.6 · 9e-6 / (0.064 · 1e-3) = 2531.25 + 147.66 Pa/m.
        assert!((ergun_gradient(3e-3, 0.4, &p) - (2531.25 + 147.656_25)).abs() < 1e-9);
        // U_mf solves Ergun = (1 − ε)(ρp − ρf) g.
        let u = ergun_umf(0.42, &p);
        assert!((ergun_gradient(u, 0.42, &p) - 0.58 * 1500.0 * 9.81).abs() < 1e-9);
    }

    /// A synthetic sweep: fixed-bed steps on Ergun × `s`, a plateau at the buoyant weight × `w`.
    fn sweep(s: f64, w: f64) -> Vec<StepFigures> {
        let p = GLASS_IN_WATER;
        let (eps, l, weight) = (0.42, 0.012, 0.58 * 0.012 * 1500.0 * 9.81);
        let step = |u: f64| {
            let fixed = s * ergun_gradient(u, eps, &p) * l;
            StepFigures {
                inlet_velocity: u,
                pressure_drop: if u >= 0.016 { w * weight } else { fixed.min(weight) },
                bed_height: l,
                bed_void_fraction: eps,
                buoyant_weight: weight,
                samples: 10,
                ..Default::default()
            }
        };
        [0.0, 0.015, 0.03, 0.025, 0.02, 0.01, 0.005, 0.0035, 0.002]
            .into_iter()
            .map(step)
            .collect()
    }

    #[test]
    fn a_bed_that_follows_ergun_and_its_weight_evaluates_to_zero_deviations() {
        let e = evaluate(&sweep(1.0, 1.0), &GLASS_IN_WATER).unwrap();
        // Fixed: 5, 3.5, 2 mm/s (≤ 0.7 · 7.97); fluidised: 30, 25, 20 (≥ 2 · 7.97), not the 15 before the top.
        assert_eq!(e.fixed_bed.len(), 3);
        assert_eq!(e.plateau.len(), 3);
        assert!(e.fixed_bed_max_deviation < 1e-12 && e.plateau_deviation.abs() < 1e-12);
        assert!(e.umf_deviation.abs() < 1e-12);
        assert!((e.umf_ergun - ergun_umf(0.42, &GLASS_IN_WATER)).abs() < 1e-12);
    }

    #[test]
    fn a_bed_with_more_drag_fluidises_earlier_by_its_fit() {
        // 10 % more fixed-bed drag, plateau 1 % low: the fit says 1.1, U_mf falls.
        let e = evaluate(&sweep(1.1, 0.99), &GLASS_IN_WATER).unwrap();
        assert!((e.fixed_bed_fit - 1.1).abs() < 1e-12);
        assert!((e.fixed_bed_max_deviation - 0.1).abs() < 1e-12);
        assert!((e.plateau_deviation + 0.01).abs() < 1e-12);
        assert!(e.umf_measured < e.umf_ergun);
        assert!(evaluate(&sweep(1.0, 1.0)[..3], &GLASS_IN_WATER).is_none());
    }
}

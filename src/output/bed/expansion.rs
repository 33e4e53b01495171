//! A fluidised bed's expansion against Richardson & Zaki (1954) with their wall term
//! (docs/beds.md): U = u_i εⁿ with u_i = u_t 10^(−d/D), u_t the single sphere's terminal
//! velocity by Schiller-Naumann and n their exponent at Re_t and d/D. Each fluidised step's
//! measured bed void fraction is compared with the ε this gives at the step's velocity, and its
//! pressure drop with the buoyant weight per area. The reference is the correlation, not the
//! case's drag law, so that the comparison does not hold by construction.
//!
//! The fluidised steps are chosen by velocity, as in `ergun.rs`: U ≥ 2 U_mf(Wen-Yu).

use super::ergun::{wen_yu_umf, BedProperties, FLUIDISED_ABOVE};
use super::step_figures::StepFigures;
use serde::Serialize;

/// Schiller & Naumann's drag coefficient, 24/Re (1 + 0.15 Re^0.687), 0.44 above Re = 1000.
fn schiller_naumann_cd(re: f64) -> f64 {
    if re > 1000.0 {
        0.44
    } else {
        24.0 / re * (1.0 + 0.15 * re.powf(0.687))
    }
}

/// The terminal velocity of one sphere in unbounded liquid by Schiller-Naumann: the Re at which
/// Cd Re² = 4/3 Ar (weight less buoyancy equal to the drag), found by bisection in log Re, where
/// Cd Re² grows monotonically.
pub fn schiller_naumann_terminal_velocity(p: &BedProperties) -> f64 {
    let target = 4.0 / 3.0 * super::ergun::archimedes(p);
    let f = |re: f64| schiller_naumann_cd(re) * re * re - target;
    let (mut lo, mut hi) = (1e-12f64.ln(), 1e8f64.ln());
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid.exp()) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    (0.5 * (lo + hi)).exp() * p.viscosity / (p.fluid_density * p.diameter)
}

/// Richardson & Zaki's exponent n at the terminal Reynolds number and d/D, in their five ranges.
pub fn richardson_zaki_exponent(re_t: f64, d_over_column: f64) -> f64 {
    let r = d_over_column;
    if re_t < 0.2 {
        4.65 + 19.5 * r
    } else if re_t < 1.0 {
        (4.35 + 17.5 * r) * re_t.powf(-0.03)
    } else if re_t < 200.0 {
        (4.45 + 18.0 * r) * re_t.powf(-0.1)
    } else if re_t < 500.0 {
        4.45 * re_t.powf(-0.1)
    } else {
        2.39
    }
}

/// The hydraulic diameter 4A/perimeter of a rectangular cross-section a × b: D of the wall term
/// (the side of a square column).
pub fn hydraulic_diameter(a: f64, b: f64) -> f64 {
    2.0 * a * b / (a + b)
}

/// Richardson-Zaki for one bed in one column.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RichardsonZaki {
    pub terminal_velocity: f64,
    pub terminal_reynolds: f64,
    /// D: the column's hydraulic diameter (the side of a square column).
    pub column_diameter: f64,
    pub exponent: f64,
    /// u_i = u_t 10^(−d/D).
    pub intercept_velocity: f64,
}

impl RichardsonZaki {
    pub fn new(p: &BedProperties, column_diameter: f64) -> Self {
        let u_t = schiller_naumann_terminal_velocity(p);
        let re_t = p.fluid_density * u_t * p.diameter / p.viscosity;
        let r = p.diameter / column_diameter;
        RichardsonZaki {
            terminal_velocity: u_t,
            terminal_reynolds: re_t,
            column_diameter,
            exponent: richardson_zaki_exponent(re_t, r),
            intercept_velocity: u_t * 10f64.powf(-r),
        }
    }

    /// The void fraction of a bed fluidised at superficial velocity `u`: (U/u_i)^(1/n).
    pub fn void_fraction(&self, u: f64) -> f64 {
        (u / self.intercept_velocity).powf(1.0 / self.exponent)
    }

    /// The superficial velocity at void fraction `eps`: u_i εⁿ.
    pub fn velocity(&self, eps: f64) -> f64 {
        self.intercept_velocity * eps.powf(self.exponent)
    }
}

/// One fluidised step against Richardson-Zaki and the buoyant weight.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ExpansionPoint {
    pub inlet_velocity: f64,
    pub bed_void_fraction: f64,
    pub bed_height: f64,
    /// Richardson-Zaki's ε at the step's velocity.
    pub richardson_zaki: f64,
    /// bed_void_fraction / richardson_zaki − 1.
    pub void_fraction_deviation: f64,
    pub pressure_drop: f64,
    pub buoyant_weight: f64,
    /// pressure_drop / buoyant_weight − 1.
    pub pressure_deviation: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ExpansionEvaluation {
    pub correlation: RichardsonZaki,
    pub points: Vec<ExpansionPoint>,
    /// The largest |void_fraction_deviation| and |pressure_deviation| of the points.
    pub void_fraction_max_deviation: f64,
    pub pressure_max_deviation: f64,
    pub umf_wen_yu: f64,
}

/// The expansion evaluation of a sweep's fluidised steps (U ≥ 2 U_mf by Wen-Yu, with samples),
/// or None when there are none. `column_diameter` is D of the wall term.
pub fn evaluate_expansion(
    steps: &[StepFigures],
    p: &BedProperties,
    column_diameter: f64,
) -> Option<ExpansionEvaluation> {
    let u_wy = wen_yu_umf(p);
    let rz = RichardsonZaki::new(p, column_diameter);
    let points: Vec<ExpansionPoint> = steps
        .iter()
        .filter(|s| s.samples > 0 && s.inlet_velocity >= FLUIDISED_ABOVE * u_wy)
        .map(|s| {
            let eps_rz = rz.void_fraction(s.inlet_velocity);
            ExpansionPoint {
                inlet_velocity: s.inlet_velocity,
                bed_void_fraction: s.bed_void_fraction,
                bed_height: s.bed_height,
                richardson_zaki: eps_rz,
                void_fraction_deviation: s.bed_void_fraction / eps_rz - 1.0,
                pressure_drop: s.pressure_drop,
                buoyant_weight: s.buoyant_weight,
                pressure_deviation: s.pressure_drop / s.buoyant_weight - 1.0,
            }
        })
        .collect();
    if points.is_empty() {
        return None;
    }
    let largest = |f: fn(&ExpansionPoint) -> f64| points.iter().map(|q| f(q).abs()).fold(0.0, f64::max);
    Some(ExpansionEvaluation {
        correlation: rz,
        void_fraction_max_deviation: largest(|q| q.void_fraction_deviation),
        pressure_max_deviation: largest(|q| q.pressure_deviation),
        points,
        umf_wen_yu: u_wy,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const GLASS_IN_WATER: BedProperties = BedProperties::GLASS_IN_WATER;

    #[test]
    fn the_correlation_gives_the_figures_of_the_case_notes() {
        // The fluidised-bed case: u_t ≈ 0.146 m/s, Re_t ≈ 146, D = 30 mm, n ≈ 3.07, u_i ≈ 0.135 m/s.
        let rz = RichardsonZaki::new(&GLASS_IN_WATER, 0.03);
        assert!((rz.terminal_velocity - 0.146).abs() < 0.5e-3, "{rz:?}");
        assert!((rz.terminal_reynolds - 146.0).abs() < 0.5, "{rz:?}");
        assert!((rz.exponent - 3.07).abs() < 0.005, "{rz:?}");
        assert!((rz.intercept_velocity - 0.135).abs() < 0.5e-3, "{rz:?}");
        // At u_t, Cd Re² is 4/3 Ar to the bisection's round-off.
        let re = rz.terminal_reynolds;
        let ar = super::super::ergun::archimedes(&GLASS_IN_WATER);
        assert!((schiller_naumann_cd(re) * re * re / (4.0 / 3.0 * ar) - 1.0).abs() < 1e-12);
        // ε(U) and U(ε) are each other's inverse.
        for eps in [0.5, 0.7, 0.9] {
            assert!((rz.void_fraction(rz.velocity(eps)) - eps).abs() < 1e-14);
        }
    }

    #[test]
    fn a_square_column_s_hydraulic_diameter_is_its_side() {
        assert_eq!(hydraulic_diameter(0.03, 0.03), 0.03);
        // 4 · 2e-4 / 0.06 for a 10 × 20 mm column.
        assert!((hydraulic_diameter(0.01, 0.02) - 0.8e-3 / 0.06).abs() < 1e-15);
    }

    #[test]
    fn the_exponent_follows_richardson_and_zaki_in_each_range() {
        // Creeping flow: 4.65 + 19.5 d/D; the turbulent limit 2.39; continuous at Re_t = 1 and 0.2
        // within the table's own rounding (a few per cent).
        assert!((richardson_zaki_exponent(0.01, 0.0) - 4.65).abs() < 1e-12);
        assert!((richardson_zaki_exponent(0.01, 0.1) - 6.6).abs() < 1e-12);
        assert!((richardson_zaki_exponent(1000.0, 0.1) - 2.39).abs() < 1e-12);
        assert!((richardson_zaki_exponent(100.0, 0.0) - 4.45 * 100f64.powf(-0.1)).abs() < 1e-12);
        let (below, above) = (richardson_zaki_exponent(0.999, 0.0), richardson_zaki_exponent(1.0, 0.0));
        assert!((below / above - 1.0).abs() < 0.03, "{below} {above}");
    }

    #[test]
    fn a_bed_on_the_correlation_evaluates_to_zero_deviations() {
        let p = GLASS_IN_WATER;
        let rz = RichardsonZaki::new(&p, 0.03);
        let step = |u: f64, eps: f64, dp: f64| StepFigures {
            inlet_velocity: u,
            bed_void_fraction: eps,
            pressure_drop: dp,
            buoyant_weight: 100.0,
            bed_height: 0.02,
            samples: 5,
            ..Default::default()
        };
        // At rest and at 12 mm/s (below 2 U_mf = 15.9 mm/s) the steps are not fluidised ones.
        let steps = vec![
            step(0.0, 0.42, 0.0),
            step(0.012, 0.45, 90.0),
            step(0.02, rz.void_fraction(0.02), 100.0),
            step(0.05, rz.void_fraction(0.05) * 1.03, 98.0),
        ];
        let e = evaluate_expansion(&steps, &p, 0.03).unwrap();
        assert_eq!(e.points.len(), 2);
        assert!(e.points[0].void_fraction_deviation.abs() < 1e-14);
        assert!((e.void_fraction_max_deviation - 0.03).abs() < 1e-12);
        assert!((e.pressure_max_deviation - 0.02).abs() < 1e-12);
        assert!(evaluate_expansion(&steps[..2], &p, 0.03).is_none());
    }
}

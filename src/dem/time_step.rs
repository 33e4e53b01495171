//! Time-step physics: the Rayleigh time that bounds the explicit DEM step, and the textbook
//! elastic Hertz impact (contact duration, maximum overlap) used to judge whether a step resolves
//! a contact. Pure functions of SI quantities (docs/physics.md §3).

use std::f64::consts::PI;

/// A fixed Δt above this fraction of the smallest Rayleigh time is refused: beyond it the
/// explicit integration of the stiffest Hertz contact is no longer reliably stable.
pub const DT_STABILITY_FRACTION: f64 = 0.5;

/// A Δt above this fraction of the smallest Rayleigh time is accepted with a warning: it is
/// stable but the Rayleigh wave is poorly resolved (common practice is ≤ 0.2).
pub const DT_WARN_FRACTION: f64 = 0.3;

/// Default `dt_fraction` for `dt = "auto"`.
pub const DT_AUTO_FRACTION: f64 = 0.2;

/// Shear modulus G = E / (2 (1 + ν)), Pa.
pub fn shear_modulus(youngs_modulus: f64, poisson_ratio: f64) -> f64 {
    youngs_modulus / (2.0 * (1.0 + poisson_ratio))
}

/// Rayleigh time T_R = π R √(ρ/G) / (0.1631 ν + 0.8766), s: the time a Rayleigh surface wave
/// takes to cross the sphere. `radius` in m, `density` in kg/m³, `youngs_modulus` in Pa.
pub fn rayleigh_time(radius: f64, density: f64, youngs_modulus: f64, poisson_ratio: f64) -> f64 {
    let g = shear_modulus(youngs_modulus, poisson_ratio);
    PI * radius * (density / g).sqrt() / (0.1631 * poisson_ratio + 0.8766)
}

/// Duration of an elastic Hertz impact at normal speed `v`:
/// t_c = 2.868 (m*² / (R* E*² v))^(1/5), s.
pub fn hertz_contact_duration(m_eff: f64, r_eff: f64, e_eff: f64, v: f64) -> f64 {
    2.868 * (m_eff * m_eff / (r_eff * e_eff * e_eff * v)).powf(0.2)
}

/// Maximum overlap of an elastic Hertz impact at normal speed `v`:
/// δ_max = (15 m* v² / (16 E* √R*))^(2/5), m.
pub fn hertz_max_overlap(m_eff: f64, r_eff: f64, e_eff: f64, v: f64) -> f64 {
    (15.0 * m_eff * v * v / (16.0 * e_eff * r_eff.sqrt())).powf(0.4)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }

    #[test]
    fn rayleigh_time_of_the_bench_glass_bead() {
        // d = 1 mm, ρ = 2500, E = 5 MPa, ν = 0.3, by hand:
        // G = 5e6 / 2.6 = 1.923077e6 Pa; √(ρ/G) = √1.3e-3 = 0.036055513;
        // π R = 1.5707963e-3; denominator 0.1631·0.3 + 0.8766 = 0.92553.
        let expected = 1.570_796_326_794_896_6e-3 * 0.036_055_512_754_639_9 / 0.92553;
        assert!(rel(rayleigh_time(0.5e-3, 2500.0, 5.0e6, 0.3), expected) < 1e-12);
        assert!(rel(expected, 6.11929e-5) < 1e-5);
    }

    #[test]
    fn rayleigh_time_scales_with_radius_and_sqrt_density() {
        let t = rayleigh_time(1e-3, 2500.0, 1e7, 0.25);
        assert!(rel(rayleigh_time(2e-3, 2500.0, 1e7, 0.25), 2.0 * t) < 1e-12);
        assert!(rel(rayleigh_time(1e-3, 10000.0, 1e7, 0.25), 2.0 * t) < 1e-12);
        assert!(rel(rayleigh_time(1e-3, 2500.0, 4e7, 0.25), 0.5 * t) < 1e-12);
    }

    #[test]
    fn hertz_impact_by_hand() {
        // m* = 1e-6 kg, R* = 1e-3 m, E* = 1e7 Pa, v = 1 m/s:
        // t_c = 2.868 (1e-12 / (1e-3 · 1e14))^0.2 = 2.868 · (1e-23)^0.2 = 2.868 · 10^-4.6
        let tc = hertz_contact_duration(1e-6, 1e-3, 1e7, 1.0);
        assert!(rel(tc, 2.868 * 10f64.powf(-4.6)) < 1e-12);
        // δ = (15e-6 / (16e7 · 0.0316227766))^0.4
        let d = hertz_max_overlap(1e-6, 1e-3, 1e7, 1.0);
        assert!(rel(d, (15e-6 / (16e7 * 1e-3f64.sqrt())).powf(0.4)) < 1e-12);
    }

    #[test]
    fn contact_duration_falls_with_speed_to_the_fifth_root() {
        let a = hertz_contact_duration(1e-6, 1e-3, 1e7, 1.0);
        let b = hertz_contact_duration(1e-6, 1e-3, 1e7, 32.0);
        assert!(rel(a / b, 2.0) < 1e-12);
    }

    #[test]
    fn the_warning_fraction_is_below_the_stability_limit() {
        const { assert!(DT_AUTO_FRACTION < DT_WARN_FRACTION && DT_WARN_FRACTION < DT_STABILITY_FRACTION) };
    }
}

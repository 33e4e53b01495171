//! The effective values of a contact between two bodies: the radius R*, mass m* and moduli E*,
//! G* that Hertz-Mindlin's single-sphere formulas take (docs/physics.md §3).
//! A wall is the limit R → ∞, m → ∞ of a sphere: for it, pass the sphere's own R and m.

/// The harmonic combination x* = x₁x₂/(x₁ + x₂) (1/x* = 1/x₁ + 1/x₂) of two radii or masses,
/// in the form the pair kernel computes, so that every caller gets the kernel's bits.
#[inline(always)]
pub fn effective(x1: f64, x2: f64) -> f64 {
    x1 * x2 / (x1 + x2)
}

/// E*, Pa: 1/E* = (1 − ν₁²)/E₁ + (1 − ν₂²)/E₂. For a particle-wall contact pass the wall's own
/// material (a wall is not rigid unless its E is very large).
pub fn effective_modulus(e1: f64, nu1: f64, e2: f64, nu2: f64) -> f64 {
    1.0 / ((1.0 - nu1 * nu1) / e1 + (1.0 - nu2 * nu2) / e2)
}

/// G*, Pa: 1/G* = 2(2 − ν₁)(1 + ν₁)/E₁ + 2(2 − ν₂)(1 + ν₂)/E₂ (Mindlin's tangential stiffness).
pub fn effective_shear_modulus(e1: f64, nu1: f64, e2: f64, nu2: f64) -> f64 {
    1.0 / (2.0 * (2.0 - nu1) * (1.0 + nu1) / e1 + 2.0 * (2.0 - nu2) * (1.0 + nu2) / e2)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rel(a: f64, b: f64) -> f64 {
        ((a - b) / b).abs()
    }

    #[test]
    fn effective_modulus_of_equal_materials_and_a_rigid_wall() {
        let e = effective_modulus(5e6, 0.3, 5e6, 0.3);
        assert!(rel(e, 5e6 / (2.0 * 0.91)) < 1e-12);
        let rigid = effective_modulus(5e6, 0.3, f64::INFINITY, 0.3);
        assert!(rel(rigid, 5e6 / 0.91) < 1e-12);
    }

    #[test]
    fn effective_shear_modulus_of_equal_materials() {
        // 1/G* = 2 · 2 (2 − ν)(1 + ν)/E, ν = 0.3: 2 · 2 · 1.7 · 1.3 / 5e6.
        let g = effective_shear_modulus(5e6, 0.3, 5e6, 0.3);
        assert!(rel(g, 5e6 / (4.0 * 1.7 * 1.3)) < 1e-12);
    }

    #[test]
    fn effective_radius_and_mass() {
        assert!(rel(effective(1.0, 1.0), 0.5) < 1e-15);
        assert!(rel(effective(1.0, 3.0), 0.75) < 1e-15);
        assert_eq!(effective(2.0, 3.0), effective(3.0, 2.0));
    }
}

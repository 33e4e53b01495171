//! `bed_void_fraction` = 1 − V_particles / (A · bed_height): the mean void fraction of the bed,
//! A the column's own cross-section (not the fluid mesh's nor a fitted one).

/// 1 − `particle_volume` / (`area` · `height`); 1 for a bed of no height.
pub fn bed_void_fraction(particle_volume: f64, area: f64, height: f64) -> f64 {
    if height <= 0.0 || area <= 0.0 {
        return 1.0;
    }
    1.0 - particle_volume / (area * height)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_void_fraction_is_the_fluid_share_of_the_bed_volume() {
        // 4e-6 m³ of spheres in a 20 × 20 mm column, 16 mm high: 1 − 4e-6/6.4e-6 = 0.375.
        assert!((bed_void_fraction(4e-6, 4e-4, 0.016) - 0.375).abs() < 1e-15);
        assert_eq!(bed_void_fraction(1.0, 4e-4, 0.0), 1.0);
    }
}

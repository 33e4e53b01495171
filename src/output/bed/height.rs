//! `bed_height`: the height above the distributor below which a fraction (99 %) of the particle
//! volume lies. Each sphere is cut at the trial height and counted by the volume of its cap below
//! it (exact), not lumped at its centre: with ten diameters of bed a sphere lumped at its centre
//! moves the 99 % height by up to half a diameter.

use std::f64::consts::PI;

/// Fraction of the particle volume below the bed height.
pub const BED_VOLUME_FRACTION: f64 = 0.99;

/// Volume of a sphere of radius `r` centred at height `z` that lies below height `h`: the
/// spherical cap π a² (3r − a)/3 of depth a = h − (z − r), clamped to [0, 2r].
pub fn sphere_volume_below(z: f64, r: f64, h: f64) -> f64 {
    let a = (h - (z - r)).clamp(0.0, 2.0 * r);
    PI * a * a * (3.0 * r - a) / 3.0
}

/// The height below which `fraction` of the spheres' volume lies (centre heights `z` above the
/// distributor plane, radii `r`); 0 without particles. The volume below h is continuous and
/// increasing in h, so bisection finds it to round-off.
pub fn bed_height(z: &[f64], r: &[f64], fraction: f64) -> f64 {
    let total: f64 = r.iter().map(|&r| 4.0 / 3.0 * PI * r * r * r).sum();
    if z.is_empty() || total <= 0.0 {
        return 0.0;
    }
    let below = |h: f64| {
        z.iter()
            .zip(r)
            .map(|(&z, &r)| sphere_volume_below(z, r, h))
            .sum::<f64>()
    };
    let target = fraction * total;
    let mut lo = z.iter().zip(r).map(|(z, r)| z - r).fold(f64::INFINITY, f64::min);
    let mut hi = z.iter().zip(r).map(|(z, r)| z + r).fold(f64::NEG_INFINITY, f64::max);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if below(mid) < target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cap_is_nothing_below_the_sphere_half_at_its_centre_and_all_above_it() {
        let (z, r) = (2.0, 0.5);
        let v = 4.0 / 3.0 * PI * r * r * r;
        assert_eq!(sphere_volume_below(z, r, 1.0), 0.0);
        assert!((sphere_volume_below(z, r, 2.0) - 0.5 * v).abs() < 1e-15);
        assert!((sphere_volume_below(z, r, 9.0) - v).abs() < 1e-15);
        // A cap of depth r/2: π (r/2)² (3r − r/2)/3 = 5π r³/24.
        assert!((sphere_volume_below(z, r, 1.75) - 5.0 * PI * r * r * r / 24.0).abs() < 1e-15);
    }

    #[test]
    fn one_sphere_holds_99_percent_of_its_volume_below_the_cap_height_of_the_formula() {
        // Below h the volume fraction is a²(3r − a)/(4r³); solve for 0.99 by hand (Newton here)
        // and compare with the bisection.
        let r = 0.5e-3;
        let mut a: f64 = 1.8 * r;
        for _ in 0..50 {
            let f = a * a * (3.0 * r - a) / (4.0 * r * r * r) - 0.99;
            let df = (6.0 * r * a - 3.0 * a * a) / (4.0 * r * r * r);
            a -= f / df;
        }
        let h = bed_height(&[r], &[r], 0.99);
        assert!((h - a).abs() < 1e-15, "{h} vs {a}");
    }

    #[test]
    fn a_layer_of_spheres_is_not_counted_at_the_centres() {
        // Two equal layers of spheres at heights r and 3r: the 99 % height lies inside the top
        // layer's cap, where a centre count would put it at 3r exactly.
        let r = 1.0;
        let z: Vec<f64> = [r; 10].into_iter().chain([3.0 * r; 10]).collect();
        let rr = vec![r; 20];
        let h = bed_height(&z, &rr, 0.99);
        // The top layer must hold 98 % of its volume below h: a²(3 − a)/4 = 0.98, a = h − 2r.
        let a = h - 2.0 * r;
        assert!((a * a * (3.0 - a) / 4.0 - 0.98).abs() < 1e-12);
        assert!(h > 3.0 * r && h < 4.0 * r);
        assert_eq!(bed_height(&[], &[], 0.99), 0.0);
    }
}

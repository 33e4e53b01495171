//! Periodic axes of the DEM box: along such an axis `bounds_lo..bounds_hi` is one period, a
//! particle that leaves through one face comes back through the other, and two particles near
//! opposite faces touch through it.
//!
//! A list pair (i, j) whose contact crosses a face holds a shift code (`NeighbourList::pair_shift`):
//! per axis −1, 0 or +1 periods added to x_j, so that the pair's distance vector is
//! x_i − (x_j + t) with t from `shift_table`. The pair is still (i, j), whichever image: its
//! spring carries over list builds and wraps as any other pair's. Positions are wrapped into the
//! box only when the neighbour list is rebuilt (then every shift is found afresh), so between
//! two builds a particle may be up to half the skin past a periodic face and nothing changes
//! for the pairs' shifts.

use super::Vec3;

/// Which axes are periodic (x, y, z).
pub type Axes = [bool; 3];

/// The shift code of no shift: (0, 0, 0).
pub const NO_SHIFT: u8 = 13;

/// Whether some axis is periodic.
#[inline]
pub fn any(axes: Axes) -> bool {
    axes.iter().any(|&a| a)
}

/// The code of the shift of `s[k]` periods along each axis (each −1, 0 or +1): 0..27.
#[inline]
pub fn shift_code(s: [i8; 3]) -> u8 {
    ((s[0] + 1) + 3 * (s[1] + 1) + 9 * (s[2] + 1)) as u8
}

/// The periods along each axis of the shift `code` (each −1, 0 or +1).
#[inline]
pub fn shift_of(code: u8) -> [i8; 3] {
    let c = code as i8;
    [c % 3 - 1, (c / 3) % 3 - 1, c / 9 - 1]
}

/// The shift vector of every code, `[t_x, t_y, t_z, 0]` (the fourth lane for the records the
/// contact test reads whole): t_k = s_k × period_k.
pub fn shift_table(lo: &Vec3, hi: &Vec3) -> [[f64; 4]; 27] {
    let period = hi - lo;
    let mut table = [[0.0; 4]; 27];
    for (code, row) in table.iter_mut().enumerate() {
        let s = shift_of(code as u8);
        for k in 0..3 {
            row[k] = s[k] as f64 * period[k];
        }
    }
    table
}

/// x wrapped into `[lo, hi)` along the periodic axes (a coordinate that rounds onto `hi` goes
/// to `lo`); the other axes as they are.
#[inline]
pub fn wrap(x: &Vec3, lo: &Vec3, hi: &Vec3, axes: Axes) -> Vec3 {
    let mut y = *x;
    for k in 0..3 {
        if axes[k] {
            y[k] = wrap_coordinate(x[k], lo[k], hi[k]);
        }
    }
    y
}

/// One coordinate wrapped into `[lo, hi)`: one period added or subtracted (the usual case, a
/// particle a little past a face), else as many as it takes. NaN stays NaN.
#[inline]
pub fn wrap_coordinate(x: f64, lo: f64, hi: f64) -> f64 {
    let period = hi - lo;
    let mut y = x;
    if y < lo {
        y += period;
    } else if y >= hi {
        y -= period;
    }
    if !(lo..hi).contains(&y) && y.is_finite() {
        y = lo + (x - lo).rem_euclid(period);
    }
    if y >= hi {
        // x − lo a hair below a whole number of periods rounds up to hi.
        y = lo;
    }
    y
}

/// The shortest period along a periodic axis must be at least twice the list's reach (the
/// largest diameter plus the skin), so that each pair has at most one image within reach (its
/// identity is (i, j)) and no sphere reaches its own image. The message names the axis.
pub fn check_period(lo: &Vec3, hi: &Vec3, axes: Axes, max_radius: f64, skin: f64) -> Result<(), String> {
    let reach = 2.0 * max_radius + skin;
    for k in 0..3 {
        let period = hi[k] - lo[k];
        if axes[k] && (period.is_nan() || period < 2.0 * reach) {
            return Err(format!(
                "the period along {} ({period:e} m) is below twice the largest diameter plus the skin ({:e} m): the box must be at least that long along a periodic axis",
                ["x", "y", "z"][k],
                2.0 * reach
            ));
        }
    }
    Ok(())
}

/// The shortest image of `d` (a difference of two positions): per periodic axis the one of
/// d − period, d, d + period with the smallest magnitude. For the reference stepper and for
/// tests; the engine keeps each pair's shift from the list build instead.
pub fn nearest_image_shift(d: &Vec3, lo: &Vec3, hi: &Vec3, axes: Axes) -> [i8; 3] {
    let mut s = [0i8; 3];
    for k in 0..3 {
        if axes[k] {
            let period = hi[k] - lo[k];
            if d[k] > 0.5 * period {
                s[k] = 1;
            } else if d[k] < -0.5 * period {
                s[k] = -1;
            }
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Codes and shifts are inverse, the no-shift code is 13, and the table scales by the period.
    #[test]
    fn shift_codes_round_trip_and_scale_by_the_period() {
        for code in 0..27u8 {
            let s = shift_of(code);
            assert!(s.iter().all(|v| (-1..=1).contains(v)));
            assert_eq!(shift_code(s), code);
        }
        assert_eq!(shift_of(NO_SHIFT), [0, 0, 0]);
        let t = shift_table(&Vec3::new(-1.0, 0.0, 2.0), &Vec3::new(1.0, 3.0, 2.5));
        assert_eq!(t[shift_code([1, -1, 1]) as usize], [2.0, -3.0, 0.5, 0.0]);
        assert_eq!(t[NO_SHIFT as usize], [0.0; 4]);
    }

    /// Wrapping lands in [lo, hi) for points a little or far outside, on both sides, and keeps
    /// points inside and the closed axes as they are.
    #[test]
    fn wrap_lands_in_the_box() {
        let (lo, hi) = (Vec3::new(0.0, -1.0, 0.0), Vec3::new(0.3, 1.0, 1.0));
        for x in [-1e-17, -0.01, 0.3, 0.31, 7.3, -5.0, 0.15, 0.0] {
            let y = wrap_coordinate(x, lo.x, hi.x);
            assert!((0.0..0.3).contains(&y), "{x} → {y}");
            let k = ((x - y) / 0.3).round();
            assert!(
                (x - y - k * 0.3).abs() < 1e-12,
                "{x} → {y} is not a whole number of periods"
            );
        }
        assert_eq!(wrap_coordinate(0.15, 0.0, 0.3), 0.15);
        let w = wrap(&Vec3::new(0.31, 5.0, -2.0), &lo, &hi, [true, false, false]);
        assert_eq!((w.y, w.z), (5.0, -2.0));
    }
}

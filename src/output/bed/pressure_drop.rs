//! `pressure_drop` = inlet-face mean pressure − outlet-face mean pressure − the solver's own
//! liquid column at rest between them, and the cross-section profile it comes from.
//!
//! Both are read from the excess pressure p − p_rest (p_rest: `FluidSolver::rest_pressure`), so
//! the liquid column cancels exactly, whatever the equation of state. The face values are the
//! straight line through the first two cell layers next to the face, evaluated on the face: the
//! excess pressure falls linearly through a uniform bed (constant drag per volume), so this is
//! exact there, while the first cell centre alone would miss half a cell of the bed's pressure
//! drop (5 % of a 10-cell bed). The same rule on both back-ends, from cell values only.

use crate::mesh::RectilinearMesh;

/// The cross-section mean of p − p_rest in each cell layer along the column, from the inlet
/// outwards: (height of the layer centre above the inlet face, area-weighted mean excess).
/// `axis` is the column's axis, `inlet_upper` whether the inlet is its upper face.
pub fn excess_profile(
    mesh: &RectilinearMesh,
    pressure: &[f64],
    rest: &[f64],
    axis: usize,
    inlet_upper: bool,
) -> Vec<(f64, f64)> {
    let n = mesh.dims();
    let faces = &mesh.faces[axis];
    let mut sums = vec![(0.0, 0.0); n[axis]];
    for c in 0..mesh.n_cells() {
        let layer = mesh.ijk(c)[axis];
        let area = mesh.volume(c) / mesh.width(axis, layer);
        sums[layer].0 += area * (pressure[c] - rest[c]);
        sums[layer].1 += area;
    }
    let inlet = if inlet_upper { faces[n[axis]] } else { faces[0] };
    let mut out: Vec<(f64, f64)> = sums
        .iter()
        .enumerate()
        .map(|(k, &(s, a))| (((faces[k] + faces[k + 1]) * 0.5 - inlet).abs(), s / a))
        .collect();
    if inlet_upper {
        out.reverse();
    }
    out
}

/// The value at `x` of the straight line through (x1, v1) and (x2, v2).
pub fn extrapolate((x1, v1): (f64, f64), (x2, v2): (f64, f64), x: f64) -> f64 {
    v1 + (v2 - v1) * (x - x1) / (x2 - x1)
}

/// Inlet-face minus outlet-face excess pressure of a profile from `excess_profile`, the outlet
/// face at height `length` above the inlet. A column of one layer has no slope to extrapolate
/// with: its single value is taken on both faces (zero).
pub fn pressure_drop(profile: &[(f64, f64)], length: f64) -> f64 {
    let n = profile.len();
    if n < 2 {
        return 0.0;
    }
    let inlet = extrapolate(profile[0], profile[1], 0.0);
    let outlet = extrapolate(profile[n - 1], profile[n - 2], length);
    inlet - outlet
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Vec3;

    /// A 2 × 2 × 10 column 60 mm high, p = rest + a linear bed profile up to 20 mm, flat above.
    fn column(inlet_upper: bool) -> (RectilinearMesh, Vec<f64>, Vec<f64>) {
        let mesh = RectilinearMesh::uniform(Vec3::zeros(), Vec3::new(0.02, 0.02, 0.06), [2, 2, 10]);
        let rest: Vec<f64> = (0..mesh.n_cells())
            .map(|c| 9810.0 * (0.06 - mesh.centre(c).z))
            .collect();
        let bed = |s: f64| 100.0 * (1.0 - s / 0.02).max(0.0);
        let p = (0..mesh.n_cells())
            .map(|c| {
                let z = mesh.centre(c).z;
                rest[c] + bed(if inlet_upper { 0.06 - z } else { z })
            })
            .collect();
        (mesh, p, rest)
    }

    #[test]
    fn a_linear_bed_profile_gives_its_whole_drop_at_the_faces_not_at_the_cell_centres() {
        let (mesh, p, rest) = column(false);
        let prof = excess_profile(&mesh, &p, &rest, 2, false);
        assert_eq!(prof.len(), 10);
        assert!((prof[0].0 - 0.003).abs() < 1e-15 && (prof[9].0 - 0.057).abs() < 1e-15);
        // The first cell centre is 3 mm into the bed: 85 Pa there, 100 Pa on the face.
        assert!((prof[0].1 - 85.0).abs() < 1e-9);
        assert!((pressure_drop(&prof, 0.06) - 100.0).abs() < 1e-9);
    }

    #[test]
    fn an_inlet_on_the_upper_face_measures_from_there() {
        let (mesh, p, rest) = column(true);
        let prof = excess_profile(&mesh, &p, &rest, 2, true);
        assert!((prof[0].0 - 0.003).abs() < 1e-15);
        assert!((pressure_drop(&prof, 0.06) - 100.0).abs() < 1e-9);
    }

    #[test]
    fn extrapolation_is_the_line_through_two_points() {
        assert_eq!(extrapolate((1.0, 2.0), (3.0, 6.0), 0.0), 0.0);
        assert_eq!(pressure_drop(&[(0.5, 7.0)], 1.0), 0.0);
    }
}

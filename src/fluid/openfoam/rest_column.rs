//! The liquid at rest as the generated OpenFOAM case defines it: p_rgh uniform (zero) and
//! p = p0 + ρ g·h with g·h = 0 at the box corner gravity points away from (case_dir.rs,
//! `constant/hRef`), i.e. p_rest = p0 + ρ g·(x − x_top), g without its components along periodic
//! axes (cfddemFoam's reported p holds no hydrostatic part there). Computed on cfddem's side from
//! ρ, g and p0, so a pressure drop needs no extra field from the solver.

use crate::mesh::{RectilinearMesh, Vec3};

/// p0 + ρ g·(x − x_top) at every cell centre, in mesh order.
pub fn rest_pressure(mesh: &RectilinearMesh, density: f64, gravity: Vec3, p0: f64) -> Vec<f64> {
    let (lo, hi) = (mesh.min(), mesh.max());
    let top = Vec3::from_fn(|a, _| if gravity[a] > 0.0 { lo[a] } else { hi[a] });
    (0..mesh.n_cells())
        .map(|c| p0 + density * gravity.dot(&(mesh.centre(c) - top)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_rest_column_is_p0_at_the_top_and_rho_g_h_below() {
        let mesh = RectilinearMesh::uniform(Vec3::zeros(), Vec3::new(0.01, 0.01, 0.06), [1, 1, 6]);
        let p = rest_pressure(&mesh, 1000.0, Vec3::new(0.0, 0.0, -9.81), 100.0);
        // Cell k's centre is 10 mm (k + 0.5) up; the top is 60 mm.
        for (k, pk) in p.iter().enumerate() {
            let depth = 0.06 - 0.01 * (k as f64 + 0.5);
            assert!((pk - (100.0 + 1000.0 * 9.81 * depth)).abs() < 1e-9);
        }
    }
}

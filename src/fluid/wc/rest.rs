//! The liquid at rest: the pure liquid (ε = 1) in the solver's own discrete hydrostatic balance,
//! with the outlet's pressure on the top face when the top is an outlet (an open column is pinned
//! there) and p0 otherwise. A bed's pressure drop is the measured pressure minus this state, so it
//! must be the solver's own Tait column: with c0 = 10 m/s a 60 mm column is 0.6 % denser at the
//! bottom, a few Pa against a bed's ~100 Pa.

use super::config::{WallBc, WcConfig};
use super::grid::Grid;
use super::hydrostatic::hydrostatic_q;
use super::tait::Tait;
use crate::fluid::FluidError;

/// Gravity along the axes that are not periodic: a periodic axis holds no hydrostatic
/// stratification (`WcSolver::set_hydrostatic`).
fn hydrostatic_gravity(cfg: &WcConfig) -> [f64; 3] {
    [0, 1, 2].map(|a| if cfg.periodic(a) { 0.0 } else { cfg.gravity[a] })
}

/// The pressure on the face the gravity points away from: that face's outlet pressure, or p0.
pub(crate) fn top_pressure(cfg: &WcConfig) -> f64 {
    let g = hydrostatic_gravity(cfg);
    let Some(axis) = (0..3).find(|&a| g[a] != 0.0) else {
        return cfg.p0;
    };
    let top = usize::from(g[axis] < 0.0);
    match cfg.walls[axis][top] {
        WallBc::Outlet { pressure } => pressure,
        _ => cfg.p0,
    }
}

/// The rest state's cell pressures in mesh order.
pub(crate) fn rest_pressure(grid: &Grid, tait: &Tait, cfg: &WcConfig) -> Result<Vec<f64>, FluidError> {
    let g = hydrostatic_gravity(cfg);
    let eps = vec![1.0; grid.len];
    let mut q = vec![0.0; grid.len];
    hydrostatic_q(grid, tait, g, top_pressure(cfg), &eps, &mut q)?;
    let mut p = vec![0.0; grid.n_cells()];
    grid.for_cells(|c, f| p[c] = tait.pressure(q[f]));
    Ok(p)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::{RectilinearMesh, Vec3};

    /// The exact Tait column: with P = p + B, dP/ds = g ρ0 (P/k)^(1/n) down the depth s, so
    /// P(s)^(1−1/n) = P_top^(1−1/n) + (1 − 1/n) g ρ0 k^(−1/n) s, k = ρ0 c0²/n.
    #[test]
    fn the_rest_state_is_the_tait_column_from_the_outlet_pressure_down() {
        let cfg = WcConfig {
            sound_speed: 10.0,
            walls: [
                [WallBc::STILL; 2],
                [WallBc::STILL; 2],
                [WallBc::STILL, WallBc::Outlet { pressure: 50.0 }],
            ],
            ..WcConfig::default()
        };
        let mesh = RectilinearMesh::uniform(Vec3::zeros(), Vec3::new(0.02, 0.02, 0.06), [2, 2, 24]);
        let grid = Grid::from_mesh(&mesh).unwrap();
        let tait = Tait::new(cfg.rho0, cfg.p0, cfg.n, cfg.sound_speed);
        let p = rest_pressure(&grid, &tait, &cfg).unwrap();
        let (n, k) = (cfg.n, cfg.rho0 * cfg.sound_speed * cfg.sound_speed / cfg.n);
        let e = 1.0 - 1.0 / n;
        for (c, pc) in p.iter().enumerate() {
            let s = 0.06 - mesh.centre(c).z;
            let exact = ((50.0 + tait.b).powf(e) + e * 9.81 * cfg.rho0 * k.powf(-1.0 / n) * s).powf(1.0 / e) - tait.b;
            // The trapezoidal march is second order in the cell: far below a Pa here.
            assert!(
                (pc - exact).abs() < 1e-6 * exact.abs().max(1.0),
                "cell {c}: {pc} vs {exact}"
            );
        }
        // The compression shows: the bottom is above ρ0 g H by 0.3 % of it (gH/2c0²).
        let bottom = p[0] - 50.0;
        let rho_g_s = 1000.0 * 9.81 * (0.06 - mesh.centre(0).z);
        assert!(bottom / rho_g_s - 1.0 > 0.002);
    }

    /// A periodic axis along gravity holds no stratification at rest, as `set_hydrostatic` starts
    /// it: the rest pressure is p0 everywhere.
    #[test]
    fn a_periodic_axis_along_gravity_rests_at_p0() {
        let cfg = WcConfig {
            sound_speed: 10.0,
            p0: 100.0,
            walls: [[WallBc::STILL; 2], [WallBc::STILL; 2], [WallBc::Periodic; 2]],
            ..WcConfig::default()
        };
        let mesh = RectilinearMesh::uniform(Vec3::zeros(), Vec3::new(0.02, 0.02, 0.06), [2, 2, 6]);
        let grid = Grid::from_mesh(&mesh).unwrap();
        let tait = Tait::new(cfg.rho0, cfg.p0, cfg.n, cfg.sound_speed);
        let p = rest_pressure(&grid, &tait, &cfg).unwrap();
        assert!(p.iter().all(|&x| (x - 100.0).abs() < 1e-9), "{p:?}");
    }
}

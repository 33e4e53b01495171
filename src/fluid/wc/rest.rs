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

/// The pressure on the face the gravity points away from: that face's outlet pressure, or p0.
pub(crate) fn top_pressure(cfg: &WcConfig) -> f64 {
    let g = [cfg.gravity.x, cfg.gravity.y, cfg.gravity.z];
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
    let g = [cfg.gravity.x, cfg.gravity.y, cfg.gravity.z];
    let eps = vec![1.0; grid.len];
    let mut q = vec![0.0; grid.len];
    hydrostatic_q(grid, tait, g, top_pressure(cfg), &eps, &mut q)?;
    let mut p = vec![0.0; grid.n_cells()];
    grid.for_cells(|c, f| p[c] = tait.pressure(q[f]));
    Ok(p)
}

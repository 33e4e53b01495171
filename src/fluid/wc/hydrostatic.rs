//! The initial state in exact discrete hydrostatic balance: with u = 0 the face momentum equation
//! reduces to (p_R − p_L)/h = g (q_L + q_R)/2, q = ε ρ(p). Marching from the top (the face the
//! gravity points away from, where p = p_top) one cell at a time, each step solves that relation for
//! the next pressure by Newton; the solver then starts with zero acceleration to round-off.

use super::grid::Grid;
use super::tait::Tait;
use crate::fluid::FluidError;

/// Fills `q` (padded, interior cells) for gravity `g` given ε (padded, interior cells), with
/// `p_top` on the top face.
pub(crate) fn hydrostatic_q(
    grid: &Grid,
    tait: &Tait,
    gravity: [f64; 3],
    p_top: f64,
    eps: &[f64],
    q: &mut [f64],
) -> Result<(), FluidError> {
    let axes: Vec<usize> = (0..3).filter(|&a| gravity[a] != 0.0).collect();
    if axes.len() > 1 {
        return Err(FluidError::InvalidInput(format!(
            "set_hydrostatic needs gravity along one mesh axis, got {gravity:?} (a tilted gravity has no exact discrete hydrostatic state on this grid)"
        )));
    }
    let Some(&a) = axes.first() else {
        grid.for_cells(|_, f| q[f] = eps[f] * tait.rho0);
        return Ok(());
    };
    let (ga, h, n) = (gravity[a].abs(), grid.h[a], grid.n[a]);
    let (b, c) = ((a + 1) % 3, (a + 2) % 3);
    // Cells in marching order: from the top (against g) downwards.
    let down = |m: usize| if gravity[a] < 0.0 { n - 1 - m } else { m };
    let rho0_top = tait.density(p_top).unwrap_or(tait.rho0);
    for jb in 0..grid.n[b] {
        for jc in 0..grid.n[c] {
            let idx = |m: usize| {
                let mut ijk = [0; 3];
                ijk[a] = down(m);
                ijk[b] = jb;
                ijk[c] = jc;
                grid.cell(ijk[0], ijk[1], ijk[2])
            };
            // Face (p_top, ρ(p_top), ε of the top cell) to the first centre over h/2, then centre to centre over h.
            let (mut p_prev, mut q_prev, mut dist) = (p_top, eps[idx(0)] * rho0_top, 0.5 * h);
            for m in 0..n {
                let f = idx(m);
                let e = eps[f];
                let mut p = p_prev + ga * dist * q_prev;
                for _ in 0..60 {
                    let rho = tait.density(p).ok_or_else(|| {
                        FluidError::InvalidInput(format!(
                            "hydrostatic pressure {p} Pa is below the Tait cavitation limit"
                        ))
                    })?;
                    let res = p - p_prev - 0.5 * ga * dist * (q_prev + e * rho);
                    let slope = 1.0 - 0.5 * ga * dist * e / tait.sound_speed_sq(rho);
                    let step = res / slope;
                    p -= step;
                    if step.abs() <= 1e-15 * p.abs().max(tait.b.abs()) {
                        break;
                    }
                }
                let rho = tait.density(p).ok_or_else(|| {
                    FluidError::InvalidInput(format!(
                        "hydrostatic pressure {p} Pa is below the Tait cavitation limit"
                    ))
                })?;
                q[f] = e * rho;
                (p_prev, q_prev, dist) = (p, q[f], h);
            }
        }
    }
    Ok(())
}

//! Numerical faults on the fluid side of a coupled run, checked at every exchange
//! whatever the back-end: non-finite fluid fields, and a void fraction outside (0, 1].
//!
//! ε is clamped at `min_void_fraction` before the fluid sees it: a cell between 0 and the clamp is
//! dense but possible (a packed bed near a wall), and is only counted (`clamped_cells`). ε ≤ 0
//! before clamping is not: the particles assigned to the cell hold more volume than the cell
//! itself, which means over-packed particles (overlaps far too large) or cells too small for the
//! void-fraction method, and the clamp would hide it; that stops the run.
//! Each message names the quantity, the cell and its centre, the time, and what to change.

use super::{Vec3, VoidFraction};
use crate::mesh::RectilinearMesh;
use rayon::prelude::*;

fn cell_at(mesh: &RectilinearMesh, c: usize) -> String {
    let [i, j, k] = mesh.ijk(c);
    let x = mesh.centre(c);
    format!("cell ({i}, {j}, {k}) at x = ({:.4e}, {:.4e}, {:.4e}) m", x.x, x.y, x.z)
}

/// The first cell whose velocity, pressure or pressure gradient is NaN or infinite.
pub fn check_fluid_fields(
    mesh: &RectilinearMesh,
    velocity: &[Vec3],
    pressure: &[f64],
    grad_p: &[Vec3],
    time: f64,
) -> Result<(), String> {
    let finite3 = |v: &Vec3| v.iter().all(|x| x.is_finite());
    let bad = |ok: &(dyn Fn(usize) -> bool + Sync)| (0..mesh.n_cells()).into_par_iter().find_first(|&c| !ok(c));
    let found = [
        ("velocity", bad(&|c| velocity.get(c).is_none_or(finite3))),
        ("pressure", bad(&|c| pressure.get(c).is_none_or(|p| p.is_finite()))),
        ("pressure gradient", bad(&|c| grad_p.get(c).is_none_or(finite3))),
    ];
    if let Some((name, Some(c))) = found.into_iter().find(|(_, c)| c.is_some()) {
        return Err(format!(
            "non-finite fluid {name} in {} at t = {time:.6e} s: the fluid solution diverged; lower [fluid] cfl or dt, raise the sound speed (wc), use exchange = \"semi_implicit\" for strong drag, or shorten the coupling interval",
            cell_at(mesh, c)
        ));
    }
    Ok(())
}

/// The cell of smallest ε before clamping, when that ε is ≤ 0 or not finite.
pub fn check_void_fraction(mesh: &RectilinearMesh, vf: &VoidFraction, time: f64) -> Result<(), String> {
    let solid = vf.solid_volume();
    let eps = |c: usize| 1.0 - solid[c] / mesh.volume(c);
    let worst = (0..solid.len().min(mesh.n_cells()))
        .into_par_iter()
        .map(|c| (eps(c), c))
        .filter(|(e, _)| !(*e > 0.0 && *e <= 1.0))
        .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    match worst {
        None => Ok(()),
        Some((e, c)) => Err(format!(
            "void fraction ε = {e:.4} (before the clamp at {}) in {} at t = {time:.6e} s is outside (0, 1]: the particles assigned to the cell hold more volume than the cell; the particles are over-packed (check the overlaps, stiffen the material) or the cells are too small for the method: use fluid cells of at least 2-3 particle diameters, or void_fraction = \"kernel\" or \"divided\"",
            vf.eps_min(),
            cell_at(mesh, c)
        )),
    }
}

//! The fluid cells at a numerical fault as a legacy VTK rectilinear grid (`fault_fluid.vtk`), so
//! that the cell a message names can be looked at in ParaView beside the last particle frame.
//! ASCII: small, and non-finite values stay visible as `nan`/`inf`.

use crate::mesh::{RectilinearMesh, Vec3};
use std::fmt::Write;
use std::path::Path;

/// What is written per cell; a missing field (empty slice) is left out.
pub struct CellFields<'a> {
    pub velocity: &'a [Vec3],
    pub pressure: &'a [f64],
    /// ε as the fluid sees it (clamped).
    pub void_fraction: &'a [f64],
    /// 1 − solid volume / cell volume, before the clamp (≤ 0: over-packed).
    pub void_fraction_unclamped: &'a [f64],
}

pub fn write(path: &Path, mesh: &RectilinearMesh, time: f64, f: &CellFields) -> std::io::Result<()> {
    let [nx, ny, nz] = mesh.dims();
    let n = mesh.n_cells();
    let mut s = format!(
        "# vtk DataFile Version 3.0\ncfddem fluid cells at the fault, t = {time:e} s\nASCII\nDATASET RECTILINEAR_GRID\nDIMENSIONS {} {} {}\n",
        nx + 1,
        ny + 1,
        nz + 1
    );
    for (a, name) in ["X", "Y", "Z"].iter().enumerate() {
        let _ = writeln!(s, "{name}_COORDINATES {} double", mesh.faces[a].len());
        let row: Vec<String> = mesh.faces[a].iter().map(|x| format!("{x:e}")).collect();
        let _ = writeln!(s, "{}", row.join(" "));
    }
    let _ = writeln!(s, "CELL_DATA {n}");
    if f.velocity.len() == n {
        let _ = writeln!(s, "VECTORS velocity double");
        for v in f.velocity {
            let _ = writeln!(s, "{:e} {:e} {:e}", v.x, v.y, v.z);
        }
    }
    for (name, v) in [
        ("pressure", f.pressure),
        ("void_fraction", f.void_fraction),
        ("void_fraction_unclamped", f.void_fraction_unclamped),
    ] {
        if v.len() == n {
            let _ = writeln!(s, "SCALARS {name} double 1\nLOOKUP_TABLE default");
            for x in v {
                let _ = writeln!(s, "{x:e}");
            }
        }
    }
    super::write_atomic(path, s.as_bytes())
}

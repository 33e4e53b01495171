//! The fluid fields of two runs, read back from their VTK series, and how far apart they are:
//! norms of the ε and u differences at every common output time, and horizontally averaged
//! profiles ε(z), u_z(z) at chosen times. Reading the files rather than keeping fields in memory
//! lets `compare --reuse` compare runs made earlier, and checks that what ParaView gets is right.

use std::path::{Path, PathBuf};
use vtkio::model::{Attribute, DataSet, Piece, UnstructuredGridPiece};
use vtkio::Vtk;

/// The frames of a `.pvd` series: (time, file), in time order.
pub fn read_pvd(path: &Path) -> Result<Vec<(f64, PathBuf)>, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let attr = |line: &str, key: &str| -> Option<String> {
        let start = line.find(&format!("{key}=\""))? + key.len() + 2;
        let len = line[start..].find('"')?;
        Some(line[start..start + len].to_string())
    };
    let mut frames = Vec::new();
    for line in text.lines().filter(|l| l.contains("<DataSet")) {
        let (Some(t), Some(f)) = (attr(line, "timestep"), attr(line, "file")) else {
            return Err(format!(
                "{}: a DataSet entry without timestep or file: {line}",
                path.display()
            ));
        };
        let t: f64 = t
            .parse()
            .map_err(|_| format!("{}: timestep {t} is not a number", path.display()))?;
        frames.push((t, dir.join(f)));
    }
    Ok(frames)
}

/// One fluid frame's cell fields.
#[derive(Clone, Debug)]
pub struct FluidSnapshot {
    pub void_fraction: Vec<f64>,
    pub velocity: Vec<[f64; 3]>,
}

fn cell_array(attrs: &[Attribute], name: &str, path: &Path) -> Result<Vec<f64>, String> {
    attrs
        .iter()
        .find_map(|a| match a {
            Attribute::DataArray(d) if d.name == name => d.data.clone().cast_into::<f64>(),
            _ => None,
        })
        .ok_or_else(|| format!("{}: no cell array `{name}`", path.display()))
}

/// The one inline piece of a `.vtu` as cfddem writes it.
fn read_piece(path: &Path) -> Result<UnstructuredGridPiece, String> {
    let vtk = Vtk::import(path).map_err(|e| format!("cannot read {}: {e:?}", path.display()))?;
    let DataSet::UnstructuredGrid { pieces, .. } = vtk.data else {
        return Err(format!("{} is not an unstructured grid", path.display()));
    };
    match pieces.into_iter().next() {
        Some(Piece::Inline(piece)) => Ok(*piece),
        _ => Err(format!("{} has no inline piece", path.display())),
    }
}

pub fn read_fluid(path: &Path) -> Result<FluidSnapshot, String> {
    let piece = read_piece(path)?;
    let eps = cell_array(&piece.data.cell, "void_fraction", path)?;
    let u = cell_array(&piece.data.cell, "velocity", path)?;
    if u.len() != 3 * eps.len() {
        return Err(format!("{}: velocity and void_fraction sizes differ", path.display()));
    }
    Ok(FluidSnapshot {
        void_fraction: eps,
        velocity: u.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
    })
}

/// The point coordinates of a particle frame (to check that two runs started alike).
pub fn read_points(path: &Path) -> Result<Vec<f64>, String> {
    read_piece(path)?
        .points
        .cast_into::<f64>()
        .ok_or_else(|| format!("{}: points are not numbers", path.display()))
}

/// How far the fields of run `a` are from those of the reference run `b` at one time.
#[derive(Clone, Debug, serde::Serialize)]
pub struct FieldDifference {
    pub time: f64,
    pub eps_max_abs: f64,
    pub eps_rms: f64,
    /// max over cells of |u_a − u_b|, m/s.
    pub u_max_abs: f64,
    pub u_rms: f64,
    /// RMS |u_b|, the scale u_rms is read against.
    pub u_rms_reference: f64,
}

pub fn difference(time: f64, a: &FluidSnapshot, b: &FluidSnapshot) -> Result<FieldDifference, String> {
    let n = a.void_fraction.len();
    if n != b.void_fraction.len() || n == 0 {
        return Err(format!(
            "the two runs' fluid meshes differ ({n} and {} cells): compare needs the same cells",
            b.void_fraction.len()
        ));
    }
    let mut d = FieldDifference {
        time,
        eps_max_abs: 0.0,
        eps_rms: 0.0,
        u_max_abs: 0.0,
        u_rms: 0.0,
        u_rms_reference: 0.0,
    };
    for c in 0..n {
        let de = a.void_fraction[c] - b.void_fraction[c];
        d.eps_max_abs = d.eps_max_abs.max(de.abs());
        d.eps_rms += de * de;
        let du2: f64 = (0..3).map(|k| (a.velocity[c][k] - b.velocity[c][k]).powi(2)).sum();
        d.u_max_abs = d.u_max_abs.max(du2.sqrt());
        d.u_rms += du2;
        d.u_rms_reference += (0..3).map(|k| b.velocity[c][k].powi(2)).sum::<f64>();
    }
    let nf = n as f64;
    d.eps_rms = (d.eps_rms / nf).sqrt();
    d.u_rms = (d.u_rms / nf).sqrt();
    d.u_rms_reference = (d.u_rms_reference / nf).sqrt();
    Ok(d)
}

/// Horizontal (x-y) means per layer of cells, bottom to top: (z of the layer centre, ε, u_z).
/// Cells are numbered x fastest, then y, then z, on the case's uniform grid.
pub fn profiles(s: &FluidSnapshot, cells: [usize; 3], z_min: f64, z_max: f64) -> Vec<(f64, f64, f64)> {
    let layer = cells[0] * cells[1];
    let dz = (z_max - z_min) / cells[2] as f64;
    (0..cells[2])
        .map(|k| {
            let range = k * layer..(k + 1) * layer;
            let eps = s.void_fraction[range.clone()].iter().sum::<f64>() / layer as f64;
            let uz = s.velocity[range].iter().map(|u| u[2]).sum::<f64>() / layer as f64;
            (z_min + (k as f64 + 0.5) * dz, eps, uz)
        })
        .collect()
}

/// Frames of `a` and `b` at the same times (within `tol` s), as pairs of files.
pub fn common_frames(a: &[(f64, PathBuf)], b: &[(f64, PathBuf)], tol: f64) -> Vec<(f64, PathBuf, PathBuf)> {
    a.iter()
        .filter_map(|(t, fa)| {
            b.iter()
                .find(|(tb, _)| (tb - t).abs() <= tol)
                .map(|(_, fb)| (*t, fa.clone(), fb.clone()))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn snap(eps: &[f64], uz: &[f64]) -> FluidSnapshot {
        FluidSnapshot {
            void_fraction: eps.to_vec(),
            velocity: uz.iter().map(|&u| [0.0, 0.0, u]).collect(),
        }
    }

    #[test]
    fn difference_norms_of_known_fields() {
        let a = snap(&[1.0, 0.5, 0.9, 0.7], &[0.0, 1.0, 2.0, 3.0]);
        let b = snap(&[1.0, 0.6, 0.9, 0.7], &[0.0, 1.0, 2.0, 1.0]);
        let d = difference(0.5, &a, &b).unwrap();
        assert!((d.eps_max_abs - 0.1).abs() < 1e-12);
        assert!((d.eps_rms - (0.01f64 / 4.0).sqrt()).abs() < 1e-12);
        assert!((d.u_max_abs - 2.0).abs() < 1e-12);
        assert!((d.u_rms - 1.0).abs() < 1e-12);
        assert!((d.u_rms_reference - (6.0f64 / 4.0).sqrt()).abs() < 1e-12);
        assert!(difference(0.0, &a, &snap(&[1.0], &[0.0])).is_err());
    }

    #[test]
    fn profiles_average_each_layer() {
        // 2 × 1 × 2 cells: layer 0 = cells 0, 1; layer 1 = cells 2, 3.
        let s = snap(&[1.0, 0.5, 0.8, 0.6], &[1.0, 3.0, -1.0, -3.0]);
        let p = profiles(&s, [2, 1, 2], 0.0, 2.0);
        assert_eq!(p.len(), 2);
        assert!((p[0].0 - 0.5).abs() < 1e-15 && (p[0].1 - 0.75).abs() < 1e-15 && (p[0].2 - 2.0).abs() < 1e-15);
        assert!((p[1].0 - 1.5).abs() < 1e-15 && (p[1].1 - 0.7).abs() < 1e-15 && (p[1].2 + 2.0).abs() < 1e-15);
    }

    #[test]
    fn reads_a_pvd_series() {
        let dir = tempfile::tempdir().unwrap();
        let pvd = dir.path().join("fluid.pvd");
        std::fs::write(
            &pvd,
            "<VTKFile>\n<Collection>\n <DataSet timestep=\"0.000000000e0\" group=\"\" part=\"0\" file=\"vtk/fluid_000000.vtu\"/>\n <DataSet timestep=\"2.0e-2\" group=\"\" part=\"0\" file=\"vtk/fluid_000001.vtu\"/>\n</Collection>\n</VTKFile>\n",
        )
        .unwrap();
        let f = read_pvd(&pvd).unwrap();
        assert_eq!(f.len(), 2);
        assert_eq!(f[1].0, 0.02);
        assert_eq!(f[1].1, dir.path().join("vtk/fluid_000001.vtu"));
    }
}

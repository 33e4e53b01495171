//! cfddem's mesh from the solver ranks' cells. The coupling works on a rectilinear (tensor-product)
//! hex mesh, uniform or graded; OpenFOAM sends unstructured cells per rank. Each axis's face
//! coordinates are the distinct cell bounds (within a tolerance of a millionth of the smallest cell
//! width); every cell must then fill exactly one box between neighbouring faces, with the box's
//! volume, and every box must be filled once. Anything else (tets, prisms, local refinement, holes,
//! an L-shaped domain) is not a tensor-product hex mesh and is refused with that said.

use crate::mesh::RectilinearMesh;
use crate::transport::RankCells;

#[derive(Clone, Debug, PartialEq)]
pub struct MeshMap {
    pub mesh: RectilinearMesh,
    /// Per rank, per local cell: the global (x-fastest) cell index.
    pub global: Vec<Vec<usize>>,
    /// One rank holding the global cells in order (the map is the identity).
    pub identity: bool,
}

const REFUSE: &str =
    "cfddem's OpenFOAM back-end needs a tensor-product hex mesh (a single-block blockMesh mesh, uniform or graded)";

/// Relative tolerance on coordinates (of the smallest cell width) and on volumes.
const TOL: f64 = 1e-6;

pub fn assemble_mesh(ranks: &[RankCells]) -> Result<MeshMap, String> {
    let total: usize = ranks.iter().map(|r| r.n_cells()).sum();
    if total == 0 {
        return Err("the solver sent no cells".into());
    }
    let mut faces: [Vec<f64>; 3] = Default::default();
    let mut tol = [0.0; 3];
    for a in 0..3 {
        let mut min_width = f64::INFINITY;
        let mut values = Vec::with_capacity(2 * total);
        for (r, rank) in ranks.iter().enumerate() {
            for c in 0..rank.n_cells() {
                let (lo, hi) = (rank.bounds[6 * c + a], rank.bounds[6 * c + 3 + a]);
                if !(lo.is_finite() && hi.is_finite() && hi > lo) {
                    return Err(format!(
                        "cell {c} of rank {r} has bounds {lo} .. {hi} along {}: not a cell of positive extent",
                        axis_name(a)
                    ));
                }
                min_width = min_width.min(hi - lo);
                values.push(lo);
                values.push(hi);
            }
        }
        tol[a] = TOL * min_width;
        values.sort_by(|x, y| x.total_cmp(y));
        let mut f: Vec<f64> = Vec::new();
        for v in values {
            match f.last() {
                Some(&last) if v - last <= tol[a] => {}
                _ => f.push(v),
            }
        }
        faces[a] = f;
    }
    let mesh = RectilinearMesh { faces };
    let dims = mesh.dims();
    let n_boxes = dims[0] * dims[1] * dims[2];
    if n_boxes != total {
        return Err(format!(
            "the solver's {total} cells do not form a tensor-product mesh: their faces make a {} × {} × {} grid of {n_boxes} boxes; {REFUSE}",
            dims[0], dims[1], dims[2]
        ));
    }
    let mut owner: Vec<u32> = vec![u32::MAX; n_boxes];
    let mut global = Vec::with_capacity(ranks.len());
    for (r, rank) in ranks.iter().enumerate() {
        let mut map = Vec::with_capacity(rank.n_cells());
        for c in 0..rank.n_cells() {
            let mut ijk = [0usize; 3];
            for a in 0..3 {
                let (lo, hi) = (rank.bounds[6 * c + a], rank.bounds[6 * c + 3 + a]);
                let i0 = face_index(&mesh.faces[a], lo, tol[a]);
                let i1 = face_index(&mesh.faces[a], hi, tol[a]);
                match (i0, i1) {
                    (Some(i0), Some(i1)) if i1 == i0 + 1 => ijk[a] = i0,
                    _ => {
                        return Err(format!(
                            "cell {c} of rank {r} spans several mesh lines along {} ({lo} .. {hi}); {REFUSE}",
                            axis_name(a)
                        ))
                    }
                }
            }
            let g = mesh.index(ijk[0], ijk[1], ijk[2]);
            let boxed = mesh.volume(g);
            if (rank.volumes[c] - boxed).abs() > TOL * boxed {
                return Err(format!(
                    "cell {c} of rank {r} has volume {:e} m³ but its bounding box {boxed:e} m³: it is not an axis-aligned hexahedron; {REFUSE}",
                    rank.volumes[c]
                ));
            }
            let centre = mesh.centre(g);
            for a in 0..3 {
                if (rank.centres[3 * c + a] - centre[a]).abs() > 0.5 * TOL * mesh.width(a, ijk[a]) + tol[a] {
                    return Err(format!(
                        "cell {c} of rank {r} has its centre off its bounding box's centre: it is not an axis-aligned hexahedron; {REFUSE}"
                    ));
                }
            }
            if owner[g] != u32::MAX {
                return Err(format!(
                    "cell {c} of rank {r} overlaps another cell at ({}, {}, {}); {REFUSE}",
                    ijk[0], ijk[1], ijk[2]
                ));
            }
            owner[g] = r as u32;
            map.push(g);
        }
        global.push(map);
    }
    let identity = global.len() == 1 && global[0].iter().enumerate().all(|(c, &g)| c == g);
    Ok(MeshMap { mesh, global, identity })
}

fn axis_name(a: usize) -> &'static str {
    ["x", "y", "z"][a]
}

/// The face within `tol` of `x`.
fn face_index(f: &[f64], x: f64, tol: f64) -> Option<usize> {
    let p = f.partition_point(|&v| v < x - tol);
    (p < f.len() && (f[p] - x).abs() <= tol).then_some(p)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cells_of(mesh: &RectilinearMesh, order: &[usize]) -> RankCells {
        let mut r = RankCells::default();
        for &g in order {
            let [i, j, k] = mesh.ijk(g);
            let c = mesh.centre(g);
            r.centres.extend_from_slice(&[c.x, c.y, c.z]);
            r.volumes.push(mesh.volume(g));
            r.bounds.extend_from_slice(&[
                mesh.faces[0][i],
                mesh.faces[1][j],
                mesh.faces[2][k],
                mesh.faces[0][i + 1],
                mesh.faces[1][j + 1],
                mesh.faces[2][k + 1],
            ]);
        }
        r
    }

    fn graded() -> RectilinearMesh {
        RectilinearMesh {
            faces: [
                vec![0.0, 0.1, 0.3, 0.7, 1.5],
                vec![0.0, 0.5, 1.0],
                vec![-1.0, 0.0, 0.25],
            ],
        }
    }

    #[test]
    fn graded_mesh_split_over_two_ranks_in_any_order() {
        let m = graded();
        let n = m.n_cells();
        let a: Vec<usize> = (0..n).filter(|g| g % 3 == 0).rev().collect();
        let b: Vec<usize> = (0..n).filter(|g| g % 3 != 0).collect();
        let map = assemble_mesh(&[cells_of(&m, &a), cells_of(&m, &b)]).unwrap();
        assert_eq!(map.mesh.dims(), [4, 2, 2]);
        for a in 0..3 {
            for (x, y) in map.mesh.faces[a].iter().zip(&m.faces[a]) {
                assert!((x - y).abs() < 1e-12);
            }
        }
        assert_eq!(map.global, vec![a, b]);
    }

    #[test]
    fn refuses_a_cell_that_is_not_a_box() {
        let m = graded();
        let all: Vec<usize> = (0..m.n_cells()).collect();
        let mut r = cells_of(&m, &all);
        r.volumes[5] *= 0.5;
        let e = assemble_mesh(&[r]).unwrap_err();
        assert!(
            e.contains("not an axis-aligned hexahedron") && e.contains("tensor-product hex mesh"),
            "{e}"
        );
    }

    #[test]
    fn refuses_local_refinement_and_holes() {
        let m = graded();
        // A hole: one cell missing.
        let some: Vec<usize> = (1..m.n_cells()).collect();
        let e = assemble_mesh(&[cells_of(&m, &some)]).unwrap_err();
        assert!(e.contains("tensor-product"), "{e}");
        // Local refinement: cell 0 split in two along x adds a face that the other cells span.
        let all: Vec<usize> = (1..m.n_cells()).collect();
        let mut r = cells_of(&m, &all);
        for (x0, x1) in [(0.0, 0.05), (0.05, 0.1)] {
            r.centres.extend_from_slice(&[0.5 * (x0 + x1), 0.25, -0.5]);
            r.volumes.push((x1 - x0) * 0.5 * 1.0);
            r.bounds.extend_from_slice(&[x0, 0.0, -1.0, x1, 0.5, 0.0]);
        }
        let e = assemble_mesh(&[r]).unwrap_err();
        assert!(e.contains("tensor-product"), "{e}");
    }
}

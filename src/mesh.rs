//! The fluid mesh as the coupling sees it: a rectilinear (tensor-product) hex mesh, uniform or
//! graded per axis — the built-in solver's grid and a single-block blockMesh mesh alike.
//! Cells are numbered x fastest, then y, then z (OpenFOAM's blockMesh order).

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

pub type Vec3 = Vector3<f64>;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RectilinearMesh {
    /// Face coordinates per axis, strictly increasing; `faces[a].len()` = cells along a + 1.
    pub faces: [Vec<f64>; 3],
}

impl RectilinearMesh {
    pub fn uniform(min: Vec3, max: Vec3, cells: [usize; 3]) -> Self {
        let axis = |a: usize| {
            (0..=cells[a])
                .map(|i| min[a] + (max[a] - min[a]) * i as f64 / cells[a] as f64)
                .collect()
        };
        RectilinearMesh {
            faces: [axis(0), axis(1), axis(2)],
        }
    }

    /// blockMesh's `simpleGrading (gx gy gz)`: along each axis the cells grow geometrically and
    /// the last is `grading[a]` times as wide as the first. Face positions are computed as
    /// OpenFOAM's lineDivide does, λ_i = (1 − r^i)/(1 − r^n) with r = g^(1/(n−1)), so that cfddem's
    /// mesh and blockMesh's agree to round-off.
    pub fn graded(min: Vec3, max: Vec3, cells: [usize; 3], grading: [f64; 3]) -> Self {
        let axis = |a: usize| {
            let (n, g) = (cells[a], grading[a]);
            let lambda = |i: usize| {
                if n > 1 && (g - 1.0).abs() > 1e-15 {
                    let r = g.powf(1.0 / (n - 1) as f64);
                    (1.0 - r.powi(i as i32)) / (1.0 - r.powi(n as i32))
                } else {
                    i as f64 / n as f64
                }
            };
            (0..=n)
                .map(|i| match i {
                    0 => min[a],
                    _ if i == n => max[a],
                    _ => min[a] + (max[a] - min[a]) * lambda(i),
                })
                .collect()
        };
        RectilinearMesh {
            faces: [axis(0), axis(1), axis(2)],
        }
    }

    pub fn dims(&self) -> [usize; 3] {
        [
            self.faces[0].len() - 1,
            self.faces[1].len() - 1,
            self.faces[2].len() - 1,
        ]
    }

    pub fn n_cells(&self) -> usize {
        let d = self.dims();
        d[0] * d[1] * d[2]
    }

    #[inline(always)]
    pub fn index(&self, i: usize, j: usize, k: usize) -> usize {
        let d = self.dims();
        (k * d[1] + j) * d[0] + i
    }

    #[inline(always)]
    pub fn ijk(&self, c: usize) -> [usize; 3] {
        let d = self.dims();
        [c % d[0], (c / d[0]) % d[1], c / (d[0] * d[1])]
    }

    pub fn width(&self, axis: usize, i: usize) -> f64 {
        self.faces[axis][i + 1] - self.faces[axis][i]
    }

    pub fn centre(&self, c: usize) -> Vec3 {
        let [i, j, k] = self.ijk(c);
        Vec3::new(
            0.5 * (self.faces[0][i] + self.faces[0][i + 1]),
            0.5 * (self.faces[1][j] + self.faces[1][j + 1]),
            0.5 * (self.faces[2][k] + self.faces[2][k + 1]),
        )
    }

    pub fn volume(&self, c: usize) -> f64 {
        let [i, j, k] = self.ijk(c);
        self.width(0, i) * self.width(1, j) * self.width(2, k)
    }

    pub fn min(&self) -> Vec3 {
        Vec3::new(self.faces[0][0], self.faces[1][0], self.faces[2][0])
    }

    pub fn max(&self) -> Vec3 {
        Vec3::new(
            *self.faces[0].last().unwrap(),
            *self.faces[1].last().unwrap(),
            *self.faces[2].last().unwrap(),
        )
    }

    /// The cell index along `axis` that holds coordinate `x` (None outside the mesh).
    pub fn locate_axis(&self, axis: usize, x: f64) -> Option<usize> {
        let f = &self.faces[axis];
        if !(x >= f[0] && x <= f[f.len() - 1]) {
            return None;
        }
        // partition_point: first face > x; the cell is the one before it (the last face belongs
        // to the last cell).
        let p = f.partition_point(|&v| v <= x);
        Some(p.saturating_sub(1).min(f.len() - 2))
    }

    pub fn locate_ijk(&self, x: &Vec3) -> Option<[usize; 3]> {
        Some([
            self.locate_axis(0, x.x)?,
            self.locate_axis(1, x.y)?,
            self.locate_axis(2, x.z)?,
        ])
    }

    pub fn locate(&self, x: &Vec3) -> Option<usize> {
        self.locate_ijk(x).map(|[i, j, k]| self.index(i, j, k))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_mesh_geometry_and_location() {
        let m = RectilinearMesh::uniform(Vec3::zeros(), Vec3::new(1.0, 2.0, 3.0), [2, 4, 6]);
        assert_eq!(m.n_cells(), 48);
        let c = m.locate(&Vec3::new(0.75, 0.25, 2.9)).unwrap();
        assert_eq!(m.ijk(c), [1, 0, 5]);
        assert!((m.volume(c) - 0.125).abs() < 1e-15);
        assert_eq!(m.centre(c), Vec3::new(0.75, 0.25, 2.75));
        assert_eq!(m.locate(&Vec3::new(1.0, 2.0, 3.0)), Some(47));
        assert_eq!(m.locate(&Vec3::new(1.0001, 0.0, 0.0)), None);
    }

    #[test]
    fn simple_grading_as_blockmesh_makes_it() {
        let m = RectilinearMesh::graded(Vec3::zeros(), Vec3::new(1.0, 2.0, 3.0), [4, 1, 5], [1.0, 3.0, 0.25]);
        assert_eq!(
            m.faces[0],
            RectilinearMesh::uniform(Vec3::zeros(), Vec3::new(1.0, 2.0, 3.0), [4, 1, 5]).faces[0]
        );
        assert_eq!(m.faces[1], vec![0.0, 2.0]);
        let f = &m.faces[2];
        assert_eq!((f[0], f[5]), (0.0, 3.0));
        // Last over first = the grading, and a constant ratio between neighbours.
        assert!((m.width(2, 4) / m.width(2, 0) - 0.25).abs() < 1e-12);
        let r = m.width(2, 1) / m.width(2, 0);
        for i in 1..5 {
            assert!((m.width(2, i) / m.width(2, i - 1) - r).abs() < 1e-12);
        }
        // Grading 1 is the uniform mesh exactly.
        let flat = RectilinearMesh::graded(Vec3::zeros(), Vec3::repeat(1.0), [3, 3, 3], [1.0; 3]);
        assert_eq!(
            flat,
            RectilinearMesh::uniform(Vec3::zeros(), Vec3::repeat(1.0), [3, 3, 3])
        );
    }

    #[test]
    fn graded_mesh_locates_by_faces() {
        let m = RectilinearMesh {
            faces: [vec![0.0, 0.1, 0.3, 0.7, 1.5], vec![0.0, 1.0], vec![0.0, 1.0]],
        };
        assert_eq!(m.locate_axis(0, 0.29), Some(1));
        assert_eq!(m.locate_axis(0, 0.3), Some(2));
        assert_eq!(m.locate_axis(0, 1.2), Some(3));
        assert!((m.width(0, 3) - 0.8).abs() < 1e-15);
    }
}

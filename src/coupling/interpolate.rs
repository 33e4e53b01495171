//! Trilinear interpolation of cell-centred fields to a point, between the cell centres of a
//! rectilinear (possibly graded) mesh. Outside the hull of the centres (the half cell next to a
//! wall) the coordinate is clamped to the boundary cells' centres: constant extrapolation, which
//! never overshoots and needs no boundary values from the fluid solver.
//!
//! Along a periodic axis (`CellInterpolator::with_periodic`) there is no wall: the point is
//! wrapped into the mesh, and between the last cell's centre and the first's (across the
//! periodic face) it is interpolated between those two cells, the first at its image one
//! period on.

use super::void_fraction::mesh_has_cells;
use super::Vec3;
use crate::dem::periodic::{self, Axes};
use crate::mesh::RectilinearMesh;

/// Eight cells and their weights (summing to 1); duplicate cells carry the split weight.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stencil {
    pub cells: [usize; 8],
    pub weights: [f64; 8],
}

impl Stencil {
    /// All weight on one cell.
    pub fn single(cell: usize) -> Self {
        Stencil {
            cells: [cell; 8],
            weights: [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        }
    }

    /// Σ w_k field[c_k] in a fixed order. Out-of-range cells (a field shorter than the mesh)
    /// count as zero rather than panic.
    pub fn vector(&self, field: &[Vec3]) -> Vec3 {
        let mut s = Vec3::zeros();
        for k in 0..8 {
            if self.weights[k] != 0.0 {
                s += field.get(self.cells[k]).copied().unwrap_or_else(Vec3::zeros) * self.weights[k];
            }
        }
        s
    }

    /// `vector` of three fields and `scalar` of one in one pass over the corners: each sum in
    /// the same order, so the same bits as the four calls.
    pub fn vectors3_scalar(&self, a: &[Vec3], b: &[Vec3], c: &[Vec3], s: &[f64]) -> (Vec3, Vec3, Vec3, f64) {
        let (mut sa, mut sb, mut sc, mut ss) = (Vec3::zeros(), Vec3::zeros(), Vec3::zeros(), 0.0);
        for k in 0..8 {
            let w = self.weights[k];
            if w != 0.0 {
                let cell = self.cells[k];
                sa += a.get(cell).copied().unwrap_or_else(Vec3::zeros) * w;
                sb += b.get(cell).copied().unwrap_or_else(Vec3::zeros) * w;
                sc += c.get(cell).copied().unwrap_or_else(Vec3::zeros) * w;
                ss += s.get(cell).copied().unwrap_or(0.0) * w;
            }
        }
        (sa, sb, sc, ss)
    }

    pub fn scalar(&self, field: &[f64]) -> f64 {
        let mut s = 0.0;
        for k in 0..8 {
            if self.weights[k] != 0.0 {
                s += field.get(self.cells[k]).copied().unwrap_or(0.0) * self.weights[k];
            }
        }
        s
    }
}

/// For c[0] ≤ x < c[n − 1] (n ≥ 2 strictly increasing centres): the i with c[i] ≤ x < c[i + 1].
/// First the i a uniform spacing gives (right on a uniform mesh), else the search.
fn lower_centre(c: &[f64], x: f64) -> usize {
    let n = c.len();
    let guess = (((x - c[0]) / (c[n - 1] - c[0]) * (n - 1) as f64) as usize).min(n - 2);
    if c[guess] <= x && x < c[guess + 1] {
        return guess;
    }
    c.partition_point(|&v| v <= x).saturating_sub(1).min(n - 2)
}

/// Cell-centre coordinates per axis, rebuilt from the mesh faces into reused buffers.
#[derive(Clone, Debug, Default)]
pub struct CellInterpolator {
    centres: [Vec<f64>; 3],
    /// The mesh's periodic axes, and per axis its first and last face (from `rebuild`).
    periodic: Axes,
    ends: [(f64, f64); 3],
}

impl CellInterpolator {
    pub fn new(mesh: &RectilinearMesh) -> Self {
        let mut s = CellInterpolator::default();
        s.rebuild(mesh);
        s
    }

    /// The same, with the mesh periodic along `axes` (see the module doc).
    pub fn with_periodic(mut self, axes: Axes) -> Self {
        self.periodic = axes;
        self
    }

    /// Refresh the centres (cheap: O(nx + ny + nz), no allocation once sized).
    pub fn rebuild(&mut self, mesh: &RectilinearMesh) {
        for a in 0..3 {
            let c = &mut self.centres[a];
            c.clear();
            c.extend(mesh.faces[a].windows(2).map(|f| 0.5 * (f[0] + f[1])));
            let f = &mesh.faces[a];
            self.ends[a] = match (f.first(), f.last()) {
                (Some(&lo), Some(&hi)) => (lo, hi),
                _ => (0.0, 0.0),
            };
        }
    }

    /// Lower index and weight of the upper neighbour along one axis.
    fn axis(&self, a: usize, x: f64) -> (usize, usize, f64) {
        if self.periodic[a] {
            return self.periodic_axis(a, x);
        }
        let c = &self.centres[a];
        let n = c.len();
        if n < 2 || x.is_nan() || x <= c[0] {
            return (0, 0, 0.0);
        }
        if x >= c[n - 1] {
            return (n - 1, n - 1, 0.0);
        }
        let i = lower_centre(c, x);
        let t = ((x - c[i]) / (c[i + 1] - c[i])).clamp(0.0, 1.0);
        (i, i + 1, t)
    }

    /// `axis` along a periodic axis: across the periodic face, between the last cell (at its
    /// centre, or its image one period back) and the first (at its image one period on, or
    /// its centre).
    fn periodic_axis(&self, a: usize, x: f64) -> (usize, usize, f64) {
        let c = &self.centres[a];
        let n = c.len();
        let (lo, hi) = self.ends[a];
        let period = hi - lo;
        if n < 2 || x.is_nan() || period.is_nan() || period <= 0.0 {
            return (0, 0, 0.0);
        }
        let x = periodic::wrap_coordinate(x, lo, hi);
        let across = |from: f64, to: f64| ((x - from) / (to - from)).clamp(0.0, 1.0);
        if x < c[0] {
            return (n - 1, 0, across(c[n - 1] - period, c[0]));
        }
        if x >= c[n - 1] {
            return (n - 1, 0, across(c[n - 1], c[0] + period));
        }
        let i = lower_centre(c, x);
        let t = ((x - c[i]) / (c[i + 1] - c[i])).clamp(0.0, 1.0);
        (i, i + 1, t)
    }

    /// The trilinear stencil at `x`. A mesh without cells gives a stencil on cell 0 (which the
    /// `Stencil` evaluators treat as absent).
    pub fn stencil(&self, mesh: &RectilinearMesh, x: &Vec3) -> Stencil {
        if !mesh_has_cells(mesh) || self.centres.iter().any(|c| c.is_empty()) {
            return Stencil::single(0);
        }
        let (i0, i1, tx) = self.axis(0, x.x);
        let (j0, j1, ty) = self.axis(1, x.y);
        let (k0, k1, tz) = self.axis(2, x.z);
        let mut st = Stencil::single(0);
        let mut m = 0;
        for (k, wz) in [(k0, 1.0 - tz), (k1, tz)] {
            for (j, wy) in [(j0, 1.0 - ty), (j1, ty)] {
                for (i, wx) in [(i0, 1.0 - tx), (i1, tx)] {
                    st.cells[m] = mesh.index(i, j, k);
                    st.weights[m] = wx * wy * wz;
                    m += 1;
                }
            }
        }
        st
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The one-pass sampling is the four separate ones, bit for bit.
    #[test]
    fn one_pass_sampling_is_the_separate_sums() {
        let mesh = RectilinearMesh::uniform(Vec3::zeros(), Vec3::new(0.02, 0.02, 0.06), [8, 8, 24]);
        let interp = CellInterpolator::new(&mesh);
        let n = mesh.n_cells();
        let f = |s: f64| {
            (0..n)
                .map(|c| Vec3::new((c as f64 * s).sin(), (c as f64 * s).cos(), s))
                .collect::<Vec<_>>()
        };
        let (a, b, c) = (f(0.3), f(1.7), f(2.3));
        let e: Vec<f64> = (0..n).map(|c| 0.4 + 0.5 * (c as f64 * 0.9).sin().abs()).collect();
        for k in 0..500 {
            let t = |s: f64| (k as f64 * s).fract();
            let x = Vec3::new(t(0.7548), t(0.5698), t(0.4389)).component_mul(&mesh.max());
            let st = interp.stencil(&mesh, &x);
            let one = st.vectors3_scalar(&a, &b, &c, &e[..n - 3]);
            assert_eq!(
                one,
                (st.vector(&a), st.vector(&b), st.vector(&c), st.scalar(&e[..n - 3]))
            );
        }
    }

    /// The guessed lower centre is the search's, on uniform and graded axes.
    #[test]
    fn lower_centre_is_the_search() {
        for c in [
            (0..9).map(|i| 1.25e-3 + 2.5e-3 * i as f64).collect::<Vec<f64>>(),
            (0..12).map(|i| (i as f64).powf(1.7) * 1e-3).collect(),
        ] {
            let n = c.len();
            for k in 0..=5000 {
                let x = c[0] + (c[n - 1] - c[0]) * k as f64 / 5000.0;
                let x = if x >= c[n - 1] {
                    f64::from_bits(c[n - 1].to_bits() - 1)
                } else {
                    x
                };
                let search = c.partition_point(|&v| v <= x).saturating_sub(1).min(n - 2);
                assert_eq!(lower_centre(&c, x), search, "x {x}");
            }
            for &v in &c[..n - 1] {
                assert_eq!(
                    lower_centre(&c, v),
                    c.partition_point(|&u| u <= v).saturating_sub(1).min(n - 2)
                );
            }
        }
    }
}

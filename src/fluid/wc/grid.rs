//! The padded index space the kernels work in.
//!
//! Every field (cell or face) is stored on the same (nx+2)(ny+2)(nz+2) array, x fastest: cell
//! (i, j, k) of the mesh is padded index (i+1, j+1, k+1), the one-cell frame around it holds ghost
//! values. A face array of axis a stores at padded index I (along a) the face on the LOW side of
//! padded cell I, so faces 1..=n are the mesh faces 0..n−1 and face n+1 the last one; edge arrays
//! likewise use the low face along both of their axes. One layout for all fields keeps every stencil
//! a fixed offset (±1 along an axis = ±stride) and lets x-rows be split for rayon uniformly.

use crate::fluid::FluidError;
use crate::mesh::RectilinearMesh;

/// Padded values per rayon task (see `Grid::rows_per_task`).
const TASK_VALUES: usize = 8192;

#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Grid {
    /// Interior cells per axis.
    pub n: [usize; 3],
    /// Padded size per axis (n + 2).
    pub p: [usize; 3],
    /// Strides per axis in the padded array.
    pub s: [usize; 3],
    /// Cell widths per axis (uniform per axis).
    pub h: [f64; 3],
    pub ih: [f64; 3],
    pub len: usize,
}

impl Grid {
    /// The solver's discretisation assumes uniform spacing along each axis (the widths may differ
    /// between axes); a graded mesh is refused rather than solved with the wrong metrics.
    pub fn from_mesh(mesh: &RectilinearMesh) -> Result<Grid, FluidError> {
        let n = mesh.dims();
        let mut h = [0.0; 3];
        for a in 0..3 {
            if n[a] == 0 {
                return Err(FluidError::InvalidConfig(format!("mesh axis {a} has no cells")));
            }
            let f = &mesh.faces[a];
            let w = (f[n[a]] - f[0]) / n[a] as f64;
            if !(w.is_finite() && w > 0.0) {
                return Err(FluidError::InvalidConfig(format!("mesh axis {a} has width {w}")));
            }
            if let Some(i) = (0..n[a]).find(|&i| ((f[i + 1] - f[i]) - w).abs() > 1e-9 * w) {
                return Err(FluidError::InvalidConfig(format!(
                    "the weakly-compressible solver needs uniform spacing per axis; mesh axis {a} cell {i} is {} m wide, the mean is {w} m",
                    f[i + 1] - f[i]
                )));
            }
            h[a] = w;
        }
        let p = [n[0] + 2, n[1] + 2, n[2] + 2];
        let s = [1, p[0], p[0] * p[1]];
        Ok(Grid {
            n,
            p,
            s,
            h,
            ih: h.map(|x| 1.0 / x),
            len: p[0] * p[1] * p[2],
        })
    }

    /// x-rows per rayon task: about 8192 padded values (~60 µs of one pass on this host). One
    /// row per task would make 2 threads slower than 1 on the segregation grid (8×8×24, 2,600
    /// padded values): a task of 8 cells costs more to hand to the other thread than to
    /// compute, and rows of 80 B written by different threads share cache lines (`cargo bench
    /// --bench wc_step` compares the thread counts). Large grids still split into many tasks.
    pub fn rows_per_task(&self) -> usize {
        (TASK_VALUES / self.s[1]).max(1)
    }

    /// Whether the whole padded grid is one task: the passes then run on the calling thread
    /// (through rayon, with nothing to split, a step is slower on 2 threads than on 1; the same
    /// bits either way).
    pub fn one_task(&self) -> bool {
        self.s[1] * self.rows_per_task() >= self.len
    }

    /// Padded index of padded coordinates (I, J, K).
    #[inline(always)]
    pub fn at(&self, i: usize, j: usize, k: usize) -> usize {
        i + j * self.s[1] + k * self.s[2]
    }

    /// Padded index of mesh cell (i, j, k).
    #[inline(always)]
    pub fn cell(&self, i: usize, j: usize, k: usize) -> usize {
        self.at(i + 1, j + 1, k + 1)
    }

    pub fn n_cells(&self) -> usize {
        self.n[0] * self.n[1] * self.n[2]
    }

    pub fn cell_volume(&self) -> f64 {
        self.h[0] * self.h[1] * self.h[2]
    }

    pub fn h_min(&self) -> f64 {
        self.h[0].min(self.h[1]).min(self.h[2])
    }

    /// Mesh (i, j, k) of a padded index of an interior cell.
    pub fn ijk_of(&self, idx: usize) -> [usize; 3] {
        let k = idx / self.s[2];
        let j = (idx % self.s[2]) / self.s[1];
        let i = idx % self.s[1];
        [i.saturating_sub(1), j.saturating_sub(1), k.saturating_sub(1)]
    }

    /// Visits every interior cell in mesh order (x fastest): (compact index, padded index).
    pub fn for_cells(&self, mut f: impl FnMut(usize, usize)) {
        let mut c = 0;
        for k in 0..self.n[2] {
            for j in 0..self.n[1] {
                for i in 0..self.n[0] {
                    f(c, self.cell(i, j, k));
                    c += 1;
                }
            }
        }
    }
}

/// Runs `task(first, chunks)` over the padded grid in rayon tasks of `rows_per_task` rows, each
/// getting its own chunk of every array in `out` (all `Grid::len` long) from padded index
/// `first` on, and reduces the results; a grid of one task runs on the calling thread. The
/// split decides only who computes what: every value is computed by the same code whatever the
/// thread count.
pub(crate) fn run_tasks<const N: usize, R: Send>(
    g: &Grid,
    out: [&mut [f64]; N],
    identity: impl Fn() -> R + Sync + Send,
    reduce: impl Fn(R, R) -> R + Sync + Send,
    task: impl Fn(usize, [&mut [f64]; N]) -> R + Sync,
) -> R {
    use rayon::prelude::*;
    assert!(
        out.iter().all(|o| o.len() == g.len),
        "every output holds the padded frame"
    );
    if g.one_task() {
        return reduce(identity(), task(0, out));
    }
    /// The arrays' base pointers, shared by the tasks.
    struct Bases<const N: usize>([*mut f64; N]);
    // SAFETY: the pointers come from N distinct `&mut` slices borrowed for this call, and each
    // task below makes slices of its own disjoint index range only.
    unsafe impl<const N: usize> Sync for Bases<N> {}
    let bases = Bases(out.map(|o| o.as_mut_ptr()));
    let task_len = g.s[1] * g.rows_per_task();
    (0..g.len.div_ceil(task_len))
        .into_par_iter()
        .map(|t| {
            let (lo, hi) = (t * task_len, ((t + 1) * task_len).min(g.len));
            let b = &bases;
            // SAFETY: [lo, hi) is inside every array (all are g.len long) and disjoint from every
            // other task's range, so no two live slices overlap.
            let chunks =
                b.0.map(|p| unsafe { std::slice::from_raw_parts_mut(p.add(lo), hi - lo) });
            task(lo, chunks)
        })
        .reduce(identity, reduce)
}

/// The x-rows of one rayon task: `out` are the task's chunks of N padded arrays (strides `s`),
/// starting at padded index `first`; `row(j, k, rows)` gets each array's slice of row (j, k) and
/// decides itself which rows it computes.
#[inline(always)]
pub(crate) fn for_task_rows<const N: usize>(
    s: [usize; 3],
    first: usize,
    mut out: [&mut [f64]; N],
    mut row: impl FnMut(usize, usize, [&mut [f64]; N]),
) {
    let (row_len, p1) = (s[1], s[2] / s[1]);
    for rr in 0..out[0].len() / row_len {
        let r = first / row_len + rr;
        let o = rr * row_len..(rr + 1) * row_len;
        row(r % p1, r / p1, out.each_mut().map(|a| &mut a[o.clone()]));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::{RectilinearMesh, Vec3};

    /// A grid of several tasks on 2 threads: every padded index is written exactly once, by the
    /// task whose chunk holds it (chunk i of array a at index first + i), and the reduction sees
    /// every task (the count of values); a one-task grid gives the same.
    #[test]
    fn run_tasks_writes_each_index_once_from_its_own_chunk() {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
        for (cells, several) in [([40, 30, 12], true), ([8, 8, 24], false)] {
            let mesh = RectilinearMesh::uniform(Vec3::zeros(), Vec3::new(1.0, 1.0, 1.0), cells);
            let g = Grid::from_mesh(&mesh).unwrap();
            assert_eq!(!g.one_task(), several, "{cells:?}");
            let (mut a, mut b) = (vec![-1.0; g.len], vec![-1.0; g.len]);
            let count = pool.install(|| {
                run_tasks(
                    &g,
                    [&mut a, &mut b],
                    || 0usize,
                    |x, y| x + y,
                    |first, [a, b]| {
                        for i in 0..a.len() {
                            assert_eq!(a[i], -1.0, "index {} written twice", first + i);
                            a[i] = (first + i) as f64;
                            b[i] = -((first + i) as f64);
                        }
                        a.len()
                    },
                )
            });
            assert_eq!(count, g.len);
            assert!(a.iter().enumerate().all(|(i, &x)| x == i as f64));
            assert!(b.iter().enumerate().all(|(i, &x)| x == -(i as f64)));
        }
    }
}

//! Four f64 lanes for the row kernels, as plain arrays whose element-wise operations LLVM turns
//! into one AVX2 instruction each (two SSE2 instructions in the baseline build).
//!
//! Why not leave it to the loop vectoriser: the rows of the grids we run are short (8 cells on
//! the segregation grid), and the vectorised loop LLVM makes needs 8 or more iterations plus
//! run-time alias checks over the ~30 arrays a face reads, so every row took the scalar path.
//! A kernel written once over `Real` runs on `F4` (rows shorter than four on `f64`); both apply
//! the same IEEE operations in the same order, so a value is bit-identical whichever lane type
//! computed it.

use std::ops::{Add, Div, Mul, Neg, Sub};

use super::padded::Padded;

pub(crate) trait Real:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + Neg<Output = Self>
{
    fn splat(v: f64) -> Self;
    /// The value(s) at padded index i (and the next three for `F4`).
    fn load(p: Padded, i: usize) -> Self;
    /// A scalar function applied per lane (for the rare paths not worth writing lane-wise).
    fn map(self, f: impl Fn(f64) -> f64) -> Self;
}

impl Real for f64 {
    #[inline(always)]
    fn splat(v: f64) -> Self {
        v
    }

    #[inline(always)]
    fn load(p: Padded, i: usize) -> Self {
        p.at(i)
    }

    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        f(self)
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct F4(pub [f64; 4]);

macro_rules! lanewise {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for F4 {
            type Output = F4;
            #[inline(always)]
            fn $f(self, o: F4) -> F4 {
                let (a, b) = (self.0, o.0);
                F4([a[0] $op b[0], a[1] $op b[1], a[2] $op b[2], a[3] $op b[3]])
            }
        }
    };
}
lanewise!(Add, add, +);
lanewise!(Sub, sub, -);
lanewise!(Mul, mul, *);
lanewise!(Div, div, /);

impl Neg for F4 {
    type Output = F4;
    #[inline(always)]
    fn neg(self) -> F4 {
        let a = self.0;
        F4([-a[0], -a[1], -a[2], -a[3]])
    }
}

impl Real for F4 {
    #[inline(always)]
    fn splat(v: f64) -> Self {
        F4([v; 4])
    }

    #[inline(always)]
    fn load(p: Padded, i: usize) -> Self {
        F4(p.at4(i))
    }

    #[inline(always)]
    fn map(self, f: impl Fn(f64) -> f64) -> Self {
        F4(self.0.map(f))
    }
}

impl F4 {
    /// Writes the four lanes to `out[i..i + 4]`.
    #[inline(always)]
    pub fn store(self, out: &mut [f64], i: usize) {
        out[i..i + 4].copy_from_slice(&self.0);
    }
}

/// Visits a row of n values in blocks: `visit(i, true)` for a block of four at i = 0, 4, 8, …
/// and, when n is not a multiple of 4, a last block at n − 4 that overlaps the one before it
/// (recomputing a few values, bit-identically, and revisiting them in order-independent
/// statistics) instead of a scalar tail, so a row of 4 or more cells never takes the scalar path;
/// `visit(i, false)` for each single i when n < 4.
#[inline(always)]
pub(crate) fn for_blocks(n: usize, mut visit: impl FnMut(usize, bool)) {
    if n < 4 {
        for i in 0..n {
            visit(i, false);
        }
        return;
    }
    let mut i = 0;
    while i + 4 <= n {
        visit(i, true);
        i += 4;
    }
    if i < n {
        visit(n - 4, true);
    }
}

/// Fills `out` with `value(first + i)`, in blocks as `for_blocks`.
#[inline(always)]
pub(crate) fn fill_row(out: &mut [f64], first: usize, value4: impl Fn(usize) -> F4, value1: impl Fn(usize) -> f64) {
    for_blocks(
        out.len(),
        #[inline(always)]
        |i, four| {
            if four {
                value4(first + i).store(out, i)
            } else {
                out[i] = value1(first + i)
            }
        },
    );
}

/// For the passes' lane tests: a small uneven grid (rows of 7: full blocks and an overlapping
/// one) and a seeded filler of uniform random values.
#[cfg(test)]
pub(crate) fn test_grid(seed: u64) -> (super::grid::Grid, impl FnMut(&mut Vec<f64>, f64, f64)) {
    use crate::mesh::{RectilinearMesh, Vec3};
    use rand::{Rng, SeedableRng};
    let mesh = RectilinearMesh::uniform(Vec3::zeros(), Vec3::new(0.007, 0.005, 0.004), [7, 5, 4]);
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let fill = move |v: &mut Vec<f64>, lo: f64, hi: f64| v.iter_mut().for_each(|x| *x = rng.gen_range(lo..hi));
    (super::grid::Grid::from_mesh(&mesh).unwrap(), fill)
}

/// For the passes' lane tests: every lane of `block` (computed at padded index f) is the bits
/// of the scalar kernel `one` at f + lane.
#[cfg(test)]
pub(crate) fn assert_lanes_equal(block: F4, one: impl Fn(usize) -> f64, what: &str, f: usize) {
    for l in 0..4 {
        assert_eq!(block.0[l].to_bits(), one(f + l).to_bits(), "{what} at {}", f + l);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overlapping_tail_covers_every_cell_once_in_value() {
        for n in 0..13 {
            let mut out = vec![f64::NAN; n];
            fill_row(
                &mut out,
                10,
                |i| F4([i as f64, (i + 1) as f64, (i + 2) as f64, (i + 3) as f64]),
                |i| i as f64,
            );
            let want: Vec<f64> = (10..10 + n).map(|i| i as f64).collect();
            assert_eq!(out, want, "row of {n}");
        }
    }
}

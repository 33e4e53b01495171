//! Read-only views of padded arrays for the three hot kernels (derive, stresses, update).
//!
//! Why unchecked: with a bounds check on every stencil read LLVM keeps the row loops scalar (each
//! check is a branch to a panic), and those loops are the whole cost of the wc back-end. On the
//! segregation grid (8×8×24) the checked kernels run entirely on scalar instructions.
//!
//! Why it is sound: a view can only be made from an array of exactly `Grid::len` values (checked
//! once per kernel call), and every kernel reads within one cell per axis of a padded position in
//! 1..=n+1 on each axis, and forwards (+stride) only from positions in 1..=n, so every index stays
//! inside the (nx+2)(ny+2)(nz+2) frame. Debug builds check each read anyway.

use super::grid::Grid;

#[derive(Clone, Copy)]
pub(crate) struct Padded<'a> {
    v: &'a [f64],
}

impl<'a> Padded<'a> {
    #[inline]
    pub fn new(v: &'a [f64], g: &Grid) -> Self {
        assert_eq!(v.len(), g.len, "a padded array must hold the whole padded frame");
        Padded { v }
    }

    pub fn three(v: &'a [Vec<f64>; 3], g: &Grid) -> [Self; 3] {
        [Padded::new(&v[0], g), Padded::new(&v[1], g), Padded::new(&v[2], g)]
    }

    #[inline(always)]
    pub fn at(self, i: usize) -> f64 {
        debug_assert!(
            i < self.v.len(),
            "padded read {i} outside the frame of {}",
            self.v.len()
        );
        // SAFETY: see the module comment; `new` pinned the length to the frame.
        unsafe { *self.v.get_unchecked(i) }
    }

    /// The N values from i on (a lane block).
    #[inline(always)]
    pub fn block<const N: usize>(self, i: usize) -> [f64; N] {
        debug_assert!(
            i + N <= self.v.len(),
            "padded read {i}..{} outside the frame of {}",
            i + N,
            self.v.len()
        );
        // SAFETY: as `at`; a block starts at most N − 1 cells before the last cell it needs,
        // and `for_blocks` only asks for blocks that end inside the row.
        unsafe { self.v.as_ptr().add(i).cast::<[f64; N]>().read_unaligned() }
    }

    /// The n values from i on (checked: for the statistics loops, not the stencils).
    #[inline(always)]
    pub fn row(self, i: usize, n: usize) -> &'a [f64] {
        &self.v[i..i + n]
    }
}

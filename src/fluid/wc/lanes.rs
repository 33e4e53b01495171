//! Four and eight f64 lanes for the row kernels, as plain arrays whose element-wise operations
//! LLVM turns into one AVX2 (`F4`) or AVX-512 (`F8`) instruction each (two or four SSE2
//! instructions in the baseline build).
//!
//! Why not leave it to the loop vectoriser: the rows of the grids we run are short (8 cells on
//! the segregation grid), and the vectorised loop LLVM makes needs 8 or more iterations plus
//! run-time alias checks over the ~30 arrays a face reads, so every row would take the scalar
//! path.
//! A kernel written once over `Real` runs on `F8` or `F4` (rows shorter than four on `f64`); all apply
//! the same IEEE operations in the same order, so a value is bit-identical whichever lane type
//! computed it.
//!
//! Why eight lanes: a row of the segregation grid is 8 cells, so on a CPU with AVX-512 a whole
//! row of a field is one instruction instead of two, and the row loops' fixed cost (addresses,
//! the overlapping tail) is paid once (`cargo bench --bench wc_step` with `CFDDEM_WC_LANES=4`
//! against the default measures the gain).

use std::ops::{Add, Div, Mul, Neg, Sub};

use super::padded::Padded;

pub(crate) trait Real:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + Neg<Output = Self>
{
    fn splat(v: f64) -> Self;
    /// The value(s) at padded index i (and the next LANES − 1).
    fn load(p: Padded, i: usize) -> Self;
    /// A scalar function applied per lane (for the rare paths not worth writing lane-wise).
    fn map(self, f: impl Fn(f64) -> f64) -> Self;
    /// Writes the lane(s) to `out[i..]`.
    fn store(self, out: &mut [f64], i: usize);
    /// Lane n.
    fn lane(self, n: usize) -> f64;
    /// The lanes f(0), f(1), …
    #[cfg(test)]
    fn from_fn(f: impl Fn(usize) -> f64) -> Self;
    const LANES: usize;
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

    #[inline(always)]
    fn store(self, out: &mut [f64], i: usize) {
        out[i] = self;
    }

    #[inline(always)]
    fn lane(self, _: usize) -> f64 {
        self
    }

    #[cfg(test)]
    fn from_fn(f: impl Fn(usize) -> f64) -> Self {
        f(0)
    }

    const LANES: usize = 1;
}

/// An array of N lanes with lane-wise arithmetic (`$l` lists the lane indices, written out so
/// that each operator is one expression LLVM vectorises whole).
macro_rules! lanes_type {
    ($name:ident, $n:literal, [$($l:literal),*]) => {
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub(crate) struct $name(pub [f64; $n]);

        lanes_type!(@op $name, Add, add, +, [$($l),*]);
        lanes_type!(@op $name, Sub, sub, -, [$($l),*]);
        lanes_type!(@op $name, Mul, mul, *, [$($l),*]);
        lanes_type!(@op $name, Div, div, /, [$($l),*]);

        impl Neg for $name {
            type Output = $name;
            #[inline(always)]
            fn neg(self) -> $name {
                let a = self.0;
                $name([$(-a[$l]),*])
            }
        }

        impl Real for $name {
            #[inline(always)]
            fn splat(v: f64) -> Self {
                $name([v; $n])
            }

            #[inline(always)]
            fn load(p: Padded, i: usize) -> Self {
                $name(p.block::<$n>(i))
            }

            #[inline(always)]
            fn map(self, f: impl Fn(f64) -> f64) -> Self {
                $name(self.0.map(f))
            }

            #[inline(always)]
            fn store(self, out: &mut [f64], i: usize) {
                out[i..i + $n].copy_from_slice(&self.0);
            }

            #[inline(always)]
            fn lane(self, n: usize) -> f64 {
                self.0[n]
            }

            #[cfg(test)]
            fn from_fn(f: impl Fn(usize) -> f64) -> Self {
                $name(std::array::from_fn(f))
            }

            const LANES: usize = $n;
        }
    };
    (@op $name:ident, $tr:ident, $f:ident, $op:tt, [$($l:literal),*]) => {
        impl $tr for $name {
            type Output = $name;
            #[inline(always)]
            fn $f(self, o: $name) -> $name {
                let (a, b) = (self.0, o.0);
                $name([$(a[$l] $op b[$l]),*])
            }
        }
    };
}
lanes_type!(F4, 4, [0, 1, 2, 3]);
lanes_type!(F8, 8, [0, 1, 2, 3, 4, 5, 6, 7]);

/// The block a row visit computes: one value, four or eight.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Width {
    One,
    Four,
    Eight,
}

/// Whether the kernels should use eight-lane blocks: on CPUs with AVX-512 (where `F8` is one
/// register), unless `CFDDEM_WC_LANES=4` asks for four (to compare the two; same bits).
pub(crate) fn eight_lanes() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        // Once per process: the kernels ask at every call.
        static EIGHT: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
        *EIGHT.get_or_init(|| {
            std::is_x86_feature_detected!("avx512f") && std::env::var("CFDDEM_WC_LANES").map_or(true, |v| v != "4")
        })
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// One rayon task of a pass: its rows from padded index `first`, written to `out`.
pub(crate) trait RowTask {
    type Out<'o>;
    type Ret;
    fn task(&self, first: usize, out: Self::Out<'_>) -> Self::Ret;
}

/// The task compiled for AVX-512 (with `eight_lanes`, whose `F8` blocks it is for), for AVX2,
/// and for the baseline: the same IEEE operations in the same order and no FMA contraction in
/// each, so the results are the same bits on every CPU.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn task_avx512<K: RowTask>(k: &K, first: usize, out: K::Out<'_>) -> K::Ret {
    k.task(first, out)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn task_avx2<K: RowTask>(k: &K, first: usize, out: K::Out<'_>) -> K::Ret {
    k.task(first, out)
}

fn task_baseline<K: RowTask>(k: &K, first: usize, out: K::Out<'_>) -> K::Ret {
    k.task(first, out)
}

/// Runs task `k` with the code for this CPU.
#[inline(always)]
pub(crate) fn run_task<K: RowTask>(eight: bool, k: &K, first: usize, out: K::Out<'_>) -> K::Ret {
    #[cfg(target_arch = "x86_64")]
    {
        if eight {
            // SAFETY: `eight` is only set when the CPU has AVX-512F (`eight_lanes`).
            return unsafe { task_avx512(k, first, out) };
        }
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked just above).
            return unsafe { task_avx2(k, first, out) };
        }
    }
    let _ = eight;
    task_baseline(k, first, out)
}

/// Visits a row of n values in blocks: `visit(i, Four)` for a block of four at i = 0, 4, 8, …
/// and, when n is not a multiple of 4, a last block at n − 4 that overlaps the one before it
/// (recomputing a few values, bit-identically, and revisiting them in order-independent
/// statistics) instead of a scalar tail, so a row of 4 or more cells never takes the scalar path;
/// `visit(i, One)` for each single i when n < 4. With `eight`, rows of 8 or more go in blocks
/// of eight the same way, the tail in one overlapping block of eight, or of four when that covers it.
#[inline(always)]
pub(crate) fn for_blocks(n: usize, eight: bool, mut visit: impl FnMut(usize, Width)) {
    if n < 4 {
        for i in 0..n {
            visit(i, Width::One);
        }
        return;
    }
    let mut i = 0;
    if eight && n >= 8 {
        while i + 8 <= n {
            visit(i, Width::Eight);
            i += 8;
        }
        match n - i {
            0 => {}
            1..=4 => visit(n - 4, Width::Four),
            _ => visit(n - 8, Width::Eight),
        }
        return;
    }
    while i + 4 <= n {
        visit(i, Width::Four);
        i += 4;
    }
    if i < n {
        visit(n - 4, Width::Four);
    }
}

/// `for_blocks` with the block's lane type as the type name `$T` in the body:
/// `blocks!(n, eight, |i, T| body)` compiles `body` for `F8`, `F4` and `f64`.
macro_rules! blocks {
    ($n:expr, $eight:expr, |$i:ident, $T:ident| $body:expr) => {
        $crate::fluid::wc::lanes::for_blocks(
            $n,
            $eight,
            #[inline(always)]
            |$i, width| match width {
                $crate::fluid::wc::lanes::Width::Eight => {
                    type $T = $crate::fluid::wc::lanes::F8;
                    $body
                }
                $crate::fluid::wc::lanes::Width::Four => {
                    type $T = $crate::fluid::wc::lanes::F4;
                    $body
                }
                $crate::fluid::wc::lanes::Width::One => {
                    type $T = f64;
                    $body
                }
            },
        )
    };
}
pub(crate) use blocks;

/// Fills `out` with `value(first + i)` in blocks: `fill_row!(out, first, eight, |f, T| value)`.
macro_rules! fill_row {
    ($out:expr, $first:expr, $eight:expr, |$f:ident, $T:ident| $value:expr) => {{
        let out: &mut [f64] = $out;
        let first: usize = $first;
        $crate::fluid::wc::lanes::blocks!(out.len(), $eight, |i, $T| {
            let $f = first + i;
            let x: $T = $value;
            $crate::fluid::wc::lanes::Real::store(x, out, i)
        })
    }};
}
pub(crate) use fill_row;

/// For the passes' lane tests: a small uneven grid (rows of 11: room for blocks of four and of
/// eight at several offsets) and a seeded filler of uniform random values.
#[cfg(test)]
pub(crate) fn test_grid(seed: u64) -> (super::grid::Grid, impl FnMut(&mut Vec<f64>, f64, f64)) {
    use crate::mesh::{RectilinearMesh, Vec3};
    use rand::{Rng, SeedableRng};
    let mesh = RectilinearMesh::uniform(Vec3::zeros(), Vec3::new(0.011, 0.005, 0.004), [11, 5, 4]);
    let mut rng = rand_pcg::Pcg64::seed_from_u64(seed);
    let fill = move |v: &mut Vec<f64>, lo: f64, hi: f64| v.iter_mut().for_each(|x| *x = rng.gen_range(lo..hi));
    (super::grid::Grid::from_mesh(&mesh).unwrap(), fill)
}

/// For the passes' lane tests: runs `check` at every padded position of `g` where a block of
/// `T::LANES` fits in the row.
#[cfg(test)]
pub(crate) fn for_block_starts<T: Real>(g: &super::grid::Grid, mut check: impl FnMut(usize)) {
    let [nx, ny, nz] = g.n;
    for k in 1..=nz {
        for j in 1..=ny {
            for i in 1..=nx + 1 - T::LANES {
                check(g.at(i, j, k));
            }
        }
    }
}

/// For the passes' lane tests: every lane of `block` (computed at padded index f) is the bits
/// of the scalar kernel `one` at f + lane.
#[cfg(test)]
pub(crate) fn assert_lanes_equal<T: Real>(block: T, one: impl Fn(usize) -> f64, what: &str, f: usize) {
    for l in 0..T::LANES {
        assert_eq!(block.lane(l).to_bits(), one(f + l).to_bits(), "{what} at {}", f + l);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overlapping_tail_covers_every_cell_once_in_value() {
        for eight in [false, true] {
            for n in 0..27 {
                let mut out = vec![f64::NAN; n];
                fill_row!(&mut out, 10, eight, |i, T| T::from_fn(|l| (i + l) as f64));
                let want: Vec<f64> = (10..10 + n).map(|i| i as f64).collect();
                assert_eq!(out, want, "row of {n}, eight lanes {eight}");
            }
        }
    }
}

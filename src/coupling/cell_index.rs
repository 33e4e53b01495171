//! The void-fraction weights by cell: for every cell the (particle, share) entries that reach it,
//! in particle order. A per-cell sum over them adds the same terms in the same order as a serial
//! scatter over the particles does, so the per-cell sums (solid volume, momentum source) can be
//! computed cell by cell in parallel and still be the same bits as the serial scatter on any
//! thread count.
//!
//! The index is built by a counting sort over fixed blocks of particles: each block counts its
//! entries per cell, the counts become each block's write position per cell (cell-major, then
//! block), and each block writes its entries there. The blocks decide only who writes what: the
//! index is the same whatever the thread count or block size.

use rayon::prelude::*;

/// Particles per block of the counting sort, fixed so that the work units do not depend on the
/// thread count: small enough for some 20 blocks on 10,000 particles (two threads share them
/// evenly), large against a block's count row of `cells`.
pub const BLOCK: usize = 512;

#[derive(Clone, Debug, Default)]
pub struct CellIndex {
    /// Cell c's entries are `entries[start[c]..start[c + 1]]`.
    start: Vec<usize>,
    entries: Vec<(usize, f64)>,
    /// Per block and cell: the block's entry count, then its next write position.
    counts: Vec<usize>,
}

/// A pointer to the entries for the blocks' disjoint writes.
struct Entries(*mut (usize, f64));
// SAFETY: the blocks write to disjoint slots (see `rebuild`), nobody reads during the writes.
unsafe impl Sync for Entries {}
unsafe impl Send for Entries {}

impl Entries {
    /// SAFETY: `slot` is in bounds and no other thread touches it during the fill.
    unsafe fn write(&self, slot: usize, e: (usize, f64)) {
        self.0.add(slot).write(e)
    }
}

impl CellIndex {
    /// Cell c's (particle, share) entries in particle order (empty for a cell out of range).
    pub fn cell(&self, c: usize) -> &[(usize, f64)] {
        match (self.start.get(c), self.start.get(c + 1)) {
            (Some(&a), Some(&b)) => &self.entries[a..b],
            _ => &[],
        }
    }

    pub fn cells(&self) -> usize {
        self.start.len().saturating_sub(1)
    }

    /// Rebuilds the index of `weights` (per particle its (cell, share) list, every cell below
    /// `cells`). Allocates only when the cell, block or entry count grows.
    pub fn rebuild(&mut self, cells: usize, weights: &[Vec<(usize, f64)>]) {
        let n = weights.len();
        let counts = self.zeroed_counts(cells, n);
        if cells > 0 {
            counts.par_chunks_mut(cells).enumerate().for_each(|(b, count)| {
                for w in &weights[b * BLOCK..((b + 1) * BLOCK).min(n)] {
                    for &(c, _) in w {
                        count[c] += 1;
                    }
                }
            });
        }
        self.finish(cells, weights);
    }

    /// The per-block count rows for `n` particles on `cells` cells, zeroed: block b (particles
    /// b·BLOCK …) counts its entries of cell c in row b, `[b * cells + c]`, before `finish`.
    pub fn zeroed_counts(&mut self, cells: usize, n: usize) -> &mut [usize] {
        self.counts.clear();
        self.counts.resize(n.div_ceil(BLOCK) * cells, 0);
        &mut self.counts
    }

    /// The index from the counts of `zeroed_counts`, filled in by every block of `weights`.
    pub fn finish(&mut self, cells: usize, weights: &[Vec<(usize, f64)>]) {
        let n = weights.len();
        let blocks = n.div_ceil(BLOCK);
        debug_assert_eq!(self.counts.len(), blocks * cells);
        self.start.clear();
        self.start.resize(cells + 1, 0);
        let mut at = 0;
        for c in 0..cells {
            self.start[c] = at;
            for b in 0..blocks {
                let k = self.counts[b * cells + c];
                self.counts[b * cells + c] = at;
                at += k;
            }
        }
        self.start[cells] = at;
        self.entries.clear();
        self.entries.resize(at, (0, 0.0));
        if cells == 0 {
            return;
        }
        let out = Entries(self.entries.as_mut_ptr());
        let out = &out;
        self.counts.par_chunks_mut(cells).enumerate().for_each(|(b, next)| {
            for (i, w) in weights
                .iter()
                .enumerate()
                .take(((b + 1) * BLOCK).min(n))
                .skip(b * BLOCK)
            {
                for &(c, share) in w {
                    // The positions of block b in cell c are [start, start + count) of the
                    // prefix sum above: no other block and no other entry writes there, and
                    // they are all below `at` (the assert stops counts that do not match the
                    // weights, a caller's bug, from writing out of bounds).
                    assert!(next[c] < at, "the by-cell counts do not match the weights");
                    unsafe { out.write(next[c], (i, share)) };
                    next[c] += 1;
                }
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The index is the plain transpose (cell by cell, particles in order, an entry per
    /// (particle, cell) pair as listed), on any number of threads and across rebuilds of other
    /// sizes.
    #[test]
    fn the_index_is_the_serial_transpose() {
        let cells = 37;
        let mut index = CellIndex::default();
        for n in [0usize, 1, 5, 511, 512, 513, 9000] {
            let weights: Vec<Vec<(usize, f64)>> = (0..n)
                .map(|i| {
                    (0..(i * 7 % 5))
                        .map(|k| ((i * 13 + k * 5) % cells, (i + k) as f64 * 0.25))
                        .collect()
                })
                .collect();
            let mut reference: Vec<Vec<(usize, f64)>> = vec![Vec::new(); cells];
            for (i, w) in weights.iter().enumerate() {
                for &(c, s) in w {
                    reference[c].push((i, s));
                }
            }
            for threads in [1, 2, 3] {
                let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
                pool.install(|| index.rebuild(cells, &weights));
                assert_eq!(index.cells(), cells);
                for (c, r) in reference.iter().enumerate() {
                    assert_eq!(index.cell(c), r.as_slice(), "n {n}, cell {c}, {threads} threads");
                }
            }
        }
    }
}

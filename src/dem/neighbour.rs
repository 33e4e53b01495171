//! Verlet neighbour list built from a cell list, with the contact history of each pair.
//!
//! A half list (i < j), stored CSR by i with each segment sorted by j, so that
//! - each particle's contacts are summed in one fixed order, the list's (as partner j first,
//!   then its own pairs), whoever computes them: the same bits whatever the thread count;
//! - the history of the old list carries over to the new one by a merge of sorted segments.
//! The list is rebuilt only when some particle has moved more than half the skin.
//!
//! Along periodic axes (`periodic`) the cells tile the period exactly and wrap around, and a
//! pair found through a face keeps its shift code in `pair_shift` (empty for a closed box).

use super::huge_pages;
use super::periodic::{self, Axes};
use super::Vec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct NeighbourList {
    pub skin: f64,
    /// Pairs of particle i: `offsets[i]..offsets[i + 1]`.
    pub offsets: Vec<u32>,
    pub pair_i: Vec<u32>,
    pub pair_j: Vec<u32>,
    /// With a periodic axis, each pair's image of j (`periodic::shift_code`: the periods added
    /// to x_j); empty for a closed box.
    pub pair_shift: Vec<u8>,
    /// Mindlin tangential spring of each pair (zero when not in contact).
    pub history: Vec<Vec3>,
    /// The pairs where particle j is the second member: `j_pairs[j_offsets[j]..j_offsets[j + 1]]`.
    pub j_offsets: Vec<u32>,
    pub j_pairs: Vec<u32>,
    /// Positions at the last build.
    reference: Vec<Vec3>,
    pub builds: u64,
    #[serde(skip)]
    scratch: Scratch,
}

#[derive(Clone, Debug, Default)]
struct Scratch {
    cell_of: Vec<u32>,
    cell_start: Vec<u32>,
    cell_items: Vec<u32>,
    /// Position and radius of `cell_items[t]`, in that (cell) order: the candidates of a row
    /// of three cells are one contiguous run.
    sorted: Vec<[f64; 4]>,
    counts: Vec<u32>,
    offsets: Vec<u32>,
    pair_j: Vec<u32>,
    history: Vec<Vec3>,
    /// The pairs found by each block of `BUILD_BLOCK` particles, in list order.
    blocks: Vec<Vec<u32>>,
    /// The same with a periodic axis: j << 5 | shift code.
    periodic_blocks: Vec<Vec<u64>>,
    pair_shift: Vec<u8>,
}

/// The particles of one parallel task of a build.
const BUILD_BLOCK: usize = 512;

/// Lets parallel workers write disjoint, precomputed ranges of one buffer.
#[derive(Clone, Copy)]
pub(crate) struct SharedMut<T>(pub(crate) *mut T);
unsafe impl<T> Send for SharedMut<T> {}
unsafe impl<T> Sync for SharedMut<T> {}

impl<T> SharedMut<T> {
    /// `len` elements from `start`, to write.
    ///
    /// # Safety
    /// In bounds, and no other live reference touches the range.
    #[allow(clippy::mut_from_ref)]
    #[inline(always)]
    pub(crate) unsafe fn slice(&self, start: usize, len: usize) -> &mut [T] {
        std::slice::from_raw_parts_mut(self.0.add(start), len)
    }
}

struct Grid {
    origin: Vec3,
    /// Per axis: the closed axes share one cube's size, a periodic one tiles its period.
    inv_cell: [f64; 3],
    dims: [usize; 3],
}

impl Grid {
    #[inline(always)]
    fn coords(&self, x: &Vec3) -> [usize; 3] {
        let mut c = [0usize; 3];
        for k in 0..3 {
            let f = ((x[k] - self.origin[k]) * self.inv_cell[k]).floor();
            // Particles outside the box land in the border cells: still found, never out of bounds.
            c[k] = if f < 0.0 { 0 } else { (f as usize).min(self.dims[k] - 1) };
        }
        c
    }
    #[inline(always)]
    fn index(&self, c: [usize; 3]) -> usize {
        (c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]
    }
}

/// Stable counting sort of item indices by key into CSR form: the items with key k are
/// `items[start[k]..start[k + 1]]`, in increasing index order. `fill` is scratch.
fn counting_sort(keys: &[u32], buckets: usize, start: &mut Vec<u32>, items: &mut Vec<u32>, fill: &mut Vec<u32>) {
    let chunks = rayon::current_num_threads().min(MAX_SORT_CHUNKS);
    if chunks < 2 || keys.len() < PARALLEL_SORT_MIN {
        return counting_sort_serial(keys, buckets, start, items, fill);
    }
    // Each chunk of keys counts its own buckets, and its items go after those of every
    // earlier chunk in the same bucket: a stable sort, so the same result as the serial one
    // whatever the chunk count.
    let per = keys.len().div_ceil(chunks);
    fill.clear();
    fill.resize(chunks * buckets, 0);
    fill.par_chunks_mut(buckets)
        .zip(keys.par_chunks(per))
        .for_each(|(count, ks)| ks.iter().for_each(|&k| count[k as usize] += 1));
    start.clear();
    start.resize(buckets + 1, 0);
    // Per bucket, the chunks' counts become their first slots (bucket-major, chunk order).
    let mut next = 0u32;
    for b in 0..buckets {
        start[b] = next;
        for c in 0..chunks {
            let slot = &mut fill[c * buckets + b];
            let count = *slot;
            *slot = next;
            next += count;
        }
    }
    start[buckets] = next;
    items.resize(keys.len(), 0);
    let out = SharedMut(items.as_mut_ptr());
    fill.par_chunks_mut(buckets)
        .zip(keys.par_chunks(per))
        .enumerate()
        .for_each(|(c, (slot, ks))| {
            let out = out;
            for (t, &k) in ks.iter().enumerate() {
                let q = &mut slot[k as usize];
                // SAFETY: every slot is handed out once: chunk c's slots in bucket k are its own
                // range, after the earlier chunks' and before the later ones'.
                unsafe { *out.0.add(*q as usize) = (c * per + t) as u32 };
                *q += 1;
            }
        });
}

/// Chunks of a parallel counting sort at most (each holds a count per bucket).
const MAX_SORT_CHUNKS: usize = 8;
/// Keys below which the counting sort runs on one thread.
const PARALLEL_SORT_MIN: usize = 1 << 15;

/// The plain stable counting sort `counting_sort` is held to.
fn counting_sort_serial(keys: &[u32], buckets: usize, start: &mut Vec<u32>, items: &mut Vec<u32>, fill: &mut Vec<u32>) {
    start.clear();
    start.resize(buckets + 1, 0);
    for &k in keys {
        start[k as usize + 1] += 1;
    }
    for k in 0..buckets {
        start[k + 1] += start[k];
    }
    fill.clear();
    fill.extend_from_slice(&start[..buckets]);
    items.resize(keys.len(), 0);
    for (i, &k) in keys.iter().enumerate() {
        items[fill[k as usize] as usize] = i as u32;
        fill[k as usize] += 1;
    }
}

impl NeighbourList {
    /// The list's arrays and its build scratch (kept between builds to avoid reallocating).
    pub(crate) fn memory(&self, r: &mut crate::dem::MemoryReport) {
        use crate::dem::memory::bytes;
        r.add(
            "list pairs (i, j, offsets, j order)",
            bytes(&self.offsets)
                + bytes(&self.pair_i)
                + bytes(&self.pair_j)
                + bytes(&self.pair_shift)
                + bytes(&self.j_offsets)
                + bytes(&self.j_pairs),
        );
        r.add("pair springs", bytes(&self.history));
        r.add("list reference positions", bytes(&self.reference));
        let s = &self.scratch;
        r.add(
            "list build scratch",
            bytes(&s.cell_of)
                + bytes(&s.cell_start)
                + bytes(&s.cell_items)
                + bytes(&s.sorted)
                + bytes(&s.counts)
                + bytes(&s.offsets)
                + bytes(&s.pair_j)
                + bytes(&s.history)
                + bytes(&s.blocks)
                + s.blocks.iter().map(bytes).sum::<usize>()
                + bytes(&s.periodic_blocks)
                + s.periodic_blocks.iter().map(bytes).sum::<usize>()
                + bytes(&s.pair_shift),
        );
    }

    pub fn new(skin: f64) -> Self {
        NeighbourList {
            skin,
            ..Default::default()
        }
    }

    /// Positions at the last build (empty before the first).
    pub fn reference(&self) -> &[Vec3] {
        &self.reference
    }

    /// Drops the positions of the last build, so that the next force evaluation rebuilds the
    /// list (the pairs and their springs stay until then, and carry over).
    pub fn forget_positions(&mut self) {
        self.reference.clear();
    }

    /// After particles were removed: `new_index[i]` is particle i's new index (`u32::MAX`:
    /// removed). The pairs of two remaining particles stay, with their springs, shifts and
    /// `overlap` (one per pair, or empty), renumbered: the order (by i, then j) is kept, since
    /// the numbering keeps the particles' order. A list not built for these particles is
    /// dropped.
    pub fn retain_particles(&mut self, new_index: &[u32], overlap: &mut Vec<f64>) {
        let n = new_index.len();
        let np = self.pair_j.len();
        let m = new_index.iter().filter(|&&q| q != u32::MAX).count();
        if !self.is_built_for(n, overlap) {
            return;
        }
        let with_overlap = overlap.len() == np;
        let with_shift = self.pair_shift.len() == np;
        let mut offsets = vec![0u32; m + 1];
        let mut w = 0;
        for k in 0..np {
            let (i, j) = (new_index[self.pair_i[k] as usize], new_index[self.pair_j[k] as usize]);
            if i == u32::MAX || j == u32::MAX {
                continue;
            }
            self.pair_i[w] = i;
            self.pair_j[w] = j;
            self.history[w] = self.history[k];
            if with_shift {
                self.pair_shift[w] = self.pair_shift[k];
            }
            if with_overlap {
                overlap[w] = overlap[k];
            }
            offsets[i as usize + 1] += 1;
            w += 1;
        }
        for i in 0..m {
            offsets[i + 1] += offsets[i];
        }
        self.pair_i.truncate(w);
        self.pair_j.truncate(w);
        self.history.truncate(w);
        if with_shift {
            self.pair_shift.truncate(w);
        }
        if with_overlap {
            overlap.truncate(w);
        } else {
            overlap.clear();
        }
        self.offsets = offsets;
        counting_sort(
            &self.pair_j,
            m,
            &mut self.j_offsets,
            &mut self.j_pairs,
            &mut self.scratch.counts,
        );
        if self.reference.len() == n {
            let mut q = new_index.iter();
            self.reference.retain(|_| q.next() != Some(&u32::MAX));
        } else {
            self.reference.clear();
        }
    }

    /// Whether the list was built for `n` particles; if not, it is dropped (skin and build
    /// count kept) with the pair `overlap`, so that the next force evaluation builds it anew.
    fn is_built_for(&mut self, n: usize, overlap: &mut Vec<f64>) -> bool {
        let np = self.pair_j.len();
        if self.offsets.len() == n + 1 && self.pair_i.len() == np && self.history.len() == np {
            return true;
        }
        let builds = self.builds;
        *self = NeighbourList::new(self.skin);
        self.builds = builds;
        overlap.clear();
        false
    }

    /// After the particles were put in the order `order` (`order[new] = old`, a permutation):
    /// the same pairs with their springs, shifts and `overlap` (one per pair, or empty),
    /// renumbered and sorted again by (i, j). A pair whose two particles swapped places
    /// (i > j now) is seen from the other side: its spring, which is i's, changes sign, and
    /// its shift (of j's image) is reversed. The positions of the last build move with the
    /// particles, so no rebuild is due. A list not built for these particles is dropped.
    pub fn permute_particles(&mut self, order: &[u32], overlap: &mut Vec<f64>) {
        let n = order.len();
        let np = self.pair_j.len();
        if !self.is_built_for(n, overlap) {
            return;
        }
        let mut new_index = vec![0u32; n];
        for (new, &old) in order.iter().enumerate() {
            new_index[old as usize] = new as u32;
        }
        let with_overlap = overlap.len() == np;
        let with_shift = self.pair_shift.len() == np;
        // Each pair's new (i, j) and whether it is now seen from j's side.
        let renumbered: Vec<(u32, u32, bool)> = (0..np)
            .into_par_iter()
            .with_min_len(4096)
            .map(|k| {
                let (a, b) = (new_index[self.pair_i[k] as usize], new_index[self.pair_j[k] as usize]);
                if a < b {
                    (a, b, false)
                } else {
                    (b, a, true)
                }
            })
            .collect();
        let keys: Vec<u32> = renumbered.iter().map(|r| r.0).collect();
        let (mut offsets, mut by_i) = (Vec::new(), Vec::new());
        counting_sort(&keys, n, &mut offsets, &mut by_i, &mut self.scratch.counts);
        // Within each i, by j.
        {
            let ptr = SharedMut(by_i.as_mut_ptr());
            let offsets = &offsets;
            let renumbered = &renumbered;
            (0..n).into_par_iter().with_min_len(BUILD_BLOCK).for_each(|i| {
                let ptr = ptr;
                let (a, b) = (offsets[i] as usize, offsets[i + 1] as usize);
                // SAFETY: the segments of different i are disjoint ranges of `by_i`.
                unsafe { ptr.slice(a, b - a) }.sort_unstable_by_key(|&k| renumbered[k as usize].1);
            });
        }
        let flip = |k: usize| renumbered[k].2;
        self.pair_i = huge_pages::gather(&keys, &by_i);
        let js: Vec<u32> = renumbered.iter().map(|r| r.1).collect();
        self.pair_j = huge_pages::gather(&js, &by_i);
        let history = std::mem::take(&mut self.history);
        self.history = huge_pages::gather(&history, &by_i);
        self.history
            .par_iter_mut()
            .zip(by_i.par_iter())
            .with_min_len(4096)
            .for_each(|(h, &k)| {
                if flip(k as usize) {
                    *h = -*h;
                }
            });
        if with_shift {
            let shift = std::mem::take(&mut self.pair_shift);
            self.pair_shift = by_i
                .iter()
                .map(|&k| {
                    let c = shift[k as usize];
                    if flip(k as usize) {
                        let s = periodic::shift_of(c);
                        periodic::shift_code([-s[0], -s[1], -s[2]])
                    } else {
                        c
                    }
                })
                .collect();
        }
        if with_overlap {
            *overlap = huge_pages::gather(overlap, &by_i);
        } else {
            overlap.clear();
        }
        self.offsets = offsets;
        counting_sort(
            &self.pair_j,
            n,
            &mut self.j_offsets,
            &mut self.j_pairs,
            &mut self.scratch.counts,
        );
        if self.reference.len() == n {
            self.reference = huge_pages::gather(&self.reference, order);
        } else {
            self.reference.clear();
        }
    }

    /// After `added` particles were appended: they have no pairs until the next build, which
    /// the next force evaluation makes (the positions of the last one are dropped); the
    /// springs of the others carry over it.
    pub fn append_particles(&mut self, added: usize) {
        if self.offsets.is_empty() {
            return;
        }
        let last = *self.offsets.last().unwrap_or(&0);
        self.offsets.extend(std::iter::repeat_n(last, added));
        let last = *self.j_offsets.last().unwrap_or(&0);
        self.j_offsets.extend(std::iter::repeat_n(last, added));
        self.reference.clear();
    }

    pub fn pair_count(&self) -> usize {
        self.pair_j.len()
    }

    /// Whether any particle has moved more than skin/2 since the last build (or none was made).
    pub fn needs_rebuild(&self, position: &[Vec3]) -> bool {
        // No list yet for these particles (none built, or built before an insertion; an empty
        // box still needs its empty list, which inserted particles then extend).
        if self.reference.len() != position.len() || self.offsets.len() != position.len() + 1 {
            return true;
        }
        let half = 0.5 * self.skin;
        let limit = half * half;
        position
            .par_iter()
            .zip(self.reference.par_iter())
            .any(|(x, r)| (x - r).norm_squared() > limit)
    }

    /// Rebuild from the positions; `lo`, `hi` bound the region the cells cover.
    pub fn build(&mut self, position: &[Vec3], radius: &[f64], lo: &Vec3, hi: &Vec3) {
        self.build_periodic(position, radius, lo, hi, [false; 3]);
    }

    /// As `build`, with `lo..hi` the period along each axis of `periodic` (the positions
    /// inside it or near: see `periodic`). A period must be at least twice the reach
    /// (`periodic::check_period`).
    pub fn build_periodic(&mut self, position: &[Vec3], radius: &[f64], lo: &Vec3, hi: &Vec3, periodic: Axes) {
        let n = position.len();
        let r_max = radius.iter().cloned().fold(0.0, f64::max);
        let cutoff = 2.0 * r_max + self.skin;
        let span = hi - lo;
        let mut dims = [1usize; 3];
        for k in 0..3 {
            dims[k] = ((span[k] / cutoff).floor() as usize).clamp(1, 1 << 20);
        }
        // Keep the cell count bounded for sparse clouds in huge boxes.
        while dims[0] * dims[1] * dims[2] > 8 * n.max(1) + 64 {
            for d in dims.iter_mut() {
                *d = (*d / 2).max(1);
            }
        }
        let cell = (0..3).map(|k| span[k] / dims[k] as f64).fold(0.0, f64::max).max(cutoff);
        let mut inv_cell = [1.0 / cell; 3];
        for k in 0..3 {
            if periodic[k] {
                assert!(
                    span[k] >= 2.0 * cutoff,
                    "a period of {:e} m along axis {k} is below twice the reach {cutoff:e} m",
                    span[k]
                );
                inv_cell[k] = dims[k] as f64 / span[k];
            }
        }
        let grid = Grid {
            origin: *lo,
            inv_cell,
            dims,
        };
        let n_cells = dims[0] * dims[1] * dims[2];

        let s = &mut self.scratch;
        // Counting sort of particles by cell; items within a cell stay in index order.
        s.cell_of.resize(n, 0);
        s.cell_of
            .par_iter_mut()
            .zip(position.par_iter())
            .for_each(|(c, x)| *c = grid.index(grid.coords(x)) as u32);
        counting_sort(&s.cell_of, n_cells, &mut s.cell_start, &mut s.cell_items, &mut s.counts);

        s.sorted.resize(n, [0.0; 4]);
        s.sorted
            .par_iter_mut()
            .zip(s.cell_items.par_iter())
            .with_min_len(1024)
            .for_each(|(o, &j)| {
                let x = position[j as usize];
                *o = [x.x, x.y, x.z, radius[j as usize]];
            });

        let skin = self.skin;
        // The candidates of particle i: the 3 × 3 rows of three cells around its own, each row
        // contiguous in cell order (read from `sorted`, not by index from the particle
        // arrays, whose scattered loads the build would wait on). The same test, on the same
        // values, as pair by pair.
        let visit = |i: usize, out: &mut dyn FnMut(u32)| {
            let xi = position[i];
            let ri = radius[i];
            let c = grid.coords(&xi);
            let (x0, x1) = (c[0].saturating_sub(1), (c[0] + 1).min(dims[0] - 1));
            for z in c[2].saturating_sub(1)..=(c[2] + 1).min(dims[2] - 1) {
                for y in c[1].saturating_sub(1)..=(c[1] + 1).min(dims[1] - 1) {
                    let a = s.cell_start[grid.index([x0, y, z])] as usize;
                    let b = s.cell_start[grid.index([x1, y, z]) + 1] as usize;
                    for (&j, xj) in s.cell_items[a..b].iter().zip(&s.sorted[a..b]) {
                        if (j as usize) <= i {
                            continue;
                        }
                        let reach = ri + xj[3] + skin;
                        let d = xi - Vec3::new(xj[0], xj[1], xj[2]);
                        if d.norm_squared() < reach * reach {
                            out(j);
                        }
                    }
                }
            }
        };

        // Along periodic axes the candidates of particle i are the 27 cells around its own,
        // wrapped, each with the shift of j's image (cells of a row are not contiguous then).
        let periodic_any = periodic::any(periodic);
        let table = periodic::shift_table(lo, hi);
        let visit_periodic = |i: usize, out: &mut dyn FnMut(u64)| {
            let xi = position[i];
            let ri = radius[i];
            let c = grid.coords(&xi);
            // Per axis the (cell, periods added to j) of the offsets −1, 0, +1 that exist.
            let mut near = [[(0usize, 0i8); 3]; 3];
            let mut count = [0usize; 3];
            for k in 0..3 {
                let d = dims[k] as i64;
                for o in -1i64..=1 {
                    let q = c[k] as i64 + o;
                    let cell = if !periodic[k] {
                        (0..d).contains(&q).then_some((q, 0))
                    } else if q < 0 {
                        Some((q + d, -1))
                    } else if q >= d {
                        Some((q - d, 1))
                    } else {
                        Some((q, 0))
                    };
                    if let Some((q, shift)) = cell {
                        near[k][count[k]] = (q as usize, shift);
                        count[k] += 1;
                    }
                }
            }
            for &(z, sz) in &near[2][..count[2]] {
                for &(y, sy) in &near[1][..count[1]] {
                    for &(x, sx) in &near[0][..count[0]] {
                        let code = periodic::shift_code([sx, sy, sz]);
                        let t = &table[code as usize];
                        let cell = grid.index([x, y, z]);
                        let (a, b) = (s.cell_start[cell] as usize, s.cell_start[cell + 1] as usize);
                        for (&j, xj) in s.cell_items[a..b].iter().zip(&s.sorted[a..b]) {
                            if (j as usize) <= i {
                                continue;
                            }
                            // As the contact test computes it: x_i − (x_j + t).
                            let reach = ri + xj[3] + skin;
                            let d = xi - Vec3::new(xj[0] + t[0], xj[1] + t[1], xj[2] + t[2]);
                            if d.norm_squared() < reach * reach {
                                out((j as u64) << 5 | code as u64);
                            }
                        }
                    }
                }
            }
        };

        // One visit per particle: each block of particles writes its pairs, each particle's
        // sorted by j, into its own buffer (kept between builds), and the blocks are then
        // copied to their place in the list. Counting first and filling in a second visit
        // would run the cell search twice (a build is ~2 % of a settled 100,000 bed).
        s.counts.resize(n, 0);
        if periodic_any {
            s.periodic_blocks.resize_with(n.div_ceil(BUILD_BLOCK), Vec::new);
            s.periodic_blocks
                .par_iter_mut()
                .zip(s.counts.par_chunks_mut(BUILD_BLOCK))
                .enumerate()
                .for_each(|(b, (pairs, counts))| {
                    pairs.clear();
                    for (t, count) in counts.iter_mut().enumerate() {
                        let first = pairs.len();
                        visit_periodic(b * BUILD_BLOCK + t, &mut |key| pairs.push(key));
                        // By j: a pair has one image within reach (the period is at least
                        // twice the reach), so j is unique.
                        pairs[first..].sort_unstable();
                        *count = (pairs.len() - first) as u32;
                    }
                });
        } else {
            s.blocks.resize_with(n.div_ceil(BUILD_BLOCK), Vec::new);
            s.blocks
                .par_iter_mut()
                .zip(s.counts.par_chunks_mut(BUILD_BLOCK))
                .enumerate()
                .for_each(|(b, (pairs, counts))| {
                    pairs.clear();
                    for (t, count) in counts.iter_mut().enumerate() {
                        let first = pairs.len();
                        visit(b * BUILD_BLOCK + t, &mut |j| pairs.push(j));
                        pairs[first..].sort_unstable();
                        *count = (pairs.len() - first) as u32;
                    }
                });
        }
        s.offsets.clear();
        s.offsets.resize(n + 1, 0);
        for i in 0..n {
            s.offsets[i + 1] = s.offsets[i] + s.counts[i];
        }
        let total = s.offsets[n] as usize;
        huge_pages::resize(&mut s.pair_j, total, 0);
        if periodic_any {
            s.pair_shift.clear();
            s.pair_shift.resize(total, periodic::NO_SHIFT);
            let ptr = SharedMut(s.pair_j.as_mut_ptr());
            let shift = SharedMut(s.pair_shift.as_mut_ptr());
            let offsets = &s.offsets;
            s.periodic_blocks.par_iter().enumerate().for_each(|(b, pairs)| {
                let (ptr, shift) = (ptr, shift);
                let start = offsets[b * BUILD_BLOCK] as usize;
                // SAFETY: as below.
                let (seg, codes) = unsafe { (ptr.slice(start, pairs.len()), shift.slice(start, pairs.len())) };
                for ((j, code), &key) in seg.iter_mut().zip(codes.iter_mut()).zip(pairs) {
                    *j = (key >> 5) as u32;
                    *code = (key & 31) as u8;
                }
            });
        } else {
            s.pair_shift.clear();
            let ptr = SharedMut(s.pair_j.as_mut_ptr());
            let offsets = &s.offsets;
            s.blocks.par_iter().enumerate().for_each(|(b, pairs)| {
                let ptr = ptr;
                // SAFETY: block b's pairs are list entries offsets[b * BUILD_BLOCK]..+len, disjoint
                // from every other block's and inside the buffer (`total` is their sum).
                let seg = unsafe { ptr.slice(offsets[b * BUILD_BLOCK] as usize, pairs.len()) };
                seg.copy_from_slice(pairs);
            });
        }

        // Carry the contact history over: merge each particle's old and new sorted segments.
        huge_pages::resize(&mut s.history, total, Vec3::zeros());
        {
            let old_off = &self.offsets;
            let old_j = &self.pair_j;
            let old_h = &self.history;
            let new_off = &s.offsets;
            let new_j = &s.pair_j;
            let ptr = SharedMut(s.history.as_mut_ptr());
            let have_old = old_off.len() == n + 1;
            (0..n).into_par_iter().for_each(|i| {
                let ptr = ptr;
                let (a, b) = (new_off[i] as usize, new_off[i + 1] as usize);
                // SAFETY: disjoint ranges as above.
                let seg = unsafe { std::slice::from_raw_parts_mut(ptr.0.add(a), b - a) };
                if !have_old {
                    seg.iter_mut().for_each(|h| *h = Vec3::zeros());
                    return;
                }
                let (mut p, q) = (old_off[i] as usize, old_off[i + 1] as usize);
                for (k, &j) in new_j[a..b].iter().enumerate() {
                    while p < q && old_j[p] < j {
                        p += 1;
                    }
                    seg[k] = if p < q && old_j[p] == j {
                        old_h[p]
                    } else {
                        Vec3::zeros()
                    };
                }
            });
        }

        std::mem::swap(&mut self.offsets, &mut s.offsets);
        std::mem::swap(&mut self.pair_j, &mut s.pair_j);
        std::mem::swap(&mut self.history, &mut s.history);
        std::mem::swap(&mut self.pair_shift, &mut s.pair_shift);

        huge_pages::resize(&mut self.pair_i, total, 0);
        {
            let ptr = SharedMut(self.pair_i.as_mut_ptr());
            let offsets = &self.offsets;
            (0..n).into_par_iter().with_min_len(BUILD_BLOCK).for_each(|i| {
                let ptr = ptr;
                let (a, b) = (offsets[i] as usize, offsets[i + 1] as usize);
                // SAFETY: disjoint ranges as above.
                unsafe { ptr.slice(a, b - a) }.fill(i as u32);
            });
        }
        // Transpose: for each j, its pairs in increasing pair index (a fixed summation order).
        counting_sort(&self.pair_j, n, &mut self.j_offsets, &mut self.j_pairs, &mut s.counts);

        self.reference.clear();
        self.reference.extend_from_slice(position);
        self.builds += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The list holds exactly the pairs i < j nearer than r_i + r_j + skin (checked against
    /// every pair, polydisperse, some particles outside the box so that they land in the
    /// border cells), each segment sorted by j, the transpose in increasing pair index, and a
    /// rebuild after a move keeps the springs of the pairs still listed and no others.
    #[test]
    fn the_list_is_every_pair_within_reach_and_history_survives_a_rebuild() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(7);
        let n = 600;
        let (lo, hi) = (Vec3::zeros(), Vec3::new(6.0, 5.0, 4.0));
        let mut x: Vec<Vec3> = (0..n)
            .map(|_| {
                Vec3::new(
                    rng.gen_range(-0.5..6.5),
                    rng.gen_range(-0.5..5.5),
                    rng.gen_range(0.0..4.0),
                )
            })
            .collect();
        let r: Vec<f64> = (0..n).map(|_| rng.gen_range(0.2..0.5)).collect();
        let skin = 0.1;
        let expected = |x: &[Vec3]| -> Vec<(u32, u32)> {
            let mut v = Vec::new();
            for i in 0..n {
                for j in i + 1..n {
                    let reach = r[i] + r[j] + skin;
                    if (x[i] - x[j]).norm_squared() < reach * reach {
                        v.push((i as u32, j as u32));
                    }
                }
            }
            v
        };
        let listed = |nl: &NeighbourList| -> Vec<(u32, u32)> {
            nl.pair_i.iter().copied().zip(nl.pair_j.iter().copied()).collect()
        };

        let mut nl = NeighbourList::new(skin);
        nl.build(&x, &r, &lo, &hi);
        let first = expected(&x);
        assert!(first.len() > 2 * n, "a dense enough cloud ({} pairs)", first.len());
        assert_eq!(listed(&nl), first);
        for i in 0..n {
            let (a, b) = (nl.offsets[i] as usize, nl.offsets[i + 1] as usize);
            assert!(nl.pair_i[a..b].iter().all(|&p| p as usize == i));
        }
        for j in 0..n {
            let ks = &nl.j_pairs[nl.j_offsets[j] as usize..nl.j_offsets[j + 1] as usize];
            assert!(ks.windows(2).all(|w| w[0] < w[1]) && ks.iter().all(|&k| nl.pair_j[k as usize] as usize == j));
        }
        assert_eq!(nl.j_pairs.len(), nl.pair_j.len());

        // A spring per pair, tagged by the pair, then a move and a rebuild.
        let tag = |(i, j): (u32, u32)| Vec3::new(i as f64, j as f64, 1.0);
        for (h, &p) in nl.history.iter_mut().zip(&first) {
            *h = tag(p);
        }
        for xi in &mut x {
            *xi += Vec3::new(
                rng.gen_range(-0.2..0.2),
                rng.gen_range(-0.2..0.2),
                rng.gen_range(-0.2..0.2),
            );
        }
        nl.build(&x, &r, &lo, &hi);
        let second = expected(&x);
        assert_eq!(listed(&nl), second);
        for (h, &p) in nl.history.iter().zip(&second) {
            let kept = first.binary_search(&p).is_ok();
            assert_eq!(*h, if kept { tag(p) } else { Vec3::zeros() }, "pair {p:?}");
        }
    }

    /// With x and z periodic (z only two cells long, so that two offsets reach the same cell
    /// through different faces), the list holds exactly the pairs i < j whose nearest image is
    /// nearer than r_i + r_j + skin, each with that image's shift; a rebuild after the
    /// particles moved and were wrapped keeps the springs of the pairs still listed, whatever
    /// their image now.
    #[test]
    fn a_periodic_list_is_every_nearest_image_within_reach() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(11);
        let n = 500;
        let (lo, hi) = (Vec3::new(-1.0, 0.0, 0.0), Vec3::new(5.0, 5.0, 2.2));
        let axes = [true, false, true];
        let r: Vec<f64> = (0..n).map(|_| rng.gen_range(0.15..0.3)).collect();
        let skin = 0.1;
        let mut x: Vec<Vec3> = (0..n)
            .map(|_| {
                Vec3::new(
                    rng.gen_range(-1.0..5.0),
                    rng.gen_range(-0.3..5.3),
                    rng.gen_range(0.0..2.2),
                )
            })
            .collect();
        let expected = |x: &[Vec3]| -> Vec<(u32, u32, u8)> {
            let mut v = Vec::new();
            for i in 0..n {
                for j in i + 1..n {
                    let d = x[i] - x[j];
                    let s = periodic::nearest_image_shift(&d, &lo, &hi, axes);
                    let t = periodic::shift_table(&lo, &hi)[periodic::shift_code(s) as usize];
                    let d = x[i] - Vec3::new(x[j].x + t[0], x[j].y + t[1], x[j].z + t[2]);
                    let reach = r[i] + r[j] + skin;
                    if d.norm_squared() < reach * reach {
                        v.push((i as u32, j as u32, periodic::shift_code(s)));
                    }
                }
            }
            v
        };
        let listed = |nl: &NeighbourList| -> Vec<(u32, u32, u8)> {
            (0..nl.pair_count())
                .map(|k| (nl.pair_i[k], nl.pair_j[k], nl.pair_shift[k]))
                .collect()
        };
        let mut nl = NeighbourList::new(skin);
        nl.build_periodic(&x, &r, &lo, &hi, axes);
        let first = expected(&x);
        let across = first.iter().filter(|p| p.2 != periodic::NO_SHIFT).count();
        assert!(
            first.len() > n && across > 50,
            "{} pairs, {across} across a face",
            first.len()
        );
        assert_eq!(listed(&nl), first);
        let tag = |(i, j, _): (u32, u32, u8)| Vec3::new(i as f64, j as f64, 1.0);
        for (h, &p) in nl.history.iter_mut().zip(&first) {
            *h = tag(p);
        }
        for xi in &mut x {
            *xi += Vec3::new(
                rng.gen_range(-0.2..0.2),
                rng.gen_range(-0.2..0.2),
                rng.gen_range(-0.2..0.2),
            );
            *xi = periodic::wrap(xi, &lo, &hi, axes);
        }
        nl.build_periodic(&x, &r, &lo, &hi, axes);
        let second = expected(&x);
        assert_eq!(listed(&nl), second);
        let mut kept = 0;
        for (h, &p) in nl.history.iter().zip(&second) {
            let old = first.iter().find(|q| (q.0, q.1) == (p.0, p.1));
            kept += old.is_some() as usize;
            assert_eq!(*h, old.map_or(Vec3::zeros(), |&q| tag(q)), "pair {p:?}");
        }
        let changed = second
            .iter()
            .filter(|p| first.iter().any(|q| (q.0, q.1) == (p.0, p.1) && q.2 != p.2))
            .count();
        assert!(
            kept > n / 2 && changed > 0,
            "{kept} springs kept, {changed} pairs changed image"
        );
    }

    /// Removing particles keeps exactly the pairs of two remaining ones, renumbered, with
    /// their springs and overlaps, in list order, and a consistent transpose.
    #[test]
    fn retaining_particles_keeps_the_remaining_pairs() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
        let n = 300;
        let x: Vec<Vec3> = (0..n)
            .map(|_| {
                Vec3::new(
                    rng.gen_range(0.0..4.0),
                    rng.gen_range(0.0..4.0),
                    rng.gen_range(0.0..4.0),
                )
            })
            .collect();
        let r = vec![0.3; n];
        let mut nl = NeighbourList::new(0.1);
        nl.build(&x, &r, &Vec3::zeros(), &Vec3::repeat(4.0));
        let tag = |i: u32, j: u32| Vec3::new(i as f64, j as f64, 2.0);
        let before: Vec<(u32, u32)> = (0..nl.pair_count()).map(|k| (nl.pair_i[k], nl.pair_j[k])).collect();
        for (k, h) in nl.history.iter_mut().enumerate() {
            *h = tag(before[k].0, before[k].1);
        }
        let mut overlap: Vec<f64> = before.iter().map(|&(i, j)| (i * 1000 + j) as f64).collect();
        let keep: Vec<bool> = (0..n).map(|i| i % 3 != 1).collect();
        let mut new_index = vec![u32::MAX; n];
        let mut old_of = Vec::new();
        for i in 0..n {
            if keep[i] {
                new_index[i] = old_of.len() as u32;
                old_of.push(i as u32);
            }
        }
        nl.retain_particles(&new_index, &mut overlap);
        let expected: Vec<(u32, u32)> = before
            .iter()
            .filter(|&&(i, j)| keep[i as usize] && keep[j as usize])
            .map(|&(i, j)| (new_index[i as usize], new_index[j as usize]))
            .collect();
        let after: Vec<(u32, u32)> = (0..nl.pair_count()).map(|k| (nl.pair_i[k], nl.pair_j[k])).collect();
        assert!(after.len() > 100 && after == expected);
        let m = old_of.len();
        assert_eq!(nl.offsets.len(), m + 1);
        for (k, &(i, j)) in after.iter().enumerate() {
            let (oi, oj) = (old_of[i as usize], old_of[j as usize]);
            assert_eq!(nl.history[k], tag(oi, oj));
            assert_eq!(overlap[k], (oi * 1000 + oj) as f64);
            assert!((nl.offsets[i as usize] as usize..nl.offsets[i as usize + 1] as usize).contains(&k));
        }
        for j in 0..m {
            let ks = &nl.j_pairs[nl.j_offsets[j] as usize..nl.j_offsets[j + 1] as usize];
            assert!(ks.windows(2).all(|w| w[0] < w[1]) && ks.iter().all(|&k| nl.pair_j[k as usize] as usize == j));
        }
        assert_eq!(nl.reference().len(), m);
    }

    /// Permuting the particles gives the list a fresh build at the permuted positions would
    /// give (the same pairs, each segment sorted by j, the transpose by pair index), every
    /// pair keeping its spring (negated where its two particles swapped roles), its overlap,
    /// and its shift (reversed where swapped); the positions of the build move along, so no
    /// rebuild is due. Closed and periodic boxes.
    #[test]
    fn permuting_the_particles_renumbers_every_pair_and_its_spring() {
        for axes in [[false; 3], [true, false, true]] {
            let mut rng = rand_pcg::Pcg64::seed_from_u64(23);
            let n = 400;
            let (lo, hi) = (Vec3::zeros(), Vec3::new(5.0, 4.0, 3.0));
            let x: Vec<Vec3> = (0..n)
                .map(|_| {
                    Vec3::new(
                        rng.gen_range(0.0..5.0),
                        rng.gen_range(0.0..4.0),
                        rng.gen_range(0.0..3.0),
                    )
                })
                .collect();
            let r: Vec<f64> = (0..n).map(|_| rng.gen_range(0.2..0.4)).collect();
            let mut nl = NeighbourList::new(0.1);
            nl.build_periodic(&x, &r, &lo, &hi, axes);
            let np = nl.pair_count();
            // Each pair's spring and overlap tell which pair, and from which side, it is.
            let spring = |i: u32, j: u32| Vec3::new(i as f64, j as f64, (i * 1000 + j) as f64);
            for k in 0..np {
                nl.history[k] = spring(nl.pair_i[k], nl.pair_j[k]);
            }
            let mut overlap: Vec<f64> = (0..np).map(|k| k as f64).collect();
            let before = nl.clone();
            let mut order: Vec<u32> = (0..n as u32).collect();
            for k in (1..n).rev() {
                order.swap(k, rng.gen_range(0..=k));
            }
            nl.permute_particles(&order, &mut overlap);
            let xp: Vec<Vec3> = order.iter().map(|&o| x[o as usize]).collect();
            let rp: Vec<f64> = order.iter().map(|&o| r[o as usize]).collect();
            let mut fresh = NeighbourList::new(0.1);
            fresh.build_periodic(&xp, &rp, &lo, &hi, axes);
            assert_eq!(nl.offsets, fresh.offsets);
            assert_eq!(nl.pair_i, fresh.pair_i);
            assert_eq!(nl.pair_j, fresh.pair_j);
            assert_eq!(nl.pair_shift, fresh.pair_shift);
            assert_eq!(nl.j_offsets, fresh.j_offsets);
            assert_eq!(nl.j_pairs, fresh.j_pairs);
            assert!(!nl.needs_rebuild(&xp), "the build's positions moved with the particles");
            let mut swapped = 0;
            for k in 0..np {
                let (a, b) = (order[nl.pair_i[k] as usize], order[nl.pair_j[k] as usize]);
                let (h, o) = if a < b {
                    (spring(a, b), before.offsets[a as usize]..before.offsets[a as usize + 1])
                } else {
                    swapped += 1;
                    (
                        -spring(b, a),
                        before.offsets[b as usize]..before.offsets[b as usize + 1],
                    )
                };
                assert_eq!(nl.history[k], h, "pair {k}");
                let (lo_, hi_) = (a.min(b), a.max(b));
                let old = o
                    .map(|q| q as usize)
                    .find(|&q| before.pair_i[q] == lo_ && before.pair_j[q] == hi_)
                    .unwrap();
                assert_eq!(overlap[k], old as f64, "pair {k}'s overlap");
            }
            assert!(swapped > np / 4, "a shuffle swaps many pairs ({swapped} of {np})");
        }
    }

    /// The parallel counting sort gives the serial one's starts and items (a stable sort) at
    /// every thread count, for keys spread over few buckets and over many.
    #[test]
    fn the_parallel_counting_sort_is_the_serial_one() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(5);
        for (len, buckets) in [(100_000usize, 7usize), (200_000, 150_000), (40_000, 1)] {
            let keys: Vec<u32> = (0..len).map(|_| rng.gen_range(0..buckets as u32)).collect();
            let (mut s0, mut i0, mut f0) = (Vec::new(), Vec::new(), Vec::new());
            counting_sort_serial(&keys, buckets, &mut s0, &mut i0, &mut f0);
            for threads in [1, 2, 3, 8] {
                let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
                let (mut s1, mut i1, mut f1) = (Vec::new(), Vec::new(), Vec::new());
                pool.install(|| counting_sort(&keys, buckets, &mut s1, &mut i1, &mut f1));
                assert_eq!(s1, s0, "{len} keys, {buckets} buckets, {threads} threads: starts");
                assert_eq!(i1, i0, "{len} keys, {buckets} buckets, {threads} threads: items");
            }
        }
    }
}

//! The contact test of the neighbour list's pairs: which pairs touch this step (their distance
//! vector, squared distance and radii go into the batch for `pair_kernel`) and which contacts
//! ended (their springs are reset). It runs over every list pair of every step, so it is the
//! hottest loop of a dense bed, and it is written twice with the same IEEE operations in the
//! same order: eight pairs per instruction with AVX-512 (whole records transposed, results
//! compressed), and one pair at a time elsewhere. Both give the same batch contents, in the same order.
//!
//! Each call consumes pairs from `from` until the end of the range or until the batch could
//! not take one more block of eight (`ROOM`), and returns where it stopped; the caller then
//! flushes the batch. Where the batch is cut changes no result (see `Batch`).

#[cfg(target_arch = "x86_64")]
use super::pair_gather::transpose8;
use super::pair_kernel::{Batch, CAP};
use crate::dem::{SimdLevel, Vec3};

/// What the test reads of a particle: position and radius, packed in one half cache line.
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(32))]
pub(crate) struct Place {
    pub x: Vec3,
    pub r: f64,
}

// The AVX-512 test reads a record as one aligned 32-byte load: x, y, z, r.
const _: () = assert!(std::mem::size_of::<Place>() == 32 && std::mem::size_of::<Vec3>() == 24);

/// The batch is flushed once fewer than this many slots are free: one block of the vector test.
pub(crate) const ROOM: usize = 8;
const _: () = assert!(CAP >= 2 * ROOM);

/// Which list a test walks, and what it writes besides the batch (`test_pairs::<MODE>`).
pub(crate) mod mode {
    /// The Verlet list: entry e is list pair e.
    pub const LIST: u8 = 0;
    /// As `LIST`, and the pairs nearer than the near gap written to the near list (`NearOut`).
    pub const LIST_AND_NEAR: u8 = 1;
    /// The near list: entry e is list pair `pair_k[e]`.
    pub const NEAR: u8 = 2;
}

/// The pairs a test walks and what it reads of them.
#[derive(Clone, Copy)]
pub(crate) struct PairInputs {
    pub place: *const Place,
    /// Each list pair's overlap at the last step (> 0: the pair was in contact).
    pub overlaps: *const f64,
    /// Entry e is pair (pair_i[e], pair_j[e]): list pair e, or in `mode::NEAR` list pair
    /// `pair_k[e]` (null otherwise).
    pub pair_i: *const u32,
    pub pair_j: *const u32,
    pub pair_k: *const u32,
    /// Prefetched for the partners a little ahead (their `Kin`, read when the batch is
    /// flushed). Their force and torque sums, which take their share then, are not: four
    /// prefetches per pair cost more than the misses they save.
    pub kin: *const u8,
    pub kin_size: usize,
    /// The per-list-pair arrays the batch's contacts read after the test (springs, effective
    /// radius and mass), for `Ahead`.
    pub springs: *const u8,
    pub eff: *const u8,
    /// With a periodic axis, each list pair's shift code (`NeighbourList::pair_shift`) and the
    /// shift of each code (`periodic::shift_table`); null for a closed box.
    pub shift: *const u8,
    pub shifts: *const [f64; 4],
}

/// Per-list-pair arrays read in list order: the overlaps (by the test), the springs and the
/// effective radius and mass (by the batch's gather). Their lines are asked for a little ahead
/// of the test, each once: the hardware's prefetchers, which follow each stream only inside a
/// 4 KiB page and not through gathers, would leave the gathers of the springs and of the
/// effective values waiting on the memory.
/// The next line not yet asked for, per array (byte addresses; 0: from the first entry on).
///
/// Only for large lists (`Ahead::for_pairs`): below ~8 MiB of these arrays (2 MB at 10,000
/// particles, 21 MB at 100,000) the extra instructions cost about what they save. The scalar
/// test (no AVX-512) does without.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Ahead {
    on: bool,
    overlaps: usize,
    springs: usize,
    eff: usize,
}

/// How many entries ahead of the test `Ahead` reaches.
const STREAM_PAIRS_AHEAD: usize = 48;
/// Below this size of the three arrays `Ahead` is off.
const STREAM_MIN_BYTES: usize = 8 << 20;

impl Ahead {
    /// For a list of `pairs` pairs.
    pub fn for_pairs(pairs: usize) -> Self {
        Ahead {
            on: pairs * (8 + 24 + 16) > STREAM_MIN_BYTES,
            ..Default::default()
        }
    }

    /// Asks for the lines of the three arrays up to list pair `k`'s entries.
    #[inline(always)]
    unsafe fn reach(&mut self, inp: &PairInputs, k: usize) {
        let line = |a: usize| a & !63;
        let go = |next: &mut usize, base: *const u8, size: usize| {
            let last = line(base as usize + k * size + size - 1);
            // A few lines per call (eight entries apart); at the first call (`next` 0) and
            // where the near list skips many list pairs, the stream starts at the entry
            // instead of asking for the lines between.
            if last > *next + 16 * 64 {
                *next = line(base as usize + k * size);
            }
            while *next <= last {
                prefetch(*next as *const u8);
                *next += 64;
            }
        };
        go(&mut self.overlaps, inp.overlaps as *const u8, 8);
        go(&mut self.springs, inp.springs, 24);
        go(&mut self.eff, inp.eff, 16);
    }
}

/// Where `mode::LIST_AND_NEAR` writes the near list: entry `len` onwards, one per list pair
/// whose gap is below `gap` (the arrays hold at least as many entries past `len` as pairs
/// are tested).
pub(crate) struct NearOut {
    pub k: *mut u32,
    pub i: *mut u32,
    pub j: *mut u32,
    pub len: usize,
    pub gap: f64,
}

impl PairInputs {
    #[inline(always)]
    unsafe fn prefetch_partner(&self, j: usize) {
        prefetch(self.place.add(j) as *const u8);
        prefetch(self.kin.add(j * self.kin_size));
        prefetch(self.kin.add(j * self.kin_size + 64));
    }
}

/// How far ahead in the list the test asks for a partner's records: the partner of a pair a
/// few ahead is mostly met for the first time this step (it lies a layer above), its records
/// come from L2 or L3, and the hardware does not foresee this pattern of jumps.
const PREFETCH_PAIRS_AHEAD: usize = 16;

/// Tests entries `from..to` (see the module doc) of the list `MODE` says, eight at a time at
/// `SimdLevel::Avx512`, one at a time below; with PERIODIC (image pairs: `inp.shift` and
/// `inp.shifts` valid for every list pair of the entries) one at a time. Returns the first
/// entry not tested.
///
/// # Safety
/// The pointers of `inp` are valid for every entry of `from..to` and every pair and particle
/// index they hold; with `mode::LIST_AND_NEAR`, those of `near` too (see `NearOut`); the
/// list's pair count is at most `i32::MAX` (the vector test's pair lanes); `batch.len` and `batch.ended_len` are at most `CAP - ROOM`; `simd` is available on this CPU.
#[inline(always)]
pub(crate) unsafe fn test_pairs<const MODE: u8, const PERIODIC: bool>(
    inp: &PairInputs,
    from: usize,
    to: usize,
    batch: &mut Batch,
    near: &mut NearOut,
    ahead: &mut Ahead,
    simd: SimdLevel,
) -> usize {
    debug_assert!(batch.len <= CAP - ROOM && batch.ended_len <= CAP - ROOM);
    if PERIODIC {
        // Image pairs: one pair at a time at every level (the same batch, so the same bits).
        return test_pairs_periodic::<MODE>(inp, from, to, batch, near);
    }
    #[cfg(target_arch = "x86_64")]
    {
        if simd == SimdLevel::Avx512 {
            return test_pairs_avx512::<MODE>(inp, from, to, batch, near, ahead);
        }
    }
    let _ = (simd, ahead);
    test_pairs_closed::<MODE>(inp, from, to, batch, near)
}

/// Asks the cache for the line at `p` (a hint: no fault, no effect on results).
#[inline(always)]
pub(crate) fn prefetch(p: *const u8) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch never faults, whatever the address.
    unsafe {
        std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(p as *const i8)
    };
    #[cfg(not(target_arch = "x86_64"))]
    let _ = p;
}

/// `test_pairs_scalar` of a closed box.
#[inline(never)]
unsafe fn test_pairs_closed<const MODE: u8>(
    inp: &PairInputs,
    from: usize,
    to: usize,
    batch: &mut Batch,
    near: &mut NearOut,
) -> usize {
    test_pairs_scalar::<MODE, false>(inp, from, to, batch, near)
}

/// `test_pairs_scalar` of image pairs, kept apart from the closed box's hot code (`cold`
/// places it elsewhere in the binary).
#[cold]
#[inline(never)]
unsafe fn test_pairs_periodic<const MODE: u8>(
    inp: &PairInputs,
    from: usize,
    to: usize,
    batch: &mut Batch,
    near: &mut NearOut,
) -> usize {
    test_pairs_scalar::<MODE, true>(inp, from, to, batch, near)
}

/// One pair at a time. Each pair is written into the batch's next slot and the slot kept only
/// if the two touch (no branch on the contact test, which would mispredict half the time);
/// the counts stay in registers (kept in the struct, each pair would wait for the store of
/// the one before). With PERIODIC, j's position is its image x_j + t, t the pair's shift.
#[inline(always)]
unsafe fn test_pairs_scalar<const MODE: u8, const PERIODIC: bool>(
    inp: &PairInputs,
    from: usize,
    to: usize,
    batch: &mut Batch,
    near: &mut NearOut,
) -> usize {
    let (mut len, mut ended_len, mut near_len) = (batch.len, batch.ended_len, near.len);
    let mut e = from;
    while e < to && len <= CAP - ROOM && ended_len <= CAP - ROOM {
        let (i, j) = (*inp.pair_i.add(e) as usize, *inp.pair_j.add(e) as usize);
        let k = if MODE == mode::NEAR {
            *inp.pair_k.add(e) as usize
        } else {
            e
        };
        debug_assert!(i < j, "the list holds each pair once, i < j");
        if e + PREFETCH_PAIRS_AHEAD < to {
            inp.prefetch_partner(*inp.pair_j.add(e + PREFETCH_PAIRS_AHEAD) as usize);
        }
        let (pi, pj, overlap) = (&*inp.place.add(i), &*inp.place.add(j), *inp.overlaps.add(k));
        let (xj, yj, zj) = if PERIODIC {
            let t = &*inp.shifts.add(*inp.shift.add(k) as usize);
            (pj.x.x + t[0], pj.x.y + t[1], pj.x.z + t[2])
        } else {
            (pj.x.x, pj.x.y, pj.x.z)
        };
        let (dx, dy, dz) = (pi.x.x - xj, pi.x.y - yj, pi.x.z - zj);
        let dist2 = dx * dx + dy * dy + dz * dz;
        let sum_r = pi.r + pj.r;
        let apart = dist2 >= sum_r * sum_r;
        let s = len & (CAP - 1);
        batch.pair[s] = k as u32;
        batch.i[s] = i as u32;
        batch.j[s] = j as u32;
        batch.dx[s] = dx;
        batch.dy[s] = dy;
        batch.dz[s] = dz;
        batch.dist2[s] = dist2;
        batch.ri[s] = pi.r;
        batch.rj[s] = pj.r;
        len = s + (!apart) as usize;
        let ended = apart & (overlap > 0.0);
        let x = ended_len & (CAP - 1);
        batch.ended[x] = k as u32;
        ended_len = x + ended as usize;
        if MODE == mode::LIST_AND_NEAR {
            let reach = sum_r + near.gap;
            *near.k.add(near_len) = k as u32;
            *near.i.add(near_len) = i as u32;
            *near.j.add(near_len) = j as u32;
            near_len += (dist2 < reach * reach) as usize;
        }
        e += 1;
    }
    batch.len = len;
    batch.ended_len = ended_len;
    near.len = near_len;
    e
}

/// Eight pairs per block: the records of both sides read and transposed, the test as eight
/// lanes, and the touching lanes' values compressed into the batch's next slots (in list
/// order, as the scalar test writes them). The comparisons are the ordered ones of Rust's `>=` and `>`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl")]
unsafe fn test_pairs_avx512<const MODE: u8>(
    inp: &PairInputs,
    from: usize,
    to: usize,
    batch: &mut Batch,
    near: &mut NearOut,
    ahead: &mut Ahead,
) -> usize {
    use std::arch::x86_64::*;
    let (mut len, mut ended_len) = (batch.len, batch.ended_len);
    let lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    let zero = _mm512_setzero_pd();
    let mut e = from;
    while e < to && len <= CAP - ROOM && ended_len <= CAP - ROOM {
        let n = (to - e).min(8);
        let m: __mmask8 = (0xffu32 >> (8 - n)) as u8;
        for p in e + PREFETCH_PAIRS_AHEAD..(e + PREFETCH_PAIRS_AHEAD + n).min(to) {
            inp.prefetch_partner(*inp.pair_j.add(p) as usize);
        }
        if ahead.on {
            let far = (e + STREAM_PAIRS_AHEAD + n).min(to) - 1;
            ahead.reach(
                inp,
                if MODE == mode::NEAR {
                    *inp.pair_k.add(far) as usize
                } else {
                    far
                },
            );
        }
        let vi = _mm256_maskz_loadu_epi32(m, inp.pair_i.add(e) as *const i32);
        let vj = _mm256_maskz_loadu_epi32(m, inp.pair_j.add(e) as *const i32);
        // The list pairs: their index, for the overlap and the batch (the pair count fits i32).
        let ks = if MODE == mode::NEAR {
            _mm256_maskz_loadu_epi32(m, inp.pair_k.add(e) as *const i32)
        } else {
            _mm256_add_epi32(_mm256_set1_epi32(e as i32), lane)
        };
        // Both sides' records read whole (one 32-byte load each) and transposed into the eight
        // rows x_i, y_i, z_i, r_i, x_j, y_j, z_j, r_j: faster than eight eight-lane gathers.
        // Lanes past `n` read the last pair again (valid indices; `m` keeps them out of every
        // result).
        let mut records = [zero; 8];
        for (t, record) in records.iter_mut().enumerate() {
            let p = e + t.min(n - 1);
            let (i, j) = (*inp.pair_i.add(p) as usize, *inp.pair_j.add(p) as usize);
            let a = _mm256_load_pd(inp.place.add(i) as *const f64);
            let b = _mm256_load_pd(inp.place.add(j) as *const f64);
            *record = _mm512_insertf64x4::<1>(_mm512_castpd256_pd512(a), b);
        }
        let [xi, yi, zi, ri, xj, yj, zj, rj] = transpose8(&records);
        let overlap = if MODE == mode::NEAR {
            _mm512_mask_i32gather_pd::<8>(zero, m, ks, inp.overlaps)
        } else {
            _mm512_maskz_loadu_pd(m, inp.overlaps.add(e))
        };
        let (dx, dy, dz) = (_mm512_sub_pd(xi, xj), _mm512_sub_pd(yi, yj), _mm512_sub_pd(zi, zj));
        let dist2 = _mm512_add_pd(
            _mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)),
            _mm512_mul_pd(dz, dz),
        );
        let sum_r = _mm512_add_pd(ri, rj);
        let apart = _mm512_mask_cmp_pd_mask::<_CMP_GE_OQ>(m, dist2, _mm512_mul_pd(sum_r, sum_r));
        let touch = m & !apart;
        let ended = apart & _mm512_cmp_pd_mask::<_CMP_GT_OQ>(overlap, zero);
        if MODE == mode::LIST_AND_NEAR {
            // Compressing stores to memory: a full store could reach past the member's part of
            // the near list (a build step is one in many, so their cost does not matter).
            let reach = _mm512_add_pd(sum_r, _mm512_set1_pd(near.gap));
            let is_near = _mm512_mask_cmp_pd_mask::<_CMP_LT_OQ>(m, dist2, _mm512_mul_pd(reach, reach));
            _mm256_mask_compressstoreu_epi32(near.k.add(near.len) as *mut i32, is_near, ks);
            _mm256_mask_compressstoreu_epi32(near.i.add(near.len) as *mut i32, is_near, vi);
            _mm256_mask_compressstoreu_epi32(near.j.add(near.len) as *mut i32, is_near, vj);
            near.len += is_near.count_ones() as usize;
        }
        // Compressed in registers and stored whole (ROOM slots are free past `len`): faster
        // than compressing stores to memory.
        let put_u32 = |dst: *mut u32, mask: __mmask8, v: __m256i| {
            _mm256_storeu_si256(dst as *mut __m256i, _mm256_maskz_compress_epi32(mask, v))
        };
        let put_f64 = |dst: *mut f64, v: __m512d| _mm512_storeu_pd(dst, _mm512_maskz_compress_pd(touch, v));
        put_u32(batch.pair.as_mut_ptr().add(len), touch, ks);
        put_u32(batch.i.as_mut_ptr().add(len), touch, vi);
        put_u32(batch.j.as_mut_ptr().add(len), touch, vj);
        put_f64(batch.dx.as_mut_ptr().add(len), dx);
        put_f64(batch.dy.as_mut_ptr().add(len), dy);
        put_f64(batch.dz.as_mut_ptr().add(len), dz);
        put_f64(batch.dist2.as_mut_ptr().add(len), dist2);
        put_f64(batch.ri.as_mut_ptr().add(len), ri);
        put_f64(batch.rj.as_mut_ptr().add(len), rj);
        put_u32(batch.ended.as_mut_ptr().add(ended_len), ended, ks);
        len += touch.count_ones() as usize;
        ended_len += ended.count_ones() as usize;
        e += n;
    }
    batch.len = len;
    batch.ended_len = ended_len;
    e
}

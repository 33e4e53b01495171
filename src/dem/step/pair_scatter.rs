//! The hand-out of a batch's results: each contact's force and torques added to the running
//! sums of its two particles, j's share (−F, −r_j n × F_t) and i's (+F, −r_i n × F_t), in
//! list order. Written twice with the same IEEE operations in the same order: with AVX-512 a
//! particle's sum is one 64-byte vector (one load, one add, one store per share, after a
//! transpose of eight contacts' results), elsewhere component by component; both leave the
//! same bits.
//!
//! Component by component the hand-out costs some sixty instructions per contact (six loads,
//! six adds and six stores per side, the results' loads, the index arithmetic), the most of
//! any stage.
//!
//! The order: a particle's shares as partner j (pairs (h, q), h < q) come before its own pairs
//! (q, j) in the list, which is sorted by i; so adding, block by block of eight contacts,
//! first the block's j shares and then its i shares gives every sum its shares in list order,
//! the order of one pass over the list (and of `finish_deferred`).

#[cfg(target_arch = "x86_64")]
use super::pair_gather::transpose8;
use super::pair_gather::RECORD_SHIFT;
use super::pair_kernel::{Batch, CAP};
use crate::dem::SimdLevel;

/// Adds the batch's contacts `0..len` to the sums: particle q's sum is the eight f64 at
/// `sums + (q << RECORD_SHIFT)`: the force (three), the torque (three) and two values that
/// must stay as they are (they are added +0.0, so they must not be −0.0). j's sum takes the
/// share of contact `s` unless bit `s` of `keep_j` is set (the caller keeps that share); i's
/// sum always takes its share.
///
/// # Safety
/// Every particle index of the batch's contacts has a sum at that address, 64-byte aligned,
/// that nothing else reads or writes meanwhile; `simd` is available on this CPU.
#[inline(always)]
pub(crate) unsafe fn hand_out(batch: &Batch, sums: *mut f64, simd: SimdLevel, keep_j: u64) {
    #[cfg(target_arch = "x86_64")]
    {
        if simd == SimdLevel::Avx512 {
            return hand_out_avx512(batch, sums, keep_j);
        }
    }
    let _ = simd;
    hand_out_scalar(batch, sums, keep_j)
}

/// One pass in list order: each contact's j share, then its i share (by the order argument of
/// the module doc, the same sequence per sum as the vector blocks').
#[inline(always)]
unsafe fn hand_out_scalar(b: &Batch, sums: *mut f64, keep_j: u64) {
    for s in 0..b.len.min(CAP) {
        let f = [b.fx[s], b.fy[s], b.fz[s]];
        let arm = [b.cx[s], b.cy[s], b.cz[s]];
        if keep_j >> s & 1 == 0 {
            let p = sums.add((b.j[s] as usize) << RECORD_SHIFT);
            let mrj = -b.rj[s];
            for a in 0..3 {
                *p.add(a) -= f[a];
                *p.add(3 + a) += arm[a] * mrj;
            }
        }
        let p = sums.add((b.i[s] as usize) << RECORD_SHIFT);
        let mri = -b.ri[s];
        for a in 0..3 {
            *p.add(a) += f[a];
            *p.add(3 + a) += arm[a] * mri;
        }
    }
}

/// Eight contacts per block: their results (fx, fy, fz, cx, cy, cz) transposed into one
/// vector per contact, [fx, fy, fz, cx, cy, cz, 0, 0]; each share is then that vector with
/// the force's sign flipped (j) or not (i) and the arm scaled by −r, added to the sum. x − y
/// is x + (−y) in IEEE arithmetic, and the sign flip is exact: the same bits as
/// `hand_out_scalar`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn hand_out_avx512(b: &Batch, sums: *mut f64, keep_j: u64) {
    use std::arch::x86_64::*;
    const ARM: __mmask8 = 0b0011_1000;
    let len = b.len.min(CAP);
    let zero = _mm512_setzero_pd();
    let sign = _mm512_set_epi64(0, 0, 0, 0, 0, i64::MIN, i64::MIN, i64::MIN);
    let mut s0 = 0;
    while s0 < len {
        let row = |a: &[f64; CAP]| _mm512_loadu_pd(a.as_ptr().add(s0));
        let (r0, r1, r2, r3, r4, r5) = (row(&b.fx), row(&b.fy), row(&b.fz), row(&b.cx), row(&b.cy), row(&b.cz));
        // One vector per contact (rows 6 and 7 zero).
        let rec = transpose8(&[r0, r1, r2, r3, r4, r5, zero, zero]);
        let count = (len - s0).min(8);
        for (t, &a) in rec.iter().enumerate() {
            let s = s0 + t;
            if t < count && keep_j >> s & 1 == 0 {
                let p = sums.add((b.j[s] as usize) << RECORD_SHIFT);
                let neg = _mm512_castsi512_pd(_mm512_xor_si512(_mm512_castpd_si512(a), sign));
                let share = _mm512_mask_mul_pd(neg, ARM, a, _mm512_set1_pd(-b.rj[s]));
                _mm512_store_pd(p, _mm512_add_pd(_mm512_load_pd(p), share));
            }
        }
        for (t, &a) in rec.iter().enumerate() {
            let s = s0 + t;
            if t < count {
                let p = sums.add((b.i[s] as usize) << RECORD_SHIFT);
                let share = _mm512_mask_mul_pd(a, ARM, a, _mm512_set1_pd(-b.ri[s]));
                _mm512_store_pd(p, _mm512_add_pd(_mm512_load_pd(p), share));
            }
        }
        s0 += 8;
    }
}

/// Writes each contact's new spring to `springs` (three f64 per list pair) and its overlap to
/// `overlaps` (one per list pair), at its list pair's place. The same values at every level.
///
/// # Safety
/// Every list pair index of the batch's contacts is within both arrays, which nothing else
/// reads or writes meanwhile; `simd` is available on this CPU.
#[inline(always)]
pub(crate) unsafe fn keep_pairs(batch: &Batch, springs: *mut f64, overlaps: *mut f64, simd: SimdLevel) {
    #[cfg(target_arch = "x86_64")]
    {
        if simd == SimdLevel::Avx512 {
            return keep_pairs_avx512(batch, springs, overlaps);
        }
    }
    let _ = simd;
    for s in 0..batch.len.min(CAP) {
        let k = batch.pair[s] as usize;
        let spring = springs.add(3 * k);
        *spring = batch.sx[s];
        *spring.add(1) = batch.sy[s];
        *spring.add(2) = batch.sz[s];
        *overlaps.add(k) = batch.delta[s];
    }
}

/// Eight contacts per block: the spring rows transposed into one [sx, sy, sz, ·] per contact,
/// each stored by one three-lane store instead of three.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl")]
unsafe fn keep_pairs_avx512(b: &Batch, springs: *mut f64, overlaps: *mut f64) {
    use std::arch::x86_64::*;
    let len = b.len.min(CAP);
    // Contacts 0 and 2 (or 1 and 3) of the unpacked pairs, and 4 and 6 (5 and 7).
    let (first, second) = (
        _mm512_setr_epi64(0, 1, 8, 9, 2, 3, 10, 11),
        _mm512_setr_epi64(4, 5, 12, 13, 6, 7, 14, 15),
    );
    let mut s0 = 0;
    while s0 < len {
        let row = |a: &[f64; CAP]| _mm512_loadu_pd(a.as_ptr().add(s0));
        let (x, y, z) = (row(&b.sx), row(&b.sy), row(&b.sz));
        let (xy_even, xy_odd) = (_mm512_unpacklo_pd(x, y), _mm512_unpackhi_pd(x, y));
        let (zz_even, zz_odd) = (_mm512_unpacklo_pd(z, z), _mm512_unpackhi_pd(z, z));
        let c02 = _mm512_permutex2var_pd(xy_even, first, zz_even);
        let c46 = _mm512_permutex2var_pd(xy_even, second, zz_even);
        let c13 = _mm512_permutex2var_pd(xy_odd, first, zz_odd);
        let c57 = _mm512_permutex2var_pd(xy_odd, second, zz_odd);
        let rec = [
            _mm512_castpd512_pd256(c02),
            _mm512_castpd512_pd256(c13),
            _mm512_extractf64x4_pd::<1>(c02),
            _mm512_extractf64x4_pd::<1>(c13),
            _mm512_castpd512_pd256(c46),
            _mm512_castpd512_pd256(c57),
            _mm512_extractf64x4_pd::<1>(c46),
            _mm512_extractf64x4_pd::<1>(c57),
        ];
        let count = (len - s0).min(8);
        for (t, &spring) in rec.iter().enumerate().take(count) {
            let k = b.pair[s0 + t] as usize;
            _mm256_mask_storeu_pd(springs.add(3 * k), 0b0111, spring);
            *overlaps.add(k) = b.delta[s0 + t];
        }
        s0 += 8;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// A batch of 61 contacts among 12 particles in list order (grouped by i, i < j, so runs of
    /// the same i and partners met several times), results of both signs and zeros, some
    /// partners kept: every level adds the same bits, in the order of one pass over the
    /// contacts (j's share, then i's, as the sweep's `hand_out_rolling` adds them), and stores
    /// the same springs and overlaps.
    #[test]
    fn every_level_hands_out_the_same_bits_in_list_order() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(5);
        let mut b = Batch::new();
        let n = 12;
        let mut s = 0;
        for i in 0..n - 1 {
            for j in i + 1..n {
                if s < 61 && rng.gen::<f64>() < 0.9 {
                    (b.i[s], b.j[s], b.pair[s]) = (i as u32, j as u32, (3 * s + 1) as u32);
                    s += 1;
                }
            }
        }
        b.len = s;
        assert!(s == 61);
        let mut value = || match rng.gen_range(0..8) {
            0 => 0.0,
            _ => (rng.gen::<f64>() - 0.5) * 10f64.powi(rng.gen_range(-6..2)),
        };
        for c in 0..CAP {
            (b.fx[c], b.fy[c], b.fz[c]) = (value(), value(), value());
            (b.cx[c], b.cy[c], b.cz[c]) = (value(), value(), value());
            (b.sx[c], b.sy[c], b.sz[c], b.delta[c]) = (value(), value(), value(), value());
            (b.ri[c], b.rj[c]) = (1e-3 * (1.0 + value().abs()), 1e-3 * (1.0 + value().abs()));
        }
        let keep_j = 0x0101_0000_8000_2004u64;
        // Sums as the engine's records: 16 f64 apart, at 64-byte boundaries.
        #[repr(C, align(64))]
        #[derive(Clone, Copy)]
        struct Line([f64; 8]);
        let start = |q: usize| Line([q as f64 * 0.25 - 1.0, 2.0, -3.0, 0.5, q as f64, -0.125, 7.0, 0.0]);
        let mut want: Vec<[Line; 2]> = (0..n).map(|q| [start(q), Line([0.0; 8])]).collect();
        for c in 0..b.len {
            let (i, j) = (b.i[c] as usize, b.j[c] as usize);
            let f = [b.fx[c], b.fy[c], b.fz[c]];
            let arm = [b.cx[c], b.cy[c], b.cz[c]];
            if keep_j >> c & 1 == 0 {
                for a in 0..3 {
                    want[j][0].0[a] -= f[a];
                    want[j][0].0[3 + a] += arm[a] * -b.rj[c];
                }
            }
            for a in 0..3 {
                want[i][0].0[a] += f[a];
                want[i][0].0[3 + a] += arm[a] * -b.ri[c];
            }
        }
        let bits = |r: &[[Line; 2]]| {
            r.iter()
                .flat_map(|l| l[0].0.iter().map(|x| x.to_bits()))
                .collect::<Vec<_>>()
        };
        for level in SimdLevel::ALL.into_iter().filter(|l| l.available()) {
            let mut got: Vec<[Line; 2]> = (0..n).map(|q| [start(q), Line([0.0; 8])]).collect();
            let (mut springs, mut overlaps) = (vec![9.0; 3 * 3 * CAP + 3], vec![9.0; 3 * CAP + 1]);
            // SAFETY: every particle of the batch has its line, every pair its entries.
            unsafe {
                hand_out(&b, got.as_mut_ptr() as *mut f64, level, keep_j);
                keep_pairs(&b, springs.as_mut_ptr(), overlaps.as_mut_ptr(), level);
            }
            assert!(
                bits(&got) == bits(&want),
                "{level}: the sums differ from one pass in order"
            );
            for c in 0..CAP {
                let k = 3 * c + 1;
                let (spring, overlap) = (&springs[3 * k..3 * k + 3], overlaps[k]);
                if c < b.len {
                    assert!(
                        spring == [b.sx[c], b.sy[c], b.sz[c]] && overlap == b.delta[c],
                        "{level}: contact {c}"
                    );
                } else {
                    assert!(
                        spring == [9.0; 3] && overlap == 9.0,
                        "{level}: wrote past the batch at {c}"
                    );
                }
            }
        }
    }
}

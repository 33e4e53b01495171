//! The rest of the pair kernel's inputs for the contacts the test put into a batch: each side's
//! predicted velocity and spin (from the particles' records), the pair's tangential spring and
//! its effective radius and mass (per list pair). Written twice with the same IEEE operations
//! in the same order: eight contacts per block with AVX-512 (whole records read and
//! transposed), one at a time elsewhere; both fill the batch with the same bits.
//!
//! One contact at a time this loop takes about fifty instructions per contact (seventeen loads,
//! eleven stores, the index arithmetic), a fifth of the flush's.

use super::pair_kernel::{Batch, CAP};
use crate::dem::{SimdLevel, Vec3};

/// Where the gather reads. Particle q's record starts `q << RECORD_SHIFT` f64 after `kin`,
/// with v at `V` and ω at `W` (f64 offsets in the record).
pub(crate) struct ContactInputs {
    pub kin: *const f64,
    /// Each list pair's spring (`NeighbourList::history`).
    pub springs: *const Vec3,
    /// Each list pair's effective radius and mass (`effective::effective`).
    pub eff: *const [f64; 2],
}

/// log2 of a particle record's size in f64 (`records::PackedParticle`: 128 bytes).
pub(crate) const RECORD_SHIFT: u32 = 4;
/// The offsets of v and ω in a record (f64).
pub(crate) const V: usize = 0;
pub(crate) const W: usize = 4;

/// Fills `dvx..dvz` (v_i − v_j), `wsx..wsz` (ω_i r_i + ω_j r_j), `sx..sz`, `r_eff`, `m_eff` of
/// the batch's contacts `0..len` (at `SimdLevel::Avx512` also the slots up to the next
/// multiple of eight, with values of no use).
///
/// # Safety
/// The pointers of `inp` are valid for every pair and particle index of the batch's contacts;
/// `simd` is available on this CPU.
#[inline(always)]
pub(crate) unsafe fn gather(inp: &ContactInputs, batch: &mut Batch, simd: SimdLevel) {
    #[cfg(target_arch = "x86_64")]
    {
        if simd == SimdLevel::Avx512 {
            return gather_avx512(inp, batch);
        }
    }
    let _ = simd;
    gather_scalar(inp, batch)
}

#[inline(never)]
unsafe fn gather_scalar(inp: &ContactInputs, batch: &mut Batch) {
    let len = batch.len.min(CAP);
    for s in 0..len {
        let (k, i, j) = (batch.pair[s] as usize, batch.i[s] as usize, batch.j[s] as usize);
        let (ri, rj) = (inp.kin.add(i << RECORD_SHIFT), inp.kin.add(j << RECORD_SHIFT));
        let vec = |p: *const f64| Vec3::new(*p, *p.add(1), *p.add(2));
        let dv = vec(ri.add(V)) - vec(rj.add(V));
        let ws = vec(ri.add(W)) * batch.ri[s] + vec(rj.add(W)) * batch.rj[s];
        let spring = *inp.springs.add(k);
        let [r_eff, m_eff] = *inp.eff.add(k);
        batch.r_eff[s] = r_eff;
        batch.m_eff[s] = m_eff;
        batch.dvx[s] = dv.x;
        batch.dvy[s] = dv.y;
        batch.dvz[s] = dv.z;
        batch.wsx[s] = ws.x;
        batch.wsy[s] = ws.y;
        batch.wsz[s] = ws.z;
        batch.sx[s] = spring.x;
        batch.sy[s] = spring.y;
        batch.sz[s] = spring.z;
    }
}

/// Eight contacts per block, each read as whole records: the two particles' 64-byte `Kin`
/// lines (v − v and ω r + ω r in one vector, the same subtractions, products and sums as
/// `gather_scalar`), and the pair's spring and effective radius and mass in another; then both
/// transposed into the batch's rows. Whole lines are two loads per contact and the transposes'
/// shuffles, against seventeen eight-lane gathers per block (one per value).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl")]
unsafe fn gather_avx512(inp: &ContactInputs, batch: &mut Batch) {
    use std::arch::x86_64::*;
    // The lanes of ω in a record (see `RECORD_SHIFT`): scaled by r, then summed.
    const SPIN: __mmask8 = 0b1111_0000;
    const _: () = assert!(V == 0 && W == 4);
    let len = batch.len.min(CAP);
    let (kin, springs, eff) = (inp.kin, inp.springs as *const f64, inp.eff as *const f64);
    let mut s0 = 0;
    while s0 < len {
        let mut motion = [_mm512_setzero_pd(); 8];
        let mut pair = [_mm512_setzero_pd(); 8];
        for t in 0..8 {
            // Past the batch's end, its last contact again (lanes of no use, valid indices).
            let s = (s0 + t).min(len - 1);
            let (k, i, j) = (batch.pair[s] as usize, batch.i[s] as usize, batch.j[s] as usize);
            let a = _mm512_load_pd(kin.add(i << RECORD_SHIFT));
            let b = _mm512_load_pd(kin.add(j << RECORD_SHIFT));
            let a = _mm512_mask_mul_pd(a, SPIN, a, _mm512_set1_pd(batch.ri[s]));
            let b = _mm512_mask_mul_pd(b, SPIN, b, _mm512_set1_pd(batch.rj[s]));
            // [v_i − v_j, ·, ω_i r_i + ω_j r_j, ·]
            motion[t] = _mm512_mask_add_pd(_mm512_sub_pd(a, b), SPIN, a, b);
            // [s, 0, r_eff, m_eff, ·, ·]
            let spring = _mm256_maskz_loadu_pd(0b0111, springs.add(3 * k));
            let e = _mm256_castpd128_pd256(_mm_loadu_pd(eff.add(2 * k)));
            pair[t] = _mm512_insertf64x4::<1>(_mm512_castpd256_pd512(spring), e);
        }
        let m = transpose8(&motion);
        let p = transpose8(&pair);
        let store = |dst: &mut [f64; CAP], v: __m512d| _mm512_storeu_pd(dst.as_mut_ptr().add(s0), v);
        store(&mut batch.dvx, m[0]);
        store(&mut batch.dvy, m[1]);
        store(&mut batch.dvz, m[2]);
        store(&mut batch.wsx, m[4]);
        store(&mut batch.wsy, m[5]);
        store(&mut batch.wsz, m[6]);
        store(&mut batch.sx, p[0]);
        store(&mut batch.sy, p[1]);
        store(&mut batch.sz, p[2]);
        store(&mut batch.r_eff, p[4]);
        store(&mut batch.m_eff, p[5]);
        s0 += 8;
    }
}

/// The 8 × 8 transpose of eight records of eight f64 (pairs, then 128-bit blocks twice; 24
/// shuffles, fewer once inlined where inputs are zero or outputs unused). Also the hand-out's
/// (`pair_scatter`).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
#[inline]
pub(crate) unsafe fn transpose8(r: &[std::arch::x86_64::__m512d; 8]) -> [std::arch::x86_64::__m512d; 8] {
    use std::arch::x86_64::*;
    const EVEN: i32 = 0b10_00_10_00;
    const ODD: i32 = 0b11_01_11_01;
    let (t0, t1) = (_mm512_unpacklo_pd(r[0], r[1]), _mm512_unpackhi_pd(r[0], r[1]));
    let (t2, t3) = (_mm512_unpacklo_pd(r[2], r[3]), _mm512_unpackhi_pd(r[2], r[3]));
    let (t4, t5) = (_mm512_unpacklo_pd(r[4], r[5]), _mm512_unpackhi_pd(r[4], r[5]));
    let (t6, t7) = (_mm512_unpacklo_pd(r[6], r[7]), _mm512_unpackhi_pd(r[6], r[7]));
    let (u0, u1) = (
        _mm512_shuffle_f64x2::<EVEN>(t0, t2),
        _mm512_shuffle_f64x2::<EVEN>(t1, t3),
    );
    let (u2, u3) = (_mm512_shuffle_f64x2::<ODD>(t0, t2), _mm512_shuffle_f64x2::<ODD>(t1, t3));
    let (u4, u5) = (
        _mm512_shuffle_f64x2::<EVEN>(t4, t6),
        _mm512_shuffle_f64x2::<EVEN>(t5, t7),
    );
    let (u6, u7) = (_mm512_shuffle_f64x2::<ODD>(t4, t6), _mm512_shuffle_f64x2::<ODD>(t5, t7));
    [
        _mm512_shuffle_f64x2::<EVEN>(u0, u4),
        _mm512_shuffle_f64x2::<EVEN>(u1, u5),
        _mm512_shuffle_f64x2::<EVEN>(u2, u6),
        _mm512_shuffle_f64x2::<EVEN>(u3, u7),
        _mm512_shuffle_f64x2::<ODD>(u0, u4),
        _mm512_shuffle_f64x2::<ODD>(u1, u5),
        _mm512_shuffle_f64x2::<ODD>(u2, u6),
        _mm512_shuffle_f64x2::<ODD>(u3, u7),
    ]
}

//! The rest of the pair kernel's inputs for the contacts the test put into a batch: each side's
//! predicted velocity and spin (from the particles' records), the pair's tangential spring and
//! its effective radius and mass (per list pair). Written twice with the same IEEE operations
//! in the same order: eight contacts per instruction with AVX-512 (gathers), one at a time
//! elsewhere; both fill the batch with the same bits.
//!
//! One contact at a time this loop took about fifty instructions per contact (seventeen loads,
//! eleven stores, the index arithmetic), a fifth of the flush's.

use super::pair_kernel::{Batch, CAP};
use super::{SimdLevel, Vec3};

/// Where the gather reads. Particle q's record starts `q << RECORD_SHIFT` f64 after `kin`,
/// with v at `V` and ω at `W` (f64 offsets in the record).
pub(crate) struct ContactInputs {
    pub kin: *const f64,
    /// Each list pair's spring (`NeighbourList::history`).
    pub springs: *const Vec3,
    /// Each list pair's effective radius and mass (`pair_kernel::effective`).
    pub eff: *const [f64; 2],
}

/// log2 of a particle record's size in f64 (the world's `Body`: 128 bytes).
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

/// Eight contacts per block: every value gathered lane by lane (64-bit indices, so any
/// particle or pair count), the same subtractions, products and sums as `gather_scalar`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl")]
unsafe fn gather_avx512(inp: &ContactInputs, batch: &mut Batch) {
    use std::arch::x86_64::*;
    let len = batch.len.min(CAP);
    let zero = _mm512_setzero_pd();
    let (kin, springs, eff) = (inp.kin, inp.springs as *const f64, inp.eff as *const f64);
    let mut s = 0;
    while s < len {
        let m: __mmask8 = (0xffu32 >> (8 - (len - s).min(8))) as u8;
        let index = |a: &[u32; CAP]| _mm512_cvtepu32_epi64(_mm256_loadu_si256(a.as_ptr().add(s) as *const __m256i));
        let (k, i, j) = (index(&batch.pair), index(&batch.i), index(&batch.j));
        let (oi, oj) = (
            _mm512_slli_epi64::<RECORD_SHIFT>(i),
            _mm512_slli_epi64::<RECORD_SHIFT>(j),
        );
        let get = |o: __m512i, base: *const f64| _mm512_mask_i64gather_pd::<8>(zero, m, o, base);
        // v_i − v_j
        let store = |dst: &mut [f64; CAP], v: __m512d| _mm512_storeu_pd(dst.as_mut_ptr().add(s), v);
        store(&mut batch.dvx, _mm512_sub_pd(get(oi, kin.add(V)), get(oj, kin.add(V))));
        store(
            &mut batch.dvy,
            _mm512_sub_pd(get(oi, kin.add(V + 1)), get(oj, kin.add(V + 1))),
        );
        store(
            &mut batch.dvz,
            _mm512_sub_pd(get(oi, kin.add(V + 2)), get(oj, kin.add(V + 2))),
        );
        // ω_i r_i + ω_j r_j
        let ri = _mm512_loadu_pd(batch.ri.as_ptr().add(s));
        let rj = _mm512_loadu_pd(batch.rj.as_ptr().add(s));
        let ws = |c: usize| {
            _mm512_add_pd(
                _mm512_mul_pd(get(oi, kin.add(W + c)), ri),
                _mm512_mul_pd(get(oj, kin.add(W + c)), rj),
            )
        };
        store(&mut batch.wsx, ws(0));
        store(&mut batch.wsy, ws(1));
        store(&mut batch.wsz, ws(2));
        // The pair's spring (3 f64 per pair) and effective radius and mass (2 per pair).
        let o3 = _mm512_add_epi64(_mm512_slli_epi64::<1>(k), k);
        store(&mut batch.sx, get(o3, springs));
        store(&mut batch.sy, get(o3, springs.add(1)));
        store(&mut batch.sz, get(o3, springs.add(2)));
        let o2 = _mm512_slli_epi64::<1>(k);
        store(&mut batch.r_eff, get(o2, eff));
        store(&mut batch.m_eff, get(o2, eff.add(1)));
        s += 8;
    }
}

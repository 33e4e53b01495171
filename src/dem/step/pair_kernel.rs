//! The Hertz-Mindlin law of `hertz_mindlin::contact_force` for a batch of particle-particle
//! contacts at once, in struct-of-arrays form and without branches, so that the compiler can
//! evaluate eight contacts per instruction (AVX-512), four (AVX2) or two (SSE2), as the
//! engine's `SimdLevel` says.
//!
//! Every lane performs the same IEEE operations in the same order whatever the batch size, the
//! lane a contact falls in or the instruction set (the branches become selects between values
//! computed both ways), so those never change a bit. The law is `contact_force`'s, arranged
//! for the lanes' latency (one division for the normal and the spring's turn, see
//! `compute_impl`): the two agree to rounding (test `the_lanes_give_the_scalar_law`).

use crate::dem::{ContactLaw, SimdLevel};

/// Contacts per batch: a multiple of the widest vector (8 doubles), at most 64 (the rare lanes
/// are bits of a u64). 64 rather than 32 halves the loop ends per contact, each a mispredicted
/// exit.
pub(crate) const CAP: usize = 64;
const _: () = assert!(CAP.is_power_of_two() && CAP.is_multiple_of(8) && CAP <= 64);

/// The per-material-pair constants of one lane.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct LawLane {
    /// 2 E*.
    pub e2: f64,
    /// 8 G*.
    pub g8: f64,
    pub damping: f64,
    pub tangential_damping_ratio: f64,
    pub friction: f64,
    /// 1 when the normal force may pull, else 0.
    pub tension: f64,
}

impl LawLane {
    pub fn new(law: &ContactLaw) -> Self {
        LawLane {
            e2: 2.0 * law.e_star,
            g8: 8.0 * law.g_star,
            damping: law.damping,
            tangential_damping_ratio: law.tangential_damping_ratio,
            friction: law.friction,
            tension: if law.allow_tension { 1.0 } else { 0.0 },
        }
    }
}

/// Inputs (filled per contact by the caller) and outputs of up to `CAP` contacts.
#[derive(Clone)]
pub(crate) struct Batch {
    pub len: usize,
    // bookkeeping for the caller
    pub pair: [u32; CAP],
    pub i: [u32; CAP],
    pub j: [u32; CAP],
    /// Pairs whose contact ended (for the caller to reset).
    pub ended: [u32; CAP],
    pub ended_len: usize,
    // inputs: d = x_i − x_j, |d|², radii, and the pair's effective radius and mass
    // r_i r_j / (r_i + r_j) and m_i m_j / (m_i + m_j) (constants of the pair, computed once
    // per list: two divisions fewer per contact in a kernel bound by its divisions and roots)
    pub dx: [f64; CAP],
    pub dy: [f64; CAP],
    pub dz: [f64; CAP],
    pub dist2: [f64; CAP],
    pub ri: [f64; CAP],
    pub rj: [f64; CAP],
    pub r_eff: [f64; CAP],
    pub m_eff: [f64; CAP],
    // v_i − v_j and ω_i r_i + ω_j r_j
    pub dvx: [f64; CAP],
    pub dvy: [f64; CAP],
    pub dvz: [f64; CAP],
    pub wsx: [f64; CAP],
    pub wsy: [f64; CAP],
    pub wsz: [f64; CAP],
    // the tangential spring: in, and out
    pub sx: [f64; CAP],
    pub sy: [f64; CAP],
    pub sz: [f64; CAP],
    /// Per lane law constants (used when the batch is not uniform).
    pub law: [LawLane; CAP],
    // outputs
    pub delta: [f64; CAP],
    pub f_n: [f64; CAP],
    pub fx: [f64; CAP],
    pub fy: [f64; CAP],
    pub fz: [f64; CAP],
    /// n × F_t: the torques are −r_i and −r_j times it (the hand-out scales it, one product
    /// each, as `contact_force`'s caller does).
    pub cx: [f64; CAP],
    pub cy: [f64; CAP],
    pub cz: [f64; CAP],
    // kept for `fix_rare`: the normal, S_t, the Coulomb limit, the tangential force and whether
    // the lane slides or hits the limit (1) or not (0)
    pub nx: [f64; CAP],
    pub ny: [f64; CAP],
    pub nz: [f64; CAP],
    pub s_t: [f64; CAP],
    pub limit: [f64; CAP],
    pub ftx: [f64; CAP],
    pub fty: [f64; CAP],
    pub ftz: [f64; CAP],
    /// Per lane, 1 if it slides, hits the Coulomb limit or its overlap may exceed `largest`,
    /// else 0.
    pub rare: [f64; CAP],
    /// The largest overlap over the smaller diameter, δ / (2 min(r_i, r_j)), of the contacts
    /// evaluated so far: set by the caller, raised by `compute`.
    pub largest: f64,
}

impl Batch {
    pub fn new() -> Self {
        let z = [0.0; CAP];
        Batch {
            len: 0,
            pair: [0; CAP],
            i: [0; CAP],
            j: [0; CAP],
            ended: [0; CAP],
            ended_len: 0,
            dx: z,
            dy: z,
            dz: z,
            dist2: z,
            ri: z,
            rj: z,
            r_eff: z,
            m_eff: z,
            dvx: z,
            dvy: z,
            dvz: z,
            wsx: z,
            wsy: z,
            wsz: z,
            sx: z,
            sy: z,
            sz: z,
            law: [LawLane::default(); CAP],
            delta: z,
            f_n: z,
            fx: z,
            fy: z,
            fz: z,
            cx: z,
            cy: z,
            cz: z,
            nx: z,
            ny: z,
            nz: z,
            s_t: z,
            limit: z,
            ftx: z,
            fty: z,
            ftz: z,
            rare: z,
            largest: 0.0,
        }
    }

    /// Evaluates the contacts `0..len` (`uniform`: every lane uses that law, else `law[c]`)
    /// with the instructions of `simd` (the same bits at every level). Lanes past `len` up to
    /// the next multiple of the vector width are computed on stale data and ignored. Raises
    /// `largest` to the largest overlap over the smaller diameter among them.
    pub fn compute(&mut self, dt: f64, uniform: Option<&LawLane>, simd: SimdLevel) {
        let none = LawLane::default();
        #[cfg(target_arch = "x86_64")]
        {
            // SAFETY: the engine runs a level only if the CPU has it (`SimdLevel::available`).
            unsafe {
                match (simd, uniform) {
                    (SimdLevel::Avx512, Some(l)) => compute_avx512::<true>(self, dt, l),
                    (SimdLevel::Avx512, None) => compute_avx512::<false>(self, dt, &none),
                    (SimdLevel::Avx2, Some(l)) => compute_avx2::<true>(self, dt, l),
                    (SimdLevel::Avx2, None) => compute_avx2::<false>(self, dt, &none),
                    (SimdLevel::Baseline, Some(l)) => compute_impl::<true, 2>(self, dt, l),
                    (SimdLevel::Baseline, None) => compute_impl::<false, 2>(self, dt, &none),
                }
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            let _ = simd;
            match uniform {
                Some(l) => compute_impl::<true, 2>(self, dt, l),
                None => compute_impl::<false, 2>(self, dt, &none),
            }
        }
        self.fix_rare(simd);
    }

    /// The rare lanes, one by one. Those that slide or whose tangential force reaches the
    /// Coulomb limit (rare in a bed): the vector pass left them the sticking force uncapped;
    /// this finishes them with the remaining operations of `contact_force`. Those whose overlap
    /// may exceed `largest` (rare once it is near the run's largest): their ratio, divided out.
    /// The vector pass flags the latter with a margin far above rounding, so that `largest`
    /// becomes the exact maximum whatever value it started from (the same bits at every
    /// thread count).
    fn fix_rare(&mut self, simd: SimdLevel) {
        let len = self.len.min(CAP);
        let test = overlap_test(self.largest);
        // The rare lanes as bits, visited in lane order: a test per lane would mispredict on
        // about one contact in twelve.
        let mut rare = rare_lanes(&self.rare, len, simd);
        while rare != 0 {
            let c = rare.trailing_zeros() as usize;
            rare &= rare - 1;
            let (ri, rj) = (self.ri[c], self.rj[c]);
            if self.delta[c] > test * sel(ri < rj, ri, rj) {
                let ratio = self.delta[c] / (2.0 * ri.min(rj));
                if ratio > self.largest {
                    self.largest = ratio;
                }
            }
            let (s_t, limit) = (self.s_t[c], self.limit[c]);
            let lim2 = limit * limit;
            let (xx, xy, xz) = (self.sx[c], self.sy[c], self.sz[c]);
            let ms = -s_t;
            let (fsx, fsy, fsz) = (xx * ms, xy * ms, xz * ms);
            let spring2 = fsx * fsx + fsy * fsy + fsz * fsz;
            let (ftx, fty, ftz) = if spring2 > lim2 {
                // Gross sliding: the spring is cut back to the Coulomb limit.
                let k1 = limit / spring2.sqrt();
                let (gx, gy, gz) = (fsx * k1, fsy * k1, fsz * k1);
                self.sx[c] = -gx / s_t;
                self.sy[c] = -gy / s_t;
                self.sz[c] = -gz / s_t;
                (gx, gy, gz)
            } else {
                // Sticking, with the damped force capped at the limit.
                let (hx, hy, hz) = (self.ftx[c], self.fty[c], self.ftz[c]);
                let f2 = hx * hx + hy * hy + hz * hz;
                if !(f2 > lim2) {
                    // Flagged for its overlap alone: the vector pass's force stands.
                    continue;
                }
                let k2 = limit / f2.sqrt();
                (hx * k2, hy * k2, hz * k2)
            };
            let (nx, ny, nz) = (self.nx[c], self.ny[c], self.nz[c]);
            let f_n = self.f_n[c];
            self.cx[c] = ny * ftz - nz * fty;
            self.cy[c] = nz * ftx - nx * ftz;
            self.cz[c] = nx * fty - ny * ftx;
            self.fx[c] = nx * f_n + ftx;
            self.fy[c] = ny * f_n + fty;
            self.fz[c] = nz * f_n + ftz;
        }
    }
}

/// A lane's overlap δ may exceed `largest` if δ > this × min(r_i, r_j): 2 largest, less a
/// margin far above the rounding of the ratio (`fix_rare`).
#[inline(always)]
fn overlap_test(largest: f64) -> f64 {
    2.0 * largest * (1.0 - 1e-9)
}

/// Bit c set where `rare[c]` is not 0, for c < len.
#[inline(always)]
fn rare_lanes(rare: &[f64; CAP], len: usize, simd: SimdLevel) -> u64 {
    #[cfg(target_arch = "x86_64")]
    {
        if simd == SimdLevel::Avx512 {
            // SAFETY: the engine runs a level only if the CPU has it.
            return unsafe { rare_lanes_avx512(rare, len) };
        }
    }
    let _ = simd;
    (0..len).fold(0u64, |m, c| m | (((rare[c] != 0.0) as u64) << c))
}

/// Eight lanes per compare (a scalar fold takes a third of the flush's own time).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn rare_lanes_avx512(rare: &[f64; CAP], len: usize) -> u64 {
    use std::arch::x86_64::*;
    let zero = _mm512_setzero_pd();
    let mut bits = 0u64;
    for block in 0..len.div_ceil(8) {
        // `!=` is true for NaN too: the unordered compare.
        let v = _mm512_loadu_pd(rare.as_ptr().add(8 * block));
        bits |= (_mm512_cmp_pd_mask::<_CMP_NEQ_UQ>(v, zero) as u64) << (8 * block);
    }
    match len {
        CAP => bits,
        _ => bits & ((1u64 << len) - 1),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn compute_avx2<const UNIFORM: bool>(b: &mut Batch, dt: f64, uniform: &LawLane) {
    compute_impl::<UNIFORM, 4>(b, dt, uniform)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn compute_avx512<const UNIFORM: bool>(b: &mut Batch, dt: f64, uniform: &LawLane) {
    compute_impl::<UNIFORM, 8>(b, dt, uniform)
}

/// Below this |s × d|² (m⁴) a spring is not turned (its part across the normal times the
/// distance under 1e-100 m²: nothing to turn), and |d|² |s × d|² stays a normal number for
/// any |d| above 1e-50 m.
const MIN_CROSS2: f64 = 1e-200;

#[inline(always)]
fn sel(c: bool, a: f64, b: f64) -> f64 {
    if c {
        a
    } else {
        b
    }
}

/// The law of `contact_force` (and the pair loop around it) per lane; see the comments there.
#[inline(always)]
fn compute_impl<const UNIFORM: bool, const LANES: usize>(b: &mut Batch, dt: f64, uniform: &LawLane) {
    // Whole vectors only: the compiler then needs no scalar remainder loop.
    let n = b.len.div_ceil(LANES) * LANES;
    assert!(n <= CAP);
    let test = overlap_test(b.largest);
    for c in 0..n {
        let law = if UNIFORM { *uniform } else { b.law[c] };
        let (dx, dy, dz, dist2) = (b.dx[c], b.dy[c], b.dz[c], b.dist2[c]);
        let (ri, rj) = (b.ri[c], b.rj[c]);
        let sum_r = ri + rj;
        let dist = dist2.sqrt();
        // One division gives 1/|d|² (for the normal) and 1/|s × d|² (for the spring's turn
        // into the new tangent plane), and neither waits on the root, so the divider works
        // while the roots are in flight (a chain root → 1/|d| → n → projection → |p|² →
        // division → root would be the kernel's longest, the divider idle along it).
        let (sx, sy, sz) = (b.sx[c], b.sy[c], b.sz[c]);
        let (ex, ey, ez) = (sy * dz - sz * dy, sz * dx - sx * dz, sx * dy - sy * dx);
        let cross2 = ex * ex + ey * ey + ez * ez;
        // A spring with no part across the normal (none at all, or a vanishing one) is not
        // turned; the floor keeps |d|² |s × d|² a normal number.
        let rot = cross2 > MIN_CROSS2;
        let c2 = sel(rot, cross2, 1.0);
        let rr = 1.0 / (dist2 * c2);
        let r2 = rr * c2;
        let inv = dist * r2;
        let (nx, ny, nz) = (dx * inv, dy * inv, dz * inv);
        let delta = sum_r - dist;
        // v_rel = (v_i − v_j) − (ω_i r_i + ω_j r_j) × n
        let (wx, wy, wz) = (b.wsx[c], b.wsy[c], b.wsz[c]);
        let vrx = b.dvx[c] - (wy * nz - wz * ny);
        let vry = b.dvy[c] - (wz * nx - wx * nz);
        let vrz = b.dvz[c] - (wx * ny - wy * nx);
        let (r_eff, m_eff) = (b.r_eff[c], b.m_eff[c]);

        let sqrt_rd = (r_eff * delta).sqrt();
        let s_n = law.e2 * sqrt_rd;
        let v_n = vrx * nx + vry * ny + vrz * nz;
        let damp_n = law.damping * (s_n * m_eff).sqrt();
        let f_n0 = (2.0 / 3.0) * s_n * delta - damp_n * v_n;
        let f_n = sel(law.tension == 0.0 && f_n0 < 0.0, 0.0, f_n0);

        let (vtx, vty, vtz) = (vrx - v_n * nx, vry - v_n * ny, vrz - v_n * nz);
        // p = s − (s·n) n, rescaled to |s|: |p|² = |s × d|² / |d|², so the factor is
        // √(|s|² |d|² / |s × d|²). (No spring: s = p = 0, nothing to select.)
        let old2 = sx * sx + sy * sy + sz * sz;
        let k = (sx * dx + sy * dy + sz * dz) * r2;
        let (px, py, pz) = (sx - k * dx, sy - k * dy, sz - k * dz);
        let scale = (old2 * dist2 * (dist2 * rr)).sqrt();
        let (qx, qy, qz) = (
            sel(rot, px * scale, px),
            sel(rot, py * scale, py),
            sel(rot, pz * scale, pz),
        );
        let (xx, xy, xz) = (qx + vtx * dt, qy + vty * dt, qz + vtz * dt);

        let s_t = law.g8 * sqrt_rd;
        let limit = law.friction * f_n.abs();
        let lim2 = limit * limit;
        let ms = -s_t;
        let (fsx, fsy, fsz) = (xx * ms, xy * ms, xz * ms);
        let spring2 = fsx * fsx + fsy * fsy + fsz * fsz;
        let slide = spring2 > lim2;
        // sticking: spring plus damping (sliding lanes and the cap: `fix_rare`)
        let dd = damp_n * law.tangential_damping_ratio;
        let (ftx, fty, ftz) = (fsx - vtx * dd, fsy - vty * dd, fsz - vtz * dd);
        let f2 = ftx * ftx + fty * fty + ftz * ftz;
        let cap = f2 > lim2;
        b.sx[c] = xx;
        b.sy[c] = xy;
        b.sz[c] = xz;
        let over = delta > test * sel(ri < rj, ri, rj);
        b.rare[c] = sel(slide | cap | over, 1.0, 0.0);
        b.nx[c] = nx;
        b.ny[c] = ny;
        b.nz[c] = nz;
        b.s_t[c] = s_t;
        b.limit[c] = limit;
        b.ftx[c] = ftx;
        b.fty[c] = fty;
        b.ftz[c] = ftz;

        // n × F_t (the torques are −r n × F_t) and the total force n F_n + F_t
        b.cx[c] = ny * ftz - nz * fty;
        b.cy[c] = nz * ftx - nx * ftz;
        b.cz[c] = nx * fty - ny * ftx;
        b.fx[c] = nx * f_n + ftx;
        b.fy[c] = ny * f_n + fty;
        b.fz[c] = nz * f_n + ftz;
        b.delta[c] = delta;
        b.f_n[c] = f_n;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::effective::effective;
    use crate::dem::hertz_mindlin::contact_force;
    use crate::dem::material::{DampingModel, PairProps};
    use crate::dem::{ContactLaw, Vec3};
    use rand::{Rng, SeedableRng};

    /// `compute` raises `largest` to the exact maximum of δ / (2 min(r_i, r_j)) over the
    /// batch's contacts at every level, whatever value below it it starts from (and leaves it
    /// when no contact is above it), for every batch length; lanes past the length do not count,
    /// and the forces do not depend on it.
    #[test]
    fn compute_raises_the_largest_overlap_exactly_from_any_start() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
        let lane = LawLane::new(&ContactLaw::from_moduli(
            2.7e6,
            1.1e6,
            PairProps {
                restitution: 0.9,
                friction: 0.5,
                rolling_friction: 0.0,
            },
            DampingModel::Liggghts,
        ));
        for len in [1, 7, 8, 9, 33, CAP] {
            let mut b = Batch::new();
            b.len = len;
            for c in 0..CAP {
                let (ri, rj) = (1e-4 + 1e-3 * rng.gen::<f64>(), 1e-4 + 1e-3 * rng.gen::<f64>());
                // Stale lanes past len overlap by half their radii, which must not count.
                let delta = if c < len {
                    1e-5 * rng.gen::<f64>()
                } else {
                    0.5 * (ri + rj)
                };
                let dist = ri + rj - delta;
                (b.dx[c], b.dy[c], b.dz[c], b.dist2[c]) = (dist, 0.0, 0.0, dist * dist);
                (b.ri[c], b.rj[c], b.r_eff[c], b.m_eff[c]) = (ri, rj, effective(ri, rj), 1e-6);
            }
            let inputs = b.clone();
            b.compute(1e-5, Some(&lane), SimdLevel::Baseline);
            let exact = (0..len)
                .map(|c| b.delta[c] / (2.0 * b.ri[c].min(b.rj[c])))
                .fold(0.0, f64::max);
            let forces = b.fx;
            for level in SimdLevel::ALL.into_iter().filter(|l| l.available()) {
                for start in [0.0, 0.5 * exact, exact * (1.0 - 1e-12), exact, 2.0 * exact] {
                    let mut b = inputs.clone();
                    b.largest = start;
                    b.compute(1e-5, Some(&lane), level);
                    let want = if start > exact { start } else { exact };
                    assert_eq!(b.largest.to_bits(), want.to_bits(), "len {len} {level} from {start}");
                    assert!((0..len).all(|c| b.fx[c].to_bits() == forces[c].to_bits()), "{level}");
                }
            }
        }
    }

    /// The lanes evaluate `contact_force`'s law in another arrangement (one division for the
    /// normal and the spring's turn, the turn's factor from |s × d|): the same forces, torques
    /// and springs to rounding. Tolerance 1e-12 of each quantity's scale, over sticking,
    /// capped and sliding contacts, springs with and without a part along the new normal,
    /// new contacts (no spring), both damping forms and every level this CPU runs.
    #[test]
    fn the_lanes_give_the_scalar_law() {
        let mut rng = rand_pcg::Pcg64::seed_from_u64(11);
        let mut uniform = move || rng.gen::<f64>();
        let props = PairProps {
            restitution: 0.7,
            friction: 0.4,
            rolling_friction: 0.0,
        };
        for model in [DampingModel::Exact, DampingModel::Liggghts] {
            let law = ContactLaw::from_moduli(3.0e6, 1.2e6, props, model);
            let lane = LawLane::new(&law);
            for level in SimdLevel::ALL.into_iter().filter(|l| l.available()) {
                let mut b = Batch::new();
                b.len = 53;
                let mut want = Vec::new();
                for c in 0..b.len {
                    let (ri, rj) = (0.5e-3 * (1.0 + uniform()), 0.5e-3 * (1.0 + uniform()));
                    let dir = Vec3::new(uniform() - 0.5, uniform() - 0.5, uniform() - 0.5).normalize();
                    let d = dir * ((ri + rj) * (1.0 - 0.02 * uniform()));
                    let dv = Vec3::new(uniform() - 0.5, uniform() - 0.5, uniform() - 0.5) * 0.2;
                    let ws = Vec3::new(uniform() - 0.5, uniform() - 0.5, uniform() - 0.5) * 0.1;
                    // A spring in the last step's tangent plane (a normal turned by up to
                    // 0.01 rad), of a length from none to far past the Coulomb limit.
                    let tilt = Vec3::new(uniform() - 0.5, uniform() - 0.5, uniform() - 0.5) * 0.02;
                    let old_n = (dir + tilt).normalize();
                    let t = Vec3::new(uniform() - 0.5, uniform() - 0.5, uniform() - 0.5);
                    let length = if c % 7 == 0 {
                        0.0
                    } else {
                        1e-9 * (10f64).powf(4.0 * uniform())
                    };
                    let spring = (t - t.dot(&old_n) * old_n).normalize() * length;
                    let (r_eff, m_eff) = (effective(ri, rj), effective(4.2e-6 * uniform() + 1e-6, 5.0e-6));
                    (b.dx[c], b.dy[c], b.dz[c]) = (d.x, d.y, d.z);
                    b.dist2[c] = d.norm_squared();
                    (b.ri[c], b.rj[c], b.r_eff[c], b.m_eff[c]) = (ri, rj, r_eff, m_eff);
                    (b.dvx[c], b.dvy[c], b.dvz[c]) = (dv.x, dv.y, dv.z);
                    (b.wsx[c], b.wsy[c], b.wsz[c]) = (ws.x, ws.y, ws.z);
                    (b.sx[c], b.sy[c], b.sz[c]) = (spring.x, spring.y, spring.z);
                    let dist = b.dist2[c].sqrt();
                    let n = d / dist;
                    let v_rel = dv - ws.cross(&n);
                    let mut s = spring;
                    let cf = contact_force(&law, r_eff, m_eff, ri + rj - dist, &n, &v_rel, &mut s, 1e-5);
                    let f = n * cf.normal + cf.tangential;
                    let torque = n.cross(&cf.tangential);
                    want.push((
                        f,
                        -torque * ri,
                        -torque * rj,
                        s,
                        cf.normal,
                        ri + rj - dist,
                        length == 0.0,
                    ));
                }
                b.compute(1e-5, Some(&lane), level);
                let close = |got: Vec3, want: Vec3, scale: f64, what: &str, c: usize| {
                    assert!(
                        (got - want).norm() <= 1e-12 * scale,
                        "{level} {model:?} lane {c}: {what} {got:?}, the scalar law {want:?}"
                    );
                };
                let mut kinds = [0; 3];
                for (c, (f, t_i, t_j, s, f_n, delta, new)) in want.into_iter().enumerate() {
                    let got = |x: &[f64; CAP], y: &[f64; CAP], z: &[f64; CAP]| Vec3::new(x[c], y[c], z[c]);
                    let scale = f.norm();
                    close(got(&b.fx, &b.fy, &b.fz), f, scale, "force", c);
                    let arm = got(&b.cx, &b.cy, &b.cz);
                    close(arm * -b.ri[c], t_i, scale * 1e-3, "torque on i", c);
                    close(arm * -b.rj[c], t_j, scale * 1e-3, "torque on j", c);
                    close(got(&b.sx, &b.sy, &b.sz), s, s.norm(), "spring", c);
                    assert!((b.f_n[c] - f_n).abs() <= 1e-12 * f_n.abs() && (b.delta[c] - delta).abs() <= 1e-12 * delta);
                    let slides = (f - n_of(&b, c) * f_n).norm() >= 0.4 * f_n.abs() * (1.0 - 1e-9);
                    kinds[if new {
                        0
                    } else if slides {
                        1
                    } else {
                        2
                    }] += 1;
                }
                // The draw covers new, sliding or capped, and sticking contacts.
                assert!(kinds.iter().all(|&k| k >= 5), "{kinds:?}");
            }
        }
    }

    fn n_of(b: &Batch, c: usize) -> Vec3 {
        Vec3::new(b.nx[c], b.ny[c], b.nz[c])
    }
}

//! The Hertz-Mindlin law of `hertz_mindlin::contact_force` for a batch of particle-particle
//! contacts at once, in struct-of-arrays form and without branches, so that the compiler can
//! evaluate eight contacts per instruction (AVX-512), four (AVX2) or two (SSE2), as the
//! world's `SimdLevel` says.
//!
//! Every lane performs exactly the operations of `contact_force`, in the same order (the
//! branches become selects between values computed both ways), so the results are the same bits
//! as the scalar law whatever the batch size, the lane a contact falls in or the instruction set.

use super::{ContactLaw, SimdLevel};

/// Contacts per batch: a multiple of the widest vector (8 doubles), at most 64 (the rare lanes
/// are bits of a u64). 64 rather than 32 halves the loop ends per contact, each a mispredicted
/// exit (measured: +5 % at 10,000 particles, 1 and 2 threads).
pub(crate) const CAP: usize = 64;
const _: () = assert!(CAP.is_power_of_two() && CAP.is_multiple_of(8) && CAP <= 64);

/// A pair's effective radius r_i r_j / (r_i + r_j), as the kernel and the energy diagnostics
/// use it.
#[inline(always)]
pub(crate) fn effective_radius(ri: f64, rj: f64) -> f64 {
    ri * rj / (ri + rj)
}

/// A pair's effective radius and mass, as the kernel takes them (made once per list).
#[inline(always)]
pub(crate) fn effective(ri: f64, rj: f64, mi: f64, mj: f64) -> [f64; 2] {
    [effective_radius(ri, rj), mi * mj / (mi + mj)]
}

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
    pub tix: [f64; CAP],
    pub tiy: [f64; CAP],
    pub tiz: [f64; CAP],
    pub tjx: [f64; CAP],
    pub tjy: [f64; CAP],
    pub tjz: [f64; CAP],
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
    pub rare: [f64; CAP],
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
            tix: z,
            tiy: z,
            tiz: z,
            tjx: z,
            tjy: z,
            tjz: z,
            nx: z,
            ny: z,
            nz: z,
            s_t: z,
            limit: z,
            ftx: z,
            fty: z,
            ftz: z,
            rare: z,
        }
    }

    /// Evaluates the contacts `0..len` (`uniform`: every lane uses that law, else `law[c]`)
    /// with the instructions of `simd` (the same bits at every level). Lanes past `len` up to
    /// the next multiple of the vector width are computed on stale data and ignored.
    pub fn compute(&mut self, dt: f64, uniform: Option<&LawLane>, simd: SimdLevel) {
        let none = LawLane::default();
        #[cfg(target_arch = "x86_64")]
        {
            // SAFETY: the world runs a level only if the CPU has it (`SimdLevel::available`).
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
        self.fix_rare();
    }

    /// The lanes that slide or whose tangential force reaches the Coulomb limit (rare in a bed):
    /// the vector pass left them the sticking force uncapped; this finishes them one by one
    /// with the remaining operations of `contact_force`.
    fn fix_rare(&mut self) {
        let len = self.len.min(CAP);
        // The rare lanes as bits, visited in lane order: a test per lane mispredicted on about
        // one contact in twelve.
        let mut rare = (0..len).fold(0u64, |m, c| m | (((self.rare[c] != 0.0) as u64) << c));
        while rare != 0 {
            let c = rare.trailing_zeros() as usize;
            rare &= rare - 1;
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
                let k2 = limit / f2.sqrt();
                (hx * k2, hy * k2, hz * k2)
            };
            let (nx, ny, nz) = (self.nx[c], self.ny[c], self.nz[c]);
            let f_n = self.f_n[c];
            let (cx, cy, cz) = (ny * ftz - nz * fty, nz * ftx - nx * ftz, nx * fty - ny * ftx);
            let (mri, mrj) = (-self.ri[c], -self.rj[c]);
            self.tix[c] = cx * mri;
            self.tiy[c] = cy * mri;
            self.tiz[c] = cz * mri;
            self.tjx[c] = cx * mrj;
            self.tjy[c] = cy * mrj;
            self.tjz[c] = cz * mrj;
            self.fx[c] = nx * f_n + ftx;
            self.fy[c] = ny * f_n + fty;
            self.fz[c] = nz * f_n + ftz;
        }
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

#[inline(always)]
fn sel(c: bool, a: f64, b: f64) -> f64 {
    if c {
        a
    } else {
        b
    }
}

/// The body of `contact_force` (and of the pair loop around it) per lane; see the comments there.
#[inline(always)]
fn compute_impl<const UNIFORM: bool, const LANES: usize>(b: &mut Batch, dt: f64, uniform: &LawLane) {
    // Whole vectors only: the compiler then needs no scalar remainder loop.
    let n = b.len.div_ceil(LANES) * LANES;
    assert!(n <= CAP);
    for c in 0..n {
        let law = if UNIFORM { *uniform } else { b.law[c] };
        let (dx, dy, dz, dist2) = (b.dx[c], b.dy[c], b.dz[c], b.dist2[c]);
        let (ri, rj) = (b.ri[c], b.rj[c]);
        let sum_r = ri + rj;
        let dist = dist2.sqrt();
        let inv = 1.0 / dist;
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
        let (sx, sy, sz) = (b.sx[c], b.sy[c], b.sz[c]);
        let old2 = sx * sx + sy * sy + sz * sz;
        let sd = sx * nx + sy * ny + sz * nz;
        let (px, py, pz) = (sx - sd * nx, sy - sd * ny, sz - sd * nz);
        let new2 = px * px + py * py + pz * pz;
        let scale = (old2 / new2).sqrt();
        let rot = new2 > 0.0;
        let (qx, qy, qz) = (
            sel(rot, px * scale, px),
            sel(rot, py * scale, py),
            sel(rot, pz * scale, pz),
        );
        let had = old2 > 0.0;
        let (ax, ay, az) = (sel(had, qx, sx), sel(had, qy, sy), sel(had, qz, sz));
        let (xx, xy, xz) = (ax + vtx * dt, ay + vty * dt, az + vtz * dt);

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
        b.rare[c] = sel(slide | cap, 1.0, 0.0);
        b.nx[c] = nx;
        b.ny[c] = ny;
        b.nz[c] = nz;
        b.s_t[c] = s_t;
        b.limit[c] = limit;
        b.ftx[c] = ftx;
        b.fty[c] = fty;
        b.ftz[c] = ftz;

        // torques −r n × F_t and the total force n F_n + F_t
        let (cx, cy, cz) = (ny * ftz - nz * fty, nz * ftx - nx * ftz, nx * fty - ny * ftx);
        let (mri, mrj) = (-ri, -rj);
        b.tix[c] = cx * mri;
        b.tiy[c] = cy * mri;
        b.tiz[c] = cz * mri;
        b.tjx[c] = cx * mrj;
        b.tjy[c] = cy * mrj;
        b.tjz[c] = cz * mrj;
        b.fx[c] = nx * f_n + ftx;
        b.fy[c] = ny * f_n + fty;
        b.fz[c] = nz * f_n + ftz;
        b.delta[c] = delta;
        b.f_n[c] = f_n;
    }
}

//! Pass 2: the viscous stress τ = (μb − 2/3 μs)(∇·u) I + μs (∇u + ∇uᵀ) where the MAC grid defines
//! it compactly (normal stresses at cell centres, shear stresses on cell edges), plus the cell
//! diagnostics that need the full velocity (Mach number, non-finite velocity).
//!
//! Stresses are stored, not recomputed per face: each is shared by four faces. Wall conditions
//! enter only through the velocity ghosts (no-slip: mirror about the wall velocity; free-slip: copy),
//! so a free-slip wall carries zero shear stress and a no-slip wall the one-sided half-cell gradient.

use super::derived::{Derived, Stats};
use super::grid::{for_task_rows, run_tasks, Grid};
use super::lanes::{blocks, eight_lanes, fill_row, run_task, Real, RowTask};
use super::padded::Padded;
use super::tait::Tait;

/// Shear and bulk coefficients: μ = μs and λ = μb − 2/3 μs.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Viscosity {
    pub mu: f64,
    pub lambda: f64,
}

impl Viscosity {
    pub fn active(&self) -> bool {
        self.mu != 0.0 || self.lambda != 0.0
    }
}

/// Velocity ghosts must be filled. Writes `tau_d`, `tau_o` and returns the cell statistics: with
/// `diagnostics` the Mach number and wave speeds, otherwise only the first non-finite velocity.
pub(crate) fn stresses(g: &Grid, tait: &Tait, visc: Viscosity, q: &[f64], d: &mut Derived, diagnostics: bool) -> Stats {
    let Derived {
        rho,
        p,
        u,
        tau_d,
        tau_o,
        ..
    } = d;
    let view = Pass2 {
        eight: eight_lanes(),
        n: g.n,
        s: g.s,
        ih: g.ih,
        mu: visc.mu,
        lam: visc.lambda,
        active: visc.active(),
        diagnostics,
        tait: *tait,
        rho: Padded::new(rho, g),
        p: Padded::new(p, g),
        q: Padded::new(q, g),
        u: Padded::three(u, g),
    };
    let [txx, tyy, tzz] = tau_d;
    let [tyz, txz, txy] = tau_o;
    run_tasks(
        g,
        [txx, tyy, tzz, tyz, txz, txy],
        Stats::default,
        Stats::merge,
        |first, out| run_task(view.eight, &view, first, out),
    )
}

/// Pass 2's inputs by value (see fluxes.rs `View` for why a copy in locals).
#[derive(Clone, Copy)]
struct Pass2<'a> {
    /// Blocks of eight lanes (see lanes.rs).
    eight: bool,
    n: [usize; 3],
    s: [usize; 3],
    ih: [f64; 3],
    mu: f64,
    lam: f64,
    active: bool,
    diagnostics: bool,
    tait: Tait,
    rho: Padded<'a>,
    p: Padded<'a>,
    q: Padded<'a>,
    u: [Padded<'a>; 3],
}

/// What a cell block gives its statistics: |u|², and with diagnostics (Mach)², c²/ε.
struct CellLanes<T> {
    u2: T,
    mach2: T,
    c2_eps: T,
}

impl Pass2<'_> {
    /// Normal stresses of the cell(s) at c, stored from index i of the row outputs.
    #[inline(always)]
    fn cells<T: Real>(&self, c: usize) -> ([T; 3], CellLanes<T>) {
        let ld = |p: Padded, i: usize| T::load(p, i);
        let ([ux, uy, uz], [s0, s1, s2], [i0, i1, i2]) = (self.u, self.s, self.ih);
        let (ax, bx) = (ld(ux, c), ld(ux, c + s0));
        let (ay, by) = (ld(uy, c), ld(uy, c + s1));
        let (az, bz) = (ld(uz, c), ld(uz, c + s2));
        // Squares throughout: one division per cell, the square roots only on the maxima.
        let u2 = T::splat(0.25) * ((ax + bx) * (ax + bx) + (ay + by) * (ay + by) + (az + bz) * (az + bz));
        let (dx, dy, dz) = (
            (bx - ax) * T::splat(i0),
            (by - ay) * T::splat(i1),
            (bz - az) * T::splat(i2),
        );
        let div = T::splat(self.lam) * (dx + dy + dz);
        let two_mu = T::splat(2.0) * T::splat(self.mu);
        let tau = [div + two_mu * dx, div + two_mu * dy, div + two_mu * dz];
        let (mut mach2, mut c2_eps) = (u2, u2);
        if self.diagnostics {
            let r = ld(self.rho, c);
            // c² = n (p + B)/ρ from the stored (ρ, p), as Tait::sound_speed_sq_at.
            let c2 = T::splat(self.tait.n) * (ld(self.p, c) + T::splat(self.tait.b)) / r;
            mach2 = u2 / c2;
            // c²/ε: with ε < 1 and the full −∇p on the fluid the acoustic speed of
            // docs/physics.md eqs. (1)–(2) rises.
            c2_eps = c2 * r / ld(self.q, c);
        }
        (tau, CellLanes { u2, mach2, c2_eps })
    }

    /// The statistics of a block of cells from c on: `note` per lane, with the common case (every
    /// value finite, no new largest Mach number) in selects LLVM vectorises instead of a branchy
    /// scalar update per cell. The same statistics either way.
    #[inline(always)]
    fn note_block<T: Real>(&self, st: &mut Stats, c: usize, l: &CellLanes<T>) {
        let lanes = 0..T::LANES;
        let finite = |x: T| lanes.clone().fold(true, |ok, n| ok & (x.lane(n).abs() < f64::INFINITY));
        let max = |x: T, m: f64| {
            lanes
                .clone()
                .map(|n| x.lane(n))
                .fold(m, |m, y| if y > m { y } else { m })
        };
        let ok = finite(l.u2) && (!self.diagnostics || finite(l.mach2));
        if !ok || (self.diagnostics && max(l.mach2, 0.0) >= st.max_mach) {
            for n in lanes {
                self.note(st, c + n, l.u2.lane(n), l.mach2.lane(n), l.c2_eps.lane(n));
            }
        } else if self.diagnostics {
            st.max_u = max(l.u2, st.max_u);
            st.max_c = max(l.c2_eps, st.max_c);
        }
    }

    /// The statistics of one cell from its lane values.
    #[inline(always)]
    fn note(&self, st: &mut Stats, c: usize, u2: f64, mach2: f64, c2_eps: f64) {
        if !u2.is_finite() {
            st.bad_u = st.bad_u.min(c);
            return;
        }
        if !self.diagnostics {
            return;
        }
        if !mach2.is_finite() {
            st.bad_u = st.bad_u.min(c);
            return;
        }
        // The first (lowest) cell of the largest Mach number, as a scan in index order finds it: the
        // overlapping last block revisits cells below ones already seen.
        if mach2 > st.max_mach || (mach2 == st.max_mach && mach2 > 0.0 && c < st.mach_cell) {
            st.max_mach = mach2;
            st.mach_cell = c;
        }
        st.max_u = st.max_u.max(u2);
        st.max_c = st.max_c.max(c2_eps);
    }

    /// τ_xy, τ_xz, τ_yz on the edge(s) at e.
    #[inline(always)]
    fn edge<T: Real, const E: usize>(&self, e: usize) -> T {
        let ld = |p: Padded, i: usize| T::load(p, i);
        let ([ux, uy, uz], [s0, s1, s2], [i0, i1, i2]) = (self.u, self.s, self.ih);
        let mu = T::splat(self.mu);
        match E {
            0 => mu * ((ld(ux, e) - ld(ux, e - s1)) * T::splat(i1) + (ld(uy, e) - ld(uy, e - s0)) * T::splat(i0)),
            1 => mu * ((ld(ux, e) - ld(ux, e - s2)) * T::splat(i2) + (ld(uz, e) - ld(uz, e - s0)) * T::splat(i0)),
            _ => mu * ((ld(uy, e) - ld(uy, e - s2)) * T::splat(i2) + (ld(uz, e) - ld(uz, e - s1)) * T::splat(i1)),
        }
    }

    /// Row (j, k), its squared speeds noted in `st`.
    #[inline(always)]
    fn row(&self, j: usize, k: usize, out: [&mut [f64]; 6], st: &mut Stats) {
        let v = *self;
        let [txx, tyy, tzz, tyz, txz, txy] = out;
        let [nx, ny, nz] = v.n;
        let base = j * v.s[1] + k * v.s[2];
        let (cell_row, xy_row) = (k <= nz && j <= ny, k <= nz);
        if cell_row {
            let (txx, tyy, tzz) = (&mut txx[1..=nx], &mut tyy[1..=nx], &mut tzz[1..=nx]);
            blocks!(nx, v.eight, |i, T| {
                let c = base + 1 + i;
                let ([xx, yy, zz], l) = v.cells::<T>(c);
                if v.active {
                    xx.store(txx, i);
                    yy.store(tyy, i);
                    zz.store(tzz, i);
                }
                v.note_block::<T>(st, c, &l);
            });
        }
        if !v.active {
            return;
        }
        if xy_row && j <= ny + 1 {
            fill_row!(&mut txy[1..=nx + 1], base + 1, v.eight, |e, T| v.edge::<T, 0>(e));
        }
        if j <= ny {
            fill_row!(&mut txz[1..=nx + 1], base + 1, v.eight, |e, T| v.edge::<T, 1>(e));
        }
        if j <= ny + 1 {
            fill_row!(&mut tyz[1..=nx], base + 1, v.eight, |e, T| v.edge::<T, 2>(e));
        }
    }
}

impl RowTask for Pass2<'_> {
    type Out<'o> = [&'o mut [f64]; 6];
    type Ret = Stats;

    /// The rows of one task: `out` are its chunks, starting at padded index `first`.
    #[inline(always)]
    fn task(&self, first: usize, out: [&mut [f64]; 6]) -> Stats {
        let mut st = Stats::default();
        for_task_rows(
            self.s,
            first,
            out,
            #[inline(always)]
            |j, k, rows| {
                if k > 0 && j > 0 {
                    self.row(j, k, rows, &mut st);
                }
            },
        );
        // Squares throughout; the square roots only on the maxima.
        st.max_mach = st.max_mach.sqrt();
        st.max_u = st.max_u.sqrt();
        st.max_c = st.max_c.sqrt();
        st
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fluid::wc::lanes::{assert_lanes_equal as same, for_block_starts, test_grid, F4, F8};

    fn check<T: Real>(g: &Grid, v: &Pass2) {
        for_block_starts::<T>(g, |f| {
            let (tau, lanes) = v.cells::<T>(f);
            for a in 0..3 {
                same(tau[a], |x| v.cells::<f64>(x).0[a], "τ_aa", f);
            }
            same(lanes.u2, |x| v.cells::<f64>(x).1.u2, "|u|²", f);
            same(lanes.mach2, |x| v.cells::<f64>(x).1.mach2, "Ma²", f);
            same(lanes.c2_eps, |x| v.cells::<f64>(x).1.c2_eps, "c²/ε", f);
            same(v.edge::<T, 0>(f), |x| v.edge::<f64, 0>(x), "τ_xy", f);
            same(v.edge::<T, 1>(f), |x| v.edge::<f64, 1>(x), "τ_xz", f);
            same(v.edge::<T, 2>(f), |x| v.edge::<f64, 2>(x), "τ_yz", f);
        });
    }

    /// Every lane of pass 2's blocks of four and of eight (the normal stresses and the statistics' lane
    /// values of the cells, the three shear stresses on the edges) equals the scalar kernel, to
    /// the bit, with and without the diagnostics.
    #[test]
    fn pass2_lane_blocks_equal_the_scalar_kernel_bit_for_bit() {
        let (g, mut fill) = test_grid(13);
        let mut d = Derived::new(&g);
        let mut q = vec![0.0; g.len];
        fill(&mut d.rho, 900.0, 1100.0);
        fill(&mut d.p, 0.9e5, 1.1e5);
        fill(&mut q, 400.0, 1100.0);
        d.u.iter_mut().for_each(|u| fill(u, -1.0, 1.0));
        let tait = Tait::new(1000.0, 1e5, 7.0, 10.0);
        for diagnostics in [false, true] {
            let v = Pass2 {
                eight: false,
                n: g.n,
                s: g.s,
                ih: g.ih,
                mu: 1e-3,
                lam: -2.0 / 3.0 * 1e-3,
                active: true,
                diagnostics,
                tait,
                rho: Padded::new(&d.rho, &g),
                p: Padded::new(&d.p, &g),
                q: Padded::new(&q, &g),
                u: Padded::three(&d.u, &g),
            };
            check::<F4>(&g, &v);
            check::<F8>(&g, &v);
        }
    }
}

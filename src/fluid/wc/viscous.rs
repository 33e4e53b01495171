//! Pass 2: the viscous stress τ = (μb − 2/3 μs)(∇·u) I + μs (∇u + ∇uᵀ) where the MAC grid defines
//! it compactly (normal stresses at cell centres, shear stresses on cell edges), plus the cell
//! diagnostics that need the full velocity (Mach number, non-finite velocity).
//!
//! Stresses are stored, not recomputed per face: each is shared by four faces. Wall conditions
//! enter only through the velocity ghosts (no-slip: mirror about the wall velocity; free-slip: copy),
//! so a free-slip wall carries zero shear stress and a no-slip wall the one-sided half-cell gradient.

use rayon::prelude::*;

use super::derived::{Derived, Stats};
use super::grid::Grid;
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
    let row_len = g.s[1];
    let [nx, ny, nz] = g.n;
    let [s0, s1, s2] = g.s;
    let p1 = g.p[1];
    let [i0, i1, i2] = g.ih;
    let (mu, lam, active) = (visc.mu, visc.lambda, visc.active());
    let Derived {
        rho,
        p,
        u,
        tau_d,
        tau_o,
        ..
    } = d;
    let (rho, p, [ux, uy, uz]) = (&rho[..], &p[..], [&u[0][..], &u[1][..], &u[2][..]]);
    let [txx, tyy, tzz] = tau_d;
    let [tyz, txz, txy] = tau_o;
    txx.par_chunks_mut(row_len)
        .zip(tyy.par_chunks_mut(row_len))
        .zip(tzz.par_chunks_mut(row_len))
        .zip(tyz.par_chunks_mut(row_len))
        .zip(txz.par_chunks_mut(row_len))
        .zip(txy.par_chunks_mut(row_len))
        .enumerate()
        .map(|(r, (((((txx, tyy), tzz), tyz), txz), txy))| {
            let mut st = Stats::default();
            let (j, k) = (r % p1, r / p1);
            if k == 0 || j == 0 {
                return st;
            }
            let base = r * row_len;
            let (cell_row, xy_row) = (k <= nz && j <= ny, k <= nz);
            if cell_row {
                for i in 1..=nx {
                    let c = base + i;
                    let (ax, bx) = (ux[c], ux[c + s0]);
                    let (ay, by) = (uy[c], uy[c + s1]);
                    let (az, bz) = (uz[c], uz[c + s2]);
                    // Squares throughout: one division per cell, the square roots only on the maxima.
                    let u2 = 0.25 * ((ax + bx) * (ax + bx) + (ay + by) * (ay + by) + (az + bz) * (az + bz));
                    if !u2.is_finite() {
                        st.bad_u = st.bad_u.min(c);
                        continue;
                    }
                    if active {
                        let (dx, dy, dz) = ((bx - ax) * i0, (by - ay) * i1, (bz - az) * i2);
                        let div = lam * (dx + dy + dz);
                        txx[i] = div + 2.0 * mu * dx;
                        tyy[i] = div + 2.0 * mu * dy;
                        tzz[i] = div + 2.0 * mu * dz;
                    }
                    if !diagnostics {
                        continue;
                    }
                    let r = rho[c];
                    let c2 = tait.sound_speed_sq_at(r, p[c]);
                    let mach2 = u2 / c2;
                    if !mach2.is_finite() {
                        st.bad_u = st.bad_u.min(c);
                        continue;
                    }
                    if mach2 > st.max_mach {
                        st.max_mach = mach2;
                        st.mach_cell = c;
                    }
                    st.max_u = st.max_u.max(u2);
                    // c²/ε: with ε < 1 and the full −∇p on the fluid the acoustic speed of (1)-(2) rises.
                    st.max_c = st.max_c.max(c2 * r / q[c]);
                }
            }
            st.max_mach = st.max_mach.sqrt();
            st.max_u = st.max_u.sqrt();
            st.max_c = st.max_c.sqrt();
            if !active {
                return st;
            }
            if xy_row && j <= ny + 1 {
                for i in 1..=nx + 1 {
                    let e = base + i;
                    txy[i] = mu * ((ux[e] - ux[e - s1]) * i1 + (uy[e] - uy[e - s0]) * i0);
                }
            }
            if j <= ny {
                for i in 1..=nx + 1 {
                    let e = base + i;
                    txz[i] = mu * ((ux[e] - ux[e - s2]) * i2 + (uz[e] - uz[e - s0]) * i0);
                }
            }
            if j <= ny + 1 {
                for i in 1..=nx {
                    let e = base + i;
                    tyz[i] = mu * ((uy[e] - uy[e - s2]) * i2 + (uz[e] - uz[e - s1]) * i1);
                }
            }
            st
        })
        .reduce(Stats::default, Stats::merge)
}

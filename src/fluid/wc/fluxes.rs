//! Pass 3: one explicit Euler sub-step V = U + Δt L(U) of continuity (1) and momentum (2) on the MAC
//! grid, the implicit drag on V, and the SSP-RK3 convex combination W = a U0 + b V, written to the
//! output buffer row by row.
//!
//! Continuity: the flux through a face is its momentum m = (ε ρ)_f u, so Σ q ΔV changes only by the
//! wall fluxes, which are zero. Momentum (face of axis a): −∇·(m u) in conservative central form
//! (normal flux at cell centres, transverse fluxes on edges, both products of means), −∂p/∂x_a
//! from the two cells, +∇·τ from the stored stresses, + (ε ρ)_f g_a + the exchange force. Every
//! term is a difference of fluxes, so the total momentum changes only through walls and sources.

use rayon::prelude::*;

use super::derived::{Cons, Derived};
use super::exchange::FaceExchange;
use super::grid::Grid;

/// Everything the update kernel reads.
pub(crate) struct Kernel<'a> {
    pub g: &'a Grid,
    pub start: &'a Cons,
    pub inp: &'a Cons,
    pub d: &'a Derived,
    pub ex: &'a FaceExchange,
    pub gravity: [f64; 3],
    /// Faces updated per axis start at padded index 1 (periodic) or 2 (wall at face 1).
    pub first_face: [usize; 3],
    pub dt: f64,
    /// W = a U0 + b V.
    pub a: f64,
    pub b: f64,
}

impl Kernel<'_> {
    /// Net mass outflow per volume of cell c.
    #[inline(always)]
    fn div_m(&self, c: usize) -> f64 {
        let (m, s, ih) = (&self.inp.m, self.g.s, self.g.ih);
        (m[0][c + s[0]] - m[0][c]) * ih[0] + (m[1][c + s[1]] - m[1][c]) * ih[1] + (m[2][c + s[2]] - m[2][c]) * ih[2]
    }

    /// ∇·τ along A at face f (also used for the cell-centred output).
    #[inline(always)]
    pub fn div_tau<const A: usize>(g: &Grid, d: &Derived, f: usize) -> f64 {
        let (s, ih) = (g.s, g.ih);
        let mut v = (d.tau_d[A][f] - d.tau_d[A][f - s[A]]) * ih[A];
        for b in 0..3 {
            if b != A {
                let t = &d.tau_o[3 - A - b];
                v += (t[f + s[b]] - t[f]) * ih[b];
            }
        }
        v
    }

    /// The explicit right-hand side of momentum along A at face f.
    #[inline(always)]
    fn rhs<const A: usize>(&self, f: usize) -> f64 {
        let (s, ih) = (self.g.s, self.g.ih);
        let sa = s[A];
        let (u, m, q) = (&self.d.u, &self.inp.m, &self.inp.q);
        let (ua, ma) = (&u[A], &m[A]);
        let normal = |c: usize| 0.25 * (ma[c] + ma[c + sa]) * (ua[c] + ua[c + sa]);
        let mut adv = (normal(f) - normal(f - sa)) * ih[A];
        for b in 0..3 {
            if b != A {
                let (sb, mb) = (s[b], &m[b]);
                let edge = |e: usize| 0.25 * (mb[e - sa] + mb[e]) * (ua[e - sb] + ua[e]);
                adv += (edge(f + sb) - edge(f)) * ih[b];
            }
        }
        let grad_p = (self.d.p[f] - self.d.p[f - sa]) * ih[A];
        let qf = 0.5 * (q[f - sa] + q[f]);
        -adv - grad_p + Self::div_tau::<A>(self.g, self.d, f) + qf * self.gravity[A] + self.ex.force[A][f]
    }

    /// New momentum along A at face f.
    #[inline(always)]
    fn face<const A: usize>(&self, f: usize) -> f64 {
        let dt = self.dt;
        let mut mv = self.inp.m[A][f] + dt * self.rhs::<A>(f);
        if self.ex.has_drag {
            // Backward Euler on −K_f u + S_f with u = m/(ε ρ)_f of V itself: stable for any K.
            let sa = self.g.s[A];
            let (q, l) = (&self.inp.q, f - sa);
            let qf = 0.5 * ((q[l] - dt * self.div_m(l)) + (q[f] - dt * self.div_m(f)));
            mv = (mv + dt * self.ex.s[A][f]) / (1.0 + dt * self.ex.k[A][f] / qf);
        }
        self.a * self.start.m[A][f] + self.b * mv
    }

    /// One x-row (j, k) of every output: the cells, the x-faces, and the y- and z-faces whose
    /// low-side cell is in this row.
    fn row(&self, j: usize, k: usize, q: &mut [f64], m: [&mut [f64]; 3]) {
        let g = self.g;
        let [nx, ny, nz] = g.n;
        let base = (k * g.p[1] + j) * g.s[1];
        let [mx, my, mz] = m;
        for i in 1..=nx {
            let c = base + i;
            q[i] = self.a * self.start.q[c] + self.b * (self.inp.q[c] - self.dt * self.div_m(c));
        }
        for i in self.first_face[0]..=nx {
            mx[i] = self.face::<0>(base + i);
        }
        if j >= self.first_face[1] && j <= ny {
            for i in 1..=nx {
                my[i] = self.face::<1>(base + i);
            }
        }
        if k >= self.first_face[2] && k <= nz {
            for i in 1..=nx {
                mz[i] = self.face::<2>(base + i);
            }
        }
    }

    /// Runs the kernel over all x-rows in parallel; each row writes only its own chunk.
    pub fn run(&self, out: &mut Cons) {
        let (row_len, p1) = (self.g.s[1], self.g.p[1]);
        let [_, ny, nz] = self.g.n;
        let [mx, my, mz] = &mut out.m;
        out.q
            .par_chunks_mut(row_len)
            .zip(mx.par_chunks_mut(row_len))
            .zip(my.par_chunks_mut(row_len))
            .zip(mz.par_chunks_mut(row_len))
            .enumerate()
            .for_each(|(r, (((q, mx), my), mz))| {
                let (j, k) = (r % p1, r / p1);
                if (1..=ny).contains(&j) && (1..=nz).contains(&k) {
                    self.row(j, k, q, [mx, my, mz]);
                }
            });
    }
}

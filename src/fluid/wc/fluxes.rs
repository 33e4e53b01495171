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
use super::padded::Padded;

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

/// The stored viscous stresses as the divergence reads them.
#[derive(Clone, Copy)]
pub(crate) struct Stresses<'a> {
    pub tau_d: [Padded<'a>; 3],
    pub tau_o: [Padded<'a>; 3],
}

impl<'a> Stresses<'a> {
    pub fn new(g: &Grid, d: &'a Derived) -> Self {
        Stresses {
            tau_d: Padded::three(&d.tau_d, g),
            tau_o: Padded::three(&d.tau_o, g),
        }
    }

    /// ∇·τ along A at face f (also used for the cell-centred output).
    #[inline(always)]
    pub fn div_tau<const A: usize>(&self, g: &Grid, f: usize) -> f64 {
        let (s, ih) = (g.s, g.ih);
        let mut v = (self.tau_d[A].at(f) - self.tau_d[A].at(f - s[A])) * ih[A];
        for b in 0..3 {
            if b != A {
                let t = self.tau_o[3 - A - b];
                v += (t.at(f + s[b]) - t.at(f)) * ih[b];
            }
        }
        v
    }
}

/// The kernel's inputs as unchecked padded views (see padded.rs for why and why it is sound).
struct View<'a> {
    k: &'a Kernel<'a>,
    start_q: Padded<'a>,
    start_m: [Padded<'a>; 3],
    q: Padded<'a>,
    m: [Padded<'a>; 3],
    u: [Padded<'a>; 3],
    p: Padded<'a>,
    div_m: Padded<'a>,
    tau: Stresses<'a>,
    force: [Padded<'a>; 3],
    drag_k: [Padded<'a>; 3],
    drag_s: [Padded<'a>; 3],
}

impl View<'_> {
    /// The explicit right-hand side of momentum along A at face f.
    #[inline(always)]
    fn rhs<const A: usize>(&self, f: usize) -> f64 {
        let g = self.k.g;
        let (s, ih) = (g.s, g.ih);
        let sa = s[A];
        let (ua, ma, q) = (self.u[A], self.m[A], self.q);
        let normal = |c: usize| 0.25 * (ma.at(c) + ma.at(c + sa)) * (ua.at(c) + ua.at(c + sa));
        let mut adv = (normal(f) - normal(f - sa)) * ih[A];
        for b in 0..3 {
            if b != A {
                let (sb, mb) = (s[b], self.m[b]);
                let edge = |e: usize| 0.25 * (mb.at(e - sa) + mb.at(e)) * (ua.at(e - sb) + ua.at(e));
                adv += (edge(f + sb) - edge(f)) * ih[b];
            }
        }
        let grad_p = (self.p.at(f) - self.p.at(f - sa)) * ih[A];
        let qf = 0.5 * (q.at(f - sa) + q.at(f));
        -adv - grad_p + self.tau.div_tau::<A>(g, f) + qf * self.k.gravity[A] + self.force[A].at(f)
    }

    /// New momentum along A at face f.
    #[inline(always)]
    fn face<const A: usize, const DRAG: bool>(&self, f: usize) -> f64 {
        let dt = self.k.dt;
        let mut mv = self.m[A].at(f) + dt * self.rhs::<A>(f);
        if DRAG {
            // Backward Euler on −K_f u + S_f with u = m/(ε ρ)_f of V itself: stable for any K.
            let sa = self.k.g.s[A];
            let (q, l) = (self.q, f - sa);
            let qf = 0.5 * ((q.at(l) - dt * self.div_m.at(l)) + (q.at(f) - dt * self.div_m.at(f)));
            // (mv + Δt S)/(1 + Δt K/qf) with one division instead of two.
            mv = qf * (mv + dt * self.drag_s[A].at(f)) / (qf + dt * self.drag_k[A].at(f));
        }
        self.k.a * self.start_m[A].at(f) + self.k.b * mv
    }

    /// One x-row (j, k) of every output: the cells, the x-faces, and the y- and z-faces whose
    /// low-side cell is in this row. DRAG is a type parameter: the branch leaves the face loops.
    fn row<const DRAG: bool>(&self, j: usize, k: usize, q: &mut [f64], m: [&mut [f64]; 3]) {
        let kn = self.k;
        let g = kn.g;
        let [nx, ny, nz] = g.n;
        let base = (k * g.p[1] + j) * g.s[1];
        let (a, b, dt) = (kn.a, kn.b, kn.dt);
        // Lengths pinned to the row, so the loops below carry no bounds checks.
        let q = &mut q[..nx + 2];
        let [mx, my, mz] = m;
        let (mx, my, mz) = (&mut mx[..nx + 2], &mut my[..nx + 2], &mut mz[..nx + 2]);
        for i in 1..=nx {
            let c = base + i;
            q[i] = a * self.start_q.at(c) + b * (self.q.at(c) - dt * self.div_m.at(c));
        }
        for i in kn.first_face[0]..=nx {
            mx[i] = self.face::<0, DRAG>(base + i);
        }
        if j >= kn.first_face[1] && j <= ny {
            for i in 1..=nx {
                my[i] = self.face::<1, DRAG>(base + i);
            }
        }
        if k >= kn.first_face[2] && k <= nz {
            for i in 1..=nx {
                mz[i] = self.face::<2, DRAG>(base + i);
            }
        }
    }
}

impl Kernel<'_> {
    /// Runs the kernel over all x-rows in parallel; each row writes only its own chunk.
    pub fn run(&self, out: &mut Cons) {
        let g = self.g;
        let view = View {
            k: self,
            start_q: Padded::new(&self.start.q, g),
            start_m: Padded::three(&self.start.m, g),
            q: Padded::new(&self.inp.q, g),
            m: Padded::three(&self.inp.m, g),
            u: Padded::three(&self.d.u, g),
            p: Padded::new(&self.d.p, g),
            div_m: Padded::new(&self.d.div_m, g),
            tau: Stresses::new(g, self.d),
            force: Padded::three(&self.ex.force, g),
            drag_k: Padded::three(&self.ex.k, g),
            drag_s: Padded::three(&self.ex.s, g),
        };
        let (row_len, p1) = (g.s[1], g.p[1]);
        let [_, ny, nz] = g.n;
        let [mx, my, mz] = &mut out.m;
        let drag = self.ex.has_drag;
        out.q
            .par_chunks_mut(row_len)
            .zip(mx.par_chunks_mut(row_len))
            .zip(my.par_chunks_mut(row_len))
            .zip(mz.par_chunks_mut(row_len))
            .enumerate()
            .for_each(|(r, (((q, mx), my), mz))| {
                let (j, k) = (r % p1, r / p1);
                if (1..=ny).contains(&j) && (1..=nz).contains(&k) {
                    if drag {
                        view.row::<true>(j, k, q, [mx, my, mz]);
                    } else {
                        view.row::<false>(j, k, q, [mx, my, mz]);
                    }
                }
            });
    }
}

//! Pass 3: one explicit Euler sub-step V = U + Δt L(U) of continuity and momentum
//! (docs/physics.md eqs. (1), (2)) on the MAC grid, the implicit drag on V, and the SSP-RK3
//! convex combination W = a U0 + b V, written to the output buffer row by row.
//!
//! Continuity: the flux through a face is its momentum m = (ε ρ)_f u, so Σ q ΔV changes only by the
//! wall fluxes, which are zero. Momentum (face of axis a): −∇·(m u) in conservative central form
//! (normal flux at cell centres, transverse fluxes on edges, both products of means), −∂p/∂x_a
//! from the two cells, +∇·τ from the stored stresses, + (ε ρ)_f g_a + the exchange force. Every
//! term is a difference of fluxes, so the total momentum changes only through walls and sources.

use super::derived::{Cons, Derived};
use super::exchange::FaceExchange;
use super::grid::{for_task_rows, run_tasks, Grid};
use super::lanes::{eight_lanes, fill_row, run_task, Real, RowTask};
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
    pub fn div_tau<T: Real, const A: usize>(&self, s: [usize; 3], ih: [f64; 3], f: usize) -> T {
        let ld = |p: Padded, i: usize| T::load(p, i);
        let mut v = (ld(self.tau_d[A], f) - ld(self.tau_d[A], f - s[A])) * T::splat(ih[A]);
        for b in 0..3 {
            if b != A {
                let t = self.tau_o[3 - A - b];
                v = v + (ld(t, f + s[b]) - ld(t, f)) * T::splat(ih[b]);
            }
        }
        v
    }
}

/// The kernel's inputs as unchecked padded views (see padded.rs for why and why it is sound),
/// and its scalars by value: each row loop works on a copy of the view in locals, so LLVM sees
/// loop-invariant bases and strides instead of loads through `&Kernel` and `&Grid` that a store to
/// the output might change. That, and the output being its own `&mut` argument, is what lets it
/// vectorise the loops.
#[derive(Clone, Copy)]
struct View<'a> {
    s: [usize; 3],
    ih: [f64; 3],
    gravity: [f64; 3],
    dt: f64,
    a: f64,
    b: f64,
    n: [usize; 3],
    first_face: [usize; 3],
    /// Blocks of eight lanes (see lanes.rs).
    eight: bool,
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
    /// The explicit right-hand side of momentum along A at face f (and the next three for `F4`).
    #[inline(always)]
    fn rhs<T: Real, const A: usize>(&self, f: usize) -> T {
        let (s, ih) = (self.s, self.ih);
        let sa = s[A];
        let (ua, ma, q) = (self.u[A], self.m[A], self.q);
        let ld = |p: Padded, i: usize| T::load(p, i);
        let quarter = T::splat(0.25);
        let normal = |c: usize| quarter * (ld(ma, c) + ld(ma, c + sa)) * (ld(ua, c) + ld(ua, c + sa));
        let mut adv = (normal(f) - normal(f - sa)) * T::splat(ih[A]);
        for b in 0..3 {
            if b != A {
                let (sb, mb) = (s[b], self.m[b]);
                let edge = |e: usize| quarter * (ld(mb, e - sa) + ld(mb, e)) * (ld(ua, e - sb) + ld(ua, e));
                adv = adv + (edge(f + sb) - edge(f)) * T::splat(ih[b]);
            }
        }
        let grad_p = (ld(self.p, f) - ld(self.p, f - sa)) * T::splat(ih[A]);
        let qf = T::splat(0.5) * (ld(q, f - sa) + ld(q, f));
        -adv - grad_p + self.tau.div_tau::<T, A>(s, ih, f) + qf * T::splat(self.gravity[A]) + ld(self.force[A], f)
    }

    /// New momentum along A at face f (and the next three for `F4`).
    #[inline(always)]
    fn face<T: Real, const A: usize, const DRAG: bool>(&self, f: usize) -> T {
        let ld = |p: Padded, i: usize| T::load(p, i);
        let dt = T::splat(self.dt);
        let mut mv = ld(self.m[A], f) + dt * self.rhs::<T, A>(f);
        if DRAG {
            // Backward Euler on −K_f u + S_f with u = m/(ε ρ)_f of V itself: stable for any K.
            let sa = self.s[A];
            let (q, dm, l) = (self.q, self.div_m, f - sa);
            let qf = T::splat(0.5) * ((ld(q, l) - dt * ld(dm, l)) + (ld(q, f) - dt * ld(dm, f)));
            // (mv + Δt S)/(1 + Δt K/qf) with one division instead of two.
            mv = qf * (mv + dt * ld(self.drag_s[A], f)) / (qf + dt * ld(self.drag_k[A], f));
        }
        T::splat(self.a) * ld(self.start_m[A], f) + T::splat(self.b) * mv
    }

    /// One x-row (j, k) of every output: the cells, the x-faces, and the y- and z-faces whose
    /// low-side cell is in this row. DRAG is a type parameter: the branch leaves the face loops.
    #[inline(always)]
    fn row<const DRAG: bool>(&self, j: usize, k: usize, q: &mut [f64], mx: &mut [f64], my: &mut [f64], mz: &mut [f64]) {
        let [nx, ny, nz] = self.n;
        let base = j * self.s[1] + k * self.s[2];
        self.cells(base + 1, &mut q[1..=nx]);
        let x0 = self.first_face[0];
        self.faces::<0, DRAG>(base + x0, &mut mx[x0..=nx]);
        if j >= self.first_face[1] && j <= ny {
            self.faces::<1, DRAG>(base + 1, &mut my[1..=nx]);
        }
        if k >= self.first_face[2] && k <= nz {
            self.faces::<2, DRAG>(base + 1, &mut mz[1..=nx]);
        }
    }

    /// The rows of one task: `out` are its chunks (q, mx, my, mz), starting at padded index `first`.
    #[inline(always)]
    fn task<const DRAG: bool>(&self, first: usize, out: [&mut [f64]; 4]) {
        let [_, ny, nz] = self.n;
        for_task_rows(
            self.s,
            first,
            out,
            #[inline(always)]
            |j, k, [q, mx, my, mz]| {
                if (1..=ny).contains(&j) && (1..=nz).contains(&k) {
                    self.row::<DRAG>(j, k, q, mx, my, mz);
                }
            },
        );
    }

    /// Continuity on the cells from padded index `first` on. `out` is its own argument (not
    /// a field) so that LLVM knows no input aliases it, which is what lets it vectorise the loop.
    #[inline(always)]
    fn cells(&self, first: usize, out: &mut [f64]) {
        let v = *self;
        fill_row!(out, first, v.eight, |c, T| v.cell::<T>(c));
    }

    #[inline(always)]
    fn cell<T: Real>(&self, c: usize) -> T {
        let ld = |p: Padded, i: usize| T::load(p, i);
        let (a, b, dt) = (T::splat(self.a), T::splat(self.b), T::splat(self.dt));
        a * ld(self.start_q, c) + b * (ld(self.q, c) - dt * ld(self.div_m, c))
    }

    /// Momentum along A on the faces from padded index `first` on (see `cells` for `out`).
    #[inline(always)]
    fn faces<const A: usize, const DRAG: bool>(&self, first: usize, out: &mut [f64]) {
        let v = *self;
        fill_row!(out, first, v.eight, |f, T| v.face::<T, A, DRAG>(f));
    }
}

/// The update of one task, with or without the implicit drag.
struct Update<'a, const DRAG: bool>(View<'a>);

impl<const DRAG: bool> RowTask for Update<'_, DRAG> {
    type Out<'o> = [&'o mut [f64]; 4];
    type Ret = ();

    #[inline(always)]
    fn task(&self, first: usize, out: [&mut [f64]; 4]) {
        self.0.task::<DRAG>(first, out)
    }
}

impl Kernel<'_> {
    /// Runs the kernel over all x-rows in parallel; each row writes only its own chunk.
    pub fn run(&self, out: &mut Cons) {
        let view = self.view();
        let [mx, my, mz] = &mut out.m;
        let (none, both) = (|| (), |_, _| ());
        // DRAG is a type parameter: the branch leaves the face loops.
        if self.ex.has_drag {
            run_tasks(self.g, [&mut out.q, mx, my, mz], none, both, |first, out| {
                run_task(view.eight, &Update::<true>(view), first, out)
            })
        } else {
            run_tasks(self.g, [&mut out.q, mx, my, mz], none, both, |first, out| {
                run_task(view.eight, &Update::<false>(view), first, out)
            })
        }
    }

    fn view(&self) -> View<'_> {
        let g = self.g;
        View {
            s: g.s,
            ih: g.ih,
            gravity: self.gravity,
            dt: self.dt,
            a: self.a,
            b: self.b,
            n: g.n,
            first_face: self.first_face,
            eight: eight_lanes(),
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
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fluid::wc::lanes::{assert_lanes_equal as same, for_block_starts, test_grid, F4, F8};

    fn check<T: Real>(g: &Grid, v: &View) {
        for_block_starts::<T>(g, |f| {
            same(v.cell::<T>(f), |x| v.cell::<f64>(x), "cell", f);
            same(v.face::<T, 0, false>(f), |x| v.face::<f64, 0, false>(x), "x face", f);
            same(v.face::<T, 1, false>(f), |x| v.face::<f64, 1, false>(x), "y face", f);
            same(v.face::<T, 2, false>(f), |x| v.face::<f64, 2, false>(x), "z face", f);
            same(
                v.face::<T, 0, true>(f),
                |x| v.face::<f64, 0, true>(x),
                "x face, drag",
                f,
            );
            same(
                v.face::<T, 1, true>(f),
                |x| v.face::<f64, 1, true>(x),
                "y face, drag",
                f,
            );
            same(
                v.face::<T, 2, true>(f),
                |x| v.face::<f64, 2, true>(x),
                "z face, drag",
                f,
            );
        });
    }

    /// Every lane of a block of four or eight equals the scalar kernel at its face, to the bit: the
    /// block loads read the right cells and the lane arithmetic is the scalar arithmetic. (The
    /// rows shorter than a block, and nothing else, run the scalar kernel.)
    #[test]
    fn lane_blocks_equal_the_scalar_kernel_bit_for_bit() {
        let (g, mut fill) = test_grid(7);
        let (mut start, mut inp) = (Cons::new(&g, 1000.0), Cons::new(&g, 1000.0));
        let mut d = Derived::new(&g);
        let mut ex = FaceExchange::new(&g);
        for c in [&mut start, &mut inp] {
            fill(&mut c.q, 900.0, 1100.0);
            c.m.iter_mut().for_each(|m| fill(m, -1.0, 1.0));
        }
        for v in [&mut d.rho, &mut d.p, &mut d.div_m] {
            fill(v, 1.0, 1000.0);
        }
        for v in
            d.u.iter_mut()
                .chain(&mut d.tau_d)
                .chain(&mut d.tau_o)
                .chain(&mut ex.force)
                .chain(&mut ex.s)
        {
            fill(v, -1.0, 1.0);
        }
        ex.k.iter_mut().for_each(|k| fill(k, 0.0, 1e4));
        let kernel = Kernel {
            g: &g,
            start: &start,
            inp: &inp,
            d: &d,
            ex: &ex,
            gravity: [0.1, -0.2, -9.81],
            first_face: [2, 2, 2],
            dt: 1e-5,
            a: 0.75,
            b: 0.25,
        };
        let v = kernel.view();
        check::<F4>(&g, &v);
        check::<F8>(&g, &v);
    }
}

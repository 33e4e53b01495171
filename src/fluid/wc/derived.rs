//! The conserved state and what each Runge-Kutta stage derives from it first.
//!
//! Conserved: q = ε ρ per cell and the face momenta m_a = (ε ρ)_f u_a on the faces normal to axis a,
//! with (ε ρ)_f the mean of the two cells' q. Derived (pass 1): ρ = q/ε(t) and p = p(ρ) per cell,
//! u_a = m_a/(ε ρ)_f per face.

use super::grid::{for_task_rows, run_tasks, Grid};
use super::lanes::{blocks, eight_lanes, fill_row, run_task, Real, RowTask};
use super::open::OpenState;
use super::padded::Padded;
use super::tait::Tait;

/// One copy of the conserved variables (the Runge-Kutta stages keep three).
#[derive(Clone, Debug)]
pub(crate) struct Cons {
    pub q: Vec<f64>,
    pub m: [Vec<f64>; 3],
    /// Outlet pressures and the mass that came in (open.rs); empty in a closed box.
    pub open: OpenState,
}

impl Cons {
    pub fn new(g: &Grid, q: f64) -> Self {
        Cons {
            q: vec![q; g.len],
            m: [vec![0.0; g.len], vec![0.0; g.len], vec![0.0; g.len]],
            open: OpenState::default(),
        }
    }
}

/// Fields derived from a `Cons` at one stage time; reused across stages (no allocation per step).
#[derive(Clone, Debug)]
pub(crate) struct Derived {
    pub rho: Vec<f64>,
    pub p: Vec<f64>,
    pub u: [Vec<f64>; 3],
    /// Net mass outflow per volume Σ_a ∂m_a/∂x_a of each cell: the update reads it at a cell and
    /// at both cells of every face, so it is computed once here instead of seven times there.
    pub div_m: Vec<f64>,
    /// Normal viscous stresses τ_aa at cells.
    pub tau_d: [Vec<f64>; 3],
    /// Shear stresses on edges, indexed by the axis the edge runs along: [τ_yz, τ_xz, τ_xy].
    pub tau_o: [Vec<f64>; 3],
}

impl Derived {
    pub fn new(g: &Grid) -> Self {
        let z = || vec![0.0; g.len];
        Derived {
            rho: z(),
            p: z(),
            u: [z(), z(), z()],
            div_m: z(),
            tau_d: [z(), z(), z()],
            tau_o: [z(), z(), z()],
        }
    }
}

/// Per-stage diagnostics, merged with order-independent operations only (max/min), so the result
/// does not depend on how rayon split the rows.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub(crate) struct Stats {
    pub max_drho: f64,
    /// Smallest ε ρ (sets the viscous limit: the momentum diffusivity is μ/(ε ρ)).
    pub min_q: f64,
    pub max_mach: f64,
    pub mach_cell: usize,
    pub max_u: f64,
    /// Largest c/√ε (the acoustic speed of docs/physics.md eqs. (1)–(2) with the full −∇p on
    /// the fluid).
    pub max_c: f64,
    /// First (lowest padded index) cell with a bad density, or usize::MAX.
    pub bad_rho: usize,
    /// First cell with a non-finite velocity, or usize::MAX.
    pub bad_u: usize,
}

impl Default for Stats {
    fn default() -> Self {
        Stats {
            max_drho: 0.0,
            min_q: f64::INFINITY,
            max_mach: 0.0,
            mach_cell: usize::MAX,
            max_u: 0.0,
            max_c: 0.0,
            bad_rho: usize::MAX,
            bad_u: usize::MAX,
        }
    }
}

impl Stats {
    pub fn merge(a: Stats, b: Stats) -> Stats {
        let (max_mach, mach_cell) =
            if b.max_mach > a.max_mach || (b.max_mach == a.max_mach && b.mach_cell < a.mach_cell) {
                (b.max_mach, b.mach_cell)
            } else {
                (a.max_mach, a.mach_cell)
            };
        Stats {
            max_drho: a.max_drho.max(b.max_drho),
            min_q: a.min_q.min(b.min_q),
            max_mach,
            mach_cell,
            max_u: a.max_u.max(b.max_u),
            max_c: a.max_c.max(b.max_c),
            bad_rho: a.bad_rho.min(b.bad_rho),
            bad_u: a.bad_u.min(b.bad_u),
        }
    }
}

/// Pass 1: ρ, p at cells and u on faces, for ε = ε0 + θ (ε1 − ε0). The q ghosts must be filled.
pub(crate) fn derive(g: &Grid, tait: &Tait, c: &Cons, eps: [&[f64]; 2], theta: f64, d: &mut Derived) -> Stats {
    let Derived { rho, p, u, div_m, .. } = d;
    let [ux, uy, uz] = u;
    let view = Pass1::new(g, tait, c, eps, theta);
    // A few x-rows (j, k) per task: parallel for 2-D (nz = 1) meshes too.
    run_tasks(
        g,
        [rho, p, ux, uy, uz, div_m],
        Stats::default,
        Stats::merge,
        |first, out| run_task(view.eight, &view, first, out),
    )
}

/// Pass 1's inputs by value (see fluxes.rs `View` for why a copy in locals).
#[derive(Clone, Copy)]
struct Pass1<'a> {
    /// Blocks of eight lanes (see lanes.rs).
    eight: bool,
    n: [usize; 3],
    s: [usize; 3],
    ih: [f64; 3],
    theta: f64,
    inv_rho0: f64,
    tait: Tait,
    q: Padded<'a>,
    m: [Padded<'a>; 3],
    eps: [Padded<'a>; 2],
}

impl<'a> Pass1<'a> {
    fn new(g: &Grid, tait: &Tait, c: &'a Cons, eps: [&'a [f64]; 2], theta: f64) -> Self {
        Pass1 {
            eight: eight_lanes(),
            n: g.n,
            s: g.s,
            ih: g.ih,
            theta,
            inv_rho0: 1.0 / tait.rho0,
            tait: *tait,
            q: Padded::new(&c.q, g),
            m: Padded::three(&c.m, g),
            eps: [Padded::new(eps[0], g), Padded::new(eps[1], g)],
        }
    }

    /// ρ and p of the cell(s) at f.
    #[inline(always)]
    fn rho_p<T: Real>(&self, f: usize) -> (T, T) {
        let ld = |p: Padded, i: usize| T::load(p, i);
        let (e0, e1) = (ld(self.eps[0], f), ld(self.eps[1], f));
        let e = e0 + T::splat(self.theta) * (e1 - e0);
        let r = ld(self.q, f) / e;
        (r, self.tait.pressure_lanes(r))
    }

    /// u_A = m_A/(ε ρ)_f on the face(s) at f.
    #[inline(always)]
    fn vel<T: Real, const A: usize>(&self, f: usize) -> T {
        let ld = |p: Padded, i: usize| T::load(p, i);
        ld(self.m[A], f) / (T::splat(0.5) * (ld(self.q, f - self.s[A]) + ld(self.q, f)))
    }

    /// Σ_a ∂m_a/∂x_a of the cell(s) at c.
    #[inline(always)]
    fn div<T: Real>(&self, c: usize) -> T {
        let ld = |p: Padded, i: usize| T::load(p, i);
        let ([mx, my, mz], [_, s1, s2], [i0, i1, i2]) = (self.m, self.s, self.ih);
        (ld(mx, c + 1) - ld(mx, c)) * T::splat(i0)
            + (ld(my, c + s1) - ld(my, c)) * T::splat(i1)
            + (ld(mz, c + s2) - ld(mz, c)) * T::splat(i2)
    }

    /// Row (j, k): the cells and their x- and z-faces when j ≤ ny, and the y-faces (j runs to
    /// ny + 1 for the top y-wall faces).
    #[inline(always)]
    fn row(&self, j: usize, k: usize, out: [&mut [f64]; 6], st: &mut Stats) {
        let v = *self;
        let [rho, p, ux, uy, uz, dm] = out;
        let [nx, ny, _] = v.n;
        let base = j * v.s[1] + k * v.s[2];
        if j <= ny {
            let (rho, p) = (&mut rho[1..=nx], &mut p[1..=nx]);
            blocks!(nx, v.eight, |i, T| {
                let (r, pr) = v.rho_p::<T>(base + 1 + i);
                r.store(rho, i);
                pr.store(p, i);
            });
            // The statistics from the stored row. Comparisons and selects that LLVM vectorises
            // when every ρ is finite and positive (the rule), the scalar search for the first
            // bad cell only when one is not: f64::max/min and a branch per cell cost as much
            // as the blocks above.
            let ok = rho.iter().fold(true, |ok, &r| ok & (r > 0.0) & (r < f64::INFINITY));
            if ok {
                let q = v.q.row(base + 1, nx);
                let (mut drho, mut min_q) = (st.max_drho, st.min_q);
                for (&r, &q) in rho.iter().zip(q) {
                    let d = (r * v.inv_rho0 - 1.0).abs();
                    drho = if d > drho { d } else { drho };
                    min_q = if q < min_q { q } else { min_q };
                }
                (st.max_drho, st.min_q) = (drho, min_q);
            } else if let Some(i) = rho.iter().position(|&r| !(r.is_finite() && r > 0.0)) {
                st.bad_rho = st.bad_rho.min(base + 1 + i);
            }
            fill_row!(&mut ux[1..=nx + 1], base + 1, v.eight, |f, T| v.vel::<T, 0>(f));
            fill_row!(&mut dm[1..=nx], base + 1, v.eight, |c, T| v.div::<T>(c));
            fill_row!(&mut uz[1..=nx], base + 1, v.eight, |f, T| v.vel::<T, 2>(f));
        }
        fill_row!(&mut uy[1..=nx], base + 1, v.eight, |f, T| v.vel::<T, 1>(f));
    }
}

impl RowTask for Pass1<'_> {
    type Out<'o> = [&'o mut [f64]; 6];
    type Ret = Stats;

    /// The rows of one task: `out` are its chunks, starting at padded index `first`.
    #[inline(always)]
    fn task(&self, first: usize, out: [&mut [f64]; 6]) -> Stats {
        let [_, ny, nz] = self.n;
        let mut st = Stats::default();
        for_task_rows(
            self.s,
            first,
            out,
            #[inline(always)]
            |j, k, rows| {
                if (1..=nz).contains(&k) && (1..=ny + 1).contains(&j) {
                    self.row(j, k, rows, &mut st);
                }
            },
        );
        st
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fluid::wc::lanes::{assert_lanes_equal as same, for_block_starts, test_grid, F4, F8};

    fn check<T: Real>(g: &Grid, v: &Pass1) {
        for_block_starts::<T>(g, |f| {
            let (r, p) = v.rho_p::<T>(f);
            same(r, |x| v.rho_p::<f64>(x).0, "ρ", f);
            same(p, |x| v.rho_p::<f64>(x).1, "p", f);
            same(v.vel::<T, 0>(f), |x| v.vel::<f64, 0>(x), "u_x", f);
            same(v.vel::<T, 1>(f), |x| v.vel::<f64, 1>(x), "u_y", f);
            same(v.vel::<T, 2>(f), |x| v.vel::<f64, 2>(x), "u_z", f);
            same(v.div::<T>(f), |x| v.div::<f64>(x), "div m", f);
        });
    }

    /// Every lane of pass 1's blocks of four and of eight (ρ and p, the three face velocities, div m)
    /// equals the scalar kernel at its cell or face, to the bit, at an interior θ and at the
    /// end points (the companion of fluxes.rs's test for pass 3).
    #[test]
    fn pass1_lane_blocks_equal_the_scalar_kernel_bit_for_bit() {
        let (g, mut fill) = test_grid(11);
        let mut c = Cons::new(&g, 1000.0);
        fill(&mut c.q, 400.0, 1100.0);
        c.m.iter_mut().for_each(|m| fill(m, -1.0, 1.0));
        let (mut e0, mut e1) = (vec![0.0; g.len], vec![0.0; g.len]);
        fill(&mut e0, 0.4, 1.0);
        fill(&mut e1, 0.4, 1.0);
        let tait = Tait::new(1000.0, 1e5, 7.0, 10.0);
        for theta in [0.0, 0.37, 1.0] {
            let v = Pass1::new(&g, &tait, &c, [&e0, &e1], theta);
            check::<F4>(&g, &v);
            check::<F8>(&g, &v);
        }
    }
}

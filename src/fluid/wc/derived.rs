//! The conserved state and what each Runge-Kutta stage derives from it first.
//!
//! Conserved: q = ε ρ per cell and the face momenta m_a = (ε ρ)_f u_a on the faces normal to axis a,
//! with (ε ρ)_f the mean of the two cells' q. Derived (pass 1): ρ = q/ε(t) and p = p(ρ) per cell,
//! u_a = m_a/(ε ρ)_f per face.

use rayon::prelude::*;

use super::grid::Grid;
use super::tait::Tait;

/// One copy of the conserved variables (the Runge-Kutta stages keep three).
#[derive(Clone, Debug)]
pub(crate) struct Cons {
    pub q: Vec<f64>,
    pub m: [Vec<f64>; 3],
}

impl Cons {
    pub fn new(g: &Grid, q: f64) -> Self {
        Cons {
            q: vec![q; g.len],
            m: [vec![0.0; g.len], vec![0.0; g.len], vec![0.0; g.len]],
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
    /// Largest c/√ε (the acoustic speed of eq. 1-2 with the full −∇p on the fluid).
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
    let row_len = g.s[1];
    let [nx, ny, nz] = g.n;
    let (s1, s2, p1) = (g.s[1], g.s[2], g.p[1]);
    let (q, [mx, my, mz]) = (&c.q[..], [&c.m[0][..], &c.m[1][..], &c.m[2][..]]);
    let Derived { rho, p, u, div_m, .. } = d;
    let [ux, uy, uz] = u;
    let [i0, i1, i2] = g.ih;
    let inv_rho0 = 1.0 / tait.rho0;
    // One x-row (j, k) per task: parallel for 2-D (nz = 1) meshes too, and every value is computed
    // by the same code whatever the split, so the results do not depend on the thread count.
    rho.par_chunks_mut(row_len)
        .zip(p.par_chunks_mut(row_len))
        .zip(ux.par_chunks_mut(row_len))
        .zip(uy.par_chunks_mut(row_len))
        .zip(uz.par_chunks_mut(row_len))
        .zip(div_m.par_chunks_mut(row_len))
        .enumerate()
        .map(|(r, (((((rho, p), ux), uy), uz), dm))| {
            let mut st = Stats::default();
            let (j, k) = (r % p1, r / p1);
            if k == 0 || k > nz || j == 0 || j > ny + 1 {
                return st;
            }
            let base = r * row_len;
            if j <= ny {
                for i in 1..=nx {
                    let f = base + i;
                    let e = eps[0][f] + theta * (eps[1][f] - eps[0][f]);
                    let r = q[f] / e;
                    if !(r.is_finite() && r > 0.0) {
                        st.bad_rho = st.bad_rho.min(f);
                        continue;
                    }
                    rho[i] = r;
                    p[i] = tait.pressure(r);
                    st.max_drho = st.max_drho.max((r * inv_rho0 - 1.0).abs());
                    st.min_q = st.min_q.min(q[f]);
                }
                for i in 1..=nx + 1 {
                    let f = base + i;
                    ux[i] = mx[f] / (0.5 * (q[f - 1] + q[f]));
                }
                for i in 1..=nx {
                    let c = base + i;
                    dm[i] = (mx[c + 1] - mx[c]) * i0 + (my[c + s1] - my[c]) * i1 + (mz[c + s2] - mz[c]) * i2;
                }
                for i in 1..=nx {
                    let f = base + i;
                    uz[i] = mz[f] / (0.5 * (q[f - s2] + q[f]));
                }
            }
            for i in 1..=nx {
                let f = base + i;
                uy[i] = my[f] / (0.5 * (q[f - s1] + q[f]));
            }
            st
        })
        .reduce(Stats::default, Stats::merge)
}

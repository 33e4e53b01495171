//! The cell-centred fields the coupling reads, built after each advance from the staggered state:
//! u = mean of the two faces; ∇p and ∇·τ = mean of the two face values, where a wall or inlet
//! face (which has no momentum equation) takes the value of the interior face next to it, i.e. ∇p
//! is central inside and one-sided at walls.

use rayon::prelude::*;

use super::derived::Derived;
use super::fluxes::Stresses;
use super::grid::Grid;
use super::padded::Padded;
use crate::mesh::Vec3;

#[derive(Clone, Debug, Default)]
pub(crate) struct CellOutputs {
    pub velocity: Vec<Vec3>,
    pub pressure: Vec<f64>,
    pub grad_p: Vec<Vec3>,
    pub div_tau: Vec<Vec3>,
}

impl CellOutputs {
    pub fn new(g: &Grid) -> Self {
        let n = g.n_cells();
        CellOutputs {
            velocity: vec![Vec3::zeros(); n],
            pressure: vec![0.0; n],
            grad_p: vec![Vec3::zeros(); n],
            div_tau: vec![Vec3::zeros(); n],
        }
    }

    /// `live_ends[a]`: whether axis a's low and high boundary faces have a momentum equation
    /// (periodic axes and outlets; walls and inlets do not).
    pub fn update(&mut self, g: &Grid, live_ends: [[bool; 2]; 3], d: &Derived) {
        let [nx, ny, _] = g.n;
        let view = Faces {
            g,
            p: Padded::new(&d.p, g),
            u: Padded::three(&d.u, g),
            tau: Stresses::new(g, d),
            live_ends,
        };
        let rows = self
            .velocity
            .par_chunks_mut(nx)
            .zip(self.pressure.par_chunks_mut(nx))
            .zip(self.grad_p.par_chunks_mut(nx))
            .zip(self.div_tau.par_chunks_mut(nx))
            .enumerate()
            // A few rows per task, as in the passes (Grid::rows_per_task): one row of 8 cells
            // per task costs more to hand out than to compute.
            .with_min_len(g.rows_per_task());
        rows.for_each(|(r, (((vel, pres), gp), dt))| view.row(r % ny, r / ny, vel, pres, gp, dt));
    }
}

/// What a row of outputs reads.
struct Faces<'a> {
    g: &'a Grid,
    p: Padded<'a>,
    u: [Padded<'a>; 3],
    tau: Stresses<'a>,
    live_ends: [[bool; 2]; 3],
}

impl Faces<'_> {
    /// Whether the face of axis a at padded position i carries a momentum equation.
    #[inline(always)]
    fn live(&self, a: usize, i: usize) -> bool {
        let n = self.g.n[a];
        (i >= 2 && i <= n) || (i == 1 && self.live_ends[a][0]) || (i == n + 1 && self.live_ends[a][1])
    }

    /// (∇p, ∇·τ) along A on face f.
    #[inline(always)]
    fn face<const A: usize>(&self, f: usize) -> (f64, f64) {
        let (g, p) = (self.g, self.p);
        (
            (p.at(f) - p.at(f - g.s[A])) * g.ih[A],
            self.tau.div_tau::<f64, A>(g.s, g.ih, f),
        )
    }

    /// The cell value from its two faces along A: their mean, or the live one's value.
    #[inline(always)]
    fn pick<const A: usize>(&self, c: usize, pad: usize) -> (f64, f64) {
        let hi = c + self.g.s[A];
        match (self.live(A, pad), self.live(A, pad + 1)) {
            (true, true) => {
                let (l, h) = (self.face::<A>(c), self.face::<A>(hi));
                (0.5 * (l.0 + h.0), 0.5 * (l.1 + h.1))
            }
            (true, false) => self.face::<A>(c),
            (false, true) => self.face::<A>(hi),
            (false, false) => (0.0, 0.0),
        }
    }

    #[inline(always)]
    fn row(&self, j: usize, k: usize, vel: &mut [Vec3], pres: &mut [f64], gp: &mut [Vec3], dt: &mut [Vec3]) {
        let g = self.g;
        for i in 0..g.n[0] {
            let c = g.cell(i, j, k);
            pres[i] = self.p.at(c);
            let mean = |a: usize| 0.5 * (self.u[a].at(c) + self.u[a].at(c + g.s[a]));
            vel[i] = Vec3::new(mean(0), mean(1), mean(2));
            let [x, y, z] = [
                self.pick::<0>(c, i + 1),
                self.pick::<1>(c, j + 1),
                self.pick::<2>(c, k + 1),
            ];
            gp[i] = Vec3::new(x.0, y.0, z.0);
            dt[i] = Vec3::new(x.1, y.1, z.1);
        }
    }
}

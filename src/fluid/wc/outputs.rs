//! The cell-centred fields the coupling reads, built after each advance from the staggered state:
//! u = mean of the two faces; ∇p and ∇·τ = mean of the two face values, where a wall face (which
//! has no momentum equation) takes the value of the interior face next to it, i.e. ∇p is central
//! inside and one-sided at walls.

use rayon::prelude::*;

use super::derived::Derived;
use super::fluxes::Stresses;
use super::grid::Grid;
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

    pub fn update(&mut self, g: &Grid, periodic: [bool; 3], d: &Derived) {
        let [nx, ny, _] = g.n;
        // A face of axis a at padded position I carries a momentum equation.
        let live = |a: usize, i: usize| periodic[a] || (i >= 2 && i <= g.n[a]);
        let pick = |lo: Option<f64>, hi: Option<f64>| match (lo, hi) {
            (Some(x), Some(y)) => 0.5 * (x + y),
            (Some(x), None) | (None, Some(x)) => x,
            (None, None) => 0.0,
        };
        let grad = |a: usize, f: usize| (d.p[f] - d.p[f - g.s[a]]) * g.ih[a];
        let tau = Stresses::new(g, d);
        let divt = |a: usize, f: usize| match a {
            0 => tau.div_tau::<f64, 0>(g.s, g.ih, f),
            1 => tau.div_tau::<f64, 1>(g.s, g.ih, f),
            _ => tau.div_tau::<f64, 2>(g.s, g.ih, f),
        };
        self.velocity
            .par_chunks_mut(nx)
            .zip(self.pressure.par_chunks_mut(nx))
            .zip(self.grad_p.par_chunks_mut(nx))
            .zip(self.div_tau.par_chunks_mut(nx))
            .enumerate()
            // A few rows per task, as in the passes (Grid::rows_per_task): one row of 8 cells
            // per task cost more to hand out than to compute.
            .with_min_len(g.rows_per_task())
            .for_each(|(r, (((vel, pres), gp), dt))| {
                let (j, k) = (r % ny, r / ny);
                {
                    for i in 0..nx {
                        let (l, c) = (i, g.cell(i, j, k));
                        let pad = [i + 1, j + 1, k + 1];
                        pres[l] = d.p[c];
                        for a in 0..3 {
                            let hi = c + g.s[a];
                            vel[l][a] = 0.5 * (d.u[a][c] + d.u[a][hi]);
                            let (lo_live, hi_live) = (live(a, pad[a]), live(a, pad[a] + 1));
                            gp[l][a] = pick(lo_live.then(|| grad(a, c)), hi_live.then(|| grad(a, hi)));
                            dt[l][a] = pick(lo_live.then(|| divt(a, c)), hi_live.then(|| divt(a, hi)));
                        }
                    }
                }
            });
    }
}

//! Boundary conditions as ghost values in the padded frame, filled axis by axis (x, then y, then
//! z, each over the full padded extent of the other two axes, so edge and corner ghosts are
//! consistent). The kernels then need no boundary branches: walls enter only through these
//! ghosts and through the wall-normal faces, which hold zero momentum and are never updated.

use super::config::{WallBc, WcConfig};
use super::grid::Grid;

/// What one side of one axis does to one array.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Side {
    /// Leave the ghost alone (it is never read).
    Skip,
    /// Ghost = first interior value (zero gradient; free-slip tangential velocity).
    Copy,
    /// Ghost = 2 w − first interior value: the wall value w is reached half a cell out (no-slip).
    Mirror(f64),
    /// Ghost = the value one period away.
    Periodic,
}

#[derive(Clone, Debug)]
pub(crate) struct Boundary {
    walls: [[WallBc; 2]; 3],
}

impl Boundary {
    pub fn new(cfg: &WcConfig) -> Self {
        Boundary { walls: cfg.walls }
    }

    pub fn periodic(&self, a: usize) -> bool {
        self.walls[a][0] == WallBc::Periodic
    }

    /// Cell scalars (ε ρ, p): periodic wrap, otherwise zero gradient (only read when a wall
    /// face forms a face average, where the wall face's zero momentum makes the value irrelevant).
    pub fn fill_cells(&self, g: &Grid, v: &mut [f64]) {
        for a in 0..3 {
            let side = if self.periodic(a) { Side::Periodic } else { Side::Copy };
            fill_axis(g, a, v, [side, side]);
        }
    }

    /// Face momenta, and cell-centred normal stresses: only periodic axes need ghosts.
    pub fn fill_periodic(&self, g: &Grid, v: &mut [f64]) {
        for a in 0..3 {
            if self.periodic(a) {
                fill_axis(g, a, v, [Side::Periodic, Side::Periodic]);
            }
        }
    }

    /// Velocity component `comp` on its faces: tangential ghosts carry the wall condition.
    pub fn fill_velocity(&self, g: &Grid, comp: usize, v: &mut [f64]) {
        for a in 0..3 {
            let sides = self.walls[a].map(|w| match w {
                WallBc::Periodic => Side::Periodic,
                _ if a == comp => Side::Skip,
                WallBc::FreeSlip => Side::Copy,
                WallBc::NoSlip { velocity } => Side::Mirror(velocity[comp]),
            });
            fill_axis(g, a, v, sides);
        }
    }
}

fn fill_axis(g: &Grid, a: usize, v: &mut [f64], sides: [Side; 2]) {
    let (b, c) = ((a + 1) % 3, (a + 2) % 3);
    let (sa, n) = (g.s[a], g.n[a]);
    // Side by side, the kind matched once per side rather than once per ghost: these loops run
    // 15 times per Runge-Kutta stage.
    let lines = |f: &mut dyn FnMut(usize)| {
        for jb in 0..g.p[b] {
            for jc in 0..g.p[c] {
                f(jb * g.s[b] + jc * g.s[c]);
            }
        }
    };
    for (side, ghost, near, far) in [(sides[0], 0, sa, n * sa), (sides[1], (n + 1) * sa, n * sa, sa)] {
        match side {
            Side::Skip => {}
            Side::Copy => lines(&mut |base| v[base + ghost] = v[base + near]),
            Side::Mirror(w) => lines(&mut |base| v[base + ghost] = 2.0 * w - v[base + near]),
            Side::Periodic => lines(&mut |base| v[base + ghost] = v[base + far]),
        }
    }
}

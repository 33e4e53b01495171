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
    /// face forms a face average, where the wall face's zero momentum makes the value irrelevant;
    /// an outlet's pressure ghost is then set by open.rs).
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
                WallBc::FreeSlip | WallBc::Outlet { .. } => Side::Copy,
                WallBc::NoSlip { velocity } => Side::Mirror(velocity[comp]),
                // A uniform inflow normal to the face: no tangential velocity on it.
                WallBc::Inlet => Side::Mirror(0.0),
            });
            fill_axis(g, a, v, sides);
        }
    }
}

fn fill_axis(g: &Grid, a: usize, v: &mut [f64], sides: [Side; 2]) {
    for (side, ghost, near, far) in [(sides[0], 0, 1, g.n[a]), (sides[1], g.n[a] + 1, g.n[a], 1)] {
        // The kind matched once per side rather than once per ghost, and each kind its own
        // monomorphic loop: these fills run 15 times per Runge-Kutta stage, and through a
        // `dyn FnMut` per ghost they would cost a fifth of a pass on the segregation grid.
        match side {
            Side::Skip => {}
            Side::Copy => for_lines(g, a, ghost, near, v, |x| x),
            Side::Mirror(w) => for_lines(g, a, ghost, near, v, |x| 2.0 * w - x),
            Side::Periodic => for_lines(g, a, ghost, far, v, |x| x),
        }
    }
}

/// v[ghost plane] = value(v[source plane]) over the full padded extent of the other two axes;
/// `ghost` and `source` are padded indices along axis `a`.
#[inline(always)]
fn for_lines(g: &Grid, a: usize, ghost: usize, source: usize, v: &mut [f64], value: impl Fn(f64) -> f64) {
    let sa = g.s[a];
    let (gh, src) = (ghost * sa, source * sa);
    match a {
        // x: one ghost per padded row.
        0 => v.chunks_exact_mut(g.s[1]).for_each(|row| row[gh] = value(row[src])),
        // y: a contiguous row of the ghost plane in each z-plane.
        1 => v
            .chunks_exact_mut(g.s[2])
            .for_each(|plane| copy_block(plane, gh, src, sa, &value)),
        // z: one contiguous ghost plane.
        _ => copy_block(v, gh, src, sa, &value),
    }
}

/// v[to..to + len] = value(v[from..from + len]) for two disjoint blocks.
#[inline(always)]
fn copy_block(v: &mut [f64], to: usize, from: usize, len: usize, value: &impl Fn(f64) -> f64) {
    let (lo, hi) = v.split_at_mut(to.max(from));
    let (dst, src) = if to > from {
        (&mut hi[..len], &lo[from..from + len])
    } else {
        (&mut lo[to..to + len], &hi[..len])
    };
    dst.iter_mut().zip(src).for_each(|(x, &y)| *x = value(y));
}

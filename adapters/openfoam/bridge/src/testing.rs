//! What the transport test peer (src/bin/cfddem-transport-test-peer.rs) and the transport tests
//! share: the peer's mesh, its split into ranks, and the known function it answers steps with, so
//! that a test can check every field of a round trip. Not part of the C interface.

/// Per-axis faces of the peer's mesh on [0, 1] × [0, 0.5] × [0, 2]; `graded`: x and z faces
/// bunched towards the origin (x_i = L (i/n)^1.3), as a blockMesh simpleGrading would.
pub fn faces(dims: [usize; 3], graded: bool) -> [Vec<f64>; 3] {
    let len = [1.0, 0.5, 2.0];
    let axis = |a: usize| -> Vec<f64> {
        (0..=dims[a])
            .map(|i| {
                let s = i as f64 / dims[a] as f64;
                len[a] * if graded && a != 1 { s.powf(1.3) } else { s }
            })
            .collect()
    };
    [axis(0), axis(1), axis(2)]
}

/// The (i, j, k) of rank `rank`'s cells in its local order: rank r holds a slab of z layers, and
/// lists its cells backwards (so the local order differs from the global one and the DEM's map
/// is really exercised).
pub fn rank_cells(dims: [usize; 3], rank: usize, n_ranks: usize) -> Vec<[usize; 3]> {
    let k0 = rank * dims[2] / n_ranks;
    let k1 = (rank + 1) * dims[2] / n_ranks;
    let mut cells = Vec::with_capacity(dims[0] * dims[1] * (k1 - k0));
    for k in k0..k1 {
        for j in 0..dims[1] {
            for i in 0..dims[0] {
                cells.push([i, j, k]);
            }
        }
    }
    cells.reverse();
    cells
}

/// Centre (3), volume, bounds (6) of cell (i, j, k).
pub fn cell_geometry(f: &[Vec<f64>; 3], c: [usize; 3]) -> ([f64; 3], f64, [f64; 6]) {
    let lo = [f[0][c[0]], f[1][c[1]], f[2][c[2]]];
    let hi = [f[0][c[0] + 1], f[1][c[1] + 1], f[2][c[2] + 1]];
    let centre = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.5 * (lo[2] + hi[2])];
    let volume = (hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2]);
    (centre, volume, [lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]])
}

/// The peer's answer for one cell: (u, ∇p, ∇·τ, p) from (ε, force, K, v̄_p), the cell centre,
/// the step and the time. Every input enters, so a misplaced or lost value shows.
pub fn echo(
    eps: f64,
    f: [f64; 3],
    k: f64,
    vp: [f64; 3],
    centre: [f64; 3],
    step: i64,
    time: f64,
) -> ([f64; 3], [f64; 3], [f64; 3], f64) {
    let u = [2.0 * f[0] + vp[0] + eps, 2.0 * f[1] + vp[1], 2.0 * f[2] + vp[2] + k];
    let gp = [f[0] - centre[0], f[1] - centre[1], f[2] - centre[2]];
    let dt = [vp[0] * k, vp[1] * k, vp[2] * k];
    (u, gp, dt, 10.0 * eps + step as f64 + time)
}

/// The peer's step report: (time reached, solve s, pressure s, fluid steps, max Courant, continuity error).
pub fn echo_report(rank: usize, step: i64, time: f64, dt: f64) -> crate::CfddemStepReport {
    crate::CfddemStepReport {
        time: time + dt,
        solve_seconds: 1e-3 * (rank + 1) as f64,
        pressure_seconds: 0.25e-3 * (rank + 1) as f64,
        fluid_steps: step,
        max_courant: 0.1 + rank as f64,
        continuity_error: 1e-12,
    }
}

//! Shared by the transport tests: the test peer as the "solver", the known answer it gives, and
//! checks of a round trip. These test the transport (bridge + shared memory + cfddem's side), not
//! OpenFOAM.
#![allow(dead_code)]

use cfddem::fluid::openfoam::{Launch, OpenFoamConfig, OpenFoamSolver};
use cfddem::fluid::{ExchangeFields, FluidSolver};
use cfddem::mesh::Vec3;
use cfddem_bridge::testing::{echo, faces};
use rand::{Rng, SeedableRng};
use std::path::Path;
use std::time::Duration;

pub const PEER: &str = env!("CARGO_BIN_EXE_cfddem-transport-test-peer");

pub fn config(dir: &Path, dims: [usize; 3], graded: bool, ranks: usize, extra: &[&str]) -> OpenFoamConfig {
    let mut cmd = vec![
        PEER.to_string(),
        "--mesh".into(),
        format!("{},{},{}", dims[0], dims[1], dims[2]),
    ];
    if graded {
        cmd.push("--graded".into());
    }
    cmd.push("--ranks".into());
    cmd.push(ranks.to_string());
    cmd.extend(extra.iter().map(|s| s.to_string()));
    let mut launch = Launch::new(cmd, dir);
    launch.ranks_per_process = ranks;
    let mut c = OpenFoamConfig::new(launch, 1000.0, 1.0, 1e-3);
    c.startup_timeout = Duration::from_secs(20);
    c.stop_timeout = Duration::from_secs(10);
    c
}

/// Random inputs on the mesh.
pub fn random_inputs(n: usize, seed: u64) -> (Vec<f64>, ExchangeFields) {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let mut v = || {
        Vec3::new(
            rng.gen_range(-1.0..1.0),
            rng.gen_range(-1.0..1.0),
            rng.gen_range(-1.0..1.0),
        )
    };
    let fd: Vec<Vec3> = (0..n).map(|_| v()).collect();
    let vp: Vec<Vec3> = (0..n).map(|_| v()).collect();
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed + 1);
    let eps: Vec<f64> = (0..n).map(|_| rng.gen_range(0.3..1.0)).collect();
    let k: Vec<f64> = (0..n).map(|_| rng.gen_range(0.0..5.0)).collect();
    (
        eps,
        ExchangeFields {
            force_density: fd,
            implicit_coefficient: k,
            particle_velocity: vp,
        },
    )
}

/// Every cell's u, ∇p, ∇·τ, p equal the peer's known answer to what was sent (bit for bit:
/// the same arithmetic on the same doubles).
pub fn check_fields(s: &OpenFoamSolver, eps: &[f64], ex: &ExchangeFields, step: i64, time: f64) {
    let m = s.mesh();
    for g in 0..m.n_cells() {
        let c = m.centre(g);
        let a = |v: &Vec3| [v.x, v.y, v.z];
        let (u, gp, dt, p) = echo(
            eps[g],
            a(&ex.force_density[g]),
            ex.implicit_coefficient[g],
            a(&ex.particle_velocity[g]),
            [c.x, c.y, c.z],
            step,
            time,
        );
        assert_eq!(a(&s.velocity()[g]), u, "velocity of cell {g} at step {step}");
        assert_eq!(a(&s.viscous_stress_divergence()[g]), dt, "div tau of cell {g}");
        assert_eq!(s.pressure()[g], p, "pressure of cell {g}");
        // ∇p uses the centre the peer computed from its faces; cfddem's faces come from the
        // bounds it sent, so they agree to round-off.
        for i in 0..3 {
            assert!(
                (s.pressure_gradient()[g][i] - gp[i]).abs() < 1e-12,
                "grad p of cell {g}"
            );
        }
    }
}

pub fn expected_faces(dims: [usize; 3], graded: bool) -> [Vec<f64>; 3] {
    faces(dims, graded)
}

/// Whether process `pid` is gone (or a zombie nobody has reaped yet).
pub fn gone(pid: u32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        Err(_) => true,
        Ok(s) => s
            .rsplit(')')
            .next()
            .is_some_and(|rest| rest.trim_start().starts_with('Z')),
    }
}

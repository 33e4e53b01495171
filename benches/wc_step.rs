//! `cargo bench --bench wc_step`: the cost of one step of the built-in wc fluid on the segregation
//! grid (8×8×24 cells of 2.5 mm, c0 = 8 m/s), with a varying void fraction and implicit drag as in
//! a coupled run, advanced in exchange intervals of 32 DEM steps. Prints µs per fluid step
//! (the minimum of 7 runs of 3,000 steps, this host's speed drifts) for 1 and 2 threads, and a
//! hash of the final state: equal hashes across thread counts (and builds with and without
//! AVX2) are the bit-identity the kernels promise. The coupled cost against OpenFOAM is
//! `cfddem bench coupled` (BENCHMARKS.md).

use cfddem::fluid::{ExchangeFields, FluidSolver, WcConfig, WcSolver};
use cfddem::mesh::{RectilinearMesh, Vec3};
use std::time::Instant;

fn run(steps: u64) -> (f64, u64) {
    let mesh = RectilinearMesh::uniform(Vec3::zeros(), Vec3::new(0.02, 0.02, 0.06), [8, 8, 24]);
    let cfg = WcConfig {
        sound_speed: 8.0,
        ..WcConfig::default()
    };
    let mut s = WcSolver::new(mesh, cfg).expect("solver");
    let n = 8 * 8 * 24;
    let wave = |c: usize, k: f64| ((c as f64) * k).sin();
    let eps: Vec<f64> = (0..n).map(|c| 0.5 + 0.4 * wave(c, 0.37).abs()).collect();
    s.set_initial_void_fraction(&eps).expect("eps");
    s.set_hydrostatic().expect("hydrostatic");
    let ex = ExchangeFields {
        force_density: (0..n).map(|c| Vec3::new(0.0, 0.0, 10.0 * wave(c, 0.1))).collect(),
        implicit_coefficient: (0..n).map(|c| 1000.0 * (1.0 + wave(c, 0.2))).collect(),
        particle_velocity: (0..n).map(|c| Vec3::new(0.0, 0.0, -0.01 * wave(c, 0.3))).collect(),
    };
    let interval = 32.0 * 9.48e-6;
    let t0 = Instant::now();
    while s.fluid_steps() < steps {
        s.set_exchange(&ex);
        s.set_void_fraction(&eps);
        s.advance(interval).expect("advance");
    }
    let us = t0.elapsed().as_secs_f64() / s.fluid_steps() as f64 * 1e6;
    let bits = |h: u64, x: f64| (h ^ x.to_bits()).rotate_left(5);
    let h = s.velocity().iter().fold(0, |h, v| bits(bits(bits(h, v.x), v.y), v.z));
    (us, s.pressure().iter().fold(h, |h, &p| bits(h, p)))
}

fn main() {
    for threads in [1, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("pool");
        let runs: Vec<(f64, u64)> = (0..7).map(|_| pool.install(|| run(3000))).collect();
        let best = runs.iter().map(|r| r.0).fold(f64::INFINITY, f64::min);
        println!(
            "wc step, segregation grid 8x8x24, {threads} thread(s): {best:.1} us per fluid step (min of 7), state hash {:016x}",
            runs[0].1
        );
    }
}

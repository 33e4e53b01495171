//! `cfddem bench wc`: throughput of the built-in weakly-compressible solver.
//! 1. Single phase at n³ cells (default 64³): a closed box of water with a pressure pulse in
//!    it, advanced at the stable Δt; cell-updates per second = cells × fluid steps / seconds.
//! 2. Coupled, on a segregation case (default openfoam-case/segregation): a short run of the
//!    real coupled loop, its wall time split into DEM, coupling and fluid, and the fluid's own
//!    cell-updates per second inside the coupled run.
//! Each measurement is repeated and the median reported: this host's speed drifts by ±20 %.

use crate::fluid::{FluidSolver, WcConfig, WcSolver};
use crate::mesh::{RectilinearMesh, Vec3};
use crate::run::{run, RunOptions};
use crate::scene;
use std::path::Path;
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

fn pool(threads: usize) -> Result<rayon::ThreadPool, String> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| format!("cannot start {threads} threads: {e}"))
}

/// Cell-updates per second of `steps` fluid steps on an n³ box.
pub fn single_phase(n: usize, steps: u64) -> Result<f64, String> {
    let l = 0.064;
    let mesh = RectilinearMesh::uniform(Vec3::zeros(), Vec3::repeat(l), [n, n, n]);
    let mut s = WcSolver::new(mesh, WcConfig::default()).map_err(|e| e.to_string())?;
    // A Gaussian density bump: pressure waves everywhere, so no cell is trivially at rest.
    let rho: Vec<f64> = (0..n * n * n)
        .map(|c| {
            let x = s.mesh().centre(c) - Vec3::repeat(0.5 * l);
            1000.0 * (1.0 + 1e-3 * (-(x.norm_squared()) / (0.1 * l).powi(2)).exp())
        })
        .collect();
    s.set_density(&rho).map_err(|e| e.to_string())?;
    let dt = s.stable_dt();
    let t0 = Instant::now();
    s.advance(steps as f64 * dt).map_err(|e| e.to_string())?;
    let secs = t0.elapsed().as_secs_f64();
    Ok((n * n * n) as f64 * s.fluid_steps() as f64 / secs)
}

pub fn run_bench(n: usize, steps: u64, threads: &[usize], repeats: usize, case: &Path, end: f64) -> Result<(), String> {
    let repeats = repeats.max(1);
    println!(
        "cfddem bench wc: single phase {n}^3 = {} cells, {steps} steps; coupled {} to t = {end} s",
        n * n * n,
        case.display()
    );
    for &t in threads {
        let p = pool(t)?;
        let v: Vec<f64> = (0..repeats)
            .map(|_| p.install(|| single_phase(n, steps)))
            .collect::<Result<_, _>>()?;
        println!(
            "single phase {n}^3, {t} thread(s): median {:.3e} cell-updates/s over {repeats} runs (runs: {})",
            median(v.clone()),
            v.iter().map(|x| format!("{x:.3e}")).collect::<Vec<_>>().join(", ")
        );
    }
    let mut sc = scene::load(case).map_err(|e| e.to_string())?;
    sc.time.end = end;
    sc.output.vtk = false;
    let out = std::env::temp_dir().join(format!("cfddem-bench-wc-{}", std::process::id()));
    for &t in threads {
        let mut rows = Vec::new();
        for _ in 0..repeats {
            let opts = RunOptions {
                out_dir: out.clone(),
                threads: Some(t),
                fluid: None,
                progress: false,
                vtk: false,
                np: 1,
                checkpoint: Default::default(),
            };
            let s = run(&sc, &opts).map_err(|e| e.to_string())?;
            rows.push(s);
        }
        rows.sort_by(|a, b| a.wall_seconds.total_cmp(&b.wall_seconds));
        let s = &rows[rows.len() / 2];
        let fluid_rate = s.cells as f64 * s.fluid_steps as f64 / s.fluid_seconds.max(1e-12);
        println!(
            "coupled {} ({} particles, {} cells), {t} thread(s), median of {repeats}: {:.2} s wall for {:.3} s simulated = {:.1} s per simulated s; DEM {:.1} %, coupling {:.1} %, fluid {:.1} %; fluid {:.3e} cell-updates/s ({} fluid steps, {} DEM steps)",
            s.case,
            s.particles,
            s.cells,
            s.wall_seconds,
            s.simulated_seconds,
            s.wall_seconds / s.simulated_seconds,
            100.0 * s.dem_seconds / s.wall_seconds,
            100.0 * s.coupling_seconds / s.wall_seconds,
            100.0 * s.fluid_seconds / s.wall_seconds,
            fluid_rate,
            s.fluid_steps,
            s.dem_steps
        );
    }
    let _ = std::fs::remove_dir_all(&out);
    Ok(())
}

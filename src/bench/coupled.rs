//! `cfddem bench coupled`: the wall time of a coupled case per simulated second, on the wc and
//! the OpenFOAM back-ends, side by side with OpenFOAM's own CFD-DEM solver DPMFoam on the
//! equivalent set-up (the case benches/peers/dpmfoam-segregation, run by
//! benches/peers/dpmfoam-segregation.sh over the same simulated window). Runs alternate (this
//! host's speed drifts by ±20 %) and medians are reported.

use crate::run::{run, RunOptions};
use crate::scene::{self, FluidBackend};
use std::path::{Path, PathBuf};

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

fn dpmfoam(np: usize) -> Result<f64, String> {
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("benches/peers/dpmfoam-segregation.sh");
    let out = std::process::Command::new("bash")
        .arg(&script)
        .arg(np.to_string())
        .stderr(std::process::Stdio::inherit())
        .output()
        .map_err(|e| format!("cannot start {}: {e}", script.display()))?;
    let text = String::from_utf8_lossy(&out.stdout);
    if !out.status.success() {
        return Err(format!("the DPMFoam peer script failed ({}): {text}", out.status));
    }
    let line = text
        .lines()
        .rev()
        .find(|l| l.starts_with("DPMFOAM "))
        .ok_or("the DPMFoam peer script printed no result line")?;
    println!("{line}");
    line.split_whitespace()
        .find_map(|f| f.strip_prefix("seconds_per_simulated_second="))
        .and_then(|v| v.parse().ok())
        .ok_or_else(|| format!("cannot read seconds_per_simulated_second from: {line}"))
}

pub fn run_bench(
    case: &Path,
    end: f64,
    backends: &[FluidBackend],
    threads: usize,
    np: usize,
    repeats: usize,
    with_dpmfoam: bool,
) -> Result<(), String> {
    let mut sc = scene::load(case).map_err(|e| e.to_string())?;
    sc.time.end = end;
    sc.output.vtk = false;
    println!(
        "cfddem bench coupled: {} ({} particles) to t = {end} s, {threads} thread(s), OpenFOAM/DPMFoam on {np} rank(s)",
        case.display(),
        sc.particles.len()
    );
    let out = std::env::temp_dir().join(format!("cfddem-bench-coupled-{}", std::process::id()));
    let mut per_backend: Vec<Vec<f64>> = vec![Vec::new(); backends.len()];
    // The fluid part alone, s per simulated s: what the choice of method changes.
    let mut fluid_per: Vec<Vec<f64>> = vec![Vec::new(); backends.len()];
    let mut peer = Vec::new();
    for _ in 0..repeats.max(1) {
        for (k, b) in backends.iter().enumerate() {
            let opts = RunOptions {
                out_dir: out.join(b.name()),
                threads: Some(threads),
                fluid: Some(*b),
                progress: false,
                vtk: false,
                np: if *b == FluidBackend::OpenFoam { np } else { 1 },
                checkpoint: Default::default(),
            };
            let s = run(&sc, &opts).map_err(|e| e.to_string())?;
            let per = s.wall_seconds / s.simulated_seconds;
            let extra = match (
                s.figures.get("fluid_solver_seconds"),
                s.figures.get("fluid_pressure_seconds"),
            ) {
                (Some(a), Some(p)) => format!(
                    ", of the fluid: solver {:.2} s, pressure equation {:.2} s",
                    a.as_f64().unwrap_or(0.0),
                    p.as_f64().unwrap_or(0.0)
                ),
                _ => String::new(),
            };
            println!(
                "cfddem {}: {:.2} s wall = {per:.1} s per simulated s; DEM {:.2} s, coupling {:.2} s, fluid {:.2} s{extra}",
                b.name(),
                s.wall_seconds,
                s.dem_seconds,
                s.coupling_seconds,
                s.fluid_seconds
            );
            per_backend[k].push(per);
            fluid_per[k].push(s.fluid_seconds / s.simulated_seconds);
        }
        if with_dpmfoam {
            peer.push(dpmfoam(np)?);
        }
    }
    let _ = std::fs::remove_dir_all(&out);
    let fluid_median = |b: FluidBackend| {
        backends
            .iter()
            .position(|x| *x == b)
            .map(|k| median(fluid_per[k].clone()))
    };
    if let (Some(wc), Some(of)) = (fluid_median(FluidBackend::Wc), fluid_median(FluidBackend::OpenFoam)) {
        println!(
            "median fluid part: wc {wc:.2}, OpenFOAM {of:.2} s per simulated s; OpenFOAM/wc = {:.1}x",
            of / wc
        );
    }
    let theirs = with_dpmfoam.then(|| median(peer));
    for (k, b) in backends.iter().enumerate() {
        let ours = median(per_backend[k].clone());
        print!("median cfddem {}: {ours:.1} s per simulated s", b.name());
        match theirs {
            Some(t) => println!("; DPMFoam {t:.1}; DPMFoam/cfddem = {:.1}x", t / ours),
            None => println!(),
        }
    }
    Ok(())
}

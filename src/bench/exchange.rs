//! `cfddem bench exchange`: the round-trip time of one coupling exchange through the shared-memory
//! transport, against the transport test peer (cfddem-transport-test-peer, built with cfddem) —
//! it measures the transport, not a fluid solver. Two columns per mesh size:
//! - transport: loan, send, the peer receives and sends its loaned reply untouched, receive;
//! - with fields: `OpenFoamSolver::advance`, i.e. cfddem scatters ε, force, K, v̄_p straight into
//!   the loaned message, the peer reads them in place and writes u, ∇p, ∇·τ, p in place from a
//!   known function, cfddem gathers them onto its mesh.

use crate::fluid::openfoam::{Launch, OpenFoamConfig, OpenFoamSolver, SolverProcess};
use crate::fluid::{ExchangeFields, FluidSolver};
use crate::mesh::Vec3;
use crate::transport::{Command, DemEndpoint, RunInfo, DEFAULT_TIMEOUT};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

pub const PEER_NAME: &str = "cfddem-transport-test-peer";

/// The peer next to the cfddem executable (target/release after `cargo build --release`).
pub fn default_peer() -> Option<PathBuf> {
    let p = std::env::current_exe().ok()?.parent()?.join(PEER_NAME);
    p.exists().then_some(p)
}

/// A near-cubic mesh of about `n` cells.
fn dims_for(n: usize) -> [usize; 3] {
    match n {
        1_000 => [10, 10, 10],
        10_000 => [25, 20, 20],
        100_000 => [50, 50, 40],
        1_000_000 => [100, 100, 100],
        _ => {
            let s = (n as f64).cbrt().round().max(1.0) as usize;
            [s, s, n.div_ceil(s * s).max(1)]
        }
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[v.len() / 2]
}

fn peer_launch(peer: &Path, dims: [usize; 3], mode: &str, dir: &Path) -> Launch {
    Launch::new(
        vec![
            peer.display().to_string(),
            "--mesh".into(),
            format!("{},{},{}", dims[0], dims[1], dims[2]),
            "--mode".into(),
            mode.into(),
        ],
        dir,
    )
}

fn transport_only(peer: &Path, dims: [usize; 3], repeats: usize, dir: &Path) -> Result<f64, String> {
    let mut ep = DemEndpoint::create(1, DEFAULT_TIMEOUT).map_err(|e| e.to_string())?;
    let mut proc = SolverProcess::spawn(&peer_launch(peer, dims, "bare", dir), ep.run_id(), DEFAULT_TIMEOUT)?;
    ep.handshake(&RunInfo::default(), Duration::from_secs(60), &mut || proc.check())
        .map_err(|e| e.to_string())?;
    let mut times = Vec::with_capacity(repeats);
    for i in 0..repeats + 2 {
        let t = Instant::now();
        ep.step_fields(0).map_err(|e| e.to_string())?;
        ep.send_step(Command::Advance, 0.0, 1e-3).map_err(|e| e.to_string())?;
        ep.wait_replies(&mut || proc.check()).map_err(|e| e.to_string())?;
        // The first two warm the pages of the segments.
        if i >= 2 {
            times.push(t.elapsed().as_secs_f64());
        }
    }
    ep.stop(Duration::from_secs(10)).map_err(|e| e.to_string())?;
    proc.wait_exit(Duration::from_secs(10));
    Ok(median(times))
}

/// (median round trip, median of cfddem's scatter + gather inside it), seconds.
fn with_fields(peer: &Path, dims: [usize; 3], repeats: usize, dir: &Path) -> Result<(f64, f64), String> {
    let cfg = OpenFoamConfig::new(peer_launch(peer, dims, "echo", dir), 1000.0, 1.0, 1e-3);
    let mut s = OpenFoamSolver::start(&cfg).map_err(|e| e.to_string())?;
    let n = s.mesh().n_cells();
    s.init(&vec![0.6; n]).map_err(|e| e.to_string())?;
    s.set_exchange(&ExchangeFields {
        force_density: vec![Vec3::new(1.0, 2.0, 3.0); n],
        implicit_coefficient: vec![0.5; n],
        particle_velocity: vec![Vec3::new(0.1, 0.2, 0.3); n],
    });
    let mut times = Vec::with_capacity(repeats);
    let mut copies = Vec::with_capacity(repeats);
    for i in 0..repeats + 2 {
        let (t, c0) = (Instant::now(), s.copy_seconds());
        s.advance(1e-3).map_err(|e| e.to_string())?;
        if i >= 2 {
            times.push(t.elapsed().as_secs_f64());
            copies.push(s.copy_seconds() - c0);
        }
    }
    s.finish(Duration::from_secs(10)).map_err(|e| e.to_string())?;
    Ok((median(times), median(copies)))
}

pub fn run(sizes: &[usize], repeats: usize, peer: Option<PathBuf>) -> Result<(), String> {
    let peer = peer.or_else(default_peer).ok_or_else(|| {
        format!("{PEER_NAME} not found next to cfddem: build it with `cargo build --release` at the repository root, or pass --peer PATH")
    })?;
    let dir = std::env::temp_dir().join(format!("cfddem-bench-exchange-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    println!(
        "cfddem bench exchange: one coupling round trip through shared memory (iceoryx2) with the transport test peer"
    );
    println!("(transport only, not a fluid solver); median of {repeats} repeats after 2 warm-ups; step message 8n doubles, reply 10n;");
    println!("\"of it cfddem\": cfddem's scatter into the step message and gather out of the reply (the rest is the peer's pass over the fields and the transport)");
    println!();
    println!(
        "{:>10}  {:>12}  {:>14}  {:>16}  {:>18}",
        "cells", "MB each way", "transport µs", "with fields µs", "of it cfddem µs"
    );
    for &n in sizes {
        let dims = dims_for(n);
        let cells = dims[0] * dims[1] * dims[2];
        let r = if cells >= 1_000_000 {
            repeats.clamp(3, 11)
        } else {
            repeats
        };
        let a = transport_only(&peer, dims, r, &dir)?;
        let (b, copies) = with_fields(&peer, dims, r, &dir)?;
        println!(
            "{cells:>10}  {:>5.1} / {:<5.1}  {:>14.1}  {:>16.1}  {:>18.1}",
            (8 * cells * 8) as f64 / 1e6,
            (10 * cells * 8) as f64 / 1e6,
            a * 1e6,
            b * 1e6,
            copies * 1e6
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
    Ok(())
}

//! Checkpoint and restart of the OpenFOAM back-end. OpenFOAM keeps its state (U, p_rgh, phi,
//! epsilon) in its own time directories, written every whole number of exchanges
//! (`case_dir`'s writeInterval) and on STOP; a checkpoint names the directory written at its time,
//! plus what cfddem holds on its side of the channel: the exchange terms the next advance sends
//! (set at the last exchange before the checkpoint) and the last reply's fields and counters.
//! A restart starts cfddemFoam from that directory (controlDict `startTime`). The fields are
//! written in ASCII with 17 significant digits (`writePrecision`), which read back to the same
//! doubles, and cfddemFoam adopts cfddem's exact time at the first step, so in serial the
//! continuation reproduces the uninterrupted run (tests/suite/openfoam_checkpoint.rs checks it); this is
//! not guaranteed across OpenFOAM versions or rank counts.

use super::OpenFoamSolver;
use crate::fluid::FluidError;
use crate::mesh::Vec3;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

#[derive(Serialize)]
struct StateRef<'a> {
    time_dir: String,
    time: f64,
    ranks: usize,
    force_density: &'a [Vec3],
    implicit_coefficient: &'a [f64],
    particle_velocity: &'a [Vec3],
    velocity: &'a [Vec3],
    pressure: &'a [f64],
    grad_p: &'a [Vec3],
    div_tau: &'a [Vec3],
    fluid_steps: u64,
    solve_seconds: f64,
    pressure_seconds: f64,
}

#[derive(Deserialize)]
struct State {
    time_dir: String,
    time: f64,
    ranks: usize,
    force_density: Vec<Vec3>,
    implicit_coefficient: Vec<f64>,
    particle_velocity: Vec<Vec3>,
    velocity: Vec<Vec3>,
    pressure: Vec<f64>,
    grad_p: Vec<Vec3>,
    div_tau: Vec<Vec3>,
    fluid_steps: u64,
    solve_seconds: f64,
    pressure_seconds: f64,
}

/// Where rank `rank`'s time directories are.
fn rank_dir(case_dir: &Path, ranks: usize, rank: usize) -> PathBuf {
    if ranks > 1 {
        case_dir.join(format!("processor{rank}"))
    } else {
        case_dir.to_path_buf()
    }
}

/// The time directory of `case_dir` whose time is `time`, within `tolerance` (OpenFOAM names it
/// with 10 significant digits).
pub fn time_dir_at(case_dir: &Path, ranks: usize, time: f64, tolerance: f64) -> Option<String> {
    let entries = std::fs::read_dir(rank_dir(case_dir, ranks, 0)).ok()?;
    entries
        .filter_map(|e| e.ok())
        .filter(|e| e.path().is_dir())
        .filter_map(|e| {
            let name = e.file_name().to_str()?.to_string();
            let t: f64 = name.parse().ok()?;
            Some(((t - time).abs(), name))
        })
        .filter(|(d, _)| *d <= tolerance)
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, n)| n)
}

pub(super) fn save(s: &OpenFoamSolver) -> Result<Vec<u8>, FluidError> {
    // Exchanges are a coupling step apart, and so are the time directories at the least.
    let time_dir = time_dir_at(&s.case_dir, s.ranks, s.time, 1e-3 * s.coupling_dt).ok_or_else(|| {
        FluidError::State(format!(
            "OpenFOAM wrote no time directory for t = {:.10e} s in {} (it writes every writeInterval of system/controlDict and on stop)",
            s.time,
            rank_dir(&s.case_dir, s.ranks, 0).display()
        ))
    })?;
    let ex = &s.exchange;
    let state = StateRef {
        time_dir,
        time: s.time,
        ranks: s.ranks,
        force_density: &ex.force_density,
        implicit_coefficient: &ex.implicit_coefficient,
        particle_velocity: &ex.particle_velocity,
        velocity: &s.velocity,
        pressure: &s.pressure,
        grad_p: &s.grad_p,
        div_tau: &s.div_tau,
        fluid_steps: s.fluid_steps,
        solve_seconds: s.solve_seconds,
        pressure_seconds: s.pressure_seconds,
    };
    postcard::to_allocvec(&state).map_err(|e| FluidError::State(format!("cannot encode the OpenFOAM state: {e}")))
}

fn decode(bytes: &[u8]) -> Result<State, FluidError> {
    postcard::from_bytes(bytes).map_err(|e| FluidError::State(format!("cannot decode the OpenFOAM state: {e}")))
}

/// The time directory a checkpoint's OpenFOAM state continues from, checked to exist for every
/// rank in `case_dir` (before cfddemFoam is started from it).
pub fn time_dir_of(bytes: &[u8], case_dir: &Path, ranks: usize) -> Result<String, FluidError> {
    let s = decode(bytes)?;
    if s.ranks != ranks {
        return Err(FluidError::State(format!(
            "OpenFOAM ran on {} rank(s), this run asks for {ranks}; restart with --np {}",
            s.ranks, s.ranks
        )));
    }
    for rank in 0..ranks {
        let d = rank_dir(case_dir, ranks, rank).join(&s.time_dir);
        if !d.join("U").is_file() {
            return Err(FluidError::State(format!(
                "the OpenFOAM time directory {} (t = {:.10e} s) is missing or incomplete; it must stay in the run's openfoam folder for a restart",
                d.display(),
                s.time
            )));
        }
    }
    Ok(s.time_dir)
}

pub(super) fn restore(s: &mut OpenFoamSolver, bytes: &[u8]) -> Result<(), FluidError> {
    let st = decode(bytes)?;
    let n = s.map.mesh.n_cells();
    let ok = [st.velocity.len(), st.pressure.len(), st.grad_p.len(), st.div_tau.len()]
        .iter()
        .all(|&l| l == n)
        && [
            st.force_density.len(),
            st.implicit_coefficient.len(),
            st.particle_velocity.len(),
        ]
        .iter()
        .all(|&l| l == n || l == 0);
    if !ok {
        return Err(FluidError::State(format!(
            "its fields do not have the {n} cells of the OpenFOAM mesh"
        )));
    }
    s.time = st.time;
    s.exchange.force_density = st.force_density;
    s.exchange.implicit_coefficient = st.implicit_coefficient;
    s.exchange.particle_velocity = st.particle_velocity;
    s.velocity = st.velocity;
    s.pressure = st.pressure;
    s.grad_p = st.grad_p;
    s.div_tau = st.div_tau;
    s.steps_before = st.fluid_steps;
    s.fluid_steps = st.fluid_steps;
    s.solve_seconds = st.solve_seconds;
    s.pressure_seconds = st.pressure_seconds;
    Ok(())
}

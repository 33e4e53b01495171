//! `summary.json`: the run's figures for scripts, tests and comparisons (docs/cases.md lists the keys).

use serde::Serialize;
use std::collections::BTreeMap;

#[derive(Clone, Debug, Serialize)]
pub struct Summary {
    pub case: String,
    pub backend: String,
    pub particles: usize,
    pub cells: usize,
    pub simulated_seconds: f64,
    pub wall_seconds: f64,
    /// The split of wall_seconds: DEM, coupling (void fraction, forces, sources), fluid solver.
    pub dem_seconds: f64,
    pub coupling_seconds: f64,
    pub fluid_seconds: f64,
    pub dem_steps: u64,
    pub fluid_steps: u64,
    /// Largest Mach number reached (wc back-end only; null otherwise).
    pub max_mach: Option<f64>,
    pub dem_dt: f64,
    pub threads: usize,
    pub particle_steps_per_second: f64,
    pub neighbour_list_builds: u64,
    /// Particles summed after the threads' barrier in the last step (their partners belong to
    /// another thread; 0 on one thread): what the particles' order costs the parallel step.
    pub deferred_particles: usize,
    pub final_kinetic_energy: f64,
    /// The largest overlap over the smaller diameter of any contact at any step of the run.
    pub max_overlap_over_d: f64,
    /// The same in the final state.
    pub final_max_overlap_over_d: f64,
    /// Why the run stopped early: the numerical fault (exit 3), or the interruption; absent
    /// when it ran to its end.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fault: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub interrupted: Option<String>,
    /// The last checkpoint written (for `cfddem run CASE --restart`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub checkpoint: Option<String>,
    /// The case's own figures (docs/cases.md), e.g. terminal_velocity for sedimentation.
    #[serde(flatten)]
    pub figures: BTreeMap<String, serde_json::Value>,
}

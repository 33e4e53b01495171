//! The OpenFOAM back-end for one cfddem case: the OpenFOAM case written from the case file,
//! meshed (and decomposed for several ranks), and cfddemFoam started and handshaken — the
//! counterpart of building the wc solver from the scene.

use super::{case_dir, foam_tools, Launch, OpenFoamConfig, OpenFoamSolver};
use crate::scene::Scene;
use std::path::Path;

/// Writes the case into `dir` for exchanges every `coupling_dt`, runs blockMesh (and
/// decomposePar for `np` > 1) and starts cfddemFoam on `np` ranks.
pub fn start_for_scene(scene: &Scene, dir: &Path, np: usize, coupling_dt: f64) -> Result<OpenFoamSolver, String> {
    let solver = foam_tools::solver_path()?;
    case_dir::write_case(scene, dir, coupling_dt, scene.time.end)?;
    foam_tools::run_tool(dir, "blockMesh", &[])?;
    if np > 1 {
        case_dir::write_decompose_par_dict(scene, dir, np)?;
        foam_tools::run_tool(dir, "decomposePar", &["-force"])?;
    }
    let mut launch = Launch::new(vec![solver.display().to_string()], dir);
    launch.np = np;
    let mut config = OpenFoamConfig::new(launch, scene.fluid.density, scene.time.end, coupling_dt);
    config.semi_implicit = scene.fluid.coupling.semi_implicit;
    OpenFoamSolver::start(&config).map_err(|e| e.to_string())
}

/// The OpenFOAM side of a restart: the case rewritten to start from the checkpoint's time
/// directory (`state`, the bytes of `FluidSolver::save_state`), which must still be in `dir`, and
/// cfddemFoam started from it and given the rest of the state. The mesh (and the decomposition)
/// of the interrupted run are reused.
pub fn restart_for_scene(
    scene: &Scene,
    dir: &Path,
    np: usize,
    coupling_dt: f64,
    state: &[u8],
) -> Result<OpenFoamSolver, String> {
    let solver = foam_tools::solver_path()?;
    let start = super::restart::time_dir_of(state, dir, np).map_err(|e| e.to_string())?;
    case_dir::write_case_from(scene, dir, coupling_dt, scene.time.end, Some(&start))?;
    if np == 1 && !dir.join("constant/polyMesh/points").is_file() {
        foam_tools::run_tool(dir, "blockMesh", &[])?;
    }
    let mut launch = Launch::new(vec![solver.display().to_string()], dir);
    launch.np = np;
    let mut config = OpenFoamConfig::new(launch, scene.fluid.density, scene.time.end, coupling_dt);
    config.semi_implicit = scene.fluid.coupling.semi_implicit;
    let mut fluid = OpenFoamSolver::start(&config).map_err(|e| e.to_string())?;
    crate::fluid::FluidSolver::restore_state(&mut fluid, state).map_err(|e| e.to_string())?;
    Ok(fluid)
}

/// DEM steps between two OpenFOAM writes: a whole number of exchanges (of `interval` DEM steps of
/// `dt`) nearest to the case's output interval, so that every write falls on an exchange, where a
/// checkpoint can name it.
pub fn write_interval_steps(scene: &Scene, dt: f64, interval: u64) -> u64 {
    let interval = interval.max(1);
    let exchanges = (scene.time.output_interval / (interval as f64 * dt)).round().max(1.0) as u64;
    exchanges * interval
}

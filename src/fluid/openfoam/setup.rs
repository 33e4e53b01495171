//! The OpenFOAM back-end for one case: the OpenFOAM case written from its [`CaseSpec`], meshed
//! (and decomposed for several ranks), and cfddemFoam started and handshaken.

use super::case_dir::{self, CaseSpec};
use super::{foam_tools, Launch, OpenFoamConfig, OpenFoamSolver};
use std::path::Path;

/// How cfddemFoam is run for one case: the case, its ranks and the exchange mode.
#[derive(Clone, Debug, PartialEq)]
pub struct StartSpec {
    pub case: CaseSpec,
    /// MPI ranks (1: serial).
    pub np: usize,
    /// Carry the drag implicitly (the coupling's semi-implicit mode).
    pub semi_implicit: bool,
}

impl StartSpec {
    fn config(&self, solver: &Path, dir: &Path) -> OpenFoamConfig {
        let mut launch = Launch::new(vec![solver.display().to_string()], dir);
        launch.np = self.np;
        let c = &self.case;
        let mut config = OpenFoamConfig::new(launch, c.density, c.end_time, c.dt);
        config.semi_implicit = self.semi_implicit;
        (config.gravity, config.p0) = (c.gravity - c.periodic_gravity(), c.p0);
        config
    }
}

/// Writes the case into `dir`, runs blockMesh (and decomposePar for more than one rank) and
/// starts cfddemFoam.
pub fn start(spec: &StartSpec, dir: &Path) -> Result<OpenFoamSolver, String> {
    let solver = foam_tools::solver_path()?;
    case_dir::write_case(&spec.case, dir)?;
    foam_tools::run_tool(dir, "blockMesh", &[])?;
    if spec.np > 1 {
        case_dir::write_decompose_par_dict(spec.case.cells, dir, spec.np)?;
        foam_tools::run_tool(dir, "decomposePar", &["-force"])?;
    }
    OpenFoamSolver::start(&spec.config(&solver, dir)).map_err(|e| e.to_string())
}

/// The OpenFOAM side of a restart: the case rewritten to start from the checkpoint's time
/// directory (`state`, the bytes of `FluidSolver::save_state`), which must still be in `dir`, and
/// cfddemFoam started from it and given the rest of the state. The mesh (and the decomposition)
/// of the interrupted run are reused.
pub fn restart(spec: &StartSpec, dir: &Path, state: &[u8]) -> Result<OpenFoamSolver, String> {
    let solver = foam_tools::solver_path()?;
    let mut case = spec.case.clone();
    case.start = Some(super::restart::time_dir_of(state, dir, spec.np).map_err(|e| e.to_string())?);
    case_dir::write_case(&case, dir)?;
    if spec.np == 1 && !dir.join("constant/polyMesh/points").is_file() {
        foam_tools::run_tool(dir, "blockMesh", &[])?;
    }
    let mut fluid = OpenFoamSolver::start(&spec.config(&solver, dir)).map_err(|e| e.to_string())?;
    crate::fluid::FluidSolver::restore_state(&mut fluid, state).map_err(|e| e.to_string())?;
    Ok(fluid)
}

/// DEM steps between two OpenFOAM writes: a whole number of exchanges (of `interval` DEM steps of
/// `dt`) nearest to the case's output interval, so that every write falls on an exchange, where a
/// checkpoint can name it.
pub fn write_interval_steps(output_interval: f64, dt: f64, interval: u64) -> u64 {
    let interval = interval.max(1);
    let exchanges = (output_interval / (interval as f64 * dt)).round().max(1.0) as u64;
    exchanges * interval
}

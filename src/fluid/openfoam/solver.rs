//! [`OpenFoamSolver`]: the [`FluidSolver`] trait over a solver process. Fields set by the coupling
//! are buffered on cfddem's mesh; `advance` scatters them straight into each rank's loaned step
//! message (no intermediate copy), sends, waits for every rank, and gathers u, ∇p, ∇·τ and p from
//! the replies in place. The process is killed and reaped when the solver is dropped unfinished,
//! and an early exit is reported with its exit status and the last lines of its log.

use super::field_copy::{gather, scatter, Incoming, Outgoing};
use super::launch::{Launch, SolverProcess};
use super::mesh_map::{assemble_mesh, MeshMap};
use crate::cell_fields::ExchangeFields;
use crate::fluid::{FluidError, FluidSolver, StepReport};
use crate::mesh::{RectilinearMesh, Vec3};
use crate::transport::{Command, DemEndpoint, RunInfo, TransportError, DEFAULT_TIMEOUT};
use std::time::Duration;

#[derive(Clone, Debug)]
pub struct OpenFoamConfig {
    pub launch: Launch,
    /// Liquid density, kg/m³ (for total_mass and total_momentum; the solver may be kinematic).
    pub density: f64,
    pub end_time: f64,
    /// Nominal time between exchanges, s; also what `stable_dt` reports (OpenFOAM picks its own
    /// sub-steps inside an exchange).
    pub coupling_dt: f64,
    pub semi_implicit: bool,
    /// Gravity (without its components along periodic axes, where the pressure holds no
    /// hydrostatic part) and the pressure p0 at the top of the box of the generated case: its
    /// liquid at rest (`FluidSolver::rest_pressure`).
    pub gravity: Vec3,
    pub p0: f64,
    /// The longest silence (no message, no heartbeat) of a peer before it is reported as hung.
    pub timeout: Duration,
    /// How long the solver may take from launch to its handshake (mpirun, reading the case).
    pub startup_timeout: Duration,
    /// After STOP, how long the solver may take to write and exit.
    pub stop_timeout: Duration,
}

impl OpenFoamConfig {
    pub fn new(launch: Launch, density: f64, end_time: f64, coupling_dt: f64) -> Self {
        OpenFoamConfig {
            launch,
            density,
            end_time,
            coupling_dt,
            semi_implicit: false,
            gravity: Vec3::zeros(),
            p0: 0.0,
            timeout: DEFAULT_TIMEOUT,
            startup_timeout: Duration::from_secs(120),
            stop_timeout: Duration::from_secs(60),
        }
    }
}

pub struct OpenFoamSolver {
    // Drop order matters: see Drop.
    endpoint: DemEndpoint,
    process: SolverProcess,
    pub(super) map: MeshMap,
    density: f64,
    gravity: Vec3,
    p0: f64,
    pub(super) coupling_dt: f64,
    eps: Vec<f64>,
    pub(super) exchange: ExchangeFields,
    pub(super) velocity: Vec<Vec3>,
    pub(super) pressure: Vec<f64>,
    pub(super) grad_p: Vec<Vec3>,
    pub(super) div_tau: Vec<Vec3>,
    pub(super) time: f64,
    pub(super) fluid_steps: u64,
    pub(super) solve_seconds: f64,
    /// cfddem's own share of the exchanges: scattering into and gathering out of the messages.
    copy_seconds: f64,
    pub(super) pressure_seconds: f64,
    max_courant: f64,
    continuity_error: f64,
    /// The first failure: the channels are not usable after it.
    failed: Option<String>,
    finished: bool,
    stop_timeout: Duration,
    /// The OpenFOAM case (its time directories are the solver's state) and the rank count.
    pub(super) case_dir: std::path::PathBuf,
    pub(super) ranks: usize,
    /// Fluid steps of the run before a restart (the restarted solver counts from zero).
    pub(super) steps_before: u64,
}

impl OpenFoamSolver {
    /// Launches the solver, handshakes with every rank and builds the mesh and the cell map.
    pub fn start(config: &OpenFoamConfig) -> Result<Self, FluidError> {
        let ranks = config.launch.ranks();
        let mut endpoint =
            DemEndpoint::create(ranks, config.timeout).map_err(|e| FluidError::External(e.to_string()))?;
        let mut process =
            SolverProcess::spawn(&config.launch, endpoint.run_id(), config.timeout).map_err(FluidError::External)?;
        let info = RunInfo {
            end_time: config.end_time,
            coupling_dt: config.coupling_dt,
            semi_implicit: config.semi_implicit,
        };
        let cells = match endpoint.handshake(&info, config.startup_timeout, &mut || process.check()) {
            Ok(c) => c,
            Err(e) => return Err(FluidError::External(describe_failure(&e, &mut process))),
        };
        let map = assemble_mesh(&cells).map_err(|e| FluidError::InvalidConfig(format!("the solver's mesh: {e}")))?;
        let n = map.mesh.n_cells();
        Ok(OpenFoamSolver {
            endpoint,
            process,
            map,
            density: config.density,
            gravity: config.gravity,
            p0: config.p0,
            coupling_dt: config.coupling_dt,
            eps: vec![1.0; n],
            exchange: ExchangeFields::default(),
            velocity: vec![Vec3::zeros(); n],
            pressure: vec![0.0; n],
            grad_p: vec![Vec3::zeros(); n],
            div_tau: vec![Vec3::zeros(); n],
            time: 0.0,
            fluid_steps: 0,
            solve_seconds: 0.0,
            copy_seconds: 0.0,
            pressure_seconds: 0.0,
            max_courant: 0.0,
            continuity_error: 0.0,
            failed: None,
            finished: false,
            stop_timeout: config.stop_timeout,
            case_dir: config.launch.working_dir.clone(),
            ranks,
            steps_before: 0,
        })
    }

    /// CMD_INIT: the initial ε; the reply holds the initial fields (hydrostatic p and so on).
    pub fn init(&mut self, eps: &[f64]) -> Result<(), FluidError> {
        self.set_void_fraction(eps);
        self.step(Command::Init, 0.0).map(|_| ())
    }

    /// CMD_STOP, then waits for the solver to write and exit; a non-zero exit is an error.
    pub fn finish(&mut self, stop_timeout: Duration) -> Result<(), FluidError> {
        if self.finished {
            return Ok(());
        }
        self.finished = true;
        if let Some(f) = &self.failed {
            return Err(FluidError::External(f.clone()));
        }
        self.endpoint
            .stop(stop_timeout)
            .map_err(|e| FluidError::External(describe_failure(&e, &mut self.process)))?;
        match self.process.wait_exit(stop_timeout) {
            Some(s) if s.success() => Ok(()),
            Some(s) => Err(FluidError::External(format!(
                "after STOP {}",
                self.process.exit_message(s).replacen("exited early", "exited", 1)
            ))),
            None => Err(FluidError::External(format!(
                "the solver {} did not exit within {:.0} s of STOP; it was killed",
                self.process.label(),
                stop_timeout.as_secs_f64()
            ))),
        }
    }

    /// The solver process (tests send it signals).
    pub fn process(&self) -> &SolverProcess {
        &self.process
    }

    pub fn run_id(&self) -> &str {
        self.endpoint.run_id()
    }

    /// Wall seconds the solver spent in its steps (the slowest rank per step), and of those in
    /// the pressure equation: the fluid side of the cost split.
    pub fn solve_seconds(&self) -> f64 {
        self.solve_seconds
    }

    /// Seconds cfddem spent scattering fields into the step messages and gathering the replies.
    pub fn copy_seconds(&self) -> f64 {
        self.copy_seconds
    }

    pub fn pressure_seconds(&self) -> f64 {
        self.pressure_seconds
    }

    /// Largest Courant number of the last step.
    pub fn max_courant(&self) -> f64 {
        self.max_courant
    }

    pub fn continuity_error(&self) -> f64 {
        self.continuity_error
    }

    fn check_inputs(&self) -> Result<(), FluidError> {
        let n = self.map.mesh.n_cells();
        let ex = &self.exchange;
        let lens = [
            ("void fraction", self.eps.len()),
            ("force density", ex.force_density.len()),
            ("implicit coefficient", ex.implicit_coefficient.len()),
            ("particle velocity", ex.particle_velocity.len()),
        ];
        for (i, (name, len)) in lens.into_iter().enumerate() {
            // Exchange fields not set yet mean zero.
            if len != n && !(i > 0 && len == 0) {
                return Err(FluidError::InvalidInput(format!(
                    "{name} has {len} cells, the mesh {n}"
                )));
            }
        }
        Ok(())
    }

    /// Scatter, exchange, gather.
    fn step(&mut self, command: Command, dt: f64) -> Result<StepReport, FluidError> {
        if let Some(f) = &self.failed {
            return Err(FluidError::External(format!("the solver already failed: {f}")));
        }
        self.check_inputs()?;
        let r = self.exchange_fields(command, dt);
        if let Err(e) = &r {
            self.failed = Some(e.to_string());
        }
        r
    }

    fn exchange_fields(&mut self, command: Command, dt: f64) -> Result<StepReport, FluidError> {
        let fail = |e: TransportError, p: &mut SolverProcess| FluidError::External(describe_failure(&e, p));
        let copy_start = std::time::Instant::now();
        let src = Outgoing {
            eps: &self.eps,
            force_density: &self.exchange.force_density,
            implicit_coefficient: &self.exchange.implicit_coefficient,
            particle_velocity: &self.exchange.particle_velocity,
        };
        for (rank, cells) in self.map.global.iter().enumerate() {
            match self.endpoint.step_fields(rank) {
                Ok(f) => scatter(cells, &src, f),
                Err(e) => return Err(fail(e, &mut self.process)),
            }
        }
        let mut copy = copy_start.elapsed().as_secs_f64();
        if let Err(e) = self.endpoint.send_step(command, self.time, dt) {
            return Err(fail(e, &mut self.process));
        }
        let process = &mut self.process;
        if let Err(e) = self.endpoint.wait_replies(&mut || process.check()) {
            return Err(fail(e, &mut self.process));
        }
        let before = self.fluid_steps;
        let (mut solve, mut pressure) = (0.0f64, 0.0f64);
        self.max_courant = 0.0;
        for (rank, cells) in self.map.global.iter().enumerate() {
            let gather_start = std::time::Instant::now();
            let r = self.endpoint.reply(rank).expect("replies received");
            let mut dst = Incoming {
                velocity: &mut self.velocity,
                grad_p: &mut self.grad_p,
                div_tau: &mut self.div_tau,
                pressure: &mut self.pressure,
            };
            gather(cells, self.map.identity, &r, &mut dst);
            copy += gather_start.elapsed().as_secs_f64();
            if rank == 0 {
                self.time = r.report.time;
                self.fluid_steps = self.steps_before + r.report.fluid_steps.max(0) as u64;
                self.continuity_error = r.report.continuity_error;
            }
            // The ranks run in parallel: the step costs what its slowest rank took.
            solve = solve.max(r.report.solve_seconds);
            pressure = pressure.max(r.report.pressure_seconds);
            self.max_courant = self.max_courant.max(r.report.max_courant);
        }
        self.solve_seconds += solve;
        self.copy_seconds += copy;
        self.pressure_seconds += pressure;
        Ok(StepReport {
            sub_steps: self.fluid_steps.saturating_sub(before),
            max_mach: 0.0,
            max_density_variation: 0.0,
        })
    }
}

/// The transport's error, completed by what became of the process (its exit status and log
/// lines when it has exited: that usually says why).
fn describe_failure(e: &TransportError, p: &mut SolverProcess) -> String {
    if let TransportError::Aborted(m) = e {
        return m.clone();
    }
    // A killed solver's node is seen dead a moment before its parent can reap it.
    let status = p.exited().or_else(|| {
        matches!(e, TransportError::PeerDead { .. } | TransportError::PeerGone { .. })
            .then(|| p.wait_exit(Duration::from_millis(500)))
            .flatten()
    });
    match status {
        Some(s) => format!("{e}; {}", p.exit_message(s)),
        None => format!("{e} (solver process {}, log {})", p.label(), p.log_path().display()),
    }
}

impl FluidSolver for OpenFoamSolver {
    fn mesh(&self) -> &RectilinearMesh {
        &self.map.mesh
    }

    fn set_void_fraction(&mut self, eps: &[f64]) {
        self.eps.clear();
        self.eps.extend_from_slice(eps);
    }

    fn set_exchange(&mut self, ex: &ExchangeFields) {
        self.exchange.clone_from(ex);
    }

    fn set_initial_void_fraction(&mut self, eps: &[f64]) -> Result<(), FluidError> {
        self.init(eps)
    }

    fn finish(&mut self) -> Result<(), FluidError> {
        let t = self.stop_timeout;
        OpenFoamSolver::finish(self, t)
    }

    fn solver_seconds(&self) -> Option<(f64, f64)> {
        Some((self.solve_seconds, self.pressure_seconds))
    }

    fn exchange_copy_seconds(&self) -> Option<f64> {
        Some(self.copy_seconds)
    }

    fn save_state(&self) -> Result<Vec<u8>, FluidError> {
        super::restart::save(self)
    }

    fn restore_state(&mut self, bytes: &[u8]) -> Result<(), FluidError> {
        super::restart::restore(self, bytes)
    }

    fn advance(&mut self, dt: f64) -> Result<StepReport, FluidError> {
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(FluidError::InvalidInput(format!("advance by dt = {dt}")));
        }
        self.step(Command::Advance, dt)
    }

    fn time(&self) -> f64 {
        self.time
    }

    fn stable_dt(&self) -> f64 {
        self.coupling_dt
    }

    fn velocity(&self) -> &[Vec3] {
        &self.velocity
    }

    fn pressure(&self) -> &[f64] {
        &self.pressure
    }

    fn rest_pressure(&self) -> Option<Vec<f64>> {
        Some(super::rest_column::rest_pressure(
            &self.map.mesh,
            self.density,
            self.gravity,
            self.p0,
        ))
    }

    fn pressure_gradient(&self) -> &[Vec3] {
        &self.grad_p
    }

    fn viscous_stress_divergence(&self) -> &[Vec3] {
        &self.div_tau
    }

    fn total_mass(&self) -> f64 {
        let m = &self.map.mesh;
        (0..m.n_cells())
            .map(|c| self.eps.get(c).copied().unwrap_or(1.0) * self.density * m.volume(c))
            .sum()
    }

    // `inflow_mass` keeps the trait's 0: a measured inflow needs the open patches' flux summed
    // over each exchange's sub-steps in the step report, a bridge protocol change
    // (adapters/openfoam/README.md, "What cfddem reads back").

    fn total_momentum(&self) -> Vec3 {
        let m = &self.map.mesh;
        (0..m.n_cells())
            .map(|c| self.velocity[c] * (self.eps.get(c).copied().unwrap_or(1.0) * self.density * m.volume(c)))
            .sum()
    }

    fn fluid_steps(&self) -> u64 {
        self.fluid_steps
    }

    fn max_mach(&self) -> f64 {
        0.0
    }

    fn max_density_variation(&self) -> f64 {
        0.0
    }
}

impl Drop for OpenFoamSolver {
    fn drop(&mut self) {
        if !self.finished && self.failed.is_none() {
            // cfddem stops early (its own error, a panic): ask the solver to end, briefly.
            let _ = self.endpoint.stop(Duration::from_millis(500));
        }
        // Then make sure: kill and reap (no-op if it exited), and clean what the killed ranks
        // left in shared memory before our own channels close.
        self.process.kill();
        self.endpoint.cleanup_dead_peers();
    }
}

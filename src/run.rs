//! `cfddem run`: the pipeline scene → dem → (coupling → fluid) → output, with progress, fault
//! checks and the summary.

use crate::assemble;
use crate::checkpoint::{
    self, Checkpoint, CheckpointError, Fingerprint, Meta, OutputStateRef, Plan, RunCounters, Stop,
};
use crate::coupled_fluid::{CoupledFluid, CouplingFailure};
use crate::dem::diagnostics::diagnostics;
use crate::dem::{DemWorld, StepFault};
use crate::output::bed::BedRecorder;
use crate::output::figures::Figures;
use crate::output::{FrameSeries, ParticleFlow, ParticleFrame, SeriesWriter, Summary};
use crate::particle_exchange::ParticleExchange;
use crate::scene::{FluidBackend, Scene};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::time::Instant;

#[derive(Clone, Debug)]
pub struct RunOptions {
    pub out_dir: PathBuf,
    /// Worker threads (None: all cores).
    pub threads: Option<usize>,
    /// Overrides the case file's `[fluid] backend`.
    pub fluid: Option<FluidBackend>,
    /// Show a progress bar / progress lines.
    pub progress: bool,
    /// Write VTK frames (the case's `[output] vtk` and this must both be on).
    pub vtk: bool,
    /// MPI ranks of the OpenFOAM back-end (1: serial).
    pub np: usize,
    pub checkpoint: CheckpointOptions,
}

/// Restart, stop and signal handling; the default is a fresh run that ignores signals
/// (a library caller keeps its own handlers).
#[derive(Clone, Debug, Default)]
pub struct CheckpointOptions {
    /// Continue from this checkpoint (a file, a checkpoint folder, or a run's output folder).
    pub restart: Option<PathBuf>,
    /// Stop with a checkpoint at the first step boundary at or after this time, exactly as a
    /// signal would (tests the restart deterministically).
    pub stop_at: Option<f64>,
    /// Checkpoint and stop on SIGINT/SIGTERM.
    pub signals: bool,
}

/// Every way a run can fail, each with the exit code the CLI returns.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    #[error("{0}")]
    Case(String),
    #[error("the run stopped: {0}")]
    Fault(StepFault),
    #[error("{0}")]
    Io(String),
    /// Stopped on a signal or `--stop-at`, with a checkpoint to continue from; `code` is
    /// 128 + the signal (130 SIGINT, 143 SIGTERM), 0 for `--stop-at`.
    #[error("{message}")]
    Interrupted { message: String, code: i32 },
}

impl RunError {
    pub fn exit_code(&self) -> i32 {
        match self {
            RunError::Case(_) => 2,
            RunError::Fault(_) => 3,
            RunError::Io(_) => 1,
            RunError::Interrupted { code, .. } => *code,
        }
    }
}

impl From<CheckpointError> for RunError {
    fn from(e: CheckpointError) -> Self {
        match e {
            CheckpointError::Write { .. } => RunError::Io(e.to_string()),
            // A checkpoint that cannot be used is the same kind of mistake as a bad case file.
            _ => RunError::Case(e.to_string()),
        }
    }
}

fn io(what: &str, path: &std::path::Path) -> impl Fn(std::io::Error) -> RunError {
    let what = what.to_string();
    let path = path.display().to_string();
    move |e| RunError::Io(format!("cannot write {what} {path}: {e}"))
}

/// Checks for NaN, escaped particles and excessive overlap run every this many steps.
const FAULT_CHECK_INTERVAL: u64 = 100;

pub fn run(scene: &Scene, opts: &RunOptions) -> Result<Summary, RunError> {
    let backend = opts.fluid.unwrap_or(scene.fluid.backend);
    if backend != FluidBackend::None && scene.fluid.backend == FluidBackend::None {
        return Err(RunError::Case(format!(
            "--fluid {} needs the liquid: add a [fluid] section with cells, density, viscosity and sound_speed (docs/case-file.md)",
            backend.name()
        )));
    }
    if opts.np == 0 || (opts.np > 1 && backend != FluidBackend::OpenFoam) {
        return Err(RunError::Case(format!(
            "--np {} is for the OpenFOAM back-end (MPI ranks, at least 1); the DEM and the wc solver use --threads",
            opts.np
        )));
    }
    let threads = opts
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1));
    let pool = crate::threads::pool(threads, false).map_err(RunError::Io)?;
    pool.install(|| run_case(scene, opts, threads, backend))
}

/// The materials the particles are made of (index, name), for the series' columns.
fn species(scene: &Scene) -> Vec<(usize, String)> {
    let mut used = vec![false; scene.materials.len()];
    for m in (scene.particles.material.iter().copied()).chain(scene.inserts.iter().map(|s| s.material)) {
        if let Some(u) = used.get_mut(m as usize) {
            *u = true;
        }
    }
    (0..used.len())
        .filter(|&m| used[m])
        .map(|m| (m, scene.materials[m].name.clone()))
        .collect()
}

/// Everything written at each output time.
struct Outputs {
    dir: PathBuf,
    series: SeriesWriter,
    frames: FrameSeries,
    /// The fluid's frames, when there is a fluid.
    fluid_frames: Option<FrameSeries>,
    figures: Figures,
    /// Particles deleted and inserted so far.
    flow: ParticleFlow,
    /// The bed figures of a column with a velocity inlet (output/bed).
    bed: Option<BedRecorder>,
    vtk: bool,
    z0: f64,
}

/// Whether the case exchanges particles with its surroundings (open faces, insertion): its
/// series then counts them.
fn exchanges_particles(scene: &Scene) -> bool {
    ParticleExchange::new(scene).is_active()
}

impl Outputs {
    fn new(scene: &Scene, opts: &RunOptions, world: &DemWorld, fluid: bool) -> Result<Self, RunError> {
        let dir = opts.out_dir.clone();
        std::fs::create_dir_all(&dir).map_err(io("the output folder", &dir))?;
        let series_path = dir.join("series.csv");
        let series = SeriesWriter::create(&series_path, &species(scene), exchanges_particles(scene))
            .map_err(io("the series", &series_path))?;
        let frames = FrameSeries::new(&dir, "particles").map_err(io("VTK frames in", &dir))?;
        let fluid_frames = match fluid {
            true => Some(FrameSeries::new(&dir, "fluid").map_err(io("VTK frames in", &dir))?),
            false => None,
        };
        let densities: Vec<f64> = scene.materials.iter().map(|m| m.density).collect();
        let figures = Figures::for_particles(&world.state.particles, &densities);
        Ok(Outputs {
            dir,
            series,
            frames,
            fluid_frames,
            figures,
            flow: ParticleFlow::new(scene.materials.len()),
            bed: assemble::bed_recorder(scene).filter(|_| fluid),
            vtk: opts.vtk && scene.output.vtk,
            z0: scene.domain_min.z,
        })
    }

    /// The outputs of a restarted run, continued from the checkpoint's recorders.
    fn resume(scene: &Scene, opts: &RunOptions, state: checkpoint::OutputState) -> Result<Self, RunError> {
        let dir = opts.out_dir.clone();
        let series_path = dir.join("series.csv");
        let series = SeriesWriter::resume(
            &series_path,
            state.series_bytes,
            &species(scene),
            exchanges_particles(scene),
        )
        .map_err(|e| RunError::Case(format!("cannot continue the series {}: {e}", series_path.display())))?;
        let frames = FrameSeries::resume(&dir, "particles", state.frames).map_err(io("VTK frames in", &dir))?;
        let fluid_frames = state
            .fluid_frames
            .map(|f| FrameSeries::resume(&dir, "fluid", f))
            .transpose()
            .map_err(io("VTK frames in", &dir))?;
        Ok(Outputs {
            dir,
            series,
            frames,
            fluid_frames,
            figures: state.figures,
            flow: state.flow,
            bed: state.bed,
            vtk: opts.vtk && scene.output.vtk,
            z0: scene.domain_min.z,
        })
    }

    fn state(&self) -> Result<OutputStateRef<'_>, RunError> {
        Ok(OutputStateRef {
            series_bytes: self.series.bytes_written().map_err(io("the series in", &self.dir))?,
            frames: self.frames.frames(),
            fluid_frames: self.fluid_frames.as_ref().map(|f| f.frames()),
            figures: &self.figures,
            flow: &self.flow,
            bed: self.bed.as_ref(),
        })
    }

    fn write(&mut self, world: &DemWorld, coupling: Option<&CoupledFluid>) -> Result<(), RunError> {
        self.series
            .row(&diagnostics(&world.state), &self.flow)
            .map_err(io("the series in", &self.dir))?;
        self.figures.record(world.state.time, &world.state.particles, self.z0);
        if let (Some(bed), Some(c)) = (self.bed.as_mut(), coupling) {
            let eps = c.coupler.void_fraction().eps();
            bed.record(world.state.time, &world.state.particles, c.fluid.as_ref(), eps, true);
        }
        if self.vtk {
            self.frames
                .write(ParticleFrame::from_world(world))
                .map_err(io("a VTK frame in", &self.dir))?;
            if let (Some(frames), Some(c)) = (self.fluid_frames.as_mut(), coupling) {
                frames
                    .write(c.fluid_frame())
                    .map_err(io("a fluid VTK frame in", &self.dir))?;
            }
        }
        Ok(())
    }
}

impl From<CouplingFailure> for RunError {
    fn from(f: CouplingFailure) -> Self {
        match f {
            CouplingFailure::Setup(m) => RunError::Case(m),
            CouplingFailure::Fault(m) => RunError::Fault(StepFault(m)),
        }
    }
}

/// What the loop starts from: the scene (a fresh run) or a checkpoint (a restart).
struct Start {
    world: DemWorld,
    coupling: Option<CoupledFluid>,
    outputs: Outputs,
    counters: RunCounters,
    /// The checkpoint restarted from.
    checkpoint: Option<PathBuf>,
}

fn fresh(scene: &Scene, opts: &RunOptions, backend: FluidBackend, dt: f64) -> Result<Start, RunError> {
    let mut world = assemble::dem_world(scene, dt).map_err(RunError::Case)?;
    let mut outputs = Outputs::new(scene, opts, &world, backend != FluidBackend::None)?;
    let store = checkpoint::Store::new(&opts.out_dir);
    store.discard_after(None).map_err(|e| {
        RunError::Io(format!(
            "cannot remove the old checkpoints in {}: {e}",
            store.dir().display()
        ))
    })?;
    let _ = std::fs::remove_file(opts.out_dir.join("fault.ckpt"));
    let _ = std::fs::remove_file(opts.out_dir.join("fault_fluid.vtk"));
    let coupling = assemble::coupled_fluid(scene, backend, &mut world, &opts.out_dir.join("openfoam"), opts.np)?;
    world.compute_forces();
    outputs.write(&world, coupling.as_ref())?;
    let counters = RunCounters {
        interval: coupling.as_ref().map_or(0, |c| c.interval),
        ..Default::default()
    };
    Ok(Start {
        world,
        coupling,
        outputs,
        counters,
        checkpoint: None,
    })
}

fn restart(
    scene: &Scene,
    opts: &RunOptions,
    backend: FluidBackend,
    fingerprint: &Fingerprint,
    arg: &std::path::Path,
) -> Result<Start, RunError> {
    let (file, run_dir) = checkpoint::store::resolve(arg)?;
    let same = |a: &std::path::Path, b: &std::path::Path| match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    if !same(&run_dir, &opts.out_dir) {
        return Err(RunError::Case(format!(
            "--restart {}: a restarted run continues in the output folder of its checkpoint ({}), not in {}; leave out --out",
            arg.display(),
            run_dir.display(),
            opts.out_dir.display()
        )));
    }
    let ck = Checkpoint::read(&file)?;
    ck.check_matches(&file, fingerprint, backend, opts.np)?;
    let end = scene.time.end;
    if ck.dem.time >= end * (1.0 - 1e-12) {
        return Err(RunError::Case(format!(
            "the checkpoint {} is at t = {:.6e} s, which is already the end time [time] end = {end} s: nothing left to run; raise end to continue the run",
            file.display(),
            ck.dem.time
        )));
    }
    let coupling = match &ck.fluid {
        Some(state) => assemble::restored_coupled_fluid(
            scene,
            backend,
            state,
            ck.dem.time,
            ck.counters.interval,
            ck.dem.dt,
            &opts.out_dir.join("openfoam"),
            opts.np,
        )?,
        None if backend == FluidBackend::None => None,
        None => {
            return Err(RunError::Case(format!(
                "the checkpoint {} holds no fluid state; run from the start",
                file.display()
            )))
        }
    };
    let outputs = Outputs::resume(scene, opts, ck.outputs)?;
    let store = checkpoint::Store::new(&opts.out_dir);
    store.discard_after(Some(ck.dem.steps)).map_err(|e| {
        RunError::Io(format!(
            "cannot remove the newer checkpoints in {}: {e}",
            store.dir().display()
        ))
    })?;
    if opts.progress {
        eprintln!(
            "restarting from {} at t = {:.6e} s (DEM step {})",
            file.display(),
            ck.dem.time,
            ck.dem.steps
        );
    }
    Ok(Start {
        world: DemWorld::from_state(ck.dem),
        coupling,
        outputs,
        counters: ck.counters,
        checkpoint: Some(file),
    })
}

/// DEM steps between periodic checkpoints. With OpenFOAM a whole number of its write intervals,
/// so that every checkpoint has the time directory it continues from.
fn checkpoint_steps(scene: &Scene, dt: f64, counters: &RunCounters, backend: FluidBackend) -> Option<u64> {
    let steps = (scene.time.checkpoint_interval? / dt).round().max(1.0) as u64;
    if backend == FluidBackend::OpenFoam {
        let unit = assemble::openfoam_write_interval_steps(scene, dt, counters.interval);
        Some(steps.div_ceil(unit) * unit)
    } else {
        Some(steps)
    }
}

/// Writes a checkpoint of the current state: into the run's checkpoint folder, or to `to`.
fn save(
    plan: &mut Plan,
    world: &DemWorld,
    coupling: &Option<CoupledFluid>,
    outputs: &Outputs,
    counters: &RunCounters,
    to: Option<(&std::path::Path, &str)>,
) -> Result<PathBuf, RunError> {
    let fluid = coupling
        .as_ref()
        .map(|c| c.fluid.save_state())
        .transpose()
        .map_err(|e| {
            RunError::Io(format!(
                "cannot checkpoint the fluid at t = {:.6e} s: {e}",
                world.state.time
            ))
        });
    // The state at a fault is for inspection: without the fluid's part rather than none.
    let fluid = if to.is_some() { fluid.unwrap_or(None) } else { fluid? };
    let state = outputs.state()?;
    match to {
        None => Ok(plan.write(&world.state, &fluid, counters, state)?),
        Some((p, fault)) => {
            plan.write_fault(p, fault, &world.state, &fluid, counters, state)?;
            Ok(p.to_path_buf())
        }
    }
}

fn run_case(scene: &Scene, opts: &RunOptions, threads: usize, backend: FluidBackend) -> Result<Summary, RunError> {
    let dt = scene.time_step();
    let total_steps = (scene.time.end / dt).round().max(1.0) as u64;
    let steps_per_output = (scene.time.output_interval / dt).round().max(1.0) as u64;
    let fingerprint = Fingerprint::of(scene, backend);
    let particle_exchange = ParticleExchange::new(scene);
    let Start {
        mut world,
        mut coupling,
        mut outputs,
        counters: before,
        checkpoint: restarted_from,
    } = match &opts.checkpoint.restart {
        None => fresh(scene, opts, backend, dt)?,
        Some(arg) => restart(scene, opts, backend, &fingerprint, arg)?,
    };
    let meta = Meta {
        case_name: scene.name.clone(),
        fingerprint,
        cfddem_version: env!("CARGO_PKG_VERSION").to_string(),
        backend,
        np: opts.np,
        seed: scene.seed,
        time: 0.0,
        steps: 0,
        fault: None,
    };
    let every = checkpoint_steps(scene, dt, &before, backend);
    let mut plan = Plan::new(
        &opts.out_dir,
        meta,
        every,
        opts.checkpoint.stop_at,
        opts.checkpoint.signals,
    );
    plan.last = restarted_from;

    let mut progress = Progress::new(opts.progress, total_steps, scene.time.end);
    progress.resume_at(world.state.steps);
    let started = Instant::now();
    let mut last_exchange = before.last_exchange;
    let first_step = world.state.steps;
    // The counters as a checkpoint taken now would record them (wall times of all segments).
    let counters = |coupling: &Option<CoupledFluid>, last_exchange: u64| RunCounters {
        last_exchange,
        interval: before.interval,
        wall_seconds: before.wall_seconds + started.elapsed().as_secs_f64(),
        coupling_seconds: before.coupling_seconds + coupling.as_ref().map_or(0.0, |c| c.coupling_seconds),
        fluid_seconds: before.fluid_seconds + coupling.as_ref().map_or(0.0, |c| c.fluid_seconds),
    };
    let stepped = (|| -> Result<Option<Stop>, RunError> {
        while world.state.steps < total_steps {
            // As many steps at once as there are before the next exchange, check, output or
            // checkpoint (the same bits as one at a time; the threads wake once per batch).
            let s = world.state.steps;
            let mut k = (total_steps - s)
                .min(FAULT_CHECK_INTERVAL - s % FAULT_CHECK_INTERVAL)
                .min(steps_per_output - s % steps_per_output);
            if let Some(w) = coupling.as_ref() {
                k = k.min((last_exchange + w.interval).saturating_sub(s).max(1));
            }
            let k = plan.steps_to_next(s, first_step, world.state.time, world.state.dt, k);
            world.run_steps(k);
            let now = world.state.steps;
            let exchange_due = coupling.as_ref().is_some_and(|w| now - last_exchange == w.interval);
            let regular = now % FAULT_CHECK_INTERVAL == 0 || now % steps_per_output == 0 || now == total_steps;
            if particle_exchange.is_active() && (regular || exchange_due) {
                // Before the exchange, the fault check and the output: a particle past an open
                // face has left; and only at the boundaries every run has (not at a stop's).
                particle_exchange
                    .apply(&mut world, &mut outputs.flow)
                    .map_err(RunError::Case)?;
            }
            if let Some(w) = coupling.as_mut() {
                // Also at output times, so that the fluid frames show the fluid at the particles' time.
                let output_due = world.state.steps % steps_per_output == 0;
                if world.state.steps - last_exchange == w.interval || world.state.steps == total_steps || output_due {
                    let steps = world.state.steps - last_exchange;
                    w.advance(&mut world, steps)?;
                    last_exchange = world.state.steps;
                    // The bed's step means take every exchange of a step's last quarter; the
                    // output times are sampled by outputs.write.
                    if let Some(bed) = outputs.bed.as_mut() {
                        let (t, last) = (world.state.time, world.state.steps == total_steps);
                        if !output_due && !last && bed.averaging(t) {
                            let eps = w.coupler.void_fraction().eps();
                            bed.record(t, &world.state.particles, w.fluid.as_ref(), eps, false);
                        }
                    }
                }
            }
            if world.state.steps % FAULT_CHECK_INTERVAL == 0 || world.state.steps == total_steps {
                world.check_faults().map_err(RunError::Fault)?;
                progress.update(world.state.steps, world.state.time);
            }
            if world.state.steps % steps_per_output == 0 || world.state.steps == total_steps {
                outputs.write(&world, coupling.as_ref())?;
            }
            // OpenFOAM's state is the time directory it writes at an exchange: stop and
            // checkpoint only there. The last step is checkpointed after the loop.
            let consistent = backend != FluidBackend::OpenFoam || world.state.steps == last_exchange;
            if world.state.steps < total_steps && consistent {
                if let Some(stop) = plan.stop_requested(world.state.time) {
                    return Ok(Some(stop));
                }
                if plan.due(world.state.steps, first_step) {
                    let c = counters(&coupling, last_exchange);
                    if let Err(e) = save(&mut plan, &world, &coupling, &outputs, &c, None) {
                        progress.finish();
                        eprintln!("warning: no checkpoint at t = {:.6e} s: {e}", world.state.time);
                    }
                }
            }
        }
        Ok(None)
    })();
    progress.finish();
    let out = &opts.out_dir;
    match stepped {
        Ok(None) => {}
        Ok(Some(stop)) => {
            // The fluid first: OpenFOAM writes the time directory the checkpoint names on its way out.
            if let Some(c) = coupling.as_mut() {
                c.fluid
                    .finish()
                    .map_err(|e| RunError::Fault(StepFault(format!("fluid: {e}"))))?;
            }
            let c = counters(&coupling, last_exchange);
            let path = save(&mut plan, &world, &coupling, &outputs, &c, None)?;
            let (code, how) = match stop {
                Stop::Signal(sig) => (128 + sig, format!("interrupted by {}", checkpoint::signal::name(sig))),
                Stop::At(_) => (0, "stopped (--stop-at)".to_string()),
            };
            let mut summary = summarize(scene, backend, &world, &coupling, &outputs, &c, threads, dt, out)?;
            summary.interrupted = Some(format!("{how} at t = {:.6e} s", world.state.time));
            summary.checkpoint = Some(path.display().to_string());
            write_summary(&summary, out)?;
            // The options the restart must repeat (the fingerprint refuses it without them).
            let mut again = String::new();
            if let Some(f) = opts.fluid {
                again += &format!(" --fluid {}", f.name());
            }
            if opts.np > 1 {
                again += &format!(" --np {}", opts.np);
            }
            return Err(RunError::Interrupted {
                message: format!(
                    "{how} at t = {:.6e} s: checkpoint in {}; continue with `cfddem run {}{again} --restart {}`",
                    world.state.time,
                    plan.dir().display(),
                    scene.case_file.display(),
                    plan.dir().display()
                ),
                code,
            });
        }
        Err(RunError::Fault(fault)) => {
            // Keep the state that failed for inspection: the particles as a VTK frame, everything
            // (fluid fields too) as a checkpoint file, and summary.json naming the fault.
            let _ = outputs.frames.write(ParticleFrame::from_world(&world));
            if let (Some(frames), Some(w)) = (outputs.fluid_frames.as_mut(), coupling.as_ref()) {
                let _ = frames.write(w.fluid_frame());
            }
            let c = counters(&coupling, last_exchange);
            let state = save(
                &mut plan,
                &world,
                &coupling,
                &outputs,
                &c,
                Some((&out.join("fault.ckpt"), &fault.to_string())),
            );
            let cells = coupling
                .as_ref()
                .and_then(|w| write_fault_cells(w, out, world.state.time).ok());
            if let Some(c) = coupling.as_mut() {
                // An external solver writes its fields too, if it still can.
                let _ = c.fluid.finish();
            }
            if let Ok(mut summary) = summarize(scene, backend, &world, &coupling, &outputs, &c, threads, dt, out) {
                summary.fault = Some(fault.to_string());
                summary.checkpoint = plan.last.as_ref().map(|p| p.display().to_string());
                let _ = write_summary(&summary, out);
            }
            let mut kept = match state {
                Ok(p) => format!("{}, the last VTK frame and summary.json", p.display()),
                Err(_) => format!("the last VTK frame and summary.json in {}", out.display()),
            };
            if let Some(p) = cells {
                kept += &format!(", the fluid cells in {}", p.display());
            }
            return Err(RunError::Fault(StepFault(format!(
                "{fault} [state at the fault: {kept}]"
            ))));
        }
        Err(e) => return Err(e),
    }
    if let Some(c) = coupling.as_mut() {
        c.fluid
            .finish()
            .map_err(|e| RunError::Fault(StepFault(format!("fluid: {e}"))))?;
    }
    let c = counters(&coupling, last_exchange);
    // The last state too, so that a run can be continued past its end time.
    if let Err(e) = save(&mut plan, &world, &coupling, &outputs, &c, None) {
        eprintln!("warning: no final checkpoint: {e}");
    }
    let mut summary = summarize(scene, backend, &world, &coupling, &outputs, &c, threads, dt, out)?;
    summary.checkpoint = plan.last.as_ref().map(|p| p.display().to_string());
    write_summary(&summary, out)?;
    for s in particle_exchange.shortfalls(&outputs.flow, world.state.time) {
        eprintln!(
            "warning: particles.insert[{}] placed {} of the {} particles due by the end: its region had no room for the rest (summary.json: insert_shortfall); enlarge the region or lower the rate",
            s.entry, s.placed, s.due
        );
    }
    Ok(summary)
}

/// The fluid cells at a fault, with ε before and after the clamp, for a look in ParaView.
fn write_fault_cells(w: &CoupledFluid, out: &std::path::Path, time: f64) -> std::io::Result<PathBuf> {
    let vf = w.coupler.void_fraction();
    let unclamped: Vec<f64> = vf
        .solid_volume()
        .iter()
        .enumerate()
        .map(|(c, s)| 1.0 - s / w.mesh.volume(c))
        .collect();
    let path = out.join("fault_fluid.vtk");
    let fields = crate::output::fault_cells::CellFields {
        velocity: w.fluid.velocity(),
        pressure: w.fluid.pressure(),
        void_fraction: vf.eps(),
        void_fraction_unclamped: &unclamped,
    };
    crate::output::fault_cells::write(&path, &w.mesh, time, &fields)?;
    Ok(path)
}

fn write_summary(summary: &Summary, out: &std::path::Path) -> Result<(), RunError> {
    let path = out.join("summary.json");
    let json = serde_json::to_vec_pretty(summary).expect("summary serialises");
    crate::output::write_atomic(&path, &json).map_err(io("the summary", &path))
}

/// summary.json of the run so far (all segments of a restarted run); writes the figures' CSV and PNG.
#[allow(clippy::too_many_arguments)]
fn summarize(
    scene: &Scene,
    backend: FluidBackend,
    world: &DemWorld,
    coupling: &Option<CoupledFluid>,
    outputs: &Outputs,
    counters: &RunCounters,
    threads: usize,
    dt: f64,
    out: &std::path::Path,
) -> Result<Summary, RunError> {
    let wall = counters.wall_seconds;
    let d = diagnostics(&world.state);
    let mut figures = outputs
        .figures
        .finish(out, &world.state.particles, scene.output.experiment_terminal_velocity)
        .map_err(io("the figures in", out))?;
    if let Some(bed) = &outputs.bed {
        figures.extend(
            bed.finish(out, &world.state.particles)
                .map_err(io("the bed figures in", out))?,
        );
    }
    if let Some(u) = scene.output.experiment_terminal_velocity {
        figures.insert("experiment_terminal_velocity".into(), serde_json::json!(u));
    }
    if let (Some(c), 1) = (coupling, world.state.particles.len()) {
        // The drag law's own terminal velocity in unbounded fluid at ε = 1: what the coupled run
        // would give without walls, confinement or self-induced flow.
        let p = &world.state.particles;
        let d = 2.0 * p.radius[0];
        let rho_p = p.mass[0] / (std::f64::consts::PI * d * d * d / 6.0);
        let u = crate::coupling::terminal_velocity(
            c.coupler.law(),
            d,
            rho_p,
            scene.fluid.density,
            scene.fluid.viscosity,
            scene.gravity.norm(),
        );
        figures.insert("drag_law_terminal_velocity".into(), serde_json::json!(u));
    }
    if coupling.is_some() {
        figures.insert("drag".into(), serde_json::json!(scene.fluid.coupling.drag));
    }
    if exchanges_particles(scene) {
        let f = &outputs.flow;
        figures.insert("particles_deleted".into(), serde_json::json!(f.total_deleted()));
        figures.insert("particles_inserted".into(), serde_json::json!(f.total_inserted()));
        figures.insert(
            "particles_deleted_mass".into(),
            serde_json::json!(f.deleted_mass.iter().sum::<f64>()),
        );
        let short = ParticleExchange::new(scene).shortfalls(f, world.state.time);
        if !short.is_empty() {
            // Not silent: the summary lists every entry whose region ran out of room.
            let list: Vec<serde_json::Value> = short
                .iter()
                .map(|s| serde_json::json!({"entry": s.entry, "due": s.due, "placed": s.placed}))
                .collect();
            figures.insert("insert_shortfall".into(), serde_json::json!(list));
        }
    }
    let (coupling_seconds, fluid_seconds) = (counters.coupling_seconds, counters.fluid_seconds);
    if let Some(w) = coupling {
        if backend == FluidBackend::Wc {
            figures.insert("sound_speed".into(), serde_json::json!(scene.fluid.sound_speed));
            figures.insert(
                "max_density_variation".into(),
                serde_json::json!(w.fluid.max_density_variation()),
            );
        }
        figures.insert("coupling_interval".into(), serde_json::json!(w.interval));
        let g = assemble::mean_pressure_gradient(scene);
        if g != crate::mesh::Vec3::zeros() {
            // The imposed drive of a periodic liquid, stated: it is part of the case's physics.
            figures.insert("mean_pressure_gradient".into(), serde_json::json!([g.x, g.y, g.z]));
        }
        if let Some((solve, pressure)) = w.fluid.solver_seconds() {
            // The external solver's own time inside fluid_seconds; the rest is the exchange.
            figures.insert("fluid_solver_seconds".into(), serde_json::json!(solve));
            figures.insert("fluid_pressure_seconds".into(), serde_json::json!(pressure));
        }
        if let Some(copy) = w.fluid.exchange_copy_seconds() {
            // cfddem's scatter into and gather out of the shared-memory messages.
            figures.insert("fluid_exchange_copy_seconds".into(), serde_json::json!(copy));
        }
    }
    Ok(Summary {
        case: scene.name.clone(),
        backend: backend.name().into(),
        particles: world.state.particles.len(),
        cells: coupling.as_ref().map_or(0, |w| w.fluid.mesh().n_cells()),
        simulated_seconds: world.state.time,
        wall_seconds: wall,
        dem_seconds: (wall - coupling_seconds - fluid_seconds).max(0.0),
        coupling_seconds,
        fluid_seconds,
        dem_steps: world.state.steps,
        fluid_steps: coupling.as_ref().map_or(0, |w| w.fluid.fluid_steps()),
        max_mach: coupling
            .as_ref()
            .filter(|_| backend == FluidBackend::Wc)
            .map(|w| w.fluid.max_mach()),
        dem_dt: dt,
        threads,
        particle_steps_per_second: world.state.particles.len() as f64 * world.state.steps as f64 / wall.max(1e-9),
        neighbour_list_builds: world.state.neighbours.builds,
        deferred_particles: world.deferred_particles(),
        final_kinetic_energy: d.kinetic_translational + d.kinetic_rotational,
        max_overlap_over_d: d.max_overlap_over_d.max(world.state.largest_overlap),
        final_max_overlap_over_d: d.max_overlap_over_d,
        fault: None,
        interrupted: None,
        checkpoint: None,
        figures,
    })
}

/// A progress bar with ETA on a terminal; plain lines every 10 % otherwise (logs, CI).
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    plain: bool,
    total: u64,
    end_time: f64,
    started: Instant,
    next_plain: u64,
    first: u64,
}

impl Progress {
    fn new(enabled: bool, total: u64, end_time: f64) -> Self {
        let tty = std::io::stderr().is_terminal();
        let bar = (enabled && tty).then(|| {
            let b = indicatif::ProgressBar::new(total);
            b.set_style(
                indicatif::ProgressStyle::with_template("{bar:40.cyan/blue} {percent:>3}% {msg} ETA {eta}")
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            b
        });
        Progress {
            bar,
            plain: enabled && !tty,
            total,
            end_time,
            started: Instant::now(),
            next_plain: total / 10,
            first: 0,
        }
    }

    /// A restarted run: the bar starts at its step, the rate counts this segment's steps only.
    fn resume_at(&mut self, step: u64) {
        self.first = step;
        if let Some(b) = &self.bar {
            b.set_position(step);
        }
        while self.next_plain <= step && self.total > 0 {
            self.next_plain += (self.total / 10).max(1);
        }
    }

    fn update(&mut self, step: u64, time: f64) {
        let rate = (step - self.first.min(step)) as f64 / self.started.elapsed().as_secs_f64().max(1e-9);
        if let Some(b) = &self.bar {
            b.set_position(step);
            b.set_message(format!("t = {time:.4} / {:.4} s, {rate:.0} steps/s", self.end_time));
        } else if self.plain && step >= self.next_plain {
            let eta = (self.total - step) as f64 / rate.max(1e-9);
            eprintln!(
                "{:3.0}%  t = {time:.4} / {:.4} s  {rate:.0} steps/s  ETA {eta:.0} s",
                100.0 * step as f64 / self.total as f64,
                self.end_time
            );
            self.next_plain += (self.total / 10).max(1);
        }
    }

    fn finish(&mut self) {
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
    }
}

//! `cfddem run`: the pipeline scene → dem → (coupling → fluid) → output, with progress, fault
//! checks and the summary.

use crate::coupled;
use crate::dem::diagnostics::diagnostics;
use crate::dem::setup::world_from_scene;
use crate::dem::{DemWorld, StepFault};
use crate::output::figures::Figures;
use crate::output::{FrameSeries, ParticleFrame, SeriesWriter, Summary};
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
}

impl RunError {
    pub fn exit_code(&self) -> i32 {
        match self {
            RunError::Case(_) => 2,
            RunError::Fault(_) => 3,
            RunError::Io(_) => 1,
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
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| RunError::Io(format!("cannot start {threads} worker threads: {e}")))?;
    pool.install(|| run_dem(scene, opts, threads, backend))
}

/// Everything written at each output time.
struct Outputs {
    dir: PathBuf,
    series: SeriesWriter,
    frames: FrameSeries,
    /// The fluid's frames, when there is a fluid.
    fluid_frames: Option<FrameSeries>,
    figures: Figures,
    vtk: bool,
    z0: f64,
}

impl Outputs {
    fn new(scene: &Scene, opts: &RunOptions, world: &DemWorld, fluid: bool) -> Result<Self, RunError> {
        let dir = opts.out_dir.clone();
        std::fs::create_dir_all(&dir).map_err(io("the output folder", &dir))?;
        let series_path = dir.join("series.csv");
        let series = SeriesWriter::create(&series_path).map_err(io("the series", &series_path))?;
        let frames = FrameSeries::new(&dir, "particles").map_err(io("VTK frames in", &dir))?;
        let fluid_frames = match fluid {
            true => Some(FrameSeries::new(&dir, "fluid").map_err(io("VTK frames in", &dir))?),
            false => None,
        };
        let densities: Vec<f64> = scene.materials.iter().map(|m| m.density).collect();
        let figures = Figures::for_particles(&world.particles, &densities);
        Ok(Outputs {
            dir,
            series,
            frames,
            fluid_frames,
            figures,
            vtk: opts.vtk && scene.output.vtk,
            z0: scene.domain_min.z,
        })
    }

    fn write(&mut self, world: &DemWorld, coupling: Option<&coupled::Coupling>) -> Result<(), RunError> {
        self.series
            .row(&diagnostics(world))
            .map_err(io("the series in", &self.dir))?;
        self.figures.record(world.time, &world.particles, self.z0);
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

impl From<coupled::CouplingFailure> for RunError {
    fn from(f: coupled::CouplingFailure) -> Self {
        match f {
            coupled::CouplingFailure::Setup(m) => RunError::Case(m),
            coupled::CouplingFailure::Fault(m) => RunError::Fault(StepFault(m)),
        }
    }
}

fn run_dem(scene: &Scene, opts: &RunOptions, threads: usize, backend: FluidBackend) -> Result<Summary, RunError> {
    let dt = scene.time_step();
    let mut world = world_from_scene(scene, dt);
    let total_steps = (scene.time.end / dt).round().max(1.0) as u64;
    let steps_per_output = (scene.time.output_interval / dt).round().max(1.0) as u64;
    let mut outputs = Outputs::new(scene, opts, &world, backend != FluidBackend::None)?;
    let mut coupling = match backend {
        FluidBackend::Wc => Some(coupled::Coupling::wc(scene, &mut world)?),
        FluidBackend::OpenFoam => Some(coupled::Coupling::openfoam(
            scene,
            &mut world,
            &opts.out_dir.join("openfoam"),
            opts.np,
        )?),
        _ => None,
    };

    world.compute_forces();
    outputs.write(&world, coupling.as_ref())?;
    let mut progress = Progress::new(opts.progress, total_steps, scene.time.end);
    let started = Instant::now();
    let mut last_exchange = 0u64;
    while world.steps < total_steps {
        world.step();
        if let Some(w) = coupling.as_mut() {
            // Also at output times, so that the fluid frames show the fluid at the particles' time.
            let output_due = world.steps % steps_per_output == 0;
            if world.steps - last_exchange == w.interval || world.steps == total_steps || output_due {
                let steps = world.steps - last_exchange;
                w.advance(&mut world, steps)?;
                last_exchange = world.steps;
            }
        }
        if world.steps % FAULT_CHECK_INTERVAL == 0 || world.steps == total_steps {
            if let Err(fault) = world.check_faults() {
                // Keep the state that failed for inspection.
                let _ = outputs.frames.write(ParticleFrame::from_world(&world));
                if let (Some(frames), Some(c)) = (outputs.fluid_frames.as_mut(), coupling.as_ref()) {
                    let _ = frames.write(c.fluid_frame());
                }
                progress.finish();
                return Err(RunError::Fault(fault));
            }
            progress.update(world.steps, world.time);
        }
        if world.steps % steps_per_output == 0 || world.steps == total_steps {
            outputs.write(&world, coupling.as_ref())?;
        }
    }
    progress.finish();
    if let Some(c) = coupling.as_mut() {
        c.fluid
            .finish()
            .map_err(|e| RunError::Fault(StepFault(format!("fluid: {e}"))))?;
    }
    let wall = started.elapsed().as_secs_f64();
    let d = diagnostics(&world);
    let out = &opts.out_dir;
    let mut figures = outputs
        .figures
        .finish(out, &world.particles, scene.output.experiment_terminal_velocity)
        .map_err(io("the figures in", out))?;
    if let Some(u) = scene.output.experiment_terminal_velocity {
        figures.insert("experiment_terminal_velocity".into(), serde_json::json!(u));
    }
    if let (Some(c), 1) = (&coupling, world.particles.len()) {
        // The drag law's own terminal velocity in unbounded fluid at ε = 1: what the coupled run
        // would give without walls, confinement or self-induced flow.
        let p = &world.particles;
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
    let (coupling_seconds, fluid_seconds) = coupling
        .as_ref()
        .map_or((0.0, 0.0), |w| (w.coupling_seconds, w.fluid_seconds));
    if let Some(w) = &coupling {
        if backend == FluidBackend::Wc {
            figures.insert("sound_speed".into(), serde_json::json!(scene.fluid.sound_speed));
            figures.insert(
                "max_density_variation".into(),
                serde_json::json!(w.fluid.max_density_variation()),
            );
        }
        figures.insert("coupling_interval".into(), serde_json::json!(w.interval));
        if let Some((solve, pressure)) = w.fluid.solver_seconds() {
            // The external solver's own time inside fluid_seconds; the rest is the exchange.
            figures.insert("fluid_solver_seconds".into(), serde_json::json!(solve));
            figures.insert("fluid_pressure_seconds".into(), serde_json::json!(pressure));
        }
    }
    let summary = Summary {
        case: scene.name.clone(),
        backend: backend.name().into(),
        particles: world.particles.len(),
        cells: coupling.as_ref().map_or(0, |w| w.fluid.mesh().n_cells()),
        simulated_seconds: world.time,
        wall_seconds: wall,
        dem_seconds: (wall - coupling_seconds - fluid_seconds).max(0.0),
        coupling_seconds,
        fluid_seconds,
        dem_steps: world.steps,
        fluid_steps: coupling.as_ref().map_or(0, |w| w.fluid.fluid_steps()),
        max_mach: coupling
            .as_ref()
            .filter(|_| backend == FluidBackend::Wc)
            .map(|w| w.fluid.max_mach()),
        dem_dt: dt,
        threads,
        particle_steps_per_second: world.particles.len() as f64 * world.steps as f64 / wall.max(1e-9),
        neighbour_list_builds: world.neighbours.builds,
        final_kinetic_energy: d.kinetic_translational + d.kinetic_rotational,
        max_overlap_over_d: d.max_overlap_over_d,
        figures,
    };
    let path = out.join("summary.json");
    let json = serde_json::to_vec_pretty(&summary).expect("summary serialises");
    crate::output::write_atomic(&path, &json).map_err(io("the summary", &path))?;
    Ok(summary)
}

/// A progress bar with ETA on a terminal; plain lines every 10 % otherwise (logs, CI).
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    plain: bool,
    total: u64,
    end_time: f64,
    started: Instant,
    next_plain: u64,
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
        }
    }

    fn update(&mut self, step: u64, time: f64) {
        let rate = step as f64 / self.started.elapsed().as_secs_f64().max(1e-9);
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

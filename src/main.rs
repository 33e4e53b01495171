//! The `cfddem` command line: run, compare, check, bench.

use cfddem::run::{run, CheckpointOptions, RunError, RunOptions};
use cfddem::scene::{self, FluidBackend};
use clap::{Parser, Subcommand, ValueEnum};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "cfddem",
    version,
    about = "CFD-DEM co-simulation of particle-laden liquid flows"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
enum Fluid {
    None,
    Wc,
    Openfoam,
}

impl From<Fluid> for FluidBackend {
    fn from(f: Fluid) -> Self {
        match f {
            Fluid::None => FluidBackend::None,
            Fluid::Wc => FluidBackend::Wc,
            Fluid::Openfoam => FluidBackend::OpenFoam,
        }
    }
}

#[derive(Subcommand)]
enum Command {
    /// Run a case (a case folder holding case.toml, or the .toml file itself).
    Run {
        case: PathBuf,
        /// Output folder (default: out/<case name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Fluid back-end, overriding the case file's [fluid] backend.
        #[arg(long, value_enum)]
        fluid: Option<Fluid>,
        /// MPI ranks for the OpenFOAM back-end (decomposePar + mpirun -np N).
        #[arg(long, default_value_t = 1)]
        np: usize,
        /// Drag law, overriding the case file's [fluid.coupling] drag (di_felice,
        /// schiller_naumann, gidaspow, beetstra, wen_yu, koch_hill, rong).
        #[arg(long)]
        drag: Option<String>,
        /// Edit the case before it is read: PATH a dotted TOML path (array elements by index,
        /// e.g. materials.0.density), VALUE a TOML literal; repeatable.
        #[arg(long = "set", value_name = "PATH=VALUE")]
        sets: Vec<String>,
        /// Do not write VTK frames.
        #[arg(long)]
        no_vtk: bool,
        /// No progress output.
        #[arg(long, short)]
        quiet: bool,
        /// Continue from a checkpoint: a checkpoint file, the checkpoint folder of a run
        /// (its newest file), or the run's output folder. The run goes on writing there.
        #[arg(long, value_name = "DIR")]
        restart: Option<PathBuf>,
        /// Stop with a checkpoint at the first step at or after this simulated time, as SIGTERM
        /// would, but exiting 0 (for testing restarts).
        #[arg(long, hide = true, value_name = "T")]
        stop_at: Option<f64>,
    },
    /// Run a case on both fluid back-ends (wc and OpenFOAM) from the same initial particles and
    /// write a report (report.md, report.json, PNG plots) of the differences and the cost.
    Compare {
        case: PathBuf,
        /// Report folder (default: out/compare-<case name>); the runs go into its wc/ and openfoam/.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// MPI ranks of the OpenFOAM run.
        #[arg(long, default_value_t = 1)]
        np: usize,
        /// Simulated seconds, overriding the case's end time.
        #[arg(long)]
        end: Option<f64>,
        /// Times of the field profiles, e.g. 0.5,1,3 (default: 1/4, 1/2, 3/4 and the end).
        #[arg(long, value_delimiter = ',')]
        times: Option<Vec<f64>>,
        /// Repeat the wc back-end at these sound speeds (m/s), e.g. 5,10,20,40.
        #[arg(long, value_delimiter = ',')]
        mach_sweep: Vec<f64>,
        /// Relative tolerance of the sweep's verdict on the case's headline figure.
        #[arg(long, default_value_t = 0.02)]
        tolerance: f64,
        /// Drag law, overriding the case file's (as for run).
        #[arg(long)]
        drag: Option<String>,
        /// Edit the case before it is read: PATH a dotted TOML path (array elements by index,
        /// e.g. materials.0.density), VALUE a TOML literal; repeatable.
        #[arg(long = "set", value_name = "PATH=VALUE")]
        sets: Vec<String>,
        /// Keep runs already finished in the report folder (same case, end time and c0).
        #[arg(long)]
        reuse: bool,
        /// The runs take turns in this many slices of simulated time, each going on from its
        /// checkpoint (same results), so that a change of the host's speed during the study
        /// falls on every run alike; 1 runs them one after the other.
        #[arg(long, default_value_t = 8)]
        slices: usize,
        /// No progress output.
        #[arg(long, short)]
        quiet: bool,
    },
    /// Validate a case and print the derived numbers (particles, mass, Rayleigh time, Δt, ...).
    Check {
        case: PathBuf,
        /// Print the report as JSON.
        #[arg(long)]
        json: bool,
        /// Edit the case before it is read: PATH a dotted TOML path (array elements by index,
        /// e.g. materials.0.density), VALUE a TOML literal; repeatable.
        #[arg(long = "set", value_name = "PATH=VALUE")]
        sets: Vec<String>,
    },
    /// Benchmarks (see BENCHMARKS.md).
    Bench {
        #[command(subcommand)]
        what: BenchCommand,
    },
}

#[derive(Subcommand)]
enum BenchCommand {
    /// The dem-bed case: particle-steps per second of a settled dense bed.
    Dem {
        /// Particle count (a lattice of nx × ny × 25; 10,000 → 20 × 20 × 25, 100,000 → 50 × 80 × 25).
        #[arg(long, default_value_t = 10_000)]
        particles: usize,
        /// Worker threads; a list such as 1,2 runs each.
        #[arg(long, value_delimiter = ',', default_value = "1")]
        threads: Vec<usize>,
        /// Untimed settling steps.
        #[arg(long, default_value_t = 20_000)]
        settle_steps: u64,
        /// Timed steps (default: 5,000, or 1,000 at 100,000 particles and more).
        #[arg(long)]
        steps: Option<u64>,
        /// Timed runs per thread count (medians are reported; with --liggghts the two alternate).
        #[arg(long, default_value_t = 3)]
        repeat: usize,
        /// Also run LIGGGHTS on the same set-up, with as many MPI ranks as threads, and print the ratio.
        #[arg(long)]
        liggghts: bool,
    },
    /// The pour case: particle-steps per second of a loose lattice falling into the box, timed
    /// from release (docs/cases.md, "pour").
    Pour {
        /// Particle count (the dem-bed's lattice of nx × ny × 25, at spacing 2 d).
        #[arg(long, default_value_t = 10_000)]
        particles: usize,
        /// Worker threads; a list such as 1,2 runs each.
        #[arg(long, value_delimiter = ',', default_value = "1")]
        threads: Vec<usize>,
        /// Timed steps from release (20,000: 0.2 s).
        #[arg(long, default_value_t = cfddem::bench::pour::STEPS)]
        steps: u64,
        /// Pours per thread count, each from a fresh lattice (medians are reported; with
        /// --liggghts the two alternate).
        #[arg(long, default_value_t = 3)]
        repeat: usize,
        /// Also run LIGGGHTS on the same set-up, with as many MPI ranks as threads, and print the ratio.
        #[arg(long)]
        liggghts: bool,
    },
    /// A coupled case's wall time per simulated second on the wc and OpenFOAM back-ends, and
    /// OpenFOAM's DPMFoam on the equivalent set-up (benches/peers/dpmfoam-segregation.sh).
    Coupled {
        #[arg(long, default_value = "openfoam-case/segregation")]
        case: PathBuf,
        /// Simulated seconds (DPMFoam's case runs 0 … 0.01 s).
        #[arg(long, default_value_t = 0.01)]
        end: f64,
        /// Back-ends to run, e.g. wc,openfoam.
        #[arg(long, value_enum, value_delimiter = ',', default_value = "wc")]
        fluid: Vec<Fluid>,
        #[arg(long, default_value_t = 1)]
        threads: usize,
        /// MPI ranks of OpenFOAM (cfddemFoam and DPMFoam).
        #[arg(long, default_value_t = 1)]
        np: usize,
        #[arg(long, default_value_t = 3)]
        repeat: usize,
        /// Also run DPMFoam and print the ratio.
        #[arg(long)]
        dpmfoam: bool,
    },
    /// The built-in wc solver: cell-updates per second single phase at n³, and a coupled
    /// segregation run split into DEM, coupling and fluid.
    Wc {
        /// Cells per axis of the single-phase box.
        #[arg(long, default_value_t = 64)]
        cells: usize,
        /// Single-phase fluid steps.
        #[arg(long, default_value_t = 100)]
        steps: u64,
        /// Worker threads; a list such as 1,2 runs each.
        #[arg(long, value_delimiter = ',', default_value = "1")]
        threads: Vec<usize>,
        /// Runs per measurement (medians are reported).
        #[arg(long, default_value_t = 3)]
        repeat: usize,
        /// The coupled case.
        #[arg(long, default_value = "openfoam-case/segregation")]
        case: PathBuf,
        /// Simulated seconds of the coupled run.
        #[arg(long, default_value_t = 0.05)]
        end: f64,
    },
    /// Round trip of one coupling exchange through the shared-memory transport, with the
    /// transport test peer (measures the transport, not a fluid solver).
    Exchange {
        /// Cell counts.
        #[arg(long, value_delimiter = ',', default_value = "1000,10000,100000,1000000")]
        cells: Vec<usize>,
        /// Timed round trips per size (the median is reported).
        #[arg(long, default_value_t = 51)]
        repeat: usize,
        /// The peer program (default: cfddem-transport-test-peer next to cfddem).
        #[arg(long)]
        peer: Option<PathBuf>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Run {
            case,
            out,
            threads,
            fluid,
            np,
            drag,
            sets,
            no_vtk,
            quiet,
            restart,
            stop_at,
        } => {
            let (scene, text) = match load_case(&case, drag, &sets) {
                Ok(s) => s,
                Err(e) => return fail(&e, 2),
            };
            // A restart continues in the folder its checkpoint belongs to.
            let restart_dir = match restart.as_deref().map(cfddem::checkpoint::store::resolve) {
                Some(Err(e)) => return fail(&e.to_string(), 2),
                Some(Ok((_, run_dir))) => Some(run_dir),
                None => None,
            };
            let out_dir = out
                .or(restart_dir)
                .unwrap_or_else(|| PathBuf::from("out").join(&scene.name));
            if let Err(e) = write_edited_case(&scene, &sets, &text, &out_dir) {
                return fail(&e, 2);
            }
            catch_signals("run");
            let opts = RunOptions {
                out_dir: out_dir.clone(),
                threads,
                fluid: fluid.map(Into::into),
                progress: !quiet,
                vtk: !no_vtk,
                np,
                checkpoint: CheckpointOptions {
                    restart,
                    stop_at,
                    signals: true,
                },
            };
            match run(&scene, &opts) {
                Ok(s) => {
                    println!(
                        "{}: {} particles, {:.4} s simulated in {} DEM steps, {:.1} s wall ({:.3e} particle-steps/s, {} threads)",
                        s.case, s.particles, s.simulated_seconds, s.dem_steps, s.wall_seconds, s.particle_steps_per_second, s.threads
                    );
                    println!(
                        "  largest overlap {:.3} % of d, final kinetic energy {:.3e} J",
                        100.0 * s.max_overlap_over_d,
                        s.final_kinetic_energy
                    );
                    if s.threads > 1 && s.particles > 0 {
                        println!(
                            "  {} neighbour-list builds; {} particles ({:.1} %) summed after the threads' barrier in the last step",
                            s.neighbour_list_builds,
                            s.deferred_particles,
                            100.0 * s.deferred_particles as f64 / s.particles as f64
                        );
                    }
                    println!(
                        "  output in {} (summary.json, series.csv, particles.pvd)",
                        out_dir.display()
                    );
                    ExitCode::SUCCESS
                }
                Err(e @ RunError::Interrupted { .. }) => {
                    eprintln!("{e}");
                    ExitCode::from(e.exit_code() as u8)
                }
                Err(e) => fail(&e.to_string(), e.exit_code() as u8),
            }
        }
        Command::Compare {
            case,
            out,
            threads,
            np,
            end,
            times,
            mach_sweep,
            tolerance,
            drag,
            sets,
            reuse,
            slices,
            quiet,
        } => {
            let (scene, text) = match load_case(&case, drag, &sets) {
                Ok(s) => s,
                Err(e) => return fail(&e, 2),
            };
            let out_dir = out.unwrap_or_else(|| PathBuf::from("out").join(format!("compare-{}", scene.name)));
            if let Err(e) = write_edited_case(&scene, &sets, &text, &out_dir) {
                return fail(&e, 2);
            }
            let opts = cfddem::compare::CompareOptions {
                out_dir: out_dir.clone(),
                threads,
                np,
                end,
                times,
                mach_sweep,
                tolerance,
                reuse,
                slices,
                progress: !quiet,
                signals: true,
            };
            catch_signals("compare");
            match cfddem::compare::compare(&scene, &opts) {
                Ok(r) => {
                    for f in &r.figures {
                        println!(
                            "{:<26} wc {:>12}  OpenFOAM {:>12}  {}",
                            f.key,
                            f.wc.map_or("-".into(), |v| format!("{v:.5e}")),
                            f.openfoam.map_or("-".into(), |v| format!("{v:.5e}")),
                            f.relative_difference
                                .map_or(String::new(), |d| format!("{:+.2} %", 100.0 * d))
                        );
                    }
                    println!(
                        "cost OpenFOAM / wc: fluid {:.1}x, whole run {:.2}x",
                        r.fluid_cost_ratio, r.wall_ratio
                    );
                    if !r.sweep.is_empty() {
                        match r.cheapest_sound_speed_within_tolerance {
                            Some(c0) => {
                                println!("cheapest c0 within {:.1} % of OpenFOAM: {c0} m/s", 100.0 * r.tolerance)
                            }
                            None => println!("no swept c0 is within {:.1} % of OpenFOAM", 100.0 * r.tolerance),
                        }
                    }
                    println!("report in {}", out_dir.join("report.md").display());
                    ExitCode::SUCCESS
                }
                Err(e @ cfddem::run::RunError::Interrupted { .. }) => fail(
                    &format!(
                        "{e}\n(compare) to go on with the study, rerun the same compare command with --reuse: finished runs are kept and this one continues from its checkpoint"
                    ),
                    e.exit_code() as u8,
                ),
                Err(e) => fail(&e.to_string(), e.exit_code() as u8),
            }
        }
        Command::Check { case, json, sets } => match scene::load_with(&case, &sets) {
            Ok((s, _)) => {
                let report = scene::report::report(&s);
                let flow = cfddem::check::flow_report(&s);
                if json {
                    let mut v = serde_json::to_value(&report).expect("report serialises");
                    if let (Some(m), false) = (v.as_object_mut(), flow.faces.is_empty()) {
                        m.insert("flow".into(), serde_json::to_value(&flow).expect("report serialises"));
                    }
                    println!("{}", serde_json::to_string_pretty(&v).expect("report serialises"));
                } else {
                    print!("{report}{flow}");
                }
                ExitCode::SUCCESS
            }
            Err(e) => fail(&e.to_string(), 2),
        },
        Command::Bench { what } => match what {
            BenchCommand::Dem {
                particles,
                threads,
                settle_steps,
                steps,
                repeat,
                liggghts,
            } => {
                let steps = steps.unwrap_or(if particles >= 100_000 { 1_000 } else { 5_000 });
                match cfddem::bench::dem::run(particles, &threads, settle_steps, steps, repeat, liggghts) {
                    Ok(()) => ExitCode::SUCCESS,
                    Err(e) => fail(&e, 1),
                }
            }
            BenchCommand::Pour {
                particles,
                threads,
                steps,
                repeat,
                liggghts,
            } => match cfddem::bench::pour::run(particles, &threads, steps, repeat, liggghts) {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => fail(&e, 1),
            },
            BenchCommand::Coupled {
                case,
                end,
                fluid,
                threads,
                np,
                repeat,
                dpmfoam,
            } => {
                let backends: Vec<FluidBackend> = fluid.into_iter().map(Into::into).collect();
                match cfddem::bench::coupled::run_bench(&case, end, &backends, threads, np, repeat, dpmfoam) {
                    Ok(()) => ExitCode::SUCCESS,
                    Err(e) => fail(&e, 1),
                }
            }
            BenchCommand::Exchange { cells, repeat, peer } => {
                match cfddem::bench::exchange::run(&cells, repeat.max(1), peer) {
                    Ok(()) => ExitCode::SUCCESS,
                    Err(e) => fail(&e, 1),
                }
            }
            BenchCommand::Wc {
                cells,
                steps,
                threads,
                repeat,
                case,
                end,
            } => match cfddem::bench::wc::run_bench(cells, steps, &threads, repeat, &case, end) {
                Ok(()) => ExitCode::SUCCESS,
                Err(e) => fail(&e, 1),
            },
        },
    }
}

/// The case as `run` and `compare` use it: `--set` applied, loaded, `--drag` applied, warnings
/// printed; with the case text as edited.
fn load_case(case: &std::path::Path, drag: Option<String>, sets: &[String]) -> Result<(scene::Scene, String), String> {
    let (mut scene, text) = scene::load_with(case, sets).map_err(|e| e.to_string())?;
    set_drag(&mut scene, drag)?;
    for w in &scene.warnings {
        eprintln!("warning: {w}");
    }
    Ok((scene, text))
}

/// With `--set`, the edited case goes to the output folder as case.toml, so that the folder
/// says what was run (never over the case file itself).
fn write_edited_case(
    scene: &scene::Scene,
    sets: &[String],
    text: &str,
    out_dir: &std::path::Path,
) -> Result<(), String> {
    if sets.is_empty() {
        return Ok(());
    }
    let target = out_dir.join("case.toml");
    let same = |a: &std::path::Path, b: &std::path::Path| match (a.canonicalize(), b.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    if same(&target, &scene.case_file) {
        return Err(format!(
            "--set with --out {}: the edited case would overwrite the case file; choose another output folder",
            out_dir.display()
        ));
    }
    std::fs::create_dir_all(out_dir)
        .and_then(|()| std::fs::write(&target, text))
        .map_err(|e| format!("cannot write {}: {e}", target.display()))
}

/// `--drag`: a known drag law replaces the case file's.
fn set_drag(scene: &mut scene::Scene, drag: Option<String>) -> Result<(), String> {
    if let Some(d) = drag {
        if !scene::fluid::DRAG_LAWS.contains(&d.as_str()) {
            let laws = scene::fluid::DRAG_LAWS.join(", ");
            return Err(format!("--drag {d}: unknown drag law; one of {laws}"));
        }
        scene.fluid.coupling.drag = d;
    }
    Ok(())
}

/// SIGINT/SIGTERM stop a run (or each run of a compare) with a checkpoint; without the handler
/// they kill it and only the periodic checkpoints are left.
fn catch_signals(what: &str) {
    if let Err(e) = cfddem::checkpoint::signal::install() {
        eprintln!("warning: cannot catch SIGINT/SIGTERM ({e}): an interrupted {what} leaves no checkpoint");
    }
}

fn fail(message: &str, code: u8) -> ExitCode {
    eprintln!("error: {message}");
    ExitCode::from(code)
}

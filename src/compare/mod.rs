//! `cfddem compare CASE`: one case, from the same initial particles, on the weakly-compressible
//! solver and on OpenFOAM's pressure-based solver, then a report of how far apart the results
//! are and what each costs (report.md with PNG plots, and report.json for scripts).
//! `--mach-sweep c0,c0,…` repeats the wc run over sound speeds: the wc method's result should
//! move towards the incompressible one as c0 grows while its cost grows with c0 (its stable Δt
//! is ∝ 1/c0); the report names the cheapest c0 within the user's tolerance.

pub mod curves;
pub mod fields;
pub mod plots;
pub mod report;

use crate::run::{run, CheckpointOptions, RunError, RunOptions};
use crate::scene::{FluidBackend, Scene};
use serde_json::Value;
use std::path::{Path, PathBuf};

#[derive(Clone, Debug)]
pub struct CompareOptions {
    pub out_dir: PathBuf,
    pub threads: Option<usize>,
    /// MPI ranks of the OpenFOAM runs.
    pub np: usize,
    /// Overrides the case's end time (a shorter look at a long case).
    pub end: Option<f64>,
    /// Times of the field profiles (None: a quarter, half, three quarters and the end).
    pub times: Option<Vec<f64>>,
    /// Sound speeds of the wc sweep (empty: no sweep).
    pub mach_sweep: Vec<f64>,
    /// Relative tolerance on the case's headline figure for the sweep's verdict.
    pub tolerance: f64,
    /// Keep a run whose folder already holds a finished run of the same case and end time, and
    /// continue an unfinished one from its newest checkpoint.
    pub reuse: bool,
    pub progress: bool,
    /// Checkpoint and stop on SIGINT/SIGTERM (the CLI; library callers may not want handlers).
    pub signals: bool,
}

/// One finished run: where it is and its summary.json.
#[derive(Clone, Debug)]
pub struct BackendRun {
    pub label: String,
    pub dir: PathBuf,
    pub summary: Value,
    /// The wc sound speed, m/s (None for OpenFOAM).
    pub sound_speed: Option<f64>,
    /// Whether this invocation ran it (false: reused).
    pub fresh: bool,
}

impl BackendRun {
    pub fn get(&self, key: &str) -> Option<f64> {
        self.summary.get(key).and_then(Value::as_f64)
    }
}

fn read_summary(dir: &Path) -> Option<Value> {
    let text = std::fs::read_to_string(dir.join("summary.json")).ok()?;
    serde_json::from_str(&text).ok()
}

/// Runs `scene` on `backend` into `dir`, or reuses a finished run there of the same case, end
/// time and sound speed.
fn run_backend(
    scene: &Scene,
    backend: FluidBackend,
    label: &str,
    dir: &Path,
    opts: &CompareOptions,
) -> Result<BackendRun, RunError> {
    let sound_speed = (backend == FluidBackend::Wc).then_some(scene.fluid.sound_speed);
    if opts.reuse {
        if let Some(s) = read_summary(dir) {
            let same = s.get("case").and_then(Value::as_str) == Some(scene.name.as_str())
                && s.get("backend").and_then(Value::as_str) == Some(backend.name())
                && s.get("simulated_seconds")
                    .and_then(Value::as_f64)
                    .is_some_and(|t| (t - scene.time.end).abs() <= 1e-9 * scene.time.end.max(1.0) + scene.time_step())
                && s.get("sound_speed").and_then(Value::as_f64).or(sound_speed) == sound_speed;
            if same {
                eprintln!("compare: reusing the {label} run in {}", dir.display());
                return Ok(BackendRun {
                    label: label.into(),
                    dir: dir.into(),
                    summary: s,
                    sound_speed,
                    fresh: false,
                });
            }
        }
    }
    let run_opts = |restart: Option<PathBuf>| RunOptions {
        out_dir: dir.into(),
        threads: opts.threads,
        fluid: Some(backend),
        progress: opts.progress,
        vtk: true,
        np: if backend == FluidBackend::OpenFoam { opts.np } else { 1 },
        checkpoint: CheckpointOptions {
            restart,
            stop_at: None,
            signals: opts.signals,
        },
    };
    // An unfinished run (interrupted, or the machine went down) continues from its newest
    // checkpoint, so a long study loses at most one checkpoint interval. The checkpoint's
    // fingerprint refuses one of another case, end time or c0; that run then starts afresh.
    let mut continued = false;
    if opts.reuse && crate::checkpoint::store::resolve(dir).is_ok() {
        eprintln!(
            "compare: continuing the unfinished {label} run in {} from its newest checkpoint",
            dir.display()
        );
        match run(scene, &run_opts(Some(dir.into()))) {
            Ok(_) => continued = true,
            Err(RunError::Case(why)) => eprintln!("compare: it cannot be continued ({why}); running it afresh"),
            Err(e) => return Err(e),
        }
    }
    if !continued {
        eprintln!("compare: running {} on {label} into {}", scene.name, dir.display());
        let _ = std::fs::remove_dir_all(dir);
        run(scene, &run_opts(None))?;
    }
    let summary = read_summary(dir).ok_or_else(|| RunError::Io(format!("no summary.json in {}", dir.display())))?;
    Ok(BackendRun {
        label: label.into(),
        dir: dir.into(),
        summary,
        sound_speed,
        fresh: true,
    })
}

/// Everything the report is made of.
pub struct Comparison {
    pub scene: Scene,
    pub wc: BackendRun,
    pub openfoam: BackendRun,
    pub sweep: Vec<BackendRun>,
    pub opts: CompareOptions,
}

pub fn compare(scene: &Scene, opts: &CompareOptions) -> Result<report::Report, RunError> {
    let mut scene = scene.clone();
    if let Some(end) = opts.end {
        scene.time.end = end;
    }
    if scene.fluid.backend == FluidBackend::None {
        return Err(RunError::Case(format!(
            "{} has no liquid to compare: compare needs a [fluid] section (docs/case-file.md)",
            scene.name
        )));
    }
    if !(opts.tolerance > 0.0 && opts.tolerance.is_finite()) {
        return Err(RunError::Case(format!(
            "--tolerance {} must be a positive fraction, e.g. 0.02 for 2 %",
            opts.tolerance
        )));
    }
    if let Some(bad) = opts.mach_sweep.iter().find(|c| !(c.is_finite() && **c > 0.0)) {
        return Err(RunError::Case(format!(
            "--mach-sweep: sound speed {bad} m/s must be positive"
        )));
    }
    std::fs::create_dir_all(&opts.out_dir)
        .map_err(|e| RunError::Io(format!("cannot create {}: {e}", opts.out_dir.display())))?;
    // OpenFOAM first: a missing or broken OpenFOAM install is the likelier failure, and it
    // should not come after a long wc run.
    let openfoam = run_backend(
        &scene,
        FluidBackend::OpenFoam,
        "openfoam",
        &opts.out_dir.join("openfoam"),
        opts,
    )?;
    let wc = run_backend(&scene, FluidBackend::Wc, "wc", &opts.out_dir.join("wc"), opts)?;
    let mut sweep = Vec::new();
    let mut speeds = opts.mach_sweep.clone();
    speeds.sort_by(f64::total_cmp);
    speeds.dedup();
    for c0 in speeds {
        if c0 == scene.fluid.sound_speed {
            sweep.push(wc.clone());
            continue;
        }
        let mut s = scene.clone();
        s.fluid.sound_speed = c0;
        let dir = opts.out_dir.join(format!("wc-c0-{c0}"));
        let label = format!("wc c0 = {c0} m/s");
        sweep.push(run_backend(&s, FluidBackend::Wc, &label, &dir, opts)?);
    }
    let cmp = Comparison {
        scene,
        wc,
        openfoam,
        sweep,
        opts: opts.clone(),
    };
    report::write(&cmp).map_err(RunError::Io)
}

//! `cfddem compare CASE`: one case, from the same initial particles, on the weakly-compressible
//! solver and on OpenFOAM's pressure-based solver, then a report of how far apart the results
//! are and what each costs (report.md with PNG plots, and report.json for scripts).
//! `--mach-sweep c0,c0,…` repeats the wc run over sound speeds: the wc method's result should
//! move towards the incompressible one as c0 grows while its cost grows with c0 (its stable Δt
//! is ∝ 1/c0); the report names the cheapest c0 within the user's tolerance.

pub mod bed;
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
    /// The runs take turns in this many slices of simulated time (1: one after the other).
    pub slices: usize,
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

/// One run of the study: a scene on a back-end into a folder, advanced slice by slice.
struct Job {
    scene: Scene,
    backend: FluidBackend,
    label: String,
    dir: PathBuf,
    sound_speed: Option<f64>,
    /// Simulated time its newest checkpoint is at (None: nothing run yet, start afresh).
    reached: Option<f64>,
    /// Whether the checkpoint it goes on from was left by an earlier invocation (`--reuse`).
    inherited: bool,
    /// Its summary once it has run to the end (or was found finished).
    done: Option<BackendRun>,
}

impl Job {
    fn new(scene: &Scene, backend: FluidBackend, label: &str, dir: PathBuf, opts: &CompareOptions) -> Job {
        let sound_speed = (backend == FluidBackend::Wc).then_some(scene.fluid.sound_speed);
        let mut job = Job {
            scene: scene.clone(),
            backend,
            label: label.into(),
            dir,
            sound_speed,
            reached: None,
            inherited: false,
            done: None,
        };
        if opts.reuse {
            job.adopt_earlier_run();
        }
        job
    }

    /// `--reuse`: a finished run of the same case, end time and sound speed is kept; an
    /// unfinished one continues from its newest checkpoint (the checkpoint's fingerprint
    /// refuses one of another case, end time or c0; that run then starts afresh).
    fn adopt_earlier_run(&mut self) {
        let scene = &self.scene;
        if let Some(s) = read_summary(&self.dir) {
            let same = s.get("case").and_then(Value::as_str) == Some(scene.name.as_str())
                && s.get("backend").and_then(Value::as_str) == Some(self.backend.name())
                && s.get("simulated_seconds")
                    .and_then(Value::as_f64)
                    .is_some_and(|t| (t - scene.time.end).abs() <= 1e-9 * scene.time.end.max(1.0) + scene.time_step())
                && s.get("sound_speed").and_then(Value::as_f64).or(self.sound_speed) == self.sound_speed;
            if same {
                eprintln!("compare: reusing the {} run in {}", self.label, self.dir.display());
                self.finished(s, false);
                return;
            }
        }
        let time = crate::checkpoint::store::resolve(&self.dir)
            .ok()
            .and_then(|(file, _)| crate::checkpoint::Checkpoint::read(&file).ok())
            .map(|ck| ck.dem.time);
        if let Some(t) = time {
            eprintln!(
                "compare: continuing the unfinished {} run in {} from its newest checkpoint (t = {t:.4} s)",
                self.label,
                self.dir.display()
            );
            self.reached = Some(t);
            self.inherited = true;
        }
    }

    fn finished(&mut self, summary: Value, fresh: bool) {
        self.done = Some(BackendRun {
            label: self.label.clone(),
            dir: self.dir.clone(),
            summary,
            sound_speed: self.sound_speed,
            fresh,
        });
    }

    /// Runs on to `stop` (None: to the end), from its checkpoint if it has one.
    fn advance(&mut self, stop: Option<f64>, opts: &CompareOptions) -> Result<(), RunError> {
        if self.done.is_some() || matches!((self.reached, stop), (Some(r), Some(s)) if r >= s) {
            return Ok(());
        }
        let run_opts = |restart: Option<PathBuf>| RunOptions {
            out_dir: self.dir.clone(),
            threads: opts.threads,
            fluid: Some(self.backend),
            progress: opts.progress,
            vtk: true,
            np: if self.backend == FluidBackend::OpenFoam {
                opts.np
            } else {
                1
            },
            checkpoint: CheckpointOptions {
                restart,
                stop_at: stop,
                signals: opts.signals,
            },
        };
        let mut outcome = None;
        if self.reached.is_some() {
            match run(&self.scene, &run_opts(Some(self.dir.clone()))) {
                Err(RunError::Case(why)) if self.inherited => {
                    eprintln!(
                        "compare: the {} run cannot be continued ({why}); running it afresh",
                        self.label
                    );
                }
                r => outcome = Some(r),
            }
            self.inherited = false;
        }
        let outcome = match outcome {
            Some(r) => r,
            None => {
                eprintln!(
                    "compare: running {} on {} into {}",
                    self.scene.name,
                    self.label,
                    self.dir.display()
                );
                let _ = std::fs::remove_dir_all(&self.dir);
                run(&self.scene, &run_opts(None))
            }
        };
        match outcome {
            Ok(_) => {
                let summary = read_summary(&self.dir)
                    .ok_or_else(|| RunError::Io(format!("no summary.json in {}", self.dir.display())))?;
                self.finished(summary, true);
                Ok(())
            }
            // The slice's end (`--stop-at`, exit code 0): its checkpoint is where the next slice goes on.
            Err(RunError::Interrupted { code: 0, .. }) => {
                self.reached = stop;
                Ok(())
            }
            Err(e) => Err(e),
        }
    }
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
    if opts.slices == 0 {
        return Err(RunError::Case(
            "--slices 0: give at least 1 (1 runs the back-ends one after the other)".into(),
        ));
    }
    std::fs::create_dir_all(&opts.out_dir)
        .map_err(|e| RunError::Io(format!("cannot create {}: {e}", opts.out_dir.display())))?;
    // OpenFOAM first: a missing or broken OpenFOAM install is the likelier failure, and it
    // should not come after a long wc run.
    let mut jobs = vec![
        Job::new(
            &scene,
            FluidBackend::OpenFoam,
            "openfoam",
            opts.out_dir.join("openfoam"),
            opts,
        ),
        Job::new(&scene, FluidBackend::Wc, "wc", opts.out_dir.join("wc"), opts),
    ];
    let mut speeds = opts.mach_sweep.clone();
    speeds.sort_by(f64::total_cmp);
    speeds.dedup();
    // The sweep's entry for each speed, as an index into `jobs`: the wc run (1) itself for the
    // case's own c0.
    let mut sweep_jobs = Vec::new();
    for c0 in speeds {
        if c0 == scene.fluid.sound_speed {
            sweep_jobs.push(1);
            continue;
        }
        let mut s = scene.clone();
        s.fluid.sound_speed = c0;
        let dir = opts.out_dir.join(format!("wc-c0-{c0}"));
        sweep_jobs.push(jobs.len());
        jobs.push(Job::new(&s, FluidBackend::Wc, &format!("wc c0 = {c0} m/s"), dir, opts));
    }
    // The runs take turns, slice by slice of simulated time, so that a change in the host's
    // speed during the study (other tenants of a VM, clock and thermal changes) falls on all of
    // them alike. Run one after the other, the DEM of a 3 s study (the same work in both runs)
    // can take 1.4× longer in one run than in the other, and the fluid cost ratio moves with
    // it. Each slice ends on a checkpoint and the next goes on from it, to the bit
    // (tests/suite/compare.rs), so slicing changes no result, only when each part runs.
    let end = scene.time.end;
    for k in 1..=opts.slices {
        let stop = (k < opts.slices).then(|| end * k as f64 / opts.slices as f64);
        if opts.slices > 1 && opts.progress {
            eprintln!(
                "compare: slice {k}/{} (to t = {:.4} s)",
                opts.slices,
                stop.unwrap_or(end)
            );
        }
        for job in jobs.iter_mut() {
            job.advance(stop, opts)?;
        }
    }
    let runs = jobs
        .into_iter()
        .map(|j| {
            j.done
                .ok_or_else(|| RunError::Io(format!("the {} run did not reach the end time", j.label)))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let sweep = sweep_jobs.iter().map(|&i| runs[i].clone()).collect();
    let (openfoam, wc) = (runs[0].clone(), runs[1].clone());
    let cmp = Comparison {
        scene,
        wc,
        openfoam,
        sweep,
        opts: opts.clone(),
    };
    report::write(&cmp).map_err(RunError::Io)
}

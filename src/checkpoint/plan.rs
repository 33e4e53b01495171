//! When a run writes checkpoints and when it stops on request, and the writing itself.
//!
//! Periodic checkpoints every `[time] checkpoint_interval` (rounded to whole DEM steps; with the
//! OpenFOAM back-end to whole OpenFOAM write intervals, so that each has its time directory), one
//! at the end of the run, and one when a signal or `--stop-at` stops it.

use super::{CheckpointError, CheckpointRef, Meta, OutputStateRef, RunCounters, Store};
use crate::dem::DemState;
use std::path::{Path, PathBuf};

/// Why a run stops before its end time with a checkpoint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stop {
    /// SIGINT (2) or SIGTERM (15): exit 128 + signal.
    Signal(i32),
    /// `--stop-at T` (testing the restart): exit 0.
    At(f64),
}

pub struct Plan {
    store: Store,
    meta: Meta,
    /// DEM steps between periodic checkpoints.
    every: Option<u64>,
    stop_at: Option<f64>,
    signals: bool,
    /// The newest checkpoint written by this run (or the one it restarted from).
    pub last: Option<PathBuf>,
}

impl Plan {
    pub fn new(run_dir: &Path, meta: Meta, every: Option<u64>, stop_at: Option<f64>, signals: bool) -> Self {
        Plan {
            store: Store::new(run_dir),
            meta,
            every: every.map(|k| k.max(1)),
            stop_at,
            signals,
            last: None,
        }
    }

    pub fn dir(&self) -> &Path {
        self.store.dir()
    }

    /// Counted from `first`, the step the run (or its restart) began at: OpenFOAM counts its write
    /// intervals from its start time too, so a restarted run's checkpoints still meet its writes.
    pub fn due(&self, step: u64, first: u64) -> bool {
        self.every
            .is_some_and(|k| step > first && (step - first).is_multiple_of(k))
    }

    /// Steps from `step` (of a run that started at `first`) to the next one where `due` or the
    /// stop time may hold, at most `limit`; `time` is the time at `step`, advanced by `dt` per
    /// step exactly as the run does. The run steps that many at once in between.
    pub fn steps_to_next(&self, step: u64, first: u64, time: f64, dt: f64, limit: u64) -> u64 {
        let mut k = limit;
        if let Some(every) = self.every {
            k = k.min(every - (step - first) % every);
        }
        if let Some(stop) = self.stop_at {
            let mut t = time;
            for i in 1..=k {
                t += dt;
                if t >= stop {
                    return i;
                }
            }
        }
        k
    }

    pub fn stop_requested(&self, time: f64) -> Option<Stop> {
        if self.signals {
            if let Some(sig) = super::signal::pending() {
                return Some(Stop::Signal(sig));
            }
        }
        self.stop_at.filter(|&t| time >= t).map(Stop::At)
    }

    fn bytes(
        &self,
        fault: Option<&str>,
        dem: &DemState,
        fluid: &Option<Vec<u8>>,
        counters: &RunCounters,
        outputs: OutputStateRef<'_>,
    ) -> Vec<u8> {
        let meta = Meta {
            time: dem.time,
            steps: dem.steps,
            fault: fault.map(str::to_string),
            ..self.meta.clone()
        };
        CheckpointRef {
            meta: &meta,
            counters,
            dem,
            fluid,
            outputs,
        }
        .to_bytes()
    }

    /// A checkpoint in the run's checkpoint folder (the older ones beyond two are removed).
    pub fn write(
        &mut self,
        dem: &DemState,
        fluid: &Option<Vec<u8>>,
        counters: &RunCounters,
        outputs: OutputStateRef<'_>,
    ) -> Result<PathBuf, CheckpointError> {
        let path = self
            .store
            .write(dem.steps, &self.bytes(None, dem, fluid, counters, outputs))?;
        self.last = Some(path.clone());
        Ok(path)
    }

    /// The same content at `path`, outside the checkpoint folder: the state `fault` stopped at.
    pub fn write_fault(
        &self,
        path: &Path,
        fault: &str,
        dem: &DemState,
        fluid: &Option<Vec<u8>>,
        counters: &RunCounters,
        outputs: OutputStateRef<'_>,
    ) -> Result<(), CheckpointError> {
        super::file::write_durable(path, &self.bytes(Some(fault), dem, fluid, counters, outputs)).map_err(|source| {
            CheckpointError::Write {
                path: path.to_path_buf(),
                source,
            }
        })
    }
}

//! What a checkpoint holds: everything the run loop needs to continue as if it had not stopped.
//!
//! - the DEM's saved state (`DemState`) as it is between two steps: particles with their forces of the last
//!   evaluation (the next half-kick uses them), the contact history, and the neighbour list with
//!   its reference positions, so that the restored run rebuilds the list at exactly the step the
//!   uninterrupted one would and sums the contacts in the same order;
//! - the fluid solver's state as its own bytes (`FluidSolver::save_state`);
//! - the loop's counters (step of the last exchange, the exchange interval, wall times so far);
//! - the output recorders: the length of series.csv, the frames of the .pvd, and the figure
//!   recorder and the bed recorder (so that summary.json covers the whole run, not only the part
//!   after the restart), and the count of particles deleted and inserted.
//!
//! The case's random generators run only while the scene is built (fills, random velocities):
//! the run draws no random numbers, so there is no generator state to save; the seed is kept.
//!
//! Written from borrowed parts ([`CheckpointRef`], no copy of the state) and read back into owned
//! ones ([`Checkpoint`]): the two must list the same fields in the same order.

use super::{file, CheckpointError, Fingerprint};
use crate::dem::DemState;
use crate::output::bed::BedRecorder;
use crate::output::figures::Figures;
use crate::output::ParticleFlow;
use crate::scene::FluidBackend;
use serde::{Deserialize, Serialize};
use std::path::Path;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Meta {
    pub case_name: String,
    pub fingerprint: Fingerprint,
    pub cfddem_version: String,
    pub backend: FluidBackend,
    /// MPI ranks of the OpenFOAM back-end (its time directories are per rank when > 1).
    pub np: usize,
    pub seed: u64,
    pub time: f64,
    pub steps: u64,
    /// The fault this state stopped at (`fault.ckpt`): for inspection, never restarted from.
    pub fault: Option<String>,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RunCounters {
    /// DEM step of the last coupling exchange.
    pub last_exchange: u64,
    /// DEM steps per exchange (0 without fluid): kept, because `auto` derives it from the
    /// fluid's stable Δt at the start, which a restarted fluid would not reproduce.
    pub interval: u64,
    /// Wall seconds of the run so far, and of them in the coupling and in the fluid.
    pub wall_seconds: f64,
    pub coupling_seconds: f64,
    pub fluid_seconds: f64,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct OutputState {
    /// Bytes of series.csv at the checkpoint: a restart cuts the file there, so rows written after
    /// the checkpoint by the interrupted run are not repeated.
    pub series_bytes: u64,
    /// (time, file) of each VTK frame in the .pvd.
    pub frames: Vec<(f64, String)>,
    /// The same for the fluid's frames (coupled runs).
    pub fluid_frames: Option<Vec<(f64, String)>>,
    pub figures: Figures,
    /// Particles deleted and inserted so far.
    pub flow: ParticleFlow,
    /// The bed recorder of a column with a velocity inlet.
    pub bed: Option<BedRecorder>,
}

#[derive(Clone, Debug, Serialize)]
pub struct OutputStateRef<'a> {
    pub series_bytes: u64,
    pub frames: &'a [(f64, String)],
    pub fluid_frames: Option<&'a [(f64, String)]>,
    pub figures: &'a Figures,
    pub flow: &'a ParticleFlow,
    pub bed: Option<&'a BedRecorder>,
}

#[derive(Serialize)]
pub struct CheckpointRef<'a> {
    pub meta: &'a Meta,
    pub counters: &'a RunCounters,
    pub dem: &'a DemState,
    pub fluid: &'a Option<Vec<u8>>,
    pub outputs: OutputStateRef<'a>,
}

#[derive(Deserialize)]
pub struct Checkpoint {
    pub meta: Meta,
    pub counters: RunCounters,
    pub dem: DemState,
    pub fluid: Option<Vec<u8>>,
    pub outputs: OutputState,
}

impl CheckpointRef<'_> {
    /// The whole file: header and payload.
    pub fn to_bytes(&self) -> Vec<u8> {
        file::encode(&postcard::to_allocvec(self).expect("the checkpoint serialises"))
    }
}

impl Checkpoint {
    pub fn read(path: &Path) -> Result<Self, CheckpointError> {
        let bytes = std::fs::read(path).map_err(|source| CheckpointError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_bytes(path, &bytes)
    }

    pub fn from_bytes(path: &Path, bytes: &[u8]) -> Result<Self, CheckpointError> {
        let payload = file::decode(path, bytes)?;
        postcard::from_bytes(payload).map_err(|e| CheckpointError::Damaged {
            path: path.to_path_buf(),
            why: format!("cannot decode its content: {e}"),
        })
    }

    /// Refuses a checkpoint of another case, back-end or rank count, naming what differs.
    pub fn check_matches(
        &self,
        path: &Path,
        fingerprint: &Fingerprint,
        backend: FluidBackend,
        np: usize,
    ) -> Result<(), CheckpointError> {
        let m = &self.meta;
        if let Some(f) = &m.fault {
            return Err(CheckpointError::Mismatch {
                path: path.to_path_buf(),
                why: format!(
                    "it is the state a numerical fault stopped at ({f}), kept for inspection; restart from the run's checkpoint folder instead"
                ),
            });
        }
        if m.backend != backend {
            return Err(CheckpointError::Mismatch {
                path: path.to_path_buf(),
                why: format!(
                    "it holds a run with the {} back-end, this run uses {}; restart with --fluid {}",
                    m.backend.name(),
                    backend.name(),
                    m.backend.name()
                ),
            });
        }
        if let Some(what) = m.fingerprint.changed(fingerprint) {
            return Err(CheckpointError::CaseChanged {
                path: path.to_path_buf(),
                what,
            });
        }
        if backend == FluidBackend::OpenFoam && m.np != np {
            return Err(CheckpointError::Mismatch {
                path: path.to_path_buf(),
                why: format!(
                    "OpenFOAM ran on {} rank(s) and wrote its state per rank; restart with --np {}",
                    m.np, m.np
                ),
            });
        }
        Ok(())
    }
}

//! Why a checkpoint could not be read or used. Each message is one line naming the file and what
//! to do, because it is what a user restarting a long run reads first.

use std::path::PathBuf;

#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    #[error("cannot read the checkpoint {}: {source}", path.display())]
    Read { path: PathBuf, source: std::io::Error },
    #[error("cannot write the checkpoint {}: {source}", path.display())]
    Write { path: PathBuf, source: std::io::Error },
    #[error("no checkpoint in {}: pass a checkpoint file (step-*.ckpt), the checkpoint folder of a run, or the run's output folder", path.display())]
    NotFound { path: PathBuf },
    #[error("the checkpoint {} is damaged ({why}); restart from the previous checkpoint in the same folder, or run from the start", path.display())]
    Damaged { path: PathBuf, why: String },
    #[error("the checkpoint {} has format version {found}, this cfddem reads version {expected}; restart it with the cfddem that wrote it, or run from the start", path.display())]
    Version { path: PathBuf, found: u32, expected: u32 },
    #[error("the checkpoint {} was written for a different case: {what} changed since; restart with the case file as it was (only [time] end, checkpoint_interval and [output] may change), or run from the start", path.display())]
    CaseChanged { path: PathBuf, what: String },
    #[error("the checkpoint {} cannot be used here: {why}", path.display())]
    Mismatch { path: PathBuf, why: String },
}

//! Checkpoint and restart: everything a run needs to continue where it stopped, in
//! one versioned binary file per checkpoint, written atomically.
//!
//! - [`file`]: the container (magic, format version, length, checksum) and the durable atomic write;
//! - [`fingerprint`]: per-section hashes of the case, so that a restart with a changed case names
//!   what changed instead of silently mixing two set-ups;
//! - [`state`]: what a checkpoint holds (the DEM's saved state, fluid state, loop counters,
//!   output recorders);
//! - [`store`]: the `checkpoint/` folder of a run: names, pruning to the last two, finding one;
//! - [`plan`]: when to checkpoint and to stop, and the writing;
//! - [`signal`]: SIGINT/SIGTERM turned into a flag the run loop reads at a step boundary.
//!
//! Layout of a run folder:
//! ```text
//! <out>/checkpoint/step-000000012000.ckpt   newest (the step count orders them)
//! <out>/checkpoint/step-000000010000.ckpt   the one before; older ones are removed
//! <out>/fault.ckpt                          the state a numerical fault stopped at (inspection only)
//! ```

pub mod error;
pub mod file;
pub mod fingerprint;
pub mod plan;
pub mod signal;
pub mod state;
pub mod store;

pub use error::CheckpointError;
pub use fingerprint::Fingerprint;
pub use plan::{Plan, Stop};
pub use state::{Checkpoint, CheckpointRef, Meta, OutputState, OutputStateRef, RunCounters};
pub use store::Store;

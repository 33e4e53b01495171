//! Shared-memory transport between cfddem and external fluid solvers (iceoryx2). This is the only
//! module of the project that knows iceoryx2: the OpenFOAM back-end (`fluid::openfoam`) and the C
//! bridge (`adapters/openfoam/bridge`) talk through [`DemEndpoint`] and [`SolverEndpoint`].
//!
//! Per solver rank k of a run, four services named `cfddem/<run id>/r<k>/…`:
//! `to-solver` and `to-dem` (publish-subscribe of `[f64]`, one message per step each way) and
//! `ev-solver` and `ev-dem` (events: "data sent" and the heartbeat of the sender). Every message
//! is a fixed header of [`message::HEADER_WORDS`] doubles followed by the fields (see
//! [`message`]); the version sits in the header, not in the type, so that a peer of another
//! protocol version can still be read far enough to be told so.
//!
//! Waiting is always timed and never spins: a listener wakes on data or on the peer's heartbeat
//! (every [`HEARTBEAT_PERIOD`]); a peer whose process is gone is seen in the node list within a
//! fraction of a second, a stopped or hung one when its heartbeat has been silent for the timeout.

pub mod dem;
pub mod error;
mod heartbeat;
mod liveness;
pub use liveness::leftovers;
pub mod message;
pub mod names;
mod ports;
pub mod solver;
mod wait;

pub use dem::{DemEndpoint, RankCells, ReplyView, StepFieldsMut};
pub use error::TransportError;
pub use message::{Command, RunInfo, StepHeader, StepReport};
pub use solver::{ReplyFieldsMut, SolverEndpoint, StepFields};

use std::time::Duration;

/// The wire protocol's version (CFDDEM_PROTOCOL_VERSION in cfddem_bridge.h).
pub const PROTOCOL_VERSION: u32 = 1;

/// How often each side tells the other it is alive, also while it computes.
pub const HEARTBEAT_PERIOD: Duration = Duration::from_millis(500);

/// cfddem's default for how long a peer may be silent (no message, no heartbeat) before it is
/// reported as hung: below 5 s so that a stopped peer is reported within 5 s.
pub const DEFAULT_TIMEOUT: Duration = Duration::from_secs(4);

/// The bridge's timeout when CFDDEM_TIMEOUT is not set (cfddem_bridge.h).
pub const BRIDGE_DEFAULT_TIMEOUT: Duration = Duration::from_secs(5);

/// Silences iceoryx2's start-up warning ("No config file was loaded"): we run on its defaults on
/// purpose. IOX2_LOG_LEVEL still overrides it for debugging.
pub(crate) fn quiet_logs() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Error));
}

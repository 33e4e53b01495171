//! Transport failures. Each names the peer and what this side was doing, so that a failed run
//! says which process to look at.

#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TransportError {
    /// The peer's process is gone (killed, crashed) without closing its channels.
    #[error("{peer} died while {doing} (its process is gone; its shared memory was cleaned up)")]
    PeerDead { peer: String, doing: String },
    /// The peer closed its channels (its process ended or dropped them) when this side still
    /// expected a message.
    #[error("{peer} closed its channels while {doing}")]
    PeerGone { peer: String, doing: String },
    /// No message and no heartbeat from the peer within the timeout: it is hung or stopped.
    #[error(
        "no message and no heartbeat from {peer} for {seconds:.1} s while {doing}: it is hung or stopped (SIGSTOP?)"
    )]
    Timeout { peer: String, doing: String, seconds: f64 },
    /// The peer never appeared.
    #[error("{peer} did not start within {seconds:.0} s while {doing}")]
    NotStarted { peer: String, doing: String, seconds: f64 },
    /// Another protocol version, a size mismatch or an out-of-order message.
    #[error("protocol error: {0}")]
    Protocol(String),
    #[error("invalid argument: {0}")]
    Invalid(String),
    /// iceoryx2 failed (creating services, loaning memory, ...).
    #[error("shared-memory transport (iceoryx2) failed: {0}")]
    Ipc(String),
    /// A check of the caller's (e.g. the solver's child process exited) stopped the wait.
    #[error("{0}")]
    Aborted(String),
}

impl TransportError {
    pub(crate) fn ipc(what: &str, e: impl std::fmt::Debug) -> Self {
        TransportError::Ipc(format!("{what}: {e:?}"))
    }
}

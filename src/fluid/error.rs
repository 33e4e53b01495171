//! Fluid-solver failures. Each message names the quantity, and where it applies the cell (i, j, k)
//! and the simulated time, so that a failed run says what to change.

/// Everything a fluid back-end can refuse or fail with.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum FluidError {
    #[error("invalid fluid configuration: {0}")]
    InvalidConfig(String),
    #[error("invalid fluid input: {0}")]
    InvalidInput(String),
    #[error("fluid dt = {dt:.6e} s exceeds the {limit_name} limit {formula} = {limit:.6e} s; set dt ≤ {limit:.6e} or dt = \"auto\"")]
    DtAboveLimit {
        dt: f64,
        limit: f64,
        limit_name: &'static str,
        formula: &'static str,
    },
    #[error("non-finite or non-positive fluid {quantity} in cell ({}, {}, {}) at x = ({:.4e}, {:.4e}, {:.4e}) m at t = {time:.6e} s: the fluid became unstable; lower [fluid] cfl or set a smaller [fluid] dt, raise the sound speed, or use exchange = \"semi_implicit\" for strong drag", cell[0], cell[1], cell[2], position[0], position[1], position[2])]
    NonFinite {
        quantity: &'static str,
        cell: [usize; 3],
        /// The cell centre, m.
        position: [f64; 3],
        time: f64,
    },
    #[error("Mach number {mach:.4e} in cell ({}, {}, {}) at x = ({:.4e}, {:.4e}, {:.4e}) m at t = {time:.6e} s exceeds the limit max_mach = {limit}: the weakly-compressible fluid is no longer nearly incompressible there; raise [fluid] sound_speed (or max_mach)", cell[0], cell[1], cell[2], position[0], position[1], position[2])]
    MachLimit {
        mach: f64,
        limit: f64,
        cell: [usize; 3],
        position: [f64; 3],
        time: f64,
    },
    /// A checkpoint's fluid state that does not fit this solver (another mesh, a damaged part).
    #[error("fluid state of the checkpoint: {0}")]
    State(String),
    /// An external solver (the OpenFOAM back-end) failed or could not be reached; the message
    /// names the process, what it was doing and, if it exited, its status and last log lines.
    #[error("{0}")]
    External(String),
}

//! Fluid back-ends as the coupling sees them: one solver-neutral trait, [`FluidSolver`], that the
//! built-in weakly-compressible solver ([`wc::WcSolver`]) and the OpenFOAM back-end
//! ([`openfoam::OpenFoamSolver`], a child process over shared memory) implement.
//! Everything crossing this boundary is cell-centred, on the
//! [`RectilinearMesh`] the solver exposes, in SI units.

pub mod error;
pub mod openfoam;
pub mod wc;

pub use error::FluidError;
pub use wc::{InletBc, OutletBc, VelocitySchedule, WallBc, WcConfig, WcSolver};

pub use crate::mesh::{RectilinearMesh, Vec3};

/// What the coupling hands the fluid once per exchange (the contract both sides import).
pub use crate::cell_fields::{ExchangeFields, FluidFields};

/// What one [`FluidSolver::advance`] did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepReport {
    pub sub_steps: u64,
    /// Largest |u|/c seen during this advance.
    pub max_mach: f64,
    /// Largest |ρ/ρ0 − 1| seen during this advance.
    pub max_density_variation: f64,
}

pub trait FluidSolver: Send {
    fn mesh(&self) -> &RectilinearMesh;
    /// ε at the END of the next `advance()`; the solver blends ε linearly in time over its
    /// sub-steps (that is how ∂ε/∂t enters docs/physics.md eq. (1)). Invalid input is reported
    /// by the next `advance`.
    fn set_void_fraction(&mut self, eps: &[f64]);
    /// ε before the first advance: the fluid starts with it (no ∂ε/∂t from ε = 1), its
    /// density kept, so the particles displace fluid rather than compress it.
    fn set_initial_void_fraction(&mut self, eps: &[f64]) -> Result<(), FluidError>;
    /// Exchange terms held constant over the next `advance()`s until set again. Invalid input is
    /// reported by the next `advance`.
    fn set_exchange(&mut self, ex: &ExchangeFields);
    /// From `time()` to `time() + dt`, sub-stepping at ≤ the stable Δt (or at the configured fixed Δt).
    fn advance(&mut self, dt: f64) -> Result<StepReport, FluidError>;
    fn time(&self) -> f64;
    /// The largest stable sub-step for the current state (acoustic and viscous limits).
    fn stable_dt(&self) -> f64;
    /// The time a sound wave takes to cross the smallest cell, Δx/c, for a compressible solver;
    /// None for an incompressible one. The coupling keeps its exchange interval below it.
    fn acoustic_crossing_time(&self) -> Option<f64> {
        None
    }
    /// Cell-centred fluid velocity u.
    fn velocity(&self) -> &[Vec3];
    fn pressure(&self) -> &[f64];
    /// Cell-centred pressure of the pure liquid (ε = 1) at rest in this solver's own equation of
    /// state, with the pressure level the solver sets at the top: what a bed's pressure drop is
    /// measured against (p minus this is the part the flow and the particles make). None when
    /// the solver has no such state (gravity not along a mesh axis).
    fn rest_pressure(&self) -> Option<Vec<f64>>;
    /// Cell-centred ∇p.
    fn pressure_gradient(&self) -> &[Vec3];
    /// Cell-centred ∇·τ.
    fn viscous_stress_divergence(&self) -> &[Vec3];
    /// Σ ε ρ ΔV.
    fn total_mass(&self) -> f64;
    /// The mass that came in through open faces since the start, kg (outflow counted negative):
    /// `total_mass` − its initial value − this is zero for a conservative solver.
    fn inflow_mass(&self) -> f64 {
        0.0
    }
    /// Σ ε ρ u ΔV.
    fn total_momentum(&self) -> Vec3;
    fn fluid_steps(&self) -> u64;
    /// Largest |u|/c reached so far.
    fn max_mach(&self) -> f64;
    /// Largest |ρ/ρ0 − 1| reached so far.
    fn max_density_variation(&self) -> f64;
    /// Ends the run cleanly (an external solver writes its last state and exits).
    fn finish(&mut self) -> Result<(), FluidError> {
        Ok(())
    }
    /// The solver's state for a checkpoint, as bytes that `restore_state` of a solver built from
    /// the same case takes back. A back-end that keeps its state on disk itself (OpenFOAM's time
    /// directories) returns what names it.
    fn save_state(&self) -> Result<Vec<u8>, FluidError> {
        Err(FluidError::State("this fluid back-end cannot be checkpointed".into()))
    }
    /// Continues from `save_state`'s bytes: the next `advance` is then the one the saved run made.
    fn restore_state(&mut self, _bytes: &[u8]) -> Result<(), FluidError> {
        Err(FluidError::State("this fluid back-end cannot be restored".into()))
    }
    /// Wall seconds the solver spent inside its steps and, of those, in the pressure equation,
    /// when it reports them (an external solver; the built-in one has no pressure equation).
    fn solver_seconds(&self) -> Option<(f64, f64)> {
        None
    }
    /// Wall seconds cfddem spent moving fields into and out of an external solver's messages.
    fn exchange_copy_seconds(&self) -> Option<f64> {
        None
    }
}

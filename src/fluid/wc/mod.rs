//! The built-in weakly-compressible solver: volume-averaged continuity (docs/physics.md eq. (1))
//! and momentum (eq. (2)) closed by the Tait equation of state (eq. (9)), finite volumes on a
//! staggered (MAC) grid, explicit SSP-RK3 in time. See docs/fluid-wc.md for the method and its
//! choices.

mod boundary;
mod config;
mod derived;
mod exchange;
mod fluxes;
mod grid;
mod hydrostatic;
mod lanes;
mod open;
mod outputs;
mod padded;
mod rest;
mod snapshot;
mod solver;
pub mod tait;
mod viscous;

pub use config::{InletBc, OutletBc, VelocitySchedule, WallBc, WcConfig};
pub use solver::WcSolver;
pub use tait::Tait;

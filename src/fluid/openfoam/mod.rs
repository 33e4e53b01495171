//! The OpenFOAM back-end: cfddemFoam runs as a child process (under mpirun for several ranks) and
//! exchanges fields with cfddem every coupling step through shared memory (`crate::transport`,
//! the C bridge on its side). This module launches it, rebuilds cfddem's rectilinear mesh from
//! the ranks' cells, and implements [`crate::fluid::FluidSolver`] on top.

pub mod case_dir;
mod field_copy;
pub mod foam_tools;
pub mod launch;
pub mod mesh_map;
pub mod patches;
pub mod rest_column;
pub mod restart;
pub mod setup;
pub mod solver;

pub use launch::{Launch, SolverProcess};
pub use mesh_map::{assemble_mesh, MeshMap};
pub use solver::{OpenFoamConfig, OpenFoamSolver};

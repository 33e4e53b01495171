//! cfddem: a CFD-DEM co-simulation coupler for solid-liquid flows.
//!
//! Data flows one way through the stages, one module each:
//! `scene` (the case file) → `dem` (particles, contacts, walls) → `output` (VTK, CSV, summary).
//! The coupling and fluid back-ends plug in between `dem` and `output`; `run` strings the stages
//! together and `bench` measures them.

pub mod assemble;
pub mod bench;
pub mod cell_fields;
pub mod check;
pub mod checkpoint;
pub mod compare;
pub mod coupled_fluid;
pub mod coupling;
pub mod dem;
pub mod fluid;
pub mod mesh;
pub mod output;
pub mod particle_exchange;
pub mod run;
pub mod scene;
pub mod threads;
pub mod transport;

//! cfddem: a CFD-DEM co-simulation coupler for solid-liquid flows.
//!
//! Data flows one way through the stages, one module each:
//! `scene` (the case file) → `dem` (particles, contacts, walls) → `output` (VTK, CSV, summary).
//! The coupling and fluid back-ends plug in between `dem` and `output`.

pub mod dem;
pub mod scene;

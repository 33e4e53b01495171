//! The case file: read (serde + toml), validate, generate particles, report derived numbers.
//!
//! `load` / `load_str` give a validated `Scene` or a one-line `CaseError` naming file, line and
//! key; `report::report` gives the derived numbers `cfddem check` prints.

// A load fails at most once per run: a 160-byte error with all its context is cheaper to read
// than a boxed one is to build.
#![allow(clippy::result_large_err)]

pub mod budget;
mod build;
mod csv_file;
mod ctx;
mod dem_settings;
pub mod derived;
mod diameter;
mod domain;
mod error;
mod faces;
mod fill;
pub mod fluid;
mod grid;
pub mod insert;
mod lattice;
mod list;
mod load;
mod locate;
mod materials;
mod model;
mod origin;
pub mod overrides;
mod placement;
mod precount;
mod raw;
pub mod report;
mod seeds;
mod timing;
mod validate;

pub use error::CaseError;
pub use faces::wall_name;
pub use load::{load, load_str, load_with};
pub use materials::mixed as mixing_rule;
pub use model::*;

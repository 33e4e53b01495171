//! The case file: read (serde + toml), validate, generate particles, report derived numbers.
mod model;
pub use model::*;

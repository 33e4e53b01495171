//! Errors the coupling reports instead of panicking on bad input.

use thiserror::Error;

#[derive(Debug, Clone, PartialEq, Error)]
pub enum CouplingError {
    #[error(
        "unknown drag law '{0}' (known: di_felice, schiller_naumann, gidaspow, beetstra, wen_yu, koch_hill, rong)"
    )]
    UnknownDragLaw(String),
    #[error("the mesh has no cells (every axis needs at least two faces)")]
    EmptyMesh,
    #[error("fluid field '{name}' has {got} values, the mesh has {expected} cells")]
    FieldLength {
        name: &'static str,
        got: usize,
        expected: usize,
    },
    #[error("particle arrays have inconsistent lengths")]
    ParticleArrays,
}

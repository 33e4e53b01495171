//! The contract between the coupling and a fluid back-end: the per-cell fields that cross
//! between them, cell-centred on the fluid's [`RectilinearMesh`](crate::mesh::RectilinearMesh),
//! in SI units. The coupling and `fluid/` meet only here, so neither imports the other.

use crate::mesh::Vec3;

/// What the coupling hands the fluid once per exchange, one entry per cell.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ExchangeFields {
    /// Explicit momentum source on the fluid, N/m³.
    pub force_density: Vec<Vec3>,
    /// K_c ≥ 0, kg/(m³ s): the implicit source is K_c (v̄_c − u_c). Zero in explicit mode.
    pub implicit_coefficient: Vec<f64>,
    /// v̄_c, the β-weighted mean particle velocity of the cell, m/s.
    pub particle_velocity: Vec<Vec3>,
}

/// A fluid property, uniform or per cell.
#[derive(Clone, Copy, Debug)]
pub enum CellScalar<'a> {
    Uniform(f64),
    PerCell(&'a [f64]),
}

impl CellScalar<'_> {
    /// The number of values when per cell and not `n` (a mismatch to report).
    pub fn wrong_len(&self, n: usize) -> Option<usize> {
        match self {
            CellScalar::PerCell(f) if f.len() != n => Some(f.len()),
            _ => None,
        }
    }
}

/// What the fluid hands the coupling once per exchange: its cell-centred fields (any back-end).
#[derive(Clone, Copy, Debug)]
pub struct FluidFields<'a> {
    pub velocity: &'a [Vec3],
    pub grad_p: &'a [Vec3],
    /// ∇·τ_f, N/m³.
    pub div_tau: &'a [Vec3],
    pub density: CellScalar<'a>,
    pub viscosity: CellScalar<'a>,
}

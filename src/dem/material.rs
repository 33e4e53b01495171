//! The DEM's materials: what a sphere or a wall is made of, the properties of a pair of
//! materials after the case's overrides, and how damping follows from restitution.

use serde::{Deserialize, Serialize};

/// A contact material (particles and walls share one namespace).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Material {
    pub name: String,
    /// kg/m³ (unused for wall-only materials, but still must be positive).
    pub density: f64,
    /// Young's modulus E, Pa.
    pub youngs_modulus: f64,
    /// Poisson ratio ν, in (-1, 0.5).
    pub poisson_ratio: f64,
    /// Coefficient of restitution e, in (0, 1].
    pub restitution: f64,
    /// Sliding (Coulomb) friction μs ≥ 0.
    pub friction: f64,
    /// Rolling friction μr ≥ 0 (constant directional torque model).
    pub rolling_friction: f64,
}

/// Pair properties for one (material, material) combination, after overrides are applied.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PairProps {
    pub restitution: f64,
    pub friction: f64,
    pub rolling_friction: f64,
}

/// How the normal (and tangential) damping coefficient is derived from the restitution e.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum DampingModel {
    /// Calibrated for the damped Hertz spring so that the rebound ratio equals e (default).
    Exact,
    /// β = ln e / √(ln² e + π²), the linear-spring relation used by LIGGGHTS and EDEM.
    Liggghts,
}

//! Drag laws behind one trait, chosen by name. Every law returns the drag force D on the particle
//! exactly as it enters eq. (3) of docs/physics.md (the ε_j f_d term, i.e. the force *without* the
//! −V∇p buoyancy/pressure part, "model A" of Zhou et al. 2010) and the coefficient β ≥ 0 with
//! D = β·slip, which the semi-implicit exchange needs.
//!
//! All laws are total functions: non-finite or non-physical inputs (d ≤ 0, μ ≤ 0, ρ < 0, NaN)
//! give zero drag rather than a NaN or a panic, and ε is clamped into [EPS_FLOOR, 1].

mod beetstra;
mod di_felice;
mod gidaspow;
mod koch_hill;
mod rong;
mod schiller_naumann;
mod wen_yu;

pub use beetstra::Beetstra;
pub use di_felice::DiFelice;
pub use gidaspow::Gidaspow;
pub use koch_hill::{koch_hill_f, KochHill};
pub use rong::{rong_chi, Rong};
pub use schiller_naumann::{schiller_naumann_cd, SchillerNaumann};
pub use wen_yu::WenYu;

use super::{CouplingError, Vec3};

/// The names `drag_law_by_name` accepts, default first.
pub const DRAG_LAW_NAMES: [&str; 7] = [
    "di_felice",
    "schiller_naumann",
    "gidaspow",
    "beetstra",
    "wen_yu",
    "koch_hill",
    "rong",
];
pub const DEFAULT_DRAG_LAW: &str = "di_felice";

/// Smallest void fraction a drag law will use: the void-fraction module clamps at ε_min (0.1 by
/// default) already; this floor only keeps ε^−n finite if a caller passes ε = 0.
pub const EPS_FLOOR: f64 = 1e-6;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DragInput {
    pub diameter: f64,
    pub rho_f: f64,
    pub mu: f64,
    /// Fluid volume fraction at the particle.
    pub eps: f64,
    /// u − v: fluid velocity at the particle minus the particle velocity.
    pub slip: Vec3,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DragOutput {
    /// The drag force D on the particle as it enters eq. (3).
    pub force: Vec3,
    /// β ≥ 0 with force = β·slip.
    pub coefficient: f64,
}

impl DragOutput {
    pub fn zero() -> Self {
        DragOutput {
            force: Vec3::zeros(),
            coefficient: 0.0,
        }
    }

    fn from_coefficient(beta: f64, slip: Vec3) -> Self {
        if beta.is_finite() && beta >= 0.0 {
            DragOutput {
                force: slip * beta,
                coefficient: beta,
            }
        } else {
            DragOutput::zero()
        }
    }
}

pub trait DragLaw: Send + Sync {
    fn name(&self) -> &'static str;
    fn drag(&self, q: &DragInput) -> DragOutput;
}

/// A drag law by its case-file name.
pub fn drag_law_by_name(name: &str) -> Result<Box<dyn DragLaw>, CouplingError> {
    match name {
        "di_felice" => Ok(Box::new(DiFelice)),
        "schiller_naumann" => Ok(Box::new(SchillerNaumann)),
        "gidaspow" => Ok(Box::new(Gidaspow)),
        "beetstra" => Ok(Box::new(Beetstra)),
        "wen_yu" => Ok(Box::new(WenYu)),
        "koch_hill" => Ok(Box::new(KochHill)),
        "rong" => Ok(Box::new(Rong)),
        other => Err(CouplingError::UnknownDragLaw(other.to_string())),
    }
}

/// The checked, common part of every law's input: (d, ρ, μ, ε clamped, |slip|), or None when the
/// input cannot give a finite drag.
pub(crate) fn sanitise(q: &DragInput) -> Option<(f64, f64, f64, f64, f64)> {
    let speed = q.slip.norm();
    let ok = q.diameter.is_finite()
        && q.diameter > 0.0
        && q.rho_f.is_finite()
        && q.rho_f >= 0.0
        && q.mu.is_finite()
        && q.mu > 0.0
        && speed.is_finite()
        && !q.eps.is_nan();
    if !ok {
        return None;
    }
    let eps = q.eps.clamp(EPS_FLOOR, 1.0);
    Some((q.diameter, q.rho_f, q.mu, eps, speed))
}

//! The discrete element method for spheres: Hertz-Mindlin contacts, plane walls, periodic
//! axes, particles leaving through open faces and inserted between steps, a Verlet neighbour
//! list and velocity-Verlet integration. Knows nothing of fluids or of the case
//! file: the coupling talks to it only through the per-particle external force and torque,
//! and `assemble` builds it from plain values.
//!
//! The saved state ([`DemState`]) is apart from the step engine's workspace
//! ([`step::StepEngine`]); [`DemWorld`] holds the two. docs/dem.md lists the files and the
//! stages of a step.

pub mod contact_law;
pub mod diagnostics;
pub mod effective;
pub mod faults;
pub mod hertz_mindlin;
mod huge_pages;
pub mod inflow;
pub mod integrator;
pub mod material;
pub mod memory;
pub mod neighbour;
pub mod outflow;
pub mod particles;
pub mod periodic;
pub mod reference;
pub mod restitution;
pub mod simd;
pub mod spatial_order;
pub mod state;
pub mod step;
pub mod time_step;
pub mod walls;
pub mod world;

pub use contact_law::{ContactLaw, ContactTable};
pub use faults::StepFault;
pub use inflow::NewParticle;
pub use material::{DampingModel, Material, PairProps};
pub use memory::MemoryReport;
pub use outflow::{BoxFace, Outflow};
pub use particles::Particles;
pub use simd::SimdLevel;
pub use state::DemState;
pub use walls::PlaneWall;
pub use world::DemWorld;

pub type Vec3 = nalgebra::Vector3<f64>;

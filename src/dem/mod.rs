//! The discrete element method for spheres: Hertz-Mindlin contacts, plane walls, a Verlet
//! neighbour list and a velocity-Verlet integrator. Knows nothing of fluids: the coupling
//! talks to it only through the per-particle external force and torque.

pub mod contact_law;
pub mod diagnostics;
pub mod hertz_mindlin;
mod huge_pages;
pub mod integrator;
mod near_list;
pub mod neighbour;
mod pair_gather;
mod pair_kernel;
mod pair_scatter;
mod pair_test;
pub mod particles;
pub mod reference;
pub mod restitution;
pub mod setup;
pub mod simd;
mod split;
mod team;
pub mod time_step;
pub mod walls;
pub mod world;

pub use contact_law::{ContactLaw, ContactTable};
pub use particles::Particles;
pub use simd::SimdLevel;
pub use walls::PlaneWall;
pub use world::{DemWorld, StepFault};

pub type Vec3 = nalgebra::Vector3<f64>;

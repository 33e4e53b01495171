//! The fluid-particle coupling layer (docs/physics.md §2): void fraction, interpolation of cell fields
//! to particles, drag laws, the fluid force on each particle and its opposite per-cell momentum
//! source. It knows the mesh (`RectilinearMesh`) and the particles (`dem::Particles`) but not the
//! fluid solver: a back-end hands in cell-centred fields and takes back `ExchangeFields`.

pub mod cell_index;
pub mod drag;
pub mod error;
pub mod exchange;
pub mod faults;
pub mod interpolate;
pub mod terminal_velocity;
pub mod void_fraction;

pub use crate::cell_fields::{CellScalar, ExchangeFields, FluidFields};
pub use drag::{drag_law_by_name, DragInput, DragLaw, DragOutput, DEFAULT_DRAG_LAW, DRAG_LAW_NAMES};
pub use error::CouplingError;
pub use exchange::{Coupler, CouplerSettings, ExchangeReport, FieldSampling};
pub use interpolate::{CellInterpolator, Stencil};
pub use terminal_velocity::{fluidised_void_fraction, suspension_slip, terminal_velocity};
pub use void_fraction::{VoidFraction, VoidFractionMethod, DEFAULT_EPS_MIN};

pub type Vec3 = nalgebra::Vector3<f64>;

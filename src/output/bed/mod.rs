//! The bed figures of a column with a velocity inlet (docs/beds.md): bed height, bed void
//! fraction and pressure drop, per velocity step of the inlet schedule, and their evaluation
//! against Ergun, the buoyant weight, Wen-Yu and Richardson-Zaki. The same definitions for both back-ends.

pub mod ergun;
pub mod expansion;
pub mod height;
pub mod pressure_drop;
pub mod recorder;
pub mod step_figures;
pub mod steps;
pub mod void_fraction;

pub use ergun::{evaluate, BedEvaluation, BedProperties};
pub use expansion::{evaluate_expansion, hydraulic_diameter, ExpansionEvaluation, RichardsonZaki};
pub use recorder::{BedColumn, BedRecorder};
pub use step_figures::{read_steps_csv, StepFigures};

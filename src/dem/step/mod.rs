//! The step engine: velocity Verlet over the [`DemState`](crate::dem::DemState), fast.
//!
//! One step is kick ½Δt → drift Δt → (rebuild the neighbour list if a particle moved more than
//! half the skin) → pair forces → per-particle sums with walls, gravity and the external force →
//! kick ½Δt. After a region's first drift those stages run as one sweep over the particles in
//! index order: the contacts of a few particles are evaluated in batches (`pair_kernel`), each
//! partner j > i takes its share at once, and every particle whose pairs are all done is summed,
//! kicked, and kicked and drifted into the next step while its data and its partners' are still
//! in cache. With several threads, the particles whose partners belong to another thread are
//! summed after a barrier (`split`).
//!
//! Read top to bottom: `region` (regions of steps and their rebuild decisions) → `sweep` (a
//! thread's pairs, batch by batch) → `pair_test`, `pair_gather`, `pair_kernel`, `pair_scatter`
//! (the contact test, the kernel's inputs, the law, the hand-out of results) → `particle` (a
//! particle's walls, kicks and drift). `engine` holds the workspace, `arrays` what the threads
//! share, `records` the packed per-particle records, `drift` the rebuild test's bound,
//! `near_list` the pairs near contact, `team` the threads. docs/dem.md has the table.
//!
//! Every result is the same bits at every thread count and instruction set: the order in which
//! a particle's contacts are added is the list's, whoever computes them.

mod arrays;
mod drift;
mod engine;
mod near_list;
mod pair_gather;
mod pair_kernel;
mod pair_scatter;
mod pair_test;
mod particle;
mod records;
mod region;
mod split;
mod sweep;
mod team;

pub use engine::{PhaseTimes, StepEngine};

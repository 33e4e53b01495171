//! The DEM's saved state: what a step continues from and a checkpoint holds. Everything the
//! step engine keeps besides (`step::StepEngine`) is derived from it and can be dropped.

use super::huge_pages;
use super::neighbour::NeighbourList;
use super::periodic::{self, Axes};
use super::{ContactTable, Particles, PlaneWall, Vec3};
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct DemState {
    pub particles: Particles,
    pub walls: Vec<PlaneWall>,
    pub laws: ContactTable,
    pub gravity: Vec3,
    pub dt: f64,
    pub time: f64,
    pub steps: u64,
    /// The Verlet list with each pair's Mindlin spring (the contact history) and the positions
    /// it was built at.
    pub neighbours: NeighbourList,
    /// Mindlin spring of each (particle, wall): `wall_history[i * max(1, walls.len()) + w]`.
    pub wall_history: Vec<Vec3>,
    /// Overlap δ of each pair in the neighbour list at the last force evaluation (≤ 0: not in
    /// contact); a pair that was touching and is apart now has its spring reset.
    pub pair_overlap: Vec<f64>,
    /// The box the cell list covers (the domain); particles beyond it are a fault.
    pub bounds_lo: Vec3,
    pub bounds_hi: Vec3,
    /// Per axis, whether `bounds_lo..bounds_hi` is a period (see `periodic`; set with
    /// `set_periodic`). No wall belongs on a periodic face.
    pub periodic: Axes,
    /// Fault limit on δ/d.
    pub max_overlap_fraction: f64,
    /// The largest overlap over the smaller diameter of any contact (particle or wall) at any
    /// force evaluation so far.
    pub largest_overlap: f64,
    /// Whether `particles.force` and `torque` hold the forces at the current positions, which
    /// the next step's first half kick uses.
    pub forces_ready: bool,
    /// Neighbour builds between two sorts of the particles into spatial order (0: never; see
    /// `spatial_order`).
    pub sort_interval: u64,
    /// The build count at the last sort (none yet).
    pub sorted_at_build: Option<u64>,
}

impl DemState {
    /// The state's arrays: particles, wall springs, pair overlaps and the neighbour list.
    pub fn memory(&self, r: &mut crate::dem::MemoryReport) {
        use crate::dem::memory::bytes;
        self.particles.memory(r);
        r.add("wall springs", bytes(&self.wall_history));
        r.add("pair overlaps", bytes(&self.pair_overlap));
        self.neighbours.memory(r);
    }

    #[allow(clippy::too_many_arguments)]
    pub fn new(
        particles: Particles,
        walls: Vec<PlaneWall>,
        laws: ContactTable,
        gravity: Vec3,
        dt: f64,
        bounds_lo: Vec3,
        bounds_hi: Vec3,
        skin: f64,
    ) -> Self {
        let n = particles.len();
        let nw = walls.len();
        let mut wall_history = Vec::new();
        huge_pages::resize(&mut wall_history, n * nw.max(1), Vec3::zeros());
        DemState {
            particles,
            walls,
            laws,
            gravity,
            dt,
            time: 0.0,
            steps: 0,
            neighbours: NeighbourList::new(skin),
            wall_history,
            pair_overlap: Vec::new(),
            bounds_lo,
            bounds_hi,
            periodic: [false; 3],
            max_overlap_fraction: 0.1,
            largest_overlap: 0.0,
            forces_ready: false,
            sort_interval: super::spatial_order::DEFAULT_SORT_INTERVAL,
            sorted_at_build: None,
        }
    }

    /// Makes the axes of `axes` periodic over the box (and the others closed). Refused when a
    /// period is shorter than twice the largest diameter plus the skin
    /// (`periodic::check_period`). The next force evaluation builds the neighbour list anew,
    /// keeping every pair's spring.
    pub fn set_periodic(&mut self, axes: Axes) -> Result<(), String> {
        periodic::check_period(
            &self.bounds_lo,
            &self.bounds_hi,
            axes,
            self.particles.max_radius(),
            self.neighbours.skin,
        )?;
        if axes != self.periodic {
            self.periodic = axes;
            self.neighbours.forget_positions();
        }
        Ok(())
    }

    /// Contacts in the last force evaluation (particle-particle).
    pub fn contact_count(&self) -> usize {
        self.pair_overlap.iter().filter(|&&d| d > 0.0).count()
    }
}

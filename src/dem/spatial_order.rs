//! The particles in spatial order: sorted by the cell of the neighbour grid they are in, the
//! cells in row order with the box's longest axis slowest (as LAMMPS's `atom_modify sort`), so
//! that particles near in space are near in index.
//!
//! Why: the step sweeps the particles in index order and gives each thread a range of indices
//! (`step::split`). In index order that is also spatial order, a particle's partners are a
//! few records away (in cache when it needs them) and a thread's range is a slab of the box
//! whose particles have few partners in another thread's (the ones it must defer). A random
//! fill or a mixing flow leaves the indices random in space: then a third to a half of the
//! particles are deferred at two threads, and partners sit anywhere in memory.
//!
//! Why row order and not a space-filling curve: a cut of a Morton curve is a staircase of the
//! curve's blocks, whose surface defers more particles than the flat face between two slabs
//! (on the 10,000 dem-bed at two threads 838 against 477 particles); a curve's compact pieces
//! pay only once a thread's slab would be thinner than a few cells (docs/dem.md, "Threads").
//! The order must not depend on the thread count (the bits would), so one order serves all.
//!
//! The sort runs at a neighbour build, every `DemState::sort_interval` builds (a settled bed
//! seldom rebuilds, so seldom sorts; a flow that mixes rebuilds, so sorts, often). It changes
//! the order in which each particle's contact forces are summed, so results differ from an
//! unsorted run by round-off; they stay the same bits at every thread count and instruction
//! set, and a run restarted from a checkpoint sorts at the same builds. Particles keep their
//! `Particles::id`.

use super::DemState;
use rayon::prelude::*;

/// Below this many particles the state sits in cache and the split's ranges are small: a
/// sort would cost a permutation and gain nothing, and indices stay as made.
pub const SORT_MIN_PARTICLES: usize = 1024;

/// The default of `DemState::sort_interval`: neighbour builds between two sorts. A sort costs
/// about one build; 25 keeps its share of the build work near 4 %.
pub const DEFAULT_SORT_INTERVAL: u64 = 25;

impl DemState {
    /// Whether the build about to be made should sort first (see the module doc).
    pub fn sort_due(&self) -> bool {
        self.sort_interval > 0
            && self.particles.len() >= SORT_MIN_PARTICLES
            && self
                .sorted_at_build
                .is_none_or(|b| self.neighbours.builds >= b + self.sort_interval)
    }

    /// The spatial order of the particles now: `order[new] = old`, by cell of the neighbour
    /// list's size (twice the largest radius plus the skin) over the box, the cells in row
    /// order with the longest axis slowest, particles of one cell in index order.
    pub fn spatial_order(&self) -> Vec<u32> {
        let p = &self.particles;
        let cell = 2.0 * p.max_radius() + self.neighbours.skin;
        let span = self.bounds_hi - self.bounds_lo;
        let dims = [0, 1, 2].map(|k| ((span[k] / cell).floor().clamp(1.0, (1 << 20) as f64)) as u64);
        // Slowest first: the longest axis, then the next (z before y before x among equals).
        let mut axes = [2usize, 1, 0];
        axes.sort_by(|&a, &b| span[b].partial_cmp(&span[a]).unwrap_or(std::cmp::Ordering::Equal));
        let lo = self.bounds_lo;
        let coord = |k: usize, v: f64| ((v - lo[k]) / cell).clamp(0.0, (dims[k] - 1) as f64) as u64;
        let mut keys: Vec<(u64, u32)> = p
            .position
            .par_iter()
            .enumerate()
            .with_min_len(4096)
            .map(|(i, x)| {
                let key = axes.iter().fold(0u64, |key, &k| key * dims[k] + coord(k, x[k]));
                (key, i as u32)
            })
            .collect();
        // Keys are unique with the index, so the order is the same whatever the threads.
        keys.par_sort_unstable();
        keys.into_iter().map(|(_, i)| i).collect()
    }

    /// Puts the particles in the order `order` (`order[new] = old`, a permutation): every
    /// per-particle array, the wall springs and the neighbour list with its springs and the
    /// overlaps (`NeighbourList::permute_particles`). The state is the same physical state;
    /// only the indices change (ids do not). Use through the step engine, which drops what it
    /// derived from the old order.
    pub fn permute(&mut self, order: &[u32]) {
        assert_eq!(order.len(), self.particles.len(), "a permutation of every particle");
        let nw = self.walls.len().max(1);
        if self.wall_history.len() == order.len() * nw {
            let slots: Vec<u32> = order
                .iter()
                .flat_map(|&i| (0..nw as u32).map(move |w| i * nw as u32 + w))
                .collect();
            self.wall_history = super::huge_pages::gather(&self.wall_history, &slots);
        }
        self.neighbours.permute_particles(order, &mut self.pair_overlap);
        self.particles.permute(order);
    }

    /// Sorts the particles into spatial order (`spatial_order`, `permute`) and notes the build.
    pub fn put_in_spatial_order(&mut self) {
        let order = self.spatial_order();
        self.permute(&order);
        self.sorted_at_build = Some(self.neighbours.builds);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::{ContactLaw, ContactTable, Particles, Vec3};

    /// The order runs by cell rows, the longest axis (here y) slowest, then x, and z (the
    /// shortest) fastest, and keeps the index order within a cell.
    #[test]
    fn the_order_is_by_cell_rows_with_the_longest_axis_slowest() {
        let mut p = Particles::default();
        // Cells of 1.2 (two radii of 0.5 plus the skin 0.2) over a box 6 × 12 × 3.
        let at = [
            [0.1, 5.0, 0.1], // cell (x, y, z) = (0, 4, 0)
            [0.1, 0.1, 1.5], // (0, 0, 1)
            [4.9, 0.1, 0.1], // (4, 0, 0)
            [0.1, 0.2, 0.2], // (0, 0, 0), the same cell as the next, its index first
            [0.2, 0.1, 0.1],
        ];
        for x in at {
            p.push(Vec3::from(x), Vec3::zeros(), Vec3::zeros(), 0.5, 1000.0, 0);
        }
        let state = DemState::new(
            p,
            Vec::new(),
            ContactTable::uniform(ContactLaw {
                e_star: 1e6,
                g_star: 4e5,
                damping: 0.0,
                tangential_damping_ratio: 1.0,
                friction: 0.5,
                rolling_friction: 0.0,
                allow_tension: false,
            }),
            Vec3::zeros(),
            1e-4,
            Vec3::zeros(),
            Vec3::new(6.0, 12.0, 3.0),
            0.2,
        );
        assert_eq!(state.spatial_order(), vec![3, 4, 1, 2, 0]);
    }
}

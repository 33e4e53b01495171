//! The particles in spatial order: sorted along a Morton (Z-order) curve over the neighbour
//! cells, so that particles near in space are near in index.
//!
//! Why: the step sweeps the particles in index order and gives each thread a range of indices
//! (`step::split`). In index order that is also spatial order, a particle's partners are a
//! few records away (in cache when it needs them) and a thread's range is a compact block
//! whose particles have few partners in another thread's (the ones it must defer). A random
//! fill or a mixing flow leaves the indices random in space: then a third of the particles
//! are deferred at two threads, and partners sit anywhere in memory. LAMMPS and LIGGGHTS sort
//! their atoms by bins for the same reason (`atom_modify sort`).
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

/// Interleaves the low 21 bits of `x`, `y`, `z` into `…z1y1x1 z0y0x0`.
pub fn morton(x: u32, y: u32, z: u32) -> u64 {
    fn spread(v: u32) -> u64 {
        let mut v = (v as u64) & 0x1f_ffff;
        v = (v | v << 32) & 0x1f_0000_0000_ffff;
        v = (v | v << 16) & 0x1f_0000_ff00_00ff;
        v = (v | v << 8) & 0x100f_00f0_0f00_f00f;
        v = (v | v << 4) & 0x10c3_0c30_c30c_30c3;
        v = (v | v << 2) & 0x1249_2492_4924_9249;
        v
    }
    spread(x) | spread(y) << 1 | spread(z) << 2
}

impl DemState {
    /// Whether the build about to be made should sort first (see the module doc).
    pub fn sort_due(&self) -> bool {
        self.sort_interval > 0
            && self.particles.len() >= SORT_MIN_PARTICLES
            && self
                .sorted_at_build
                .is_none_or(|b| self.neighbours.builds >= b + self.sort_interval)
    }

    /// The spatial order of the particles now: `order[new] = old`, along the Morton curve of
    /// cells of the neighbour list's size (twice the largest radius plus the skin) from the
    /// box's low corner, particles of one cell in index order.
    pub fn spatial_order(&self) -> Vec<u32> {
        let p = &self.particles;
        let cell = 2.0 * p.max_radius() + self.neighbours.skin;
        let inv = if cell > 0.0 { 1.0 / cell } else { 0.0 };
        let lo = self.bounds_lo;
        let coord = |v: f64| (v * inv).clamp(0.0, ((1u32 << 21) - 1) as f64) as u32;
        let mut keys: Vec<(u64, u32)> = p
            .position
            .par_iter()
            .enumerate()
            .with_min_len(4096)
            .map(|(i, x)| {
                let d = x - lo;
                (morton(coord(d.x), coord(d.y), coord(d.z)), i as u32)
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

    /// The interleave puts bit b of x, y, z at 3b, 3b + 1, 3b + 2, and orders the eight
    /// corners of a cube as the Z curve does.
    #[test]
    fn morton_interleaves_the_bits() {
        assert_eq!(morton(1, 0, 0), 1);
        assert_eq!(morton(0, 1, 0), 2);
        assert_eq!(morton(0, 0, 1), 4);
        assert_eq!(morton(2, 0, 0), 8);
        assert_eq!(morton(0, 0, 1 << 20), 1 << 62);
        assert_eq!(morton(0x1f_ffff, 0x1f_ffff, 0x1f_ffff), (1u64 << 63) - 1);
        let corners: Vec<u64> = (0..8).map(|k| morton(k & 1, (k >> 1) & 1, k >> 2)).collect();
        assert_eq!(corners, (0..8).collect::<Vec<u64>>());
    }
}

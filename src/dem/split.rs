//! Which particles each member of the step's team owns, and which of them wait for the others.
//!
//! The step is one sweep over the particles in index order (`world`): a particle's contacts are
//! evaluated, its partners j > i get their share at once, and as soon as all of a particle's
//! pairs are done its sum, kick and drift follow, while its data are still in cache. The sum of
//! a particle runs over its contacts in list order (partners h < p first, then its own pairs),
//! which fixes the bits whatever the thread count. A member can keep that order only for
//! particles whose partners are all its own or later: a particle with a partner owned by an
//! earlier member is *deferred*. Its contact results are kept per pair, and it is summed, in the
//! same order, after a barrier. In a bed stored layer by layer that is about one layer per
//! member; with one member, none.

use super::neighbour::NeighbourList;
use super::team;
use std::ops::Range;

#[derive(Clone, Debug, Default)]
pub(crate) struct Split {
    /// The (list build, particles, members) the split was made for.
    key: Option<(u64, usize, usize)>,
    /// Member m owns particles `starts[m]..starts[m + 1]`.
    starts: Vec<usize>,
    /// Per particle: summed after the barrier.
    deferred: Vec<bool>,
    /// The deferred particles, in index order (so grouped by member: `by_member`).
    list: Vec<u32>,
    by_member: Vec<usize>,
    /// Each member's fraction of the work (pairs + `per_particle` per particle), learnt from
    /// the time each sweep took (`rebalance`): the pairs of the list are not the pairs tested
    /// (`near_list`), and in a VM one core may be slower than the other.
    fractions: Vec<f64>,
    /// The fractions the current plan was cut at.
    planned: Vec<f64>,
    /// Plans made so far: what is derived from a plan (the near list) is for one generation.
    generation: u64,
}

impl Split {
    /// Whether the split fits this list, particle count and team size.
    pub fn is_for(&self, nl: &NeighbourList, n: usize, members: usize) -> bool {
        self.key == Some((nl.builds, n, members)) && self.deferred.len() == n
    }

    /// Shares particles by their pairs plus `per_particle` (the work of a sum), and finds the
    /// deferred ones.
    pub fn plan(&mut self, nl: &NeighbourList, n: usize, members: usize, per_particle: u64) {
        let members = members.max(1);
        assert!(nl.offsets.len() == n + 1 && nl.j_offsets.len() == n + 1 && nl.j_pairs.len() == nl.pair_i.len());
        if self.fractions.len() != members {
            self.fractions = vec![1.0 / members as f64; members];
        }
        // Cut m at the cumulative fraction of the members before it, in millionths.
        let mut cumulative = 0.0;
        self.starts.clear();
        self.starts.push(0);
        for m in 1..members {
            cumulative += self.fractions[m - 1];
            let millionths = (cumulative * 1e6).round().clamp(0.0, 1e6) as usize;
            let cut = team::weighted_cut(&nl.offsets, per_particle, millionths, 1_000_000);
            self.starts.push(cut.max(self.starts[m - 1]));
        }
        self.starts.push(n);
        self.deferred.clear();
        self.deferred.resize(n, false);
        self.list.clear();
        self.by_member.clear();
        self.by_member.push(0);
        for m in 0..members {
            let start = self.starts[m];
            if m > 0 {
                for p in start..self.starts[m + 1] {
                    // Partners below p in increasing order: the first is the lowest.
                    let (a, b) = (nl.j_offsets[p] as usize, nl.j_offsets[p + 1] as usize);
                    if a < b && (nl.pair_i[nl.j_pairs[a] as usize] as usize) < start {
                        self.deferred[p] = true;
                        self.list.push(p as u32);
                    }
                }
            }
            self.by_member.push(self.list.len());
        }
        self.key = Some((nl.builds, n, members));
        self.planned.clone_from(&self.fractions);
        self.generation += 1;
    }

    /// Counts the plans made (see `generation` above).
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// Whether the learnt fractions moved more than 1 % of the work from those of the plan:
    /// then a new plan is worth its cost (a near-list build).
    pub fn wants_new_plan(&self) -> bool {
        self.planned.len() == self.fractions.len()
            && self
                .fractions
                .iter()
                .zip(&self.planned)
                .any(|(f, p)| (f - p).abs() > 0.01)
    }

    /// Makes `is_for` false, so that the next region plans again.
    pub fn expire(&mut self) {
        self.key = None;
    }

    /// After a region in which member m swept for `busy[m]` seconds: moves the work towards
    /// equal sweep times for the next plan, halfway, so that one noisy region does not swing
    /// it. Equal sweeps, not equal busy times: the deferred sums come after a barrier, so a
    /// member that has them finishes its sweep as early as the others, then sums while they
    /// wait; balancing busy times made the others wait twice (for its sweep end and for its
    /// sums). Where the work is cut changes no result.
    pub fn rebalance(&mut self, busy: &[f64]) {
        let m = self.fractions.len();
        if m < 2 || busy.len() != m || busy.iter().any(|t| !(*t > 1e-4)) {
            return;
        }
        let speed: Vec<f64> = self.fractions.iter().zip(busy).map(|(f, t)| f / t).collect();
        let total: f64 = speed.iter().sum();
        for (f, s) in self.fractions.iter_mut().zip(&speed) {
            *f = (0.5 * *f + 0.5 * s / total).max(0.1 / m as f64);
        }
        let sum: f64 = self.fractions.iter().sum();
        self.fractions.iter_mut().for_each(|f| *f /= sum);
    }

    pub fn range(&self, member: usize) -> Range<usize> {
        self.starts[member]..self.starts[member + 1]
    }

    pub fn deferred(&self) -> &[bool] {
        &self.deferred
    }

    /// Member m's deferred particles, in index order.
    pub fn deferred_of(&self, member: usize) -> &[u32] {
        &self.list[self.by_member[member]..self.by_member[member + 1]]
    }

    pub fn any_deferred(&self) -> bool {
        !self.list.is_empty()
    }

    pub fn deferred_count(&self) -> usize {
        self.list.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::Vec3;

    /// A row of touching spheres: each particle's only lower partner is the one before it.
    #[test]
    fn a_member_defers_exactly_the_particles_with_a_partner_below_its_start() {
        let n = 100;
        let x: Vec<Vec3> = (0..n).map(|i| Vec3::new(i as f64 * 0.9, 0.0, 0.0)).collect();
        let r = vec![0.5; n];
        let mut nl = NeighbourList::new(0.05);
        nl.build(&x, &r, &Vec3::new(-1.0, -1.0, -1.0), &Vec3::new(n as f64, 1.0, 1.0));
        let mut s = Split::default();
        s.plan(&nl, n, 1, 2);
        assert!(!s.any_deferred() && s.range(0) == (0..n));
        s.plan(&nl, n, 3, 2);
        assert!(s.is_for(&nl, n, 3) && !s.is_for(&nl, n, 2));
        for m in 0..3 {
            let r = s.range(m);
            let expect: Vec<u32> = if m == 0 { vec![] } else { vec![r.start as u32] };
            assert_eq!(s.deferred_of(m), &expect[..], "member {m}, range {r:?}");
        }
        assert_eq!(s.range(0).start, 0);
        assert_eq!(s.range(2).end, n);
    }

    /// A member whose sweep took twice as long is given less work, halfway towards equal sweep
    /// times (1/3 of the work at once would equalise them); a move of more than 1 % asks for a
    /// new plan, whose generation differs.
    #[test]
    fn the_split_moves_work_towards_equal_sweep_times() {
        let n = 100;
        let x: Vec<Vec3> = (0..n).map(|i| Vec3::new(i as f64 * 0.9, 0.0, 0.0)).collect();
        let mut nl = NeighbourList::new(0.05);
        nl.build(
            &x,
            &vec![0.5; n],
            &Vec3::new(-1.0, -1.0, -1.0),
            &Vec3::new(n as f64, 1.0, 1.0),
        );
        let mut s = Split::default();
        s.plan(&nl, n, 2, 2);
        let first = s.generation();
        assert!(!s.wants_new_plan());
        s.rebalance(&[2.0, 1.0]);
        let expect = 0.5 * 0.5 + 0.5 / 3.0;
        assert!((s.fractions[0] - expect).abs() < 1e-12, "fraction {}", s.fractions[0]);
        assert!(s.wants_new_plan());
        s.plan(&nl, n, 2, 2);
        assert!(s.generation() > first && !s.wants_new_plan());
        assert!(s.range(0).len() < s.range(1).len());
    }
}

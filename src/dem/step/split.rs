//! Which particles each member of the step's team owns, and which of them wait for the others.
//!
//! The step is one sweep over the particles in index order (`sweep`): a particle's contacts are
//! evaluated, its partners j > i get their share at once, and as soon as all of a particle's
//! pairs are done its sum, kick and drift follow, while its data are still in cache. The sum of
//! a particle runs over its contacts in list order (partners h < p first, then its own pairs),
//! which fixes the bits whatever the thread count. A member can keep that order only for
//! particles whose partners are all its own or later: a particle with a partner owned by an
//! earlier member is *deferred*. Its contact results are kept per pair, and it is summed, in the
//! same order, after a barrier. In a bed stored layer by layer that is about one layer per
//! member; with one member, none.
//!
//! While a member sums its deferred particles the others would wait; instead each member
//! leaves the completion (walls, kick, drift) of its last *late* particles until after the
//! barrier, as many as fill that time (`rebalance_late`). Nothing reads a particle between its
//! last pair and the next step's sweep, so when it is completed changes no result.

use super::team;
use crate::dem::neighbour::{NeighbourList, SharedMut};
use rayon::prelude::*;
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
    /// Per member, the particles at the end of its range it completes after the barrier (as
    /// learnt: `rebalance_late`; capped by its range).
    late: Vec<f64>,
    /// Where list pair k's share for a deferred partner j is kept (with more than one
    /// member): j's slot in the kept j shares (`kept_j_of`).
    j_pos: Vec<u32>,
    /// Per deferred particle, where its kept shares start, less its first pair's index (as i:
    /// in the list; as j: in the list's j order), wrapping: a slot is the pair's index plus
    /// this. The kept shares hold the deferred particles' pairs only, a few per cent of the
    /// list, instead of 128 bytes for every pair.
    i_delta: Vec<u32>,
    j_delta: Vec<u32>,
    /// The slots of the kept i and j shares.
    kept_len: [usize; 2],
}

/// A cut moves at most 1/(CUT_WINDOW · members) of the particles from where the work would
/// balance, to where it defers fewest: with the particles along a Morton curve, the count
/// deferred at a cut ranges over about 2× within that window (a cut at a block of the curve
/// is a flat face, one inside it a staircase), and the imbalance it leaves (≤ 1.6 % of the
/// work at two members) is learnt away by `rebalance` and the late particles.
const CUT_WINDOW: usize = 64;

/// For every cut c in 0..=n, the particles a cut there would defer: those p ≥ c whose lowest
/// partner is below c. A particle p with lowest partner q < p is deferred by the cuts
/// q < c ≤ p, so the counts are a prefix sum of +1 at q + 1 and −1 at p + 1.
fn cut_crossings(nl: &NeighbourList, n: usize) -> Vec<u32> {
    let mut diff = vec![0i64; n + 2];
    for p in 0..n {
        let (a, b) = (nl.j_offsets[p] as usize, nl.j_offsets[p + 1] as usize);
        if a < b {
            // Partners below p in increasing order: the first is the lowest.
            let q = nl.pair_i[nl.j_pairs[a] as usize] as usize;
            diff[q + 1] += 1;
            diff[p + 1] -= 1;
        }
    }
    let mut running = 0i64;
    diff[..=n]
        .iter()
        .map(|d| {
            running += d;
            running as u32
        })
        .collect()
}

/// The cut within `window` of `cut` that defers fewest particles (`cut_crossings`), the
/// nearest to `cut` among equals.
fn fewest_deferred_near(crossing: &[u32], cut: usize, window: usize) -> usize {
    if crossing.is_empty() {
        return cut;
    }
    let last = crossing.len() - 1;
    let (lo, hi) = (cut.saturating_sub(window), (cut + window).min(last));
    (lo..=hi).min_by_key(|&c| (crossing[c], c.abs_diff(cut))).unwrap_or(cut)
}

impl Split {
    pub(crate) fn memory(&self) -> usize {
        use crate::dem::memory::bytes;
        bytes(&self.starts)
            + bytes(&self.deferred)
            + bytes(&self.list)
            + bytes(&self.by_member)
            + bytes(&self.j_pos)
            + bytes(&self.i_delta)
            + bytes(&self.j_delta)
    }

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
        let crossing = if members > 1 { cut_crossings(nl, n) } else { Vec::new() };
        for m in 1..members {
            cumulative += self.fractions[m - 1];
            let millionths = (cumulative * 1e6).round().clamp(0.0, 1e6) as usize;
            let cut = team::weighted_cut(&nl.offsets, per_particle, millionths, 1_000_000);
            let cut = fewest_deferred_near(&crossing, cut, n / (CUT_WINDOW * members));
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
        self.i_delta.clear();
        self.j_delta.clear();
        self.j_pos.clear();
        self.kept_len = [0, 0];
        if members > 1 {
            self.i_delta.resize(n, 0);
            self.j_delta.resize(n, 0);
            let [mut at_i, mut at_j] = [0u32, 0u32];
            for &p in &self.list {
                let p = p as usize;
                self.i_delta[p] = at_i.wrapping_sub(nl.offsets[p]);
                self.j_delta[p] = at_j.wrapping_sub(nl.j_offsets[p]);
                at_i += nl.offsets[p + 1] - nl.offsets[p];
                at_j += nl.j_offsets[p + 1] - nl.j_offsets[p];
            }
            self.kept_len = [at_i as usize, at_j as usize];
            self.j_pos.resize(nl.j_pairs.len(), 0);
            let out = SharedMut(self.j_pos.as_mut_ptr());
            let j_delta = &self.j_delta;
            (0..n).into_par_iter().with_min_len(4096).for_each(|j| {
                let out = out;
                for pos in nl.j_offsets[j]..nl.j_offsets[j + 1] {
                    // SAFETY: `j_pairs` holds each list pair once, so each slot is written once,
                    // and every pair index is below `j_pos.len()`.
                    unsafe { *out.0.add(nl.j_pairs[pos as usize] as usize) = pos.wrapping_add(j_delta[j]) };
                }
            });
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
    /// wait; balancing busy times would make the others wait twice (for its sweep end and for
    /// its sums). Where the work is cut changes no result.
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

    /// The first of member m's late particles (its range's end if none: with no deferred
    /// particles there is no barrier to fill).
    pub fn late_start(&self, member: usize) -> usize {
        let r = self.range(member);
        let late = match self.late.get(member) {
            Some(&l) if self.any_deferred() => (l as usize).min(r.len() / 2),
            _ => 0,
        };
        r.end - late
    }

    /// After a region in which member m spent `deferred[m]` seconds on its deferred sums and
    /// `late[m]` on its late particles, and `sweep[m]` on its sweeps: moves each member's
    /// late count halfway towards the one that ends its work after the barrier when the
    /// member with the most deferred sums ends (its late count then tends to 0). A late
    /// particle's cost is measured where a member has some, else guessed as a quarter of its
    /// sweep's cost per particle (the completion's share of a particle's work, roughly).
    pub fn rebalance_late(&mut self, deferred: &[f64], late: &[f64], sweep: &[f64]) {
        let m = self.members();
        if m < 2 || [deferred.len(), late.len(), sweep.len()] != [m; 3] {
            return;
        }
        self.late.resize(m, 0.0);
        let target = deferred.iter().cloned().fold(0.0, f64::max);
        for q in 0..m {
            let now = (self.late_start(q)..self.range(q).end).len();
            let own = self.range(q).len().max(1);
            let cost = if now > 0 && late[q] > 0.0 {
                late[q] / now as f64
            } else {
                0.25 * sweep[q] / own as f64
            };
            if !(cost > 0.0) {
                continue;
            }
            let want = ((target - deferred[q]) / cost).clamp(0.0, own as f64 / 2.0);
            self.late[q] = 0.5 * self.late[q] + 0.5 * want;
        }
    }

    pub fn deferred(&self) -> &[bool] {
        &self.deferred
    }

    /// Member m's deferred particles, in index order.
    pub fn deferred_of(&self, member: usize) -> &[u32] {
        &self.list[self.by_member[member]..self.by_member[member + 1]]
    }

    /// Where list pair k's share for its deferred partner j is kept (k a pair of the list the
    /// split was made for, with more than one member).
    #[inline(always)]
    pub fn kept_j_slot(&self, k: usize) -> usize {
        self.j_pos[k] as usize
    }

    /// Where list pair k's share for its deferred first particle i is kept.
    #[inline(always)]
    pub fn kept_i_slot(&self, i: usize, k: usize) -> usize {
        (k as u32).wrapping_add(self.i_delta[i]) as usize
    }

    /// Where the share of deferred particle q's pair at `pos` of the list's j order is kept.
    #[inline(always)]
    pub fn kept_j_slot_at(&self, q: usize, pos: usize) -> usize {
        (pos as u32).wrapping_add(self.j_delta[q]) as usize
    }

    /// The slots the kept i and j shares need.
    pub fn kept_len(&self) -> [usize; 2] {
        self.kept_len
    }

    /// The team size of the plan (0 before one).
    pub fn members(&self) -> usize {
        self.starts.len().saturating_sub(1)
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

    /// The list of a row of n touching spheres: each particle's only lower partner is the one
    /// before it.
    fn row(n: usize) -> (usize, NeighbourList) {
        let x: Vec<Vec3> = (0..n).map(|i| Vec3::new(i as f64 * 0.9, 0.0, 0.0)).collect();
        let mut nl = NeighbourList::new(0.05);
        nl.build(
            &x,
            &vec![0.5; n],
            &Vec3::new(-1.0, -1.0, -1.0),
            &Vec3::new(n as f64, 1.0, 1.0),
        );
        (n, nl)
    }

    /// A row of touching spheres: each particle's only lower partner is the one before it.
    #[test]
    fn a_member_defers_exactly_the_particles_with_a_partner_below_its_start() {
        let (n, nl) = row(100);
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

    /// The kept shares hold the deferred particles' pairs only, each at its own slot: as i and
    /// as j, every pair of every deferred particle lands on a distinct slot below `kept_len`,
    /// and the slots fill it (a bed of 4 × 4 × 4 touching spheres: many partners per particle).
    #[test]
    fn kept_slots_are_the_deferred_pairs_one_each() {
        let x: Vec<Vec3> = (0..64)
            .map(|i| Vec3::new((i % 4) as f64, ((i / 4) % 4) as f64, (i / 16) as f64) * 0.95)
            .collect();
        let mut nl = NeighbourList::new(0.5);
        nl.build(
            &x,
            &vec![0.5; 64],
            &Vec3::new(-1.0, -1.0, -1.0),
            &Vec3::new(4.0, 4.0, 4.0),
        );
        for members in [2, 3, 5] {
            let mut s = Split::default();
            s.plan(&nl, 64, members, 2);
            assert!(s.any_deferred());
            let [ki, kj] = s.kept_len();
            let (mut seen_i, mut seen_j) = (vec![false; ki], vec![false; kj]);
            for &q in &s.list {
                let q = q as usize;
                for k in nl.offsets[q] as usize..nl.offsets[q + 1] as usize {
                    let slot = s.kept_i_slot(q, k);
                    assert!(slot < ki && !seen_i[slot], "i slot {slot} of pair {k}");
                    seen_i[slot] = true;
                }
                for pos in nl.j_offsets[q] as usize..nl.j_offsets[q + 1] as usize {
                    let slot = s.kept_j_slot_at(q, pos);
                    // The sweep finds the same slot from the pair's index.
                    assert_eq!(slot, s.kept_j_slot(nl.j_pairs[pos] as usize));
                    assert!(slot < kj && !seen_j[slot], "j slot {slot} at {pos}");
                    seen_j[slot] = true;
                }
            }
            assert!(seen_i.iter().all(|&b| b) && seen_j.iter().all(|&b| b));
            assert!(
                ki + kj < 2 * nl.pair_count(),
                "{ki} + {kj} of {} pairs",
                nl.pair_count()
            );
        }
    }

    /// A member whose sweep took twice as long is given less work, halfway towards equal sweep
    /// times (1/3 of the work at once would equalise them); a move of more than 1 % asks for a
    /// new plan, whose generation differs.
    #[test]
    fn the_split_moves_work_towards_equal_sweep_times() {
        let (n, nl) = row(100);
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

    /// The member without deferred sums takes late particles, halfway towards filling the
    /// other's deferred time (at the guessed cost first, then at the measured one); the one
    /// with the most deferred sums takes none; with one member there are none.
    #[test]
    fn late_particles_fill_the_time_of_the_deferred_sums() {
        let (n, nl) = row(100);
        let mut s = Split::default();
        s.plan(&nl, n, 2, 2);
        let own = s.range(0).len();
        assert_eq!(s.late_start(0), s.range(0).end);
        // Sweeps of 4 s each (a late particle guessed at 0.25 × 4 s / own), member 1's
        // deferred sums 0.2 s: member 0 wants 0.2 / (1 / own) = 0.2 own, and goes halfway.
        s.rebalance_late(&[0.0, 0.2], &[0.0, 0.0], &[4.0, 4.0]);
        let late0 = s.range(0).end - s.late_start(0);
        assert_eq!(late0, (0.1 * own as f64) as usize);
        assert_eq!(s.late_start(1), s.range(1).end);
        // Measured: its late particles took 0.05 s, so each costs 0.05 / late0; it wants
        // 0.2 / that, halfway from where it is.
        s.rebalance_late(&[0.0, 0.2], &[0.05, 0.0], &[4.0, 4.0]);
        let want = 0.2 / (0.05 / late0 as f64);
        let expect = (0.5 * 0.1 * own as f64 + 0.5 * want.min(own as f64 / 2.0)) as usize;
        assert_eq!(s.range(0).end - s.late_start(0), expect);
        // One member: nothing waits, nothing is late.
        s.plan(&nl, n, 1, 2);
        assert_eq!(s.late_start(0), n);
    }

    /// The count `cut_crossings` gives each cut is the number of particles a plan cut there
    /// defers (checked against the definition on a random cloud), and a two-member plan cuts
    /// where that count is least within its window of the balanced cut.
    #[test]
    fn a_cut_goes_where_fewest_particles_are_deferred_near_the_balance() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_pcg::Pcg64::seed_from_u64(3);
        let n = 3000;
        let x: Vec<Vec3> = (0..n)
            .map(|_| {
                Vec3::new(
                    rng.gen_range(0.0..12.0),
                    rng.gen_range(0.0..12.0),
                    rng.gen_range(0.0..12.0),
                )
            })
            .collect();
        let mut nl = NeighbourList::new(0.3);
        nl.build(&x, &vec![0.5; n], &Vec3::zeros(), &Vec3::new(12.0, 12.0, 12.0));
        let crossing = cut_crossings(&nl, n);
        let lowest = |p: usize| {
            let (a, b) = (nl.j_offsets[p] as usize, nl.j_offsets[p + 1] as usize);
            (a < b).then(|| nl.pair_i[nl.j_pairs[a] as usize] as usize)
        };
        for c in (0..=n).step_by(97) {
            let direct = (c..n).filter(|&p| lowest(p).is_some_and(|q| q < c)).count();
            assert_eq!(crossing[c] as usize, direct, "cut {c}");
        }
        let mut s = Split::default();
        s.plan(&nl, n, 2, 2);
        let balanced = team::weighted_cut(&nl.offsets, 2, 500_000, 1_000_000);
        let window = n / (CUT_WINDOW * 2);
        let cut = s.range(1).start;
        assert!(cut.abs_diff(balanced) <= window, "cut {cut}, balanced {balanced}");
        let least = (balanced - window..=balanced + window)
            .map(|c| crossing[c])
            .min()
            .unwrap();
        assert_eq!(crossing[cut], least);
        assert_eq!(s.deferred_count(), least as usize);
    }
}

//! The near list: the pairs of the Verlet list whose gap was below a small `gap` when it was
//! built, tested each step instead of the whole list while no particle can have moved half
//! that gap since.
//!
//! Why: the Verlet skin is the case's (0.2 d in the benchmark bed, as LIGGGHTS uses), sized so
//! that the cell list is rebuilt rarely, but in a settled bed 40 % of its pairs are farther
//! apart than a few µm and stay so for hundreds of steps (on the 10,000-particle bed: 4.20
//! list pairs per particle, 2.31 touching, 2.52 within 6 µm). The contact test, the
//! hottest loop, then reads 40 % fewer pairs. Rebuilding the near list costs one test of the
//! whole list, which a step does anyway when the near list is not valid.
//!
//! Its gap is chosen at each build from the largest distance a particle moved in the last step
//! (over all particles), so that the near list lasts about `LAST_STEPS` steps at that speed;
//! when that gap would exceed half the skin (fast flows), there is no near list and each step
//! tests the whole list. A step's contacts are the same either way (the same pairs in the same
//! order, so the same bits): a pair left out was farther apart than `gap`, and neither of the
//! two can have moved `gap / 2` since.

use crate::dem::huge_pages;

/// The part of `gap / 2` the summed displacements may reach: the margin is far above the
/// rounding of the sums (a few ulp per step).
const SAFE: f64 = 0.9;
/// The steps a near list is sized to last at the speed seen when it is built.
const LAST_STEPS: f64 = 50.0;
/// The smallest gap, as a fraction of the skin (a bed at rest would give zero).
const MIN_GAP: f64 = 1.0 / 32.0;
/// The largest gap, as a fraction of the skin: above it the near list leaves out too few pairs
/// to be worth its indirection.
const MAX_GAP: f64 = 0.5;

/// The near list and what decides its use; kept between regions (not in checkpoints: after a
/// restart the first step builds it).
#[derive(Clone, Debug, Default)]
pub(crate) struct NearList {
    /// (split generation, particles, members) it was built for; `None`: none built.
    key: Option<(u64, usize, usize)>,
    /// Entry e is list pair `k[e]` of particles `i[e] < j[e]`. Member m's entries start at the
    /// list offset of its first particle (its part of the list is never shorter), `len[m]`.
    pub k: Vec<u32>,
    pub i: Vec<u32>,
    pub j: Vec<u32>,
    pub len: Vec<usize>,
    state: NearState,
}

/// What a step does with the near list.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum NearStep {
    /// Test the near list's pairs.
    Use,
    /// Test the whole list and build the near list with this gap.
    Build(f64),
    /// Test the whole list (the flow is too fast for a near list).
    List,
}

/// The decision of each step; every member of a region carries the same copy, fed the same
/// numbers, so all take the same decision without talking.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(crate) struct NearState {
    /// Whether a near list is built (for this list and split).
    built: bool,
    gap: f64,
    /// A bound on how far any particle is from where it was at the build: the sum of each
    /// step's largest displacement since.
    drift: f64,
    /// The largest displacement of the last step.
    rate: f64,
    skin: f64,
    enabled: bool,
    /// Near lists built so far (for reports).
    builds: u64,
}

impl NearState {
    /// Step s, whose drift moved no particle more than `step_max` (the largest over all
    /// members).
    pub fn step(&mut self, step_max: f64) -> NearStep {
        self.rate = step_max;
        self.drift += step_max;
        if self.built && self.drift < SAFE * 0.5 * self.gap {
            return NearStep::Use;
        }
        self.rebuild()
    }

    /// A step that tests the whole list (a force evaluation after a list build): builds the
    /// near list if the last speed allows one.
    pub fn rebuild(&mut self) -> NearStep {
        self.built = false;
        if !self.enabled {
            return NearStep::List;
        }
        // A NaN rate (a blown-up state) gives the smallest gap; the fault check reports it.
        let gap = (2.0 * LAST_STEPS * self.rate / SAFE).max(MIN_GAP * self.skin);
        if gap > MAX_GAP * self.skin {
            return NearStep::List;
        }
        self.built = true;
        self.builds += 1;
        self.gap = gap;
        self.drift = 0.0;
        NearStep::Build(gap)
    }
}

impl NearList {
    pub(crate) fn memory(&self) -> usize {
        use crate::dem::memory::bytes;
        bytes(&self.k) + bytes(&self.i) + bytes(&self.j) + bytes(&self.len)
    }

    /// The state a region or force evaluation starts from, for the split (so the list),
    /// particles and members of `key` (a near list built for another is not used), a list of `pairs` and
    /// the skin.
    pub fn start(&mut self, key: (u64, usize, usize), pairs: usize, skin: f64, enabled: bool) -> NearState {
        if self.key != Some(key) || self.k.len() != pairs || self.len.len() != key.2 {
            self.state.built = false;
            self.key = Some(key);
            // The vector test indexes pairs with 32-bit lanes.
            let fits = pairs <= i32::MAX as usize;
            huge_pages::resize(&mut self.k, if fits { pairs } else { 0 }, 0);
            huge_pages::resize(&mut self.i, self.k.len(), 0);
            huge_pages::resize(&mut self.j, self.k.len(), 0);
            self.len.clear();
            self.len.resize(key.2, 0);
        }
        self.state.skin = skin;
        self.state.enabled = enabled && self.k.len() == pairs;
        self.state
    }

    /// Whether the arrays hold an entry per list pair (`pairs`) and a count per member: the
    /// sweeps use the near list only then.
    pub fn fits(&self, pairs: usize, members: usize) -> bool {
        self.k.len() == pairs && self.i.len() == pairs && self.j.len() == pairs && self.len.len() == members
    }

    /// Near lists built so far, and the entries of the current one (0 if none is in use).
    pub fn report(&self) -> (u64, usize) {
        let entries = if self.state.built { self.len.iter().sum() } else { 0 };
        (self.state.builds, entries)
    }

    /// Keeps the state a region or evaluation ended with.
    pub fn keep(&mut self, state: NearState) {
        self.state = state;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn state(skin: f64) -> NearState {
        NearState {
            skin,
            enabled: true,
            ..Default::default()
        }
    }

    /// The near list is used exactly while the summed displacements stay below SAFE × gap / 2,
    /// sized from the speed at its build (at least the smallest gap), and not at all in a fast
    /// flow or when disabled.
    #[test]
    fn the_near_list_lasts_while_no_particle_can_have_crossed_half_its_gap() {
        let skin = 2e-4;
        let mut s = state(skin);
        // At rest: the smallest gap.
        assert_eq!(s.rebuild(), NearStep::Build(MIN_GAP * skin));
        for (step, gap) in [(1e-8, MIN_GAP * skin), (2e-7, 2.0 * LAST_STEPS * 2e-7 / SAFE)] {
            let mut used = 0;
            let mut drift = 0.0;
            let next = loop {
                drift += step;
                let before = s.gap;
                match s.step(step) {
                    NearStep::Use => {
                        assert!(drift < SAFE * s.gap / 2.0, "used at {drift}");
                        used += 1;
                    }
                    NearStep::Build(g) => {
                        assert!(drift >= SAFE * before / 2.0 - 1e-18, "rebuilt early, at {drift}");
                        break g;
                    }
                    NearStep::List => panic!("slow flow without a near list"),
                }
            };
            // The list used in this loop was built with the smallest gap.
            assert!(
                used as f64 >= (SAFE * 0.5 * MIN_GAP * skin / step).floor() - 1.0,
                "used {used} steps"
            );
            assert!((next - gap).abs() <= 1e-12 * gap, "gap {next}, expected {gap}");
        }
        // Fast: the list built last is used while valid, then no gap would stay below half
        // the skin.
        let fast: Vec<NearStep> = (0..4).map(|_| s.step(skin / LAST_STEPS)).collect();
        assert_eq!(fast, [NearStep::Use, NearStep::Use, NearStep::List, NearStep::List]);
        // Disabled: never.
        let mut off = NearState {
            enabled: false,
            ..state(skin)
        };
        assert_eq!(off.rebuild(), NearStep::List);
        assert_eq!(off.step(0.0), NearStep::List);
    }

    #[test]
    fn a_list_built_for_another_list_or_split_is_not_used() {
        let mut near = NearList::default();
        let mut s = near.start((1, 10, 1), 30, 1e-4, true);
        assert!(matches!(s.rebuild(), NearStep::Build(_)));
        near.keep(s);
        let mut again = near.start((1, 10, 1), 30, 1e-4, true);
        assert_eq!(again.step(0.0), NearStep::Use);
        let mut other = near.start((2, 10, 1), 30, 1e-4, true);
        assert!(matches!(other.step(0.0), NearStep::Build(_)));
        assert_eq!(near.len.len(), 1);
        let two = near.start((2, 10, 2), 30, 1e-4, true);
        assert!(!two.built && near.len.len() == 2);
    }
}

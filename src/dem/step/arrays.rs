//! What a step's threads share: the arrays they write, as raw pointers (`StepArrays`), and
//! what they only read (`StepCtx`). Made once per region or force evaluation, after every
//! length they rely on is checked.

use super::engine::StepEngine;
use super::pair_kernel::LawLane;
use super::pair_test::Place;
use super::records::{Kin, PackedParticle, Share, Sums};
use super::split::Split;
use crate::dem::neighbour::{NeighbourList, SharedMut};
use crate::dem::{ContactLaw, ContactTable, DemState, Particles, PlaneWall, SimdLevel, Vec3};

/// The arrays a step writes, as raw pointers: in a `team` region each member writes only its
/// own particles' entries (and its own pairs'), and reads other members' entries only where no
/// one writes them in that phase; the methods state which.
pub(super) struct StepArrays {
    /// Whether the list and the per-pair arrays are consistent (else only the kick may run).
    pub(super) pairs_ok: bool,
    pub(super) nw: usize,
    pub(super) force: SharedMut<Vec3>,
    pub(super) torque: SharedMut<Vec3>,
    pub(super) velocity: SharedMut<Vec3>,
    pub(super) spin: SharedMut<Vec3>,
    pub(super) velocity_predicted: SharedMut<Vec3>,
    pub(super) spin_predicted: SharedMut<Vec3>,
    pub(super) position: SharedMut<Vec3>,
    pub(super) packed: SharedMut<PackedParticle>,
    pub(super) place: SharedMut<Place>,
    pub(super) wall_history: SharedMut<Vec3>,
    pub(super) kept_i: SharedMut<Share>,
    pub(super) kept_j: SharedMut<Share>,
    pub(super) overlaps: SharedMut<f64>,
    pub(super) springs: SharedMut<Vec3>,
    pub(super) pair_eff: SharedMut<[f64; 2]>,
    /// The near list (`near_list`): entries and each member's count.
    pub(super) near_k: SharedMut<u32>,
    pub(super) near_i: SharedMut<u32>,
    pub(super) near_j: SharedMut<u32>,
    pub(super) near_len: SharedMut<usize>,
    /// Whether the near arrays hold an entry per list pair and a count per member.
    pub(super) near_ok: bool,
}

/// What a step reads and no one writes during it.
pub(super) struct StepCtx<'a> {
    pub(super) p: &'a Particles,
    pub(super) nl: &'a NeighbourList,
    pub(super) split: &'a Split,
    pub(super) walls: &'a [PlaneWall],
    pub(super) laws: &'a ContactTable,
    pub(super) candidates: &'a [u64],
    pub(super) single: Option<&'a ContactLaw>,
    pub(super) uniform: Option<LawLane>,
    pub(super) rolling: bool,
    pub(super) g: Vec3,
    pub(super) dt: f64,
    pub(super) simd: SimdLevel,
    /// Whether some external force or torque is not +0.0 (else a dry run's sums need not
    /// read those two arrays, a tenth of a step's memory traffic).
    pub(super) external: bool,
    /// The largest overlap over the smaller diameter so far (`DemState::largest_overlap`): a
    /// contact below it need not be divided out.
    pub(super) overlap_floor: f64,
    /// The shift of each periodic shift code (`StepEngine::shifts`).
    pub(super) shifts: &'a [[f64; 4]; 27],
}

impl<'a> StepCtx<'a> {
    pub(super) fn new(state: &'a DemState, e: &'a StepEngine) -> Self {
        let single = state.laws.single();
        StepCtx {
            p: &state.particles,
            nl: &state.neighbours,
            split: &e.split,
            walls: &state.walls,
            laws: &state.laws,
            candidates: &e.wall_candidates,
            single,
            uniform: single.map(LawLane::new),
            rolling: state.laws.any_rolling_friction(),
            g: state.gravity,
            dt: state.dt,
            simd: e.simd,
            // Once per region (the external arrays change only between calls).
            external: [&state.particles.external_force, &state.particles.external_torque]
                .iter()
                .any(|a| a.iter().any(|v| v.iter().any(|c| c.to_bits() != 0))),
            overlap_floor: state.largest_overlap,
            shifts: &e.shifts,
        }
    }

    /// What particle q's sum starts from: gravity and the external force and torque.
    #[inline(always)]
    pub(super) fn base(&self, q: usize) -> (Vec3, Vec3) {
        self.base_with_mass(q, self.p.mass[q])
    }

    /// As `base`, with q's mass `m` from where the caller has it. Without external forces the
    /// same +0.0 is added as from the arrays (the same bits: x + 0.0 is not x for x = −0.0).
    #[inline(always)]
    pub(super) fn base_with_mass(&self, q: usize, m: f64) -> (Vec3, Vec3) {
        if self.external {
            (self.g * m + self.p.external_force[q], self.p.external_torque[q])
        } else {
            (self.g * m + Vec3::zeros(), Vec3::zeros())
        }
    }
}

impl StepArrays {
    /// Particle q's kernel inputs (q < n).
    #[inline(always)]
    pub(super) unsafe fn kin_at(&self, q: usize) -> *mut Kin {
        &raw mut (*self.packed.0.add(q)).kin
    }

    /// Particle q's running sums (q < n).
    #[inline(always)]
    pub(super) unsafe fn sums_at(&self, q: usize) -> *mut Sums {
        &raw mut (*self.packed.0.add(q)).sums
    }

    /// Checks every length the sweeps rely on, once (they assert `pairs_ok`).
    pub(super) fn new(state: &mut DemState, e: &mut StepEngine) -> Self {
        let p = &mut state.particles;
        let nl = &mut state.neighbours;
        let n = p.len();
        let np = nl.pair_j.len();
        let nw = state.walls.len().max(1);
        assert!(
            e.packed.len() == n
                && e.place.len() == n
                && p.force.len() == n
                && p.torque.len() == n
                && p.velocity.len() == n
        );
        assert!(p.spin.len() == n && p.velocity_predicted.len() == n && p.spin_predicted.len() == n);
        assert!(p.position.len() == n && p.material.len() == n && p.external_force.len() == n);
        assert!(p.external_torque.len() == n && state.wall_history.len() == n * nw);
        assert!(p.mass.len() == n && p.inv_mass.len() == n && p.inv_inertia.len() == n && p.radius.len() == n);
        let pairs_ok = state.pair_overlap.len() == np
            && (nl.pair_shift.is_empty() || nl.pair_shift.len() == np)
            && e.pair_eff.len() == np
            && nl.history.len() == np
            && nl.pair_i.len() == np
            && nl.offsets.len() == n + 1
            && nl.offsets[n] as usize == np
            && nl.j_offsets.len() == n + 1
            && nl.j_offsets[n] as usize == np
            && nl.j_pairs.len() == np
            && e.wall_candidates.len() == n
            && e.split.is_for(nl, n, rayon::current_num_threads())
            && (!e.split.any_deferred() || {
                let [ki, kj] = e.split.kept_len();
                e.kept_i.len() >= ki && e.kept_j.len() >= kj
            });
        StepArrays {
            pairs_ok,
            nw,
            force: SharedMut(p.force.as_mut_ptr()),
            torque: SharedMut(p.torque.as_mut_ptr()),
            velocity: SharedMut(p.velocity.as_mut_ptr()),
            spin: SharedMut(p.spin.as_mut_ptr()),
            velocity_predicted: SharedMut(p.velocity_predicted.as_mut_ptr()),
            spin_predicted: SharedMut(p.spin_predicted.as_mut_ptr()),
            position: SharedMut(p.position.as_mut_ptr()),
            packed: SharedMut(e.packed.as_mut_ptr()),
            place: SharedMut(e.place.as_mut_ptr()),
            wall_history: SharedMut(state.wall_history.as_mut_ptr()),
            kept_i: SharedMut(e.kept_i.as_mut_ptr()),
            kept_j: SharedMut(e.kept_j.as_mut_ptr()),
            overlaps: SharedMut(state.pair_overlap.as_mut_ptr()),
            springs: SharedMut(nl.history.as_mut_ptr()),
            pair_eff: SharedMut(e.pair_eff.as_mut_ptr()),
            near_ok: e.near.fits(np, rayon::current_num_threads()),
            near_k: SharedMut(e.near.k.as_mut_ptr()),
            near_i: SharedMut(e.near.i.as_mut_ptr()),
            near_j: SharedMut(e.near.j.as_mut_ptr()),
            near_len: SharedMut(e.near.len.as_mut_ptr()),
        }
    }
}

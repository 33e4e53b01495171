//! The step engine's per-particle records: the packed kernel inputs and running sums each
//! particle has inside a region, and the shares kept for the particles summed after the
//! barrier. Their layout is part of the kernels' contract (`pair_gather`, `pair_scatter`).

use super::pair_gather;
use crate::dem::Vec3;

/// One side's share of a contact, kept for a deferred particle (see `split`): i's share is
/// +`force` and its torque, j's is −`force` and its torque. One line each, so that a deferred
/// particle's shares are read as two short streams (`finish_deferred`).
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(64))]
pub(super) struct Share {
    pub(super) force: Vec3,
    pub(super) torque: Vec3,
    /// The sweep that wrote it (`StepEngine::sweeps`): taken only in that sweep's step, so a
    /// pair that no longer touches leaves nothing to clear (0: never written).
    pub(super) stamp: u64,
}

/// A particle's running force and torque sums inside a region, side by side (48 bytes): as
/// two separately allocated arrays (`Particles::force`, `torque`), torque[j] can sit a
/// multiple of 4096 bytes past force[j], and loading the one after storing the other in a
/// partner's share can then wait on a false dependency (4K aliasing). `sync_particles` copies
/// them out.
#[derive(Clone, Copy, Debug, Default)]
#[repr(C)]
pub(super) struct Sums {
    pub(super) f: Vec3,
    pub(super) t: Vec3,
}

/// The per-particle inputs of the pair kernel, packed (refreshed each step) so that a partner
/// costs one cache line per record instead of one per array, and split in two: the contact
/// test of every list pair reads only `Place` (`pair_test`, half a line), the contacts found read `Kin`
/// (one line). A whole record would be 96 bytes, of which the test needs a third.
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(64))]
pub(super) struct Kin {
    pub(super) v: Vec3,
    pub(super) m: f64,
    pub(super) w: Vec3,
    pub(super) inv_inertia: f64,
}

/// A particle's `Kin` and `Sums` in one 128-byte-aligned record, the two lines side by side: a
/// partner's kernel inputs (read when a batch is flushed) and its sum (which then takes its
/// share) are one pair of lines, which the cache's adjacent-line prefetch brings in together
/// after the contact test's prefetch of the first.
#[derive(Clone, Copy, Debug, Default)]
#[repr(C, align(128))]
pub(super) struct PackedParticle {
    pub(super) kin: Kin,
    pub(super) sums: Sums,
    /// 1/m, beside the sums it scales (one stream fewer than `Particles::inv_mass`; set by
    /// `pack` and by the region's first half-step, constant for the particle's life).
    pub(super) inv_mass: f64,
    /// The particle's largest wall overlap δ since the record was made (a running maximum;
    /// over its diameter, folded into `DemState::largest_overlap` after each region). It shares
    /// the line of the sums, which `pair_scatter` adds a share to whole: +0.0 to this slot and
    /// to `inv_mass`, which leaves both as they are.
    pub(super) wall_peak: f64,
}

const _: () = assert!(std::mem::size_of::<PackedParticle>() == 128 && std::mem::size_of::<Kin>() == 64);
// What `pair_gather` reads of a record: its size, and where v and ω sit in it.
const _: () = assert!(
    std::mem::size_of::<PackedParticle>() == 8 << pair_gather::RECORD_SHIFT
        && std::mem::offset_of!(PackedParticle, kin) == 0
        && std::mem::offset_of!(Kin, v) == 8 * pair_gather::V
        && std::mem::offset_of!(Kin, w) == 8 * pair_gather::W
);
// What `pair_scatter` adds to: the sums at f64 offset `SUMS`, force then torque, in the
// record's second line, whose other two slots stay as they are under +0.0.
pub(super) const SUMS: usize = 8;
const _: () = assert!(
    std::mem::offset_of!(PackedParticle, sums) == 8 * SUMS
        && std::mem::offset_of!(Sums, f) == 0
        && std::mem::offset_of!(Sums, t) == 24
        && std::mem::offset_of!(PackedParticle, inv_mass) == 8 * (SUMS + 6)
        && std::mem::offset_of!(PackedParticle, wall_peak) == 8 * (SUMS + 7)
);

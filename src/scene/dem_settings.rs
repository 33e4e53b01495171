//! `[dem]`: contact-model options.

use super::ctx::Ctx;
use super::model::{DampingModel, DemSettings, Material, PairProps};
use super::raw::{RawDamping, RawDem};
use super::validate::{positive, Res};

/// Default Verlet skin as a fraction of the largest diameter.
pub const DEFAULT_SKIN_FRACTION: f64 = 0.2;
pub const DEFAULT_MAX_OVERLAP: f64 = 0.1;

pub fn build_dem(
    ctx: &Ctx,
    raw: &RawDem,
    largest_diameter: f64,
    materials: &[Material],
    pairs: &[PairProps],
) -> Res<DemSettings> {
    let damping = match raw.damping {
        None | Some(RawDamping::Exact) => DampingModel::Exact,
        Some(RawDamping::Liggghts) => DampingModel::Liggghts,
    };
    let skin = match raw.skin {
        Some(s) => positive(
            ctx,
            "dem.skin",
            s,
            "the Verlet skin in m, typically 0.1-0.5 × the diameter",
        )?,
        None => DEFAULT_SKIN_FRACTION * largest_diameter,
    };
    let max_overlap_fraction = match raw.max_overlap {
        Some(f) => {
            positive(
                ctx,
                "dem.max_overlap",
                f,
                "a fraction of the smaller diameter, e.g. 0.1",
            )?;
            if f >= 1.0 {
                return Err(ctx
                    .err(
                        "dem.max_overlap",
                        "must be below 1 (it is a fraction of the smaller diameter, not a length)",
                    )
                    .hint("0.1 stops the run when two spheres overlap by 10 % of a diameter"));
            }
            f
        }
        None => DEFAULT_MAX_OVERLAP,
    };
    let rolling_resistance =
        materials.iter().any(|m| m.rolling_friction > 0.0) || pairs.iter().any(|p| p.rolling_friction > 0.0);
    Ok(DemSettings {
        damping,
        skin,
        max_overlap_fraction,
        rolling_resistance,
        sort_interval: raw
            .sort_interval
            .unwrap_or(crate::dem::spatial_order::DEFAULT_SORT_INTERVAL),
    })
}

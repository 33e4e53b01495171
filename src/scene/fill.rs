//! `[[particles.fill]]`: random sequential addition (RSA) of non-overlapping spheres in a box.
//!
//! All species of one entry are drawn first (diameters in species order), then put in one
//! seeded shuffled order so the species are mixed through the region. If the sizes of the entry
//! span more than `WIDE_RATIO` (largest/smallest), the shuffled order is then stably sorted by
//! decreasing diameter: big spheres placed late find no holes, small ones always do. Each sphere
//! tries up to `MAX_TRIES` uniform random centres that keep it ≥ r inside the region, the domain
//! box and every extra wall, and clear of every sphere already placed (by any source).

use super::ctx::Ctx;
use super::diameter;
use super::domain::Domain;
use super::grid::Grid;
use super::materials::material_index;
use super::model::{Material, ParticleSet, Vec3};
use super::origin::{Origin, Origins};
use super::raw::{DiameterSpec, RawFill};
use super::seeds;
use super::validate::{num, opt_vec3, vec3, Res};
use std::f64::consts::PI;

/// Random centres tried per sphere before the fill is declared too dense.
pub const MAX_TRIES: usize = 20_000;
/// Size ratio above which placement goes largest first.
pub const WIDE_RATIO: f64 = 1.2;
/// Solid fraction random sequential addition of equal spheres reaches (jamming limit ≈ 0.38;
/// in practice placement slows down sharply above ~0.3).
const RSA_FRACTION: f64 = 0.3;

pub struct Species {
    pub material: u16,
    pub count: u64,
    pub diameter: DiameterSpec,
    pub velocity: Vec3,
}

/// A fill entry after validation, not yet placed.
pub struct Fill {
    pub entry: usize,
    /// The region intersected with the domain box.
    pub lo: Vec3,
    pub hi: Vec3,
    pub seed: u64,
    pub species: Vec<Species>,
}

impl Fill {
    pub fn count(&self) -> u64 {
        self.species.iter().map(|s| s.count).fold(0, u64::saturating_add)
    }

    pub fn max_diameter(&self) -> f64 {
        self.species
            .iter()
            .map(|s| diameter::bounds(&s.diameter).1)
            .fold(0.0, f64::max)
    }
}

pub fn validate(
    ctx: &Ctx,
    entry: usize,
    raw: &RawFill,
    global_seed: u64,
    materials: &[Material],
    domain: &Domain,
) -> Res<Fill> {
    let k = |field: &str| format!("particles.fill[{entry}].{field}");
    let rmin = vec3(ctx, &k("region_min"), raw.region_min)?;
    let rmax = vec3(ctx, &k("region_max"), raw.region_max)?;
    for axis in 0..3 {
        if rmin[axis] >= rmax[axis] {
            return Err(ctx
                .err(
                    &k(&format!("region_max[{axis}]")),
                    format!(
                        "region_max must be greater than region_min along {} ({} m)",
                        ["x", "y", "z"][axis],
                        rmin[axis]
                    ),
                )
                .hint("region_min and region_max are the opposite corners of the fill box, in m"));
        }
    }
    let lo = rmin.sup(&domain.min);
    let hi = rmax.inf(&domain.max);
    if (0..3).any(|a| lo[a] >= hi[a]) {
        return Err(ctx
            .err(&k("region_min"), "the fill region does not overlap the domain box")
            .hint(format!(
                "place it inside domain.min..domain.max = {:?}..{:?}",
                domain.min.as_slice(),
                domain.max.as_slice()
            )));
    }
    if raw.species.is_empty() {
        return Err(ctx
            .err(&k("species"), "the fill has no species")
            .hint("add [[particles.fill.species]] with material, count and diameter"));
    }
    let mut species = Vec::with_capacity(raw.species.len());
    for (j, s) in raw.species.iter().enumerate() {
        let ks = |field: &str| format!("particles.fill[{entry}].species[{j}].{field}");
        let material = material_index(ctx, materials, &ks("material"), &s.material)? as u16;
        diameter::validate(ctx, &ks("diameter"), &s.diameter, domain.smallest_side())?;
        let (_, dmax) = diameter::bounds(&s.diameter);
        if (0..3).any(|a| hi[a] - lo[a] < dmax) {
            return Err(ctx
                .err(
                    &ks("diameter"),
                    "the fill region (inside the domain) is thinner than the diameter",
                )
                .hint("enlarge region_min..region_max or use smaller particles"));
        }
        let velocity = opt_vec3(ctx, &ks("velocity"), s.velocity)?;
        species.push(Species {
            material,
            count: s.count,
            diameter: s.diameter.clone(),
            velocity,
        });
    }
    let seed = raw
        .seed
        .unwrap_or_else(|| seeds::derive(global_seed, seeds::FILL_STREAM, entry));
    Ok(Fill {
        entry,
        lo,
        hi,
        seed,
        species,
    })
}

/// One sphere waiting to be placed.
struct Pending {
    species: usize,
    diameter: f64,
}

pub fn place(
    ctx: &Ctx,
    fill: &Fill,
    domain: &Domain,
    out: &mut ParticleSet,
    origins: &mut Origins,
    grid: &mut Grid,
) -> Res<()> {
    let mut rng = seeds::rng(fill.seed);
    let mut pending = Vec::with_capacity(fill.count() as usize);
    for (j, s) in fill.species.iter().enumerate() {
        for _ in 0..s.count {
            let Some(d) = diameter::sample(&s.diameter, &mut rng) else {
                return Err(ctx
                    .err(
                        &format!("particles.fill[{}].species[{j}].diameter", fill.entry),
                        "could not draw a diameter inside [min, max]",
                    )
                    .hint("widen [min, max]"));
            };
            pending.push(Pending {
                species: j,
                diameter: d,
            });
        }
    }
    seeds::shuffle(&mut rng, &mut pending);
    let (dmin, dmax) = pending.iter().fold((f64::INFINITY, 0.0f64), |(a, b), p| {
        (a.min(p.diameter), b.max(p.diameter))
    });
    if dmax > WIDE_RATIO * dmin {
        pending.sort_by(|a, b| b.diameter.total_cmp(&a.diameter));
    }
    let extra_walls = &domain.walls[domain.first_extra..];
    for (placed, p) in pending.iter().enumerate() {
        let r = 0.5 * p.diameter;
        let lo = fill.lo.add_scalar(r);
        let span = (fill.hi.add_scalar(-r) - lo).sup(&Vec3::zeros());
        let found = random_free_centre(
            &mut rng,
            lo,
            span,
            MAX_TRIES,
            |x| extra_walls.iter().any(|w| (x - w.point).dot(&w.normal) < r),
            |x| {
                grid.any_near(x, |i| {
                    let reach = r + 0.5 * out.diameter[i];
                    (out.position[i] - x).norm_squared() < reach * reach
                })
            },
        );
        let Some(x) = found else {
            return Err(too_dense(ctx, fill, placed, p));
        };
        let s = &fill.species[p.species];
        grid.insert(out.len(), &x);
        out.push(x, s.velocity, Vec3::zeros(), p.diameter, s.material);
        origins.of.push(Origin::Fill {
            entry: fill.entry,
            species: p.species,
        });
    }
    Ok(())
}

/// Random sequential addition's draw: up to `tries` uniform centres in `lo .. lo + span`
/// (three explicit draws each, x then y then z), the first that no wall `blocked` and no sphere
/// `hit`s; None if every try failed. Fills and insertions place their spheres with it.
pub(super) fn random_free_centre(
    rng: &mut rand_pcg::Pcg64,
    lo: Vec3,
    span: Vec3,
    tries: usize,
    blocked: impl Fn(&Vec3) -> bool,
    hit: impl Fn(&Vec3) -> bool,
) -> Option<Vec3> {
    for _ in 0..tries {
        let u = Vec3::new(seeds::unit(rng), seeds::unit(rng), seeds::unit(rng));
        let x = lo + span.component_mul(&u);
        if !blocked(&x) && !hit(&x) {
            return Some(x);
        }
    }
    None
}

fn too_dense(ctx: &Ctx, fill: &Fill, placed: usize, next: &Pending) -> super::error::CaseError {
    let region = fill.hi - fill.lo;
    let asked = fill
        .species
        .iter()
        .map(|s| {
            let (a, b) = diameter::bounds(&s.diameter);
            let d = 0.5 * (a + b);
            s.count as f64 * PI * d * d * d / 6.0
        })
        .sum::<f64>()
        / (region.x * region.y * region.z);
    ctx.err(
        &format!("particles.fill[{}]", fill.entry),
        format!(
            "placed {placed} of {} particles, then found no free spot for the next one (species[{}], d = {} m) in {MAX_TRIES} random tries; \
             the entry asks for a solid fraction of {:.2} of its region, random sequential addition reaches only about {RSA_FRACTION}",
            fill.count(),
            next.species,
            num(next.diameter),
            asked
        ),
    )
    .hint("use a larger region (region_min, region_max) or fewer particles (count)")
}

//! `[[particles.insert]]`: the validation of a source of particles added during the run (the
//! placement itself is the run's, `crate::insertion`).
//!
//! A source needs a rate or a count: with a count alone the rate spreads it evenly over
//! `start..end`; with both, the rate runs until the count is reached; with a rate alone it runs
//! until `end`. `end` defaults to the run's end.

use super::ctx::Ctx;
use super::diameter;
use super::domain::Domain;
use super::materials::material_index;
use super::model::{InsertSource, Material, Vec3};
use super::raw::RawInsert;
use super::seeds;
use super::validate::{num, opt_vec3, vec3, Res};

pub fn validate(
    ctx: &Ctx,
    entry: usize,
    raw: &RawInsert,
    global_seed: u64,
    materials: &[Material],
    domain: &Domain,
    run_end: f64,
) -> Res<InsertSource> {
    let k = |field: &str| format!("particles.insert[{entry}].{field}");
    let material = material_index(ctx, materials, &k("material"), &raw.material)? as u16;
    let rmin = vec3(ctx, &k("region_min"), raw.region_min)?;
    let rmax = vec3(ctx, &k("region_max"), raw.region_max)?;
    let lo = rmin.sup(&domain.min);
    let hi = rmax.inf(&domain.max);
    if (0..3).any(|a| lo[a] >= hi[a]) {
        return Err(ctx
            .err(
                &k("region_min"),
                "the insertion region is empty or does not overlap the domain box",
            )
            .hint(format!(
                "region_min and region_max are opposite corners, inside domain.min..domain.max = {:?}..{:?}",
                domain.min.as_slice(),
                domain.max.as_slice()
            )));
    }
    diameter::validate(ctx, &k("diameter"), &raw.diameter, domain.smallest_side())?;
    let (_, dmax) = diameter::bounds(&raw.diameter);
    if (0..3).any(|a| hi[a] - lo[a] < dmax) {
        return Err(ctx
            .err(
                &k("diameter"),
                "the insertion region (inside the domain) is thinner than the largest diameter",
            )
            .hint("enlarge region_min..region_max or use smaller particles"));
    }
    let start = raw.start.unwrap_or(0.0);
    if !(start.is_finite() && start >= 0.0) {
        return Err(ctx
            .err(&k("start"), format!("start must be a time ≥ 0 s, got {}", num(start)))
            .hint("the time the insertion begins, s"));
    }
    let end = raw.end.unwrap_or(run_end);
    if !(end.is_finite() && end > start) {
        return Err(ctx
            .err(
                &k("end"),
                format!("end ({} s) must come after start ({} s)", num(end), num(start)),
            )
            .hint("leave end out to insert until the run's end, [time] end"));
    }
    let rate = match (raw.rate, raw.count) {
        (None, None) => {
            return Err(ctx
                .err(&k("rate"), "an insertion needs a rate or a count")
                .hint("rate = particles per second, or count = how many in all (spread over start..end)"))
        }
        (Some(r), _) if !(r.is_finite() && r > 0.0) => {
            return Err(ctx
                .err(
                    &k("rate"),
                    format!("rate must be a positive number of particles per second, got {}", num(r)),
                )
                .hint("e.g. rate = 2000.0"))
        }
        (Some(r), _) => r,
        (None, Some(0)) => {
            return Err(ctx
                .err(&k("count"), "count must be at least 1")
                .hint("remove the entry to insert nothing"))
        }
        (None, Some(c)) => c as f64 / (end - start),
    };
    let velocity = opt_vec3(ctx, &k("velocity"), raw.velocity)?;
    let seed = raw
        .seed
        .unwrap_or_else(|| seeds::derive(global_seed, seeds::INSERT_STREAM, entry));
    Ok(InsertSource {
        entry,
        material,
        diameter: raw.diameter.clone(),
        lo,
        hi,
        rate,
        count: raw.count,
        start,
        end,
        velocity: Vec3::new(velocity.x, velocity.y, velocity.z),
        seed,
    })
}

/// The smallest and largest diameter a source can insert.
pub fn diameter_bounds(source: &InsertSource) -> (f64, f64) {
    diameter::bounds(&source.diameter)
}

/// Random centres tried per particle at one insertion before the region counts as full (the
/// particles still due are tried again at the next one).
pub const MAX_TRIES: usize = 1000;

/// What one insertion can see: the particles now in the box, the extra walls, the box and its
/// periodic axes.
pub struct Surroundings<'a> {
    pub position: &'a [Vec3],
    pub radius: &'a [f64],
    /// (point, normal into the box) of each wall that is not a box face.
    pub walls: &'a [(Vec3, Vec3)],
    pub periodic: [bool; 3],
}

/// Up to `due` new particles of `source` (centre, diameter), each clear of every particle in
/// `around`, of the ones placed before it, of the region's faces and of the walls; fewer when
/// the region has no room. The draws are seeded by the source's seed and `step`, so a restarted
/// run places the same particles. On a periodic axis new centres keep a diameter of the largest
/// particle more from the faces: particles' images across the face are not searched.
pub fn place(source: &InsertSource, step: u64, due: u64, around: &Surroundings) -> Vec<(Vec3, f64)> {
    let mut rng = seeds::rng(seeds::derive(source.seed, seeds::INSERT_STREAM, step as usize));
    let (_, dmax) = diameter_bounds(source);
    let r_around = around.radius.iter().copied().fold(0.0, f64::max);
    let reach = 0.5 * dmax + r_around.max(0.5 * dmax);
    let (glo, ghi) = (source.lo.add_scalar(-reach), source.hi.add_scalar(reach));
    let inside = |x: &Vec3| (0..3).all(|a| x[a] >= glo[a] && x[a] <= ghi[a]);
    let near: Vec<usize> = (0..around.position.len())
        .filter(|&i| inside(&around.position[i]))
        .collect();
    let mut grid = super::grid::Grid::new(glo, ghi, 2.0 * reach, near.len() + due as usize);
    let mut centres: Vec<Vec3> = Vec::with_capacity(near.len() + due as usize);
    let mut radii: Vec<f64> = Vec::with_capacity(centres.capacity());
    for &i in &near {
        grid.insert(centres.len(), &around.position[i]);
        centres.push(around.position[i]);
        radii.push(around.radius[i]);
    }
    let mut out = Vec::new();
    for _ in 0..due {
        let Some(d) = diameter::sample(&source.diameter, &mut rng) else {
            break;
        };
        let r = 0.5 * d;
        let margin = |a: usize| {
            if around.periodic[a] {
                r + 2.0 * r_around.max(r)
            } else {
                r
            }
        };
        let lo = Vec3::new(
            source.lo.x + margin(0),
            source.lo.y + margin(1),
            source.lo.z + margin(2),
        );
        let hi = Vec3::new(
            source.hi.x - margin(0),
            source.hi.y - margin(1),
            source.hi.z - margin(2),
        );
        if (0..3).any(|a| hi[a] < lo[a]) {
            break;
        }
        let found = super::fill::random_free_centre(
            &mut rng,
            lo,
            hi - lo,
            MAX_TRIES,
            |x| around.walls.iter().any(|(p, n)| (x - p).dot(n) < r),
            |x| {
                grid.any_near(x, |j| {
                    let touch = r + radii[j];
                    (centres[j] - x).norm_squared() < touch * touch
                })
            },
        );
        let Some(x) = found else {
            break;
        };
        grid.insert(centres.len(), &x);
        centres.push(x);
        radii.push(r);
        out.push((x, d));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::raw::DiameterSpec;

    fn source(rate: f64, count: Option<u64>) -> InsertSource {
        InsertSource {
            entry: 0,
            material: 0,
            diameter: DiameterSpec::Fixed(1e-3),
            lo: Vec3::zeros(),
            hi: Vec3::new(5e-3, 5e-3, 5e-3),
            rate,
            count,
            start: 0.1,
            end: 0.6,
            velocity: Vec3::zeros(),
            seed: 7,
        }
    }

    #[test]
    fn the_count_due_follows_the_rate_inside_the_window_and_stops_at_the_count() {
        let s = source(200.0, None);
        assert_eq!(s.due_by(0.05), 0);
        assert_eq!(s.due_by(0.1), 0);
        assert_eq!(s.due_by(0.2), 20);
        assert_eq!(s.due_by(0.6), 100);
        assert_eq!(s.due_by(9.0), 100);
        let capped = source(200.0, Some(30));
        assert_eq!(capped.due_by(0.5), 30);
        // A count alone: count / (end − start) per second, all of it by the end.
        let spread = source(7.0 / 0.5, Some(7));
        assert_eq!(spread.due_by(0.6), 7);
    }

    #[test]
    fn placed_particles_are_clear_of_each_other_the_region_and_the_walls_and_repeat_by_seed() {
        let s = source(1e6, None);
        let old = [Vec3::new(2.5e-3, 2.5e-3, 2.5e-3)];
        let walls = [(Vec3::new(0.0, 0.0, 1e-3), Vec3::new(0.0, 0.0, 1.0))];
        let around = Surroundings {
            position: &old,
            radius: &[1e-3],
            walls: &walls,
            periodic: [false; 3],
        };
        let a = place(&s, 42, 400, &around);
        // A 5 mm cube above a wall at 1 mm holds far fewer than 400 spheres of 1 mm by random
        // addition: the insertion stops short, and says so by returning fewer.
        assert!(a.len() > 10 && a.len() < 400, "{}", a.len());
        for (k, (x, d)) in a.iter().enumerate() {
            let r = 0.5 * d;
            assert!((0..3).all(|i| x[i] >= r - 1e-15 && x[i] <= 5e-3 - r + 1e-15), "{x:?}");
            assert!(x.z - 1e-3 >= r, "{x:?} crosses the wall");
            assert!((x - old[0]).norm() >= r + 1e-3, "{x:?} overlaps the old particle");
            for (y, e) in &a[..k] {
                assert!((x - y).norm() >= r + 0.5 * e - 1e-15, "{x:?} overlaps {y:?}");
            }
        }
        assert_eq!(a, place(&s, 42, 400, &around));
        assert_ne!(a, place(&s, 43, 400, &around));
    }
}

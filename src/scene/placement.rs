//! Checks of the particles given explicitly (list, file, lattice): inside the domain, and not
//! overlapping each other. Fill particles are placed valid by construction.

use super::ctx::Ctx;
use super::domain::Domain;
use super::grid::Grid;
use super::model::ParticleSet;
use super::origin::Origins;
use super::validate::{num, pos, Res};

/// An initial overlap above this fraction of the smaller diameter is an error; the Hertz force
/// of a 1 % overlap is already as large as that of a fast impact.
pub const OVERLAP_ERROR_FRACTION: f64 = 0.01;
/// Overlaps below this fraction of the smaller diameter are round-off (touching lattices).
const OVERLAP_IGNORE_FRACTION: f64 = 1e-9;

/// Every sphere lies wholly inside the box and on the inner side of every extra wall.
pub fn check_inside(ctx: &Ctx, domain: &Domain, particles: &ParticleSet, origins: &Origins) -> Res<()> {
    const AXES: [&str; 3] = ["x", "y", "z"];
    for i in 0..particles.len() {
        let p = particles.position[i];
        let d = particles.diameter[i];
        let r = 0.5 * d;
        let tol = OVERLAP_IGNORE_FRACTION * d;
        let what = || {
            format!(
                "particle {i} ({}) at {} with d = {} m",
                origins.describe(i),
                pos(&p),
                num(d)
            )
        };
        for a in 0..3 {
            let below = domain.min[a] - (p[a] - r);
            let above = (p[a] + r) - domain.max[a];
            if below > tol || above > tol {
                let (face, bound, by) = if below > tol {
                    ("-", domain.min[a], below)
                } else {
                    ("+", domain.max[a], above)
                };
                return Err(origins
                    .error(
                        ctx,
                        i,
                        format!(
                            "{} reaches {} m beyond the {}{} side of the domain box ({} = {} m)",
                            what(),
                            num(by),
                            AXES[a],
                            face,
                            AXES[a],
                            num(bound)
                        ),
                    )
                    .hint(format!(
                        "keep every centre at least d/2 inside domain.min..domain.max (here {} <= {} <= {})",
                        num(domain.min[a] + r),
                        AXES[a],
                        num(domain.max[a] - r)
                    )));
            }
        }
        for (w, key) in domain.walls.iter().zip(&domain.wall_keys).skip(domain.first_extra) {
            let s = (p - w.point).dot(&w.normal);
            if s < r - tol {
                let how = if s < 0.0 {
                    format!("has its centre {} m behind", num(-s))
                } else {
                    format!("cuts {} m into", num(r - s))
                };
                return Err(origins
                    .error(ctx, i, format!("{} {how} the wall {key} (\"{}\")", what(), w.name))
                    .hint("keep every sphere on the side the wall's normal points to, its centre at least d/2 from the plane"));
            }
        }
    }
    Ok(())
}

/// Overlaps between all particles in `particles`: an error above 1 % of the smaller diameter,
/// otherwise a summary warning. Inserts every particle into `grid`.
pub fn check_overlaps(ctx: &Ctx, particles: &ParticleSet, origins: &Origins, grid: &mut Grid) -> Res<Option<String>> {
    let mut slight = 0usize;
    let mut worst: Option<(usize, usize, f64)> = None;
    for i in 0..particles.len() {
        let x = particles.position[i];
        let di = particles.diameter[i];
        let mut error = None;
        grid.any_near(&x, |j| {
            let dj = particles.diameter[j];
            let dist = (particles.position[j] - x).norm();
            let overlap = 0.5 * (di + dj) - dist;
            let smaller = di.min(dj);
            if overlap > OVERLAP_ERROR_FRACTION * smaller {
                error = Some((j, overlap, dist));
                return true;
            }
            if overlap > OVERLAP_IGNORE_FRACTION * smaller {
                slight += 1;
                if worst.is_none_or(|(_, _, f)| overlap / smaller > f) {
                    worst = Some((j, i, overlap / smaller));
                }
            }
            false
        });
        if let Some((j, overlap, dist)) = error {
            let smaller = di.min(particles.diameter[j]);
            return Err(origins
                .error(
                    ctx,
                    i,
                    format!(
                        "particle {i} ({}) at {} overlaps particle {j} ({}) at {} by {} m = {:.1} % of the smaller diameter (centres {} m apart, d = {} and {} m)",
                        origins.describe(i),
                        pos(&x),
                        origins.describe(j),
                        pos(&particles.position[j]),
                        num(overlap),
                        100.0 * overlap / smaller,
                        num(dist),
                        num(di),
                        num(particles.diameter[j])
                    ),
                )
                .hint(format!(
                    "initial overlaps above {} % of the smaller diameter start the run with a violent push; move the particles apart (centre distance >= (d1 + d2)/2)",
                    100.0 * OVERLAP_ERROR_FRACTION
                )));
        }
        grid.insert(i, &x);
    }
    Ok(worst.map(|(a, b, f)| {
        format!(
            "{slight} pair(s) of initial particles overlap slightly (largest: particles {a} ({}) and {b} ({}), {:.3} % of the smaller diameter); the contacts push them apart in the first steps",
            origins.describe(a),
            origins.describe(b),
            100.0 * f
        )
    }))
}

//! `[[particles.lattice]]`: a simple-cubic block of equal spheres.
//!
//! Site (i, j, k) is at `origin + (i·ax, j·ay, k·az)`. Sites are numbered with the axis of
//! the most sites slowest (on a tie the later of x, y, z), the other two x before y before
//! z: a block longest along z is numbered x fastest, then y, then z. Why: the DEM sweeps its
//! particles in index order and shares them between threads as index ranges, so the
//! numbering cuts the block into slabs across that axis, the smallest cut (fewest particles
//! whose partners are another thread's, see `dem::step::split`). `random_velocity` adds a seeded
//! uniform ±value per component, drawn in site order.

use super::ctx::Ctx;
use super::domain::Domain;
use super::materials::material_index;
use super::model::{Material, ParticleSet, Vec3};
use super::origin::{Origin, Origins};
use super::raw::RawLattice;
use super::seeds;
use super::validate::{diameter, non_negative, num, opt_vec3, positive, vec3, Res};

#[allow(clippy::too_many_arguments)]
pub fn add_lattice(
    ctx: &Ctx,
    entry: usize,
    raw: &RawLattice,
    global_seed: u64,
    materials: &[Material],
    domain: &Domain,
    out: &mut ParticleSet,
    origins: &mut Origins,
) -> Res<()> {
    let k = |field: &str| format!("particles.lattice[{entry}].{field}");
    let m = material_index(ctx, materials, &k("material"), &raw.material)?;
    let d = diameter(ctx, &k("diameter"), raw.diameter, domain.smallest_side())?;
    let origin = vec3(ctx, &k("origin"), raw.origin)?;
    let mut a = Vec3::zeros();
    for axis in 0..3 {
        // One number is written as `spacing = x`; name the component only when it was a list.
        let key = match ctx.loc.value_text(&k(&format!("spacing[{axis}]"))) {
            Some(_) => k(&format!("spacing[{axis}]")),
            None => k("spacing"),
        };
        a[axis] = positive(
            ctx,
            &key,
            raw.spacing.0[axis],
            "the distance between neighbouring site centres in m, usually a little more than the diameter",
        )?;
    }
    for (axis, &n) in raw.count.iter().enumerate() {
        if n == 0 {
            return Err(ctx
                .err(&k(&format!("count[{axis}]")), "must be at least 1")
                .hint("count = [nx, ny, nz] sites along x, y, z"));
        }
    }
    let v0 = opt_vec3(ctx, &k("velocity"), raw.velocity)?;
    let rv = match raw.random_velocity {
        Some(x) => non_negative(
            ctx,
            &k("random_velocity"),
            x,
            "the half-width of the uniform random velocity in m/s",
        )?,
        None => 0.0,
    };
    check_bounds(ctx, entry, origin, a, raw.count, d, domain)?;
    let mut rng = seeds::rng(seeds::derive(global_seed, seeds::LATTICE_STREAM, entry));
    let count = raw.count;
    // The slowest axis (of the largest counts the last), then the others in x, y, z order.
    let slow = (0..3).max_by_key(|&axis| (count[axis], axis)).unwrap_or(2);
    let [fast, mid] = match slow {
        0 => [1, 2],
        1 => [0, 2],
        _ => [0, 1],
    };
    for c_slow in 0..count[slow] {
        for c_mid in 0..count[mid] {
            for c_fast in 0..count[fast] {
                let mut site = [0u64; 3];
                (site[slow], site[mid], site[fast]) = (c_slow, c_mid, c_fast);
                let [ix, jy, kz] = site;
                let x = origin + Vec3::new(ix as f64 * a.x, jy as f64 * a.y, kz as f64 * a.z);
                let v = if rv > 0.0 {
                    let r = Vec3::new(
                        seeds::signed_unit(&mut rng),
                        seeds::signed_unit(&mut rng),
                        seeds::signed_unit(&mut rng),
                    );
                    v0 + r * rv
                } else {
                    v0
                };
                out.push(x, v, Vec3::zeros(), d, m as u16);
                origins.of.push(Origin::Lattice {
                    entry,
                    site: [ix, jy, kz],
                });
            }
        }
    }
    Ok(())
}

/// The lattice's corner sites must lie inside the box: checked before generating, so that a
/// lattice of millions of sites that pokes out of the box fails at once.
fn check_bounds(ctx: &Ctx, entry: usize, origin: Vec3, a: Vec3, count: [u64; 3], d: f64, domain: &Domain) -> Res<()> {
    let (min, max) = (domain.min, domain.max);
    const AXES: [&str; 3] = ["x", "y", "z"];
    let r = 0.5 * d;
    let tol = 1e-9 * d;
    for axis in 0..3 {
        let first = origin[axis];
        let last = origin[axis] + (count[axis] - 1) as f64 * a[axis];
        let (face, bound) = if first - r < min[axis] - tol {
            ("-", min[axis])
        } else if last + r > max[axis] + tol {
            ("+", max[axis])
        } else {
            continue;
        };
        return Err(ctx
            .err(
                &format!("particles.lattice[{entry}]"),
                format!(
                    "the sites along {} run from {} to {} m, so the spheres (d = {} m) reach beyond the {}{} side of the domain box ({} = {} m)",
                    AXES[axis],
                    num(first),
                    num(last),
                    num(d),
                    AXES[axis],
                    face,
                    AXES[axis],
                    num(bound),
                ),
            )
            .hint("move origin, or reduce spacing or count; site centres must stay d/2 inside the box"));
    }
    Ok(())
}

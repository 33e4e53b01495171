//! The domain box, its walls, and the extra plane walls.
//!
//! Box walls become ordinary `Wall`s (named "x-", "x+", ...) ahead of the extra walls, so the DEM
//! handles one kind of wall. The box itself always bounds the initial particles, walls or not.

use super::ctx::Ctx;
use super::materials::{defined, material_index};
use super::model::{Material, ParticleFace, Vec3, Wall};
use super::raw::{BoxFace, RawDomain, RawWall};
use super::validate::{num, vec3, Res};

/// Gravity above this (m/s²) is almost surely a unit slip (100 g is already a centrifuge).
const GRAVITY_LIMIT: f64 = 1000.0;

pub struct Domain {
    pub min: Vec3,
    pub max: Vec3,
    pub gravity: Vec3,
    /// Box walls first, then `[[walls]]` in file order.
    pub walls: Vec<Wall>,
    /// Index of the first `[[walls]]` entry in `walls` (= the number of box walls).
    pub first_extra: usize,
    /// The key each wall came from (`domain.box_walls[2]` or `walls[0]`), for messages.
    pub wall_keys: Vec<String>,
}

impl Domain {
    pub fn size(&self) -> Vec3 {
        self.max - self.min
    }

    pub fn smallest_side(&self) -> f64 {
        self.size().min()
    }
}

/// `particle_faces` (from `[faces]`) decides which box faces are walls: those the particles see
/// as walls, in the order of `domain.box_walls` (or x-, x+, y-, y+, z-, z+).
pub fn build_domain(
    ctx: &Ctx,
    raw: &RawDomain,
    extra: &[RawWall],
    materials: &[Material],
    particle_faces: &[[ParticleFace; 2]; 3],
) -> Res<Domain> {
    let min = vec3(ctx, "domain.min", raw.min)?;
    let max = vec3(ctx, "domain.max", raw.max)?;
    for axis in 0..3 {
        if min[axis] >= max[axis] {
            let name = ["x", "y", "z"][axis];
            return Err(ctx
                .err(
                    &format!("domain.max[{axis}]"),
                    format!(
                        "domain.max must be greater than domain.min along {name} (min {} m)",
                        min[axis]
                    ),
                )
                .hint("min and max are the opposite corners of the box, in m"));
        }
    }
    let gravity = match raw.gravity {
        Some(g) => vec3(ctx, "domain.gravity", g)?,
        None => Vec3::new(0.0, 0.0, -9.81),
    };
    if gravity.norm() > GRAVITY_LIMIT {
        return Err(ctx
            .err(
                "domain.gravity",
                format!(
                    "the gravity magnitude {} m/s2 is above {GRAVITY_LIMIT}",
                    num(gravity.norm())
                ),
            )
            .hint("gravity is in m/s2: [0.0, 0.0, -9.81]"));
    }
    let listed = raw.box_walls.clone().unwrap_or_else(|| BoxFace::ALL.to_vec());
    let is_wall = |f: &BoxFace| {
        let (axis, upper) = f.axis();
        particle_faces[axis][upper as usize] == ParticleFace::Wall
    };
    let any_wall = listed.iter().any(is_wall);
    let mut walls = Vec::new();
    let mut wall_keys = Vec::new();
    // A wall_material given for an open box is unused, but a misspelt name is still reported.
    if let (false, Some(name)) = (any_wall, &raw.wall_material) {
        material_index(ctx, materials, "domain.wall_material", name)?;
    }
    if any_wall {
        let Some(name) = &raw.wall_material else {
            return Err(ctx
                .err(
                    "domain.wall_material",
                    "is required when some box face is a particle wall (by default all six are)",
                )
                .hint(format!(
                    "the box walls need a material: add wall_material = one of {}, or box_walls = [] for an open box",
                    defined(materials)
                )));
        };
        let material = material_index(ctx, materials, "domain.wall_material", name)?;
        for (i, &face) in listed.iter().enumerate() {
            if listed[..i].contains(&face) {
                return Err(ctx
                    .err(
                        &format!("domain.box_walls[{i}]"),
                        format!("the face \"{}\" is listed twice", face.name()),
                    )
                    .hint("list each of \"x-\", \"x+\", \"y-\", \"y+\", \"z-\", \"z+\" at most once"));
            }
            if !is_wall(&face) {
                continue;
            }
            let (axis, upper) = face.axis();
            let mut normal = Vec3::zeros();
            normal[axis] = if upper { -1.0 } else { 1.0 };
            let point = if upper { max } else { min };
            walls.push(Wall {
                name: face.name().to_string(),
                point,
                normal,
                material,
            });
            wall_keys.push(format!("domain.box_walls[{i}]"));
        }
    }
    let first_extra = walls.len();
    for (i, w) in extra.iter().enumerate() {
        let key = format!("walls[{i}]");
        let point = vec3(ctx, &format!("{key}.point"), w.point)?;
        let normal = vec3(ctx, &format!("{key}.normal"), w.normal)?;
        let len = normal.norm();
        if len == 0.0 || !len.is_finite() {
            return Err(ctx
                .err(&format!("{key}.normal"), "the normal is the zero vector")
                .hint("give the direction pointing into the domain, e.g. [0.0, 0.0, 1.0] for a floor; it is normalised on load"));
        }
        let material = material_index(ctx, materials, &format!("{key}.material"), &w.material)?;
        let name = w.name.clone().unwrap_or_else(|| key.clone());
        walls.push(Wall {
            name,
            point,
            normal: normal / len,
            material,
        });
        wall_keys.push(key);
    }
    Ok(Domain {
        min,
        max,
        gravity,
        walls,
        first_extra,
        wall_keys,
    })
}

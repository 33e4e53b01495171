//! `[faces.<face>]`: what the liquid and what the particles see at each box face.
//!
//! The two views are set apart because open systems need them apart: a packed or fluidised
//! bed's bottom is a wall for the particles and an inlet for the liquid (a distributor plate).
//! A face with no table keeps the closed box's meaning: `[fluid] walls` for the liquid, a wall
//! for the particles when `domain.box_walls` lists it (all six by default).

use super::ctx::Ctx;
use super::model::{FluidFace, FluidWall, InletVelocity, ParticleFace, Vec3};
use super::raw::{BoxFace, RawBetween, RawFace, RawFaceFluid, RawFaceParticles, RawFaces};
use super::validate::{finite, num, vec3, Res};

pub struct Faces {
    pub fluid: [[FluidFace; 2]; 3],
    pub particles: [[ParticleFace; 2]; 3],
}

const AXES: [&str; 3] = ["x", "y", "z"];

/// The face's key under `[faces]`: x_min … z_max.
fn face_name(axis: usize, upper: bool) -> String {
    format!("{}_{}", AXES[axis], if upper { "max" } else { "min" })
}

/// The face's name in `domain.box_walls`: x- … z+.
pub fn wall_name(axis: usize, upper: bool) -> String {
    format!("{}{}", AXES[axis], if upper { "+" } else { "-" })
}

/// The faces of a case. `box_walls` is `domain.box_walls` as written (None: all six),
/// `walls` the `[fluid] walls` default, `pressure` the `[fluid] pressure` default of outlets.
pub fn build_faces(
    ctx: &Ctx,
    raw: &RawFaces,
    box_walls: Option<&[BoxFace]>,
    walls: FluidWall,
    pressure: f64,
) -> Res<Faces> {
    let tables = raw.by_axis();
    let closed = match walls {
        FluidWall::NoSlip => FluidFace::NoSlip,
        FluidWall::FreeSlip => FluidFace::FreeSlip,
    };
    let listed = |axis: usize, upper: bool| box_walls.is_none_or(|list| list.iter().any(|f| f.axis() == (axis, upper)));
    let mut fluid: [[FluidFace; 2]; 3] = std::array::from_fn(|_| [closed.clone(), closed.clone()]);
    let mut particles = [[ParticleFace::Wall; 2]; 3];
    for axis in 0..3 {
        let periodic = tables[axis].map(|t| {
            t.is_some_and(|t| {
                t.fluid == Some(RawFaceFluid::Periodic) || t.particles == Some(RawFaceParticles::Periodic)
            })
        });
        if periodic[0] != periodic[1] {
            let (is, other) = if periodic[0] { (0, 1) } else { (1, 0) };
            let (is, other) = (face_name(axis, is == 1), face_name(axis, other == 1));
            return Err(ctx
                .err(
                    &format!("faces.{is}"),
                    format!("the face {is} is periodic but its partner {other} is not"),
                )
                .hint(format!(
                    "a periodic axis has both faces periodic: add [faces.{other}] with fluid = \"periodic\""
                )));
        }
        for side in 0..2 {
            let upper = side == 1;
            let name = face_name(axis, upper);
            let wall = wall_name(axis, upper);
            let key = format!("faces.{name}");
            let in_box_walls = listed(axis, upper);
            let Some(t) = tables[axis][side] else {
                particles[axis][side] = if in_box_walls {
                    ParticleFace::Wall
                } else {
                    ParticleFace::Unbounded
                };
                continue;
            };
            if periodic[side] {
                check_periodic(ctx, &key, t, box_walls.is_some() && in_box_walls)?;
                fluid[axis][side] = FluidFace::Periodic;
                particles[axis][side] = ParticleFace::Periodic;
                continue;
            }
            let kind = t.fluid;
            fluid[axis][side] = match kind {
                None => closed.clone(),
                Some(RawFaceFluid::Wall) => FluidFace::NoSlip,
                Some(RawFaceFluid::Slip) => FluidFace::FreeSlip,
                Some(RawFaceFluid::VelocityInlet) => FluidFace::VelocityInlet(inlet(ctx, &key, t, axis, upper)?),
                Some(RawFaceFluid::PressureOutlet) => FluidFace::PressureOutlet {
                    pressure: finite(ctx, &format!("{key}.pressure"), t.pressure.unwrap_or(pressure))?,
                },
                Some(RawFaceFluid::Periodic) => unreachable!("handled above"),
            };
            not_for(ctx, &key, t, kind)?;
            particles[axis][side] = match t.particles {
                None if in_box_walls => ParticleFace::Wall,
                None => ParticleFace::Unbounded,
                Some(RawFaceParticles::Wall) if !in_box_walls => {
                    return Err(ctx
                        .err(
                            &format!("{key}.particles"),
                            format!("is \"wall\" but domain.box_walls leaves {wall} out"),
                        )
                        .hint(format!(
                            "add \"{wall}\" to domain.box_walls, or leave box_walls out (all six faces)"
                        )))
                }
                Some(RawFaceParticles::Wall) => ParticleFace::Wall,
                Some(RawFaceParticles::Open) if box_walls.is_some() && in_box_walls => {
                    return Err(ctx
                        .err(
                            &format!("{key}.particles"),
                            format!("is \"open\" but domain.box_walls lists {wall} as a wall"),
                        )
                        .hint(format!("remove \"{wall}\" from domain.box_walls")))
                }
                Some(RawFaceParticles::Open) => ParticleFace::Open,
                Some(RawFaceParticles::Periodic) => unreachable!("handled above"),
            };
            if kind == Some(RawFaceFluid::VelocityInlet) && particles[axis][side] == ParticleFace::Open {
                return Err(ctx
                    .err(&format!("{key}.particles"), "a liquid inlet cannot be open for the particles: particles would be deleted against the inflow")
                    .hint("set particles = \"wall\" (a distributor plate), or make another face the particles' exit"));
            }
        }
    }
    let inlets = fluid
        .iter()
        .flatten()
        .filter(|f| matches!(f, FluidFace::VelocityInlet(_)))
        .count();
    let outlets = fluid
        .iter()
        .flatten()
        .filter(|f| matches!(f, FluidFace::PressureOutlet { .. }))
        .count();
    if inlets > 0 && outlets == 0 {
        let first = (0..6)
            .find(|&k| matches!(fluid[k / 2][k % 2], FluidFace::VelocityInlet(_)))
            .unwrap();
        let name = face_name(first / 2, first % 2 == 1);
        return Err(ctx
            .err(
                &format!("faces.{name}.fluid"),
                "a velocity inlet needs a pressure outlet: the liquid has nowhere to go",
            )
            .hint("add a face with fluid = \"pressure_outlet\", e.g. [faces.z_max] opposite a z_min inlet"));
    }
    Ok(Faces { fluid, particles })
}

/// A periodic face: both views periodic, no inlet or outlet values, not a box wall.
fn check_periodic(ctx: &Ctx, key: &str, t: &RawFace, listed_as_wall: bool) -> Res<()> {
    if t.fluid.is_some_and(|f| f != RawFaceFluid::Periodic) {
        return Err(ctx
            .err(&format!("{key}.fluid"), "is not \"periodic\" on a face the particles see as periodic")
            .hint("a periodic axis is periodic for the liquid and the particles: set fluid = \"periodic\" or leave it out"));
    }
    if t.particles.is_some_and(|p| p != RawFaceParticles::Periodic) {
        return Err(ctx
            .err(&format!("{key}.particles"), "is not \"periodic\" on a face the liquid sees as periodic")
            .hint("a periodic axis is periodic for the liquid and the particles: set particles = \"periodic\" or leave it out"));
    }
    if listed_as_wall {
        return Err(ctx
            .err(key, "is periodic but domain.box_walls lists it as a wall")
            .hint("remove both faces of the periodic axis from domain.box_walls"));
    }
    not_for(ctx, key, t, Some(RawFaceFluid::Periodic))
}

/// Inlet or outlet values on a face of another kind are an error, not silently unused.
fn not_for(ctx: &Ctx, key: &str, t: &RawFace, kind: Option<RawFaceFluid>) -> Res<()> {
    let inlet = kind == Some(RawFaceFluid::VelocityInlet);
    let outlet = kind == Some(RawFaceFluid::PressureOutlet);
    let wrong = [
        ("velocity", t.velocity.is_some() && !inlet, "velocity_inlet"),
        ("schedule", t.schedule.is_some() && !inlet, "velocity_inlet"),
        ("between", t.between.is_some() && !inlet, "velocity_inlet"),
        ("pressure", t.pressure.is_some() && !outlet, "pressure_outlet"),
    ];
    match wrong.iter().find(|w| w.1) {
        Some((name, _, needs)) => Err(ctx
            .err(&format!("{key}.{name}"), format!("applies only to fluid = \"{needs}\""))
            .hint(format!("set fluid = \"{needs}\" on this face, or remove {name}"))),
        None => Ok(()),
    }
}

/// An inlet's velocity: one vector or a schedule of [t, ux, uy, uz] rows, never out of the box.
fn inlet(ctx: &Ctx, key: &str, t: &RawFace, axis: usize, upper: bool) -> Res<InletVelocity> {
    let inward = if upper { -1.0 } else { 1.0 };
    let name = face_name(axis, upper);
    let into = format!("{}{}", if upper { "-" } else { "+" }, AXES[axis]);
    let check_dir = |k: &str, u: Vec3| -> Res<Vec3> {
        if (0..3).any(|b| b != axis && u[b] != 0.0) {
            return Err(ctx
                .err(k, format!("has a component along the {name} face"))
                .hint(format!(
                    "an inlet's velocity is normal to its face: only the {} component may be non-zero",
                    AXES[axis]
                )));
        }
        if u[axis] * inward < 0.0 {
            return Err(ctx
                .err(
                    k,
                    format!(
                        "points out of the box through {name} (component {} m/s along {})",
                        num(u[axis]),
                        AXES[axis]
                    ),
                )
                .hint(format!(
                    "an inlet's superficial velocity points into the box: {into} for the {name} face"
                )));
        }
        Ok(u)
    };
    match (t.velocity, &t.schedule) {
        (Some(_), Some(_)) => Err(ctx
            .err(&format!("{key}.schedule"), "velocity and schedule are both given")
            .hint("give one velocity = [ux, uy, uz], or a schedule of [t, ux, uy, uz] rows")),
        (None, None) => Err(ctx
            .err(&format!("{key}.velocity"), "a velocity inlet needs its velocity")
            .hint(format!("velocity = [ux, uy, uz] in m/s (superficial), e.g. {into} for {name}, or schedule = [[t, ux, uy, uz], ...]"))),
        (Some(v), None) => {
            let k = format!("{key}.velocity");
            Ok(InletVelocity::constant(check_dir(&k, vec3(ctx, &k, v)?)?))
        }
        (None, Some(rows)) => {
            let k = format!("{key}.schedule");
            if rows.is_empty() {
                return Err(ctx
                    .err(&k, "the schedule has no rows")
                    .hint("rows [t, ux, uy, uz]: time in s, superficial velocity in m/s"));
            }
            let mut out = Vec::with_capacity(rows.len());
            for (i, r) in rows.iter().enumerate() {
                let rk = format!("{k}[{i}]");
                let t = finite(ctx, &rk, r[0])?;
                let u = check_dir(&rk, vec3(ctx, &rk, [r[1], r[2], r[3]])?)?;
                if t < 0.0 || out.last().is_some_and(|&(p, _): &(f64, Vec3)| t <= p) {
                    return Err(ctx
                        .err(&rk, format!("the row's time {} s is not after the previous row's (or is negative)", num(t)))
                        .hint("schedule rows are [t, ux, uy, uz] with t ≥ 0 increasing"));
                }
                out.push((t, u));
            }
            Ok(InletVelocity {
                rows: out,
                linear: t.between != Some(RawBetween::Step),
            })
        }
    }
}

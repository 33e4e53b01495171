//! Raw case → validated `Scene`, in the order that fails cheapest first: sections, then the
//! memory budget (before any particle exists), then the particles, then Δt (which needs them).

use super::ctx::Ctx;
use super::dem_settings::build_dem;
use super::derived::{shortest_contact, smallest_rayleigh};
use super::domain::build_domain;
use super::faces::build_faces;
use super::fluid::build_fluid;
use super::grid::Grid;
use super::materials::{build_materials, build_pairs, PairTable};
use super::model::{FluidWall, OutputSettings, ParticleFace, ParticleSet, Scene};
use super::origin::Origins;
use super::raw::{RawCase, RawFluidWall};
use super::timing::{build_time, check_dt};
use super::validate::{num, Res};
use super::{csv_file, fill, insert, lattice, list, placement, precount};
use std::path::Path;

/// Fewer Δt per shortest contact than this resolve the contact force poorly. With our
/// integrator (tests/suite/contact_impacts.rs, `explore_resolution`), at 10 steps per contact the
/// rebound ratio is off by < 0.5 % for e ≥ 0.5 and by several % for e ≤ 0.1; the usual 0.2 T_R
/// of soft-contact CFD-DEM gives 10–16 steps at free-fall speeds, which is accepted practice.
pub const MIN_STEPS_PER_CONTACT: f64 = 10.0;

pub fn build(ctx: &Ctx, raw: RawCase) -> Res<Scene> {
    let mut warnings = Vec::new();
    let name = case_name(ctx, raw.name.as_deref())?;
    let seed = raw.seed.unwrap_or(1);
    let materials = build_materials(ctx, &raw.materials)?;
    let PairTable { props: pairs, explicit } = build_pairs(ctx, &materials, &raw.interactions)?;
    let closed = match raw.fluid.walls {
        None | Some(RawFluidWall::NoSlip) => FluidWall::NoSlip,
        Some(RawFluidWall::FreeSlip) => FluidWall::FreeSlip,
    };
    let faces = build_faces(
        ctx,
        &raw.faces,
        raw.domain.box_walls.as_deref(),
        closed,
        raw.fluid.pressure.unwrap_or(0.0),
    )?;
    let domain = build_domain(ctx, &raw.domain, &raw.walls, &materials, &faces.particles)?;
    let time = build_time(ctx, &raw.time, &mut warnings)?;

    let csv_paths = (raw.particles.file.iter().enumerate())
        .map(|(i, f)| csv_file::resolve(ctx, i, f))
        .collect::<Res<Vec<_>>>()?;
    precount::check_budget(ctx, &raw.particles, &csv_paths)?;
    let fills = (raw.particles.fill.iter().enumerate())
        .map(|(i, f)| fill::validate(ctx, i, f, seed, &materials, &domain))
        .collect::<Res<Vec<_>>>()?;
    let inserts = (raw.particles.insert.iter().enumerate())
        .map(|(i, f)| insert::validate(ctx, i, f, seed, &materials, &domain, time.end))
        .collect::<Res<Vec<_>>>()?;

    let side = domain.smallest_side();
    let mut particles = ParticleSet::default();
    let mut origins = Origins {
        of: Vec::new(),
        files: csv_paths.clone(),
    };
    list::add_list(ctx, &raw.particles.list, &materials, side, &mut particles, &mut origins)?;
    for (i, path) in csv_paths.iter().enumerate() {
        csv_file::read(i, path, &materials, side, &mut particles, &mut origins)?;
    }
    for (i, l) in raw.particles.lattice.iter().enumerate() {
        lattice::add_lattice(ctx, i, l, seed, &materials, &domain, &mut particles, &mut origins)?;
    }
    placement::check_inside(ctx, &domain, &particles, &origins)?;
    let largest = particles
        .diameter
        .iter()
        .copied()
        .chain(fills.iter().map(fill::Fill::max_diameter))
        .chain(inserts.iter().map(|s| insert::diameter_bounds(s).1))
        .fold(0.0, f64::max);
    let expected = particles.len() + fills.iter().map(|f| f.count() as usize).sum::<usize>();
    let mut grid = Grid::new(domain.min, domain.max, largest, expected);
    warnings.extend(placement::check_overlaps(ctx, &particles, &origins, &mut grid)?);
    for f in &fills {
        fill::place(ctx, f, &domain, &mut particles, &mut origins, &mut grid)?;
    }

    let Some(rayleigh) = smallest_rayleigh(&materials, &particles, &inserts) else {
        return Err(ctx
            .err("particles", "the case has no particles")
            .hint("add [[particles.list]], [[particles.file]], [[particles.lattice]], [[particles.fill]] or [[particles.insert]] entries"));
    };
    let dt = check_dt(ctx, &time, &rayleigh, &materials, &mut warnings)?;
    let dem = build_dem(ctx, &raw.dem, largest, &materials, &pairs)?;
    let periodic = faces.particles.map(|f| f[0] == ParticleFace::Periodic);
    crate::dem::periodic::check_period(&domain.min, &domain.max, periodic, 0.5 * largest, dem.skin).map_err(|m| {
        ctx.err("faces", m)
            .hint("lengthen the box along that axis, or make its faces walls")
    })?;
    let smallest = (particles.diameter.iter().cloned())
        .chain(inserts.iter().map(|s| insert::diameter_bounds(s).0))
        .fold(f64::INFINITY, f64::min);
    let size = domain.max - domain.min;
    let fluid = build_fluid(
        ctx,
        &raw.fluid,
        faces.fluid,
        smallest,
        [size.x, size.y, size.z],
        &mut warnings,
    )?;
    let mut scene = Scene {
        name,
        case_file: ctx.file.to_path_buf(),
        domain_min: domain.min,
        domain_max: domain.max,
        gravity: domain.gravity,
        materials,
        pairs,
        walls: domain.walls,
        particle_faces: faces.particles,
        particles,
        inserts,
        time,
        dem,
        fluid,
        output: OutputSettings {
            vtk: raw.output.vtk.unwrap_or(true),
            experiment_terminal_velocity: match raw.output.experiment_terminal_velocity {
                Some(v) => Some(super::validate::positive(
                    ctx,
                    "output.experiment_terminal_velocity",
                    v,
                    "a settling speed in m/s, e.g. 0.038",
                )?),
                None => None,
            },
        },
        seed,
        warnings,
    };
    let mut more: Vec<String> = mixing_warnings(&scene, &explicit).into_iter().collect();
    more.extend(contact_warnings(&scene, dt));
    scene.warnings.extend(more);
    Ok(scene)
}

/// `name`, or the case folder's name.
fn case_name(ctx: &Ctx, name: Option<&str>) -> Res<String> {
    if let Some(n) = name {
        if n.trim().is_empty() || n.contains(['/', '\\']) {
            return Err(ctx
                .err("name", "the case name must be non-empty and contain no / or \\")
                .hint("it names the output folder; leave it out to use the case folder's name"));
        }
        return Ok(n.to_string());
    }
    let abs = std::path::absolute(ctx.file).unwrap_or_else(|_| ctx.file.to_path_buf());
    let folder = abs.parent().and_then(Path::file_name).or_else(|| abs.file_stem());
    Ok(folder.map_or_else(|| "case".to_string(), |f| f.to_string_lossy().into_owned()))
}

/// Pairs that can touch (particle-particle, particle-wall) of two different materials with no
/// `[[interactions]]` entry.
fn mixing_warnings(scene: &Scene, explicit: &[bool]) -> Option<String> {
    let n = scene.materials.len();
    let mut used = vec![false; n];
    for &m in &scene.particles.material {
        used[m as usize] = true;
    }
    let mut walls = vec![false; n];
    for w in &scene.walls {
        walls[w.material] = true;
    }
    let mut names = Vec::new();
    for a in 0..n {
        for b in a + 1..n {
            let touch = (used[a] && (used[b] || walls[b])) || (walls[a] && used[b]);
            if touch && !explicit[a * n + b] {
                names.push(format!("{}-{}", scene.materials[a].name, scene.materials[b].name));
            }
        }
    }
    (!names.is_empty()).then(|| {
        format!(
            "no [[interactions]] entry for {}: these pairs use the mixing rule (geometric mean of the two materials' restitution, friction and rolling friction)",
            names.join(", ")
        )
    })
}

fn contact_warnings(scene: &Scene, dt: f64) -> Vec<String> {
    let mut out = Vec::new();
    let Some(c) = shortest_contact(scene) else {
        return out;
    };
    let (v, why) = (c.impact_speed, c.impact_speed_from);
    let steps = c.duration / dt;
    if steps < MIN_STEPS_PER_CONTACT {
        out.push(format!(
            "the shortest contact ({}) lasts about {} s at the approach speed {} m/s (from v_c = {} m/s, {why}): only {:.1} steps of Δt = {} s, fewer than {MIN_STEPS_PER_CONTACT}; lower dt (or dt_fraction)",
            c.pair,
            num(c.duration),
            num(c.speed),
            num(v),
            steps,
            num(dt)
        ));
    }
    if c.max_overlap_fraction > scene.dem.max_overlap_fraction {
        out.push(format!(
            "at the approach speed {} m/s (from v_c = {} m/s, {why}) the Hertz overlap of {} reaches {:.1} % of d, above dem.max_overlap = {} %: the run may stop; stiffen the material (youngs_modulus) or raise max_overlap",
            num(c.speed),
            num(v),
            c.pair,
            100.0 * c.max_overlap_fraction,
            100.0 * scene.dem.max_overlap_fraction
        ));
    }
    out
}

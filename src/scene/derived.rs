//! Numbers derived from a scene: the Rayleigh time that sets Δt, the characteristic impact and
//! its Hertz contact duration. Shared by validation (warnings) and `cfddem check`.

use super::model::{FluidBackend, InsertSource, Material, ParticleSet, Scene, TimeStep};
use crate::dem::effective::{effective, effective_modulus};
use crate::dem::time_step::{hertz_contact_duration, hertz_max_overlap, rayleigh_time};
use std::f64::consts::PI;

/// Below this (m/s) an impact speed is treated as this: a resting bed still has contacts of
/// finite duration, and t_c → ∞ as v → 0.
pub const MIN_IMPACT_SPEED: f64 = 1e-3;

/// The particle with the smallest Rayleigh time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayleighMin {
    pub time: f64,
    /// The particle's index, or with `insert` the insertion entry's smallest particle.
    pub particle: usize,
    pub insert: Option<usize>,
    pub material: usize,
    pub diameter: f64,
}

impl RayleighMin {
    /// Where it comes from, for messages: `particle 12` or `particles.insert[0]`.
    pub fn source(&self) -> String {
        rayleigh_source(self.particle, self.insert)
    }
}

/// `particle 12`, or `particles.insert[0]` when the smallest Rayleigh time is an insertion's.
pub fn rayleigh_source(particle: usize, insert: Option<usize>) -> String {
    match insert {
        Some(k) => format!("particles.insert[{k}]"),
        None => format!("particle {particle}"),
    }
}

pub fn smallest_rayleigh(
    materials: &[Material],
    particles: &ParticleSet,
    inserts: &[InsertSource],
) -> Option<RayleighMin> {
    let mut best: Option<RayleighMin> = None;
    // The particles a run inserts must be stable at Δt too: their smallest diameter counts.
    for s in inserts {
        let Some(mat) = materials.get(s.material as usize) else {
            continue;
        };
        let d = super::insert::diameter_bounds(s).0;
        let t = rayleigh_time(0.5 * d, mat.density, mat.youngs_modulus, mat.poisson_ratio);
        if best.is_none_or(|b| t < b.time) {
            best = Some(RayleighMin {
                time: t,
                particle: 0,
                insert: Some(s.entry),
                material: s.material as usize,
                diameter: d,
            });
        }
    }
    for i in 0..particles.len() {
        let m = particles.material[i] as usize;
        let Some(mat) = materials.get(m) else {
            continue;
        };
        let d = particles.diameter[i];
        let t = rayleigh_time(0.5 * d, mat.density, mat.youngs_modulus, mat.poisson_ratio);
        if best.is_none_or(|b| t < b.time) {
            best = Some(RayleighMin {
                time: t,
                particle: i,
                insert: None,
                material: m,
                diameter: d,
            });
        }
    }
    best
}

/// Δt for a time-step setting: the fixed value, or fraction × the smallest Rayleigh time
/// (NaN for `Auto` without particles; a loaded `Scene` always has particles).
pub fn resolve_dt(dt: TimeStep, rayleigh: Option<&RayleighMin>) -> f64 {
    match dt {
        TimeStep::Fixed(dt) => dt,
        TimeStep::Auto { fraction } => rayleigh.map_or(f64::NAN, |r| fraction * r.time),
    }
}

impl Scene {
    /// The DEM time step Δt in s (computes the smallest Rayleigh time for `dt = "auto"`: O(N),
    /// call once).
    pub fn time_step(&self) -> f64 {
        resolve_dt(
            self.time.dt,
            smallest_rayleigh(&self.materials, &self.particles, &self.inserts).as_ref(),
        )
    }
}

/// Per material, the largest speed one of its particles can have, v_c = max(largest initial
/// speed, √(2 g' H), 1e-3 m/s), H the height of the domain along g and g' = |g|·|1 − ρf/ρp| the
/// gravity left after buoyancy in a liquid (|g| without one); and which of the three it is.
/// The fall term is an energy bound: a particle released at rest gains at most (ρp − ρf) V |g| H
/// of kinetic energy over the height H, as drag and the displaced liquid only take energy away.
/// Two particles meet at up to the sum of their v_c, a particle and a wall at its v_c
/// (`shortest_contact`).
pub fn impact_speeds(scene: &Scene) -> Vec<(f64, &'static str)> {
    // One pass over the particles for every material's largest initial speed.
    let mut vmax = vec![0.0f64; scene.materials.len()];
    for (&m, v) in scene.particles.material.iter().zip(&scene.particles.velocity) {
        if let Some(x) = vmax.get_mut(m as usize) {
            *x = x.max(v.norm());
        }
    }
    (0..scene.materials.len())
        .map(|m| impact_speed(scene, m, vmax[m]))
        .collect()
}

fn impact_speed(scene: &Scene, material: usize, vmax: f64) -> (f64, &'static str) {
    let g = scene.gravity.norm();
    let height = if g > 0.0 {
        (scene.domain_max - scene.domain_min).dot(&scene.gravity.map(f64::abs)) / g
    } else {
        0.0
    };
    let in_liquid = scene.fluid.backend != FluidBackend::None;
    let reduced = match scene.materials.get(material) {
        Some(m) if in_liquid => g * (1.0 - scene.fluid.density / m.density).abs(),
        _ => g,
    };
    let fall = (2.0 * reduced * height).sqrt();
    let fall_why = if in_liquid {
        "fall over the domain height with buoyancy, sqrt(2|g||1 - rho_f/rho_p|H)"
    } else {
        "free fall over the domain height, sqrt(2|g|H)"
    };
    if vmax >= fall && vmax >= MIN_IMPACT_SPEED {
        (vmax, "largest initial particle speed")
    } else if fall >= MIN_IMPACT_SPEED {
        (fall, fall_why)
    } else {
        (MIN_IMPACT_SPEED, "floor of 1e-3 m/s")
    }
}

/// The shortest elastic Hertz contact among the kinds of contact the scene can have.
#[derive(Clone, Debug, PartialEq)]
pub struct ContactEstimate {
    pub duration: f64,
    /// The approach speed of that contact, m/s: the sum of the two v_c head-on between two
    /// particles, v_c against a wall.
    pub speed: f64,
    /// The larger v_c of the contact's particles and which term of `impact_speed` set it.
    pub impact_speed: f64,
    pub impact_speed_from: &'static str,
    /// δ_max / d of the smaller sphere in that contact.
    pub max_overlap_fraction: f64,
    /// e.g. "glass d = 1 mm on glass d = 1 mm" or "glass d = 1 mm on wall steel".
    pub pair: String,
}

/// Over every pair of particle materials (each at its smallest diameter, the shortest contact)
/// head-on at the sum of their `impact_speed`s, and every particle material against every wall
/// material at its own: the fastest approach each kind of contact can have.
pub fn shortest_contact(scene: &Scene) -> Option<ContactEstimate> {
    let n = scene.materials.len();
    let mut smallest = vec![f64::INFINITY; n];
    for (&m, &d) in scene.particles.material.iter().zip(&scene.particles.diameter) {
        if let Some(s) = smallest.get_mut(m as usize) {
            *s = s.min(d);
        }
    }
    let present: Vec<usize> = (0..n).filter(|&m| smallest[m].is_finite()).collect();
    let mass = |m: usize| scene.materials[m].density * PI * smallest[m].powi(3) / 6.0;
    let mut best: Option<ContactEstimate> = None;
    let speeds = impact_speeds(scene);
    let faster = |a: usize, b: usize| {
        if speeds[a].0 >= speeds[b].0 {
            speeds[a]
        } else {
            speeds[b]
        }
    };
    let mut consider = |m_eff: f64,
                        r_eff: f64,
                        e_eff: f64,
                        d_small: f64,
                        v: f64,
                        (impact_speed, impact_speed_from): (f64, &'static str),
                        pair: String| {
        let t = hertz_contact_duration(m_eff, r_eff, e_eff, v);
        if t.is_finite() && best.as_ref().is_none_or(|b| t < b.duration) {
            let overlap = hertz_max_overlap(m_eff, r_eff, e_eff, v) / d_small;
            best = Some(ContactEstimate {
                duration: t,
                speed: v,
                impact_speed,
                impact_speed_from,
                max_overlap_fraction: overlap,
                pair,
            });
        }
    };
    let label = |m: usize| {
        format!(
            "{} d = {} m",
            scene.materials[m].name,
            super::validate::num(smallest[m])
        )
    };
    for (ai, &a) in present.iter().enumerate() {
        let ma = &scene.materials[a];
        for &b in &present[ai..] {
            let mb = &scene.materials[b];
            consider(
                effective(mass(a), mass(b)),
                effective(0.5 * smallest[a], 0.5 * smallest[b]),
                effective_modulus(ma.youngs_modulus, ma.poisson_ratio, mb.youngs_modulus, mb.poisson_ratio),
                smallest[a].min(smallest[b]),
                speeds[a].0 + speeds[b].0,
                faster(a, b),
                format!("{} on {}", label(a), label(b)),
            );
        }
        let mut wall_materials: Vec<usize> = scene.walls.iter().map(|w| w.material).collect();
        wall_materials.sort_unstable();
        wall_materials.dedup();
        for w in wall_materials {
            let Some(mw) = scene.materials.get(w) else {
                continue;
            };
            consider(
                mass(a),
                0.5 * smallest[a],
                effective_modulus(ma.youngs_modulus, ma.poisson_ratio, mw.youngs_modulus, mw.poisson_ratio),
                smallest[a],
                speeds[a].0,
                speeds[a],
                format!("{} on wall material {}", label(a), mw.name),
            );
        }
    }
    best
}

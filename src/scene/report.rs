//! `cfddem check`: the derived numbers of a case, as text for people and as JSON (`Serialize`).

use super::budget::{
    bytes, memory_estimate, MemoryEstimate, BYTES_PER_PAIR, PAIRS_PER_PARTICLE, STATE_BYTES_PER_PARTICLE,
};
use super::derived::{rayleigh_source, resolve_dt, shortest_contact, smallest_rayleigh};
use super::model::{Scene, TimeStep};
use super::validate::num;
use serde::Serialize;
use std::f64::consts::PI;
use std::fmt;

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MaterialCount {
    pub material: String,
    pub count: usize,
    /// kg
    pub mass: f64,
}

/// Smallest Rayleigh time and where it comes from.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RayleighReport {
    /// s
    pub time: f64,
    pub particle: usize,
    /// Set when the smallest is a particle that `[[particles.insert]]` entry adds.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub insert: Option<usize>,
    pub material: String,
    /// m
    pub diameter: f64,
}

/// The characteristic Hertz impact.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ContactReport {
    /// v_c, the largest speed a particle of the shortest contact can have, m/s (the larger of
    /// the two between particles).
    pub impact_speed: f64,
    /// Which term of max(largest initial speed, √(2 g' H), 1e-3 m/s) set v_c.
    pub impact_speed_from: String,
    /// The approach speed of the shortest contact, m/s: the sum of the two particles' v_c
    /// between particles, v_c on a wall.
    pub approach_speed: f64,
    /// The pair of the shortest contact.
    pub pair: String,
    /// t_c, s
    pub duration: f64,
    pub steps_per_contact: f64,
    /// δ_max / d
    pub max_overlap_fraction: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CheckReport {
    pub case: String,
    pub case_file: String,
    pub particles: usize,
    pub per_material: Vec<MaterialCount>,
    /// kg
    pub total_mass: f64,
    /// m
    pub domain_min: [f64; 3],
    pub domain_max: [f64; 3],
    pub domain_size: [f64; 3],
    /// m³
    pub domain_volume: f64,
    /// Σ particle volume / box volume.
    pub solid_fraction: f64,
    /// m (0 without particles)
    pub diameter_min: f64,
    pub diameter_max: f64,
    pub rayleigh: Option<RayleighReport>,
    /// Δt, s
    pub dt: f64,
    /// "auto: 0.20 × T_R" or "fixed 1e-5 s = 0.16 T_R"
    pub dt_rule: String,
    pub contact: Option<ContactReport>,
    /// ceil(end / Δt)
    pub steps: u64,
    /// Frames written, counting the one at t = 0.
    pub output_frames: u64,
    pub memory: MemoryEstimate,
    pub warnings: Vec<String>,
}

pub fn report(scene: &Scene) -> CheckReport {
    let p = &scene.particles;
    let mut per_material: Vec<MaterialCount> = (scene.materials.iter())
        .map(|m| MaterialCount {
            material: m.name.clone(),
            count: 0,
            mass: 0.0,
        })
        .collect();
    let mut volume = 0.0;
    for (&m, &d) in p.material.iter().zip(&p.diameter) {
        let v = PI * d * d * d / 6.0;
        volume += v;
        if let (Some(entry), Some(mat)) = (per_material.get_mut(m as usize), scene.materials.get(m as usize)) {
            entry.count += 1;
            entry.mass += mat.density * v;
        }
    }
    per_material.retain(|m| m.count > 0);
    let size = scene.domain_max - scene.domain_min;
    let domain_volume = size.x * size.y * size.z;
    let rayleigh = smallest_rayleigh(&scene.materials, p, &scene.inserts);
    let dt = resolve_dt(scene.time.dt, rayleigh.as_ref());
    let dt_rule = match (scene.time.dt, &rayleigh) {
        (TimeStep::Auto { fraction }, _) => format!("auto: {fraction:.2} × T_R"),
        (TimeStep::Fixed(dt), Some(r)) => format!("fixed {} s = {:.2} T_R", num(dt), dt / r.time),
        (TimeStep::Fixed(dt), None) => format!("fixed {} s", num(dt)),
    };
    let contact = shortest_contact(scene).map(|c| ContactReport {
        impact_speed: c.impact_speed,
        impact_speed_from: c.impact_speed_from.to_string(),
        approach_speed: c.speed,
        pair: c.pair,
        duration: c.duration,
        steps_per_contact: c.duration / dt,
        max_overlap_fraction: c.max_overlap_fraction,
    });
    let count = |x: f64| {
        if x.is_finite() && x > 0.0 {
            x.min(u64::MAX as f64) as u64
        } else {
            0
        }
    };
    // A hair of slack so that end = 0.25, dt = 1e-5 is 25 000 steps, not 25 001.
    let steps = count((scene.time.end / dt * (1.0 - 1e-12)).ceil());
    let output_frames = count((scene.time.end / scene.time.output_interval * (1.0 + 1e-12)).floor()) + 1;
    CheckReport {
        case: scene.name.clone(),
        case_file: scene.case_file.display().to_string(),
        particles: p.len(),
        total_mass: per_material.iter().map(|m| m.mass).sum(),
        per_material,
        domain_min: scene.domain_min.into(),
        domain_max: scene.domain_max.into(),
        domain_size: size.into(),
        domain_volume,
        solid_fraction: volume / domain_volume,
        diameter_min: p.diameter.iter().copied().reduce(f64::min).unwrap_or(0.0),
        diameter_max: p.diameter.iter().copied().reduce(f64::max).unwrap_or(0.0),
        rayleigh: rayleigh.map(|r| RayleighReport {
            time: r.time,
            particle: r.particle,
            insert: r.insert,
            material: scene
                .materials
                .get(r.material)
                .map_or_else(String::new, |m| m.name.clone()),
            diameter: r.diameter,
        }),
        dt,
        dt_rule,
        contact,
        steps,
        output_frames,
        memory: memory_estimate(p.len() as f64),
        warnings: scene.warnings.clone(),
    }
}

impl fmt::Display for CheckReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let v3 = |a: &[f64; 3]| format!("{} × {} × {}", num(a[0]), num(a[1]), num(a[2]));
        writeln!(f, "case            {}  ({})", self.case, self.case_file)?;
        let per: Vec<String> = self
            .per_material
            .iter()
            .map(|m| format!("{} {}", m.material, m.count))
            .collect();
        writeln!(f, "particles       {}  ({})", self.particles, per.join(", "))?;
        writeln!(f, "particle mass   {} kg", num(self.total_mass))?;
        writeln!(
            f,
            "domain          {} m = {} m³",
            v3(&self.domain_size),
            num(self.domain_volume)
        )?;
        writeln!(f, "solid fraction  {:.4}", self.solid_fraction)?;
        writeln!(
            f,
            "diameter        {} … {} m",
            num(self.diameter_min),
            num(self.diameter_max)
        )?;
        match &self.rayleigh {
            Some(r) => writeln!(
                f,
                "Rayleigh time   T_R = {} s  (smallest: {}, {}, d = {} m)",
                num(r.time),
                rayleigh_source(r.particle, r.insert),
                r.material,
                num(r.diameter)
            )?,
            None => writeln!(f, "Rayleigh time   -  (no particles)")?,
        }
        writeln!(f, "time step       Δt = {} s  ({})", num(self.dt), self.dt_rule)?;
        match &self.contact {
            Some(c) => {
                writeln!(
                    f,
                    "contact         t_c ≈ {} s = {:.1} steps, δ_max ≈ {:.2} % of d  ({} at {} m/s, elastic Hertz)",
                    num(c.duration),
                    c.steps_per_contact,
                    100.0 * c.max_overlap_fraction,
                    c.pair,
                    num(c.approach_speed)
                )?;
                writeln!(
                    f,
                    "impact speed    v_c = {} m/s  ({}; particles meet at up to the sum of their v_c, walls at v_c)",
                    num(c.impact_speed),
                    c.impact_speed_from
                )?;
            }
            None => writeln!(f, "contact         -")?,
        }
        writeln!(
            f,
            "run             {} steps, {} output frames",
            self.steps, self.output_frames
        )?;
        writeln!(
            f,
            "memory          ≈ {}  (N × {} B state + N × {} × {} B neighbour pairs)",
            bytes(self.memory.total_bytes),
            STATE_BYTES_PER_PARTICLE,
            PAIRS_PER_PARTICLE,
            BYTES_PER_PAIR
        )?;
        if self.warnings.is_empty() {
            writeln!(f, "warnings        none")?;
        } else {
            writeln!(f, "warnings        {}", self.warnings.len())?;
            for w in &self.warnings {
                writeln!(f, "  - {w}")?;
            }
        }
        Ok(())
    }
}

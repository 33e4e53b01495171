//! What `cfddem check` adds to the case file's own report for open systems: the open and
//! periodic faces, each inlet's superficial velocity and liquid mass flow ρf·U·A, and for a bed
//! (particles above an inlet) the terminal velocity and the minimum fluidisation velocity by
//! the case's drag law, with Wen-Yu's correlation beside them. It reads the drag laws, so it
//! lives above the scene, not in it.

use crate::coupling::drag::drag_law_by_name;
use crate::coupling::{suspension_slip, terminal_velocity};
use crate::output::bed::ergun::{wen_yu_umf, BedProperties};
use crate::scene::{FluidBackend, FluidFace, MeanPressureGradient, ParticleFace, Scene};
use serde::Serialize;
use std::fmt;

/// The void fraction at incipient fluidisation the U_mf estimate takes: a random loose packing
/// of spheres (measured beds of glass beads lie at 0.40 to 0.45).
pub const EPS_MF: f64 = 0.4;

#[derive(Clone, Debug, Serialize)]
pub struct FlowReport {
    /// One line per face that is not a closed wall for both phases.
    pub faces: Vec<String>,
    pub inlets: Vec<InletReport>,
    /// G, Pa/m, along periodic axes.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mean_pressure_gradient: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bed: Option<BedReport>,
}

#[derive(Clone, Debug, Serialize)]
pub struct InletReport {
    pub face: String,
    /// The smallest and largest superficial speed of its schedule, m/s.
    pub speed_min: f64,
    pub speed_max: f64,
    /// The face's area, m², and ρf U A at those speeds, kg/s.
    pub area: f64,
    pub mass_flow_min: f64,
    pub mass_flow_max: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct BedReport {
    pub drag: String,
    pub diameter: f64,
    /// u_t by the drag law at ε = 1, m/s.
    pub terminal_velocity: f64,
    /// U_mf = ε_mf × the law's uniform-suspension slip at ε_mf, m/s.
    pub minimum_fluidisation_velocity: f64,
    pub eps_mf: f64,
    /// Wen-Yu's correlation, m/s.
    pub wen_yu_minimum_fluidisation_velocity: f64,
}

const FACES: [&str; 6] = ["x-", "x+", "y-", "y+", "z-", "z+"];

pub fn flow_report(scene: &Scene) -> FlowReport {
    let f = &scene.fluid;
    let wet = f.backend != FluidBackend::None;
    let size = scene.domain_max - scene.domain_min;
    let mut faces = Vec::new();
    let mut inlets = Vec::new();
    for axis in 0..3 {
        for side in 0..2 {
            let name = FACES[2 * axis + side];
            let particles = match scene.particle_faces[axis][side] {
                ParticleFace::Wall => "a wall for particles",
                ParticleFace::Open => "open for particles (they leave)",
                ParticleFace::Periodic => "periodic for particles",
                ParticleFace::Unbounded => "no wall for particles",
            };
            let fluid = match (&f.faces[axis][side], wet) {
                (_, false) => None,
                (FluidFace::NoSlip, _) | (FluidFace::FreeSlip, _) => None,
                (FluidFace::Periodic, _) => Some("periodic liquid".to_string()),
                (FluidFace::PressureOutlet { pressure }, _) => Some(format!("pressure outlet at {pressure} Pa")),
                (FluidFace::VelocityInlet(v), _) => {
                    let speeds: Vec<f64> = v.rows.iter().map(|(_, u)| u.norm()).collect();
                    let area = size[(axis + 1) % 3] * size[(axis + 2) % 3];
                    let (lo, hi) = speeds
                        .iter()
                        .fold((f64::INFINITY, 0.0f64), |(a, b), &s| (a.min(s), b.max(s)));
                    inlets.push(InletReport {
                        face: name.to_string(),
                        speed_min: lo,
                        speed_max: hi,
                        area,
                        mass_flow_min: f.density * lo * area,
                        mass_flow_max: f.density * hi * area,
                    });
                    Some("velocity inlet".to_string())
                }
            };
            let closed = fluid.is_none() && scene.particle_faces[axis][side] == ParticleFace::Wall;
            if !closed {
                faces.push(match fluid {
                    Some(l) => format!("{name}: {l}, {particles}"),
                    None => format!("{name}: {particles}"),
                });
            }
        }
    }
    let mean_pressure_gradient = match f.mean_pressure_gradient {
        MeanPressureGradient::None => None,
        _ => {
            let g = crate::assemble::mean_pressure_gradient(scene);
            Some(format!("[{:.6e}, {:.6e}, {:.6e}] Pa/m", g.x, g.y, g.z))
        }
    };
    FlowReport {
        faces,
        bed: (!inlets.is_empty()).then(|| bed_report(scene)).flatten(),
        inlets,
        mean_pressure_gradient,
    }
}

/// The bed's velocities for its first particles' material and diameter (the Sauter mean of
/// a polydisperse bed would be the better choice; the shipped beds are monodisperse).
fn bed_report(scene: &Scene) -> Option<BedReport> {
    let p = &scene.particles;
    let (material, d) = match p.len() {
        0 => {
            let s = scene.inserts.first()?;
            (s.material as usize, crate::scene::insert::diameter_bounds(s).1)
        }
        _ => (p.material[0] as usize, p.diameter[0]),
    };
    let law = drag_law_by_name(&scene.fluid.coupling.drag).ok()?;
    let (rho_p, rho_f, mu, g) = (
        scene.materials[material].density,
        scene.fluid.density,
        scene.fluid.viscosity,
        scene.gravity.norm(),
    );
    let props = BedProperties {
        diameter: d,
        particle_density: rho_p,
        fluid_density: rho_f,
        viscosity: mu,
        gravity: g,
    };
    Some(BedReport {
        drag: scene.fluid.coupling.drag.clone(),
        diameter: d,
        terminal_velocity: terminal_velocity(law.as_ref(), d, rho_p, rho_f, mu, g),
        minimum_fluidisation_velocity: EPS_MF * suspension_slip(law.as_ref(), d, rho_p, rho_f, mu, g, EPS_MF),
        eps_mf: EPS_MF,
        wen_yu_minimum_fluidisation_velocity: wen_yu_umf(&props),
    })
}

impl fmt::Display for FlowReport {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        if self.faces.is_empty() {
            return Ok(());
        }
        writeln!(f, "open faces      {}", self.faces.join("; "))?;
        for i in &self.inlets {
            writeln!(
                f,
                "inlet {}        U = {:.4e} … {:.4e} m/s, liquid mass flow ρf·U·A = {:.4e} … {:.4e} kg/s (A = {:.4e} m²)",
                i.face, i.speed_min, i.speed_max, i.mass_flow_min, i.mass_flow_max, i.area
            )?;
        }
        if let Some(g) = &self.mean_pressure_gradient {
            writeln!(f, "mean ∇p         {g} (imposed along the periodic axes)")?;
        }
        if let Some(b) = &self.bed {
            writeln!(
                f,
                "bed             u_t = {:.4e} m/s, U_mf = {:.4e} m/s at ε_mf = {} ({} drag, d = {} m); Wen-Yu U_mf = {:.4e} m/s",
                b.terminal_velocity,
                b.minimum_fluidisation_velocity,
                b.eps_mf,
                b.drag,
                b.diameter,
                b.wen_yu_minimum_fluidisation_velocity
            )?;
        }
        Ok(())
    }
}

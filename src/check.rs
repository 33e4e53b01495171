//! What `cfddem check` adds to the case file's own report for open systems: the open and
//! periodic faces, each inlet's superficial velocity and liquid mass flow ρf·U·A, and for a bed
//! (particles above an inlet) the terminal velocity and the minimum fluidisation velocity by
//! the case's drag law, with Wen-Yu's correlation beside them. It reads the drag laws, so it
//! lives above the scene, not in it.

use crate::coupling::drag::drag_law_by_name;
use crate::coupling::{fluidised_void_fraction, suspension_slip, terminal_velocity};
use crate::output::bed::ergun::{wen_yu_umf, BedProperties};
use crate::output::bed::{hydraulic_diameter, RichardsonZaki};
use crate::scene::{wall_name, FluidBackend, FluidFace, MeanPressureGradient, ParticleFace, Scene};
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
    /// Per distinct inlet speed above U_mf: (U, the law's homogeneous-bed ε, Richardson-Zaki's
    /// ε with the wall term of the inlet face's hydraulic diameter).
    pub expansion: Vec<(f64, f64, f64)>,
}

pub fn flow_report(scene: &Scene) -> FlowReport {
    let f = &scene.fluid;
    let wet = f.backend != FluidBackend::None;
    let size = scene.domain_max - scene.domain_min;
    let mut faces = Vec::new();
    let mut inlets = Vec::new();
    let mut column: Option<(Vec<f64>, f64)> = None;
    for axis in 0..3 {
        for side in 0..2 {
            let name = wall_name(axis, side == 1);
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
                    let d = hydraulic_diameter(size[(axis + 1) % 3], size[(axis + 2) % 3]);
                    column = Some((speeds.clone(), d));
                    inlets.push(InletReport {
                        face: name.clone(),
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
        bed: column.and_then(|(speeds, diameter)| bed_report(scene, &speeds, diameter)),
        inlets,
        mean_pressure_gradient,
    }
}

/// The bed's velocities for its first particles' material and diameter (the Sauter mean of
/// a polydisperse bed would be the better choice; the shipped beds are monodisperse), and the
/// expansion at the inlet's `speeds` in a column of hydraulic diameter `column_diameter`.
fn bed_report(scene: &Scene, speeds: &[f64], column_diameter: f64) -> Option<BedReport> {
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
    let umf = EPS_MF * suspension_slip(law.as_ref(), d, rho_p, rho_f, mu, g, EPS_MF);
    let rz = RichardsonZaki::new(&props, column_diameter);
    let mut fluidised: Vec<f64> = speeds.iter().copied().filter(|&u| u > umf).collect();
    fluidised.sort_by(f64::total_cmp);
    fluidised.dedup();
    let expansion = fluidised
        .into_iter()
        .map(|u| {
            let by_law = fluidised_void_fraction(law.as_ref(), d, rho_p, rho_f, mu, g, u, EPS_MF);
            (u, by_law, rz.void_fraction(u).min(1.0))
        })
        .collect();
    Some(BedReport {
        expansion,
        drag: scene.fluid.coupling.drag.clone(),
        diameter: d,
        terminal_velocity: terminal_velocity(law.as_ref(), d, rho_p, rho_f, mu, g),
        minimum_fluidisation_velocity: umf,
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
            for (u, by_law, rz) in &b.expansion {
                writeln!(
                    f,
                    "expansion       U = {u:.4e} m/s: ε = {by_law:.4} (homogeneous bed by the {} drag), {rz:.4} (Richardson-Zaki with its wall term)",
                    b.drag
                )?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::bed::ergun::ergun_umf;
    use crate::scene::load_str;
    use std::path::Path;

    fn bed(drag: &str) -> Scene {
        let text = format!(
            r#"
[domain]
min = [0.0, 0.0, 0.0]
max = [0.01, 0.01, 0.03]
wall_material = "glass"
[[materials]]
name = "glass"
density = 2500.0
youngs_modulus = 5e6
poisson_ratio = 0.3
restitution = 0.9
friction = 0.3
[[particles.lattice]]
material = "glass"
diameter = 0.001
origin = [0.002, 0.002, 0.002]
spacing = 0.002
count = [3, 3, 3]
[time]
end = 0.01
output_interval = 0.005
[fluid]
backend = "wc"
cells = [4, 4, 12]
sound_speed = 5.0
[fluid.coupling]
drag = "{drag}"
[faces.z_min]
fluid = "velocity_inlet"
schedule = [[0.0, 0.0, 0.0, 0.002], [0.005, 0.0, 0.0, 0.02]]
[faces.z_max]
fluid = "pressure_outlet"
"#
        );
        load_str(&text, Path::new("bed/case.toml")).unwrap_or_else(|e| panic!("{e}"))
    }

    #[test]
    fn a_beds_figures_follow_its_drag_law_and_gidaspows_dense_branch_gives_ergun() {
        let r = flow_report(&bed("gidaspow"));
        assert_eq!(r.faces.len(), 2, "{:?}", r.faces);
        let i = &r.inlets[0];
        assert_eq!((i.face.as_str(), i.speed_min, i.speed_max), ("z-", 0.002, 0.02));
        assert!((i.area - 1e-4).abs() < 1e-18 && (i.mass_flow_max - 1000.0 * 0.02 * 1e-4).abs() < 1e-15);
        let b = r.bed.unwrap();
        // Gidaspow's dense branch is Ergun's equation: its U_mf is Ergun's at the same ε.
        let props = BedProperties {
            diameter: 1e-3,
            particle_density: 2500.0,
            fluid_density: 1000.0,
            viscosity: 1e-3,
            gravity: 9.81,
        };
        let ergun = ergun_umf(EPS_MF, &props);
        assert!(
            (b.minimum_fluidisation_velocity - ergun).abs() < 1e-9 * ergun,
            "{} vs Ergun {ergun}",
            b.minimum_fluidisation_velocity
        );
        // Schiller-Naumann's u_t for these spheres (issue 26's figures: about 0.146 m/s) is not
        // Gidaspow's (Wen-Yu at ε = 1); its own terminal velocity is checked in the drag tests.
        assert!(
            b.terminal_velocity > 0.1 && b.terminal_velocity < 0.2,
            "{}",
            b.terminal_velocity
        );
        assert!((b.wen_yu_minimum_fluidisation_velocity - 7.97e-3).abs() < 0.01e-3);
        // The 20 mm/s step is above U_mf, the 2 mm/s one is not: one expansion line, whose ε
        // carries the bed by the law, and Richardson-Zaki's at D = 10 mm (n = 3.80, u_i = 0.116).
        assert_eq!(b.expansion.len(), 1);
        let (u, by_law, rz) = b.expansion[0];
        assert_eq!(u, 0.02);
        let law = drag_law_by_name(&b.drag).unwrap();
        let slip = suspension_slip(law.as_ref(), 1e-3, 2500.0, 1000.0, 1e-3, 9.81, by_law);
        assert!((by_law * slip / u - 1.0).abs() < 1e-9, "{by_law} {slip}");
        assert!((rz - (0.02f64 / 0.11593).powf(1.0 / 3.797)).abs() < 2e-4, "{rz}");
    }
}

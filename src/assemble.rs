//! From a validated case to the plain settings of each part: the one place that reads the
//! [`Scene`] for the DEM, the coupling and the fluid back-ends, so that none of them knows the
//! case file. Data flows one way: `scene → assemble → dem | coupling | fluid → output`.

use crate::coupled_fluid::{self, CoupledFluid, CouplingFailure, ExchangeSettings};
use crate::coupling::{Coupler, CouplerSettings, FieldSampling, VoidFractionMethod};
use crate::dem::{ContactTable, DemWorld, Particles, PlaneWall};
use crate::fluid::openfoam::case_dir::{aligned_write_interval, CaseSpec};
use crate::fluid::openfoam::patches::FacePatch;
use crate::fluid::openfoam::setup::{self, StartSpec};
use crate::fluid::{FluidSolver, InletBc, OutletBc, VelocitySchedule, WallBc, WcConfig, WcSolver};
use crate::mesh::{RectilinearMesh, Vec3};
use crate::output::bed::{BedColumn, BedRecorder};
use crate::scene::{
    FluidBackend, FluidFace, Interpolation, Material, MeanPressureGradient, OutletTreatment, ParticleSet, Scene,
    VoidFractionSpec,
};
use std::path::Path;

/// The particles of a case: their diameters, materials and initial motion, each material's
/// density giving the mass.
pub fn particles(set: &ParticleSet, materials: &[Material]) -> Particles {
    let mut p = Particles::default();
    for k in 0..set.len() {
        let density = materials[set.material[k] as usize].density;
        p.push(
            set.position[k],
            set.velocity[k],
            set.spin[k],
            0.5 * set.diameter[k],
            density,
            set.material[k],
        );
    }
    p
}

/// The DEM world of a case with time step `dt`: particles, walls, the contact laws of every
/// pair of materials, gravity, the box the neighbour search covers and its periodic axes.
/// Fails only where the case file's own check would (a period too short for the particles).
pub fn dem_world(scene: &Scene, dt: f64) -> Result<DemWorld, String> {
    let walls = scene
        .walls
        .iter()
        .map(|w| PlaneWall {
            point: w.point,
            normal: w.normal,
            material: w.material as u16,
        })
        .collect();
    let laws = ContactTable::new(&scene.materials, &scene.pairs, scene.dem.damping);
    let mut world = DemWorld::new(
        particles(&scene.particles, &scene.materials),
        walls,
        laws,
        scene.gravity,
        dt,
        scene.domain_min,
        scene.domain_max,
        scene.dem.skin,
    );
    world.state.max_overlap_fraction = scene.dem.max_overlap_fraction;
    world.state.sort_interval = scene.dem.sort_interval;
    world.set_periodic(scene.periodic())?;
    Ok(world)
}

/// The coupler's settings: void fraction, clamp, sampling and exchange mode.
pub fn coupler_settings(scene: &Scene) -> CouplerSettings {
    let c = &scene.fluid.coupling;
    CouplerSettings {
        void_fraction: match c.void_fraction {
            VoidFractionSpec::Centre => VoidFractionMethod::Centre,
            VoidFractionSpec::Divided { samples } => VoidFractionMethod::Divided {
                samples_per_axis: samples,
            },
            VoidFractionSpec::Kernel { bandwidth } => VoidFractionMethod::Kernel { bandwidth },
        },
        eps_min: c.min_void_fraction,
        sampling: match c.interpolation {
            Interpolation::Trilinear => FieldSampling::Interpolated,
            Interpolation::Cell => FieldSampling::CellValue,
        },
        semi_implicit: c.semi_implicit,
        periodic: scene.periodic(),
    }
}

/// The coupler of a case, with its drag law.
pub fn coupler(scene: &Scene) -> Result<Coupler, String> {
    Coupler::with_law_name(coupler_settings(scene), &scene.fluid.coupling.drag).map_err(|e| e.to_string())
}

/// What the coupled run needs besides the coupler: the exchange interval and the liquid.
pub fn exchange_settings(scene: &Scene) -> ExchangeSettings {
    ExchangeSettings {
        interval: scene.fluid.coupling.interval.map(u64::from),
        density: scene.fluid.density,
        viscosity: scene.fluid.viscosity,
    }
}

/// G, Pa/m: the mean pressure gradient imposed along the periodic axes. For `mixture_weight`,
/// ρ_mix g there, ρ_mix = (particle mass + ρf0 × the volume they leave) / box volume of the
/// initial particles (particles a run inserts or deletes later do not change it).
pub fn mean_pressure_gradient(scene: &Scene) -> Vec3 {
    match scene.fluid.mean_pressure_gradient {
        MeanPressureGradient::None => Vec3::zeros(),
        MeanPressureGradient::Fixed(g) => g,
        MeanPressureGradient::MixtureWeight => {
            let size = scene.domain_max - scene.domain_min;
            let volume = size.x * size.y * size.z;
            let p = &scene.particles;
            let (mut mass, mut solid) = (0.0, 0.0);
            for k in 0..p.len() {
                let v = std::f64::consts::PI * p.diameter[k].powi(3) / 6.0;
                solid += v;
                mass += v * scene.materials[p.material[k] as usize].density;
            }
            let rho_mix = (mass + scene.fluid.density * (volume - solid)) / volume;
            let periodic = scene.periodic();
            Vec3::from_fn(|a, _| if periodic[a] { rho_mix * scene.gravity[a] } else { 0.0 })
        }
    }
}

/// The weakly-compressible solver's configuration.
pub fn wc_config(scene: &Scene) -> WcConfig {
    let f = &scene.fluid;
    let mut inlets = Vec::new();
    let mut walls = [[WallBc::STILL; 2]; 3];
    for (axis, sides) in f.faces.iter().enumerate() {
        for (side, face) in sides.iter().enumerate() {
            walls[axis][side] = match face {
                FluidFace::NoSlip => WallBc::STILL,
                FluidFace::FreeSlip => WallBc::FreeSlip,
                FluidFace::Periodic => WallBc::Periodic,
                FluidFace::PressureOutlet { pressure } => WallBc::Outlet { pressure: *pressure },
                FluidFace::VelocityInlet(v) => {
                    // The case file checks that the velocity is normal to the face.
                    inlets.push(InletBc {
                        axis,
                        upper: side == 1,
                        velocity: VelocitySchedule {
                            rows: v.rows.iter().map(|&(t, u)| (t, u[axis])).collect(),
                            linear: v.linear,
                        },
                    });
                    WallBc::Inlet
                }
            };
        }
    }
    WcConfig {
        rho0: f.density,
        p0: f.pressure,
        n: f.tait_exponent,
        sound_speed: f.sound_speed,
        mu_s: f.viscosity,
        mu_b: f.bulk_viscosity,
        gravity: scene.gravity,
        cfl: f.cfl,
        dt: f.dt,
        walls,
        inlets,
        outlet: match f.outlet {
            OutletTreatment::Characteristic { relaxation } => OutletBc::Characteristic { relaxation },
            OutletTreatment::FixedPressure => OutletBc::FixedPressure,
        },
        max_mach: f.max_mach,
        mean_pressure_gradient: mean_pressure_gradient(scene),
    }
}

/// The weakly-compressible solver of a case, at hydrostatic rest.
pub fn wc_solver(scene: &Scene) -> Result<WcSolver, String> {
    let f = &scene.fluid;
    if f.grading != [1.0; 3] {
        // A case for OpenFOAM run with --fluid wc: the case file's own check cannot see this.
        return Err(format!(
            "[fluid] grading = {:?} makes a graded mesh, which only the OpenFOAM back-end solves; the weakly-compressible solver needs uniform cells: run with --fluid openfoam, or remove grading",
            f.grading
        ));
    }
    let mesh = RectilinearMesh::uniform(scene.domain_min, scene.domain_max, f.cells);
    let mut solver = WcSolver::new(mesh, wc_config(scene)).map_err(|e| e.to_string())?;
    solver.set_hydrostatic().map_err(|e| e.to_string())?;
    Ok(solver)
}

/// The OpenFOAM case of a case file, for exchanges every `coupling_dt` until `end_time`.
pub fn openfoam_case(scene: &Scene, coupling_dt: f64, end_time: f64) -> Result<CaseSpec, String> {
    if !(coupling_dt.is_finite() && coupling_dt > 0.0) {
        return Err(format!(
            "the coupling dt must be a positive number of seconds, got {coupling_dt}"
        ));
    }
    if !(end_time.is_finite() && end_time > 0.0) {
        return Err(format!(
            "the end time must be a positive number of seconds, got {end_time}"
        ));
    }
    let f = &scene.fluid;
    let mut faces: [[FacePatch; 2]; 3] = std::array::from_fn(|_| [FacePatch::NoSlip, FacePatch::NoSlip]);
    for (axis, sides) in f.faces.iter().enumerate() {
        for (side, face) in sides.iter().enumerate() {
            faces[axis][side] = match face {
                FluidFace::NoSlip => FacePatch::NoSlip,
                FluidFace::FreeSlip => FacePatch::Slip,
                FluidFace::Periodic => FacePatch::Cyclic,
                FluidFace::VelocityInlet(v) => FacePatch::VelocityInlet {
                    rows: v.rows.clone(),
                    linear: v.linear,
                },
                FluidFace::PressureOutlet { pressure } => {
                    // p_rgh is uniform on the face only where g·h is: OpenFOAM's fixedValue
                    // here is one number, and prghPressure needs a density field cfddemFoam's
                    // kinematic equations do not have.
                    let g = scene.gravity;
                    if (0..3).any(|b| b != axis && g[b] != 0.0) {
                        return Err(format!(
                            "the pressure outlet on the {}{} face lies along gravity {:?} m/s²: the OpenFOAM back-end writes an outlet only on a face gravity is normal to (or without gravity), where the hydrostatic pressure is the same over the face; put the outlet on a face gravity is normal to, or run this case with --fluid wc",
                            ["x", "y", "z"][axis],
                            if side == 1 { "+" } else { "-" },
                            [g[0], g[1], g[2]]
                        ));
                    }
                    FacePatch::PressureOutlet { pressure: *pressure }
                }
            };
        }
    }
    let g_mean = mean_pressure_gradient(scene);
    for a in 0..3 {
        // The case file refuses this already; a scene built in code must not slip through.
        if g_mean[a] != 0.0 && faces[a][0] != FacePatch::Cyclic {
            return Err(format!(
                "[fluid] mean_pressure_gradient {:?} Pa/m: a mean gradient is imposed only along periodic axes ({} is not)",
                [g_mean.x, g_mean.y, g_mean.z],
                ["x", "y", "z"][a]
            ));
        }
    }
    Ok(CaseSpec {
        min: scene.domain_min,
        max: scene.domain_max,
        cells: f.cells,
        grading: f.grading,
        gravity: scene.gravity,
        density: f.density,
        viscosity: f.viscosity,
        p0: f.pressure,
        mean_pressure_gradient: g_mean,
        faces,
        dt: coupling_dt,
        end_time,
        write_interval: aligned_write_interval(scene.time.output_interval, coupling_dt, end_time),
        start: None,
    })
}

/// How cfddemFoam runs a case on `np` ranks with exchanges every `coupling_dt`.
pub fn openfoam_start(scene: &Scene, np: usize, coupling_dt: f64) -> Result<StartSpec, String> {
    Ok(StartSpec {
        case: openfoam_case(scene, coupling_dt, scene.time.end)?,
        np,
        semi_implicit: scene.fluid.coupling.semi_implicit,
    })
}

/// DEM steps between two OpenFOAM writes of a case (see `setup::write_interval_steps`).
pub fn openfoam_write_interval_steps(scene: &Scene, dt: f64, interval: u64) -> u64 {
    setup::write_interval_steps(scene.time.output_interval, dt, interval)
}

/// The fluid side of a fresh coupled run on `backend`: the solver built from the case and
/// coupled to the world's particles (the first exchange). `case_dir` and `np` are OpenFOAM's.
pub fn coupled_fluid(
    scene: &Scene,
    backend: FluidBackend,
    world: &mut DemWorld,
    case_dir: &Path,
    np: usize,
) -> Result<Option<CoupledFluid>, CouplingFailure> {
    let coupler = coupler(scene).map_err(CouplingFailure::Setup)?;
    let settings = exchange_settings(scene);
    let fluid: Box<dyn FluidSolver> = match backend {
        FluidBackend::None => return Ok(None),
        FluidBackend::Wc => Box::new(wc_solver(scene).map_err(CouplingFailure::Setup)?),
        FluidBackend::OpenFoam => {
            // The interval the wc back-end would choose for this case (its acoustic cap
            // included), although OpenFOAM's liquid is incompressible: a comparison of the two
            // back-ends then differs in the fluid method only, not in how often they exchange.
            let interval = settings.interval.unwrap_or_else(|| {
                coupled_fluid::auto_interval(world, 0.0, initial_wc_crossing_time(scene, world), settings.viscosity)
            });
            let start = openfoam_start(scene, np, interval as f64 * world.state.dt).map_err(CouplingFailure::Setup)?;
            let fluid = setup::start(&start, case_dir).map_err(CouplingFailure::Setup)?;
            let settings = ExchangeSettings {
                interval: Some(interval),
                ..settings
            };
            return CoupledFluid::new(coupler, &settings, world, Box::new(fluid)).map(Some);
        }
    };
    CoupledFluid::new(coupler, &settings, world, fluid).map(Some)
}

/// The fluid side of a restarted run on `backend` at `time`, from the checkpoint's fluid state
/// `state` and exchange interval (no exchange: the particles hold the last one's forces).
#[allow(clippy::too_many_arguments)]
pub fn restored_coupled_fluid(
    scene: &Scene,
    backend: FluidBackend,
    state: &[u8],
    time: f64,
    interval: u64,
    dem_dt: f64,
    case_dir: &Path,
    np: usize,
) -> Result<Option<CoupledFluid>, CouplingFailure> {
    let coupler = coupler(scene).map_err(CouplingFailure::Setup)?;
    let settings = exchange_settings(scene);
    let fluid: Box<dyn FluidSolver> = match backend {
        FluidBackend::None => return Ok(None),
        FluidBackend::Wc => {
            let mut fluid = wc_solver(scene).map_err(CouplingFailure::Setup)?;
            fluid
                .restore_state(state)
                .map_err(|e| CouplingFailure::Setup(e.to_string()))?;
            Box::new(fluid)
        }
        FluidBackend::OpenFoam => {
            let coupling_dt = interval as f64 * dem_dt;
            let start = openfoam_start(scene, np, coupling_dt).map_err(CouplingFailure::Setup)?;
            let fluid = setup::restart(&start, case_dir, state).map_err(CouplingFailure::Setup)?;
            if (fluid.time() - time).abs() > 1e-6 * coupling_dt {
                return Err(CouplingFailure::Setup(format!(
                    "the OpenFOAM state is at t = {:.10e} s, the checkpoint at {time:.10e} s",
                    fluid.time()
                )));
            }
            Box::new(fluid)
        }
    };
    Ok(Some(CoupledFluid::restored(coupler, &settings, fluid, interval)))
}

/// The bed recorder of a case whose column has one velocity inlet (the distributor) and a
/// pressure outlet on the opposite face; None for any other case (closed boxes keep their
/// outputs).
pub fn bed_recorder(scene: &Scene) -> Option<BedRecorder> {
    let f = &scene.fluid;
    let mut inlets = (0..6).filter_map(|k| match &f.faces[k / 2][k % 2] {
        FluidFace::VelocityInlet(v) => Some((k / 2, k % 2 == 1, v)),
        _ => None,
    });
    let (axis, upper, v) = inlets.next()?;
    if inlets.next().is_some() || !matches!(f.faces[axis][usize::from(!upper)], FluidFace::PressureOutlet { .. }) {
        return None;
    }
    let (lo, hi) = (scene.domain_min, scene.domain_max);
    let side = |a: usize| hi[a] - lo[a];
    let sign = if upper { -1.0 } else { 1.0 };
    Some(BedRecorder::new(
        BedColumn {
            axis,
            inlet_upper: upper,
            inlet: if upper { hi[axis] } else { lo[axis] },
            length: side(axis),
            area: side((axis + 1) % 3) * side((axis + 2) % 3),
            hydraulic_diameter: crate::output::bed::hydraulic_diameter(side((axis + 1) % 3), side((axis + 2) % 3)),
            schedule: VelocitySchedule {
                rows: v.rows.iter().map(|&(t, u)| (t, sign * u[axis])).collect(),
                linear: v.linear,
            },
            fluid_density: f.density,
            viscosity: f.viscosity,
            gravity: scene.gravity.norm(),
        },
        scene.time.end,
    ))
}

/// The acoustic cell-crossing time of the wc back-end for this case at the initial ε (as
/// `CoupledFluid::new` finds it for that back-end), or None if the case cannot run on it.
fn initial_wc_crossing_time(scene: &Scene, world: &DemWorld) -> Option<f64> {
    let mut wc = wc_solver(scene).ok()?;
    let mut c = coupler(scene).ok()?;
    c.update_void_fraction(wc.mesh(), &world.state.particles).ok()?;
    wc.set_initial_void_fraction(c.void_fraction().eps()).ok()?;
    wc.acoustic_crossing_time()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Vec3;
    use crate::scene::load_str;

    const CASE: &str = r#"
[domain]
min = [0.0, -0.01, 0.0]
max = [0.02, 0.01, 0.06]
wall_material = "glass"
[[materials]]
name = "glass"
density = 2500.0
youngs_modulus = 5.0e6
poisson_ratio = 0.3
restitution = 0.9
friction = 0.3
[[particles.list]]
material = "glass"
diameter = 0.001
position = [0.01, 0.0, 0.03]
[time]
end = 0.5
dt = "auto"
output_interval = 0.05
[fluid]
backend = "openfoam"
cells = [8, 6, 24]
density = 998.0
viscosity = 1.002e-3
pressure = 101325.0
walls = "free_slip"
"#;

    #[test]
    fn the_openfoam_case_follows_the_case_file() {
        let scene = load_str(CASE, Path::new("/tmp/of-case/case.toml")).unwrap();
        let s = openfoam_case(&scene, 2.5e-4, 0.5).unwrap();
        assert_eq!(
            (s.min, s.max, s.cells),
            (scene.domain_min, scene.domain_max, [8, 6, 24])
        );
        assert_eq!((s.density, s.viscosity, s.p0), (998.0, 1.002e-3, 101325.0));
        assert!(s.faces.iter().flatten().all(|f| *f == FacePatch::Slip));
        assert_eq!((s.dt, s.end_time, s.write_interval), (2.5e-4, 0.5, 0.05));
        assert!(openfoam_case(&scene, 0.0, 0.5).is_err());
        assert!(openfoam_case(&scene, 1e-3, f64::NAN).is_err());
    }

    #[test]
    fn open_and_periodic_faces_become_patches_and_a_sideways_outlet_is_refused() {
        let faces = "[faces.z_min]\nfluid = \"velocity_inlet\"\nschedule = [[0.0, 0.0, 0.0, 0.001], [1.0, 0.0, 0.0, 0.002]]\nbetween = \"step\"\n[faces.z_max]\nfluid = \"pressure_outlet\"\npressure = 101000.0\n[faces.x_min]\nfluid = \"periodic\"\n[faces.x_max]\nfluid = \"periodic\"\n";
        let text = CASE.replace(
            "wall_material",
            "box_walls = [\"y-\", \"y+\", \"z-\", \"z+\"]\nwall_material",
        ) + faces;
        let scene = load_str(&text, Path::new("/tmp/of-case/case.toml")).unwrap();
        let s = openfoam_case(&scene, 2.5e-4, 0.5).unwrap();
        assert_eq!(s.faces[0], [FacePatch::Cyclic, FacePatch::Cyclic]);
        assert_eq!(s.faces[1], [FacePatch::Slip, FacePatch::Slip]);
        assert_eq!(
            s.faces[2][0],
            FacePatch::VelocityInlet {
                rows: vec![(0.0, Vec3::new(0.0, 0.0, 0.001)), (1.0, Vec3::new(0.0, 0.0, 0.002))],
                linear: false
            }
        );
        assert_eq!(s.faces[2][1], FacePatch::PressureOutlet { pressure: 101000.0 });

        // An outlet on a side face: g.h varies over it.
        let sideways = CASE.to_string()
            + "[faces.z_min]\nfluid = \"velocity_inlet\"\nvelocity = [0.0, 0.0, 0.001]\n[faces.x_max]\nfluid = \"pressure_outlet\"\n";
        let scene = load_str(&sideways, Path::new("/tmp/of-case/case.toml")).unwrap();
        let e = openfoam_case(&scene, 2.5e-4, 0.5).unwrap_err();
        assert!(
            e.contains("x+") && e.contains("gravity") && e.contains("--fluid wc"),
            "{e}"
        );
    }

    #[test]
    fn the_mean_gradient_reaches_the_openfoam_case_only_along_periodic_axes() {
        let text = CASE.to_string() + "[faces.x_min]\nfluid = \"periodic\"\n[faces.x_max]\nfluid = \"periodic\"\n";
        let text = text.replace("[fluid]\n", "[fluid]\nmean_pressure_gradient = [-80.0, 0.0, 0.0]\n");
        let mut scene = load_str(&text, Path::new("/tmp/of-case/case.toml")).unwrap();
        let s = openfoam_case(&scene, 2.5e-4, 0.5).unwrap();
        assert_eq!(s.mean_pressure_gradient, Vec3::new(-80.0, 0.0, 0.0));
        // A scene edited in code past the case file's check.
        scene.fluid.mean_pressure_gradient = MeanPressureGradient::Fixed(Vec3::new(0.0, 0.0, 5.0));
        let e = openfoam_case(&scene, 2.5e-4, 0.5).unwrap_err();
        assert!(e.contains("only along periodic axes (z is not)"), "{e}");
    }
}

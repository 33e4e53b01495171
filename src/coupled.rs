//! The coupled run: DEM sub-cycles inside each fluid step, the coupling in between
//! (physics.md §2). Explicit exchange: the fluid forces on the particles are held over the k DEM
//! steps of one coupling interval; the fluid then advances over the same interval with ε
//! blended from its old to its new value and the per-cell momentum source, which is minus the
//! sum of the particle forces (Newton's third law).

use crate::coupling::{
    CellScalar, Coupler, CouplerSettings, ExchangeReport, FieldSampling, FluidFields, VoidFractionMethod,
};
use crate::fluid::{FluidSolver, WallBc, WcConfig, WcSolver};
use crate::mesh::RectilinearMesh;
use crate::scene::{FluidWall, Interpolation, Scene, VoidFractionSpec};

pub fn wc_solver(scene: &Scene) -> Result<WcSolver, String> {
    let f = &scene.fluid;
    let mesh = RectilinearMesh::uniform(scene.domain_min, scene.domain_max, f.cells);
    let wall = |w: FluidWall| match w {
        FluidWall::NoSlip => WallBc::STILL,
        FluidWall::FreeSlip => WallBc::FreeSlip,
    };
    let config = WcConfig {
        rho0: f.density,
        p0: f.pressure,
        n: f.tait_exponent,
        sound_speed: f.sound_speed,
        mu_s: f.viscosity,
        mu_b: f.bulk_viscosity,
        gravity: scene.gravity,
        cfl: f.cfl,
        dt: f.dt,
        walls: f.walls.map(|a| a.map(wall)),
        max_mach: f.max_mach,
    };
    let mut solver = WcSolver::new(mesh, config).map_err(|e| e.to_string())?;
    solver.set_hydrostatic().map_err(|e| e.to_string())?;
    Ok(solver)
}

pub fn coupler(scene: &Scene) -> Result<Coupler, String> {
    let c = &scene.fluid.coupling;
    let settings = CouplerSettings {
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
    };
    Coupler::with_law_name(settings, &c.drag).map_err(|e| e.to_string())
}

/// One exchange: ε and the fluid forces on the particles from the fluid's current fields, then
/// the fluid's sources for its next advance.
pub fn exchange(
    coupler: &mut Coupler,
    mesh: &RectilinearMesh,
    fluid: &mut dyn FluidSolver,
    particles: &mut crate::dem::Particles,
    rho: f64,
    mu: f64,
) -> Result<ExchangeReport, String> {
    let fields = FluidFields {
        velocity: fluid.velocity(),
        grad_p: fluid.pressure_gradient(),
        div_tau: fluid.viscous_stress_divergence(),
        density: CellScalar::Uniform(rho),
        viscosity: CellScalar::Uniform(mu),
    };
    let report = coupler.exchange(mesh, particles, &fields).map_err(|e| e.to_string())?;
    fluid.set_void_fraction(coupler.void_fraction().eps());
    fluid.set_exchange(coupler.fields());
    Ok(report)
}

//! The coupled run: DEM sub-cycles inside each fluid step, the coupling in between
//! (docs/physics.md §2). Explicit exchange: the fluid forces on the particles are held over the
//! k DEM steps of one coupling interval; the fluid then advances over the same interval with ε
//! blended from its old to its new value and the per-cell momentum source, which is minus the
//! sum of the particle forces (Newton's third law).

use crate::coupling::{
    faults, CellScalar, Coupler, CouplerSettings, ExchangeReport, FieldSampling, FluidFields, VoidFractionMethod,
};
use crate::fluid::{FluidSolver, WallBc, WcConfig, WcSolver};
use crate::mesh::{RectilinearMesh, Vec3};
use crate::scene::{FluidWall, Interpolation, Scene, VoidFractionSpec};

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

/// The fluid side of a coupled run, whatever the back-end: the solver and the coupling,
/// exchanging every `interval` DEM steps (DEM sub-cycling).
pub struct Coupling {
    pub fluid: Box<dyn FluidSolver>,
    /// The fluid's mesh, kept here so that no exchange copies it.
    pub mesh: RectilinearMesh,
    pub coupler: Coupler,
    /// DEM steps per exchange.
    pub interval: u64,
    rho: f64,
    mu: f64,
    /// Wall seconds spent in the coupling (void fraction, forces, sources) and in the fluid.
    pub coupling_seconds: f64,
    pub fluid_seconds: f64,
    /// The last exchange's totals (Newton's third law check).
    pub last_report: ExchangeReport,
    /// The external force and torque before an exchange (reused buffers).
    old_force: Vec<Vec3>,
    old_torque: Vec<Vec3>,
}

/// What stopped a coupled step: bad set-up (exit 2) or a numerical fault (exit 3).
#[derive(Debug)]
pub enum CouplingFailure {
    Setup(String),
    Fault(String),
}

/// DEM steps per exchange when the case says `auto`. The exchange must resolve the particles'
/// response to the fluid, not the fluid's acoustics: at least one fluid step (the DEM sub-cycles
/// inside it), and up to 2 % of the shortest Stokes response time τ = m/(3πμd) (the drag of a
/// dense suspension shortens it several-fold), capped at 50 DEM steps as CFD-DEM practice
/// does. The fluid sub-steps at its own stable Δt inside a longer interval. For the shipped
/// segregation case this is far more than the 8 DEM steps of one fluid step: the coupling work
/// (void fraction, forces) then costs several times less.
///
/// A compressible fluid adds one limit: the interval stays within the time sound takes to cross
/// a cell, Δx/c (`acoustic_crossing_time`). The explicit exchange holds the particles' force on
/// the fluid for the whole interval; held longer than a cell's acoustic time, that delayed
/// feedback pumps the acoustic modes. Measured on segregation-small at c0 = 12 m/s (Δx/c =
/// 20 DEM steps): stable at 20 and 30 steps, growing at 40, blown up (Mach > 0.1) at 50.
///
/// The crossing time is the fluid's at the initial ε (`Coupling::with_interval`): sound runs at
/// c/√ε in the particle-laden liquid (20 % faster than c0 in the segregation case), and the
/// cap is 5 % below it. The wc back-end sub-steps at CFL·Δx/(c + |u|), half the crossing time
/// at its CFL of 0.5: an interval of exactly the crossing time takes three sub-steps as soon as
/// |u| or c grows by a hair, two within the 5 %. On the shipped segregation case this gives 25
/// DEM steps per exchange and 2.25 sub-steps each over its first 0.05 s.
pub fn auto_interval(world: &crate::dem::DemWorld, fluid_dt: f64, acoustic_time: Option<f64>, mu: f64) -> u64 {
    const MAX_STEPS: u64 = 50;
    const RESPONSE_FRACTION: f64 = 0.02;
    const ACOUSTIC_MARGIN: f64 = 0.05;
    let p = &world.particles;
    let tau = (0..p.len())
        .map(|i| p.mass[i] / (3.0 * std::f64::consts::PI * mu * 2.0 * p.radius[i]))
        .filter(|t| t.is_finite() && *t > 0.0)
        .fold(f64::INFINITY, f64::min);
    let one_fluid_step = ((fluid_dt / world.dt).floor() as u64).max(1);
    let mut by_response = if tau.is_finite() {
        ((RESPONSE_FRACTION * tau / world.dt).floor() as u64).min(MAX_STEPS)
    } else {
        1
    };
    if let Some(t) = acoustic_time {
        by_response = by_response.min((t * (1.0 - ACOUSTIC_MARGIN) / world.dt).floor() as u64);
    }
    one_fluid_step.max(by_response).max(1)
}

/// The acoustic cell-crossing time of the wc back-end for this scene at the initial ε (as
/// `Coupling::with_interval` finds it for that back-end), or None if the case cannot run on it.
fn initial_wc_crossing_time(scene: &Scene, world: &crate::dem::DemWorld) -> Option<f64> {
    let mut wc = wc_solver(scene).ok()?;
    let mut c = coupler(scene).ok()?;
    c.update_void_fraction(wc.mesh(), &world.particles).ok()?;
    wc.set_initial_void_fraction(c.void_fraction().eps()).ok()?;
    wc.acoustic_crossing_time()
}

impl Coupling {
    /// Couples `fluid` to the world's particles: the first exchange (ε and forces from the
    /// fluid's initial state), with ε given to the fluid as its initial void fraction.
    pub fn new(
        scene: &Scene,
        world: &mut crate::dem::DemWorld,
        fluid: Box<dyn FluidSolver>,
    ) -> Result<Self, CouplingFailure> {
        let interval = scene.fluid.coupling.interval.map(u64::from);
        Coupling::with_interval(scene, world, fluid, interval)
    }

    /// As [`Coupling::new`] with a given number of DEM steps per exchange, or (None)
    /// `auto_interval` from the fluid's limits once it knows the initial ε: its acoustic speed
    /// c/√ε is higher where particles are (by 20 % in the segregation case).
    pub fn with_interval(
        scene: &Scene,
        world: &mut crate::dem::DemWorld,
        mut fluid: Box<dyn FluidSolver>,
        interval: Option<u64>,
    ) -> Result<Self, CouplingFailure> {
        let mut coupler = coupler(scene).map_err(CouplingFailure::Setup)?;
        let (rho, mu) = (scene.fluid.density, scene.fluid.viscosity);
        let mesh = fluid.mesh().clone();
        // ε first, so that a solver whose fields only exist once it knows ε (OpenFOAM's INIT
        // reply: the hydrostatic ∇p) gives the first exchange its real fields.
        coupler
            .update_void_fraction(&mesh, &world.particles)
            .map_err(|e| CouplingFailure::Setup(e.to_string()))?;
        // Over-packed at the start is the case's doing: a set-up error, not a numerical fault.
        faults::check_void_fraction(&mesh, coupler.void_fraction(), world.time)
            .map_err(|m| CouplingFailure::Setup(format!("the initial particles: {m}")))?;
        fluid
            .set_initial_void_fraction(coupler.void_fraction().eps())
            .map_err(|e| CouplingFailure::Setup(e.to_string()))?;
        let interval =
            interval.unwrap_or_else(|| auto_interval(world, fluid.stable_dt(), fluid.acoustic_crossing_time(), mu));
        let last_report = exchange(&mut coupler, &mesh, &mut *fluid, &mut world.particles, rho, mu)
            .map_err(CouplingFailure::Setup)?;
        Ok(Coupling {
            fluid,
            mesh,
            coupler,
            interval,
            rho,
            mu,
            coupling_seconds: 0.0,
            fluid_seconds: 0.0,
            last_report,
            old_force: Vec::new(),
            old_torque: Vec::new(),
        })
    }

    /// A coupling that continues from a checkpoint: `fluid` holds the restored state and the
    /// particles their external forces of the last exchange, so no exchange happens here (it
    /// would change the state the uninterrupted run had).
    pub fn restored(scene: &Scene, fluid: Box<dyn FluidSolver>, interval: u64) -> Result<Self, CouplingFailure> {
        let coupler = coupler(scene).map_err(CouplingFailure::Setup)?;
        let mesh = fluid.mesh().clone();
        Ok(Coupling {
            fluid,
            mesh,
            coupler,
            interval,
            rho: scene.fluid.density,
            mu: scene.fluid.viscosity,
            coupling_seconds: 0.0,
            fluid_seconds: 0.0,
            last_report: ExchangeReport::default(),
            old_force: Vec::new(),
            old_torque: Vec::new(),
        })
    }

    /// The built-in back-end continuing from the state `bytes` of a checkpoint.
    pub fn wc_restored(scene: &Scene, bytes: &[u8], interval: u64) -> Result<Self, CouplingFailure> {
        let mut fluid = wc_solver(scene).map_err(CouplingFailure::Setup)?;
        fluid
            .restore_state(bytes)
            .map_err(|e| CouplingFailure::Setup(e.to_string()))?;
        Coupling::restored(scene, Box::new(fluid), interval)
    }

    /// The OpenFOAM back-end for this scene: writes the OpenFOAM case into `case_dir` from the
    /// case file, meshes it (and decomposes it for `np` > 1 ranks), starts cfddemFoam and
    /// couples to it. The exchange interval is the case's, or `auto_interval` as for the wc
    /// back-end but without its fluid step limit (cfddemFoam sub-steps at Courant 0.5 inside each exchange).
    pub fn openfoam(
        scene: &Scene,
        world: &mut crate::dem::DemWorld,
        case_dir: &std::path::Path,
        np: usize,
    ) -> Result<Self, CouplingFailure> {
        // The interval the wc back-end would choose for this case (its acoustic cap included),
        // although OpenFOAM's liquid is incompressible: a comparison of the two back-ends then
        // differs in the fluid method only, not in how often the phases exchange.
        let interval = match scene.fluid.coupling.interval {
            Some(k) => k as u64,
            None => auto_interval(
                world,
                0.0,
                initial_wc_crossing_time(scene, world),
                scene.fluid.viscosity,
            ),
        };
        let fluid = crate::fluid::openfoam::setup::start_for_scene(scene, case_dir, np, interval as f64 * world.dt)
            .map_err(CouplingFailure::Setup)?;
        Coupling::with_interval(scene, world, Box::new(fluid), Some(interval))
    }

    /// The OpenFOAM back-end continuing from a checkpoint at `time`: cfddemFoam restarted from
    /// the time directory the checkpoint's `state` names.
    #[allow(clippy::too_many_arguments)]
    pub fn openfoam_restored(
        scene: &Scene,
        case_dir: &std::path::Path,
        np: usize,
        state: &[u8],
        time: f64,
        interval: u64,
        dem_dt: f64,
    ) -> Result<Self, CouplingFailure> {
        let coupling_dt = interval as f64 * dem_dt;
        let fluid = crate::fluid::openfoam::setup::restart_for_scene(scene, case_dir, np, coupling_dt, state)
            .map_err(CouplingFailure::Setup)?;
        if (fluid.time() - time).abs() > 1e-6 * coupling_dt {
            return Err(CouplingFailure::Setup(format!(
                "the OpenFOAM state is at t = {:.10e} s, the checkpoint at {time:.10e} s",
                fluid.time()
            )));
        }
        Coupling::restored(scene, Box::new(fluid), interval)
    }

    /// The built-in weakly-compressible back-end for this scene.
    pub fn wc(scene: &Scene, world: &mut crate::dem::DemWorld) -> Result<Self, CouplingFailure> {
        let fluid = wc_solver(scene).map_err(CouplingFailure::Setup)?;
        Coupling::new(scene, world, Box::new(fluid))
    }

    /// After `steps` DEM steps under the forces of the last exchange: ε at the new particle
    /// positions, the fluid over the same interval with the same (opposite) source, then the next
    /// exchange. Particles and fluid receive equal and opposite momentum over each interval.
    pub fn advance(&mut self, world: &mut crate::dem::DemWorld, steps: u64) -> Result<(), CouplingFailure> {
        let t0 = std::time::Instant::now();
        self.coupler
            .update_void_fraction(&self.mesh, &world.particles)
            .map_err(|e| CouplingFailure::Setup(e.to_string()))?;
        faults::check_void_fraction(&self.mesh, self.coupler.void_fraction(), world.time)
            .map_err(CouplingFailure::Fault)?;
        self.fluid.set_void_fraction(self.coupler.void_fraction().eps());
        let t1 = std::time::Instant::now();
        self.fluid
            .advance(steps as f64 * world.dt)
            .map_err(|e| CouplingFailure::Fault(format!("fluid: {e}")))?;
        let t2 = std::time::Instant::now();
        // Before the exchange spreads a bad value to every particle near it.
        faults::check_fluid_fields(
            &self.mesh,
            self.fluid.velocity(),
            self.fluid.pressure(),
            self.fluid.pressure_gradient(),
            self.fluid.time(),
        )
        .map_err(CouplingFailure::Fault)?;
        self.old_force.clone_from(&world.particles.external_force);
        self.old_torque.clone_from(&world.particles.external_torque);
        self.last_report = exchange(
            &mut self.coupler,
            &self.mesh,
            &mut *self.fluid,
            &mut world.particles,
            self.rho,
            self.mu,
        )
        .map_err(|e| CouplingFailure::Fault(format!("coupling: {e}")))?;
        world.external_replaced(&self.old_force, &self.old_torque);
        self.coupling_seconds += (t1 - t0).as_secs_f64() + t2.elapsed().as_secs_f64();
        self.fluid_seconds += (t2 - t1).as_secs_f64();
        Ok(())
    }

    /// The fluid fields now, as the coupling sees them (ε is the coupler's, the rest the
    /// back-end's), for a VTK frame.
    pub fn fluid_frame(&self) -> crate::output::FluidFrame {
        crate::output::FluidFrame {
            time: self.fluid.time(),
            mesh: self.mesh.clone(),
            void_fraction: self.coupler.void_fraction().eps().to_vec(),
            velocity: self.fluid.velocity().to_vec(),
            pressure: self.fluid.pressure().to_vec(),
            force_density: self.coupler.fields().force_density.clone(),
        }
    }
}

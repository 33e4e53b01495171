//! The coupled run: DEM sub-cycles inside each fluid step, the coupling in between
//! (docs/physics.md §2). Explicit exchange: the fluid forces on the particles are held over the
//! k DEM steps of one coupling interval; the fluid then advances over the same interval with ε
//! blended from its old to its new value and the per-cell momentum source, which is minus the
//! sum of the particle forces (Newton's third law).

use crate::coupling::{faults, CellScalar, Coupler, ExchangeReport, FluidFields};
use crate::dem::DemWorld;
use crate::fluid::FluidSolver;
use crate::mesh::{RectilinearMesh, Vec3};

/// What a coupled run needs besides the coupler: how often the phases exchange and the liquid's
/// density and viscosity (uniform) that the drag laws take.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExchangeSettings {
    /// DEM steps per exchange (None: `auto_interval`).
    pub interval: Option<u64>,
    pub density: f64,
    pub viscosity: f64,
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
pub struct CoupledFluid {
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
/// feedback pumps the acoustic modes: on segregation-small at c0 = 12 m/s (Δx/c = 20 DEM
/// steps) an interval of 20 or 30 steps is stable, one of 40 grows and one of 50 blows up
/// (Mach > 0.1).
///
/// The crossing time is the fluid's at the initial ε (`CoupledFluid::new`): sound runs at
/// c/√ε in the particle-laden liquid (20 % faster than c0 in the segregation case), and the
/// cap is 5 % below it. The wc back-end sub-steps at CFL·Δx/(c + |u|), half the crossing time
/// at its CFL of 0.5: an interval of exactly the crossing time takes three sub-steps as soon as
/// |u| or c grows by a hair, two within the 5 %. On the shipped segregation case this gives 25
/// DEM steps per exchange and 2.25 sub-steps each over its first 0.05 s.
pub fn auto_interval(world: &DemWorld, fluid_dt: f64, acoustic_time: Option<f64>, mu: f64) -> u64 {
    const MAX_STEPS: u64 = 50;
    const RESPONSE_FRACTION: f64 = 0.02;
    const ACOUSTIC_MARGIN: f64 = 0.05;
    let p = &world.state.particles;
    let tau = (0..p.len())
        .map(|i| p.mass[i] / (3.0 * std::f64::consts::PI * mu * 2.0 * p.radius[i]))
        .filter(|t| t.is_finite() && *t > 0.0)
        .fold(f64::INFINITY, f64::min);
    let one_fluid_step = ((fluid_dt / world.state.dt).floor() as u64).max(1);
    let mut by_response = if tau.is_finite() {
        ((RESPONSE_FRACTION * tau / world.state.dt).floor() as u64).min(MAX_STEPS)
    } else {
        1
    };
    if let Some(t) = acoustic_time {
        by_response = by_response.min((t * (1.0 - ACOUSTIC_MARGIN) / world.state.dt).floor() as u64);
    }
    one_fluid_step.max(by_response).max(1)
}

impl CoupledFluid {
    /// Couples `fluid` to the world's particles: the first exchange (ε and forces from the
    /// fluid's initial state), with ε given to the fluid as its initial void fraction. Without
    /// an interval, `auto_interval` chooses one from the fluid's limits once it knows the
    /// initial ε: its acoustic speed c/√ε is higher where particles are (by 20 % in the
    /// segregation case).
    pub fn new(
        mut coupler: Coupler,
        settings: &ExchangeSettings,
        world: &mut DemWorld,
        mut fluid: Box<dyn FluidSolver>,
    ) -> Result<Self, CouplingFailure> {
        let (rho, mu) = (settings.density, settings.viscosity);
        let mesh = fluid.mesh().clone();
        // ε first, so that a solver whose fields only exist once it knows ε (OpenFOAM's INIT
        // reply: the hydrostatic ∇p) gives the first exchange its real fields.
        coupler
            .update_void_fraction(&mesh, &world.state.particles)
            .map_err(|e| CouplingFailure::Setup(e.to_string()))?;
        // Over-packed at the start is the case's doing: a set-up error, not a numerical fault.
        faults::check_void_fraction(&mesh, coupler.void_fraction(), world.state.time)
            .map_err(|m| CouplingFailure::Setup(format!("the initial particles: {m}")))?;
        fluid
            .set_initial_void_fraction(coupler.void_fraction().eps())
            .map_err(|e| CouplingFailure::Setup(e.to_string()))?;
        let interval = settings
            .interval
            .unwrap_or_else(|| auto_interval(world, fluid.stable_dt(), fluid.acoustic_crossing_time(), mu));
        let last_report = exchange(&mut coupler, &mesh, &mut *fluid, &mut world.state.particles, rho, mu)
            .map_err(CouplingFailure::Setup)?;
        Ok(CoupledFluid {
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
    pub fn restored(coupler: Coupler, settings: &ExchangeSettings, fluid: Box<dyn FluidSolver>, interval: u64) -> Self {
        let mesh = fluid.mesh().clone();
        CoupledFluid {
            fluid,
            mesh,
            coupler,
            interval,
            rho: settings.density,
            mu: settings.viscosity,
            coupling_seconds: 0.0,
            fluid_seconds: 0.0,
            last_report: ExchangeReport::default(),
            old_force: Vec::new(),
            old_torque: Vec::new(),
        }
    }

    /// After `steps` DEM steps under the forces of the last exchange: ε at the new particle
    /// positions, the fluid over the same interval with the same (opposite) source, then the next
    /// exchange. Particles and fluid receive equal and opposite momentum over each interval.
    pub fn advance(&mut self, world: &mut DemWorld, steps: u64) -> Result<(), CouplingFailure> {
        let t0 = std::time::Instant::now();
        self.coupler
            .update_void_fraction(&self.mesh, &world.state.particles)
            .map_err(|e| CouplingFailure::Setup(e.to_string()))?;
        faults::check_void_fraction(&self.mesh, self.coupler.void_fraction(), world.state.time)
            .map_err(CouplingFailure::Fault)?;
        self.fluid.set_void_fraction(self.coupler.void_fraction().eps());
        let t1 = std::time::Instant::now();
        self.fluid
            .advance(steps as f64 * world.state.dt)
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
        self.old_force.clone_from(&world.state.particles.external_force);
        self.old_torque.clone_from(&world.state.particles.external_torque);
        self.last_report = exchange(
            &mut self.coupler,
            &self.mesh,
            &mut *self.fluid,
            &mut world.state.particles,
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

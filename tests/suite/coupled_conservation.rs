//! Conservation and balance of the coupled system (issue 3 §4), through the real coupled loop
//! (`coupled_fluid::CoupledFluid`: DEM sub-cycling, void fraction, forces, wc fluid):
//! - total fluid mass in a closed box to 1e-12 relative while particles settle through it;
//! - every exchange, the momentum the fluid gains is minus what the particles gain (periodic
//!   fluid, no gravity: the total momentum of both phases stays constant to round-off);
//! - a neutrally buoyant particle in fluid at rest stays at rest (and a 1 % heavier one, the
//!   control, does not);
//! - a fixed bed at uniform ε with Gidaspow drag gives the Ergun pressure drop within 5 %.

use cfddem::assemble;
use cfddem::coupled_fluid::CoupledFluid as Coupling;
use cfddem::dem::DemWorld;
use cfddem::fluid::{FluidSolver, WallBc, WcConfig, WcSolver};
use cfddem::mesh::{RectilinearMesh, Vec3};
use cfddem::scene::{load_str, Scene};
use std::path::Path;

fn scene(text: &str) -> Scene {
    load_str(text, Path::new("test/case.toml")).unwrap_or_else(|e| panic!("{e}"))
}

fn water_case(extra_particles: &str, g: f64, cells: [usize; 3], size: [f64; 3], c0: f64, coupling: &str) -> String {
    format!(
        r#"name = "t"
seed = 7
[domain]
min = [0.0, 0.0, 0.0]
max = [{}, {}, {}]
gravity = [0.0, 0.0, {g}]
wall_material = "glass"
[[materials]]
name = "glass"
density = 2500.0
youngs_modulus = 5.0e6
poisson_ratio = 0.3
restitution = 0.9
friction = 0.3
{extra_particles}
[time]
end = 1.0
dt = "auto"
output_interval = 0.1
[fluid]
backend = "wc"
cells = [{}, {}, {}]
density = 1000.0
viscosity = 1.0e-3
sound_speed = {c0}
[fluid.coupling]
{coupling}
"#,
        size[0], size[1], size[2], cells[0], cells[1], cells[2]
    )
}

/// Runs the coupled loop to `end`, calling `check` after every exchange.
fn run(world: &mut DemWorld, c: &mut Coupling, end: f64, mut check: impl FnMut(&DemWorld, &Coupling)) {
    world.compute_forces();
    let total = (end / world.state.dt).round() as u64;
    let mut last = 0;
    while world.state.steps < total {
        world.step();
        if world.state.steps - last == c.interval {
            c.advance(world, world.state.steps - last)
                .unwrap_or_else(|e| panic!("{e:?}"));
            last = world.state.steps;
            check(world, c);
        }
    }
}

/// The case's coupling with its own wc solver.
fn wc_coupling(s: &Scene, world: &mut DemWorld) -> Coupling {
    let fluid = assemble::wc_solver(s).unwrap();
    coupling_with(s, world, fluid)
}

/// The case's coupling with the solver `fluid` (the first exchange made).
fn coupling_with(s: &Scene, world: &mut DemWorld, fluid: WcSolver) -> Coupling {
    let coupler = assemble::coupler(s).unwrap();
    Coupling::new(coupler, &assemble::exchange_settings(s), world, Box::new(fluid)).unwrap_or_else(|e| panic!("{e:?}"))
}

fn particle_momentum(w: &DemWorld) -> Vec3 {
    let p = &w.state.particles;
    (0..p.len()).fold(Vec3::zeros(), |s, i| s + p.velocity[i] * p.mass[i])
}

#[test]
fn fluid_mass_in_a_closed_box_is_conserved_to_1e_12() {
    let fill = r#"[[particles.fill]]
region_min = [0.0, 0.0, 0.004]
region_max = [0.006, 0.006, 0.012]
[[particles.fill.species]]
material = "glass"
count = 300
diameter = 0.0005"#;
    let s = scene(&water_case(
        fill,
        -9.81,
        [6, 6, 12],
        [0.006, 0.006, 0.012],
        2.0,
        "void_fraction = \"divided\"",
    ));
    let mut world = assemble::dem_world(&s, s.time_step()).unwrap();
    let mut c = wc_coupling(&s, &mut world);
    let m0 = c.fluid.total_mass();
    let mut worst: f64 = 0.0;
    let z_start = world.state.particles.position.iter().map(|x| x.z).sum::<f64>();
    run(&mut world, &mut c, 0.1, |_, c| {
        worst = worst.max((c.fluid.total_mass() / m0 - 1.0).abs())
    });
    let z_end = world.state.particles.position.iter().map(|x| x.z).sum::<f64>();
    // The particles did move through the fluid (ε changed everywhere they went).
    assert!((z_start - z_end) / 300.0 > 0.5e-3, "particles barely moved");
    assert!(worst < 1e-12, "fluid mass drifted by {worst:.2e} (relative)");
}

#[test]
fn every_exchange_gives_the_fluid_minus_the_particles_momentum() {
    // Twenty particles in the middle of a fully periodic fluid, no gravity, moving at a few cm/s:
    // the particle-fluid forces are the only forces, so P_particles + P_fluid must stay fixed.
    let mut list = String::new();
    for k in 0..20 {
        let (i, j, l) = (k % 3, (k / 3) % 3, k / 9);
        list += &format!(
            "[[particles.list]]\nmaterial = \"glass\"\ndiameter = 0.0006\nposition = [{}, {}, {}]\nvelocity = [{}, {}, {}]\n",
            0.003 + 0.0012 * i as f64,
            0.003 + 0.0012 * j as f64,
            0.003 + 0.0012 * l as f64,
            0.02 * ((k * 7 % 5) as f64 - 2.0),
            0.015 * ((k * 3 % 4) as f64 - 1.5),
            0.03 * ((k % 3) as f64 - 1.0),
        );
    }
    let s = scene(&water_case(
        &list,
        0.0,
        [8, 8, 8],
        [0.008, 0.008, 0.008],
        2.0,
        "void_fraction = \"divided\"",
    ));
    let mut world = assemble::dem_world(&s, s.time_step()).unwrap();
    let fluid = periodic_solver(&s, Vec3::zeros());
    let mut c = coupling_with(&s, &mut world, fluid);
    let p0 = particle_momentum(&world) + c.fluid.total_momentum();
    let scale: f64 = (0..world.state.particles.len())
        .map(|i| world.state.particles.mass[i] * world.state.particles.velocity[i].norm())
        .sum();
    let (mut worst, mut worst_newton, mut exchanges): (f64, f64, u32) = (0.0, 0.0, 0);
    run(&mut world, &mut c, 0.02, |w, c| {
        let p = particle_momentum(w) + c.fluid.total_momentum();
        worst = worst.max((p - p0).norm() / scale);
        let r = &c.last_report;
        worst_newton = worst_newton.max((r.total_force_on_particles + r.total_force_on_fluid).norm());
        exchanges += 1;
    });
    // The drag did work: the particles lost a good part of their momentum magnitude to the fluid.
    let scale_end: f64 = (0..world.state.particles.len())
        .map(|i| world.state.particles.mass[i] * world.state.particles.velocity[i].norm())
        .sum();
    assert!(
        scale_end < 0.9 * scale,
        "drag too weak to test anything ({scale_end:.3e} of {scale:.3e})"
    );
    assert!(exchanges > 10);
    assert!(worst < 1e-12, "total momentum changed by {worst:.2e} of Σ m|v|");
    assert!(worst_newton < 1e-15, "per-exchange force sum {worst_newton:.2e} N");
}

fn periodic_solver(s: &Scene, gravity: Vec3) -> WcSolver {
    let cfg = WcConfig {
        gravity,
        walls: [[WallBc::Periodic; 2]; 3],
        ..assemble::wc_config(s)
    };
    WcSolver::new(RectilinearMesh::uniform(s.domain_min, s.domain_max, s.fluid.cells), cfg).unwrap()
}

/// Largest speed of the one particle over 0.5 s when it is `excess` denser than the fluid at
/// its starting point.
fn single_particle_speed(excess: f64) -> (f64, f64) {
    let one = r#"[[particles.list]]
material = "glass"
diameter = 0.001
position = [0.00525, 0.00525, 0.00825]"#;
    let text = water_case(
        one,
        -9.81,
        [6, 6, 10],
        [0.009, 0.009, 0.015],
        5.0,
        "void_fraction = \"divided\"",
    );
    let mut s = scene(&text);
    // The fluid's density where the particle sits (hydrostatically compressed below the top).
    let fluid = assemble::wc_solver(&s).unwrap();
    // At a cell centre, wholly inside its 1.5 mm cell: ε stays the same while it (does not) move.
    let cell = fluid.mesh().locate(&Vec3::new(0.00525, 0.00525, 0.00825)).unwrap();
    let rho_here = fluid.density()[cell];
    s.materials[0].density = rho_here * (1.0 + excess);
    let mut world = assemble::dem_world(&s, s.time_step()).unwrap();
    let mut c = wc_coupling(&s, &mut world);
    let x0 = world.state.particles.position[0];
    let mut vmax: f64 = 0.0;
    run(&mut world, &mut c, 0.5, |w, _| {
        vmax = vmax.max(w.state.particles.velocity[0].norm())
    });
    (vmax, (world.state.particles.position[0] - x0).norm())
}

#[test]
fn a_neutrally_buoyant_particle_stays_at_rest() {
    let (v, dx) = single_particle_speed(0.0);
    // Control: 1 % heavier settles at ~ Δρ g d² / (18 μ) ≈ 5 mm/s (Stokes).
    let (v_heavy, _) = single_particle_speed(0.01);
    assert!(
        v_heavy > 1e-3,
        "control particle did not move ({v_heavy:.2e} m/s): the test could not fail"
    );
    // Tolerances: 1e-6 m/s is 2e-4 of the control's speed; 1e-4 d over 0.5 s (the residual is
    // the O(Δx²) difference between ∇p interpolated to the particle and the cell's own ρg).
    assert!(
        v < 1e-6,
        "neutrally buoyant particle reached {v:.2e} m/s (control {v_heavy:.2e})"
    );
    assert!(dx < 1e-4 * 1e-3, "and moved {dx:.2e} m");
}

#[test]
fn fixed_bed_gives_the_ergun_pressure_drop_with_gidaspow_drag() {
    // One sphere per 1 mm cell at its centre: ε = 0.6 everywhere (Ergun branch of Gidaspow).
    // The fluid, periodic on all axes, is driven through the fixed bed by its weight: in steady
    // state ε ρ g per volume = drag per volume = ε ΔP/L (Ergun), so ΔP/L_Ergun(U) must equal ρ g
    // at the superficial velocity U = ε ū the coupled solver reaches.
    let (eps, dx, n) = (0.6_f64, 1e-3_f64, 6usize);
    let d = (6.0 * (1.0 - eps) * dx.powi(3) / std::f64::consts::PI).cbrt();
    let mut list = String::new();
    for k in 0..n * n * n {
        let (i, j, l) = (k % n, (k / n) % n, k / (n * n));
        list += &format!(
            "[[particles.list]]\nmaterial = \"glass\"\ndiameter = {d}\nposition = [{}, {}, {}]\n",
            (i as f64 + 0.5) * dx,
            (j as f64 + 0.5) * dx,
            (l as f64 + 0.5) * dx
        );
    }
    let size = n as f64 * dx;
    let text = water_case(
        &list,
        -9.81,
        [n, n, n],
        [size, size, size],
        1.0,
        "drag = \"gidaspow\"\nvoid_fraction = \"centre\"\nexchange = \"semi_implicit\"",
    )
    .replace("viscosity = 1.0e-3", "viscosity = 1.0e-2");
    let s = scene(&text);
    let mut world = assemble::dem_world(&s, s.time_step()).unwrap();
    let fluid = periodic_solver(&s, s.gravity);
    let mut c = coupling_with(&s, &mut world, fluid);
    assert!(c.coupler.void_fraction().eps().iter().all(|e| (e - eps).abs() < 1e-12));
    // The bed is held fixed: the DEM never steps; the fluid and the coupling do.
    let dt = 1e-3;
    let mean_w = |c: &Coupling| c.fluid.velocity().iter().map(|u| u.z).sum::<f64>() / c.fluid.velocity().len() as f64;
    let mut previous = 0.0;
    let steps = (dt / world.state.dt).round() as u64;
    for k in 0..200 {
        c.advance(&mut world, steps).unwrap();
        let w = mean_w(&c);
        if k > 50 && (w - previous).abs() < 1e-9 * w.abs() {
            break;
        }
        previous = w;
    }
    let (rho, mu) = (1000.0, 1.0e-2);
    let u_superficial = eps * mean_w(&c).abs();
    let ergun = 150.0 * mu * (1.0 - eps).powi(2) * u_superficial / (eps.powi(3) * d * d)
        + 1.75 * rho * (1.0 - eps) * u_superficial.powi(2) / (eps.powi(3) * d);
    let err = ergun / (rho * 9.81) - 1.0;
    assert!(u_superficial > 1e-3, "no flow through the bed: U = {u_superficial:.2e}");
    eprintln!(
        "Ergun check: U = {u_superficial:.4e} m/s, ΔP/L {ergun:.2} vs ρg {:.2} Pa/m ({:+.3} %)",
        rho * 9.81,
        100.0 * err
    );
    assert!(
        err.abs() < 0.05,
        "Ergun ΔP/L {ergun:.1} Pa/m vs driving ρg {:.1} Pa/m ({:+.2} %), U = {u_superficial:.4e} m/s",
        rho * 9.81,
        100.0 * err
    );
}

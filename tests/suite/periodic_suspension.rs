//! A periodic suspension (issue 26 §2, §6): a box periodic along all three axes, its liquid's
//! mean pressure gradient carrying the whole mixture's weight (`mean_pressure_gradient =
//! "mixture_weight"`), one sphere per cell on a regular lattice. Every sphere then sees the same
//! uniform liquid, and the steady slip (fluid-volume mean u minus the particles' mean v) is the
//! drag law's own uniform-suspension slip, where the drag carries ε (ρp − ρf) V g
//! (`coupling::suspension_slip`), on the wc back-end and on OpenFOAM.

use cfddem::assemble;
use cfddem::coupled_fluid::CoupledFluid;
use cfddem::coupling::drag::drag_law_by_name;
use cfddem::coupling::suspension_slip;
use cfddem::scene::{load_str, Scene};
use std::path::Path;

const D: f64 = 1.0e-3;
const RHO_P: f64 = 2500.0;
const RHO_F: f64 = 1000.0;
const MU: f64 = 1.0e-3;
const G: f64 = 9.81;

/// n³ spheres, one at the centre of each of n³ cells of side `h`, all axes periodic.
fn lattice_case(n: usize, h: f64, drag: &str, backend: &str) -> Scene {
    let l = n as f64 * h;
    let periodic = ["x", "y", "z"]
        .map(|a| format!("[faces.{a}_min]\nfluid = \"periodic\"\n[faces.{a}_max]\nfluid = \"periodic\"\n"))
        .join("");
    let text = format!(
        r#"name = "periodic-lattice"
[domain]
min = [0.0, 0.0, 0.0]
max = [{l}, {l}, {l}]
gravity = [0.0, 0.0, -{G}]
wall_material = "glass"
box_walls = []
{periodic}
[[materials]]
name = "glass"
density = {RHO_P}
youngs_modulus = 5.0e6
poisson_ratio = 0.3
restitution = 0.9
friction = 0.3
[[particles.lattice]]
material = "glass"
diameter = {D}
origin = [{o}, {o}, {o}]
spacing = {h}
count = [{n}, {n}, {n}]
[time]
end = 1.0
dt = "auto"
output_interval = 0.1
[fluid]
backend = "{backend}"
cells = [{n}, {n}, {n}]
density = {RHO_F}
viscosity = {MU}
sound_speed = 2.0
mean_pressure_gradient = "mixture_weight"
[fluid.coupling]
drag = "{drag}"
void_fraction = "divided"
"#,
        o = 0.5 * h
    );
    load_str(&text, Path::new("periodic-lattice/case.toml")).unwrap_or_else(|e| panic!("{e}"))
}

/// (fluid-volume mean u_z, particles' mean v_z, mean ε, total momentum z of both phases).
fn means(world: &cfddem::dem::DemWorld, c: &CoupledFluid) -> (f64, f64, f64, f64) {
    let eps = c.coupler.void_fraction().eps();
    let u = c.fluid.velocity();
    let fluid_volume: f64 = eps.iter().sum();
    let u_mean = (0..eps.len()).map(|k| eps[k] * u[k].z).sum::<f64>() / fluid_volume;
    let p = &world.state.particles;
    let v_mean = p.velocity.iter().map(|v| v.z).sum::<f64>() / p.len() as f64;
    let momentum = c.fluid.total_momentum().z + (0..p.len()).map(|i| p.mass[i] * p.velocity[i].z).sum::<f64>();
    (u_mean, v_mean, fluid_volume / eps.len() as f64, momentum)
}

fn steady_slip(drag: &str, backend: &str) -> (f64, f64, f64) {
    let s = lattice_case(4, 2.0e-3, drag, backend);
    let g = assemble::mean_pressure_gradient(&s);
    let phi = std::f64::consts::PI * D * D * D / 6.0 / 8.0e-9;
    let rho_mix = phi * RHO_P + (1.0 - phi) * RHO_F;
    assert!(
        (g.z + rho_mix * G).abs() < 1e-9 * rho_mix * G && g.x == 0.0 && g.y == 0.0,
        "{g:?}"
    );
    let mut world = assemble::dem_world(&s, s.time_step()).unwrap();
    let dir = std::env::temp_dir().join(format!("cfddem-lattice-{drag}-{backend}-{}", std::process::id()));
    if backend == "openfoam" {
        crate::openfoam_solver::solver();
        let _ = std::fs::remove_dir_all(&dir);
    }
    let mut c = assemble::coupled_fluid(&s, s.fluid.backend, &mut world, &dir, 1)
        .unwrap_or_else(|e| panic!("{e:?}"))
        .unwrap();
    world.compute_forces();
    let end = 0.6;
    let total = (end / world.state.dt).round() as u64;
    let mut last = 0;
    let mut history = Vec::new();
    while world.state.steps < total {
        world.run_steps(c.interval.min(total - world.state.steps));
        let steps = world.state.steps - last;
        c.advance(&mut world, steps).unwrap_or_else(|e| panic!("{e:?}"));
        last = world.state.steps;
        history.push((world.state.time, means(&world, &c)));
    }
    let (u, v, eps, momentum) = history.last().unwrap().1;
    // Steady: the slip of the last 10 % of the run changes by less than 0.2 %.
    let (_, (u9, v9, ..)) = history[history.len() * 9 / 10];
    assert!(
        ((u - v) - (u9 - v9)).abs() < 2e-3 * (u - v).abs(),
        "not steady: slip {} then {}",
        u9 - v9,
        u - v
    );
    // The mixture weight is carried: the momentum of both phases stays near zero, against the
    // particles' own momentum.
    let p = &world.state.particles;
    let particle_momentum: f64 = (0..p.len()).map(|i| p.mass[i] * p.velocity[i].z.abs()).sum();
    assert!(
        momentum.abs() < 1e-2 * particle_momentum,
        "total momentum {momentum:e} vs the particles' {particle_momentum:e}"
    );
    let mach = c.fluid.max_mach();
    c.fluid.finish().unwrap_or_else(|e| panic!("{e}"));
    let _ = std::fs::remove_dir_all(&dir);
    (u - v, eps, mach)
}

/// The drag law's slip of the lattice on `backend`, asserted within 2 %.
fn slip_within_two_percent(drag: &str, backend: &str) {
    let t0 = std::time::Instant::now();
    let (slip, eps, mach) = steady_slip(drag, backend);
    let law = drag_law_by_name(drag).unwrap();
    let predicted = suspension_slip(law.as_ref(), D, RHO_P, RHO_F, MU, G, eps);
    let err = (slip - predicted).abs() / predicted;
    eprintln!(
        "{backend}, {drag}: ε = {eps:.4}, slip {slip:.5} m/s, the law's {predicted:.5} m/s ({:.2} %), Mach {mach:.3}, {:.1} s",
        100.0 * err,
        t0.elapsed().as_secs_f64()
    );
    assert!(
        err < 0.02,
        "{backend}, {drag}: slip {slip} vs {predicted} ({:.2} %)",
        100.0 * err
    );
    assert!(mach <= 0.1, "Mach {mach}");
}

#[test]
fn a_lattice_suspension_settles_at_the_drag_laws_own_slip() {
    for drag in ["di_felice", "beetstra"] {
        slip_within_two_percent(drag, "wc");
    }
}

/// The same lattice on OpenFOAM (cfddemFoam, built by adapters/openfoam/build.sh): the imposed
/// gradient carries the mixture's weight there too, and the slip is the law's.
#[test]
fn openfoam_a_lattice_suspension_settles_at_the_drag_laws_own_slip() {
    for drag in ["di_felice", "beetstra"] {
        slip_within_two_percent(drag, "openfoam");
    }
}

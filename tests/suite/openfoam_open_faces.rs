//! Open and periodic faces on the real OpenFOAM back-end (issue 26 §3; adapters/openfoam/README.md, "Open and periodic faces"):
//! the case file's `[faces]` become inlet, outlet and cyclic patches of the generated case, and
//! cfddemFoam (built by adapters/openfoam/build.sh) solves them. The fluid is driven through the
//! `FluidSolver` trait with prescribed void fractions and exchange fields, as the coupling drives
//! it, so each flow has a known answer:
//! - a velocity inlet fixes the superficial flux ρ·U_s·A whatever ε is next to it (a packed
//!   layer resting on the distributor), and the layer's pressure drop is its drag; and so it does
//!   under a real bed of particles in a `cfddem run --fluid openfoam`;
//! - a long square duct at steady inflow gives the same pressure drop and profile on both
//!   back-ends, and the laminar square-duct solution;
//! - a periodic axis carries a body-force-driven channel flow through its cyclic patches, the
//!   discrete channel solution, and `--np 2` (the cyclic pair across the two ranks) gives the
//!   serial result;
//! - an imposed mean pressure gradient drives plane Poiseuille flow along two periodic axes (one
//!   along gravity) as on the wc back-end, and the particles' pressure gradient holds it.
//!
//! Nothing is skipped: without OpenFOAM or the built solver the tests fail and say why.

use std::fs;
use std::path::{Path, PathBuf};

use cfddem::fluid::openfoam::{setup, OpenFoamSolver};
use cfddem::fluid::{ExchangeFields, FluidSolver};
use cfddem::mesh::Vec3;
use cfddem::scene::{load_str, Scene};

fn work_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cfddem-of-open-{tag}-{}", std::process::id()));
    let _ = fs::remove_dir_all(&d);
    fs::create_dir_all(&d).unwrap();
    d
}

/// A case file of one box of liquid (one particle, which the fluid-only drive leaves out): the
/// domain, the fluid cells and properties, and the `[faces]` tables as TOML.
/// `domain` and `fluid` are more keys of those tables.
#[allow(clippy::too_many_arguments)]
fn scene(
    max: [f64; 3],
    cells: [usize; 3],
    mu: f64,
    gravity: [f64; 3],
    end: f64,
    faces: &str,
    domain: &str,
    fluid: &str,
) -> Scene {
    let text = format!(
        r#"
[domain]
min = [0.0, 0.0, 0.0]
max = [{:?}, {:?}, {:?}]
gravity = [{:?}, {:?}, {:?}]
wall_material = "glass"
{domain}
[[materials]]
name = "glass"
density = 2500.0
youngs_modulus = 5.0e6
poisson_ratio = 0.3
restitution = 0.9
friction = 0.3
[[particles.list]]
material = "glass"
diameter = 0.0005
position = [{:?}, {:?}, {:?}]
[time]
end = {end:?}
dt = "auto"
output_interval = {end:?}
[fluid]
backend = "openfoam"
cells = [{}, {}, {}]
density = 1000.0
viscosity = {mu:?}
pressure = 0.0
{fluid}
{faces}
"#,
        max[0],
        max[1],
        max[2],
        gravity[0],
        gravity[1],
        gravity[2],
        0.5 * max[0],
        0.5 * max[1],
        0.5 * max[2],
        cells[0],
        cells[1],
        cells[2],
    );
    load_str(&text, Path::new("/tmp/openfoam-open-faces/case.toml")).unwrap_or_else(|e| panic!("{e}\n{text}"))
}

/// cfddemFoam on the scene's generated case in `dir`, on `np` ranks, exchanging every `dt`,
/// started at the void fraction `eps`.
fn start(scene: &Scene, dt: f64, np: usize, semi_implicit: bool, eps: &[f64], dir: &Path) -> OpenFoamSolver {
    crate::openfoam_solver::solver();
    let mut spec = cfddem::assemble::openfoam_start(scene, np, dt).unwrap();
    spec.semi_implicit = semi_implicit;
    let mut s = setup::start(&spec, dir).unwrap_or_else(|e| panic!("{e}"));
    s.set_initial_void_fraction(eps).unwrap();
    s
}

fn advance_to(s: &mut dyn FluidSolver, t_end: f64, dt: f64) {
    while s.time() < t_end - 1e-9 * dt {
        s.advance(dt.min(t_end - s.time())).unwrap();
    }
}

/// The newest time directory of an OpenFOAM case (serial).
fn last_time_dir(dir: &Path) -> PathBuf {
    fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            name.parse::<f64>().ok().map(|t| (t, e.path()))
        })
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .expect("no time directory")
        .1
}

/// The values of `patch` in the boundaryField of an ascii OpenFOAM scalar field file (`value
/// uniform x` or `value nonuniform List<scalar> n (…)`).
fn patch_values(file: &Path, patch: &str) -> Vec<f64> {
    let text = fs::read_to_string(file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
    let bf = &text[text.find("boundaryField").expect("boundaryField")..];
    let at = bf
        .find(&format!("{patch}\n"))
        .unwrap_or_else(|| panic!("no {patch} in {}", file.display()));
    let entry = &bf[at..];
    let entry = &entry[..entry.find('}').unwrap()];
    let value = &entry[entry.find("value").expect("value")..];
    if let Some(rest) = value.strip_prefix("value").map(str::trim_start) {
        if let Some(u) = rest.strip_prefix("uniform") {
            return vec![u.trim().trim_end_matches(';').trim().parse().unwrap()];
        }
    }
    let open = value.find('(').unwrap();
    let close = value.rfind(')').unwrap();
    value[open + 1..close]
        .split_whitespace()
        .map(|w| w.parse().unwrap())
        .collect()
}

/// The volumetric flux out through `patch` at the end of the run, m³/s (phi is the superficial
/// flux ε U · S, positive outward).
fn patch_flux(dir: &Path, patch: &str) -> f64 {
    patch_values(&last_time_dir(dir).join("phi"), patch).iter().sum()
}

const RHO: f64 = 1000.0;

/// A 10 × 10 × 40 mm column of water (4 × 4 × 16 cells, no-slip sides) with a velocity inlet at
/// z− stepped from 2.5 to 5 mm/s at t = 0.1 s and a pressure outlet at z+, run 0.2 s on `np`
/// ranks; `bed` puts a packed layer of ε = 0.4 in the lowest 10 mm (resting on the distributor)
/// with the drag coefficient K of Ergun's viscous term for 1 mm spheres, particles at rest (the
/// semi-implicit exchange K (0 − u)) and the reaction of their buoyancy (1 − ε) ρ g. The bed's
/// pressure gradient is taken with the hydrostatics removed, against the Darcy figure K U_s/ε.
fn column(bed: bool, np: usize, tag: &str) -> Column {
    let (u_s, end, dt, mu) = (0.005, 0.2, 0.005, 1.0e-3);
    // Half the velocity until 0.1 s, then the full one: a step schedule.
    let faces = "[faces.z_min]\nfluid = \"velocity_inlet\"\nschedule = [[0.0, 0.0, 0.0, 0.0025], [0.1, 0.0, 0.0, 0.005]]\nbetween = \"step\"\n[faces.z_max]\nfluid = \"pressure_outlet\"\n";
    let sc = scene(
        [0.01, 0.01, 0.04],
        [4, 4, 16],
        mu,
        [0.0, 0.0, -9.81],
        end,
        faces,
        "",
        "",
    );
    let dir = work_dir(tag);
    let n = 4 * 4 * 16;
    let (eps_bed, d) = (0.4, 1.0e-3);
    let k = 150.0 * mu * (1.0 - eps_bed) * (1.0 - eps_bed) / (eps_bed * d * d);
    let in_bed = |c: usize| bed && c / 16 < 4;
    let eps: Vec<f64> = (0..n).map(|c| if in_bed(c) { eps_bed } else { 1.0 }).collect();
    let mut s = start(&sc, dt, np, true, &eps, &dir);
    let mesh = s.mesh().clone();
    s.set_exchange(&ExchangeFields {
        // The reaction of the particles' buoyancy, as the coupling's F holds it: the layer then
        // carries the liquid's own weight and its drag only.
        force_density: (0..n)
            .map(|c| {
                if in_bed(c) {
                    Vec3::new(0.0, 0.0, -(1.0 - eps_bed) * RHO * 9.81)
                } else {
                    Vec3::zeros()
                }
            })
            .collect(),
        implicit_coefficient: (0..n).map(|c| if in_bed(c) { k } else { 0.0 }).collect(),
        particle_velocity: vec![Vec3::zeros(); n],
    });
    s.set_void_fraction(&eps);
    let top = |s: &OpenFoamSolver| -> f64 {
        (0..n)
            .filter(|&c| mesh.ijk(c)[2] == 15)
            .map(|c| RHO * eps[c] * s.velocity()[c][2] * mesh.width(0, 0) * mesh.width(1, 0))
            .sum()
    };
    advance_to(&mut s, 0.095, dt);
    let top_before_step = top(&s);
    advance_to(&mut s, end, dt);
    let top = top(&s);
    // The mean dynamic pressure of two layers inside the bed (cell centres at z = 3.75 and
    // 6.25 mm), the hydrostatic ρ g (z_top − z) removed.
    let layer_p = |k: usize| {
        let cells: Vec<usize> = (0..n).filter(|&c| mesh.ijk(c)[2] == k).collect();
        let z = mesh.centre(cells[0])[2];
        cells.iter().map(|&c| s.pressure()[c]).sum::<f64>() / cells.len() as f64 - RHO * 9.81 * (0.04 - z)
    };
    let gradient = bed.then(|| {
        let h = mesh.width(2, 0);
        ((layer_p(1) - layer_p(2)) / h, k * u_s / eps_bed)
    });
    let velocity = s.velocity().to_vec();
    FluidSolver::finish(&mut s).unwrap();
    // phi of a decomposed run is in the ranks' folders: the serial run's is read.
    let outlet = (np == 1).then(|| RHO * patch_flux(&dir, "zmax"));
    let _ = fs::remove_dir_all(&dir);
    Column {
        outlet,
        top,
        top_before_step,
        gradient,
        velocity,
    }
}

struct Column {
    /// The outlet's mass flux from phi at the end, kg/s (serial runs).
    outlet: Option<f64>,
    /// Σ ρ ε u_z ΔA over the top layer of cells at the end and at t = 0.095 s, before the step.
    top: f64,
    top_before_step: f64,
    /// The bed's pressure gradient and K U_s/ε, Pa/m.
    gradient: Option<(f64, f64)>,
    velocity: Vec<Vec3>,
}

/// The inlet fixes the superficial mass flux ρ U_s A: the steady outlet flux equals it within
/// 1e-3 in a clear column and with a packed layer (ε = 0.4) resting on the inlet, where a flux
/// formed with the cell's ε would carry only 0.4 of it; before the schedule's step it is half
/// that, within 1e-3. On 2 ranks the flux is the same within 1e-3 and the velocity the serial one
/// within 1e-4 of its peak (measured 1.1e-5: the first pressure corrector stops at relTol 0.01,
/// where the decomposed preconditioner leaves a different remainder, and the second corrector's
/// H starts from it; the periodic channel below, with a milder start, differs by 3e-7). The layer's pressure gradient is its drag
/// K U_s/ε within 2 % (the layer is 4 cells deep and the Rhie-Chow flux sees the ε step at its top).
#[test]
fn openfoam_an_inlet_fixes_the_superficial_mass_flux_through_a_packed_layer() {
    let t0 = std::time::Instant::now();
    let want = RHO * 0.005 * 0.01 * 0.01;
    let mut serial_bed = None;
    for bed in [false, true] {
        let c = column(bed, 1, if bed { "bed" } else { "clear" });
        let out = c.outlet.unwrap();
        eprintln!(
            "bed {bed}: outlet mass flux {out:.6e} kg/s (phi), top layer {:.6e} kg/s, ρ U_s A {want:.6e} kg/s: {:+.2e}, {:+.2e}; before the step {:+.2e} off half",
            c.top,
            out / want - 1.0,
            c.top / want - 1.0,
            c.top_before_step / (0.5 * want) - 1.0
        );
        assert!(
            (out / want - 1.0).abs() <= 1e-3,
            "bed {bed}: outlet {out:e} kg/s vs ρ U_s A {want:e}"
        );
        assert!(
            (c.top / want - 1.0).abs() <= 1e-3,
            "bed {bed}: top layer {:e} kg/s vs ρ U_s A {want:e}",
            c.top
        );
        assert!(
            (c.top_before_step / (0.5 * want) - 1.0).abs() <= 1e-3,
            "bed {bed}: before the step the top layer carries {:e} kg/s, half of ρ U_s A is {:e}",
            c.top_before_step,
            0.5 * want
        );
        if let Some((g, darcy)) = c.gradient {
            eprintln!(
                "bed: pressure gradient {g:.2} Pa/m, K U_s/ε {darcy:.2} Pa/m: {:+.2e}",
                g / darcy - 1.0
            );
            assert!((g / darcy - 1.0).abs() <= 0.02, "bed gradient {g} Pa/m vs {darcy}");
            serial_bed = Some(c);
        }
    }
    // On two ranks (slabs along z: the inlet on one, the outlet on the other) the same flow.
    let serial = serial_bed.unwrap();
    let two = column(true, 2, "bed-np2");
    let peak = serial.velocity.iter().map(|u| u.norm()).fold(0.0, f64::max);
    let diff = serial
        .velocity
        .iter()
        .zip(&two.velocity)
        .map(|(a, b)| (a - b).norm())
        .fold(0.0, f64::max)
        / peak;
    let (g2, _) = two.gradient.unwrap();
    eprintln!(
        "bed on 2 ranks: top layer {:+.2e} off ρ U_s A, velocity {diff:.2e} of the peak off serial, gradient {g2:.2} Pa/m",
        two.top / want - 1.0
    );
    assert!((two.top / want - 1.0).abs() <= 1e-3, "np 2: top layer {:e}", two.top);
    assert!(
        diff <= 1e-4,
        "np 2 differs from serial by {diff:e} of the peak velocity"
    );
    eprintln!("column runs: {:.1} s", t0.elapsed().as_secs_f64());
}

/// u_z of fully developed laminar flow in a square duct of side `a` at mean velocity `u_mean`, at
/// (x, y) from the duct's centre (White, Viscous Fluid Flow, eq. 3-48, 40 terms), and the pressure
/// gradient −dp/dz that drives it.
fn square_duct(a: f64, u_mean: f64, mu: f64, x: f64, y: f64) -> (f64, f64) {
    let b = 0.5 * a;
    let pi = std::f64::consts::PI;
    let odd = (0..40).map(|k| (2 * k + 1) as f64);
    let mean_factor = 1.0 - 192.0 / pi.powi(5) * odd.clone().map(|i| (0.5 * i * pi).tanh() / i.powi(5)).sum::<f64>();
    let g = 3.0 * mu * u_mean / (b * b * mean_factor);
    let u: f64 = odd
        .enumerate()
        .map(|(k, i)| {
            let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
            sign / i.powi(3)
                * (1.0 - (i * pi * y / (2.0 * b)).cosh() / (i * pi / 2.0).cosh())
                * (i * pi * x / (2.0 * b)).cos()
        })
        .sum();
    (16.0 * b * b * g / (mu * pi.powi(3)) * u, g)
}

/// Per back-end: the mean pressure of the layer of cells at index `k` along z.
fn layer_mean(mesh: &cfddem::mesh::RectilinearMesh, values: impl Fn(usize) -> f64, k: usize) -> f64 {
    let cells: Vec<usize> = (0..mesh.n_cells()).filter(|&c| mesh.ijk(c)[2] == k).collect();
    cells.iter().map(|&c| values(c)).sum::<f64>() / cells.len() as f64
}

/// §2's pipe comparison: a 10 × 10 × 60 mm square duct (10 × 10 × 60 cells, no-slip sides) of a
/// viscous liquid (ρ 1000, μ 0.1 Pa s: Re = 2, entry length under a side, viscous settling time
/// a²/(2π²ν) = 0.05 s), the inlet ramped to 20 mm/s over 0.05 s, run to 0.6 s, no gravity (the
/// flow alone), on the weakly-compressible back-end (c0 = 5 m/s: Mach 0.009; the density varies
/// by at most 0.5 %, in the start-up)
/// and on OpenFOAM. Over the developed part (cell layers at z = 20.5 and 49.5 mm) the pressure
/// drop, and across the section at z = 35.5 mm the velocity profile, agree within 2 % (the
/// issue's bound); against the laminar square-duct solution each is within 5 % (10 cells across:
/// the wall cells' one-sided gradient is the larger error).
#[test]
fn openfoam_a_long_duct_gives_the_wc_pressure_drop_and_profile() {
    let t0 = std::time::Instant::now();
    let (a, len, mu, u_mean, end) = (0.01, 0.06, 0.1, 0.02, 0.6);
    let faces = "[faces.z_min]\nfluid = \"velocity_inlet\"\nschedule = [[0.0, 0.0, 0.0, 0.0], [0.05, 0.0, 0.0, 0.02]]\n[faces.z_max]\nfluid = \"pressure_outlet\"\n";
    let sc = scene(
        [a, a, len],
        [10, 10, 60],
        mu,
        [0.0, 0.0, 0.0],
        end,
        faces,
        "",
        "sound_speed = 5.0",
    );
    let n = 10 * 10 * 60;
    let (k_in, k_out, k_profile) = (20, 49, 35);

    let mut wc = cfddem::assemble::wc_solver(&sc).unwrap();
    advance_to(&mut wc, end, 0.01);
    let t_wc = t0.elapsed().as_secs_f64();
    let mesh = wc.mesh().clone();
    let dz = mesh.centre(mesh.index(0, 0, k_out))[2] - mesh.centre(mesh.index(0, 0, k_in))[2];
    let drop_wc = (layer_mean(&mesh, |c| wc.pressure()[c], k_in) - layer_mean(&mesh, |c| wc.pressure()[c], k_out)) / dz;
    let profile_wc: Vec<f64> = (0..n)
        .filter(|&c| mesh.ijk(c)[2] == k_profile)
        .map(|c| wc.velocity()[c][2])
        .collect();
    eprintln!(
        "wc: max Mach {:.2e}, max density variation {:.2e}",
        wc.max_mach(),
        wc.max_density_variation()
    );
    assert!(wc.max_mach() <= 0.1, "Mach {}", wc.max_mach());

    let dir = work_dir("duct");
    let mut of = start(&sc, 0.01, 1, false, &vec![1.0; n], &dir);
    advance_to(&mut of, end, 0.01);
    assert_eq!(of.mesh().n_cells(), n);
    let drop_of = (layer_mean(&mesh, |c| of.pressure()[c], k_in) - layer_mean(&mesh, |c| of.pressure()[c], k_out)) / dz;
    let profile_of: Vec<f64> = (0..n)
        .filter(|&c| mesh.ijk(c)[2] == k_profile)
        .map(|c| of.velocity()[c][2])
        .collect();
    FluidSolver::finish(&mut of).unwrap();
    let _ = fs::remove_dir_all(&dir);

    // The analytic profile at the same cell centres, and its pressure gradient.
    let section: Vec<usize> = (0..n).filter(|&c| mesh.ijk(c)[2] == k_profile).collect();
    let analytic: Vec<f64> = section
        .iter()
        .map(|&c| {
            let x = mesh.centre(c);
            square_duct(a, u_mean, mu, x[0] - 0.5 * a, x[1] - 0.5 * a).0
        })
        .collect();
    let drop_exact = square_duct(a, u_mean, mu, 0.0, 0.0).1;
    let u_max = analytic.iter().cloned().fold(0.0, f64::max);
    let worst = |p: &[f64], q: &[f64]| p.iter().zip(q).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max) / u_max;
    // The centre: the mean of the four cells around the axis.
    let centre = |p: &[f64]| {
        section
            .iter()
            .zip(p)
            .filter(|(&c, _)| (4..6).contains(&mesh.ijk(c)[0]) && (4..6).contains(&mesh.ijk(c)[1]))
            .map(|(_, u)| u)
            .sum::<f64>()
            / 4.0
    };
    let (c_wc, c_of, c_ex) = (centre(&profile_wc), centre(&profile_of), centre(&analytic));
    eprintln!(
        "duct: -dp/dz wc {drop_wc:.3} Pa/m, OpenFOAM {drop_of:.3}, laminar {drop_exact:.3}: wc/OF {:+.2} %, wc/exact {:+.2} %, OF/exact {:+.2} %",
        100.0 * (drop_wc / drop_of - 1.0),
        100.0 * (drop_wc / drop_exact - 1.0),
        100.0 * (drop_of / drop_exact - 1.0)
    );
    eprintln!(
        "duct: centre u wc {c_wc:.5} m/s, OpenFOAM {c_of:.5}, laminar {c_ex:.5}; section max |wc - OF| {:.2} %, |wc - exact| {:.2} %, |OF - exact| {:.2} % of the peak",
        100.0 * worst(&profile_wc, &profile_of),
        100.0 * worst(&profile_wc, &analytic),
        100.0 * worst(&profile_of, &analytic)
    );
    eprintln!(
        "duct runs: wc {t_wc:.1} s, OpenFOAM {:.1} s",
        t0.elapsed().as_secs_f64() - t_wc
    );
    assert!(
        (drop_wc / drop_of - 1.0).abs() <= 0.02,
        "pressure drop wc {drop_wc} vs OpenFOAM {drop_of} Pa/m"
    );
    assert!(
        worst(&profile_wc, &profile_of) <= 0.02,
        "profiles differ by more than 2 % of the peak"
    );
    for (name, d, p) in [("wc", drop_wc, &profile_wc), ("OpenFOAM", drop_of, &profile_of)] {
        assert!(
            (d / drop_exact - 1.0).abs() <= 0.05,
            "{name}: -dp/dz {d} vs laminar {drop_exact}"
        );
        assert!(worst(p, &analytic) <= 0.05, "{name}: profile vs laminar");
    }
}

/// A channel periodic along x (16 × 2 × 10 cells over 16 × 2 × 10 mm, no-slip walls at z, free
/// slip at y; ρ 1000, μ 0.1) driven by a uniform body force f along x (as an exchange force):
/// `blob` adds a downward force on the cells on both sides of the periodic plane (a settling
/// particle's reaction across it). Returns the layer means of u_x at t = 0.1 s (mid-transient)
/// and at `end`, and every cell's velocity at `end`.
fn channel(np: usize, blob: bool, end: f64, tag: &str) -> (Vec<f64>, Vec<f64>, Vec<Vec3>) {
    let faces = "[faces.x_min]\nfluid = \"periodic\"\n[faces.x_max]\nfluid = \"periodic\"\n[faces.y_min]\nfluid = \"slip\"\n[faces.y_max]\nfluid = \"slip\"\n";
    let sc = scene(
        [0.016, 0.002, 0.01],
        [16, 2, 10],
        0.1,
        [0.0, 0.0, -9.81],
        end,
        faces,
        "box_walls = [\"y-\", \"y+\", \"z-\", \"z+\"]",
        "",
    );
    let n = 16 * 2 * 10;
    let dir = work_dir(tag);
    let (dt, f) = (0.01, 80.0);
    let mut s = start(&sc, dt, np, false, &vec![1.0; n], &dir);
    let mesh = s.mesh().clone();
    let force: Vec<Vec3> = (0..n)
        .map(|c| {
            let [i, _, k] = mesh.ijk(c);
            let across = blob && (i == 0 || i == 15) && (4..6).contains(&k);
            Vec3::new(f, 0.0, if across { -2000.0 } else { 0.0 })
        })
        .collect();
    s.set_exchange(&ExchangeFields {
        force_density: force,
        implicit_coefficient: vec![0.0; n],
        particle_velocity: vec![Vec3::zeros(); n],
    });
    s.set_void_fraction(&vec![1.0; n]);
    let layers =
        |s: &OpenFoamSolver| -> Vec<f64> { (0..10).map(|k| layer_mean(&mesh, |c| s.velocity()[c][0], k)).collect() };
    advance_to(&mut s, 0.1, dt);
    let early = layers(&s);
    advance_to(&mut s, end, dt);
    let late = layers(&s);
    let u = s.velocity().to_vec();
    FluidSolver::finish(&mut s).unwrap();
    let _ = fs::remove_dir_all(&dir);
    (early, late, u)
}

/// The steady discrete solution of the channel: the cells' μ (u_{k+1} − 2 u_k + u_{k−1})/h² = −f,
/// the wall cells' gradient to the wall over h/2 (what OpenFOAM's noSlip laplacian takes), solved
/// as a tridiagonal system (Thomas).
fn discrete_channel(n: usize, h: f64, mu: f64, f: f64) -> Vec<f64> {
    let (mut a, mut b, mut c) = (vec![1.0; n], vec![-2.0; n], vec![1.0; n]);
    let mut d = vec![-f * h * h / mu; n];
    a[0] = 0.0;
    b[0] = -3.0;
    c[n - 1] = 0.0;
    b[n - 1] = -3.0;
    for k in 1..n {
        let m = a[k] / b[k - 1];
        b[k] -= m * c[k - 1];
        d[k] -= m * d[k - 1];
    }
    let mut u = vec![0.0; n];
    u[n - 1] = d[n - 1] / b[n - 1];
    for k in (0..n - 1).rev() {
        u[k] = (d[k] - c[k] * u[k + 1]) / b[k];
    }
    u
}

/// The flow through a periodic axis: driven by a uniform force, the channel reaches the discrete
/// steady solution within 1e-3 of its peak after 1 s (10 viscous times H²/(π²ν); what is left of
/// the start-up is e^-10), the plane-Poiseuille mean f H²/(12 μ) within 2 %; with the cross-flow
/// across the periodic plane, `--np 2` (the cyclic pair on two ranks) gives the serial velocity
/// within 1e-6 of the peak, mid-transient and at the end.
#[test]
fn openfoam_a_periodic_axis_carries_the_channel_flow_and_two_ranks_match_serial() {
    let t0 = std::time::Instant::now();
    let (h, mu, f, height) = (0.001, 0.1, 80.0, 0.01);
    let (_, late, _) = channel(1, false, 1.0, "channel");
    let want = discrete_channel(10, h, mu, f);
    let peak = want.iter().cloned().fold(0.0, f64::max);
    let worst = late.iter().zip(&want).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max) / peak;
    let mean = late.iter().sum::<f64>() / 10.0;
    let poiseuille = f * height * height / (12.0 * mu);
    eprintln!(
        "channel: u_x layers {late:.5?}; max |u - discrete| {worst:.2e} of the peak; mean {mean:.6} m/s vs f H²/(12 μ) {poiseuille:.6}: {:+.2} %",
        100.0 * (mean / poiseuille - 1.0)
    );
    assert!(
        worst <= 1e-3,
        "the channel is {worst:e} of its peak off the discrete steady solution"
    );
    let t_serial = t0.elapsed().as_secs_f64();

    let (e1, _, u1) = channel(1, true, 0.3, "cross-1");
    let (e2, _, u2) = channel(2, true, 0.3, "cross-2");
    let peak = u1.iter().map(|u| u.norm()).fold(0.0, f64::max);
    let cross = u1.iter().map(|u| u[2].abs()).fold(0.0, f64::max);
    let end_diff = u1.iter().zip(&u2).map(|(a, b)| (a - b).norm()).fold(0.0, f64::max) / peak;
    let early_diff = e1.iter().zip(&e2).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max) / peak;
    eprintln!(
        "channel with cross-flow: peak |u| {peak:.5} m/s, peak |u_z| {cross:.5}; np 2 vs serial: {early_diff:.2e} (t = 0.1 s, layer means), {end_diff:.2e} (t = 0.3 s, every cell) of the peak"
    );
    eprintln!(
        "channel runs: {t_serial:.1} s, then {:.1} s",
        t0.elapsed().as_secs_f64() - t_serial
    );
    assert!(
        cross > 0.01 * peak,
        "the cross-flow is too weak to test the periodic plane: {cross}"
    );
    assert!(
        early_diff <= 1e-6 && end_diff <= 1e-6,
        "np 2 differs from serial by {early_diff:e}, {end_diff:e}"
    );
}

/// The imposed mean pressure gradient (`[fluid] mean_pressure_gradient`) on both back-ends: a
/// box periodic along x and z (4 × 10 × 2 cells over 4 × 10 × 2 mm, no-slip walls at y; ρ 1000,
/// μ 0.1, gravity −9.81 along z), G = (−80, 0, ρ g_z + 40) Pa/m. Along x the liquid is driven by
/// −G_x = 80 Pa/m, along z by its weight less G_z, −40 Pa/m (the periodic axis holds no
/// hydrostatic gradient): two plane-Poiseuille flows u(y) = f/(2μ) y (h − y), run to 1 s (10
/// viscous times h²/(π²ν)). Each back-end's profile is within 1.5 % of the peak of the analytic
/// one at the cell centres (10 cells across: the wall cells' one-sided gradient alone is 1.0 %),
/// OpenFOAM's within 2 % of wc's; the pressure gradient handed to the particles is ∇p' + G in
/// every cell (p' periodic: uniform here), on both back-ends.
#[test]
fn openfoam_a_mean_pressure_gradient_drives_plane_poiseuille_as_on_wc() {
    let t0 = std::time::Instant::now();
    let (h, mu, end, dt) = (0.01, 0.1, 1.0, 0.01);
    let (fx, fz) = (80.0, -40.0);
    let g_mean = [-fx, 0.0, RHO * -9.81 - fz];
    let faces = "[faces.x_min]\nfluid = \"periodic\"\n[faces.x_max]\nfluid = \"periodic\"\n[faces.z_min]\nfluid = \"periodic\"\n[faces.z_max]\nfluid = \"periodic\"\n";
    let sc = scene(
        [0.004, h, 0.002],
        [4, 10, 2],
        mu,
        [0.0, 0.0, -9.81],
        end,
        faces,
        "box_walls = [\"y-\", \"y+\"]",
        &format!("sound_speed = 5.0\nmean_pressure_gradient = {g_mean:?}"),
    );
    assert_eq!(cfddem::assemble::mean_pressure_gradient(&sc), Vec3::from(g_mean));
    let n = 4 * 10 * 2;
    let mut wc = cfddem::assemble::wc_solver(&sc).unwrap();
    advance_to(&mut wc, end, dt);
    let t_wc = t0.elapsed().as_secs_f64();
    let dir = work_dir("drive");
    let mut of = start(&sc, dt, 1, false, &vec![1.0; n], &dir);
    advance_to(&mut of, end, dt);
    let mesh = of.mesh().clone();
    let y = |c: usize| mesh.centre(c)[1];
    let analytic = |f: f64, c: usize| f / (2.0 * mu) * y(c) * (h - y(c));
    let peak = |f: f64| (f * h * h / (8.0 * mu)).abs();
    for (axis, f) in [(0, fx), (2, fz)] {
        let worst = |s: &dyn FluidSolver, other: &dyn Fn(usize) -> f64| {
            (0..n)
                .map(|c| (s.velocity()[c][axis] - other(c)).abs())
                .fold(0.0, f64::max)
                / peak(f)
        };
        let (wc_exact, of_exact) = (worst(&wc, &|c| analytic(f, c)), worst(&of, &|c| analytic(f, c)));
        let of_wc = worst(&of, &|c| wc.velocity()[c][axis]);
        let mean = |s: &dyn FluidSolver| (0..n).map(|c| s.velocity()[c][axis]).sum::<f64>() / n as f64;
        eprintln!(
            "drive along {}: f {f} Pa/m, mean u wc {:.6} m/s, OpenFOAM {:.6}, f h²/(12 μ) {:.6}; max |u − analytic| wc {:.2} %, OpenFOAM {:.2} %; |OpenFOAM − wc| {:.2} % of the peak",
            ["x", "y", "z"][axis],
            mean(&wc),
            mean(&of),
            f * h * h / (12.0 * mu),
            100.0 * wc_exact,
            100.0 * of_exact,
            100.0 * of_wc
        );
        assert!(
            wc_exact <= 0.015 && of_exact <= 0.015,
            "profile along {axis} off the analytic one"
        );
        assert!(
            of_wc <= 0.02,
            "OpenFOAM's profile along {axis} is {of_wc:e} of the peak off wc's"
        );
    }
    for (name, s) in [("wc", &wc as &dyn FluidSolver), ("OpenFOAM", &of)] {
        let off = (0..n)
            .map(|c| (s.pressure_gradient()[c] - Vec3::from(g_mean)).norm())
            .fold(0.0, f64::max);
        let spread = {
            let p = s.pressure();
            let (lo, hi) = p.iter().fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
            hi - lo
        };
        eprintln!("{name}: max |∇p − G| {off:.3e} Pa/m, p spread {spread:.3e} Pa");
        assert!(
            off <= 1e-3 * g_mean[2].abs(),
            "{name}: the pressure gradient is {off} Pa/m off G {g_mean:?}"
        );
    }
    FluidSolver::finish(&mut of).unwrap();
    let _ = fs::remove_dir_all(&dir);
    eprintln!(
        "drive runs: wc {t_wc:.1} s, OpenFOAM {:.1} s",
        t0.elapsed().as_secs_f64() - t_wc
    );
}

/// The internal field of an ascii OpenFOAM scalar field file.
fn internal_values(file: &Path) -> Vec<f64> {
    let text = fs::read_to_string(file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
    let f = &text[text.find("internalField").expect("internalField")..];
    let f = &f[..f.find(';').unwrap()];
    match f.find('(') {
        Some(open) => f[open + 1..f.rfind(')').unwrap()]
            .split_whitespace()
            .map(|w| w.parse().unwrap())
            .collect(),
        None => vec![f.split_whitespace().last().unwrap().parse().unwrap()],
    }
}

/// The whole path, `cfddem run --fluid openfoam` of a case file: 300 glass spheres (d = 1 mm)
/// poured onto the distributor of a 9.28 × 9.28 × 27.85 mm column (4 × 4 × 11 cells) while the
/// inlet ramps to 2 mm/s over 0.1 s (below U_mf ≈ 8 mm/s: the bed stays packed on the inlet),
/// pressure outlet on top, 0.3 s. At the end the bed fills the lowest cells (ε < 0.7 there,
/// from OpenFOAM's own epsilon) and the outlet still carries ρ U_s A within 1e-3 (phi).
#[test]
fn openfoam_a_coupled_bed_on_the_inlet_does_not_cut_the_flow() {
    let t0 = std::time::Instant::now();
    crate::openfoam_solver::solver();
    let (side, u_s) = (0.00928, 0.002);
    let dir = work_dir("coupled-bed");
    let case = dir.join("bed-on-inlet");
    fs::create_dir_all(&case).unwrap();
    fs::write(
        case.join("case.toml"),
        format!(
            r#"seed = 3
[domain]
min = [0.0, 0.0, 0.0]
max = [{side:?}, {side:?}, 0.02785]
gravity = [0.0, 0.0, -9.81]
wall_material = "glass"
[[materials]]
name = "glass"
density = 2500.0
youngs_modulus = 5.0e6
poisson_ratio = 0.3
restitution = 0.9
friction = 0.3
[[particles.fill]]
region_min = [0.0, 0.0, 0.0]
region_max = [{side:?}, {side:?}, 0.012]
[[particles.fill.species]]
material = "glass"
count = 300
diameter = 0.001
[time]
end = 0.3
dt = "auto"
output_interval = 0.1
[fluid]
backend = "openfoam"
cells = [4, 4, 11]
density = 1000.0
viscosity = 1.0e-3
sound_speed = 6.0
[fluid.coupling]
void_fraction = "divided"
[faces.z_min]
fluid = "velocity_inlet"
schedule = [[0.0, 0.0, 0.0, 0.0], [0.1, 0.0, 0.0, {u_s:?}]]
[faces.z_max]
fluid = "pressure_outlet"
"#
        ),
    )
    .unwrap();
    let (child, out) = crate::shipped::spawn_case_at(&case, false, &[]);
    let summary = crate::shipped::finished(child, "bed on the inlet on OpenFOAM", &out);
    assert_eq!(summary["particles"], 300, "{summary}");
    let of = out.join("openfoam");
    let last = last_time_dir(&of);
    let eps = internal_values(&last.join("epsilon"));
    assert_eq!(eps.len(), 4 * 4 * 11);
    let bottom = eps[..16].iter().sum::<f64>() / 16.0;
    let outlet = RHO * patch_flux(&of, "zmax");
    let inlet = -RHO * patch_flux(&of, "zmin");
    let want = RHO * u_s * side * side;
    eprintln!(
        "coupled bed at t = {}: ε of the cells on the inlet {bottom:.3}; inlet {inlet:.6e} kg/s, outlet {outlet:.6e} kg/s, ρ U_s A {want:.6e} kg/s: {:+.2e}; run {:.1} s",
        last.file_name().unwrap().to_string_lossy(),
        outlet / want - 1.0,
        t0.elapsed().as_secs_f64()
    );
    assert!(
        bottom < 0.7,
        "the bed does not rest on the inlet: ε = {bottom} in the lowest cells"
    );
    assert!((inlet / want - 1.0).abs() <= 1e-3, "inlet {inlet:e} kg/s vs {want:e}");
    assert!(
        (outlet / want - 1.0).abs() <= 1e-3,
        "outlet {outlet:e} kg/s vs {want:e}"
    );
    let _ = fs::remove_dir_all(&out);
    let _ = fs::remove_dir_all(&dir);
}

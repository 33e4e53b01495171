//! Open and periodic faces on the real OpenFOAM back-end (issue 26 §3; docs/fluid-openfoam.md):
//! the case file's `[faces]` become inlet, outlet and cyclic patches of the generated case, and
//! cfddemFoam (built by adapters/openfoam/build.sh) solves them. The fluid is driven through the
//! `FluidSolver` trait with prescribed void fractions and exchange fields, as the coupling drives
//! it, so each flow has a known answer:
//! - a velocity inlet fixes the superficial flux ρ·U_s·A whatever ε is next to it (a packed
//!   layer resting on the distributor), and the layer's pressure drop is its drag;
//! - a long square duct at steady inflow gives the same pressure drop and profile on both
//!   back-ends, and the laminar square-duct solution;
//! - a periodic axis carries a body-force-driven channel flow through its cyclic patches, the
//!   discrete channel solution, and `--np 2` (the cyclic pair across the two ranks) gives the
//!   serial result.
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
fn scene(max: [f64; 3], cells: [usize; 3], mu: f64, gravity: [f64; 3], end: f64, faces: &str) -> Scene {
    let text = format!(
        r#"
[domain]
min = [0.0, 0.0, 0.0]
max = [{:?}, {:?}, {:?}]
gravity = [{:?}, {:?}, {:?}]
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

/// A 10 × 10 × 40 mm column of water (4 × 4 × 16 cells, no-slip sides) with a 5 mm/s velocity
/// inlet at z− and a pressure outlet at z+, run 0.2 s; `bed` puts a packed layer of ε = 0.4 in the
/// lowest 10 mm (resting on the distributor) with the drag coefficient K of Ergun's viscous term
/// for 1 mm spheres, particles at rest (the semi-implicit exchange K (0 − u)) and the reaction of
/// their buoyancy (1 − ε) ρ g. Returns the outlet
/// mass flux from phi (kg/s), the superficial mass flux through the top layer of cells
/// Σ ρ ε u_z ΔA, and, with the bed, the pressure gradient inside it (Pa/m, hydrostatics removed)
/// with the Darcy figure K U_s/ε it must equal.
fn column(bed: bool, tag: &str) -> (f64, f64, Option<(f64, f64)>) {
    let (u_s, end, dt, mu) = (0.005, 0.2, 0.005, 1.0e-3);
    let faces = "[faces.z_min]\nfluid = \"velocity_inlet\"\nvelocity = [0.0, 0.0, 0.005]\n[faces.z_max]\nfluid = \"pressure_outlet\"\n";
    let sc = scene([0.01, 0.01, 0.04], [4, 4, 16], mu, [0.0, 0.0, -9.81], end, faces);
    let dir = work_dir(tag);
    let n = 4 * 4 * 16;
    let (eps_bed, d) = (0.4, 1.0e-3);
    let k = 150.0 * mu * (1.0 - eps_bed) * (1.0 - eps_bed) / (eps_bed * d * d);
    let in_bed = |c: usize| bed && c / 16 < 4;
    let eps: Vec<f64> = (0..n).map(|c| if in_bed(c) { eps_bed } else { 1.0 }).collect();
    let mut s = start(&sc, dt, 1, true, &eps, &dir);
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
    advance_to(&mut s, end, dt);
    let top: f64 = (0..n)
        .filter(|&c| mesh.ijk(c)[2] == 15)
        .map(|c| RHO * eps[c] * s.velocity()[c][2] * mesh.width(0, 0) * mesh.width(1, 0))
        .sum();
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
    FluidSolver::finish(&mut s).unwrap();
    let out = RHO * patch_flux(&dir, "zmax");
    let _ = fs::remove_dir_all(&dir);
    (out, top, gradient)
}

/// The inlet fixes the superficial mass flux ρ U_s A: the steady outlet flux equals it within
/// 1e-3 in a clear column and with a packed layer (ε = 0.4) resting on the inlet, where a flux
/// formed with the cell's ε would carry only 0.4 of it. The layer's pressure gradient is its drag
/// K U_s/ε within 2 % (the layer is 4 cells deep and the Rhie-Chow flux sees the ε step at its top).
#[test]
fn openfoam_an_inlet_fixes_the_superficial_mass_flux_through_a_packed_layer() {
    let t0 = std::time::Instant::now();
    let want = RHO * 0.005 * 0.01 * 0.01;
    for bed in [false, true] {
        let (out, top, gradient) = column(bed, if bed { "bed" } else { "clear" });
        eprintln!(
            "bed {bed}: outlet mass flux {out:.6e} kg/s (phi), top layer {top:.6e} kg/s, ρ U_s A {want:.6e} kg/s: {:+.2e}, {:+.2e}",
            out / want - 1.0,
            top / want - 1.0
        );
        assert!(
            (out / want - 1.0).abs() <= 1e-3,
            "bed {bed}: outlet {out:e} kg/s vs ρ U_s A {want:e}"
        );
        assert!(
            (top / want - 1.0).abs() <= 1e-3,
            "bed {bed}: top layer {top:e} kg/s vs ρ U_s A {want:e}"
        );
        if let Some((g, darcy)) = gradient {
            eprintln!(
                "bed: pressure gradient {g:.2} Pa/m, K U_s/ε {darcy:.2} Pa/m: {:+.2e}",
                g / darcy - 1.0
            );
            assert!((g / darcy - 1.0).abs() <= 0.02, "bed gradient {g} Pa/m vs {darcy}");
        }
    }
    eprintln!("column runs: {:.1} s", t0.elapsed().as_secs_f64());
}

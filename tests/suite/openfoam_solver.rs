//! cfddemFoam itself, with the REAL OpenFOAM (Debian's v1912): built by adapters/openfoam/build.sh
//! (which installs OpenFOAM and its headers when missing), run on cases written by
//! `fluid::openfoam::case_dir` from a case file, in `-standalone` mode (ε = 1, no exchange).
//! Nothing is skipped: when OpenFOAM cannot be installed or the solver not built, the tests fail
//! and say why.
//!
//! - a closed box of water at rest stays at rest with p = p0 + ρ g (h − z);
//! - a lid-driven cavity gives the same U and p as Debian's own pimpleFoam on the same case (same
//!   mesh, schemes and solvers), which checks the volume-averaged equations at ε = 1 term by term;
//! - the same cavity decomposed on 2 ranks (mpirun) gives the serial result to solver tolerance;
//! - without cfddem and without -standalone the solver stops with a message naming the cause;
//! - the adapter's C++ stays under 600 code lines.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use cfddem::fluid::openfoam::case_dir::{write_case, write_decompose_par_dict};
use cfddem::scene::{load_str, Scene};

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The cargo target directory this test binary lives in (target/release/deps/<test>).
fn target_dir() -> PathBuf {
    if let Ok(t) = std::env::var("CARGO_TARGET_DIR") {
        return PathBuf::from(t);
    }
    let exe = std::env::current_exe().unwrap();
    exe.ancestors()
        .nth(3)
        .expect("test binary in <target>/<profile>/deps")
        .to_path_buf()
}

/// Builds cfddemFoam once per test binary (build.sh does nothing when it is up to date).
pub fn solver() -> &'static Path {
    static BIN: OnceLock<PathBuf> = OnceLock::new();
    BIN.get_or_init(|| {
        let target = target_dir();
        let out = Command::new("bash")
            .arg(repo().join("adapters/openfoam/build.sh"))
            .env("CARGO_TARGET_DIR", &target)
            .output()
            .expect("cannot start bash for adapters/openfoam/build.sh");
        assert!(
            out.status.success(),
            "adapters/openfoam/build.sh failed (OpenFOAM install or cfddemFoam build), exit {:?}:\n{}\n{}",
            out.status.code(),
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        let bin = target.join("openfoam/bin/cfddemFoam");
        assert!(bin.is_file(), "build.sh succeeded but {} is missing", bin.display());
        bin
    })
}

/// Runs an OpenFOAM program on a case; returns its log, or panics with its tail.
fn foam(program: &Path, args: &[&str], case: &Path) -> Result<String, String> {
    let out = Command::new(program)
        .args(args)
        .arg("-case")
        .arg(case)
        .env("WM_PROJECT_DIR", "/usr/share/openfoam")
        .env_remove("CFDDEM_RUN_ID")
        .output()
        .map_err(|e| format!("cannot run {}: {e}", program.display()))?;
    let log = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    if out.status.success() {
        Ok(log)
    } else {
        let tail: Vec<&str> = log.lines().rev().take(40).collect();
        let tail: Vec<&str> = tail.into_iter().rev().collect();
        Err(format!(
            "{} {args:?} exited {:?}:\n{}",
            program.display(),
            out.status.code(),
            tail.join("\n")
        ))
    }
}

fn run(program: &str, args: &[&str], case: &Path) -> String {
    foam(Path::new(program), args, case).unwrap_or_else(|e| panic!("{e}"))
}

/// The internal field of an ascii field file: scalars as [x], vectors as [x, y, z].
fn read_field(path: &Path, n_cells: usize) -> Vec<Vec<f64>> {
    let text = fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let start = text
        .find("internalField")
        .unwrap_or_else(|| panic!("{}: no internalField", path.display()));
    let rest = &text[start + "internalField".len()..];
    let body = &rest[..rest.find(';').unwrap()];
    let numbers = |s: &str| -> Vec<f64> {
        s.replace(['(', ')'], " ")
            .split_whitespace()
            .map(|w| w.parse::<f64>().unwrap())
            .collect()
    };
    let body = body.trim();
    if let Some(u) = body.strip_prefix("uniform") {
        return vec![numbers(u); n_cells];
    }
    // nonuniform List<type> N ( ... )
    let open = body.find('(').unwrap();
    let head: Vec<&str> = body[..open].split_whitespace().collect();
    let n: usize = head.last().unwrap().parse().unwrap();
    assert_eq!(n, n_cells, "{}", path.display());
    let values = numbers(&body[open..]);
    let width = values.len() / n;
    values.chunks(width).map(|c| c.to_vec()).collect()
}

/// Cell centres of a uniform box mesh in blockMesh order (x fastest).
fn centres(scene: &Scene) -> Vec<[f64; 3]> {
    let [nx, ny, nz] = scene.fluid.cells;
    let (lo, hi) = (scene.domain_min, scene.domain_max);
    let mut c = Vec::new();
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let f = |a: usize, m: usize, n: usize| lo[a] + (hi[a] - lo[a]) * (m as f64 + 0.5) / n as f64;
                c.push([f(0, i, nx), f(1, j, ny), f(2, k, nz)]);
            }
        }
    }
    c
}

fn water_box(cells: [usize; 3], max: [f64; 3], pressure: f64) -> Scene {
    let text = format!(
        r#"
name = "openfoam-solver"
[domain]
min = [0.0, 0.0, 0.0]
max = [{}, {}, {}]
gravity = [0.0, 0.0, -9.81]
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
position = [0.001, 0.001, 0.001]
[time]
end = 1.0
dt = "auto"
output_interval = 0.1
[fluid]
backend = "openfoam"
cells = [{}, {}, {}]
density = 1000.0
viscosity = 1.0e-3
pressure = {pressure:?}
"#,
        max[0], max[1], max[2], cells[0], cells[1], cells[2]
    );
    load_str(&text, Path::new("/tmp/openfoam-solver/case.toml")).expect("the test case loads")
}

fn last_time_dir(case: &Path) -> PathBuf {
    let mut times: Vec<(f64, PathBuf)> = fs::read_dir(case)
        .unwrap()
        .filter_map(|e| {
            let e = e.ok()?;
            let t: f64 = e.file_name().to_str()?.parse().ok()?;
            Some((t, e.path()))
        })
        .collect();
    times.sort_by(|a, b| a.0.total_cmp(&b.0));
    times.pop().unwrap().1
}

#[test]
fn closed_box_at_rest_stays_hydrostatic() {
    let bin = solver();
    let scene = water_box([4, 4, 10], [0.01, 0.01, 0.025], 1.0e5);
    let dir = tempfile::tempdir().unwrap();
    let case = dir.path();
    write_case(&cfddem::assemble::openfoam_case(&scene, 0.01, 0.2).unwrap(), case).unwrap();
    run("blockMesh", &[], case);
    run(bin.to_str().unwrap(), &["-standalone"], case);

    let t = last_time_dir(case);
    assert_eq!(t.file_name().unwrap(), "0.2", "the run ends at endTime");
    let n = 4 * 4 * 10;
    let u = read_field(&t.join("U"), n);
    let p = read_field(&t.join("p"), n);
    let (rho, g, h, p0) = (1000.0, 9.81, 0.025, 1.0e5);
    let mut worst_u: f64 = 0.0;
    let mut worst_p: f64 = 0.0;
    for (c, (u, p)) in centres(&scene).iter().zip(u.iter().zip(&p)) {
        worst_u = worst_u.max((u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt());
        let hydro = rho * g * (h - c[2]);
        worst_p = worst_p.max((p[0] - (p0 + hydro)).abs() / hydro);
    }
    eprintln!("hydrostatic box: max |u| = {worst_u:e} m/s, max |p - p_exact| / (rho g (h - z)) = {worst_p:e}");
    assert!(worst_u < 1e-6, "the water moved: max |u| = {worst_u:e} m/s");
    assert!(
        worst_p < 1e-3,
        "p is off the hydrostatic p0 + rho g (h - z) by {worst_p:e} of the hydrostatic part"
    );
}

/// Replaces the top wall's velocity condition of 0/U by a moving lid.
fn make_lid(case: &Path, speed: f64) {
    let path = case.join("0/U");
    let text = fs::read_to_string(&path).unwrap();
    let from = "    zmax\n    {\n        type            noSlip;\n    }\n";
    assert!(text.contains(from), "0/U has no noSlip zmax patch:\n{text}");
    let lid = format!("    zmax\n    {{\n        type            fixedValue;\n        value           uniform ({speed:?} 0 0);\n    }}\n");
    fs::write(&path, text.replace(from, &lid)).unwrap();
}

#[test]
fn lid_driven_cavity_matches_pimple_foam() {
    let bin = solver();
    // Re = U L / nu = 0.01 * 0.01 / 1e-6 = 100; Co = 0.1 at dt = 0.01 s.
    let (speed, cells) = (0.01, [10, 10, 10]);
    let scene = water_box(cells, [0.01, 0.01, 0.01], 0.0);
    let dir = tempfile::tempdir().unwrap();
    let ours = dir.path().join("cfddemFoam");
    let theirs = dir.path().join("pimpleFoam");
    for case in [&ours, &theirs] {
        write_case(&cfddem::assemble::openfoam_case(&scene, 0.01, 0.3).unwrap(), case).unwrap();
        make_lid(case, speed);
        run("blockMesh", &[], case);
    }
    // pimpleFoam knows no gravity: its kinematic p is our p_rgh (the same field and conditions).
    let p_rgh = fs::read_to_string(theirs.join("0/p_rgh")).unwrap();
    fs::write(
        theirs.join("0/p"),
        p_rgh.replace("object      p_rgh;", "object      p;"),
    )
    .unwrap();
    fs::remove_file(theirs.join("0/p_rgh")).unwrap();
    fs::remove_file(theirs.join("0/epsilon")).unwrap();

    run(bin.to_str().unwrap(), &["-standalone"], &ours);
    run("pimpleFoam", &[], &theirs);

    let n: usize = cells.iter().product();
    let (t_ours, t_theirs) = (last_time_dir(&ours), last_time_dir(&theirs));
    assert_eq!(t_ours.file_name(), t_theirs.file_name());
    let (u1, u2) = (read_field(&t_ours.join("U"), n), read_field(&t_theirs.join("U"), n));
    let (p1, p2) = (read_field(&t_ours.join("p_rgh"), n), read_field(&t_theirs.join("p"), n));
    let du = u1
        .iter()
        .zip(&u2)
        .flat_map(|(a, b)| a.iter().zip(b).map(|(x, y)| (x - y).abs()))
        .fold(0.0, f64::max);
    let umax = u2.iter().flatten().map(|x| x.abs()).fold(0.0, f64::max);
    let p_range = p2.iter().map(|p| p[0]).fold(f64::MIN, f64::max) - p2.iter().map(|p| p[0]).fold(f64::MAX, f64::min);
    let dp = p1.iter().zip(&p2).map(|(a, b)| (a[0] - b[0]).abs()).fold(0.0, f64::max);
    eprintln!(
        "cavity vs pimpleFoam at t = {:?}: max |dU| = {du:e} m/s (max |U| {umax:e}), max |dp| = {dp:e} m²/s² (range {p_range:e})",
        t_ours.file_name().unwrap()
    );
    assert!(umax > 0.2 * speed, "the lid did not drive the flow: max |U| = {umax:e}");
    assert!(du < 1e-6 * speed, "U differs from pimpleFoam's by {du:e} m/s");
    assert!(
        dp < 1e-4 * p_range,
        "p_rgh differs from pimpleFoam's p by {dp:e} (range {p_range:e})"
    );

    // Our reported p is p0 + rho (p_rgh + g.h): here p0 = 0, g.h = -9.81 (0.01 - z)... i.e. p - rho p_rgh
    // is the hydrostatic rho g (h - z).
    let p_si = read_field(&t_ours.join("p"), n);
    for (c, (p, prgh)) in centres(&scene).iter().zip(p_si.iter().zip(&p1)) {
        let hydro = 1000.0 * 9.81 * (0.01 - c[2]);
        assert!(
            (p[0] - 1000.0 * prgh[0] - hydro).abs() < 1e-9 * hydro.max(1.0),
            "p at {c:?}"
        );
    }
}

#[test]
fn without_cfddem_and_without_standalone_it_says_why() {
    let bin = solver();
    let scene = water_box([2, 2, 2], [0.01, 0.01, 0.01], 0.0);
    let dir = tempfile::tempdir().unwrap();
    write_case(&cfddem::assemble::openfoam_case(&scene, 0.01, 0.1).unwrap(), dir.path()).unwrap();
    run("blockMesh", &[], dir.path());
    let e = foam(bin, &[], dir.path()).expect_err("cfddemFoam without CFDDEM_RUN_ID must fail");
    assert!(e.contains("CFDDEM_RUN_ID is not set"), "{e}");
}

#[test]
fn cavity_on_two_ranks_matches_the_serial_run() {
    let bin = solver();
    let (speed, cells) = (0.01, [8, 8, 10]);
    let scene = water_box(cells, [0.01, 0.01, 0.01], 0.0);
    let dir = tempfile::tempdir().unwrap();
    let serial = dir.path().join("serial");
    let parallel = dir.path().join("parallel");
    for case in [&serial, &parallel] {
        write_case(&cfddem::assemble::openfoam_case(&scene, 0.01, 0.2).unwrap(), case).unwrap();
        make_lid(case, speed);
        run("blockMesh", &[], case);
    }
    run(bin.to_str().unwrap(), &["-standalone"], &serial);

    write_decompose_par_dict(scene.fluid.cells, &parallel, 2).unwrap();
    run("decomposePar", &[], &parallel);
    // Open MPI refuses root without these; WM_PROJECT_DIR must reach the ranks.
    let out = Command::new("mpirun")
        .args(["-np", "2", "-x", "WM_PROJECT_DIR"])
        .arg(bin)
        .args(["-standalone", "-parallel", "-case"])
        .arg(&parallel)
        .env("WM_PROJECT_DIR", "/usr/share/openfoam")
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .env("OMPI_MCA_rmaps_base_oversubscribe", "1")
        .output()
        .expect("cannot run mpirun");
    assert!(
        out.status.success(),
        "mpirun -np 2 cfddemFoam -standalone -parallel failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    run("reconstructPar", &["-latestTime"], &parallel);

    let n: usize = cells.iter().product();
    let (ts, tp) = (last_time_dir(&serial), last_time_dir(&parallel));
    assert_eq!(ts.file_name(), tp.file_name());
    let (us, up) = (read_field(&ts.join("U"), n), read_field(&tp.join("U"), n));
    let du = us
        .iter()
        .zip(&up)
        .flat_map(|(a, b)| a.iter().zip(b).map(|(x, y)| (x - y).abs()))
        .fold(0.0, f64::max);
    let (ps, pp) = (read_field(&ts.join("p"), n), read_field(&tp.join("p"), n));
    let dp = ps.iter().zip(&pp).map(|(a, b)| (a[0] - b[0]).abs()).fold(0.0, f64::max);
    eprintln!("cavity on 2 ranks vs serial: max |dU| = {du:e} m/s, max |dp| = {dp:e} Pa");
    // The linear solvers converge to 1e-10 absolute; the decomposition changes only their path.
    assert!(du < 1e-6 * speed, "U on 2 ranks differs from serial by {du:e} m/s");
    assert!(dp < 1e-4, "p on 2 ranks differs from serial by {dp:e} Pa");
}

/// Code lines as adapters/openfoam/count-lines.sh counts them: not blank, not a `//` line, not in
/// a `/* ... */` block.
fn code_lines(text: &str) -> usize {
    let mut in_block = false;
    text.lines()
        .map(str::trim)
        .filter(|l| {
            let comment = in_block || l.starts_with("/*");
            if comment {
                in_block = !l.contains("*/");
            }
            !(comment || l.is_empty() || l.starts_with("//"))
        })
        .count()
}

#[test]
fn the_adapter_stays_under_600_code_lines() {
    let dir = repo().join("adapters/openfoam");
    let n: usize = fs::read_dir(dir.join("cfddemFoam"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| matches!(p.extension().and_then(|x| x.to_str()), Some("C" | "H")))
        .map(|p| code_lines(&fs::read_to_string(p).unwrap()))
        .sum();
    let script = Command::new("sh").arg(dir.join("count-lines.sh")).output().unwrap();
    let counted = String::from_utf8(script.stdout).unwrap();
    assert_eq!(counted.trim(), n.to_string(), "count-lines.sh counts otherwise");
    assert!(n < 600, "cfddemFoam/ has {n} code lines: keep the adapter under 600");
}

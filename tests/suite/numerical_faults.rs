//! Numerical faults (issue 6 §2): each stops the run with exit 3 and one line naming the
//! quantity, where (particle or cell and its position) and when, and leaves the state it stopped
//! at: the last VTK frame, `fault.ckpt` (particles and fluid, readable like any checkpoint) and
//! summary.json with `"fault"`. Bad set-ups found at the start (over-packed cells) exit 2.

use cfddem::checkpoint::Checkpoint;
use cfddem::coupling::faults::check_fluid_fields;
use cfddem::mesh::{RectilinearMesh, Vec3};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const WC: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/cases/checkpoint/wc.toml");
const DEM: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/cases/checkpoint/dem.toml");
const VOID: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/cases/faults/void_fraction.toml");

fn out_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cfddem-fault-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// A copy of `case` with `edit` applied, in a folder of its own.
fn edited(case: &str, tag: &str, edit: impl Fn(String) -> String) -> PathBuf {
    let dir = out_dir(&format!("{tag}-case"));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("case.toml");
    std::fs::write(&path, edit(std::fs::read_to_string(case).unwrap())).unwrap();
    path
}

fn run(case: &Path, out: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cfddem"))
        .args(["run", case.to_str().unwrap(), "--quiet", "--threads", "1", "--out"])
        .arg(out)
        .output()
        .unwrap()
}

/// The one error line of a run that stopped with `code`.
fn error_line(o: &Output, code: i32) -> String {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(code), "{err}");
    let lines: Vec<&str> = err.lines().filter(|l| !l.starts_with("warning:")).collect();
    assert_eq!(lines.len(), 1, "{err}");
    assert!(lines[0].starts_with("error: "), "{err}");
    lines[0].to_string()
}

/// The state a fault leaves: fault.ckpt at the fault's time, summary.json naming it, the frame.
fn assert_fault_state(out: &Path, words: &str, fluid: bool) {
    let ck = Checkpoint::read(&out.join("fault.ckpt")).unwrap();
    assert_eq!(ck.fluid.is_some(), fluid);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let fault = summary["fault"].as_str().unwrap();
    assert!(fault.contains(words), "{fault}");
    assert_eq!(summary["simulated_seconds"].as_f64().unwrap(), ck.dem.time);
    let cells = std::fs::read_to_string(out.join("fault_fluid.vtk"));
    assert_eq!(cells.is_ok(), fluid);
    if let Ok(c) = cells {
        assert!(
            c.contains("DATASET RECTILINEAR_GRID") && c.contains("SCALARS void_fraction_unclamped"),
            "{c}"
        );
    }
    let pvd = std::fs::read_to_string(out.join("particles.pvd")).unwrap();
    assert!(pvd.contains(&format!("timestep=\"{:.9e}\"", ck.dem.time)), "{pvd}");
}

#[test]
fn mach_above_the_limit_stops_the_run_naming_the_cell() {
    let case = edited(WC, "mach", |t| {
        t.replace("sound_speed = 6.0", "sound_speed = 6.0\nmax_mach = 0.002")
    });
    let out = out_dir("mach");
    let line = error_line(&run(&case, &out), 3);
    for w in [
        "Mach number",
        "in cell (",
        "at x = (",
        "at t = ",
        "max_mach = 0.002",
        "sound_speed",
    ] {
        assert!(line.contains(w), "no `{w}` in {line}");
    }
    assert!(line.contains("fault.ckpt"), "{line}");
    assert_fault_state(&out, "Mach number", true);
    // The fault state is for inspection only.
    let fault = out.join("fault.ckpt");
    let line = error_line(
        &Command::new(env!("CARGO_BIN_EXE_cfddem"))
            .args([
                "run",
                case.to_str().unwrap(),
                "--quiet",
                "--restart",
                fault.to_str().unwrap(),
            ])
            .output()
            .unwrap(),
        2,
    );
    assert!(
        line.contains("numerical fault stopped at") && line.contains("Mach number"),
        "{line}"
    );
    let _ = std::fs::remove_dir_all(&out);
    let _ = std::fs::remove_dir_all(case.parent().unwrap());
}

#[test]
fn void_fraction_below_zero_stops_the_run_naming_the_cell() {
    let out = out_dir("eps");
    let line = error_line(&run(Path::new(VOID), &out), 3);
    for w in [
        "void fraction ε = -",
        "outside (0, 1]",
        "in cell (",
        "at x = (",
        "at t = ",
        "kernel",
    ] {
        assert!(line.contains(w), "no `{w}` in {line}");
    }
    assert_fault_state(&out, "void fraction", true);
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn over_packed_cells_at_the_start_are_a_case_error() {
    // Cells of half a diameter: each sphere's whole volume lands in a cell smaller than itself.
    let case = edited(VOID, "eps0", |t| t.replace("cells = [4, 4, 12]", "cells = [8, 8, 24]"));
    let out = out_dir("eps0");
    let line = error_line(&run(&case, &out), 2);
    assert!(line.contains("the initial particles: void fraction ε = -"), "{line}");
    assert!(line.contains("at t = 0.000000e0 s"), "{line}");
    let _ = std::fs::remove_dir_all(&out);
    let _ = std::fs::remove_dir_all(case.parent().unwrap());
}

#[test]
fn an_overlap_beyond_the_limit_stops_the_run() {
    let case = edited(DEM, "overlap", |t| t + "\n[dem]\nmax_overlap = 0.002\n");
    let out = out_dir("overlap");
    let line = error_line(&run(&case, &out), 3);
    for w in ["overlap 0.0", "at particle ", "at t = ", "max_overlap = 0.002"] {
        assert!(line.contains(w), "no `{w}` in {line}");
    }
    assert_fault_state(&out, "overlap", false);
    let _ = std::fs::remove_dir_all(&out);
    let _ = std::fs::remove_dir_all(case.parent().unwrap());
}

#[test]
fn non_finite_fluid_fields_are_named_with_their_cell() {
    let mesh = RectilinearMesh::uniform(Vec3::zeros(), Vec3::new(3.0, 2.0, 1.0), [3, 2, 1]);
    let n = mesh.n_cells();
    let (mut u, mut p, mut g) = (vec![Vec3::zeros(); n], vec![1e5; n], vec![Vec3::zeros(); n]);
    assert!(check_fluid_fields(&mesh, &u, &p, &g, 0.5).is_ok());
    p[4] = f64::NAN;
    let m = check_fluid_fields(&mesh, &u, &p, &g, 0.5).unwrap_err();
    assert!(
        m.contains(
            "non-finite fluid pressure in cell (1, 1, 0) at x = (1.5000e0, 1.5000e0, 5.0000e-1) m at t = 5.000000e-1 s"
        ),
        "{m}"
    );
    p[4] = 1e5;
    g[2].y = f64::INFINITY;
    assert!(check_fluid_fields(&mesh, &u, &p, &g, 0.5)
        .unwrap_err()
        .contains("pressure gradient in cell (2, 0, 0)"));
    u[0].x = f64::NAN;
    // Velocity is checked first.
    assert!(check_fluid_fields(&mesh, &u, &p, &g, 0.5)
        .unwrap_err()
        .contains("fluid velocity in cell (0, 0, 0)"));
}

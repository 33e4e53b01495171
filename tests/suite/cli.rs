//! The command line as a user meets it: every bad case file gives one clear line on stderr and
//! exit code 2, never a panic; `check` and `run` work on a good case.

use std::process::Command;

fn cfddem(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_cfddem")).args(args).output().unwrap()
}

#[test]
fn every_bad_case_exits_2_with_one_line_and_no_panic() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/cases/bad");
    let mut n = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        n += 1;
        for cmd in ["check", "run"] {
            let out = cfddem(
                &[cmd, path.to_str().unwrap(), "--quiet"]
                    .iter()
                    .filter(|a| cmd == "run" || **a != "--quiet")
                    .cloned()
                    .collect::<Vec<_>>(),
            );
            let err = String::from_utf8_lossy(&out.stderr);
            assert_eq!(
                out.status.code(),
                Some(2),
                "{cmd} {}: exit {:?}, stderr {err}",
                path.display(),
                out.status.code()
            );
            assert!(
                !err.contains("panicked") && !err.contains("RUST_BACKTRACE"),
                "{}: {err}",
                path.display()
            );
            let lines: Vec<&str> = err.lines().filter(|l| !l.starts_with("warning:")).collect();
            assert_eq!(lines.len(), 1, "{}: expected one error line, got {err}", path.display());
            assert!(lines[0].starts_with("error: "), "{err}");
        }
    }
    assert!(n >= 20, "the bad-case corpus has {n} files");
}

#[test]
fn missing_case_and_bad_option_are_clear() {
    let out = cfddem(&["check", "/no/such/case"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("/no/such/case"), "{err}");
    let out = cfddem(&["run", "x", "--fluid", "water"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("possible values"));
}

#[test]
fn check_prints_derived_numbers() {
    let out = cfddem(&["check", concat!(env!("CARGO_MANIFEST_DIR"), "/openfoam-case/dem-bed")]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    for needle in [
        "10000",
        "Rayleigh time",
        "6.119e-5",
        "Δt = 1e-5",
        "25000 steps",
        "memory",
    ] {
        assert!(text.contains(needle), "check output lacks {needle:?}:\n{text}");
    }
    let out = cfddem(&[
        "check",
        concat!(env!("CARGO_MANIFEST_DIR"), "/openfoam-case/dem-bed"),
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v.is_object());
}

#[test]
fn run_writes_vtk_series_and_summary() {
    let out_dir = std::env::temp_dir().join(format!("cfddem-cli-run-{}", std::process::id()));
    let case = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/cases/good/lattice");
    let out = cfddem(&[
        "run",
        case,
        "--quiet",
        "--threads",
        "1",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("summary.json")).unwrap()).unwrap();
    for key in [
        "case",
        "backend",
        "particles",
        "cells",
        "simulated_seconds",
        "wall_seconds",
        "dem_steps",
        "fluid_steps",
        "max_mach",
    ] {
        assert!(s.get(key).is_some(), "summary.json lacks {key}");
    }
    let pvd = std::fs::read_to_string(out_dir.join("particles.pvd")).unwrap();
    let frames = pvd.matches("<DataSet").count();
    assert!(frames >= 2, "{pvd}");
    let first = out_dir.join("vtk/particles_000000.vtu");
    let vtu = std::fs::read_to_string(first).unwrap();
    for field in ["diameter", "velocity", "spin", "force", "material"] {
        assert!(vtu.contains(&format!("Name=\"{field}\"")), "vtu lacks {field}");
    }
    let _ = std::fs::remove_dir_all(&out_dir);
}

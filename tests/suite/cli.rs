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

/// `--set PATH=VALUE` edits the case before it is read: the run uses the edit (its summary
/// shows the end time and the particles' mass changed), the edited case is written to the
/// output folder, and a bad path or value is one clear line with exit code 2.
#[test]
fn set_edits_the_case_before_it_is_read() {
    let out_dir = std::env::temp_dir().join(format!("cfddem-cli-set-{}", std::process::id()));
    let case = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/cases/good/lattice");
    let json = |args: &[&str]| -> serde_json::Value {
        let out = cfddem(args);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let plain = json(&["check", case, "--json"]);
    let edited = json(&[
        "check",
        case,
        "--json",
        "--set",
        "materials.0.density=1250",
        "--set",
        "time.end=0.05",
    ]);
    let mass = |r: &serde_json::Value| r["total_mass"].as_f64().unwrap();
    let steps = |r: &serde_json::Value| r["steps"].as_f64().unwrap();
    // Every particle of the lattice is glass: half the density, half the mass.
    assert!((mass(&edited) / mass(&plain) - 0.5).abs() < 1e-12);
    assert!(
        (steps(&edited) / steps(&plain) - 0.25).abs() < 1e-3,
        "{} {}",
        steps(&edited),
        steps(&plain)
    );
    // An element of an inline array (the box height), the other elements kept.
    let taller = json(&["check", case, "--json", "--set", "domain.max.2=0.01"]);
    assert_eq!(taller["domain_size"], serde_json::json!([0.0044, 0.0055, 0.01]));

    let out = cfddem(&[
        "run",
        case,
        "--quiet",
        "--no-vtk",
        "--threads",
        "1",
        "--set",
        "time.end=0.02",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("summary.json")).unwrap()).unwrap();
    assert!((s["simulated_seconds"].as_f64().unwrap() - 0.02).abs() < 2e-5, "{s}");
    let written = std::fs::read_to_string(out_dir.join("case.toml")).unwrap();
    assert!(written.contains("end = 0.02"), "{written}");
    // The rest of the file as it was, comments included.
    let original = std::fs::read_to_string(format!("{case}/case.toml")).unwrap();
    assert_eq!(written.lines().count(), original.lines().count());
    let _ = std::fs::remove_dir_all(&out_dir);

    for (set, says) in [
        ("materials.0.densty=1", "unknown field `densty`, expected one of"),
        ("materials.7.density=1", "materials has 1 entry, not 8"),
        ("time.end", "no '='"),
        ("time.end=1e-3x", "is not a TOML value"),
        ("time.end.x=1", "time.end is a value"),
        ("time.end=-1", "time.end"),
    ] {
        let out = cfddem(&["check", case, "--set", set]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{set}: {err}");
        assert!(err.contains(says), "{set}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{set}: {err}");
        assert!(!err.contains("panicked"), "{set}: {err}");
    }
}

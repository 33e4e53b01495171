//! `cfddem compare` on real OpenFOAM and the wc solver (segregation-small over its first 0.1 s,
//! with a two-point Mach sweep), then the meshio checks of tests/scripts/check_vtk.py on both
//! runs' VTK output. Needs cfddemFoam (adapters/openfoam/build.sh, run by tests/run-all.sh).

use crate::shipped;

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

fn case(name: &str) -> String {
    format!("{}/openfoam-case/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn compare(out: &Path, extra: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_cfddem"))
        .arg("compare")
        .args(extra)
        .arg("--out")
        .arg(out)
        .arg("--quiet")
        .output()
        .unwrap()
}

fn python() -> PathBuf {
    let o = Command::new("bash")
        .arg(format!("{}/tests/scripts/venv.sh", env!("CARGO_MANIFEST_DIR")))
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "tests/scripts/venv.sh failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    PathBuf::from(String::from_utf8_lossy(&o.stdout).trim())
}

#[test]
fn compare_segregation_small_on_both_back_ends_with_a_mach_sweep() {
    let out = std::env::temp_dir().join(format!("cfddem-compare-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let o = compare(
        &out,
        &[
            &case("segregation-small"),
            "--end",
            "0.1",
            "--mach-sweep",
            "6,12",
            "--slices",
            "4",
        ],
    );
    assert!(
        o.status.success(),
        "compare failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let r: Value = serde_json::from_str(&std::fs::read_to_string(out.join("report.json")).unwrap()).unwrap();
    println!("{}", String::from_utf8_lossy(&o.stdout));

    // The runs took turns in four slices (each going on from its checkpoint).
    assert_eq!(r["slices"].as_u64(), Some(4));
    assert!(r["dem_time_ratio"].as_f64().is_some_and(|x| x > 0.0));

    // Both back-ends start from the same particles: the case's seed fixes the fill.
    assert_eq!(r["initial_particles_identical"], Value::Bool(true));

    // The target: the segregation index curves within 5 %.
    let curves = r["curve_difference"].as_f64().unwrap();
    assert!(curves <= 0.05, "S(t) curves differ by {:.2} % (> 5 %)", 100.0 * curves);

    // Fields at every output time (11 frames over 0.1 s): ε is close because the particles are;
    // the liquid velocities differ more (the wc liquid carries sound waves of Mach ~0.01, the
    // same order as the settling flow), but stay within the flow's own scale.
    let diffs = r["field_differences"].as_array().unwrap();
    assert_eq!(diffs.len(), 6, "fluid frames at common times");
    for d in diffs {
        let (t, e, u, uref) = (
            d["time"].as_f64().unwrap(),
            d["eps_rms"].as_f64().unwrap(),
            d["u_rms"].as_f64().unwrap(),
            d["u_rms_reference"].as_f64().unwrap(),
        );
        assert!(e <= 0.03, "RMS Δε = {e:.3e} at t = {t} (> 0.03)");
        assert!(
            u <= uref + 1e-6,
            "RMS |Δu| = {u:.3e} m/s at t = {t} exceeds RMS |u| = {uref:.3e}"
        );
    }

    // The sweep: doubling c0 roughly halves the Mach number (u is set by the particles, not by
    // c0), and keeps S within the tolerance of OpenFOAM's.
    let sweep = r["sweep"].as_array().unwrap();
    assert_eq!(sweep.len(), 2);
    let mach = |k: usize| sweep[k]["max_mach"].as_f64().unwrap();
    assert!(mach(0) < 0.1 && mach(1) < 0.1);
    let ratio = mach(1) / mach(0);
    assert!(
        (0.35..0.7).contains(&ratio),
        "Mach at c0 = 12 over c0 = 6: {ratio:.2} (expected about 0.5)"
    );
    for row in sweep {
        let d = row["relative_difference"].as_f64().unwrap();
        assert!(
            d.abs() <= 0.05,
            "S at c0 = {}: {:+.2} % from OpenFOAM",
            row["sound_speed"],
            100.0 * d
        );
    }
    assert!(r["cheapest_sound_speed_within_tolerance"].is_number());

    // The report and its plots.
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    for section in [
        "## Results",
        "## Fields",
        "## Cost",
        "## Mach sweep",
        "segregation_index_final",
    ] {
        assert!(md.contains(section), "report.md lacks {section}");
    }
    for png in r["plots"].as_array().unwrap() {
        let path = out.join(png.as_str().unwrap());
        let bytes = std::fs::read(&path).unwrap();
        assert!(
            &bytes[1..4] == b"PNG" && bytes.len() > 5000,
            "{} is not a drawn PNG",
            path.display()
        );
    }
    assert!(r["plots"].as_array().unwrap().len() >= 7);

    // meshio reads both runs' VTK: finite fields, ε in (0, 1], constant particle count and mass,
    // and the two back-ends' fields agree within the script's stated tolerances.
    let py = python();
    let script = format!("{}/tests/scripts/check_vtk.py", env!("CARGO_MANIFEST_DIR"));
    let o = Command::new(py)
        .arg(script)
        .arg(out.join("wc"))
        .arg(out.join("wc-c0-12"))
        .arg("--against")
        .arg(out.join("openfoam"))
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    println!("{text}");
    assert!(
        o.status.success(),
        "check_vtk.py: {text}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(text.contains("all checks passed"));
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn compare_refuses_a_case_without_liquid_and_a_bad_sweep() {
    let out = std::env::temp_dir().join(format!("cfddem-compare-bad-{}", std::process::id()));
    let o = compare(&out, &[&case("dem-bed")]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("no liquid to compare") && err.contains("[fluid]"), "{err}");
    let o = compare(&out, &[&case("segregation-small"), "--mach-sweep", "5,0"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("--mach-sweep") && err.contains("positive"), "{err}");
    let _ = std::fs::remove_dir_all(&out);
}

/// `--reuse` continues an unfinished run from its checkpoint instead of starting it again, and
/// the continued run is the run that was not interrupted, to the bit.
#[test]
fn compare_reuse_continues_an_unfinished_run_from_its_checkpoint() {
    let case = shipped::case_with_time("segregation-small", 0.06, 0.02);
    let out = std::env::temp_dir().join(format!("cfddem-compare-reuse-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let cfddem = |args: &[&str], dir: &Path| {
        Command::new(env!("CARGO_BIN_EXE_cfddem"))
            .args(args)
            .arg(&case)
            .arg("--out")
            .arg(dir)
            .output()
            .unwrap()
    };
    // The wc run of the study stopped half-way with a checkpoint (as SIGINT would leave it).
    let o = cfddem(
        &["run", "--quiet", "--fluid", "wc", "--stop-at", "0.03"],
        &out.join("wc"),
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));

    // In three slices: the OpenFOAM run and the rest of the wc run take turns.
    let o = cfddem(&["compare", "--quiet", "--reuse", "--slices", "3"], &out);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "compare failed: {err}");
    assert!(err.contains("continuing the unfinished wc run"), "not continued: {err}");
    assert!(
        !err.contains("running segregation-small on wc"),
        "started afresh: {err}"
    );
    let summary: Value = serde_json::from_str(&std::fs::read_to_string(out.join("wc/summary.json")).unwrap()).unwrap();
    assert!((summary["simulated_seconds"].as_f64().unwrap() - 0.06).abs() < 1e-4);

    // The same wc run without the interruption: the global series agree to the bit.
    let straight = out.join("straight");
    let o = cfddem(&["run", "--quiet", "--fluid", "wc"], &straight);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let a = std::fs::read_to_string(out.join("wc/series.csv")).unwrap();
    let b = std::fs::read_to_string(straight.join("series.csv")).unwrap();
    assert_eq!(a, b, "the continued run differs from the uninterrupted one");

    // The OpenFOAM run, stopped and restarted at each slice's end, is its uninterrupted run.
    let straight = out.join("straight-openfoam");
    let o = cfddem(&["run", "--quiet", "--fluid", "openfoam"], &straight);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let a = std::fs::read_to_string(out.join("openfoam/series.csv")).unwrap();
    let b = std::fs::read_to_string(straight.join("series.csv")).unwrap();
    assert_eq!(a, b, "the sliced OpenFOAM run differs from the uninterrupted one");
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("took turns in 3 slices"), "{md}");
    let _ = std::fs::remove_dir_all(&out);
    let _ = std::fs::remove_dir_all(case.parent().unwrap());
}

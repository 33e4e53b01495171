//! Ten Cate et al. (2002) E1–E4 on the built-in wc back-end with the shipped cases' default
//! settings: the terminal settling velocity (largest settling speed) within 10 % of the
//! experiment's u∞ (issue 3 §4). Each case is a real `cfddem run` of openfoam-case/sedimentation-E*.

use std::process::Command;

fn run(case: &str) -> (f64, f64) {
    let out = std::env::temp_dir().join(format!("cfddem-{case}-{}", std::process::id()));
    let status = Command::new(env!("CARGO_BIN_EXE_cfddem"))
        .args([
            "run",
            &format!("{}/openfoam-case/{case}", env!("CARGO_MANIFEST_DIR")),
            "--no-vtk",
            "--quiet",
            "--threads",
            "1",
            "--out",
        ])
        .arg(&out)
        .status()
        .unwrap();
    assert!(status.success(), "{case} failed");
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["backend"], "wc");
    assert!(s["max_mach"].as_f64().unwrap() < 0.1);
    assert!(out.join("settling.csv").exists());
    let got = s["terminal_velocity"].as_f64().unwrap();
    let experiment = s["experiment_terminal_velocity"].as_f64().unwrap();
    let _ = std::fs::remove_dir_all(&out);
    (got, experiment)
}

fn check(case: &str) {
    let (got, u_inf) = run(case);
    let err = got / u_inf - 1.0;
    assert!(
        err.abs() < 0.10,
        "{case}: terminal velocity {got:.4} m/s vs experiment {u_inf} m/s ({:+.1} %)",
        100.0 * err
    );
}

#[test]
fn ten_cate_e1() {
    check("sedimentation-E1");
}

#[test]
fn ten_cate_e2() {
    check("sedimentation-E2");
}

#[test]
fn ten_cate_e3() {
    check("sedimentation-E3");
}

#[test]
fn ten_cate_e4() {
    check("sedimentation-E4");
}

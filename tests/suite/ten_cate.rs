//! Ten Cate et al. (2002) E1–E4 on the built-in wc back-end with the shipped cases' default
//! settings: the terminal settling velocity (largest settling speed) within 10 % of the
//! experiment's u∞ (issue 3 §4). Each case is a real `cfddem run` of openfoam-case/sedimentation-E*.

use crate::shipped;
use shipped::run_case;

fn run(case: &str) -> (f64, f64) {
    let (s, out) = run_case(case, &["--threads", "1"]);
    assert_eq!(s["backend"], "wc");
    assert!(s["max_mach"].as_f64().unwrap() < 0.1);
    assert!(out.join("settling.csv").exists() && out.join("settling.png").exists());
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

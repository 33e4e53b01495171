//! Running a shipped case (openfoam-case/<name>) with the real `cfddem run`, for the tests that
//! check a whole run: the summary and the output folder, which the caller removes when done.

use std::path::PathBuf;
use std::process::Command;

/// `cfddem run openfoam-case/<name> --no-vtk --quiet --out <tmp> <extra>`; panics with the
/// run's error if it fails. Returns summary.json and the output folder.
pub fn run_case(name: &str, extra: &[&str]) -> (serde_json::Value, PathBuf) {
    let tag: String = extra
        .iter()
        .map(|a| a.trim_start_matches('-'))
        .collect::<Vec<_>>()
        .join("-");
    let out = std::env::temp_dir().join(format!("cfddem-{name}-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let o = Command::new(env!("CARGO_BIN_EXE_cfddem"))
        .arg("run")
        .arg(format!("{}/openfoam-case/{name}", env!("CARGO_MANIFEST_DIR")))
        .args(["--no-vtk", "--quiet", "--out"])
        .arg(&out)
        .args(extra)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{name} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let summary = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    (summary, out)
}

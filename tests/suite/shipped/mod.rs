//! Running a shipped case (openfoam-case/<name>) with the real `cfddem run`, for the tests that
//! check a whole run: the summary and the output folder, which the caller removes when done.
#![allow(dead_code)] // each test file uses a part

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};

/// A fresh output folder per run, also for runs of one case started at once.
fn out_dir(name: &str) -> PathBuf {
    static RUNS: AtomicUsize = AtomicUsize::new(0);
    let k = RUNS.fetch_add(1, Ordering::Relaxed);
    let out = std::env::temp_dir().join(format!("cfddem-{name}-{}-{k}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    out
}

/// Starts `cfddem run openfoam-case/<name> --no-vtk --quiet --out <tmp> <extra>` with its stderr
/// piped; returns the child and the output folder.
pub fn spawn_case(name: &str, extra: &[&str]) -> (Child, PathBuf) {
    let case = PathBuf::from(format!("{}/openfoam-case/{name}", env!("CARGO_MANIFEST_DIR")));
    spawn_case_at(&case, false, extra)
}

/// As [`spawn_case`] for a case anywhere (a folder holding case.toml, e.g. one written by
/// [`case_with_time`]); `vtk` leaves the VTK frames on.
pub fn spawn_case_at(case: &Path, vtk: bool, extra: &[&str]) -> (Child, PathBuf) {
    let name = case
        .file_name()
        .map_or("case".into(), |n| n.to_string_lossy().into_owned());
    let out = out_dir(&name);
    let child = Command::new(env!("CARGO_BIN_EXE_cfddem"))
        .arg("run")
        .arg(case)
        .args(if vtk {
            &["--quiet"][..]
        } else {
            &["--no-vtk", "--quiet"][..]
        })
        .arg("--out")
        .arg(&out)
        .args(extra)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    (child, out)
}

/// A copy of the shipped case `name` with its `[time] end` and `output_interval` replaced (a
/// short run, frequent writes), in a fresh folder named after the case; returns the folder.
pub fn case_with_time(name: &str, end: f64, output_interval: f64) -> PathBuf {
    case_edited(name, |doc| {
        doc["time"]["end"] = toml_edit::value(end);
        doc["time"]["output_interval"] = toml_edit::value(output_interval);
    })
}

/// A copy of the shipped case `name` changed by `edit`, in a fresh folder named after the case;
/// returns the folder.
pub fn case_edited(name: &str, edit: impl FnOnce(&mut toml_edit::DocumentMut)) -> PathBuf {
    let src = format!("{}/openfoam-case/{name}/case.toml", env!("CARGO_MANIFEST_DIR"));
    let mut doc: toml_edit::DocumentMut = std::fs::read_to_string(&src).unwrap().parse().unwrap();
    edit(&mut doc);
    let dir = out_dir(&format!("case-{name}")).join(name);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("case.toml"), doc.to_string()).unwrap();
    dir
}

/// summary.json of a finished run; panics with the run's error if it failed.
pub fn finished(child: Child, name: &str, out: &std::path::Path) -> serde_json::Value {
    let o = child.wait_with_output().unwrap();
    assert!(
        o.status.success(),
        "{name} failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

/// Runs the case to the end: its summary.json and output folder.
pub fn run_case(name: &str, extra: &[&str]) -> (serde_json::Value, PathBuf) {
    let (child, out) = spawn_case(name, extra);
    (finished(child, name, &out), out)
}

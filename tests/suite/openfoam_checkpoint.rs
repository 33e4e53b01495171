//! Checkpoint and restart on the OpenFOAM back-end (issue 6 §1; needs cfddemFoam, built by
//! adapters/openfoam/build.sh): OpenFOAM's state is its time directory at the checkpoint's time.
//! - a run stopped between two periodic writes and restarted from that time directory ends as
//!   the uninterrupted run (cfddemFoam writes 17 significant digits, which read back exactly, so
//!   here the continuation is bit-identical too: series.csv and the particle state);
//! - periodic checkpoints land on OpenFOAM writes (no checkpoint is skipped);
//! - SIGTERM: cfddem stops cfddemFoam cleanly (it writes its time directory and exits 0), exits
//!   143, and the restart continues from that directory.

use cfddem::checkpoint::Checkpoint;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

const CASE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/cases/checkpoint/wc.toml");

fn out_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cfddem-ofckpt-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn cfddem(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cfddem")).args(args).output().unwrap()
}

fn run(case: &str, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "run",
        case,
        "--fluid",
        "openfoam",
        "--quiet",
        "--no-vtk",
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    cfddem(&args)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn assert_ok(o: &Output, what: &str) {
    assert!(o.status.success(), "{what}: exit {:?}: {}", o.status.code(), stderr(o));
    assert!(!stderr(o).contains("no checkpoint"), "{what}: {}", stderr(o));
}

fn newest(out: &Path) -> Checkpoint {
    Checkpoint::read(&cfddem::checkpoint::store::resolve(out).unwrap().0).unwrap()
}

/// The OpenFOAM time directory whose time is `t`.
fn time_dir(out: &Path, t: f64) -> Option<String> {
    cfddem::fluid::openfoam::restart::time_dir_at(&out.join("openfoam"), 1, t, 1e-9)
}

#[test]
fn an_openfoam_run_restarts_from_its_time_directory() {
    let a = out_dir("a");
    let b = out_dir("b");
    assert_ok(&run(CASE, &a, &[]), "the uninterrupted run");
    // Periodic checkpoints every 0.05 s rounded to OpenFOAM writes; each has its time directory.
    let ca = newest(&a);
    assert!(time_dir(&a, ca.dem.time).is_some());
    let o = run(CASE, &b, &["--stop-at", "0.0737"]);
    assert_ok(&o, "the stopped run");
    let stopped = newest(&b);
    let dir = time_dir(&b, stopped.dem.time).expect("the time directory of the stop");
    // Restarted with the case as given; cfddemFoam starts from that directory.
    let o = cfddem(&[
        "run",
        CASE,
        "--fluid",
        "openfoam",
        "--quiet",
        "--no-vtk",
        "--restart",
        b.to_str().unwrap(),
    ]);
    assert_ok(&o, "the restart");
    let control = std::fs::read_to_string(b.join("openfoam/system/controlDict")).unwrap();
    assert!(control.contains(&format!("startTime       {dir};")), "{control}");
    let log = std::fs::read_to_string(b.join("openfoam/log.cfddemFoam")).unwrap();
    assert!(log.contains("cfddem: stop"), "{log}");
    let cb = newest(&b);
    assert_eq!(ca.dem.steps, cb.dem.steps);
    let series = |d: &Path| std::fs::read(d.join("series.csv")).unwrap();
    assert!(series(&a) == series(&b), "series.csv differs");
    let (pa, pb) = (&ca.dem.particles, &cb.dem.particles);
    let bits = |v: &[cfddem::mesh::Vec3]| v.iter().flat_map(|x| x.iter().map(|c| c.to_bits())).collect::<Vec<_>>();
    assert_eq!(bits(&pa.position), bits(&pb.position));
    assert_eq!(bits(&pa.velocity), bits(&pb.velocity));
    let fluid_steps = |d: &Path| -> u64 {
        let s: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap();
        s["fluid_steps"].as_u64().unwrap()
    };
    assert_eq!(fluid_steps(&a), fluid_steps(&b));
    let _ = std::fs::remove_dir_all(&a);
    let _ = std::fs::remove_dir_all(&b);
}

#[test]
fn sigterm_stops_cfddemfoam_cleanly_and_the_run_continues() {
    let out = out_dir("sigterm");
    let case_dir = out_dir("sigterm-case");
    std::fs::create_dir_all(&case_dir).unwrap();
    let long = case_dir.join("case.toml");
    let text = std::fs::read_to_string(CASE).unwrap();
    std::fs::write(&long, text.replace("end = 0.15", "end = 50.0")).unwrap();
    let child = Command::new(env!("CARGO_BIN_EXE_cfddem"))
        .args([
            "run",
            long.to_str().unwrap(),
            "--fluid",
            "openfoam",
            "--quiet",
            "--no-vtk",
            "--out",
        ])
        .arg(&out)
        .stderr(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    let started = std::time::Instant::now();
    while std::fs::read_to_string(out.join("series.csv")).map_or(0, |s| s.lines().count()) < 4 {
        assert!(started.elapsed().as_secs() < 120, "the run did not start");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(143), "{}", stderr(&o));
    assert!(stderr(&o).contains("interrupted by SIGTERM"), "{}", stderr(&o));
    let log = std::fs::read_to_string(out.join("openfoam/log.cfddemFoam")).unwrap();
    assert!(log.contains("cfddem: stop") && log.trim_end().ends_with("End"), "{log}");
    let ck = newest(&out);
    assert!(
        time_dir(&out, ck.dem.time).is_some(),
        "no time directory at {}",
        ck.dem.time
    );
    let short = case_dir.join("short.toml");
    let end = ck.dem.time + 0.01;
    std::fs::write(&short, text.replace("end = 0.15", &format!("end = {end}"))).unwrap();
    let o = cfddem(&[
        "run",
        short.to_str().unwrap(),
        "--fluid",
        "openfoam",
        "--quiet",
        "--no-vtk",
        "--restart",
        out.to_str().unwrap(),
    ]);
    assert_ok(&o, "the restart after SIGTERM");
    assert!((newest(&out).dem.time - end).abs() < 1e-4);
    let _ = std::fs::remove_dir_all(&out);
    let _ = std::fs::remove_dir_all(&case_dir);
}

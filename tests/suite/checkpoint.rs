//! Checkpoint and restart through the real `cfddem run` (issue 6 §1):
//! - a wc-coupled run stopped mid-way (`--stop-at`, which takes the signal path) and restarted ends
//!   in the same bits as the uninterrupted run: particles, contact history, neighbour list, fluid
//!   state, series.csv, every VTK frame, the figures; on another thread count too;
//! - the same for a DEM-only run;
//! - SIGTERM to a running `cfddem run` exits 143 with a checkpoint that a restart (with a later
//!   end time) continues from;
//! - a truncated or damaged checkpoint, and a changed case file, are refused with one line, exit 2.

use cfddem::checkpoint::Checkpoint;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

const WC: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/cases/checkpoint/wc.toml");
const DEM: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/cases/checkpoint/dem.toml");

fn out_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cfddem-ckpt-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn cfddem(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cfddem")).args(args).output().unwrap()
}

fn run(case: &str, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["run", case, "--quiet", "--out", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    cfddem(&args)
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn assert_ok(o: &Output, what: &str) {
    assert!(o.status.success(), "{what}: exit {:?}: {}", o.status.code(), stderr(o));
}

/// The newest checkpoint of a run folder.
fn newest(out: &Path) -> PathBuf {
    cfddem::checkpoint::store::resolve(out).unwrap().0
}

/// The lines of stderr that are not warnings.
fn error_lines(o: &Output) -> Vec<String> {
    stderr(o)
        .lines()
        .filter(|l| !l.starts_with("warning:"))
        .map(str::to_string)
        .collect()
}

/// Everything of two finished runs that must agree bit for bit.
fn assert_same_run(a: &Path, b: &Path) {
    let ca = Checkpoint::read(&newest(a)).unwrap();
    let cb = Checkpoint::read(&newest(b)).unwrap();
    assert_eq!(ca.dem.steps, cb.dem.steps);
    assert_eq!(ca.dem.time.to_bits(), cb.dem.time.to_bits());
    // The whole DEM world: particles and their forces, contact and wall history, neighbour list.
    let wa = postcard::to_allocvec(&ca.dem).unwrap();
    let wb = postcard::to_allocvec(&cb.dem).unwrap();
    assert!(wa == wb, "the DEM worlds differ");
    let pa = &ca.dem.particles;
    assert!(pa.len() > 100);
    assert_eq!(ca.fluid, cb.fluid, "the fluid states differ");
    assert_eq!(ca.counters.last_exchange, cb.counters.last_exchange);
    for file in ["series.csv", "particles.pvd"] {
        let (x, y) = (
            std::fs::read(a.join(file)).unwrap(),
            std::fs::read(b.join(file)).unwrap(),
        );
        assert!(x == y, "{file} differs");
    }
    let frames: Vec<_> = std::fs::read_dir(a.join("vtk"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert!(frames.len() >= 10, "{} frames", frames.len());
    for f in frames {
        let other = b.join("vtk").join(f.file_name().unwrap());
        assert!(
            std::fs::read(&f).unwrap() == std::fs::read(&other).unwrap(),
            "{} differs",
            f.display()
        );
    }
    let summary = |d: &Path| -> serde_json::Value {
        // Everything simulated must be the same.
        crate::common::simulated_figures(
            serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap(),
        )
    };
    assert_eq!(summary(a), summary(b));
}

/// Uninterrupted on 1 thread; stopped at `stop` and restarted on 2.
fn restart_matches(case: &str, tag: &str, stop: &str) {
    let a = out_dir(&format!("{tag}-a"));
    let b = out_dir(&format!("{tag}-b"));
    assert_ok(&run(case, &a, &["--threads", "1"]), "the uninterrupted run");
    let o = run(case, &b, &["--threads", "1", "--stop-at", stop]);
    assert_ok(&o, "the stopped run");
    let msg = stderr(&o);
    assert!(msg.contains("--restart") && msg.contains("checkpoint in"), "{msg}");
    let stopped = Checkpoint::read(&newest(&b)).unwrap();
    let t: f64 = stop.parse().unwrap();
    assert!(
        stopped.dem.time >= t && stopped.dem.time < t + 1e-4,
        "{}",
        stopped.dem.time
    );
    let o = cfddem(&[
        "run",
        case,
        "--quiet",
        "--threads",
        "2",
        "--restart",
        b.to_str().unwrap(),
    ]);
    assert_ok(&o, "the restarted run");
    assert_same_run(&a, &b);
    let _ = std::fs::remove_dir_all(&a);
    let _ = std::fs::remove_dir_all(&b);
}

#[test]
fn a_restarted_wc_run_is_bit_identical_to_an_uninterrupted_one() {
    // 0.0737 s is between two exchanges (every 50 DEM steps) and between neighbour-list builds.
    restart_matches(WC, "wc", "0.0737");
}

#[test]
fn a_restarted_dem_only_run_is_bit_identical_to_an_uninterrupted_one() {
    restart_matches(DEM, "dem", "0.0613");
}

#[test]
fn periodic_checkpoints_keep_the_last_two() {
    let a = out_dir("keep");
    assert_ok(&run(WC, &a, &[]), "the run");
    let mut names: Vec<String> = std::fs::read_dir(a.join("checkpoint"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    // Every 0.05 s = 5274 steps of 15823 (5274, 10548, 15822) and the end: the last two are
    // left, and no temporary file.
    assert_eq!(names, ["step-000000015822.ckpt", "step-000000015823.ckpt"]);
    let _ = std::fs::remove_dir_all(&a);
}

/// The wc case with another end time, written into `dir` (the restart test extends a run).
fn case_with_end(dir: &Path, end: f64) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let text = std::fs::read_to_string(WC)
        .unwrap()
        .replace("end = 0.15", &format!("end = {end}"));
    let path = dir.join("case.toml");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn sigterm_leaves_a_checkpoint_to_continue_from_and_exits_143() {
    let out = out_dir("sigterm");
    let case_dir = out_dir("sigterm-case");
    let long = case_with_end(&case_dir, 50.0);
    let child = Command::new(env!("CARGO_BIN_EXE_cfddem"))
        .args([
            "run",
            long.to_str().unwrap(),
            "--quiet",
            "--no-vtk",
            "--threads",
            "1",
            "--out",
        ])
        .arg(&out)
        .stderr(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .unwrap();
    // Running: the series has rows past the initial one.
    let started = std::time::Instant::now();
    while std::fs::read_to_string(out.join("series.csv")).map_or(0, |s| s.lines().count()) < 4 {
        assert!(started.elapsed().as_secs() < 60, "the run did not start");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    unsafe { libc::kill(child.id() as i32, libc::SIGTERM) };
    let o = child.wait_with_output().unwrap();
    let msg = stderr(&o);
    assert_eq!(o.status.code(), Some(143), "{msg}");
    assert!(msg.contains("interrupted by SIGTERM at t = "), "{msg}");
    assert!(msg.contains("--restart"), "{msg}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert!(
        summary["interrupted"].as_str().unwrap().contains("SIGTERM"),
        "{summary}"
    );
    let ck = Checkpoint::read(&newest(&out)).unwrap();
    let t = ck.dem.time;
    assert!(t > 0.0 && t < 50.0, "{t}");
    // Continue to a little later than the checkpoint: a changed end time is allowed.
    let end = t + 0.01;
    let short = case_with_end(&case_dir, end);
    let o = cfddem(&[
        "run",
        short.to_str().unwrap(),
        "--quiet",
        "--restart",
        out.to_str().unwrap(),
    ]);
    assert_ok(&o, "the restart after SIGTERM");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert!(
        (summary["simulated_seconds"].as_f64().unwrap() - end).abs() < 1e-4,
        "{summary}"
    );
    assert!(summary.get("interrupted").is_none());
    // The series goes on from the checkpoint: times strictly increasing, none repeated.
    let series = std::fs::read_to_string(out.join("series.csv")).unwrap();
    let times: Vec<f64> = series
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert!(times.windows(2).all(|w| w[1] > w[0]), "{times:?}");
    let _ = std::fs::remove_dir_all(&out);
    let _ = std::fs::remove_dir_all(&case_dir);
}

#[test]
fn a_damaged_checkpoint_is_refused_in_one_line() {
    let out = out_dir("damaged");
    assert_ok(&run(WC, &out, &["--stop-at", "0.02", "--no-vtk"]), "the stopped run");
    let file = newest(&out);
    let good = std::fs::read(&file).unwrap();
    // What a crash in the middle of writing a newer checkpoint leaves: its temporary file, which
    // is never taken for a checkpoint.
    let torn = out.join("checkpoint/.step-999999999999.ckpt.tmp");
    std::fs::write(&torn, &good[..100]).unwrap();
    assert_eq!(newest(&out), file);
    let cases: [(&str, Vec<u8>); 3] = [
        ("truncated", good[..good.len() / 2].to_vec()),
        ("checksum mismatch", {
            let mut b = good.clone();
            let k = b.len() - 100;
            b[k] ^= 0x10;
            b
        }),
        ("not a cfddem checkpoint", b"{\"not\": \"a checkpoint\"}".to_vec()),
    ];
    for (why, bytes) in cases {
        std::fs::write(&file, &bytes).unwrap();
        let o = cfddem(&["run", WC, "--quiet", "--restart", out.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(2), "{why}: {}", stderr(&o));
        let lines = error_lines(&o);
        assert_eq!(lines.len(), 1, "{why}: {lines:?}");
        assert!(lines[0].starts_with("error: the checkpoint "), "{}", lines[0]);
        assert!(lines[0].contains("damaged") && lines[0].contains(why), "{}", lines[0]);
        assert!(lines[0].contains(file.to_str().unwrap()), "{}", lines[0]);
    }
    // The good file again: the restart runs, the torn temporary file notwithstanding.
    std::fs::write(&file, &good).unwrap();
    let o = cfddem(&["run", WC, "--quiet", "--no-vtk", "--restart", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = cfddem(&["run", WC, "--quiet", "--restart", "/no/such/checkpoint"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        error_lines(&o)[0].contains("no checkpoint in /no/such/checkpoint"),
        "{}",
        stderr(&o)
    );
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_restart_with_a_changed_case_is_refused_naming_the_section() {
    let out = out_dir("changed");
    assert_ok(&run(WC, &out, &["--stop-at", "0.02", "--no-vtk"]), "the stopped run");
    let dir = out_dir("changed-case");
    std::fs::create_dir_all(&dir).unwrap();
    let changed = dir.join("case.toml");
    let text = std::fs::read_to_string(WC).unwrap();
    std::fs::write(&changed, text.replace("density = 1000.0", "density = 1010.0")).unwrap();
    let o = cfddem(&[
        "run",
        changed.to_str().unwrap(),
        "--quiet",
        "--restart",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let lines = error_lines(&o);
    assert_eq!(lines.len(), 1, "{lines:?}");
    assert!(
        lines[0].contains("different case") && lines[0].contains("[fluid]"),
        "{}",
        lines[0]
    );
    assert!(!lines[0].contains("[dem]"), "{}", lines[0]);
    // Another back-end on the command line is refused too.
    let o = cfddem(&[
        "run",
        WC,
        "--quiet",
        "--fluid",
        "none",
        "--restart",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(error_lines(&o)[0].contains("wc back-end"), "{}", stderr(&o));
    let _ = std::fs::remove_dir_all(&out);
    let _ = std::fs::remove_dir_all(&dir);
}

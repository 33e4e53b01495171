//! Coupled runs on the real OpenFOAM back-end (issue 4 §5): `cfddem run --fluid openfoam` writes
//! the OpenFOAM case from the case file, runs Debian's blockMesh (and decomposePar), starts
//! cfddemFoam (adapters/openfoam, built by adapters/openfoam/build.sh, which tests/run-all.sh runs
//! first) and couples to it through iceoryx2 shared memory. Nothing is mocked.
//! - Ten Cate E1–E4: terminal velocity within 10 % of u∞ and within 3 % of the wc back-end's
//!   figure for the same case and settings (the cross-check);
//! - DKT: catch-up, kiss in free liquid, tumble;
//! - `--np 2` and serial agree within 1 %;
//! - killing the solver mid-run: cfddem exits non-zero with a clear message within 5 s;
//!   killing cfddem: the solver exits by itself; two coupled runs at once do not interfere;
//!   no /dev/shm leftovers.

use std::path::{Path, PathBuf};

use std::time::{Duration, Instant};

use crate::shipped;
use shipped::{finished, run_case, spawn_case};

fn case(name: &str) -> String {
    format!("{}/openfoam-case/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn out_dir(tag: &str) -> PathBuf {
    std::env::temp_dir().join(format!("cfddem-of-{tag}-{}", std::process::id()))
}

/// The case on the back-end `fluid`, to the end; its summary (the output folder is removed).
fn run(name: &str, fluid: &str, extra: &[&str]) -> serde_json::Value {
    let args: Vec<&str> = ["--fluid", fluid].iter().chain(extra).copied().collect();
    let (s, out) = run_case(name, &args);
    let _ = std::fs::remove_dir_all(&out);
    s
}

fn iox2_files() -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir("/dev/shm")
        .map(|d| {
            d.filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.starts_with("iox2_"))
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v
}

/// Fails if iceoryx2 files that were not there `before` stay behind. Other tests of the suite
/// run coupled cases at the same time, and their files come and go: a file new since `before`
/// is a leak only if it outlives every run that may have made it. So the new files are watched
/// until they are gone (immediately, when nothing else runs), for up to 10 minutes, longer than
/// any coupled test of the suite runs.
fn assert_no_iox2_left(before: &[String], what: &str) {
    let t0 = Instant::now();
    loop {
        let left: Vec<String> = iox2_files().into_iter().filter(|f| !before.contains(f)).collect();
        if left.is_empty() {
            return;
        }
        assert!(t0.elapsed() < Duration::from_secs(600), "{what}: {left:?}");
        std::thread::sleep(Duration::from_secs(1));
    }
}

fn ten_cate(e: u32) {
    let name = format!("sedimentation-E{e}");
    let of = run(&name, "openfoam", &[]);
    let wc = run(&name, "wc", &[]);
    assert_eq!(of["backend"], "openfoam");
    let (u_of, u_wc) = (
        of["terminal_velocity"].as_f64().unwrap(),
        wc["terminal_velocity"].as_f64().unwrap(),
    );
    let u_inf = of["experiment_terminal_velocity"].as_f64().unwrap();
    eprintln!("E{e}: openfoam {u_of:.5}, wc {u_wc:.5}, experiment {u_inf}");
    assert!(
        (u_of / u_inf - 1.0).abs() < 0.10,
        "E{e}: openfoam {u_of:.4} vs u∞ {u_inf}"
    );
    assert!(
        (u_of / u_wc - 1.0).abs() < 0.03,
        "E{e}: openfoam {u_of:.4} vs wc {u_wc:.4}"
    );
    assert_eq!(
        of["coupling_interval"], wc["coupling_interval"],
        "not the same settings"
    );
    assert!(of["fluid_pressure_seconds"].as_f64().unwrap() > 0.0);
}

#[test]
fn openfoam_ten_cate_e1() {
    ten_cate(1);
}

#[test]
fn openfoam_ten_cate_e2() {
    ten_cate(2);
}

#[test]
fn openfoam_ten_cate_e3() {
    ten_cate(3);
}

#[test]
fn openfoam_ten_cate_e4() {
    ten_cate(4);
}

#[test]
fn openfoam_dkt_kisses_and_tumbles() {
    let s = run("dkt", "openfoam", &[]);
    let d_min = s["min_distance_over_d"].as_f64().unwrap();
    let height = s["kiss_height_over_d"].as_f64().expect("no kiss");
    eprintln!(
        "DKT on OpenFOAM: kiss at {} s, {height:.1} d above the floor, closest {d_min:.4} d",
        s["kiss_time"]
    );
    assert!(d_min <= 1.1);
    assert!(height > 2.0, "kiss only {height:.2} d above the floor");
    assert_eq!(s["tumbled"], true);
}

#[test]
fn openfoam_two_ranks_match_serial() {
    let serial = run("sedimentation-E1", "openfoam", &[]);
    let two = run("sedimentation-E1", "openfoam", &["--np", "2"]);
    let (a, b) = (
        serial["terminal_velocity"].as_f64().unwrap(),
        two["terminal_velocity"].as_f64().unwrap(),
    );
    eprintln!("E1 serial {a:.6}, 2 ranks {b:.6}");
    assert!((b / a - 1.0).abs() < 0.01, "serial {a:.5} vs --np 2 {b:.5}");
}

#[test]
fn openfoam_two_runs_at_once_do_not_interfere() {
    let before = iox2_files();
    let spawn = || spawn_case("sedimentation-E4", &["--fluid", "openfoam", "--threads", "1"]);
    let runs = [spawn(), spawn()];
    let mut u = Vec::new();
    for (child, out) in runs {
        let s = finished(child, "sedimentation-E4", &out);
        u.push(s["terminal_velocity"].as_f64().unwrap());
        let _ = std::fs::remove_dir_all(&out);
    }
    // The same case twice: crossed data would make them differ; OpenFOAM and the DEM are
    // deterministic, so they must agree to round-off.
    assert!((u[0] - u[1]).abs() <= 1e-12 * u[0].abs(), "{u:?}");
    assert_no_iox2_left(&before, "shared memory left behind");
}

/// The pid of the cfddemFoam whose working directory is `dir`.
fn solver_pid(dir: &Path) -> Option<u32> {
    let want = std::fs::canonicalize(dir).ok()?;
    std::fs::read_dir("/proc").ok()?.filter_map(|e| e.ok()).find_map(|e| {
        let pid: u32 = e.file_name().to_str()?.parse().ok()?;
        let exe = std::fs::read_link(e.path().join("exe")).ok()?;
        let cwd = std::fs::read_link(e.path().join("cwd")).ok()?;
        (exe.file_name()? == "cfddemFoam" && cwd == want).then_some(pid)
    })
}

fn alive(pid: u32) -> bool {
    std::fs::read_to_string(format!("/proc/{pid}/stat"))
        .map(|s| !s.split_whitespace().nth(2).is_some_and(|st| st == "Z"))
        .unwrap_or(false)
}

/// Starts E1 on OpenFOAM and waits until its solver runs and has done some steps.
fn start_coupled() -> (std::process::Child, PathBuf, u32) {
    let (child, out) = spawn_case("sedimentation-E1", &["--fluid", "openfoam"]);
    let t0 = Instant::now();
    let pid = loop {
        if let Some(p) = solver_pid(&out.join("openfoam")) {
            break p;
        }
        assert!(t0.elapsed() < Duration::from_secs(60), "the solver never started");
        std::thread::sleep(Duration::from_millis(50));
    };
    // Mid-run: a few coupling steps in (time directories appear as it writes).
    std::thread::sleep(Duration::from_secs(2));
    (child, out, pid)
}

#[test]
fn openfoam_killing_the_solver_stops_cfddem_with_a_message_within_5_s() {
    let before = iox2_files();
    let (child, out, pid) = start_coupled();
    let t0 = Instant::now();
    unsafe { libc::kill(pid as i32, libc::SIGKILL) };
    let o = child.wait_with_output().unwrap();
    let took = t0.elapsed();
    let err = String::from_utf8_lossy(&o.stderr);
    eprintln!("cfddem after the solver was killed ({took:.2?}): {err}");
    assert!(!o.status.success());
    assert!(took < Duration::from_secs(5), "took {took:?}");
    assert!(err.contains("error:") && !err.contains("panicked"), "{err}");
    assert!(
        err.contains("solver") || err.contains("cfddemFoam"),
        "the message does not name the solver: {err}"
    );
    assert_no_iox2_left(&before, "shared memory left behind");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn openfoam_killing_cfddem_makes_the_solver_exit() {
    let before = iox2_files();
    let (mut child, out, pid) = start_coupled();
    child.kill().unwrap();
    let _ = child.wait();
    let t0 = Instant::now();
    while alive(pid) {
        assert!(
            t0.elapsed() < Duration::from_secs(10),
            "cfddemFoam still running 10 s after cfddem died"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
    eprintln!("cfddemFoam exited {:.2?} after cfddem was killed", t0.elapsed());
    assert!(t0.elapsed() < Duration::from_secs(6), "{:?}", t0.elapsed());
    let log = std::fs::read_to_string(out.join("openfoam/log.cfddemFoam")).unwrap_or_default();
    assert!(log.contains("cfddem"), "the solver's log does not say why it stopped");
    // The killed cfddem could not clean up; the next run's start does (stale resources).
    let _ = run("sedimentation-E1", "openfoam", &[]);
    assert_no_iox2_left(&before, "shared memory left behind after the rerun");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn openfoam_solver_rejects_a_cfddem_of_another_protocol_version() {
    use cfddem::fluid::openfoam::{case_dir, foam_tools, Launch, SolverProcess};
    use cfddem::transport::{DemEndpoint, RunInfo};
    // The real cfddemFoam, in a real case folder, facing a DEM side that claims version 2.
    let dir = out_dir("version");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let scene = cfddem::scene::load(Path::new(&case("sedimentation-E1"))).unwrap();
    case_dir::write_case(&cfddem::assemble::openfoam_case(&scene, 1e-3, 0.01).unwrap(), &dir).unwrap();
    foam_tools::run_tool(&dir, "blockMesh", &[]).unwrap();
    let timeout = Duration::from_secs(5);
    let mut dem = DemEndpoint::create_with_version(1, timeout, 2).unwrap();
    let launch = Launch::new(vec![foam_tools::solver_path().unwrap().display().to_string()], &dir);
    let mut solver = SolverProcess::spawn(&launch, dem.run_id(), timeout).unwrap();
    let info = RunInfo {
        end_time: 0.01,
        coupling_dt: 1e-3,
        semi_implicit: false,
    };
    let err = dem
        .handshake(&info, Duration::from_secs(30), &mut || solver.check())
        .expect_err("a version-2 cfddem was accepted")
        .to_string();
    eprintln!("cfddem side: {err}");
    assert!(
        err.contains('1') && err.contains('2') && err.contains("version"),
        "{err}"
    );
    let status = solver
        .wait_exit(Duration::from_secs(10))
        .expect("the solver did not exit");
    assert!(!status.success());
    let log = std::fs::read_to_string(dir.join("log.cfddemFoam")).unwrap();
    eprintln!(
        "solver log: {}",
        log.lines().rev().take(6).collect::<Vec<_>>().join(" | ")
    );
    assert!(
        log.contains("version"),
        "the solver's log does not name the version mismatch"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

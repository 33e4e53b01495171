//! Transport tests (not OpenFOAM): a dead, stopped or early-exiting peer is reported clearly and
//! within 5 s on either side; a long solve is not a hang; a peer of another protocol version is
//! refused with both versions named; nothing of the run is left in iceoryx2 afterwards.

mod transport_common;
use cfddem::fluid::openfoam::OpenFoamSolver;
use cfddem::fluid::FluidSolver;
use cfddem::transport::{leftovers, DemEndpoint, RunInfo, SolverEndpoint};
use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use transport_common::*;

fn started(dir: &std::path::Path, extra: &[&str]) -> OpenFoamSolver {
    let cfg = config(dir, [4, 4, 4], false, 1, extra);
    let mut s = OpenFoamSolver::start(&cfg).unwrap_or_else(|e| panic!("{e}"));
    let n = s.mesh().n_cells();
    let (eps, ex) = random_inputs(n, 1);
    s.init(&eps).unwrap();
    s.set_exchange(&ex);
    s
}

/// Sends `sig` to the solver's process group `after` from now; returns when it was sent.
fn signal_later(pid: u32, sig: i32, after: Duration) -> std::thread::JoinHandle<Instant> {
    std::thread::spawn(move || {
        std::thread::sleep(after);
        // SAFETY: a signal to the test's own child process group.
        unsafe { libc::kill(-(pid as i32), sig) };
        Instant::now()
    })
}

#[test]
fn transport_killed_solver_is_reported_within_5_s() {
    let dir = tempfile::tempdir().unwrap();
    // The peer "solves" 1 s per step: the kill comes while cfddem waits for the reply.
    let mut s = started(dir.path(), &["--sleep-ms", "1000"]);
    let run = s.run_id().to_string();
    let killed = signal_later(s.process().pid(), libc::SIGKILL, Duration::from_millis(300));
    let e = s.advance(1e-3).unwrap_err().to_string();
    let detected = Instant::now() - killed.join().unwrap();
    eprintln!("kill detected after {:.3} s: {e}", detected.as_secs_f64());
    assert!(detected < Duration::from_secs(5));
    assert!(
        e.contains("solver rank 0 died while waiting for the solver to advance step 1"),
        "{e}"
    );
    assert!(e.contains("signal 9 (SIGKILL)"), "{e}");
    drop(s);
    assert_eq!(leftovers(&run, 1), Vec::<String>::new());
}

#[test]
fn transport_stopped_solver_is_reported_within_5_s() {
    let dir = tempfile::tempdir().unwrap();
    let mut s = started(dir.path(), &["--sleep-ms", "1000"]);
    let run = s.run_id().to_string();
    let stopped = signal_later(s.process().pid(), libc::SIGSTOP, Duration::from_millis(300));
    let e = s.advance(1e-3).unwrap_err().to_string();
    let detected = Instant::now() - stopped.join().unwrap();
    eprintln!("SIGSTOP detected after {:.3} s: {e}", detected.as_secs_f64());
    assert!(detected < Duration::from_secs(5));
    assert!(
        e.contains("no message and no heartbeat from solver rank 0") && e.contains("hung or stopped"),
        "{e}"
    );
    drop(s); // kills the stopped group
    assert_eq!(leftovers(&run, 1), Vec::<String>::new());
}

#[test]
fn transport_long_solve_is_not_a_hang() {
    let dir = tempfile::tempdir().unwrap();
    let mut cfg = config(dir.path(), [3, 3, 3], false, 1, &["--sleep-ms", "3500"]);
    cfg.timeout = Duration::from_secs(2);
    let mut s = OpenFoamSolver::start(&cfg).unwrap();
    let n = s.mesh().n_cells();
    let (eps, ex) = random_inputs(n, 3);
    s.init(&eps).unwrap();
    s.set_exchange(&ex);
    let t0 = s.time();
    // 3.5 s per step against a 2 s timeout: the heartbeat keeps it alive.
    s.advance(1e-3).unwrap();
    check_fields(&s, &eps, &ex, 1, t0);
    s.finish(Duration::from_secs(10)).unwrap();
}

#[test]
fn transport_early_exit_names_the_status_and_the_log() {
    let dir = tempfile::tempdir().unwrap();
    let mut s = started(dir.path(), &["--exit-after", "2"]);
    let run = s.run_id().to_string();
    s.advance(1e-3).unwrap();
    let t = Instant::now();
    let e = s.advance(1e-3).unwrap_err().to_string();
    eprintln!("early exit reported after {:.3} s: {e}", t.elapsed().as_secs_f64());
    assert!(t.elapsed() < Duration::from_secs(5));
    assert!(e.contains("exit status 7"), "{e}");
    assert!(e.contains("exiting early at step 2 as asked"), "{e}");
    // Once failed, the solver says so instead of talking to a dead channel.
    assert!(s.advance(1e-3).unwrap_err().to_string().contains("already failed"));
    drop(s);
    assert_eq!(leftovers(&run, 1), Vec::<String>::new());
}

#[test]
fn transport_solver_that_never_starts_is_reported() {
    let dir = tempfile::tempdir().unwrap();
    let mut cfg = config(dir.path(), [3, 3, 3], false, 1, &[]);
    cfg.launch.command = vec!["sh".into(), "-c".into(), "echo cannot read the case >&2; exit 3".into()];
    let e = OpenFoamSolver::start(&cfg).err().expect("must fail").to_string();
    assert!(e.contains("exit status 3") && e.contains("cannot read the case"), "{e}");
}

#[test]
fn transport_version_mismatch_solver_side_newer() {
    let mut dem = DemEndpoint::create(1, Duration::from_secs(4)).unwrap();
    let run = dem.run_id().to_string();
    let solver = std::thread::spawn(move || {
        let mut s = SolverEndpoint::open_with_version(&run, 0, 1, Duration::from_secs(4), 2).unwrap();
        s.handshake(&[0.5, 0.5, 0.5], &[1.0], &[0.0, 0.0, 0.0, 1.0, 1.0, 1.0])
            .unwrap_err()
            .to_string()
    });
    let e = dem
        .handshake(&RunInfo::default(), Duration::from_secs(10), &mut || Ok(()))
        .unwrap_err()
        .to_string();
    let peer = solver.join().unwrap();
    assert!(
        e.contains("protocol version 2") && e.contains("speaks version 1"),
        "{e}"
    );
    assert!(
        peer.contains("protocol version 1") && peer.contains("speaks version 2"),
        "{peer}"
    );
}

#[test]
fn transport_version_mismatch_cfddem_side_newer_through_the_c_api() {
    let mut dem = DemEndpoint::create_with_version(1, Duration::from_secs(4), 2).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let peer = Command::new(PEER)
        .args(["--mesh", "2,2,2"])
        .env("CFDDEM_RUN_ID", dem.run_id())
        .current_dir(dir.path())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let e = dem
        .handshake(&RunInfo::default(), Duration::from_secs(10), &mut || Ok(()))
        .unwrap_err()
        .to_string();
    let out = peer.wait_with_output().unwrap();
    let peer_err = String::from_utf8_lossy(&out.stderr);
    assert!(
        e.contains("protocol version 1") && e.contains("speaks version 2"),
        "{e}"
    );
    assert!(!out.status.success());
    assert!(
        peer_err.contains("handshake failed (-3)")
            && peer_err.contains("protocol version 2")
            && peer_err.contains("speaks version 1"),
        "{peer_err}"
    );
}

/// Not a test by itself: the cfddem side as a process of its own, for the tests below that kill
/// or stop cfddem. Runs only when CFDDEM_TEST_HELPER is set.
#[test]
fn transport_helper_dem_process() {
    let Ok(dir) = std::env::var("CFDDEM_TEST_HELPER") else {
        return;
    };
    let mut s = started(std::path::Path::new(&dir), &["--sleep-ms", "20"]);
    println!("PEER_PID {} RUN {}", s.process().pid(), s.run_id());
    loop {
        s.advance(1e-3).unwrap();
    }
}

/// Starts the helper, returns it, its peer's pid and the run id.
fn helper_run(dir: &std::path::Path) -> (std::process::Child, u32, String) {
    let mut child = Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "transport_helper_dem_process",
            "--nocapture",
            "--test-threads=1",
        ])
        .env("CFDDEM_TEST_HELPER", dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
    let (pid, run) = loop {
        let l = lines.next().expect("helper ended").unwrap();
        // libtest prints "test … ... " on the same line.
        if let Some(i) = l.find("PEER_PID ") {
            let mut w = l[i + 9..].split_whitespace();
            let pid = w.next().unwrap().parse::<u32>().unwrap();
            break (pid, w.nth(1).unwrap().to_string());
        }
    };
    // Let a few steps run.
    std::thread::sleep(Duration::from_millis(300));
    (child, pid, run)
}

fn helper(dir: &std::path::Path) -> (std::process::Child, u32) {
    let (c, p, _) = helper_run(dir);
    (c, p)
}

#[test]
fn transport_stale_resources_of_a_crashed_run_are_cleaned_at_start() {
    let dir = tempfile::tempdir().unwrap();
    let (mut dem, peer, run) = helper_run(dir.path());
    // Both sides die at once: nobody is left to clean up.
    // SAFETY: signals to the test's own children.
    unsafe {
        libc::kill(-(peer as i32), libc::SIGKILL);
        libc::kill(dem.id() as i32, libc::SIGKILL);
    }
    let _ = dem.wait();
    while !gone(peer) {
        std::thread::sleep(Duration::from_millis(10));
    }
    let stale = leftovers(&run, 1);
    assert!(stale.iter().any(|s| s.contains("(dead)")), "{stale:?}");
    // The next run cleans them when it starts.
    let next = DemEndpoint::create(1, Duration::from_secs(4)).unwrap();
    assert_eq!(leftovers(&run, 1), Vec::<String>::new());
    drop(next);
}

fn peer_reports(dir: &std::path::Path, peer: u32, since: Instant) -> (Duration, String) {
    while !gone(peer) {
        assert!(since.elapsed() < Duration::from_secs(15), "the peer did not notice");
        std::thread::sleep(Duration::from_millis(10));
    }
    let took = since.elapsed();
    (
        took,
        std::fs::read_to_string(dir.join("log.cfddemFoam")).unwrap_or_default(),
    )
}

#[test]
fn transport_killed_cfddem_is_noticed_by_the_solver_within_5_s() {
    let dir = tempfile::tempdir().unwrap();
    let (mut dem, peer) = helper(dir.path());
    dem.kill().unwrap();
    let t = Instant::now();
    let _ = dem.wait();
    let (took, log) = peer_reports(dir.path(), peer, t);
    eprintln!(
        "solver noticed the dead cfddem after {:.3} s: {log}",
        took.as_secs_f64()
    );
    assert!(took < Duration::from_secs(5));
    assert!(
        log.contains("cfddem died while waiting for the next step from cfddem"),
        "{log}"
    );
}

#[test]
fn transport_stopped_cfddem_is_noticed_by_the_solver_within_5_s() {
    let dir = tempfile::tempdir().unwrap();
    let (mut dem, peer) = helper(dir.path());
    // SAFETY: a signal to the test's own child.
    unsafe { libc::kill(dem.id() as i32, libc::SIGSTOP) };
    let t = Instant::now();
    let (took, log) = peer_reports(dir.path(), peer, t);
    dem.kill().unwrap();
    let _ = dem.wait();
    eprintln!(
        "solver noticed the stopped cfddem after {:.3} s: {log}",
        took.as_secs_f64()
    );
    assert!(took < Duration::from_secs(5));
    assert!(
        log.contains("no message and no heartbeat from cfddem") && log.contains("hung or stopped"),
        "{log}"
    );
}

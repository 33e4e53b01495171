//! Coupling faults on the real OpenFOAM back-end (issue 6 §3): the real `cfddem run --fluid
//! openfoam` and the real cfddemFoam, nothing mocked.
//! - Kills (SIGKILL) of either side at seeded pseudo-random moments of five kinds: 0–300 ms after
//!   the solver process appears (it reads the case, then opens the transport), 0–15 ms after it
//!   opened its iceoryx2 ports (inside the handshake proper), mid-exchange, and while writing: the
//!   instant OpenFOAM creates a time directory (a finer E1 whose 2 MB directories take some 30 ms
//!   to write) or cfddem a VTK frame (segregation-small: 180 kB frames), seen through inotify;
//!   whether the kill landed inside the write is checked and printed (an incomplete directory, a
//!   frame's .tmp left behind). A killed solver: cfddem exits non-zero within 5 s with a message
//!   naming the solver. A killed cfddem: the solver exits non-zero within 5 s, its log saying why
//!   (this test is the solver's subreaper, so it reads its exit status). Each time: nothing of
//!   the run is left in iceoryx2 (/dev/shm, /tmp/iceoryx2), and a rerun of the case succeeds.
//! - SIGSTOP (a hang) of either side mid-exchange: the other side reports within 5 s and exits
//!   non-zero; a stopped solver is killed and reaped by cfddem (it owns its child); a stopped
//!   cfddem, resumed, reports its solver's exit.
//! - Two and four coupled runs at once (E1–E4, four different liquids): each run's results (time
//!   series, summary, OpenFOAM's last velocity field) equal the same run done alone, bit for bit;
//!   no leftovers.
//!
//! The schedule's seed is fixed so that CI is reproducible; CFDDEM_FAULT_SEED=<n> picks another
//! one and CFDDEM_FAULT_TRIALS=<n> repeats each kind of kill that many times (for hunting bugs).

use std::collections::{BTreeSet, VecDeque};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::Child;
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64;

use crate::shipped;
use shipped::{case_edited, case_with_time, finished, spawn_case_at};

/// The schedule's default seed.
const SEED: u64 = 0x0006_03cf_dde1;
/// The bound on detection, both ways.
const DETECT: Duration = Duration::from_secs(5);
/// How long a test waits for anything before it gives up (well above DETECT: a failed bound is
/// reported with the time measured, not as a hang of the test).
const GIVE_UP: Duration = Duration::from_secs(30);

/// A shipped case shortened: its folder and end time.
struct Case {
    dir: PathBuf,
    end: f64,
}

impl Case {
    fn new(name: &str, end: f64, output_interval: f64) -> Self {
        Case {
            dir: case_with_time(name, end, output_interval),
            end,
        }
    }

    /// E1 for 0.3 s of simulated time: about 3 s of wall time on 2 cores, 30 OpenFOAM writes.
    fn short_e1() -> Self {
        Case::new("sedimentation-E1", 0.3, 0.01)
    }

    /// E1 on a mesh 8 times finer (20 × 20 × 32 cells) for 0.05 s, written every 0.005 s: each
    /// time directory (2 MB) takes OpenFOAM some 30 ms to write, long enough to be hit.
    fn fine_e1() -> Self {
        let end = 0.05;
        let dir = case_edited("sedimentation-E1", |doc| {
            doc["time"]["end"] = toml_edit::value(end);
            doc["time"]["output_interval"] = toml_edit::value(0.005);
            let cells: toml_edit::Array = [20i64, 20, 32].into_iter().collect();
            doc["fluid"]["cells"] = toml_edit::value(cells);
        });
        Case { dir, end }
    }

    /// segregation-small (1,000 particles) for 0.15 s: about 3 s, 15 VTK frames of 180 kB each,
    /// whose writes last long enough to be hit.
    fn short_segregation() -> Self {
        Case::new("segregation-small", 0.15, 0.01)
    }
}

impl Drop for Case {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(self.dir.parent().unwrap());
    }
}

fn schedule() -> (u64, Pcg64) {
    let seed = std::env::var("CFDDEM_FAULT_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(SEED);
    (seed, Pcg64::seed_from_u64(seed))
}

fn trials() -> usize {
    std::env::var("CFDDEM_FAULT_TRIALS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(1)
}

/// Orphaned descendants (the solver of a killed cfddem) become children of this test process,
/// so that their exit status can be read and they are reaped.
fn become_subreaper() {
    // SAFETY: plain syscall on this process.
    let rc = unsafe { libc::prctl(libc::PR_SET_CHILD_SUBREAPER, 1, 0, 0, 0) };
    assert_eq!(rc, 0, "prctl(PR_SET_CHILD_SUBREAPER)");
}

// ---- processes --------------------------------------------------------------------------

fn stat_fields(pid: u32) -> Option<Vec<String>> {
    let s = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
    // "pid (comm) state ppid …": comm may hold spaces; fields after the last ')'.
    let rest = &s[s.rfind(')')? + 1..];
    Some(rest.split_whitespace().map(str::to_string).collect())
}

/// Running or stopped, not a zombie, not gone.
fn alive(pid: u32) -> bool {
    stat_fields(pid).is_some_and(|f| f[0] != "Z")
}

fn is_solver(pid: u32) -> bool {
    std::fs::read_link(format!("/proc/{pid}/exe")).is_ok_and(|e| e.file_name().is_some_and(|n| n == "cfddemFoam"))
}

/// The cfddemFoam started by `parent`.
fn solver_child(parent: u32) -> Option<u32> {
    std::fs::read_dir("/proc").ok()?.filter_map(|e| e.ok()).find_map(|e| {
        let pid: u32 = e.file_name().to_str()?.parse().ok()?;
        let f = stat_fields(pid)?;
        (f[1] == parent.to_string() && is_solver(pid)).then_some(pid)
    })
}

/// The process holds a port tag of an iceoryx2 node of its own (they are held open while the
/// port lives): it has opened the transport's ports.
fn holds_ports(pid: u32) -> bool {
    std::fs::read_dir(format!("/proc/{pid}/fd")).is_ok_and(|fds| {
        fds.filter_map(|e| e.ok()).any(|fd| {
            std::fs::read_link(fd.path())
                .is_ok_and(|t| t.starts_with("/tmp/iceoryx2/nodes/") && t.to_string_lossy().ends_with(".port_tag"))
        })
    })
}

fn env_of(pid: u32, var: &str) -> Option<String> {
    let env = std::fs::read(format!("/proc/{pid}/environ")).ok()?;
    env.split(|&b| b == 0).find_map(|kv| {
        let kv = String::from_utf8_lossy(kv);
        kv.strip_prefix(&format!("{var}=")).map(str::to_string)
    })
}

fn signal(pid: u32, sig: i32) {
    // SAFETY: a signal to a process this test started (directly or through cfddem).
    unsafe { libc::kill(pid as i32, sig) };
}

/// The exit status of an orphaned solver reparented to this test (see `become_subreaper`), once
/// it has exited; it is reaped.
fn try_reap(pid: u32) -> Option<i32> {
    let mut status = 0;
    // SAFETY: waitpid on one pid, WNOHANG.
    let r = unsafe { libc::waitpid(pid as i32, &mut status, libc::WNOHANG) };
    (r == pid as i32).then_some(status)
}

fn describe_wait_status(s: i32) -> String {
    if libc::WIFEXITED(s) {
        format!("exit status {}", libc::WEXITSTATUS(s))
    } else if libc::WIFSIGNALED(s) {
        format!("signal {}", libc::WTERMSIG(s))
    } else {
        format!("wait status {s:#x}")
    }
}

// ---- leftovers --------------------------------------------------------------------------

/// Every iceoryx2 file: /dev/shm/iox2_* and everything under /tmp/iceoryx2 (directories end in
/// '/').
fn iox2_entries() -> BTreeSet<String> {
    fn walk(dir: &Path, out: &mut BTreeSet<String>) {
        let Ok(rd) = std::fs::read_dir(dir) else { return };
        for e in rd.filter_map(|e| e.ok()) {
            let p = e.path();
            if e.file_type().is_ok_and(|t| t.is_dir()) {
                out.insert(format!("{}/", p.display()));
                walk(&p, out);
            } else {
                out.insert(p.display().to_string());
            }
        }
    }
    let mut out = BTreeSet::new();
    if let Ok(rd) = std::fs::read_dir("/dev/shm") {
        for e in rd.filter_map(|e| e.ok()) {
            if e.file_name().to_string_lossy().starts_with("iox2_") {
                out.insert(e.path().display().to_string());
            }
        }
    }
    walk(Path::new("/tmp/iceoryx2"), &mut out);
    out
}

/// iceoryx2 files some live process holds: open file descriptors and bound Unix sockets (the
/// event files). Other engineers' runs on this machine hold theirs; a leftover is held by no one.
fn held_files() -> BTreeSet<String> {
    let mut held = BTreeSet::new();
    if let Ok(procs) = std::fs::read_dir("/proc") {
        for p in procs.filter_map(|e| e.ok()) {
            let Ok(fds) = std::fs::read_dir(p.path().join("fd")) else {
                continue;
            };
            for fd in fds.filter_map(|e| e.ok()) {
                if let Ok(t) = std::fs::read_link(fd.path()) {
                    held.insert(t.display().to_string());
                }
            }
        }
    }
    if let Ok(unix) = std::fs::read_to_string("/proc/net/unix") {
        for l in unix.lines().skip(1) {
            if let Some(path) = l.split_whitespace().nth(7) {
                held.insert(path.to_string());
            }
        }
    }
    held
}

/// The node id of a file of iceoryx2's node folder: `nodes/<id>/…` or `nodes/iox2_<id>.node_monitor…`.
fn node_of(path: &str) -> Option<&str> {
    let rest = path.strip_prefix("/tmp/iceoryx2/nodes/")?;
    let first = rest.split('/').next()?;
    let id = first.strip_prefix("iox2_").unwrap_or(first);
    Some(id.split('.').next()?).filter(|id| !id.is_empty() && id.bytes().all(|b| b.is_ascii_digit()))
}

/// What appeared since `before` and is left over: the run's nodes and services as iceoryx2 lists
/// them (by run id), and new iceoryx2 files no live process holds (directories: new and empty).
/// A node's service tags are not held open: they count as held while their node is (its details
/// and monitor files are), so that other runs on the machine are not taken for leftovers.
fn leftovers(run_id: Option<&str>, before: &BTreeSet<String>) -> Vec<String> {
    let mut found = run_id.map_or(Vec::new(), |r| cfddem::transport::leftovers(r, 1));
    let now = iox2_entries();
    let held = held_files();
    let live_nodes: BTreeSet<&str> = held.iter().filter_map(|p| node_of(p)).collect();
    for e in now.difference(before) {
        if node_of(e).is_some_and(|id| live_nodes.contains(id)) {
            continue;
        }
        let orphan = if let Some(dir) = e.strip_suffix('/') {
            std::fs::read_dir(dir).is_ok_and(|mut d| d.next().is_none())
        } else {
            !held.contains(e)
        };
        if orphan {
            found.push(e.clone());
        }
    }
    found
}

fn assert_no_leftovers(what: &str, run_id: Option<&str>, before: &BTreeSet<String>) {
    // The last exits may still be cleaning up for a moment.
    let t0 = Instant::now();
    loop {
        let left = leftovers(run_id, before);
        if left.is_empty() {
            return;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(2),
            "{what}: shared memory left behind (run {run_id:?}): {left:#?}"
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

// ---- inotify ----------------------------------------------------------------------------

/// Names created in a folder, as they are created.
struct Watch {
    fd: i32,
    queue: VecDeque<(u32, String)>,
}

impl Watch {
    fn new(dir: &Path) -> Self {
        let c = std::ffi::CString::new(dir.as_os_str().as_encoded_bytes()).unwrap();
        // SAFETY: plain syscalls; the fd is closed in Drop.
        let fd = unsafe { libc::inotify_init1(libc::IN_CLOEXEC | libc::IN_NONBLOCK) };
        assert!(fd >= 0, "inotify_init1");
        let wd = unsafe { libc::inotify_add_watch(fd, c.as_ptr(), libc::IN_CREATE | libc::IN_MOVED_TO) };
        assert!(wd >= 0, "inotify_add_watch {}", dir.display());
        Watch {
            fd,
            queue: VecDeque::new(),
        }
    }

    /// The next (mask, name), waiting at most `limit`.
    fn next(&mut self, limit: Duration) -> Option<(u32, String)> {
        let t0 = Instant::now();
        while self.queue.is_empty() {
            let left = limit.checked_sub(t0.elapsed())?;
            let mut p = libc::pollfd {
                fd: self.fd,
                events: libc::POLLIN,
                revents: 0,
            };
            // SAFETY: one pollfd.
            unsafe { libc::poll(&mut p, 1, left.as_millis().max(1) as i32) };
            let mut buf = [0u8; 8192];
            // SAFETY: reads into buf.
            let n = unsafe { libc::read(self.fd, buf.as_mut_ptr().cast(), buf.len()) };
            let mut at = 0usize;
            while n > 0 && at + 16 <= n as usize {
                let word = |i: usize| u32::from_ne_bytes(buf[at + i..at + i + 4].try_into().unwrap());
                let (mask, len) = (word(4), word(12) as usize);
                let name = &buf[at + 16..at + 16 + len];
                let name = String::from_utf8_lossy(name).trim_end_matches('\0').to_string();
                self.queue.push_back((mask, name));
                at += 16 + len;
            }
        }
        self.queue.pop_front()
    }
}

impl Drop for Watch {
    fn drop(&mut self) {
        // SAFETY: our fd.
        unsafe { libc::close(self.fd) };
    }
}

// ---- one coupled run --------------------------------------------------------------------

/// A running `cfddem run --fluid openfoam` and its cfddemFoam. Dropped unfinished (a failed
/// assertion), it kills both and keeps the output folder for a look.
struct Coupled {
    cfddem: Option<Child>,
    out: PathBuf,
    solver: u32,
    run_id: Option<String>,
    /// When the solver process was first seen.
    solver_seen: Instant,
    passed: bool,
}

impl Coupled {
    /// Starts the case and returns as soon as its solver process exists.
    fn start(case: &Path, vtk: bool) -> Self {
        let (mut child, out) = spawn_case_at(case, vtk, &["--fluid", "openfoam", "--threads", "1"]);
        let t0 = Instant::now();
        let solver = loop {
            if let Some(p) = solver_child(child.id()) {
                break p;
            }
            if let Ok(Some(s)) = child.try_wait() {
                let mut err = String::new();
                let _ = child.stderr.take().unwrap().read_to_string(&mut err);
                panic!("cfddem ended ({s}) before its solver started: {err}");
            }
            assert!(t0.elapsed() < GIVE_UP, "the solver never started");
            std::thread::sleep(Duration::from_millis(2));
        };
        let solver_seen = Instant::now();
        Coupled {
            run_id: env_of(solver, "CFDDEM_RUN_ID"),
            cfddem: Some(child),
            out,
            solver,
            solver_seen,
            passed: false,
        }
    }

    fn cfddem_pid(&self) -> u32 {
        self.cfddem.as_ref().unwrap().id()
    }

    fn cfddem_running(&mut self) -> bool {
        self.cfddem.as_mut().unwrap().try_wait().unwrap().is_none()
    }

    fn log(&self) -> String {
        std::fs::read_to_string(self.out.join("openfoam/log.cfddemFoam")).unwrap_or_default()
    }

    /// Waits until the solver's log shows the exchange loop.
    fn wait_for_exchange(&mut self) {
        let t0 = Instant::now();
        while !self.log().contains("Starting the exchange loop") {
            assert!(self.cfddem_running(), "cfddem ended before the exchange started");
            assert!(t0.elapsed() < GIVE_UP, "no exchange loop in the solver log");
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    /// Waits for cfddem to exit (at most GIVE_UP): its status, its stderr, and the time since `t0`.
    fn wait_cfddem(&mut self, t0: Instant) -> (std::process::ExitStatus, String, Duration) {
        let child = self.cfddem.as_mut().unwrap();
        let status = loop {
            if let Some(s) = child.try_wait().unwrap() {
                break s;
            }
            assert!(
                t0.elapsed() < GIVE_UP,
                "cfddem still running {GIVE_UP:?} after the fault"
            );
            std::thread::sleep(Duration::from_millis(2));
        };
        let took = t0.elapsed();
        let mut err = String::new();
        let _ = child.stderr.take().unwrap().read_to_string(&mut err);
        (status, err, took)
    }

    /// After cfddem was killed: waits for its orphaned solver to exit (this test reaps it);
    /// its wait status and the time since `t0`.
    fn wait_orphaned_solver(&mut self, t0: Instant) -> (i32, Duration) {
        loop {
            if let Some(s) = try_reap(self.solver) {
                return (s, t0.elapsed());
            }
            assert!(
                t0.elapsed() < GIVE_UP,
                "cfddemFoam still running {GIVE_UP:?} after cfddem died; its log:\n{}",
                self.log()
            );
            std::thread::sleep(Duration::from_millis(2));
        }
    }

    fn done(mut self) {
        self.passed = true;
        let _ = std::fs::remove_dir_all(&self.out);
    }
}

impl Drop for Coupled {
    fn drop(&mut self) {
        if let Some(c) = self.cfddem.as_mut() {
            let _ = c.kill();
            let _ = c.wait();
        }
        if alive(self.solver) && is_solver(self.solver) {
            signal(self.solver, libc::SIGKILL);
        }
        let _ = try_reap(self.solver);
        if !self.passed {
            eprintln!("(output of the failed run kept in {})", self.out.display());
        }
    }
}

/// The case again, to the end: it must work right after a fault.
fn rerun(case: &Case, what: &str) {
    let before = iox2_entries();
    let (child, out) = spawn_case_at(&case.dir, false, &["--fluid", "openfoam", "--threads", "1"]);
    let t0 = Instant::now();
    let s = finished(child, &format!("the rerun after {what}"), &out);
    assert!(s["simulated_seconds"].as_f64().unwrap() > 0.99 * case.end, "{s}");
    let run = std::fs::read_to_string(out.join("openfoam/log.cfddemFoam"))
        .ok()
        .and_then(|l| run_id_in_log(&l));
    eprintln!("  rerun: fine ({:.1} s)", t0.elapsed().as_secs_f64());
    assert_no_leftovers(&format!("the rerun after {what}"), run.as_deref(), &before);
    let _ = std::fs::remove_dir_all(&out);
}

/// The run id cfddemFoam logs at the handshake ("cfddem: connected (run <id>, …").
fn run_id_in_log(log: &str) -> Option<String> {
    let i = log.find("connected (run ")? + "connected (run ".len();
    Some(log[i..].split([',', ')']).next()?.to_string())
}

// ---- kills at random moments --------------------------------------------------------------

#[derive(Clone, Copy, Debug, PartialEq)]
enum Side {
    Solver,
    Cfddem,
}

#[derive(Clone, Copy, Debug)]
enum Moment {
    /// ms after the solver process appeared (it reads the case, then opens the transport).
    Handshake(u64),
    /// ms after the solver opened its iceoryx2 ports: inside the handshake proper (HELLO,
    /// publishers sized from the mesh, WELCOME).
    InHandshake(u64),
    /// ms after the solver's exchange loop started.
    MidExchange(u64),
    /// At the creation of OpenFOAM's k-th time directory.
    SolverWrites(usize),
    /// At the creation of cfddem's k-th VTK frame.
    CfddemWrites(usize),
}

impl Moment {
    fn draw(phase: usize, rng: &mut Pcg64) -> Self {
        match phase {
            0 => Moment::Handshake(rng.gen_range(0..=300)),
            1 => Moment::InHandshake(rng.gen_range(0..=15)),
            2 => Moment::MidExchange(rng.gen_range(100..=1500)),
            3 => Moment::SolverWrites(rng.gen_range(2..=8)),
            _ => Moment::CfddemWrites(rng.gen_range(2..=12)),
        }
    }
}

/// Runs the case until `moment`, kills `victim` and checks what the other side does; returns a
/// line for the summary.
fn kill_at(case: &Case, victim: Side, moment: Moment, seed: u64) -> String {
    let before = iox2_entries();
    let mut run = Coupled::start(&case.dir, matches!(moment, Moment::CfddemWrites(_)));
    eprintln!("seed {seed:#x}: kill {victim:?} at {moment:?}");
    let victim_pid = match victim {
        Side::Solver => run.solver,
        Side::Cfddem => run.cfddem_pid(),
    };
    // Reach the moment, then SIGKILL at once.
    let mut evidence = String::new();
    let t_kill = match moment {
        Moment::Handshake(ms) | Moment::InHandshake(ms) => {
            let from = if let Moment::InHandshake(_) = moment {
                let t0 = Instant::now();
                while !holds_ports(run.solver) {
                    assert!(alive(run.solver), "the solver ended before it opened the transport");
                    assert!(t0.elapsed() < GIVE_UP, "the solver never opened the transport");
                    std::thread::sleep(Duration::from_micros(500));
                }
                Instant::now()
            } else {
                run.solver_seen
            };
            std::thread::sleep((from + Duration::from_millis(ms)).saturating_duration_since(Instant::now()));
            assert!(alive(victim_pid), "{victim:?} ended before the kill");
            // Where the solver was, just before the kill.
            evidence = if run.log().contains("cfddem: connected") {
                "the handshake had completed".into()
            } else if holds_ports(run.solver) {
                "during the handshake".into()
            } else {
                "before the solver opened the transport".into()
            };
            signal(victim_pid, libc::SIGKILL);
            Instant::now()
        }
        Moment::MidExchange(ms) => {
            run.wait_for_exchange();
            std::thread::sleep(Duration::from_millis(ms));
            assert!(
                alive(victim_pid),
                "{victim:?} ended before the kill: make the run longer"
            );
            signal(victim_pid, libc::SIGKILL);
            Instant::now()
        }
        Moment::SolverWrites(k) | Moment::CfddemWrites(k) => {
            let solver_writes = matches!(moment, Moment::SolverWrites(_));
            let dir = if solver_writes {
                run.out.join("openfoam")
            } else {
                run.out.join("vtk")
            };
            let mut watch = Watch::new(&dir);
            let mut seen = Vec::new();
            let t0 = Instant::now();
            let name = loop {
                let left = GIVE_UP.checked_sub(t0.elapsed()).expect("no writes seen");
                let (mask, name) = watch.next(left).expect("no writes seen");
                let hit = if solver_writes {
                    mask & libc::IN_ISDIR != 0 && name.parse::<f64>().is_ok_and(|t| t > 0.0)
                } else {
                    name.ends_with(".vtu.tmp")
                };
                if hit {
                    seen.push(name.clone());
                    if seen.len() == k {
                        break name;
                    }
                }
            };
            signal(victim_pid, libc::SIGKILL);
            let t = Instant::now();
            let writer = if solver_writes { Side::Solver } else { Side::Cfddem };
            if writer == victim {
                // Did the kill land inside the write? A complete time directory holds what the
                // previous one holds; cfddem's frame is written to a .tmp then renamed.
                std::thread::sleep(Duration::from_millis(100));
                evidence = if solver_writes {
                    let count = |n: &str| std::fs::read_dir(dir.join(n)).map_or(0, |d| d.count());
                    let (got, want) = (count(&name), count(&seen[k - 2]));
                    format!(
                        "time directory {name}: {got} of {want} entries written ({})",
                        if got < want {
                            "killed mid-write"
                        } else {
                            "the write had ended"
                        }
                    )
                } else {
                    let partial = dir.join(&name).exists();
                    format!(
                        "frame {name}: {}",
                        if partial {
                            "the .tmp is left: killed mid-write"
                        } else {
                            "renamed: the write had ended"
                        }
                    )
                };
            } else {
                evidence = format!("while the {writer:?} wrote {name}");
            }
            t
        }
    };
    let line = match victim {
        Side::Solver => {
            let (status, err, took) = run.wait_cfddem(t_kill);
            eprintln!(
                "  cfddem exited ({status}) {took:.2?} after the kill [{evidence}]: {}",
                err.lines().next().unwrap_or("")
            );
            assert!(!status.success(), "cfddem succeeded after its solver was killed");
            assert!(took < DETECT, "cfddem took {took:?} to report the killed solver");
            assert!(err.contains("error:") && !err.contains("panicked"), "{err}");
            assert!(
                err.contains("solver") && err.contains("cfddemFoam"),
                "the message does not name the solver: {err}"
            );
            // The solver is gone (cfddem reaped it), not left as a zombie or an orphan.
            assert!(!alive(run.solver), "the solver is still there");
            format!("kill solver  at {moment:?}: cfddem reported it in {took:.2?} ({status}) [{evidence}]")
        }
        Side::Cfddem => {
            let _ = run.cfddem.as_mut().unwrap().wait();
            let (status, took) = run.wait_orphaned_solver(t_kill);
            let log = run.log();
            let why = log
                .lines()
                .find(|l| l.contains("cfddem bridge:") || l.contains("cfddem died"))
                .unwrap_or("")
                .trim()
                .to_string();
            eprintln!(
                "  cfddemFoam exited ({}) {took:.2?} after the kill [{evidence}]: {why}",
                describe_wait_status(status)
            );
            assert!(took < DETECT, "the solver took {took:?} to notice that cfddem died");
            assert!(
                !(libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0),
                "the solver exited 0 after cfddem died"
            );
            assert!(
                why.contains("cfddem died") || why.contains("cfddem closed its channels"),
                "the solver's log does not say that cfddem died:\n{log}"
            );
            format!(
                "kill cfddem  at {moment:?}: the solver exited in {took:.2?} ({}) [{evidence}]",
                describe_wait_status(status)
            )
        }
    };
    assert_no_leftovers(
        &format!("killing the {victim:?} at {moment:?}"),
        run.run_id.as_deref(),
        &before,
    );
    run.done();
    rerun(case, &format!("killing the {victim:?} at {moment:?}"));
    line
}

fn kills(victim: Side) {
    become_subreaper();
    let (seed, mut rng) = schedule();
    let (e1, fine, segregation) = (Case::short_e1(), Case::fine_e1(), Case::short_segregation());
    let t0 = Instant::now();
    let mut lines = Vec::new();
    for _ in 0..trials() {
        for phase in 0..5 {
            let moment = Moment::draw(phase, &mut rng);
            let case = match moment {
                Moment::SolverWrites(_) => &fine,
                Moment::CfddemWrites(_) => &segregation,
                _ => &e1,
            };
            lines.push(kill_at(case, victim, moment, seed));
        }
    }
    eprintln!(
        "\nseed {seed:#x}, {:.1} s in all:\n{}",
        t0.elapsed().as_secs_f64(),
        lines.join("\n")
    );
}

#[test]
fn openfoam_fault_killed_solver_at_random_moments_is_reported_by_cfddem() {
    kills(Side::Solver);
}

#[test]
fn openfoam_fault_killed_cfddem_at_random_moments_makes_the_solver_exit() {
    kills(Side::Cfddem);
}

// ---- hangs ----------------------------------------------------------------------------------

fn stop(victim: Side) {
    become_subreaper();
    let (seed, mut rng) = schedule();
    let case = Case::short_e1();
    let before = iox2_entries();
    let mut run = Coupled::start(&case.dir, false);
    run.wait_for_exchange();
    let ms = rng.gen_range(100..=1500);
    eprintln!("seed {seed:#x}: SIGSTOP {victim:?} {ms} ms into the exchange loop");
    std::thread::sleep(Duration::from_millis(ms));
    match victim {
        Side::Solver => {
            assert!(alive(run.solver));
            signal(run.solver, libc::SIGSTOP);
            let t = Instant::now();
            let (status, err, took) = run.wait_cfddem(t);
            eprintln!(
                "cfddem exited ({status}) {took:.2?} after the SIGSTOP: {}",
                err.lines().next().unwrap_or("")
            );
            assert!(!status.success());
            assert!(took < DETECT, "cfddem took {took:?} to report the stopped solver");
            assert!(
                err.contains("hung or stopped") && err.contains("solver") && !err.contains("panicked"),
                "{err}"
            );
            // cfddem owns its child: it must not leave it stopped behind.
            assert!(!alive(run.solver), "cfddem exited and left its stopped solver behind");
        }
        Side::Cfddem => {
            let cfddem = run.cfddem_pid();
            assert!(alive(cfddem));
            signal(cfddem, libc::SIGSTOP);
            let t = Instant::now();
            // The solver is still cfddem's (stopped) child: it turns into a zombie when it exits.
            while alive(run.solver) {
                assert!(t.elapsed() < GIVE_UP, "the solver did not notice the stopped cfddem");
                std::thread::sleep(Duration::from_millis(2));
            }
            let took = t.elapsed();
            let log = run.log();
            eprintln!(
                "cfddemFoam exited {took:.2?} after cfddem was stopped: {}",
                log.lines().find(|l| l.contains("cfddem bridge:")).unwrap_or("").trim()
            );
            assert!(took < DETECT, "the solver took {took:?} to notice the stopped cfddem");
            assert!(log.contains("hung or stopped"), "{log}");
            // Resumed, cfddem finds its solver gone, reaps it and fails with its exit status.
            signal(cfddem, libc::SIGCONT);
            let (status, err, after) = run.wait_cfddem(Instant::now());
            eprintln!(
                "resumed cfddem exited ({status}) after {after:.2?}: {}",
                err.lines().next().unwrap_or("")
            );
            assert!(!status.success());
            assert!(after < DETECT, "{after:?}");
            assert!(
                err.contains("solver") && err.contains("exit status 1") && !err.contains("panicked"),
                "the solver's non-zero exit is not reported: {err}"
            );
        }
    }
    assert_no_leftovers(&format!("stopping the {victim:?}"), run.run_id.as_deref(), &before);
    run.done();
    rerun(&case, &format!("stopping the {victim:?}"));
}

#[test]
fn openfoam_fault_stopped_solver_is_reported_and_killed_by_cfddem() {
    stop(Side::Solver);
}

#[test]
fn openfoam_fault_stopped_cfddem_is_noticed_by_the_solver() {
    stop(Side::Cfddem);
}

// ---- runs at once ------------------------------------------------------------------------

/// What a run produced: its summary's numbers, its time series and OpenFOAM's last U.
#[derive(Debug, PartialEq)]
struct Results {
    terminal_velocity: f64,
    final_kinetic_energy: f64,
    simulated_seconds: f64,
    fluid_steps: u64,
    series: String,
    last_u: String,
}

fn results(child: Child, case: &Path, out: &Path) -> (Results, Option<String>) {
    let s = finished(child, &case.display().to_string(), out);
    let of = out.join("openfoam");
    let last = std::fs::read_dir(&of)
        .unwrap()
        .filter_map(|e| e.ok()?.file_name().to_str()?.parse::<f64>().ok())
        .fold(0.0, f64::max);
    let last_dir = std::fs::read_dir(&of)
        .unwrap()
        .filter_map(|e| e.ok())
        .find(|e| e.file_name().to_str().and_then(|n| n.parse::<f64>().ok()) == Some(last))
        .unwrap()
        .path();
    let r = Results {
        terminal_velocity: s["terminal_velocity"].as_f64().unwrap(),
        final_kinetic_energy: s["final_kinetic_energy"].as_f64().unwrap(),
        simulated_seconds: s["simulated_seconds"].as_f64().unwrap(),
        fluid_steps: s["fluid_steps"].as_u64().unwrap(),
        series: std::fs::read_to_string(out.join("series.csv")).unwrap(),
        last_u: std::fs::read_to_string(last_dir.join("U")).unwrap(),
    };
    let run = run_id_in_log(&std::fs::read_to_string(of.join("log.cfddemFoam")).unwrap());
    let _ = std::fs::remove_dir_all(out);
    (r, run)
}

fn at_once(cases: &[&Path]) -> (Vec<Results>, Vec<Option<String>>, Duration) {
    let t0 = Instant::now();
    let runs: Vec<_> = cases
        .iter()
        .map(|c| spawn_case_at(c, false, &["--fluid", "openfoam", "--threads", "1"]))
        .collect();
    let (r, ids) = runs
        .into_iter()
        .zip(cases)
        .map(|((child, out), c)| results(child, c, &out))
        .unzip();
    (r, ids, t0.elapsed())
}

#[test]
fn openfoam_fault_two_and_four_runs_at_once_match_the_runs_alone() {
    // Four different set-ups (E1–E4: other liquids, other settling speeds): data crossed between
    // runs would change a result.
    let cases: Vec<Case> = (1..=4)
        .map(|e| Case::new(&format!("sedimentation-E{e}"), 0.2, 0.02))
        .collect();
    let cases: Vec<&Path> = cases.iter().map(|c| c.dir.as_path()).collect();
    let before = iox2_entries();
    let alone: Vec<Results> = cases
        .iter()
        .map(|c| {
            let t = Instant::now();
            let (child, out) = spawn_case_at(c, false, &["--fluid", "openfoam", "--threads", "1"]);
            let (r, _) = results(child, c, &out);
            eprintln!(
                "{} alone: u = {:.9} m/s ({:.1} s)",
                c.display(),
                r.terminal_velocity,
                t.elapsed().as_secs_f64()
            );
            r
        })
        .collect();
    for w in alone.windows(2) {
        assert_ne!(w[0].series, w[1].series, "the four set-ups must differ");
    }
    for n in [2, 4] {
        let (got, ids, took) = at_once(&cases[..n]);
        eprintln!("{n} at once: {:.1} s", took.as_secs_f64());
        let ids: BTreeSet<_> = ids.into_iter().map(|i| i.expect("run id in the log")).collect();
        assert_eq!(ids.len(), n, "runs at once shared a run id: {ids:?}");
        for (i, (g, a)) in got.iter().zip(&alone).enumerate() {
            // Same inputs, deterministic solvers: bit-identical (tolerance 0; 1e-12 relative on
            // the figures would hide nothing that crossed data could produce).
            let rel = (g.terminal_velocity - a.terminal_velocity).abs() / a.terminal_velocity.abs();
            eprintln!(
                "  E{}: u = {:.9} m/s, alone {:.9} (relative difference {rel:.1e})",
                i + 1,
                g.terminal_velocity,
                a.terminal_velocity
            );
            assert!(rel <= 1e-12, "E{} at once differs from alone", i + 1);
            assert_eq!(g, a, "E{}: run {n} at once differs from the run alone", i + 1);
        }
        for id in &ids {
            assert_no_leftovers(&format!("{n} runs at once"), Some(id), &before);
        }
    }
    assert_no_leftovers("the runs", None, &before);
}

//! Transport test (not OpenFOAM): no /dev/shm/iox2_* file is left behind by a normal run, a run
//! whose solver is killed, or one whose solver is stopped. The one file iceoryx2 keeps on purpose,
//! its machine-wide node counter (`iox2_…_node.<version>.global_mgmt`, 16 bytes, shared by every
//! iceoryx2 program), is not the run's and is ignored. One test in its own binary, so that no
//! other test of ours creates files meanwhile. Other programs on the machine may use iceoryx2 at
//! the same time (another coupled run): a new file that a live process has mapped is theirs, in
//! use, not a leftover.

mod transport_common;
use cfddem::fluid::openfoam::OpenFoamSolver;
use cfddem::fluid::FluidSolver;
use std::collections::BTreeSet;
use std::time::Duration;
use transport_common::*;

fn shm_files() -> BTreeSet<String> {
    std::fs::read_dir("/dev/shm")
        .map(|d| {
            d.filter_map(|e| e.ok())
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.starts_with("iox2_") && !n.ends_with(".global_mgmt"))
                .collect()
        })
        .unwrap_or_default()
}

fn run(end: &str) {
    let dir = tempfile::tempdir().unwrap();
    let cfg = config(dir.path(), [5, 5, 5], true, 2, &["--sleep-ms", "300"]);
    let mut s = OpenFoamSolver::start(&cfg).unwrap();
    let n = s.mesh().n_cells();
    let (eps, ex) = random_inputs(n, 2);
    s.init(&eps).unwrap();
    s.set_exchange(&ex);
    match end {
        "normal" => {
            s.advance(1e-3).unwrap();
            s.finish(Duration::from_secs(10)).unwrap();
        }
        "killed" | "stopped" => {
            let sig = if end == "killed" { libc::SIGKILL } else { libc::SIGSTOP };
            let pid = s.process().pid();
            let t = std::thread::spawn(move || {
                std::thread::sleep(Duration::from_millis(100));
                // SAFETY: a signal to our own child's process group.
                unsafe { libc::kill(-(pid as i32), sig) };
            });
            assert!(s.advance(1e-3).is_err());
            t.join().unwrap();
        }
        "dropped" => {} // cfddem gives up early (its own error): Drop stops and kills.
        _ => unreachable!(),
    }
}

/// The /dev/shm files some live process has mapped.
fn mapped_by_someone() -> BTreeSet<String> {
    let mut m = BTreeSet::new();
    for e in std::fs::read_dir("/proc").into_iter().flatten().flatten() {
        if let Ok(maps) = std::fs::read_to_string(e.path().join("maps")) {
            for l in maps.lines() {
                if let Some(i) = l.find("/dev/shm/") {
                    m.insert(l[i + 9..].trim_end_matches(" (deleted)").to_string());
                }
            }
        }
    }
    m
}

#[test]
fn transport_leaves_no_shared_memory_files() {
    let before = shm_files();
    for end in ["normal", "killed", "stopped", "dropped"] {
        run(end);
        let after = shm_files();
        let in_use = mapped_by_someone();
        let left: Vec<_> = after.difference(&before).filter(|f| !in_use.contains(*f)).collect();
        assert!(left.is_empty(), "after a {end} run: {left:?}");
    }
}

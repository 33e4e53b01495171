//! Transport test (not OpenFOAM): a peer written in C, compiled here with the system C and C++
//! compilers against include/cfddem_bridge.h and linked to the libcfddem_bridge.so of this build,
//! does a full run with cfddem's OpenFOAM back-end. This checks that the header, the exported
//! symbols and their ABI agree.

mod transport_common;
use cfddem::fluid::openfoam::OpenFoamSolver;
use cfddem::fluid::FluidSolver;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;
use transport_common::*;

/// The cdylib built with this test (next to the test executable, in deps/).
fn library_dir() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let dir = exe.parent().unwrap().to_path_buf();
    assert!(
        dir.join("libcfddem_bridge.so").exists(),
        "no libcfddem_bridge.so in {}",
        dir.display()
    );
    dir
}

fn compile(compiler: &str, extra: &[&str], out: &Path) -> bool {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let lib = library_dir();
    let status = Command::new(compiler)
        .args(extra)
        .args(["-Wall", "-Wextra", "-Werror", "-O2", "-ffp-contract=off", "-I"])
        .arg(root.join("include"))
        .arg(root.join("tests/c/echo_peer.c"))
        .arg("-o")
        .arg(out)
        .arg(format!("-L{}", lib.display()))
        .arg("-lcfddem_bridge")
        .arg(format!("-Wl,-rpath,{}", lib.display()))
        .status();
    match status {
        Ok(s) => {
            assert!(s.success(), "{compiler} failed on echo_peer.c");
            true
        }
        Err(_) => false,
    }
}

fn run_with(peer: &Path) {
    let dir = tempfile::tempdir().unwrap();
    let mut cfg = config(dir.path(), [1, 1, 1], false, 1, &[]);
    cfg.launch.command = vec![peer.display().to_string()];
    let mut s = OpenFoamSolver::start(&cfg).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.mesh().dims(), [3, 2, 2]);
    let n = s.mesh().n_cells();
    let (eps, ex) = random_inputs(n, 11);
    s.init(&eps).unwrap();
    for step in 1..=2 {
        s.set_exchange(&ex);
        let t0 = s.time();
        s.advance(0.5e-3).unwrap();
        check_fields(&s, &eps, &ex, step, t0);
    }
    s.finish(Duration::from_secs(10)).unwrap();
}

#[test]
fn transport_c_peer_full_run() {
    let dir = tempfile::tempdir().unwrap();
    let exe = dir.path().join("echo_peer_c");
    assert!(compile("cc", &["-std=c11"], &exe), "no C compiler (cc)");
    run_with(&exe);
}

#[test]
fn transport_cxx_peer_full_run() {
    // cfddemFoam includes the header from C++.
    let dir = tempfile::tempdir().unwrap();
    let exe = dir.path().join("echo_peer_cxx");
    if !compile("g++", &["-x", "c++", "-std=c++17"], &exe) {
        eprintln!("g++ not found: skipped");
        return;
    }
    run_with(&exe);
}

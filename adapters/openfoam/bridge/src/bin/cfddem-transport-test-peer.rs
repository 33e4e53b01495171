//! A stand-in for cfddemFoam that speaks to cfddem through the bridge's C functions (the ones in
//! cfddem_bridge.h, called here from Rust): it sends a known rectilinear mesh split into ranks and
//! answers every step with a known function of its input (`cfddem_bridge::testing::echo`). For
//! transport tests and `cfddem bench exchange` only: it says nothing about OpenFOAM.
//!
//! Usage: cfddem-transport-test-peer --mesh NX,NY,NZ [--graded] [--ranks N] [--mode echo|bare|nonhex]
//!        [--sleep-ms MS] [--exit-after STEP]
//! Ranks are threads of this process, or one per process under mpirun (OMPI_COMM_WORLD_RANK/SIZE).
//! The run id and timeout come from CFDDEM_RUN_ID and CFDDEM_TIMEOUT, as for the real solver.

use cfddem_bridge::testing::{cell_geometry, echo, echo_report, faces, rank_cells};
use cfddem_bridge::*;
use std::ffi::CStr;

#[derive(Clone)]
struct Options {
    dims: [usize; 3],
    graded: bool,
    ranks: usize,
    mode: String,
    sleep_ms: u64,
    exit_after: Option<i64>,
}

fn parse() -> Result<Options, String> {
    let mut o = Options {
        dims: [4, 3, 5],
        graded: false,
        ranks: 1,
        mode: "echo".into(),
        sleep_ms: 0,
        exit_after: None,
    };
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = || args.next().ok_or(format!("{a} needs a value"));
        match a.as_str() {
            "--mesh" => {
                let v: Vec<usize> = value()?
                    .split(',')
                    .map(|s| s.parse().map_err(|_| "bad --mesh".to_string()))
                    .collect::<Result<_, _>>()?;
                o.dims = [v[0], v[1], v[2]];
            }
            "--graded" => o.graded = true,
            "--ranks" => o.ranks = value()?.parse().map_err(|_| "bad --ranks")?,
            "--mode" => o.mode = value()?,
            "--sleep-ms" => o.sleep_ms = value()?.parse().map_err(|_| "bad --sleep-ms")?,
            "--exit-after" => o.exit_after = Some(value()?.parse().map_err(|_| "bad --exit-after")?),
            // What mpirun-style launchers append for OpenFOAM solvers.
            "-parallel" => {}
            _ => return Err(format!("unknown argument {a}")),
        }
    }
    Ok(o)
}

fn fail(rank: usize, what: &str, code: i32) -> ! {
    // SAFETY: the bridge's last error is a NUL-terminated string, never NULL.
    let msg = unsafe { CStr::from_ptr(cfddem_bridge_last_error()) }.to_string_lossy();
    eprintln!("test peer rank {rank}: {what} failed ({code}): {msg}");
    std::process::exit(2);
}

fn run_rank(o: &Options, rank: usize, n_ranks: usize) {
    let f = faces(o.dims, o.graded);
    let cells = rank_cells(o.dims, rank, n_ranks);
    let n = cells.len();
    let (mut centres, mut volumes, mut bounds) = (
        Vec::with_capacity(3 * n),
        Vec::with_capacity(n),
        Vec::with_capacity(6 * n),
    );
    for &c in &cells {
        let (x, v, b) = cell_geometry(&f, c);
        centres.extend_from_slice(&x);
        volumes.push(v);
        bounds.extend_from_slice(&b);
    }
    if o.mode == "nonhex" && n > 0 {
        // A cell whose volume is not its bounding box's: what a tet or prism cell looks like.
        volumes[0] *= 0.5;
    }
    // SAFETY: the C API used as a C++ solver would.
    unsafe {
        let b = cfddem_bridge_open(std::ptr::null(), rank as i32, n_ranks as i32, 0.0);
        if b.is_null() {
            fail(rank, "open", -1);
        }
        let mut info = CfddemRunInfo::default();
        let rc = cfddem_bridge_handshake(
            b,
            n as i64,
            centres.as_ptr(),
            volumes.as_ptr(),
            bounds.as_ptr(),
            &mut info,
        );
        if rc != CFDDEM_OK {
            fail(rank, "handshake", rc);
        }
        loop {
            let mut s: CfddemStepIn = std::mem::zeroed();
            let rc = cfddem_bridge_receive_step(b, &mut s);
            if rc != CFDDEM_OK {
                fail(rank, "receive_step", rc);
            }
            if s.command == CFDDEM_CMD_STOP {
                break;
            }
            if o.exit_after.is_some_and(|k| s.step >= k) {
                eprintln!("test peer rank {rank}: exiting early at step {} as asked", s.step);
                std::process::exit(7);
            }
            if o.sleep_ms > 0 {
                std::thread::sleep(std::time::Duration::from_millis(o.sleep_ms));
            }
            let mut out: CfddemStepOut = std::mem::zeroed();
            let rc = cfddem_bridge_loan_reply(b, &mut out);
            if rc != CFDDEM_OK {
                fail(rank, "loan_reply", rc);
            }
            if o.mode != "bare" {
                let m = s.n_cells as usize;
                let eps = std::slice::from_raw_parts(s.void_fraction, m);
                let fd = std::slice::from_raw_parts(s.force_density, 3 * m);
                let k = std::slice::from_raw_parts(s.implicit_coefficient, m);
                let vp = std::slice::from_raw_parts(s.particle_velocity, 3 * m);
                let u = std::slice::from_raw_parts_mut(out.velocity, 3 * m);
                let gp = std::slice::from_raw_parts_mut(out.pressure_gradient, 3 * m);
                let dt = std::slice::from_raw_parts_mut(out.viscous_stress_divergence, 3 * m);
                let p = std::slice::from_raw_parts_mut(out.pressure, m);
                for c in 0..m {
                    let v3 = |a: &[f64]| [a[3 * c], a[3 * c + 1], a[3 * c + 2]];
                    let x = [centres[3 * c], centres[3 * c + 1], centres[3 * c + 2]];
                    let (uu, g, d, pp) = echo(eps[c], v3(fd), k[c], v3(vp), x, s.step, s.time);
                    u[3 * c..3 * c + 3].copy_from_slice(&uu);
                    gp[3 * c..3 * c + 3].copy_from_slice(&g);
                    dt[3 * c..3 * c + 3].copy_from_slice(&d);
                    p[c] = pp;
                }
            }
            let report = echo_report(rank, s.step, s.time, s.dt);
            let rc = cfddem_bridge_send_reply(b, &report);
            if rc != CFDDEM_OK {
                fail(rank, "send_reply", rc);
            }
        }
        cfddem_bridge_close(b);
    }
}

fn main() {
    let o = match parse() {
        Ok(o) => o,
        Err(e) => {
            eprintln!("cfddem-transport-test-peer: {e}");
            std::process::exit(64);
        }
    };
    let mpi = |v: &str| std::env::var(v).ok().and_then(|s| s.parse::<usize>().ok());
    if let (Some(rank), Some(size)) = (mpi("OMPI_COMM_WORLD_RANK"), mpi("OMPI_COMM_WORLD_SIZE")) {
        run_rank(&o, rank, size);
        return;
    }
    let threads: Vec<_> = (0..o.ranks)
        .map(|r| {
            let o = o.clone();
            std::thread::spawn(move || run_rank(&o, r, o.ranks))
        })
        .collect();
    for t in threads {
        let _ = t.join();
    }
}

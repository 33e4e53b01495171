//! The C interface of include/cfddem_bridge.h, for the OpenFOAM solver cfddemFoam. Every function
//! is a thin shell over `cfddem::transport::SolverEndpoint` (the only place that knows iceoryx2):
//! it checks its arguments, catches panics (a Rust panic must never unwind into C++), and turns
//! errors into a CFDDEM_E_* code plus a one-line message in a thread-local last error.

#![allow(clippy::missing_safety_doc)]

#[doc(hidden)]
pub mod testing;

use cfddem::transport::{Command, SolverEndpoint, StepReport, TransportError, BRIDGE_DEFAULT_TIMEOUT};
use std::cell::RefCell;
use std::ffi::{c_char, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::Duration;

pub const CFDDEM_PROTOCOL_VERSION: i32 = 1;
pub const CFDDEM_OK: i32 = 0;
pub const CFDDEM_E_TIMEOUT: i32 = -1;
pub const CFDDEM_E_PEER_DEAD: i32 = -2;
pub const CFDDEM_E_PROTOCOL: i32 = -3;
pub const CFDDEM_E_INVALID: i32 = -4;
pub const CFDDEM_E_IPC: i32 = -5;

pub const CFDDEM_CMD_INIT: i32 = 0;
pub const CFDDEM_CMD_ADVANCE: i32 = 1;
pub const CFDDEM_CMD_STOP: i32 = 2;

// The header and the transport must agree on the protocol version.
const _: () = assert!(CFDDEM_PROTOCOL_VERSION as u32 == cfddem::transport::PROTOCOL_VERSION);

/// Opaque to C.
pub struct CfddemBridge {
    endpoint: SolverEndpoint,
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct CfddemRunInfo {
    pub end_time: f64,
    pub coupling_dt: f64,
    pub semi_implicit: i32,
    pub reserved: i32,
}

#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct CfddemStepIn {
    pub command: i32,
    pub reserved: i32,
    pub step: i64,
    pub time: f64,
    pub dt: f64,
    pub n_cells: i64,
    pub void_fraction: *const f64,
    pub force_density: *const f64,
    pub implicit_coefficient: *const f64,
    pub particle_velocity: *const f64,
}

#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct CfddemStepOut {
    pub n_cells: i64,
    pub velocity: *mut f64,
    pub pressure_gradient: *mut f64,
    pub viscous_stress_divergence: *mut f64,
    pub pressure: *mut f64,
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct CfddemStepReport {
    pub time: f64,
    pub solve_seconds: f64,
    pub pressure_seconds: f64,
    pub fluid_steps: i64,
    pub max_courant: f64,
    pub continuity_error: f64,
}

thread_local! {
    static LAST_ERROR: RefCell<CString> = RefCell::new(CString::new("no error").expect("no NUL"));
}

fn set_last_error(message: &str) {
    // One line, no NUL: the solver passes it to FatalError.
    let line: String = message
        .chars()
        .map(|c| if c == '\n' || c == '\0' { ' ' } else { c })
        .collect();
    LAST_ERROR.with(|e| *e.borrow_mut() = CString::new(line).expect("NULs removed"));
}

fn code_of(e: &TransportError) -> i32 {
    match e {
        TransportError::Timeout { .. } | TransportError::NotStarted { .. } => CFDDEM_E_TIMEOUT,
        TransportError::PeerDead { .. } | TransportError::PeerGone { .. } => CFDDEM_E_PEER_DEAD,
        TransportError::Protocol(_) => CFDDEM_E_PROTOCOL,
        TransportError::Invalid(_) => CFDDEM_E_INVALID,
        TransportError::Ipc(_) | TransportError::Aborted(_) => CFDDEM_E_IPC,
    }
}

type Failure = (i32, String);

fn invalid(what: &str) -> Failure {
    (CFDDEM_E_INVALID, format!("invalid argument: {what}"))
}

fn from_transport(e: TransportError) -> Failure {
    (code_of(&e), e.to_string())
}

fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

/// Runs `f` with panics caught; the error becomes the last error.
fn guarded<T>(fallback: T, f: impl FnOnce() -> Result<T, Failure>) -> (T, i32) {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(v)) => (v, CFDDEM_OK),
        Ok(Err((code, message))) => {
            set_last_error(&message);
            (fallback, code)
        }
        Err(p) => {
            set_last_error(&format!(
                "internal error in the cfddem bridge (panic: {})",
                panic_message(&*p)
            ));
            (fallback, CFDDEM_E_IPC)
        }
    }
}

fn bridge<'a>(b: *mut CfddemBridge) -> Result<&'a mut CfddemBridge, Failure> {
    // SAFETY: the caller passes what cfddem_bridge_open returned (checked for NULL).
    unsafe { b.as_mut() }.ok_or_else(|| invalid("the bridge is NULL"))
}

fn timeout_from(seconds: f64) -> Result<Duration, Failure> {
    if seconds.is_finite() && seconds > 0.0 {
        return Ok(Duration::from_secs_f64(seconds));
    }
    // Not given: cfddem's choice from the environment, else the documented default.
    match std::env::var("CFDDEM_TIMEOUT") {
        Ok(v) => match v.trim().parse::<f64>() {
            Ok(s) if s.is_finite() && s > 0.0 => Ok(Duration::from_secs_f64(s)),
            _ => Err(invalid(&format!(
                "CFDDEM_TIMEOUT={v:?} is not a positive number of seconds"
            ))),
        },
        Err(_) => Ok(BRIDGE_DEFAULT_TIMEOUT),
    }
}

/// See cfddem_bridge.h. A timeout_seconds of 0 (or less) takes CFDDEM_TIMEOUT, else 5 s.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn cfddem_bridge_open(
    run_id: *const c_char,
    rank: i32,
    n_ranks: i32,
    timeout_seconds: f64,
) -> *mut CfddemBridge {
    guarded(std::ptr::null_mut(), || {
        let run_id = if run_id.is_null() {
            std::env::var("CFDDEM_RUN_ID").map_err(|_| {
                invalid(
                    "run_id is NULL and CFDDEM_RUN_ID is not set: the solver is started by cfddem \
                     (cfddem run CASE --fluid openfoam), or cfddemFoam runs alone with -standalone",
                )
            })?
        } else {
            // SAFETY: a NUL-terminated string from the caller.
            unsafe { CStr::from_ptr(run_id) }
                .to_str()
                .map_err(|_| invalid("run_id is not UTF-8"))?
                .to_string()
        };
        if rank < 0 || n_ranks < 1 || rank >= n_ranks {
            return Err(invalid(&format!("rank {rank} of {n_ranks} ranks")));
        }
        let timeout = timeout_from(timeout_seconds)?;
        let endpoint =
            SolverEndpoint::open(&run_id, rank as usize, n_ranks as usize, timeout).map_err(from_transport)?;
        Ok(Box::into_raw(Box::new(CfddemBridge { endpoint })))
    })
    .0
}

/// See cfddem_bridge.h.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn cfddem_bridge_handshake(
    b: *mut CfddemBridge,
    n_cells: i64,
    centres: *const f64,
    volumes: *const f64,
    bounds: *const f64,
    info: *mut CfddemRunInfo,
) -> i32 {
    guarded((), || {
        let b = bridge(b)?;
        if n_cells < 0 {
            return Err(invalid(&format!("n_cells = {n_cells}")));
        }
        let n = n_cells as usize;
        if n > 0 && (centres.is_null() || volumes.is_null() || bounds.is_null()) {
            return Err(invalid("centres, volumes or bounds is NULL"));
        }
        // SAFETY: the caller's arrays of 3n, n and 6n doubles (non-NULL when n > 0).
        let (c, v, bd) = unsafe {
            if n == 0 {
                (&[][..], &[][..], &[][..])
            } else {
                (
                    std::slice::from_raw_parts(centres, 3 * n),
                    std::slice::from_raw_parts(volumes, n),
                    std::slice::from_raw_parts(bounds, 6 * n),
                )
            }
        };
        let run = b.endpoint.handshake(c, v, bd).map_err(from_transport)?;
        // SAFETY: NULL is checked; otherwise the caller's struct.
        if let Some(info) = unsafe { info.as_mut() } {
            *info = CfddemRunInfo {
                end_time: run.end_time,
                coupling_dt: run.coupling_dt,
                semi_implicit: run.semi_implicit as i32,
                reserved: 0,
            };
        }
        Ok(())
    })
    .1
}

/// See cfddem_bridge.h. After STOP the field pointers are NULL.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn cfddem_bridge_receive_step(b: *mut CfddemBridge, input: *mut CfddemStepIn) -> i32 {
    guarded((), || {
        let b = bridge(b)?;
        // SAFETY: NULL is checked; otherwise the caller's struct.
        let input = unsafe { input.as_mut() }.ok_or_else(|| invalid("the step input is NULL"))?;
        let h = b.endpoint.receive_step().map_err(from_transport)?;
        let null = std::ptr::null::<f64>();
        let (e, f, k, v) = match b.endpoint.step_fields() {
            Some(s) => (
                s.void_fraction.as_ptr(),
                s.force_density.as_ptr(),
                s.implicit_coefficient.as_ptr(),
                s.particle_velocity.as_ptr(),
            ),
            None => (null, null, null, null),
        };
        *input = CfddemStepIn {
            command: match h.command {
                Command::Init => CFDDEM_CMD_INIT,
                Command::Advance => CFDDEM_CMD_ADVANCE,
                Command::Stop => CFDDEM_CMD_STOP,
            },
            reserved: 0,
            step: h.step,
            time: h.time,
            dt: h.dt,
            n_cells: b.endpoint.n_cells().unwrap_or(0) as i64,
            void_fraction: e,
            force_density: f,
            implicit_coefficient: k,
            particle_velocity: v,
        };
        Ok(())
    })
    .1
}

/// See cfddem_bridge.h.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn cfddem_bridge_loan_reply(b: *mut CfddemBridge, out: *mut CfddemStepOut) -> i32 {
    guarded((), || {
        let b = bridge(b)?;
        // SAFETY: NULL is checked; otherwise the caller's struct.
        let out = unsafe { out.as_mut() }.ok_or_else(|| invalid("the step output is NULL"))?;
        b.endpoint.loan_reply().map_err(from_transport)?;
        let n = b.endpoint.n_cells().unwrap_or(0) as i64;
        let r = b.endpoint.reply_fields().ok_or_else(|| invalid("no reply loaned"))?;
        *out = CfddemStepOut {
            n_cells: n,
            velocity: r.velocity.as_mut_ptr(),
            pressure_gradient: r.pressure_gradient.as_mut_ptr(),
            viscous_stress_divergence: r.viscous_stress_divergence.as_mut_ptr(),
            pressure: r.pressure.as_mut_ptr(),
        };
        Ok(())
    })
    .1
}

/// See cfddem_bridge.h. A NULL report sends zeros.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn cfddem_bridge_send_reply(b: *mut CfddemBridge, report: *const CfddemStepReport) -> i32 {
    guarded((), || {
        let b = bridge(b)?;
        // SAFETY: NULL is checked; otherwise the caller's struct.
        let r = unsafe { report.as_ref() }.copied().unwrap_or_default();
        b.endpoint
            .send_reply(&StepReport {
                time: r.time,
                solve_seconds: r.solve_seconds,
                pressure_seconds: r.pressure_seconds,
                fluid_steps: r.fluid_steps,
                max_courant: r.max_courant,
                continuity_error: r.continuity_error,
            })
            .map_err(from_transport)
    })
    .1
}

/// See cfddem_bridge.h. Valid until the next bridge call on this thread.
#[unsafe(no_mangle)]
pub extern "C" fn cfddem_bridge_last_error() -> *const c_char {
    LAST_ERROR.with(|e| e.borrow().as_ptr())
}

/// See cfddem_bridge.h.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn cfddem_bridge_close(b: *mut CfddemBridge) {
    let _ = guarded((), || {
        if !b.is_null() {
            // SAFETY: what cfddem_bridge_open returned, closed once.
            drop(unsafe { Box::from_raw(b) });
        }
        Ok(())
    });
}

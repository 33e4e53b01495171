//! The wire format. Every message is `[f64]`: a header of [`HEADER_WORDS`] doubles, then the
//! fields. Integers in the header are stored as doubles (exact below 2^53). Keeping the payload
//! type fixed (`[f64]`, no typed user header) means the iceoryx2 service type never changes with
//! the protocol: a peer of another version opens the same services and reads word 1, the version,
//! so both sides can name both versions instead of failing on a type mismatch.
//!
//! | kind    | direction    | header words from 4                              | fields (n cells)                          |
//! |---------|--------------|--------------------------------------------------|-------------------------------------------|
//! | HELLO   | solver → DEM | n_ranks, pid                                     | centres 3n, volumes n, bounds 6n          |
//! | WELCOME | DEM → solver | end_time, coupling_dt, semi_implicit             | —                                         |
//! | REJECT  | DEM → solver | —                                                | —                                         |
//! | STEP    | DEM → solver | command, step, time, dt                          | ε n, force 3n, K n, v̄_p 3n                |
//! | REPLY   | solver → DEM | step, time, solve s, pressure s, fluid steps, max Courant, continuity error | u 3n, ∇p 3n, ∇·τ 3n, p n |
//!
//! Words 0–3 of every message: kind, protocol version, rank, n_cells. Vectors are interleaved
//! x, y, z per cell.

pub const HEADER_WORDS: usize = 16;

pub(crate) const W_KIND: usize = 0;
pub(crate) const W_VERSION: usize = 1;
pub(crate) const W_RANK: usize = 2;
pub(crate) const W_CELLS: usize = 3;
pub(crate) const W_ARG: usize = 4;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Kind {
    Hello = 1,
    Welcome = 2,
    Reject = 3,
    Step = 4,
    Reply = 5,
}

impl Kind {
    pub(crate) fn of(header: &[f64]) -> Option<Kind> {
        Some(match header[W_KIND] as i64 {
            1 => Kind::Hello,
            2 => Kind::Welcome,
            3 => Kind::Reject,
            4 => Kind::Step,
            5 => Kind::Reply,
            _ => return None,
        })
    }
}

/// Field lengths in doubles per cell.
pub const HELLO_PER_CELL: usize = 10;
pub const STEP_PER_CELL: usize = 8;
pub const REPLY_PER_CELL: usize = 10;

/// What the DEM asks of the fluid (CFDDEM_CMD_* in cfddem_bridge.h).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Command {
    Init = 0,
    Advance = 1,
    Stop = 2,
}

impl Command {
    pub fn from_code(c: i64) -> Option<Command> {
        match c {
            0 => Some(Command::Init),
            1 => Some(Command::Advance),
            2 => Some(Command::Stop),
            _ => None,
        }
    }
}

/// Sent to every rank at the handshake (CfddemRunInfo).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RunInfo {
    pub end_time: f64,
    pub coupling_dt: f64,
    pub semi_implicit: bool,
}

/// The step header as the solver sees it (CfddemStepIn without the fields).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepHeader {
    pub command: Command,
    pub step: i64,
    pub time: f64,
    pub dt: f64,
    pub n_cells: usize,
}

/// Costs and state of a fluid step (CfddemStepReport).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepReport {
    pub time: f64,
    pub solve_seconds: f64,
    pub pressure_seconds: f64,
    pub fluid_steps: i64,
    pub max_courant: f64,
    pub continuity_error: f64,
}

pub(crate) fn write_common(h: &mut [f64], kind: Kind, version: u32, rank: usize, n_cells: usize) {
    h[..HEADER_WORDS].fill(0.0);
    h[W_KIND] = kind as i32 as f64;
    h[W_VERSION] = version as f64;
    h[W_RANK] = rank as f64;
    h[W_CELLS] = n_cells as f64;
}

pub(crate) fn write_step(h: &mut [f64], s: &StepHeader) {
    h[W_ARG] = s.command as i32 as f64;
    h[W_ARG + 1] = s.step as f64;
    h[W_ARG + 2] = s.time;
    h[W_ARG + 3] = s.dt;
}

pub(crate) fn read_step(h: &[f64]) -> Result<StepHeader, String> {
    let code = h[W_ARG] as i64;
    let command = Command::from_code(code).ok_or_else(|| format!("unknown step command {code}"))?;
    Ok(StepHeader {
        command,
        step: h[W_ARG + 1] as i64,
        time: h[W_ARG + 2],
        dt: h[W_ARG + 3],
        n_cells: h[W_CELLS] as usize,
    })
}

pub(crate) fn write_report(h: &mut [f64], step: i64, r: &StepReport) {
    h[W_ARG] = step as f64;
    h[W_ARG + 1] = r.time;
    h[W_ARG + 2] = r.solve_seconds;
    h[W_ARG + 3] = r.pressure_seconds;
    h[W_ARG + 4] = r.fluid_steps as f64;
    h[W_ARG + 5] = r.max_courant;
    h[W_ARG + 6] = r.continuity_error;
}

pub(crate) fn read_report(h: &[f64]) -> (i64, StepReport) {
    (
        h[W_ARG] as i64,
        StepReport {
            time: h[W_ARG + 1],
            solve_seconds: h[W_ARG + 2],
            pressure_seconds: h[W_ARG + 3],
            fluid_steps: h[W_ARG + 4] as i64,
            max_courant: h[W_ARG + 5],
            continuity_error: h[W_ARG + 6],
        },
    )
}

pub(crate) fn write_run_info(h: &mut [f64], info: &RunInfo) {
    h[W_ARG] = info.end_time;
    h[W_ARG + 1] = info.coupling_dt;
    h[W_ARG + 2] = if info.semi_implicit { 1.0 } else { 0.0 };
}

pub(crate) fn read_run_info(h: &[f64]) -> RunInfo {
    RunInfo {
        end_time: h[W_ARG],
        coupling_dt: h[W_ARG + 1],
        semi_implicit: h[W_ARG + 2] != 0.0,
    }
}

/// "version 2" from a header word that may hold anything.
pub(crate) fn version_of(h: &[f64]) -> String {
    let v = h[W_VERSION];
    if v.fract() == 0.0 && (0.0..1e9).contains(&v) {
        format!("{}", v as u64)
    } else {
        format!("{v:?} (not a version number)")
    }
}

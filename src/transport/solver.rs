//! The solver side: one endpoint per rank, used by the C bridge. It sends the rank's cells,
//! receives the run information, then per step hands out the step message in place and a loaned
//! reply to write in place.

use super::error::TransportError;
use super::heartbeat::Heartbeat;
use super::liveness::PeerState;
use super::message::{self as msg, Command, Kind, RunInfo, StepHeader, StepReport, HEADER_WORDS};
use super::ports::{self, InSample, OutSample, Ports, Side, Svc};
use super::wait::{self, Chan, Peer};
use super::{names, HEARTBEAT_PERIOD, PROTOCOL_VERSION};
use iceoryx2::prelude::*;
use std::time::Duration;

/// The step input, in place (CfddemStepIn's arrays).
pub struct StepFields<'a> {
    pub void_fraction: &'a [f64],
    pub force_density: &'a [f64],
    pub implicit_coefficient: &'a [f64],
    pub particle_velocity: &'a [f64],
}

/// The reply, loaned from shared memory (CfddemStepOut's arrays).
pub struct ReplyFieldsMut<'a> {
    pub velocity: &'a mut [f64],
    pub pressure_gradient: &'a mut [f64],
    pub viscous_stress_divergence: &'a mut [f64],
    pub pressure: &'a mut [f64],
}

pub struct SolverEndpoint {
    // Drop order: heartbeat, samples, ports, node.
    _heartbeat: Heartbeat,
    step_in: Option<InSample>,
    reply_out: Option<OutSample>,
    ports: Ports,
    node: Node<Svc>,
    peer: Peer,
    rank: usize,
    n_ranks: usize,
    n_cells: Option<usize>,
    timeout: Duration,
    version: u32,
    header: Option<StepHeader>,
    stopped: bool,
}

fn no_watch() -> Result<(), String> {
    Ok(())
}

impl SolverEndpoint {
    /// Opens rank `rank`'s channels of run `run_id`. `timeout`: the longest silence of cfddem (no
    /// message, no heartbeat) before a wait fails.
    pub fn open(run_id: &str, rank: usize, n_ranks: usize, timeout: Duration) -> Result<Self, TransportError> {
        Self::open_with_version(run_id, rank, n_ranks, timeout, PROTOCOL_VERSION)
    }

    /// For tests of the version check: an endpoint that claims another protocol version.
    #[doc(hidden)]
    pub fn open_with_version(
        run_id: &str,
        rank: usize,
        n_ranks: usize,
        timeout: Duration,
        version: u32,
    ) -> Result<Self, TransportError> {
        names::check_run_id(run_id).map_err(TransportError::Invalid)?;
        if n_ranks == 0 || rank >= n_ranks {
            return Err(TransportError::Invalid(format!("rank {rank} of {n_ranks}")));
        }
        if timeout.is_zero() {
            return Err(TransportError::Invalid("the timeout must be positive".into()));
        }
        // cfddem creates its node (and the services) before it starts the solver, so its node is
        // there now unless cfddem was killed or ended while the solver started: then say so at
        // once, as a wait for it would only end at the timeout and blame a hang
        // (tests/suite/openfoam_faults.rs). Looked up before this side's node exists: creating a node
        // cleans dead nodes, and so may any other iceoryx2 program on the machine at any time.
        let dem_node = names::dem_node(run_id);
        let dem_state = super::liveness::state_before_open(&dem_node);
        let node = ports::node(&names::solver_node(run_id, rank))?;
        super::liveness::cleanup_dead_nodes(&node);
        match dem_state {
            PeerState::Alive => {}
            PeerState::Dead => {
                return Err(TransportError::PeerDead {
                    peer: "cfddem".into(),
                    doing: "the solver started (before the handshake)".into(),
                })
            }
            PeerState::Absent => {
                return Err(TransportError::PeerGone {
                    peer: "cfddem".into(),
                    doing: format!(
                        "the solver started (its node {dem_node} is not there: cfddem ended or was killed before the handshake)"
                    ),
                })
            }
        }
        let ports = Ports::open(&node, run_id, rank, Side::Solver)?;
        let heartbeat = Heartbeat::start(vec![ports.heartbeat_notifier()?], HEARTBEAT_PERIOD)
            .map_err(|e| TransportError::Ipc(format!("cannot start the heartbeat thread: {e}")))?;
        Ok(SolverEndpoint {
            _heartbeat: heartbeat,
            step_in: None,
            reply_out: None,
            ports,
            node,
            peer: Peer {
                label: "cfddem".into(),
                node: dem_node,
                // Alive at open (above).
                seen: true,
            },
            rank,
            n_ranks,
            n_cells: None,
            timeout,
            version,
            header: None,
            stopped: false,
        })
    }

    pub fn rank(&self) -> usize {
        self.rank
    }

    pub fn n_cells(&self) -> Option<usize> {
        self.n_cells
    }

    fn receive(&mut self, doing: &str) -> Result<InSample, TransportError> {
        let mut chans = [Chan {
            ports: &self.ports,
            peer: &mut self.peer,
        }];
        let mut got = wait::receive_all(&self.node, &mut chans, doing, self.timeout, None, &mut no_watch)?;
        Ok(got.pop().expect("one channel"))
    }

    /// Sends the rank's cells (centres 3n, volumes n, bounds 6n) and returns the run information.
    pub fn handshake(&mut self, centres: &[f64], volumes: &[f64], bounds: &[f64]) -> Result<RunInfo, TransportError> {
        if self.n_cells.is_some() {
            return Err(TransportError::Protocol("handshake called twice".into()));
        }
        let n = volumes.len();
        if centres.len() != 3 * n || bounds.len() != 6 * n {
            return Err(TransportError::Invalid(format!(
                "{n} cells need 3n = {} centres and 6n = {} bounds, got {} and {}",
                3 * n,
                6 * n,
                centres.len(),
                bounds.len()
            )));
        }
        self.ports
            .create_publisher(msg::HELLO_PER_CELL.max(msg::REPLY_PER_CELL) * n)?;
        let ports = &self.ports;
        wait::until(
            &self.node,
            &mut self.peer,
            "waiting for cfddem to subscribe",
            self.timeout,
            || ports.peer_subscribed(),
        )?;
        let mut s = self.ports.loan(HEADER_WORDS + msg::HELLO_PER_CELL * n)?;
        let p = s.payload_mut();
        msg::write_common(p, Kind::Hello, self.version, self.rank, n);
        p[msg::W_ARG] = self.n_ranks as f64;
        p[msg::W_ARG + 1] = std::process::id() as f64;
        let f = &mut p[HEADER_WORDS..];
        f[..3 * n].copy_from_slice(centres);
        f[3 * n..4 * n].copy_from_slice(volumes);
        f[4 * n..].copy_from_slice(bounds);
        self.ports.send(s, "cfddem")?;
        let answer = self.receive("waiting for cfddem's answer to the handshake")?;
        let h = answer.payload();
        let ours = self.version;
        match Kind::of(h) {
            Some(Kind::Reject) | Some(Kind::Welcome) if h[msg::W_VERSION] != ours as f64 => {
                Err(TransportError::Protocol(format!(
                    "cfddem speaks cfddem protocol version {}, this bridge speaks version {ours}: build the bridge (libcfddem_bridge.so) and cfddem from the same sources",
                    msg::version_of(h)
                )))
            }
            Some(Kind::Welcome) => {
                self.n_cells = Some(n);
                Ok(msg::read_run_info(h))
            }
            _ => Err(TransportError::Protocol("cfddem answered the handshake with something else".into())),
        }
    }

    /// Waits for the next step; its fields are then in `step_fields()` until `send_reply`.
    pub fn receive_step(&mut self) -> Result<StepHeader, TransportError> {
        let Some(n) = self.n_cells else {
            return Err(TransportError::Protocol("receive_step before the handshake".into()));
        };
        if self.stopped {
            return Err(TransportError::Protocol("receive_step after STOP".into()));
        }
        if self.step_in.is_some() {
            return Err(TransportError::Protocol(
                "receive_step before the reply to the previous step".into(),
            ));
        }
        let s = self.receive("waiting for the next step from cfddem")?;
        let p = s.payload();
        if p.len() < HEADER_WORDS || Kind::of(p) != Some(Kind::Step) {
            return Err(TransportError::Protocol(
                "cfddem sent something other than a step".into(),
            ));
        }
        let h = msg::read_step(p).map_err(TransportError::Protocol)?;
        if h.command == Command::Stop {
            self.stopped = true;
            self.header = Some(h);
            return Ok(h);
        }
        if h.n_cells != n || p.len() != HEADER_WORDS + msg::STEP_PER_CELL * n {
            return Err(TransportError::Protocol(format!(
                "step {} carries {} doubles for {} cells; this rank has {n} cells",
                h.step,
                p.len(),
                h.n_cells
            )));
        }
        self.header = Some(h);
        self.step_in = Some(s);
        Ok(h)
    }

    /// The fields of the step just received (None after STOP or before a step).
    pub fn step_fields(&self) -> Option<StepFields<'_>> {
        let s = self.step_in.as_ref()?;
        let n = self.n_cells?;
        let f = &s.payload()[HEADER_WORDS..];
        Some(StepFields {
            void_fraction: &f[..n],
            force_density: &f[n..4 * n],
            implicit_coefficient: &f[4 * n..5 * n],
            particle_velocity: &f[5 * n..8 * n],
        })
    }

    /// Loans the reply of the step just received; fill it through `reply_fields()`. Every
    /// element must be written.
    pub fn loan_reply(&mut self) -> Result<(), TransportError> {
        if self.step_in.is_none() {
            return Err(TransportError::Protocol("loan_reply without a step to reply to".into()));
        }
        if self.reply_out.is_none() {
            let n = self.n_cells.expect("handshaken");
            self.reply_out = Some(self.ports.loan(HEADER_WORDS + msg::REPLY_PER_CELL * n)?);
        }
        Ok(())
    }

    pub fn reply_fields(&mut self) -> Option<ReplyFieldsMut<'_>> {
        let n = self.n_cells?;
        let f = &mut self.reply_out.as_mut()?.payload_mut()[HEADER_WORDS..];
        let (velocity, rest) = f.split_at_mut(3 * n);
        let (pressure_gradient, rest) = rest.split_at_mut(3 * n);
        let (viscous_stress_divergence, pressure) = rest.split_at_mut(3 * n);
        Some(ReplyFieldsMut {
            velocity,
            pressure_gradient,
            viscous_stress_divergence,
            pressure,
        })
    }

    /// Sends the loaned reply and releases the step input.
    pub fn send_reply(&mut self, report: &StepReport) -> Result<(), TransportError> {
        let (Some(h), Some(mut s)) = (self.header, self.reply_out.take()) else {
            return Err(TransportError::Protocol("send_reply without a loaned reply".into()));
        };
        if self.step_in.is_none() {
            return Err(TransportError::Protocol("send_reply without a step".into()));
        }
        let n = self.n_cells.expect("handshaken");
        let p = s.payload_mut();
        msg::write_common(p, Kind::Reply, self.version, self.rank, n);
        msg::write_report(p, h.step, report);
        let sent = self.ports.send(s, "cfddem");
        self.step_in = None;
        sent
    }
}

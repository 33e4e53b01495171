//! The DEM side: one endpoint per run, serving every solver rank. It creates the services (before
//! the solver starts, so the solver only opens them), heartbeats to all ranks, handshakes, then
//! per step fills each rank's loaned step message in place, sends, and reads the replies in place.

use super::error::TransportError;
use super::heartbeat::Heartbeat;
use super::liveness::{peer_states, PeerState};
use super::message::{self as msg, Command, Kind, RunInfo, StepHeader, StepReport, HEADER_WORDS};
use super::ports::{self, InSample, OutSample, Ports, Side, Svc};
use super::wait::{self, Chan, Peer};
use super::{names, HEARTBEAT_PERIOD, PROTOCOL_VERSION};
use iceoryx2::prelude::*;
use std::time::{Duration, Instant};

/// One rank's mesh as it sent it at the handshake (its own cells, its own order).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RankCells {
    /// The rank's process id (for messages).
    pub pid: u32,
    /// 3n: x, y, z per cell.
    pub centres: Vec<f64>,
    pub volumes: Vec<f64>,
    /// 6n: xmin, ymin, zmin, xmax, ymax, zmax per cell.
    pub bounds: Vec<f64>,
}

impl RankCells {
    pub fn n_cells(&self) -> usize {
        self.volumes.len()
    }
}

/// One rank's step input, written straight into shared memory.
pub struct StepFieldsMut<'a> {
    pub void_fraction: &'a mut [f64],
    /// 3n, interleaved.
    pub force_density: &'a mut [f64],
    pub implicit_coefficient: &'a mut [f64],
    /// 3n, interleaved.
    pub particle_velocity: &'a mut [f64],
}

/// One rank's reply, read in place from shared memory.
pub struct ReplyView<'a> {
    pub report: StepReport,
    /// 3n each, interleaved.
    pub velocity: &'a [f64],
    pub pressure_gradient: &'a [f64],
    pub viscous_stress_divergence: &'a [f64],
    pub pressure: &'a [f64],
}

struct DemRank {
    // Samples drop before the ports that own their memory.
    out: Option<OutSample>,
    reply: Option<InSample>,
    ports: Ports,
    peer: Peer,
    n_cells: usize,
}

pub struct DemEndpoint {
    // Drop order: the heartbeat thread stops first, then samples and ports, then the node.
    _heartbeat: Heartbeat,
    ranks: Vec<DemRank>,
    node: Node<Svc>,
    run_id: String,
    version: u32,
    timeout: Duration,
    step: i64,
    handshaken: bool,
}

fn no_watch() -> Result<(), String> {
    Ok(())
}

impl DemEndpoint {
    /// Creates the run (a new run id) and its services for `n_ranks` solver ranks. Resources of
    /// earlier runs that crashed are cleaned here.
    pub fn create(n_ranks: usize, timeout: Duration) -> Result<Self, TransportError> {
        Self::create_with_version(n_ranks, timeout, PROTOCOL_VERSION)
    }

    /// For tests of the version check: an endpoint that claims another protocol version.
    #[doc(hidden)]
    pub fn create_with_version(n_ranks: usize, timeout: Duration, version: u32) -> Result<Self, TransportError> {
        if n_ranks == 0 {
            return Err(TransportError::Invalid("at least one solver rank".into()));
        }
        let run_id = names::new_run_id();
        let node = ports::node(&names::dem_node(&run_id))?;
        super::liveness::cleanup_dead_nodes(&node);
        let mut ranks = Vec::with_capacity(n_ranks);
        let mut beats = Vec::with_capacity(n_ranks);
        for r in 0..n_ranks {
            let ports = Ports::open(&node, &run_id, r, Side::Dem)?;
            beats.push(ports.heartbeat_notifier()?);
            ranks.push(DemRank {
                out: None,
                reply: None,
                ports,
                peer: Peer {
                    label: format!("solver rank {r}"),
                    node: names::solver_node(&run_id, r),
                    seen: false,
                },
                n_cells: 0,
            });
        }
        let heartbeat = Heartbeat::start(beats, HEARTBEAT_PERIOD)
            .map_err(|e| TransportError::Ipc(format!("cannot start the heartbeat thread: {e}")))?;
        Ok(DemEndpoint {
            _heartbeat: heartbeat,
            ranks,
            node,
            run_id,
            version,
            timeout,
            step: 0,
            handshaken: false,
        })
    }

    /// Give this to the solver (CFDDEM_RUN_ID).
    pub fn run_id(&self) -> &str {
        &self.run_id
    }

    pub fn n_ranks(&self) -> usize {
        self.ranks.len()
    }

    pub fn timeout(&self) -> Duration {
        self.timeout
    }

    pub fn n_cells(&self, rank: usize) -> usize {
        self.ranks[rank].n_cells
    }

    /// Receives every rank's mesh and sends the run information. `startup`: how long the solver
    /// may take to appear; `watchdog` is polled meanwhile (e.g. "has the child exited?").
    pub fn handshake(
        &mut self,
        info: &RunInfo,
        startup: Duration,
        watchdog: &mut dyn FnMut() -> Result<(), String>,
    ) -> Result<Vec<RankCells>, TransportError> {
        let n_ranks = self.ranks.len();
        // Rank 0 first, alone: if the solver runs another number of ranks, say so now rather
        // than after waiting the start-up limit for a rank that will never come.
        let mut hellos = Vec::with_capacity(n_ranks);
        for range in [0..1, 1..n_ranks] {
            let mut chans: Vec<Chan> = self.ranks[range]
                .iter_mut()
                .map(|r| Chan {
                    ports: &r.ports,
                    peer: &mut r.peer,
                })
                .collect();
            if chans.is_empty() {
                continue;
            }
            hellos.extend(wait::receive_all(
                &self.node,
                &mut chans,
                "waiting for the solver's handshake",
                self.timeout,
                Some(startup),
                watchdog,
            )?);
            let h = hellos[0].payload();
            if h.len() > msg::W_ARG && Kind::of(h) == Some(Kind::Hello) && h[msg::W_VERSION] == self.version as f64 {
                let theirs = h[msg::W_ARG] as usize;
                if theirs != n_ranks {
                    return Err(TransportError::Protocol(format!(
                        "the solver runs {theirs} rank(s); cfddem expects {n_ranks} (is the solver started with -np {n_ranks}?)"
                    )));
                }
            }
        }
        let mut cells = Vec::with_capacity(n_ranks);
        for (r, hello) in hellos.iter().enumerate() {
            let h = hello.payload();
            let label = self.ranks[r].peer.label.clone();
            if h.len() < HEADER_WORDS || Kind::of(h) != Some(Kind::Hello) {
                return Err(TransportError::Protocol(format!(
                    "{label} sent something other than its handshake"
                )));
            }
            if h[msg::W_VERSION] != self.version as f64 {
                let theirs = msg::version_of(h);
                self.reject(r)?;
                return Err(TransportError::Protocol(format!(
                    "{label} speaks cfddem protocol version {theirs}, this cfddem speaks version {}: build the bridge (libcfddem_bridge.so) and cfddem from the same sources",
                    self.version
                )));
            }
            let n = h[msg::W_CELLS] as usize;
            let (their_rank, their_ranks) = (h[msg::W_RANK] as usize, h[msg::W_ARG] as usize);
            if their_rank != r || their_ranks != n_ranks {
                return Err(TransportError::Protocol(format!(
                    "{label} says it is rank {their_rank} of {their_ranks}; cfddem expects rank {r} of {n_ranks} (is the solver started with -np {n_ranks}?)"
                )));
            }
            if h.len() != HEADER_WORDS + msg::HELLO_PER_CELL * n {
                return Err(TransportError::Protocol(format!(
                    "{label}'s handshake holds {} doubles, {} expected for {n} cells",
                    h.len(),
                    HEADER_WORDS + msg::HELLO_PER_CELL * n
                )));
            }
            let f = &h[HEADER_WORDS..];
            cells.push(RankCells {
                pid: h[msg::W_ARG + 1] as u32,
                centres: f[..3 * n].to_vec(),
                volumes: f[3 * n..4 * n].to_vec(),
                bounds: f[4 * n..10 * n].to_vec(),
            });
            self.ranks[r].n_cells = n;
        }
        drop(hellos);
        for r in 0..n_ranks {
            let n = self.ranks[r].n_cells;
            self.ranks[r].ports.create_publisher(msg::STEP_PER_CELL * n)?;
            let rank = &mut self.ranks[r];
            let ports = &rank.ports;
            wait::until(
                &self.node,
                &mut rank.peer,
                "waiting for the solver to subscribe",
                self.timeout,
                || ports.peer_subscribed(),
            )?;
            let mut s = rank.ports.loan(HEADER_WORDS)?;
            msg::write_common(s.payload_mut(), Kind::Welcome, self.version, r, n);
            msg::write_run_info(s.payload_mut(), info);
            rank.ports.send(s, &rank.peer.label)?;
        }
        self.handshaken = true;
        Ok(cells)
    }

    /// Tells a rank of another version so, and gives it a moment to read it before this side's
    /// channels close.
    fn reject(&mut self, r: usize) -> Result<(), TransportError> {
        let rank = &mut self.ranks[r];
        rank.ports.create_publisher(0)?;
        let ports = &rank.ports;
        let _ = wait::until(
            &self.node,
            &mut rank.peer,
            "rejecting the handshake",
            self.timeout,
            || ports.peer_subscribed(),
        );
        let mut s = rank.ports.loan(HEADER_WORDS)?;
        msg::write_common(s.payload_mut(), Kind::Reject, self.version, r, 0);
        let _ = rank.ports.send(s, &rank.peer.label);
        let t0 = Instant::now();
        while t0.elapsed() < Duration::from_secs(2)
            && peer_states(&self.node, &[rank.peer.node.as_str()])[0] == PeerState::Alive
        {
            std::thread::sleep(Duration::from_millis(10));
        }
        Ok(())
    }

    /// Loans (once per step) rank `rank`'s step message and gives its fields to fill in place.
    /// Every element must be written: the memory holds whatever an earlier message left.
    pub fn step_fields(&mut self, rank: usize) -> Result<StepFieldsMut<'_>, TransportError> {
        if !self.handshaken {
            return Err(TransportError::Protocol("step before the handshake".into()));
        }
        let r = &mut self.ranks[rank];
        let n = r.n_cells;
        if r.out.is_none() {
            r.out = Some(r.ports.loan(HEADER_WORDS + msg::STEP_PER_CELL * n)?);
        }
        let f = &mut r.out.as_mut().expect("loaned").payload_mut()[HEADER_WORDS..];
        let (void_fraction, rest) = f.split_at_mut(n);
        let (force_density, rest) = rest.split_at_mut(3 * n);
        let (implicit_coefficient, particle_velocity) = rest.split_at_mut(n);
        Ok(StepFieldsMut {
            void_fraction,
            force_density,
            implicit_coefficient,
            particle_velocity,
        })
    }

    /// Sends the step (INIT or ADVANCE) whose fields were filled through `step_fields` on every
    /// rank; then `wait_replies`.
    pub fn send_step(&mut self, command: Command, time: f64, dt: f64) -> Result<(), TransportError> {
        if command == Command::Stop {
            return Err(TransportError::Invalid("use stop() to end the run".into()));
        }
        let step = if command == Command::Init { 0 } else { self.step + 1 };
        for r in 0..self.ranks.len() {
            if self.ranks[r].out.is_none() {
                return Err(TransportError::Protocol(format!(
                    "the step fields of rank {r} were not written before sending"
                )));
            }
        }
        for (i, r) in self.ranks.iter_mut().enumerate() {
            r.reply = None;
            let mut s = r.out.take().expect("checked");
            let p = s.payload_mut();
            msg::write_common(p, Kind::Step, self.version, i, r.n_cells);
            msg::write_step(
                p,
                &StepHeader {
                    command,
                    step,
                    time,
                    dt,
                    n_cells: r.n_cells,
                },
            );
            r.ports.send(s, &r.peer.label)?;
        }
        self.step = step;
        Ok(())
    }

    /// Waits for every rank's reply to the step just sent.
    pub fn wait_replies(&mut self, watchdog: &mut dyn FnMut() -> Result<(), String>) -> Result<(), TransportError> {
        let doing = if self.step == 0 {
            "waiting for the solver's initial fields (INIT)".to_string()
        } else {
            format!("waiting for the solver to advance step {}", self.step)
        };
        let replies = {
            let mut chans: Vec<Chan> = self
                .ranks
                .iter_mut()
                .map(|r| Chan {
                    ports: &r.ports,
                    peer: &mut r.peer,
                })
                .collect();
            wait::receive_all(&self.node, &mut chans, &doing, self.timeout, None, watchdog)?
        };
        for (i, s) in replies.into_iter().enumerate() {
            let r = &mut self.ranks[i];
            let h = s.payload();
            if h.len() < HEADER_WORDS || Kind::of(h) != Some(Kind::Reply) {
                return Err(TransportError::Protocol(format!(
                    "{} sent something other than a reply",
                    r.peer.label
                )));
            }
            let (step, _) = msg::read_report(h);
            if step != self.step {
                return Err(TransportError::Protocol(format!(
                    "{} replied to step {step}, cfddem sent step {}",
                    r.peer.label, self.step
                )));
            }
            if h.len() != HEADER_WORDS + msg::REPLY_PER_CELL * r.n_cells {
                return Err(TransportError::Protocol(format!(
                    "{}'s reply holds {} doubles, {} expected",
                    r.peer.label,
                    h.len(),
                    HEADER_WORDS + msg::REPLY_PER_CELL * r.n_cells
                )));
            }
            r.reply = Some(s);
        }
        Ok(())
    }

    /// Sends a step and waits for the replies (no watchdog).
    pub fn exchange(&mut self, command: Command, time: f64, dt: f64) -> Result<(), TransportError> {
        self.send_step(command, time, dt)?;
        self.wait_replies(&mut no_watch)
    }

    /// Rank `rank`'s reply to the last step, in place; valid until the next `send_step`.
    pub fn reply(&self, rank: usize) -> Option<ReplyView<'_>> {
        let r = &self.ranks[rank];
        let s = r.reply.as_ref()?;
        let h = s.payload();
        let n = r.n_cells;
        let f = &h[HEADER_WORDS..];
        Some(ReplyView {
            report: msg::read_report(h).1,
            velocity: &f[..3 * n],
            pressure_gradient: &f[3 * n..6 * n],
            viscous_stress_divergence: &f[6 * n..9 * n],
            pressure: &f[9 * n..10 * n],
        })
    }

    /// Sends STOP to every rank and waits up to `linger` for them to close their channels (so
    /// that the message is read before this side's memory goes away).
    pub fn stop(&mut self, linger: Duration) -> Result<(), TransportError> {
        if !self.handshaken {
            return Ok(());
        }
        self.handshaken = false;
        let mut first_err = None;
        for (i, r) in self.ranks.iter_mut().enumerate() {
            r.reply = None;
            r.out = None;
            let sent = r.ports.loan(HEADER_WORDS).and_then(|mut s| {
                let p = s.payload_mut();
                msg::write_common(p, Kind::Step, self.version, i, r.n_cells);
                msg::write_step(
                    p,
                    &StepHeader {
                        command: Command::Stop,
                        step: self.step + 1,
                        time: 0.0,
                        dt: 0.0,
                        n_cells: r.n_cells,
                    },
                );
                r.ports.send(s, &r.peer.label)
            });
            if let Err(e) = sent {
                first_err.get_or_insert(e);
            }
        }
        let t0 = Instant::now();
        let names: Vec<String> = self.ranks.iter().map(|r| r.peer.node.clone()).collect();
        let names: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
        while t0.elapsed() < linger && peer_states(&self.node, &names).contains(&PeerState::Alive) {
            std::thread::sleep(Duration::from_millis(10));
        }
        first_err.map_or(Ok(()), Err)
    }
}

impl DemEndpoint {
    /// Removes the shared-memory resources of peers that died (e.g. after killing the solver).
    pub fn cleanup_dead_peers(&self) {
        super::liveness::cleanup_dead_nodes(&self.node);
    }
}

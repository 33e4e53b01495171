//! The one way this transport waits: for a message on each of several channels, with timed
//! waits on the listeners (woken by data or by the peer's heartbeat), never spinning. On every
//! quiet slice it checks that each awaited peer is alive, so a killed peer is reported within a
//! fraction of a second and a silent one (stopped, hung) after the timeout. The DEM waits on all
//! ranks at once: a rank blocked in MPI on a stopped neighbour still heartbeats, but the
//! neighbour does not.

use super::error::TransportError;
use super::liveness::{peer_states, PeerState};
use super::ports::{InSample, Ports, Svc};
use iceoryx2::port::listener::ListenerWaitError;
use iceoryx2::prelude::*;
use std::time::{Duration, Instant};

/// How long one listener wait lasts before the liveness checks.
pub(crate) const SLICE: Duration = Duration::from_millis(200);

/// The other end of a channel.
pub(crate) struct Peer {
    /// For messages: "solver rank 1", "cfddem".
    pub label: String,
    /// Its iceoryx2 node name.
    pub node: String,
    /// Its node has been seen alive (before that, the start-up limit applies).
    pub seen: bool,
}

pub(crate) struct Chan<'a> {
    pub ports: &'a Ports,
    pub peer: &'a mut Peer,
}

/// Waits until every channel has a message; returns them in channel order.
/// `startup`: how long a peer that has never been seen may take to appear (default: `timeout`).
/// `watchdog` runs with the liveness checks; an `Err` stops the wait (e.g. the child exited).
pub(crate) fn receive_all(
    node: &Node<Svc>,
    chans: &mut [Chan<'_>],
    doing: &str,
    timeout: Duration,
    startup: Option<Duration>,
    watchdog: &mut dyn FnMut() -> Result<(), String>,
) -> Result<Vec<InSample>, TransportError> {
    let startup = startup.unwrap_or(timeout);
    let start = Instant::now();
    let n = chans.len();
    let mut got: Vec<Option<InSample>> = (0..n).map(|_| None).collect();
    let mut heard = vec![start; n];
    // Events latched before this wait (an old heartbeat) say nothing about now.
    for c in chans.iter() {
        let _ = c.ports.listener.try_wait(|_| {});
    }
    let mut last_check = start;
    loop {
        for (i, c) in chans.iter_mut().enumerate() {
            if got[i].is_none() {
                let s = c
                    .ports
                    .subscriber
                    .receive()
                    .map_err(|e| TransportError::ipc(&format!("receiving from {}", c.peer.label), e))?;
                if let Some(s) = s {
                    got[i] = Some(s);
                    c.peer.seen = true;
                }
            }
        }
        let Some(first) = got.iter().position(|g| g.is_none()) else {
            return Ok(got.into_iter().map(|g| g.expect("all received")).collect());
        };
        let mut woke = false;
        match chans[first].ports.listener.timed_wait(|_| woke = true, SLICE) {
            Ok(_) => {}
            // A signal cut the slice short: on Linux a timed wait fails with EINTR after the
            // process was stopped and continued (SIGSTOP/SIGCONT, Ctrl-Z and fg) even with no
            // handler, and the host program may have handlers of its own. Not a failure of the
            // transport: the liveness checks below tell whether the peer is still there (else a
            // resumed cfddem would report "InterruptSignal" instead of its solver's exit;
            // tests/suite/openfoam_faults.rs).
            Err(ListenerWaitError::InterruptSignal) => {}
            Err(e) => return Err(TransportError::ipc("waiting on the listener", e)),
        }
        let now = Instant::now();
        if woke {
            heard[first] = now;
        }
        for i in (first + 1)..n {
            if got[i].is_none() {
                let mut w = false;
                let _ = chans[i].ports.listener.try_wait(|_| w = true);
                if w {
                    heard[i] = now;
                }
            }
        }
        if now - last_check < SLICE && woke {
            continue;
        }
        last_check = now;
        let pending: Vec<usize> = (0..n).filter(|&i| got[i].is_none()).collect();
        let names: Vec<&str> = pending.iter().map(|&i| chans[i].peer.node.as_str()).collect();
        let states = peer_states(node, &names);
        for (&i, state) in pending.iter().zip(states) {
            let p = &mut chans[i].peer;
            match state {
                PeerState::Alive => {
                    if !p.seen {
                        p.seen = true;
                        heard[i] = now;
                    }
                }
                PeerState::Dead => {
                    return Err(TransportError::PeerDead {
                        peer: p.label.clone(),
                        doing: doing.into(),
                    })
                }
                // Its node closed: unless its last message has just arrived, nothing more comes.
                PeerState::Absent if p.seen => {
                    if let Ok(Some(s)) = chans[i].ports.subscriber.receive() {
                        got[i] = Some(s);
                        continue;
                    }
                    return Err(TransportError::PeerGone {
                        peer: p.label.clone(),
                        doing: doing.into(),
                    });
                }
                PeerState::Absent => {
                    if now - start > startup {
                        return Err(TransportError::NotStarted {
                            peer: p.label.clone(),
                            doing: doing.into(),
                            seconds: startup.as_secs_f64(),
                        });
                    }
                }
            }
            if p.seen && now - heard[i] > timeout {
                return Err(TransportError::Timeout {
                    peer: p.label.clone(),
                    doing: doing.into(),
                    seconds: (now - heard[i]).as_secs_f64(),
                });
            }
        }
        watchdog().map_err(TransportError::Aborted)?;
    }
}

/// Waits (sleeping in short steps: this happens once per run) until `ready()`; fails like
/// `receive_all` if the peer dies or does not appear within `limit`.
pub(crate) fn until(
    node: &Node<Svc>,
    peer: &mut Peer,
    doing: &str,
    limit: Duration,
    mut ready: impl FnMut() -> bool,
) -> Result<(), TransportError> {
    let start = Instant::now();
    loop {
        if ready() {
            return Ok(());
        }
        match peer_states(node, &[peer.node.as_str()])[0] {
            PeerState::Dead => {
                return Err(TransportError::PeerDead {
                    peer: peer.label.clone(),
                    doing: doing.into(),
                })
            }
            PeerState::Alive => peer.seen = true,
            PeerState::Absent if peer.seen => {
                return Err(TransportError::PeerGone {
                    peer: peer.label.clone(),
                    doing: doing.into(),
                })
            }
            PeerState::Absent => {}
        }
        if start.elapsed() > limit {
            return Err(TransportError::Timeout {
                peer: peer.label.clone(),
                doing: doing.into(),
                seconds: start.elapsed().as_secs_f64(),
            });
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

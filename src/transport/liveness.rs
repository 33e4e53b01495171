//! Is the peer's process still there? iceoryx2 keeps a monitor per node that outlives a killed
//! process, so `Node::list` tells a dead node (process gone) from a live one, and a node that
//! closed normally is absent.

use super::ports::Svc;
use iceoryx2::node::NodeView;
use iceoryx2::prelude::*;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum PeerState {
    Alive,
    Dead,
    Absent,
}

/// The states of the nodes named `names`, in one pass over the node list. Dead ones are cleaned
/// up right away (their shared memory and their ports in our services), so a crash leaves nothing
/// behind in /dev/shm.
pub(crate) fn peer_states(node: &Node<Svc>, names: &[&str]) -> Vec<PeerState> {
    let mut states = vec![PeerState::Absent; names.len()];
    let mut any_dead = false;
    let _ = Node::<Svc>::list(node.config(), |state| {
        let (name, s) = match &state {
            NodeState::Alive(v) => (
                v.details().as_ref().map(|d| d.name().as_str().to_string()),
                PeerState::Alive,
            ),
            NodeState::Dead(v) => (
                v.details().as_ref().map(|d| d.name().as_str().to_string()),
                PeerState::Dead,
            ),
            _ => (None, PeerState::Absent),
        };
        if let Some(name) = name {
            for (i, n) in names.iter().enumerate() {
                if *n == name {
                    states[i] = s;
                    any_dead |= s == PeerState::Dead;
                }
            }
        }
        CallbackProgression::Continue
    });
    if any_dead {
        node.try_cleanup_dead_nodes();
    }
    states
}

/// What of run `run_id` still exists in iceoryx2: its nodes (any state) and the services of ranks
/// 0..n_ranks. Empty after a clean end; for tests and diagnostics.
pub fn leftovers(run_id: &str, n_ranks: usize) -> Vec<String> {
    super::quiet_logs();
    let config = Config::global_config();
    let prefix = format!("cfddem/{run_id}/");
    let mut found = Vec::new();
    let _ = Node::<Svc>::list(config, |state| {
        let (name, what) = match &state {
            NodeState::Alive(v) => (v.details().as_ref().map(|d| d.name().as_str().to_string()), "alive"),
            NodeState::Dead(v) => (v.details().as_ref().map(|d| d.name().as_str().to_string()), "dead"),
            _ => (None, ""),
        };
        if let Some(n) = name.filter(|n| n.starts_with(&prefix)) {
            found.push(format!("node {n} ({what})"));
        }
        CallbackProgression::Continue
    });
    for r in 0..n_ranks {
        for (what, pattern) in [
            ("to-solver", MessagingPattern::PublishSubscribe),
            ("to-dem", MessagingPattern::PublishSubscribe),
            ("ev-solver", MessagingPattern::Event),
            ("ev-dem", MessagingPattern::Event),
        ] {
            let name = super::names::service(run_id, r, what);
            let Ok(sn) = ServiceName::new(&name) else { continue };
            if <Svc as Service>::does_exist(&sn, config, pattern).unwrap_or(false) {
                found.push(format!("service {name}"));
            }
        }
    }
    found
}

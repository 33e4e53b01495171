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
    let states = listed_states(node.config(), names);
    if states.contains(&PeerState::Dead) {
        cleanup_dead_nodes(node);
    }
    states
}

/// The state of the node `name`, for a side that has no node of its own yet (nothing is cleaned).
pub(crate) fn state_before_open(name: &str) -> PeerState {
    super::quiet_logs();
    listed_states(Config::global_config(), &[name])[0]
}

fn listed_states(config: &Config, names: &[&str]) -> Vec<PeerState> {
    let mut states = vec![PeerState::Absent; names.len()];
    let _ = Node::<Svc>::list(config, |state| {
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
                }
            }
        }
        CallbackProgression::Continue
    });
    states
}

/// Removes the resources of every dead node (process gone), including those iceoryx2 0.10 cannot
/// remove by itself.
///
/// iceoryx2 writes a node's details and its port and service tags (files in
/// /tmp/iceoryx2/nodes/<node id>/) with mode 0600 and makes them read-only when complete; its
/// listing skips files still in mode 0600, as being created. A process killed inside that window
/// (the file is fsynced, so it can take milliseconds: killing cfddem as it creates its publisher
/// at the handshake can fall into it) leaves a file no cleanup ever sees: the
/// node's folder never empties, the node stays dead forever and its folder and monitor files are
/// left behind. Such a file names nothing: a port's tag is created before anything else of the
/// port, a service's tag before the node joins or creates the service, the details before any
/// port or service. So for nodes iceoryx2 reports dead, unfinished files are removed and the
/// cleanup is run again.
pub(crate) fn cleanup_dead_nodes(node: &Node<Svc>) {
    use std::os::unix::fs::PermissionsExt;
    if node.try_cleanup_dead_nodes().failed_cleanups == 0 {
        return;
    }
    let mut dead = Vec::new();
    let _ = Node::<Svc>::list(node.config(), |state| {
        if let NodeState::Dead(v) = &state {
            dead.push(v.id().value());
        }
        CallbackProgression::Continue
    });
    let nodes_dir = std::path::PathBuf::from(node.config().global.node_dir().to_string());
    let mut removed = false;
    for id in dead {
        let Ok(entries) = std::fs::read_dir(nodes_dir.join(id.to_string())) else {
            continue;
        };
        for e in entries.filter_map(|e| e.ok()) {
            let unfinished = e
                .metadata()
                .is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o777 == 0o600);
            if unfinished {
                removed |= std::fs::remove_file(e.path()).is_ok();
            }
        }
    }
    if removed {
        node.try_cleanup_dead_nodes();
    }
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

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

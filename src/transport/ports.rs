//! The iceoryx2 ports of one side of one rank's channel: a publisher and a notifier towards the
//! peer, a subscriber and a listener from it. Both sides open the services with the same
//! settings (open_or_create), so whichever starts first creates them.

use super::error::TransportError;
use super::message::HEADER_WORDS;
use super::names;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use iceoryx2::sample::Sample;
use iceoryx2::sample_mut::SampleMut;
use iceoryx2::service::port_factory::{event, publish_subscribe};

/// Thread-safe ports: the fluid solver trait is `Send`, and the heartbeat notifier lives on its
/// own thread.
pub(crate) type Svc = ipc_threadsafe::Service;
pub(crate) type DataService = publish_subscribe::PortFactory<Svc, [f64], ()>;
pub(crate) type InSample = Sample<Svc, [f64], ()>;
pub(crate) type OutSample = SampleMut<Svc, [f64], ()>;

pub(crate) const EVENT_DATA: usize = 1;
pub(crate) const EVENT_HEARTBEAT: usize = 2;
pub(crate) const EVENT_PEER_DEAD: usize = 3;

/// Which way a side sends.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum Side {
    Dem,
    Solver,
}

pub(crate) fn node(name: &str) -> Result<Node<Svc>, TransportError> {
    super::quiet_logs();
    let name = NodeName::new(name).map_err(|e| TransportError::ipc("node name", e))?;
    NodeBuilder::new()
        .name(&name)
        // The host program (cfddem, OpenFOAM) owns SIGINT/SIGTERM, not iceoryx2.
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<Svc>()
        .map_err(|e| TransportError::ipc("creating the iceoryx2 node", e))
}

fn service_name(s: &str) -> Result<ServiceName, TransportError> {
    ServiceName::new(s).map_err(|e| TransportError::ipc("service name", e))
}

fn data_service(node: &Node<Svc>, name: &str) -> Result<DataService, TransportError> {
    node.service_builder(&service_name(name)?)
        .publish_subscribe::<[f64]>()
        // Coupling data must never be dropped silently: a full buffer is an error, not overwritten.
        .enable_safe_overflow(false)
        // Lockstep: at most two messages in flight (WELCOME then INIT); small counts keep each
        // publisher's segment (max slice × chunks) small.
        .subscriber_max_buffer_size(2)
        .subscriber_max_borrowed_samples(2)
        .history_size(0)
        .max_publishers(1)
        .max_subscribers(1)
        .max_nodes(3)
        .open_or_create()
        .map_err(|e| TransportError::ipc(&format!("opening service {name}"), e))
}

fn event_service(node: &Node<Svc>, name: &str) -> Result<event::PortFactory<Svc>, TransportError> {
    node.service_builder(&service_name(name)?)
        .event()
        // The data notifier and the heartbeat thread's notifier.
        .max_notifiers(2)
        .max_listeners(1)
        .max_nodes(3)
        .event_id_max_value(4)
        // Wakes the listener when a dead peer's notifier is cleaned up.
        .notifier_dead_event(EventId::new(EVENT_PEER_DEAD))
        .open_or_create()
        .map_err(|e| TransportError::ipc(&format!("opening event service {name}"), e))
}

pub(crate) struct Ports {
    pub out_service: DataService,
    /// Created once the message size is known (from the mesh at the handshake).
    pub publisher: Option<Publisher<Svc, [f64], ()>>,
    pub subscriber: Subscriber<Svc, [f64], ()>,
    pub notifier: Notifier<Svc>,
    pub listener: Listener<Svc>,
    out_event: event::PortFactory<Svc>,
    _in_service: DataService,
    _in_event: event::PortFactory<Svc>,
}

impl Ports {
    pub(crate) fn open(node: &Node<Svc>, run: &str, rank: usize, side: Side) -> Result<Self, TransportError> {
        let (out, inn, out_ev, in_ev) = match side {
            Side::Dem => ("to-solver", "to-dem", "ev-solver", "ev-dem"),
            Side::Solver => ("to-dem", "to-solver", "ev-dem", "ev-solver"),
        };
        let out_service = data_service(node, &names::service(run, rank, out))?;
        let in_service = data_service(node, &names::service(run, rank, inn))?;
        let out_event = event_service(node, &names::service(run, rank, out_ev))?;
        let in_event = event_service(node, &names::service(run, rank, in_ev))?;
        let subscriber = in_service
            .subscriber_builder()
            .create()
            .map_err(|e| TransportError::ipc("creating the subscriber", e))?;
        let notifier = out_event
            .notifier_builder()
            .default_event_id(EventId::new(EVENT_DATA))
            .create()
            .map_err(|e| TransportError::ipc("creating the notifier", e))?;
        let listener = in_event
            .listener_builder()
            .create()
            .map_err(|e| TransportError::ipc("creating the listener", e))?;
        Ok(Ports {
            out_service,
            publisher: None,
            subscriber,
            notifier,
            listener,
            out_event,
            _in_service: in_service,
            _in_event: in_event,
        })
    }

    /// A second notifier on the outgoing event service, for the heartbeat thread.
    pub(crate) fn heartbeat_notifier(&self) -> Result<Notifier<Svc>, TransportError> {
        self.out_event
            .notifier_builder()
            .default_event_id(EventId::new(EVENT_HEARTBEAT))
            .create()
            .map_err(|e| TransportError::ipc("creating the heartbeat notifier", e))
    }

    /// The publisher for messages of up to `max_fields` doubles after the header; one loan at a
    /// time (lockstep).
    pub(crate) fn create_publisher(&mut self, max_fields: usize) -> Result<(), TransportError> {
        let p = self
            .out_service
            .publisher_builder()
            .initial_max_slice_len(HEADER_WORDS + max_fields)
            .max_loaned_samples(1)
            // With safe overflow off a full buffer cannot be overwritten; in lockstep it is never
            // full, and if it were, the send reports 0 receivers instead of blocking forever.
            .backpressure_strategy(BackpressureStrategy::DiscardData)
            .create()
            .map_err(|e| TransportError::ipc("creating the publisher", e))?;
        self.publisher = Some(p);
        Ok(())
    }

    pub(crate) fn peer_subscribed(&self) -> bool {
        self.out_service.dynamic_config().number_of_subscribers() > 0
    }

    /// A loan of `len` doubles, header included. Shared memory always holds initialised bytes
    /// (zero pages from the kernel or an earlier sample) and every bit pattern is a valid f64, so
    /// the caller may treat it as initialised; it overwrites every word it sends.
    pub(crate) fn loan(&self, len: usize) -> Result<OutSample, TransportError> {
        let p = self
            .publisher
            .as_ref()
            .ok_or_else(|| TransportError::Protocol("send before the handshake".into()))?;
        let s = p
            .loan_slice_uninit(len)
            .map_err(|e| TransportError::ipc(&format!("loaning {len} doubles of shared memory"), e))?;
        // SAFETY: see above; f64 has no invalid bit patterns and the memory is mapped and owned
        // by this loan.
        Ok(unsafe { s.assume_init() })
    }

    /// Sends and wakes the peer. `to` names the peer for the error.
    pub(crate) fn send(&self, s: OutSample, to: &str) -> Result<(), TransportError> {
        let delivered = s
            .send()
            .map_err(|e| TransportError::ipc(&format!("sending to {to}"), e))?;
        if delivered == 0 {
            return Err(TransportError::PeerGone {
                peer: to.to_string(),
                doing: "receiving a message (no subscriber took it)".into(),
            });
        }
        self.notifier
            .notify()
            .map_err(|e| TransportError::ipc(&format!("notifying {to}"), e))?;
        Ok(())
    }
}

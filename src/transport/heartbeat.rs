//! "I am alive" to the peer every HEARTBEAT_PERIOD from a thread of its own, so that a long
//! computation (a slow pressure solve, many DEM sub-steps) is not taken for a hang, while a
//! stopped (SIGSTOP) or killed process falls silent.

use super::ports::Svc;
use iceoryx2::port::notifier::Notifier;
use std::sync::mpsc;
use std::thread::JoinHandle;
use std::time::Duration;

pub(crate) struct Heartbeat {
    stop: Option<mpsc::Sender<()>>,
    thread: Option<JoinHandle<()>>,
}

impl Heartbeat {
    pub(crate) fn start(notifiers: Vec<Notifier<Svc>>, period: Duration) -> std::io::Result<Self> {
        let (tx, rx) = mpsc::channel::<()>();
        let thread = std::thread::Builder::new()
            .name("cfddem-heartbeat".into())
            .spawn(move || loop {
                for n in &notifiers {
                    // A peer that is not listening yet (or any more) is not our concern here:
                    // the waits on both sides judge liveness.
                    let _ = n.notify();
                }
                // Sleeps the period, or ends at once when the endpoint drops the sender.
                match rx.recv_timeout(period) {
                    Err(mpsc::RecvTimeoutError::Timeout) => continue,
                    _ => break,
                }
            })?;
        Ok(Heartbeat {
            stop: Some(tx),
            thread: Some(thread),
        })
    }
}

impl Drop for Heartbeat {
    fn drop(&mut self) {
        self.stop.take();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

//! Asking runs to stop between steps, from another thread or a signal handler.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

/// A cancellation handle shared by the runs that should stop together: cloning it shares the
/// request. A run polls it between internal steps and, once it is set, stops there and keeps what
/// it computed ([`super::Stop::Interrupted`]).
///
/// The request carries a reason, the number of the signal that asked (any positive number for a
/// request that did not come from a signal).
#[derive(Debug, Clone, Default)]
pub struct Cancel(Arc<AtomicUsize>);

impl Cancel {
    /// A handle that nothing has asked to stop yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// Ask every run holding this handle to stop, for `signal` (positive; 0 is taken as 1).
    pub fn cancel(&self, signal: i32) {
        self.0.store(signal.max(1) as usize, Ordering::Relaxed);
    }

    /// The signal the runs were asked to stop by, if they were.
    pub fn requested(&self) -> Option<i32> {
        match self.0.load(Ordering::Relaxed) {
            0 => None,
            signal => Some(signal as i32),
        }
    }

    /// The shared cell, for a signal handler that stores the signal's number into it
    /// (`signal_hook::flag::register_usize`).
    pub fn cell(&self) -> Arc<AtomicUsize> {
        Arc::clone(&self.0)
    }
}

/// "SIGINT", "SIGTERM", or "signal N".
pub fn signal_name(signal: i32) -> String {
    match signal {
        signal_hook::consts::SIGINT => "SIGINT".into(),
        signal_hook::consts::SIGTERM => "SIGTERM".into(),
        _ => format!("signal {signal}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_request_is_seen_by_every_clone() {
        let cancel = Cancel::new();
        let run = cancel.clone();
        assert_eq!(run.requested(), None);
        cancel.cancel(15);
        assert_eq!(run.requested(), Some(15));
        let other = Cancel::new();
        other.cancel(0);
        assert_eq!(other.requested(), Some(1), "a request without a signal is still a request");
        assert_eq!(signal_name(2), "SIGINT");
        assert_eq!(signal_name(15), "SIGTERM");
        assert_eq!(signal_name(9), "signal 9");
    }
}

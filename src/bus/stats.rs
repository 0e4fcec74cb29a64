//! The counters every transport keeps, and the link state, readable at any time as a plain
//! snapshot (`BusCounters`) by any thread without locking.
//!
//! It owns counting only: it must not decide what is counted when; the transports do.

use std::sync::atomic::{AtomicU64, AtomicU8, Ordering};

use super::error::BusError;

/// What the transport currently believes about its link.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum LinkState {
    /// Open and usable.
    #[default]
    Up,
    /// Interface down or gone; the supervisor retries it every second.
    Down,
    /// The controller reported bus-off and has not reported a restart.
    BusOff,
}

/// A snapshot of a transport's counters (monotonic since open) and its link state.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BusCounters {
    /// Frames handed to the bus.
    pub sent: u64,
    /// Frames that could not be sent, for any reason (the sum of the causes below and other
    /// I/O errors).
    pub send_failed: u64,
    /// ... of which because the interface was down or gone.
    pub send_failed_down: u64,
    /// ... of which because the controller was bus-off.
    pub send_failed_bus_off: u64,
    /// ... of which because the transmit queue was full (ENOBUFS).
    pub send_failed_queue_full: u64,
    /// Data frames received and queued for the reader.
    pub received: u64,
    /// Received frames dropped because the reader's queue was full.
    pub rx_dropped: u64,
    /// Frames the kernel dropped because the socket's receive buffer was full (SocketCAN only,
    /// from `SO_MEMINFO`; always 0 on the virtual bus, whose drops are all in `rx_dropped`).
    pub kernel_rx_dropped: u64,
    /// Error frames received (all classes).
    pub error_frames: u64,
    /// Error frames that reported bus-off.
    pub bus_off_events: u64,
    /// Attempts to reopen a lost interface.
    pub reopen_attempts: u64,
    /// Successful reopenings after a loss.
    pub reconnects: u64,
    /// The link state at the time of the snapshot.
    pub link: LinkState,
}

/// The live counters behind [`BusCounters`]; shared between a transport's halves.
#[derive(Debug, Default)]
pub(crate) struct Stats {
    sent: AtomicU64,
    send_failed: AtomicU64,
    send_failed_down: AtomicU64,
    send_failed_bus_off: AtomicU64,
    send_failed_queue_full: AtomicU64,
    received: AtomicU64,
    rx_dropped: AtomicU64,
    error_frames: AtomicU64,
    bus_off_events: AtomicU64,
    reopen_attempts: AtomicU64,
    reconnects: AtomicU64,
    link: AtomicU8,
}

fn bump(c: &AtomicU64) {
    c.fetch_add(1, Ordering::Relaxed);
}

impl Stats {
    pub(crate) fn sent(&self) {
        bump(&self.sent);
    }

    /// Counts a failed send under its cause.
    pub(crate) fn send_failed(&self, err: &BusError) {
        bump(&self.send_failed);
        match err {
            BusError::InterfaceDown | BusError::InterfaceGone => bump(&self.send_failed_down),
            BusError::BusOff => bump(&self.send_failed_bus_off),
            BusError::TxQueueFull => bump(&self.send_failed_queue_full),
            _ => {}
        }
    }

    pub(crate) fn received(&self) {
        bump(&self.received);
    }

    pub(crate) fn rx_dropped(&self) {
        bump(&self.rx_dropped);
    }

    pub(crate) fn error_frame(&self) {
        bump(&self.error_frames);
    }

    pub(crate) fn bus_off(&self) {
        bump(&self.bus_off_events);
    }

    pub(crate) fn reopen_attempt(&self) {
        bump(&self.reopen_attempts);
    }

    pub(crate) fn reconnect(&self) {
        bump(&self.reconnects);
    }

    pub(crate) fn set_link(&self, state: LinkState) {
        let code = match state {
            LinkState::Up => 0,
            LinkState::Down => 1,
            LinkState::BusOff => 2,
        };
        self.link.store(code, Ordering::Release);
    }

    pub(crate) fn link(&self) -> LinkState {
        match self.link.load(Ordering::Acquire) {
            0 => LinkState::Up,
            1 => LinkState::Down,
            _ => LinkState::BusOff,
        }
    }

    pub(crate) fn snapshot(&self) -> BusCounters {
        let get = |c: &AtomicU64| c.load(Ordering::Relaxed);
        BusCounters {
            sent: get(&self.sent),
            send_failed: get(&self.send_failed),
            send_failed_down: get(&self.send_failed_down),
            send_failed_bus_off: get(&self.send_failed_bus_off),
            send_failed_queue_full: get(&self.send_failed_queue_full),
            received: get(&self.received),
            rx_dropped: get(&self.rx_dropped),
            kernel_rx_dropped: 0,
            error_frames: get(&self.error_frames),
            bus_off_events: get(&self.bus_off_events),
            reopen_attempts: get(&self.reopen_attempts),
            reconnects: get(&self.reconnects),
            link: self.link(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn failures_are_counted_by_cause() {
        let s = Stats::default();
        s.sent();
        s.send_failed(&BusError::InterfaceDown);
        s.send_failed(&BusError::InterfaceGone);
        s.send_failed(&BusError::BusOff);
        s.send_failed(&BusError::TxQueueFull);
        s.send_failed(&BusError::FdNotEnabled);
        s.set_link(LinkState::BusOff);
        let c = s.snapshot();
        assert_eq!(c.sent, 1);
        assert_eq!(c.send_failed, 5);
        assert_eq!(c.send_failed_down, 2);
        assert_eq!(c.send_failed_bus_off, 1);
        assert_eq!(c.send_failed_queue_full, 1);
        assert_eq!(c.link, LinkState::BusOff);
        s.set_link(LinkState::Down);
        assert_eq!(s.link(), LinkState::Down);
    }
}

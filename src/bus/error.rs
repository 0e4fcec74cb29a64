//! The typed errors of the transports: what a send, a receive or an open can fail with.
//!
//! It owns the mapping from operating-system errors (errno) to these kinds, so that callers
//! decide by kind (count and carry on, or give up) and never parse messages. It must not
//! count anything: counting is `stats.rs`'s job.

use std::io;

/// A transport failure.
#[derive(Debug, thiserror::Error)]
pub enum BusError {
    /// The kernel has no SocketCAN (`socket(AF_CAN)` failed with EAFNOSUPPORT, errno 97).
    #[error(
        "no SocketCAN in this kernel (socket(AF_CAN) failed with errno 97, EAFNOSUPPORT); \
         run on a kernel with CAN, or inside scripts/vcan-vm.sh"
    )]
    Unsupported,
    /// No network interface has this name (at open).
    #[error("no CAN interface named {0:?} (create it with `ip link add dev {0} type vcan`)")]
    NoSuchInterface(String),
    /// The interface exists but is administratively down (ENETDOWN).
    #[error("CAN interface is down")]
    InterfaceDown,
    /// The interface has disappeared (ENODEV, ENXIO).
    #[error("CAN interface is gone")]
    InterfaceGone,
    /// The controller reported bus-off in an error frame and has not restarted since.
    #[error("CAN controller is bus-off")]
    BusOff,
    /// The transmit queue is full (ENOBUFS, or EAGAIN from the socket's send buffer); the frame
    /// was dropped, not queued.
    #[error("CAN transmit queue full (ENOBUFS): frame dropped")]
    TxQueueFull,
    /// A CAN FD frame was sent on a transport opened for classic CAN only.
    #[error("CAN FD frame on a classic CAN transport (open it with fd enabled)")]
    FdNotEnabled,
    /// The transport has been shut down.
    #[error("CAN transport is closed")]
    Closed,
    /// The transport needs a tokio runtime and none is running.
    #[error("the SocketCAN transport must be opened inside a tokio runtime")]
    NoRuntime,
    /// Any other operating-system error.
    #[error("CAN I/O error: {0}")]
    Io(io::Error),
}

impl BusError {
    /// Classifies an operating-system error.
    pub fn from_io(err: io::Error) -> Self {
        match err.raw_os_error() {
            Some(libc::EAFNOSUPPORT) => BusError::Unsupported,
            Some(libc::ENETDOWN) => BusError::InterfaceDown,
            Some(libc::ENODEV) | Some(libc::ENXIO) => BusError::InterfaceGone,
            Some(libc::ENOBUFS) => BusError::TxQueueFull,
            _ if err.kind() == io::ErrorKind::WouldBlock => BusError::TxQueueFull,
            _ => BusError::Io(err),
        }
    }

    /// Whether this error means the link is lost, so the interface must be re-checked and
    /// possibly reopened.
    pub fn is_link_lost(&self) -> bool {
        matches!(self, BusError::InterfaceDown | BusError::InterfaceGone)
    }
}

impl From<io::Error> for BusError {
    fn from(err: io::Error) -> Self {
        BusError::from_io(err)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errno_maps_to_kind() {
        let of = |e| BusError::from_io(io::Error::from_raw_os_error(e));
        assert!(matches!(of(libc::EAFNOSUPPORT), BusError::Unsupported));
        assert!(matches!(of(libc::ENETDOWN), BusError::InterfaceDown));
        assert!(matches!(of(libc::ENODEV), BusError::InterfaceGone));
        assert!(matches!(of(libc::ENOBUFS), BusError::TxQueueFull));
        assert!(matches!(of(libc::EAGAIN), BusError::TxQueueFull));
        assert!(matches!(of(libc::EINVAL), BusError::Io(_)));
        assert!(of(libc::ENETDOWN).is_link_lost());
        assert!(!of(libc::ENOBUFS).is_link_lost());
    }

    #[test]
    fn unsupported_message_names_the_errno_and_the_way_out() {
        let msg = BusError::Unsupported.to_string();
        assert!(
            msg.contains("errno 97") && msg.contains("vcan-vm.sh"),
            "{msg}"
        );
    }
}

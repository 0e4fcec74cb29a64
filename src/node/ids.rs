//! Conversions between the bus's and the codec's CAN identifiers.
//!
//! Owns the one mapping between `bus::CanId` (a transport type, always in range) and
//! `codec::CanId` (a DBC type). Each layer keeps its own type so that neither depends on the
//! other; only this glue knows both. It must not hold any other logic.

use crate::bus;
use crate::codec;

/// The codec's identifier for a frame's identifier.
pub fn to_codec(id: bus::CanId) -> codec::CanId {
    if id.is_extended() {
        codec::CanId::extended(id.raw())
    } else {
        codec::CanId::standard(id.raw())
    }
}

/// The bus's identifier for a DBC message identifier; `None` when out of range.
pub fn to_bus(id: codec::CanId) -> Option<bus::CanId> {
    if id.extended {
        bus::CanId::extended(id.id).ok()
    } else {
        u16::try_from(id.id)
            .ok()
            .and_then(|raw| bus::CanId::standard(raw).ok())
    }
}

/// A frame for `data` under the message's identifier (classic or FD by the message).
pub fn frame(msg: &codec::Message, data: &[u8]) -> Option<bus::Frame> {
    let id = to_bus(msg.id)?;
    if msg.is_fd {
        bus::Frame::fd(id, data, true).ok()
    } else {
        bus::Frame::classic(id, data).ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identifiers_round_trip() {
        for id in [
            codec::CanId::standard(0x7FF),
            codec::CanId::extended(0x1234_5678),
        ] {
            assert_eq!(to_codec(to_bus(id).unwrap()), id);
        }
        assert!(to_bus(codec::CanId::standard(0x800)).is_none());
    }
}

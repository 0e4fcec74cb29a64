//! The CAN frame as the rest of hillsim sees it: an identifier (standard 11-bit or extended
//! 29-bit), a kind (classic data, classic remote, or CAN FD with its flags) and up to 64 data
//! bytes held in a fixed array, so that building, copying and queueing a frame never allocates.
//!
//! It owns the frame's validity rules (identifier range, classic length at most 8, FD lengths
//! 0..=8, 12, 16, 20, 24, 32, 48, 64) and its text form, which is the compact one of can-utils
//! (`cansend` arguments, `candump -l` log lines): `123#DEADBEEF`, `12345678#00`, `123#R`,
//! `123##1DEADBEEF` (FD, flags nibble: 1 = BRS, 2 = ESI).
//!
//! It must not know any transport: conversion to kernel structures lives in `socketcan.rs`.
//! Error frames are not `Frame`s; the transports count them and report bus-off through their
//! counters.

use std::fmt;
use std::str::FromStr;

use crate::codec::CanId;

/// Largest payload of a CAN FD frame.
pub const MAX_FD_LEN: usize = 64;
/// Largest payload of a classic CAN frame.
pub const MAX_CLASSIC_LEN: usize = 8;

const MAX_STANDARD_ID: u32 = 0x7FF;
const MAX_EXTENDED_ID: u32 = 0x1FFF_FFFF;

/// Why a frame or identifier could not be built or parsed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[allow(missing_docs)] // each variant's doc names and explains its fields
pub enum FrameError {
    /// A standard identifier above 0x7FF or an extended one above 0x1FFFFFFF.
    #[error("CAN identifier 0x{id:X} out of range for a {} identifier (max 0x{max:X})",
        if *.extended { "29-bit extended" } else { "11-bit standard" })]
    IdOutOfRange { id: u32, extended: bool, max: u32 },
    /// Too many data bytes for the frame kind.
    #[error("{len} data bytes do not fit a {kind} frame (max {max})")]
    TooLong {
        len: usize,
        max: usize,
        kind: &'static str,
    },
    /// A CAN FD payload length that no DLC encodes.
    #[error("{0} bytes is not a CAN FD length (0..=8, 12, 16, 20, 24, 32, 48 or 64)")]
    InvalidFdLength(usize),
    /// Text that is not a can-utils compact frame.
    #[error("cannot parse CAN frame {text:?}: {reason}")]
    Parse { text: String, reason: &'static str },
}

/// The identifier `id` if it is in range for its kind (standard 0..=0x7FF, extended
/// 0..=0x1FFFFFFF). Every frame's identifier passed this check: the type is the codec's
/// [`CanId`], the one identifier type of hillsim; the range is the bus's rule.
pub const fn check_id(id: CanId) -> Result<CanId, FrameError> {
    let max = if id.extended {
        MAX_EXTENDED_ID
    } else {
        MAX_STANDARD_ID
    };
    if id.id > max {
        return Err(FrameError::IdOutOfRange {
            id: id.id,
            extended: id.extended,
            max,
        });
    }
    Ok(id)
}

/// What sort of frame this is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[allow(missing_docs)] // each variant's doc names and explains its fields
pub enum FrameKind {
    /// Classic CAN data frame, 0..=8 bytes.
    Classic,
    /// Classic CAN remote frame (RTR): no data, only a requested length.
    Remote,
    /// CAN FD frame. `brs`: bit-rate switch for the data phase; `esi`: the sender was
    /// error-passive (set by the controller on reception).
    Fd { brs: bool, esi: bool },
}

/// One CAN frame, classic or FD. `Copy`, fixed size, never allocates.
///
/// Bytes beyond `len()` are always zero, so `==` compares frames as the bus sees them.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct Frame {
    id: CanId,
    kind: FrameKind,
    len: u8,
    data: [u8; MAX_FD_LEN],
}

/// Whether `len` bytes is a length that a CAN FD DLC encodes.
pub const fn is_fd_len(len: usize) -> bool {
    matches!(len, 0..=8 | 12 | 16 | 20 | 24 | 32 | 48 | 64)
}

impl Frame {
    /// A classic data frame of at most 8 bytes.
    pub fn classic(id: CanId, data: &[u8]) -> Result<Self, FrameError> {
        if data.len() > MAX_CLASSIC_LEN {
            return Err(FrameError::TooLong {
                len: data.len(),
                max: MAX_CLASSIC_LEN,
                kind: "classic CAN",
            });
        }
        Ok(Self::with_payload(check_id(id)?, FrameKind::Classic, data))
    }

    /// A data frame: CAN FD (with bit-rate switch) when `fd`, classic otherwise. This is how a
    /// DBC message's frame is built from its identifier, its FD flag and its encoded bytes.
    pub fn new(id: CanId, data: &[u8], fd: bool) -> Result<Self, FrameError> {
        if fd {
            Self::fd(id, data, true)
        } else {
            Self::classic(id, data)
        }
    }

    /// A classic remote (RTR) frame requesting `len` (0..=8) bytes.
    pub fn remote(id: CanId, len: u8) -> Result<Self, FrameError> {
        if len as usize > MAX_CLASSIC_LEN {
            return Err(FrameError::TooLong {
                len: len as usize,
                max: MAX_CLASSIC_LEN,
                kind: "remote",
            });
        }
        let mut frame = Self::with_payload(check_id(id)?, FrameKind::Remote, &[]);
        frame.len = len;
        Ok(frame)
    }

    /// A CAN FD frame; `data.len()` must be a CAN FD length (see [`is_fd_len`]): padding is
    /// the codec's decision, not the transport's.
    pub fn fd(id: CanId, data: &[u8], brs: bool) -> Result<Self, FrameError> {
        Self::fd_with_flags(id, data, brs, false)
    }

    /// A CAN FD frame with both flags given (ESI is normally set only by a controller).
    pub fn fd_with_flags(id: CanId, data: &[u8], brs: bool, esi: bool) -> Result<Self, FrameError> {
        if data.len() > MAX_FD_LEN {
            return Err(FrameError::TooLong {
                len: data.len(),
                max: MAX_FD_LEN,
                kind: "CAN FD",
            });
        }
        if !is_fd_len(data.len()) {
            return Err(FrameError::InvalidFdLength(data.len()));
        }
        Ok(Self::with_payload(
            check_id(id)?,
            FrameKind::Fd { brs, esi },
            data,
        ))
    }

    fn with_payload(id: CanId, kind: FrameKind, payload: &[u8]) -> Self {
        let mut data = [0u8; MAX_FD_LEN];
        data[..payload.len()].copy_from_slice(payload);
        Self {
            id,
            kind,
            len: payload.len() as u8,
            data,
        }
    }

    /// The identifier.
    pub fn id(&self) -> CanId {
        self.id
    }

    /// Classic, remote or FD.
    pub fn kind(&self) -> FrameKind {
        self.kind
    }

    /// Whether this is a CAN FD frame.
    pub fn is_fd(&self) -> bool {
        matches!(self.kind, FrameKind::Fd { .. })
    }

    /// Whether this is a classic remote (RTR) frame.
    pub fn is_remote(&self) -> bool {
        self.kind == FrameKind::Remote
    }

    /// The payload length in bytes; for a remote frame the requested length (its DLC).
    pub fn len(&self) -> usize {
        self.len as usize
    }

    /// Whether the frame carries no data bytes (a remote frame always carries none).
    pub fn is_empty(&self) -> bool {
        self.data().is_empty()
    }

    /// The data bytes (empty for a remote frame).
    pub fn data(&self) -> &[u8] {
        if self.is_remote() {
            &[]
        } else {
            &self.data[..self.len as usize]
        }
    }
}

impl fmt::Debug for Frame {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Frame({self})")
    }
}

impl fmt::Display for Frame {
    /// The can-utils compact form, as `candump -l` writes it and `cansend` reads it.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.id)?;
        match self.kind {
            FrameKind::Classic => f.write_str("#")?,
            FrameKind::Remote => {
                f.write_str("#R")?;
                if self.len > 0 {
                    write!(f, "{}", self.len)?;
                }
                return Ok(());
            }
            FrameKind::Fd { brs, esi } => {
                let flags = u8::from(brs) | (u8::from(esi) << 1);
                write!(f, "##{flags:X}")?;
            }
        }
        for byte in self.data() {
            write!(f, "{byte:02X}")?;
        }
        Ok(())
    }
}

impl FromStr for Frame {
    type Err = FrameError;

    /// Parses the can-utils compact form (`cansend` syntax, also accepting `.` between bytes).
    /// Error frames (an 8-digit identifier with bit 0x20000000) are refused.
    fn from_str(text: &str) -> Result<Self, Self::Err> {
        let fail = |reason| FrameError::Parse {
            text: text.to_owned(),
            reason,
        };
        let (id_text, rest) = text.split_once('#').ok_or_else(|| fail("no '#'"))?;
        let id_value =
            u32::from_str_radix(id_text, 16).map_err(|_| fail("identifier is not hex"))?;
        let id = match id_text.len() {
            3 => check_id(CanId::standard(id_value))?,
            8 => {
                if id_value & 0x2000_0000 != 0 {
                    return Err(fail("error frames are not data frames"));
                }
                check_id(CanId::extended(id_value))?
            }
            _ => {
                return Err(fail(
                    "identifier must have 3 (standard) or 8 (extended) hex digits",
                ))
            }
        };
        if let Some(remote) = rest.strip_prefix('R') {
            let len = match remote {
                "" => 0,
                digit => digit.parse::<u8>().map_err(|_| fail("bad remote length"))?,
            };
            return Frame::remote(id, len);
        }
        let (fd_flags, hex) = match rest.strip_prefix('#') {
            Some(fd) => {
                let mut chars = fd.chars();
                let flags = chars
                    .next()
                    .and_then(|c| c.to_digit(16))
                    .ok_or_else(|| fail("FD frame needs a flags digit after '##'"))?;
                (Some(flags as u8), chars.as_str())
            }
            None => (None, rest),
        };
        let mut buf = [0u8; MAX_FD_LEN];
        let mut len = 0;
        let mut nibbles = hex
            .bytes()
            .filter(|&b| b != b'.')
            .map(|b| (b as char).to_digit(16));
        while let Some(high) = nibbles.next() {
            let low = nibbles
                .next()
                .ok_or_else(|| fail("odd number of hex digits"))?;
            let (Some(high), Some(low)) = (high, low) else {
                return Err(fail("data is not hex"));
            };
            if len == MAX_FD_LEN {
                return Err(fail("more than 64 data bytes"));
            }
            buf[len] = (high * 16 + low) as u8;
            len += 1;
        }
        match fd_flags {
            Some(flags) => Frame::fd_with_flags(id, &buf[..len], flags & 1 != 0, flags & 2 != 0),
            None => Frame::classic(id, &buf[..len]),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sid(id: u32) -> CanId {
        CanId::standard(id)
    }

    #[test]
    fn identifiers_are_range_checked() {
        assert!(check_id(sid(0x7FF)).is_ok());
        assert!(matches!(
            check_id(sid(0x800)),
            Err(FrameError::IdOutOfRange { id: 0x800, .. })
        ));
        assert!(matches!(
            Frame::classic(sid(0x800), &[]),
            Err(FrameError::IdOutOfRange { id: 0x800, .. })
        ));
        assert!(check_id(CanId::extended(0x1FFF_FFFF)).is_ok());
        assert!(check_id(CanId::extended(0x2000_0000)).is_err());
        assert!(Frame::fd(CanId::extended(0x2000_0000), &[], false).is_err());
        assert!(Frame::remote(CanId::extended(0x2000_0000), 0).is_err());
        let low_ext = CanId::extended(0x123);
        assert!(low_ext.extended);
        assert_ne!(low_ext, sid(0x123));
    }

    #[test]
    fn lengths_are_checked_per_kind() {
        assert!(Frame::classic(sid(1), &[0; 8]).is_ok());
        assert!(matches!(
            Frame::classic(sid(1), &[0; 9]),
            Err(FrameError::TooLong { len: 9, max: 8, .. })
        ));
        assert!(Frame::fd(sid(1), &[0; 12], true).is_ok());
        assert_eq!(
            Frame::fd(sid(1), &[0; 13], true),
            Err(FrameError::InvalidFdLength(13))
        );
        assert!(Frame::fd(sid(1), &[0; 65], true).is_err());
        assert!(Frame::remote(sid(1), 9).is_err());
    }

    #[test]
    fn remote_frame_has_length_but_no_data() {
        let f = Frame::remote(sid(0x321), 4).unwrap();
        assert_eq!(f.len(), 4);
        assert!(f.data().is_empty());
        assert!(f.is_remote());
    }

    #[test]
    fn text_form_matches_can_utils() {
        let cases = [
            (
                Frame::classic(sid(0x123), &[0xDE, 0xAD, 0xBE, 0xEF]).unwrap(),
                "123#DEADBEEF",
            ),
            (
                Frame::classic(CanId::extended(0x1ABC), &[0]).unwrap(),
                "00001ABC#00",
            ),
            (Frame::classic(sid(0x7FF), &[]).unwrap(), "7FF#"),
            (Frame::remote(sid(0x10), 0).unwrap(), "010#R"),
            (Frame::remote(sid(0x10), 3).unwrap(), "010#R3"),
            (Frame::fd(sid(0x123), &[1, 2], true).unwrap(), "123##10102"),
            (
                Frame::fd_with_flags(sid(0x5), &[], false, true).unwrap(),
                "005##2",
            ),
        ];
        for (frame, text) in cases {
            assert_eq!(frame.to_string(), text);
            assert_eq!(text.parse::<Frame>().unwrap(), frame, "{text}");
        }
    }

    #[test]
    fn parse_accepts_dots_and_refuses_garbage() {
        let f: Frame = "123#11.22.33".parse().unwrap();
        assert_eq!(f.data(), &[0x11, 0x22, 0x33]);
        for bad in [
            "",
            "123",
            "12#00",
            "XYZ#00",
            "123#0",
            "123#GG",
            "20000040#0000000000000000",
            "123##",
        ] {
            assert!(bad.parse::<Frame>().is_err(), "{bad:?} parsed");
        }
        assert!("800#00".parse::<Frame>().is_err());
        assert!("123#000102030405060708".parse::<Frame>().is_err());
    }

    #[test]
    fn full_fd_frame_round_trips() {
        let data: Vec<u8> = (0..64).collect();
        let f = Frame::fd(CanId::extended(0x18FF_0001), &data, false).unwrap();
        assert_eq!(f.data(), &data[..]);
        assert_eq!(f.to_string().parse::<Frame>().unwrap(), f);
    }
}

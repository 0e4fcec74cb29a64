//! The loaded message set: messages, signals, value tables and multiplexing, by index.
//!
//! Owns the data types of a loaded DBC file and the look-ups by ID and by name (for set-up,
//! never per frame). It must not parse text (that is `load`) nor touch frame bytes (that is
//! `frame`, over each signal's compiled `layout`).

use std::fmt;

pub use super::layout::ByteOrder;
use super::layout::Layout;
use super::plan::WordStep;
use super::warnings::LoadWarning;

/// A CAN identifier: 11-bit standard or 29-bit extended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct CanId {
    /// The identifier without any flag bit.
    pub id: u32,
    /// True for a 29-bit identifier.
    pub extended: bool,
}

impl CanId {
    /// A standard 11-bit identifier.
    pub fn standard(id: u32) -> CanId {
        CanId {
            id,
            extended: false,
        }
    }

    /// An extended 29-bit identifier.
    pub fn extended(id: u32) -> CanId {
        CanId { id, extended: true }
    }

    /// Key for sorted look-ups: extended IDs sort after all standard ones.
    pub(crate) fn key(self) -> u32 {
        self.id | (u32::from(self.extended) << 31)
    }
}

impl fmt::Display for CanId {
    /// As `cansend` writes it: 3 hex digits for standard IDs, 8 for extended ones.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.extended {
            write!(f, "{:08X}", self.id)
        } else {
            write!(f, "{:03X}", self.id)
        }
    }
}

/// How a signal's raw bits are read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ValueKind {
    /// Unsigned integer.
    Unsigned,
    /// Two's-complement signed integer.
    Signed,
    /// IEEE 754 single (`SIG_VALTYPE_ ... : 1`), 32 bits.
    Float32,
    /// IEEE 754 double (`SIG_VALTYPE_ ... : 2`), 64 bits.
    Float64,
}

/// A signal's place in a message's multiplexer tree.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Multiplexing {
    /// This signal selects other signals (`M`, or `mNM`).
    pub is_multiplexer: bool,
    /// The multiplexer this signal depends on, with the inclusive ranges of its values for
    /// which this signal is present. `None` for a signal that is always present.
    pub parent: Option<(usize, Vec<(u64, u64)>)>,
    /// For a multiplexer: every value it may take (its children's values and its value-table
    /// entries); any other value makes the frame undecodable, as in cantools.
    pub known_values: Vec<(u64, u64)>,
}

impl Multiplexing {
    /// Value ranges as "1, 3-5" (for messages).
    pub fn format_ranges(ranges: &[(u64, u64)]) -> String {
        ranges
            .iter()
            .map(|(a, b)| {
                if a == b {
                    a.to_string()
                } else {
                    format!("{a}-{b}")
                }
            })
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// One signal of a message, with its compiled layout.
#[derive(Debug, Clone, PartialEq)]
pub struct Signal {
    /// Name (the `SystemSignalLongSymbol` attribute when present, as cantools does).
    pub name: String,
    /// DBC start bit (LSB for Intel, MSB for Motorola, sawtooth numbering).
    pub start_bit: u32,
    /// Size in bits, 1 to 64.
    pub size: u32,
    /// Intel or Motorola.
    pub byte_order: ByteOrder,
    /// Integer signedness or float format.
    pub kind: ValueKind,
    /// Physical = raw * factor + offset.
    pub factor: f64,
    /// Physical = raw * factor + offset.
    pub offset: f64,
    /// Minimum physical value; `None` when the file gives `[0|0]` (no range), as cantools.
    pub min: Option<f64>,
    /// Maximum physical value; `None` when the file gives `[0|0]`.
    pub max: Option<f64>,
    /// Unit string as written in the file.
    pub unit: String,
    /// Receiving nodes.
    pub receivers: Vec<String>,
    /// Value table (`VAL_`), sorted by raw value.
    pub choices: Vec<(i64, String)>,
    /// `GenSigStartValue` (raw), from the signal or the attribute default.
    pub start_value: Option<f64>,
    /// Multiplexer role.
    pub mux: Multiplexing,
    pub(crate) layout: Layout,
}

impl Signal {
    /// First byte and one past the last byte this signal occupies.
    pub fn byte_range(&self) -> (usize, usize) {
        (self.layout.first_byte, self.layout.end_byte)
    }

    /// Name of a raw value in the value table, if any.
    pub fn choice(&self, raw: i64) -> Option<&str> {
        self.choices
            .binary_search_by_key(&raw, |(v, _)| *v)
            .ok()
            .map(|i| self.choices[i].1.as_str())
    }

    /// Raw value of a value-table name, if any.
    pub fn choice_value(&self, name: &str) -> Option<i64> {
        self.choices
            .iter()
            .find(|(_, n)| n == name)
            .map(|(v, _)| *v)
    }

    /// Smallest and largest raw integer the bits can hold (for floats: `None`).
    pub fn raw_range(&self) -> Option<(i128, i128)> {
        match self.kind {
            ValueKind::Unsigned => Some((0, (1i128 << self.size) - 1)),
            ValueKind::Signed => {
                Some((-(1i128 << (self.size - 1)), (1i128 << (self.size - 1)) - 1))
            }
            ValueKind::Float32 | ValueKind::Float64 => None,
        }
    }
}

/// One message, with its signals in file order.
#[derive(Debug, Clone, PartialEq)]
pub struct Message {
    /// Name (the `SystemMessageLongSymbol` attribute when present).
    pub name: String,
    /// Identifier.
    pub id: CanId,
    /// Length in bytes, 0 to 64.
    pub length: usize,
    /// CAN FD frame (`VFrameFormat` says FD, or longer than 8 bytes).
    pub is_fd: bool,
    /// Sending nodes (`BO_` transmitter and `BO_TX_BU_`).
    pub senders: Vec<String>,
    /// Receiving nodes (the union of its signals' receivers).
    pub receivers: Vec<String>,
    /// `GenMsgCycleTime` in ms (attribute or its default), if defined and non-zero.
    pub cycle_time_ms: Option<u64>,
    /// `GenMsgSendType` (attribute or its default), as its enum name.
    pub send_type: Option<String>,
    /// Signals in file order.
    pub signals: Vec<Signal>,
    /// True when any signal is multiplexed.
    pub(crate) has_mux: bool,
    /// Every signal lies in the first 8 bytes and none past the length: the word fast path.
    pub(crate) word_only: bool,
    /// The compiled steps of the word fast path, one per signal (empty unless `word_only`).
    pub(crate) steps: Vec<WordStep>,
}

impl Message {
    /// Index of a signal by name (set-up only).
    pub fn signal_index(&self, name: &str) -> Option<usize> {
        self.signals.iter().position(|s| s.name == name)
    }

    /// A signal by name (set-up only).
    pub fn signal(&self, name: &str) -> Option<&Signal> {
        self.signals.iter().find(|s| s.name == name)
    }

    /// True when any signal is multiplexed.
    pub fn is_multiplexed(&self) -> bool {
        self.has_mux
    }
}

/// A loaded DBC file.
#[derive(Debug, Clone, PartialEq)]
pub struct Database {
    /// Where it was loaded from (for messages).
    pub source: String,
    /// Nodes (`BU_`).
    pub nodes: Vec<String>,
    /// Messages in file order.
    pub messages: Vec<Message>,
    /// Dubious content found at load.
    pub warnings: Vec<LoadWarning>,
    /// (ID key, message index), sorted by key.
    pub(crate) by_id: Vec<(u32, usize)>,
}

impl Database {
    /// Index of the message with this identifier (binary search, no allocation).
    #[inline]
    pub fn message_index(&self, id: CanId) -> Option<usize> {
        self.by_id
            .binary_search_by_key(&id.key(), |(k, _)| *k)
            .ok()
            .map(|i| self.by_id[i].1)
    }

    /// The message with this identifier.
    pub fn message_by_id(&self, id: CanId) -> Option<&Message> {
        self.message_index(id).map(|i| &self.messages[i])
    }

    /// Index of a message by name (set-up only).
    pub fn message_index_by_name(&self, name: &str) -> Option<usize> {
        self.messages.iter().position(|m| m.name == name)
    }

    /// A message by name (set-up only).
    pub fn message_by_name(&self, name: &str) -> Option<&Message> {
        self.messages.iter().find(|m| m.name == name)
    }
}

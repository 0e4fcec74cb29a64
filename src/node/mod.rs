//! The plant on a CAN bus: supervision of received frames, input timeouts and their policy,
//! the bench's commands, published values, the plant's transmissions, the candump log, the
//! real-time node and the one session that assembles a real-time run, and the virtual-time
//! (lock-step) runner, which ticks and transmits as the real-time node does.
//!
//! Owns the glue between the physics (`crate::plant`), the codec (`crate::codec`) and the
//! transports (`crate::bus`). It must not hold physics, bit-level codec logic or socket code:
//! each of those stays in its own module, and this one only wires them together.

pub mod bench;
pub mod candump;
pub mod core;
mod error;
pub mod faults;
pub mod inputs;
pub mod lockstep;
pub mod outputs;
pub mod realtime;
pub mod session;
pub mod telemetry;
pub mod timeouts;
pub mod transmit;

pub use error::{BenchError, NodeError};

//! The plant on a CAN bus: supervision of received frames, input timeouts and their policy,
//! the bench's commands, published values, schedules, the candump log, and the virtual-time
//! (lock-step) runner.
//!
//! Owns the glue between the physics (`crate::plant`), the codec (`crate::codec`) and the
//! transports (`crate::bus`). It must not hold physics, bit-level codec logic or socket code:
//! each of those stays in its own module, and this one only wires them together.

pub mod bench;
pub mod candump;
pub mod core;
pub mod faults;
pub mod inputs;
pub mod lockstep;
pub mod outputs;
pub mod realtime;
pub mod session;
pub mod telemetry;
pub mod timeouts;
pub mod transmit;

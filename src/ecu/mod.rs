//! Electronic control units that talk to the plant only through CAN frames: the scripted
//! engine (a torque table) and the brake ECU running a law of SPEC section 10a.
//!
//! Owns the ECUs' own view of the bus: which messages they read and send, their 10 ms
//! schedules and rolling counters. It must not touch the plant: everything an ECU knows it
//! decoded from a frame, and everything it does is a frame it sends. Used by `hillsim demo`,
//! by virtual-time runs and by `hillsim ecu`.

pub(crate) mod brake;
pub(crate) mod engine;
pub(crate) mod signals;
pub(crate) mod task;

pub use brake::BrakeEcu;
pub use engine::EngineEcu;
pub use signals::MissingSignal;

use crate::bus::{Frame, TimestampedFrame};

use crate::time::MonoTime;

/// A node on the bus that reacts to frames and sends its own on a schedule.
pub trait EcuNode {
    /// Its name (for logs).
    fn name(&self) -> &str;
    /// Takes a frame seen on the bus.
    fn on_frame(&mut self, frame: &TimestampedFrame);
    /// Called often (every plant tick in virtual time); sends what is due at `now`.
    fn poll(&mut self, now: MonoTime, send: &mut dyn FnMut(Frame));
}
pub use signals::MessageIo;
pub use task::run_ecu;

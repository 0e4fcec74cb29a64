//! The plant on a CAN bus: supervision of received frames, input timeouts and their policy,
//! the bench's commands, published values, the plant's transmissions, the candump log, the
//! real-time node and the one session that assembles a real-time run, and the virtual-time
//! (lock-step) runner, which ticks and transmits as the real-time node does.
//!
//! Owns the glue between the physics (`crate::plant`), the codec (`crate::codec`) and the
//! transports (`crate::bus`). It must not hold physics, bit-level codec logic or socket code:
//! each of those stays in its own module, and this one only wires them together.

pub(crate) mod bench;
pub(crate) mod candump;
pub(crate) mod core;
mod error;
pub(crate) mod faults;
pub(crate) mod inputs;
pub(crate) mod lockstep;
pub(crate) mod outputs;
pub(crate) mod realtime;
pub(crate) mod session;
pub(crate) mod stop;
pub(crate) mod telemetry;
pub(crate) mod timeouts;
pub(crate) mod transmit;

pub use bench::Bench;
pub use candump::{CandumpLog, LogHandle, WallClock};
pub use core::{OutputSnapshot, PlantCore};
pub use error::{BenchError, NodeError};
pub use faults::{FaultInjector, SplitMix64};
pub use inputs::MessageRxCounts;
pub use inputs::{BenchCommand, LatestInputs, RxOutcome, RxSupervisor};
pub use lockstep::{run_lockstep, LockstepConfig, LockstepReport, NoFaults};
pub use realtime::NodeConfig;
pub use session::{io_runtime, Session};
pub use stop::{interrupted, seconds, stop_signal};
pub use telemetry::{telemetry_json, telemetry_text};
pub use timeouts::TimeoutState;
pub use timeouts::{InputTimeouts, TimeoutPolicy, DEFAULT_TIMEOUT_CYCLES};
pub use transmit::TransmitMode;

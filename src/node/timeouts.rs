//! Input timeouts and what the plant is fed when an input falls silent (`--timeout-cycles`,
//! `--timeout-policy`).
//!
//! Owns the timeout of each input (by default three cycle times of the message that carries
//! it) and the policy applied on timeout: `hold-last` keeps the last value (the default);
//! `safe` drops the engine torque to zero. A silent brake input keeps its last pressure under
//! both policies: releasing a brake because its ECU went quiet would roll the vehicle back,
//! which no policy called safe may do. It must not decode frames.

use clap::ValueEnum;

use crate::time::MonoTime;
use serde::Serialize;

use crate::codec::{Database, ResolvedBinding};
use crate::plant::{Drive, Inputs};
use crate::ports::Port;

use super::inputs::LatestInputs;

/// Default timeout, in cycle times of the input's message.
pub const DEFAULT_TIMEOUT_CYCLES: f64 = 3.0;
/// Cycle time assumed for an input message whose DBC gives none [ms].
pub const FALLBACK_CYCLE_MS: u64 = 10;

/// What the plant gets from an input that timed out.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum TimeoutPolicy {
    /// Keep the last value received.
    #[default]
    HoldLast,
    /// Zero engine torque (the brake keeps its last pressure).
    Safe,
}

/// Which inputs are timed out now.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct TimeoutState {
    /// No engine-torque frame within its timeout.
    pub torque: bool,
    /// No brake-pressure frame within its timeout.
    pub brake: bool,
}

/// The timeouts of the two inputs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InputTimeouts {
    torque_ns: u64,
    brake_ns: u64,
    start: MonoTime,
}

impl InputTimeouts {
    /// Timeouts of `cycles` cycle times of the messages carrying the torque and the brake
    /// pressure, counted from `start` until the first frame arrives.
    pub fn new(db: &Database, binding: &ResolvedBinding, cycles: f64, start: MonoTime) -> Self {
        let of = |port: Port| {
            let cycle_ms = binding
                .handle(port)
                .and_then(|h| db.messages[h.message].cycle_time_ms)
                .unwrap_or(FALLBACK_CYCLE_MS);
            (cycles * cycle_ms as f64 * 1e6) as u64
        };
        InputTimeouts {
            torque_ns: of(Port::EngineTorque),
            brake_ns: of(Port::BrakePressure),
            start,
        }
    }

    /// The timeouts [s].
    pub fn seconds(&self) -> (f64, f64) {
        (self.torque_ns as f64 * 1e-9, self.brake_ns as f64 * 1e-9)
    }

    /// Which inputs are silent at `now`.
    pub fn state(&self, latest: &LatestInputs, now: MonoTime) -> TimeoutState {
        let silent = |last: Option<MonoTime>, limit: u64| {
            let since = last.unwrap_or(self.start);
            now.as_nanos().saturating_sub(since.as_nanos()) > limit
        };
        TimeoutState {
            torque: silent(latest.torque_at, self.torque_ns),
            brake: silent(latest.brake_at, self.brake_ns),
        }
    }
}

/// The plant's inputs for the latest values, the timeout state and the policy.
pub fn plant_inputs(
    latest: &LatestInputs,
    timeouts: TimeoutState,
    policy: TimeoutPolicy,
) -> Inputs {
    let torque = match (policy, timeouts.torque) {
        (TimeoutPolicy::Safe, true) => 0.0,
        _ => latest.engine_torque,
    };
    Inputs {
        drive: Drive::Transmission(torque),
        brake_pressure_bar: latest.brake_pressure,
    }
}

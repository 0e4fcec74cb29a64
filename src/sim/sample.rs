//! The one per-step sample of a run: the plant's outputs, the brake pressure it applied, and
//! its input-timeout flags.
//!
//! Owns [`Sample`], what every run hands on per step (offline rows, virtual-time ticks, the
//! snapshots of a real-time node) to the trace, the plot, the summary and the verdicts. It
//! must not compute anything from it: `super::figures` and `super::analysis` do.

use crate::plant::Outputs;

/// One sample of the plant, as a run saw it after a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Outputs after the step.
    pub out: Outputs,
    /// Brake pressure the plant applied over the step [bar]: the law's command or the table
    /// offline, the received (possibly faulted) value on the bus.
    pub pressure_bar: f64,
    /// The plant's engine-torque input timed out (bus runs only; always false offline).
    pub torque_timeout: bool,
    /// The plant's brake-pressure input timed out (bus runs only; always false offline).
    pub brake_timeout: bool,
}

impl Sample {
    /// A sample of a run without a bus (no input can time out).
    pub fn offline(out: Outputs, pressure_bar: f64) -> Sample {
        Sample {
            out,
            pressure_bar,
            torque_timeout: false,
            brake_timeout: false,
        }
    }
}

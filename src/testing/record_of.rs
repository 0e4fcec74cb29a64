//! The parts of a test record that every bus runner (virtual time, a real interface) builds
//! the same way: the run's sample of a published snapshot, and message timings from the
//! arrival times seen on the bus.
//!
//! Owns those conversions, and the ECUs a test scenario's stimulus and built-in law become.
//! It must not run anything.

use crate::testing::error::RunError;
use std::collections::BTreeMap;

use crate::config::{DriveInput, EcuSpec, MessageDirection, Scenario};
use crate::ecu::{BrakeEcu, EngineEcu};
use crate::sim::Sample;
use crate::testing::record::MessageTiming;

use crate::node::bench::Bench;
use crate::node::core::OutputSnapshot;

/// The run's sample of a published snapshot.
pub fn snapshot_sample(s: &OutputSnapshot) -> Sample {
    Sample {
        out: s.outputs,
        pressure_bar: s.brake_pressure_bar,
        torque_timeout: s.timeouts.torque,
        brake_timeout: s.timeouts.brake,
    }
}

/// Arrival times [s] per standard identifier, as a bus monitor collects them.
pub type Arrivals = BTreeMap<u32, Vec<f64>>;

/// Timings of every standard-ID message of the bench's DBC: `tx` for those the plant sends.
pub fn message_timings(bench: &Bench, arrivals: &Arrivals) -> Vec<MessageTiming> {
    let sent: Vec<u32> = bench
        .tx_messages()
        .iter()
        .map(|m| m.bound.message().id.id)
        .collect();
    bench
        .db
        .messages
        .iter()
        .filter(|m| !m.id.extended)
        .map(|m| {
            let direction = if sent.contains(&m.id.id) {
                MessageDirection::Tx
            } else {
                MessageDirection::Rx
            };
            let at = arrivals.get(&m.id.id).map_or(&[][..], |v| v.as_slice());
            MessageTiming::from_arrivals(
                m.name.clone(),
                m.id.id,
                direction,
                m.cycle_time_ms.map(|ms| ms as f64 * 1e-3),
                at,
            )
        })
        .collect()
}

/// The scripted engine of `ts` (its torque table); a `[fuel]` stimulus has no CAN side.
pub fn engine_of(ts: &Scenario, bench: &Bench) -> Result<EngineEcu, RunError> {
    match &ts.drive {
        DriveInput::Torque { kind, table } => {
            EngineEcu::new(&bench.db, table.clone(), *kind, ts.vehicle.clone()).map_err(|source| {
                RunError::Ecu {
                    path: ts.path.clone(),
                    source,
                }
            })
        }
        DriveInput::Fuel { .. } => Err(RunError::FuelOnBus {
            path: ts.path.clone(),
        }),
    }
}

/// The built-in brake ECU of `ts`, if its ECU under test is built in.
pub fn builtin_brake_of(ts: &Scenario, bench: &Bench) -> Result<Option<BrakeEcu>, RunError> {
    match ts.ecu() {
        Some(EcuSpec::Builtin { law, hold_factor }) => {
            BrakeEcu::new(&bench.db, *law, ts.vehicle.clone(), *hold_factor)
                .map(Some)
                .map_err(|source| RunError::Ecu {
                    path: ts.path.clone(),
                    source,
                })
        }
        _ => Ok(None),
    }
}

//! A test scenario run in virtual time (`hillsim test --virtual`): the plant, the scripted
//! engine and the built-in ECU under test lock-step on the in-process bus, with the scenario's
//! faults applied in the plant's bus layer; the result is the [`TestRecord`] the verdicts are
//! computed from.
//!
//! Owns the mapping from a test scenario to the lock-step run and from the run to its record:
//! samples every tick, arrival times of every message on the bus, the faults that fired. It
//! must not judge: `crate::hsa::evaluate` does.

use std::collections::BTreeMap;

use crate::config::Drive;
use crate::ecu::{BrakeEcu, Ecu, EngineEcu};
use crate::hsa::record::{Direction, MessageTiming, RecordSample, TestRecord};
use crate::hsa::scenario::{Ecu as EcuSpec, TestScenario};
use crate::plant::Plant;
use crate::sim::Sample;

use super::bench::Bench;
use super::faults::FaultInjector;
use super::ids;
use super::lockstep::{run_lockstep, LockstepConfig};

/// Runs `ts` in virtual time; every tick's sample also goes to `row` (for a trace file).
pub fn record_virtual(
    ts: &TestScenario,
    mut row: impl FnMut(&Sample),
) -> Result<TestRecord, String> {
    let where_ = ts.path.display();
    let bench = Bench::builtin(ts.vehicle.clone());
    let engine = match &ts.drive {
        Drive::Torque { kind, table } => {
            EngineEcu::new(&bench.db, table.clone(), *kind, ts.vehicle.clone())
                .map_err(|e| format!("{where_}: {e}"))?
        }
        Drive::Fuel { .. } => {
            return Err(format!(
                "{where_}: [fuel] drives the plant's offline engine model, which has no CAN \
                 side; a bus run needs a [torque] table (the engine ECU sends it)"
            ))
        }
    };
    let brake = match &ts.ecu {
        EcuSpec::Builtin { law, hold_factor } => {
            BrakeEcu::new(&bench.db, *law, ts.vehicle.clone(), *hold_factor)
                .map_err(|e| format!("{where_}: {e}"))?
        }
        other => {
            return Err(format!(
                "{where_}: [ecu] kind = \"{}\" is an ECU outside hillsim; in virtual time only \
                 built-in ECUs run: use -i IFACE",
                other.kind_name()
            ))
        }
    };
    let mut injector =
        FaultInjector::new(&bench.db, &ts.faults, ts.seed).map_err(|e| format!("{where_}: {e}"))?;
    let plant = Plant::new(ts.vehicle.clone()).map_err(|e| format!("{where_}: {e}"))?;
    let mut ecus: Vec<Box<dyn Ecu>> = vec![Box::new(engine), Box::new(brake)];
    let cfg = LockstepConfig {
        dt_s: ts.dt_s,
        duration_s: ts.duration_s,
    };
    let mut samples = Vec::with_capacity((ts.duration_s / ts.dt_s) as usize + 1);
    let mut arrivals: BTreeMap<u32, Vec<f64>> = BTreeMap::new();
    run_lockstep(&bench, &mut ecus, cfg, &mut injector, None, |v| {
        let o = &v.snapshot.outputs;
        samples.push(RecordSample {
            t: o.t,
            x: o.x,
            v: o.v,
            accel: o.accel,
            m_k: o.m_k,
            m_fw: o.m_fw,
            brake_pressure_bar: v.snapshot.brake_pressure_bar,
            phase: o.phase,
            rear_mode: o.rear_mode,
            stuck: o.stuck,
            torque_timeout: v.snapshot.timeouts.torque,
            brake_timeout: v.snapshot.timeouts.brake,
        });
        row(&Sample {
            out: *o,
            pressure_bar: v.snapshot.brake_pressure_bar,
        });
        for f in v.frames {
            arrivals
                .entry(ids::to_codec(f.frame.id()).id)
                .or_default()
                .push(f.t.as_nanos() as f64 * 1e-9);
        }
    })
    .map_err(|e| format!("{where_}: {e}"))?;
    let sent: Vec<u32> = bench
        .tx_messages()
        .iter()
        .map(|m| m.bound.message().id.id)
        .collect();
    let messages = bench
        .db
        .messages
        .iter()
        .filter(|m| !m.id.extended)
        .map(|m| {
            let direction = if sent.contains(&m.id.id) {
                Direction::Tx
            } else {
                Direction::Rx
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
        .collect();
    Ok(TestRecord {
        runner: "virtual".to_string(),
        samples,
        messages,
        faults_fired: injector.firings(),
        m_k_roll: plant.m_k_roll(),
        p0_bar: ts.vehicle.p0_bar,
        e_m: plant.e(),
    })
}

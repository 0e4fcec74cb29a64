//! A test scenario run in virtual time (`hillsim test --virtual`): the plant, the scripted
//! engine and the built-in ECU under test lock-step on the in-process bus, with the scenario's
//! faults applied in the plant's bus layer; the result is the [`TestRecord`] the verdicts are
//! computed from.
//!
//! Owns the mapping from a test scenario to the lock-step run and from the run to its record:
//! samples every tick, arrival times of every message on the bus, the faults that fired. It
//! must not judge: `crate::testing::evaluate` does.

use crate::config::Scenario;
use crate::ecu::EcuNode;
use crate::plant::Plant;
use crate::sim::Sample;
use crate::testing::error::{vehicle_error, RunError};
use crate::testing::record::{figures_for, validity_of, StartWait, TestRecord};

use super::record_of::{
    builtin_brake_of, engine_of, message_timings, observe_wait, snapshot_sample, Arrivals,
};
use crate::node::bench::Bench;
use crate::node::faults::FaultInjector;
use crate::node::lockstep::{run_lockstep, LockstepConfig};

/// Runs `ts` in virtual time; every tick's sample also goes to `row` (for a trace file).
pub fn record_virtual(ts: &Scenario, mut row: impl FnMut(&Sample)) -> Result<TestRecord, RunError> {
    let bench = Bench::builtin(ts.vehicle.clone());
    let engine = engine_of(ts, &bench)?;
    let Some(brake) = builtin_brake_of(ts, &bench)? else {
        return Err(RunError::NotBuiltin {
            path: ts.path.clone(),
        });
    };
    let mut injector =
        FaultInjector::new(&bench.db, &ts.faults, ts.seed).map_err(|source| RunError::Fault {
            path: ts.path.clone(),
            source,
        })?;
    let plant = Plant::new(ts.vehicle.clone()).map_err(|source| vehicle_error(ts, source))?;
    let mut ecus: Vec<Box<dyn EcuNode>> = vec![Box::new(engine), Box::new(brake)];
    let cfg = LockstepConfig {
        dt_s: ts.dt_s,
        duration_s: ts.duration_s,
    };
    let mut figures = figures_for(ts, plant.m_k_roll(), ts.vehicle.p0_bar);
    let mut ledger = None;
    let mut arrivals = Arrivals::new();
    let mut start_wait = StartWait::default();
    let mut ticks = 0;
    run_lockstep(&bench, &mut ecus, cfg, &mut injector, None, |v| {
        observe_wait(&mut start_wait, &mut ticks, v.snapshot, ts.dt_s);
        let sample = snapshot_sample(v.snapshot);
        figures.observe(&sample);
        ledger = Some(v.snapshot.ledger);
        row(&sample);
        for f in v.frames {
            arrivals
                .entry(f.frame.id().id)
                .or_default()
                .push(f.t.as_nanos() as f64 * 1e-9);
        }
    })
    .map_err(|source| vehicle_error(ts, source))?;
    let messages = message_timings(&bench, &arrivals);
    Ok(TestRecord {
        runner: "virtual".to_string(),
        validity: validity_of(&figures, ledger.as_ref()),
        figures,
        messages,
        faults_fired: injector.firings(),
        m_k_roll: plant.m_k_roll(),
        p0_bar: ts.vehicle.p0_bar,
        e_m: plant.e(),
        start_wait,
    })
}

//! The offline test runner: a scenario whose brake is a built-in law (or a pressure table) run
//! through the offline simulator (`crate::sim::run_scenario`), no bus.
//!
//! Owns the offline form of a test run (every plant step a sample), the [`TestRecord`] built
//! from its rows, and the [`OfflineRunner`]. It refuses, before running anything, a scenario
//! that needs a bus (faults, an ECU on the bus or spawned, bus-timing assertions) rather than
//! pretend to run it. It must not implement a brake law or the plant.

use super::record::{figures_for, TestRecord};
use super::runner::TestRunner;
use crate::config::Scenario;
use crate::plant::Plant;
use crate::sim::{run_scenario, Sample, SimError};
use crate::testing::error::{OfflineError, RunError};

/// `s` as the offline test runs it: every step recorded; refused when it needs a bus.
pub fn offline_scenario(s: &Scenario) -> Result<Scenario, OfflineError> {
    let needs = s.bus_requirements();
    if !needs.is_empty() {
        return Err(OfflineError::NeedsBus {
            path: s.path.clone(),
            needs,
        });
    }
    Ok(Scenario {
        output_every_s: s.dt_s,
        ..s.clone()
    })
}

/// Runs `s` offline and returns its record (`runner = "offline"`, no messages, no faults);
/// every row also goes to `row` (for a trace file).
pub fn record_offline(
    s: &Scenario,
    mut row: impl FnMut(&Sample),
) -> Result<TestRecord, OfflineError> {
    let scenario = offline_scenario(s)?;
    let vehicle_error = |source| OfflineError::Vehicle {
        path: s.path.clone(),
        source,
    };
    let plant = Plant::new(s.vehicle.clone()).map_err(vehicle_error)?;
    let mut figures = figures_for(s, plant.m_k_roll(), s.vehicle.p0_bar);
    let result = run_scenario(&scenario, |x| {
        figures.observe(x);
        row(x);
    })
    .map_err(|e| match e {
        SimError::Vehicle(source) => vehicle_error(source),
        SimError::NeedsBus(needs) => OfflineError::NeedsBus {
            path: s.path.clone(),
            needs,
        },
    })?;
    Ok(TestRecord {
        runner: "offline".to_string(),
        figures,
        validity: result.summary.validity,
        messages: Vec::new(),
        faults_fired: Vec::new(),
        m_k_roll: plant.m_k_roll(),
        p0_bar: s.vehicle.p0_bar,
        e_m: plant.e(),
        start_wait: Default::default(),
    })
}

/// The offline runner: built-in laws and pressure tables, no bus.
pub struct OfflineRunner;

impl TestRunner for OfflineRunner {
    fn refuses(&self, s: &Scenario) -> Option<String> {
        offline_scenario(s).err().map(|e| e.to_string())
    }

    fn record(&self, s: &Scenario, row: &mut dyn FnMut(&Sample)) -> Result<TestRecord, RunError> {
        Ok(record_offline(s, row)?)
    }
}

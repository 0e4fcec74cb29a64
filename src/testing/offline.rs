//! The offline path: a test scenario with a built-in brake law run through the offline
//! simulator (`crate::sim::run_scenario`), no bus, and the whole `hillsim test` flow over it.
//!
//! Owns the translation of a [`TestScenario`] into an offline `config::Scenario` (every plant
//! step recorded), the [`TestRecord`] built from its rows, and the [`OfflineRunner`] of the
//! batch in `super::batch` ([`run_offline`]). It refuses, before running anything, a
//! scenario that needs a bus (faults, an ECU on the bus or spawned, bus-timing assertions)
//! rather than pretend to run it. It must not implement a brake law or the plant.

use std::path::{Path, PathBuf};

use super::batch::{run_batch, TestRunner};
use super::record::{RecordSample, TestRecord};
use super::scenario::{Ecu, TestScenario};
use crate::config::{BrakeInput, Scenario, CONFIG_EXIT_CODE};
use crate::plant::{ParamError, Plant};
use crate::sim::{run_scenario, Sample};

/// Exit code: every assertion of every scenario passed.
pub const EXIT_PASS: i32 = 0;
/// Exit code: an assertion failed, or a report could not be written.
pub const EXIT_FAIL: i32 = 1;
/// Exit code: a scenario was refused (bad file, or not runnable by this runner).
pub const EXIT_BAD_SCENARIO: i32 = CONFIG_EXIT_CODE;

/// Why the offline path cannot run a scenario.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OfflineError {
    /// The scenario needs a bus runner.
    #[error("{}: needs the bus runner: {}", path.display(), needs.join("; "))]
    NeedsBus { path: PathBuf, needs: Vec<String> },
    /// The vehicle was refused by the plant (cannot happen for a loaded scenario, which is
    /// validated; kept so that a hand-built scenario gets an error, not a panic).
    #[error("{}: {source}", path.display())]
    Vehicle { path: PathBuf, source: ParamError },
}

/// The offline scenario that runs `ts`: same vehicle, stimulus and step, its built-in law as
/// the brake, every step recorded.
pub fn offline_scenario(ts: &TestScenario) -> Result<Scenario, OfflineError> {
    let needs = ts.bus_requirements();
    let Ecu::Builtin { law, hold_factor } = &ts.ecu else {
        return Err(OfflineError::NeedsBus {
            path: ts.path.clone(),
            needs,
        });
    };
    if !needs.is_empty() {
        return Err(OfflineError::NeedsBus {
            path: ts.path.clone(),
            needs,
        });
    }
    Ok(Scenario {
        name: ts.name.clone(),
        description: ts.description.clone(),
        path: ts.path.clone(),
        vehicle_file: ts.vehicle_file.clone(),
        duration_s: ts.duration_s,
        dt_s: ts.dt_s,
        output_every_s: ts.dt_s,
        vehicle: ts.vehicle.clone(),
        drive: ts.drive.clone(),
        brake: BrakeInput::Law {
            law: *law,
            hold_factor: *hold_factor,
        },
    })
}

/// A record sample from an offline row (no bus: the timeout flags are false).
pub fn sample_of(s: &Sample) -> RecordSample {
    RecordSample::from_outputs(&s.out, s.pressure_bar, false, false)
}

/// Runs `ts` offline and returns its record (`runner = "offline"`, no messages, no faults);
/// every row also goes to `row` (for a trace file).
pub fn record_offline(
    ts: &TestScenario,
    mut row: impl FnMut(&Sample),
) -> Result<TestRecord, OfflineError> {
    let scenario = offline_scenario(ts)?;
    let vehicle_error = |source| OfflineError::Vehicle {
        path: ts.path.clone(),
        source,
    };
    let plant = Plant::new(ts.vehicle.clone()).map_err(vehicle_error)?;
    let mut samples = Vec::with_capacity(scenario.step_count() as usize + 1);
    run_scenario(&scenario, |s| {
        samples.push(sample_of(s));
        row(s);
    })
    .map_err(vehicle_error)?;
    Ok(TestRecord {
        runner: "offline".to_string(),
        samples,
        messages: Vec::new(),
        faults_fired: Vec::new(),
        m_k_roll: plant.m_k_roll(),
        p0_bar: ts.vehicle.p0_bar,
        e_m: plant.e(),
    })
}

/// The `hillsim test --offline` batch: [`super::batch::run_batch`] with the offline runner.
pub fn run_offline(
    scenario_paths: &[PathBuf],
    junit: Option<&Path>,
    json: Option<&Path>,
    out_dir: Option<&Path>,
) -> i32 {
    run_batch(scenario_paths, &OfflineRunner, junit, json, out_dir)
}

/// The offline runner: built-in laws, no bus.
pub struct OfflineRunner;

impl TestRunner for OfflineRunner {
    fn refuses(&self, ts: &TestScenario) -> Option<String> {
        offline_scenario(ts).err().map(|e| e.to_string())
    }

    fn record(
        &self,
        ts: &TestScenario,
        row: &mut dyn FnMut(&Sample),
    ) -> Result<TestRecord, String> {
        record_offline(ts, row).map_err(|e| e.to_string())
    }
}

/// The output folder for a scenario name: characters other than letters, digits, `.`, `-`
/// and `_` become `_`, so that a name cannot lead out of the output folder.
pub fn folder_name(name: &str) -> String {
    let clean: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | '_') {
                c
            } else {
                '_'
            }
        })
        .collect();
    if clean.chars().all(|c| c == '.') {
        clean.replace('.', "_")
    } else {
        clean
    }
}

//! The offline path: a test scenario with a built-in brake law run through the offline
//! simulator (`crate::sim::run_scenario`), no bus, and the whole `hillsim test` flow over it.
//!
//! Owns the translation of a [`TestScenario`] into an offline `config::Scenario` (every plant
//! step recorded), the [`TestRecord`] built from its rows, and [`run_offline`], which loads,
//! runs, judges and reports a list of scenarios. It refuses, before running anything, a
//! scenario that needs a bus (faults, an ECU on the bus or spawned, bus-timing assertions)
//! rather than pretend to run it. It must not implement a brake law or the plant.

use std::path::{Path, PathBuf};
use std::time::Instant;

use super::console;
use super::evaluate::{evaluate, ScenarioResult};
use super::json::write_json;
use super::junit::write_junit;
use super::plot::write_plot;
use super::record::{RecordSample, TestRecord};
use super::scenario::{load_test_scenario, Ecu, TestScenario};
use crate::config::{BrakeInput, Scenario, CONFIG_EXIT_CODE};
use crate::plant::{ParamError, Plant};
use crate::report::trace::TraceWriter;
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

/// Loads every scenario, refusing the batch (exit 2) when any is bad or needs a bus, or two
/// share a name, then runs each offline, prints its verdicts, writes
/// `out_dir/<folder_name(name)>/plot.png` and `trace.csv` when
/// `out_dir` is given, and the JUnit and JSON reports when asked. Returns 0 when all pass, 1
/// when any assertion fails (or a report cannot be written), 2 on a refused scenario.
pub fn run_offline(
    scenario_paths: &[PathBuf],
    junit: Option<&Path>,
    json: Option<&Path>,
    out_dir: Option<&Path>,
) -> i32 {
    let mut scenarios = Vec::new();
    let mut refused = false;
    for p in scenario_paths {
        match load_test_scenario(p) {
            Ok(s) => match offline_scenario(&s) {
                Ok(_) => scenarios.push(s),
                Err(e) => {
                    eprintln!("error: {e}");
                    refused = true;
                }
            },
            Err(e) => {
                eprintln!("error: {e}");
                refused = true;
            }
        }
    }
    if scenario_paths.is_empty() {
        eprintln!("error: no test scenario given");
        return EXIT_BAD_SCENARIO;
    }
    for (i, a) in scenarios.iter().enumerate() {
        if let Some(b) = scenarios[..i].iter().find(|b| b.name == a.name) {
            eprintln!(
                "error: {} and {} are both named `{}`: their reports would mix; give one \
                 another `name`",
                b.path.display(),
                a.path.display(),
                a.name
            );
            refused = true;
        }
    }
    if refused {
        eprintln!("error: no scenario was run (a scenario was refused; see above)");
        return EXIT_BAD_SCENARIO;
    }
    let mut results: Vec<ScenarioResult> = Vec::new();
    let mut write_failed = false;
    for s in &scenarios {
        match run_one(s, out_dir) {
            Ok((r, ok)) => {
                write_failed |= !ok;
                print!("{}", console::scenario_text(&r));
                results.push(r);
            }
            Err(e) => {
                eprintln!("error: {e}");
                return EXIT_BAD_SCENARIO;
            }
        }
    }
    println!("{}", console::tally(&results));
    if let Some(path) = junit {
        if let Err(e) = write_junit(path, &results) {
            eprintln!("error: cannot write {}: {e}", path.display());
            write_failed = true;
        }
    }
    if let Some(path) = json {
        if let Err(e) = write_json(path, &results) {
            eprintln!("error: cannot write {}: {e}", path.display());
            write_failed = true;
        }
    }
    if write_failed || results.iter().any(|r| !r.passed) {
        EXIT_FAIL
    } else {
        EXIT_PASS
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

/// Runs one scenario; the flag is false when an output file could not be written (the
/// verdicts stand regardless).
fn run_one(
    s: &TestScenario,
    out_dir: Option<&Path>,
) -> Result<(ScenarioResult, bool), OfflineError> {
    let dir = out_dir.map(|d| d.join(folder_name(&s.name)));
    let mut ok = true;
    let mut trace = None;
    if let Some(d) = &dir {
        match std::fs::create_dir_all(d).and_then(|_| TraceWriter::create(&d.join("trace.csv"))) {
            Ok(t) => trace = Some(t),
            Err(e) => {
                eprintln!("error: cannot write {}: {e}", d.join("trace.csv").display());
                ok = false;
            }
        }
    }
    let mut trace_error = None;
    let started = Instant::now();
    let record = record_offline(s, |row| {
        if let (Some(t), None) = (trace.as_mut(), &trace_error) {
            trace_error = t.row(row).err();
        }
    })?;
    let result = evaluate(s, &record, started.elapsed().as_secs_f64());
    if let (Some(d), Some(t)) = (&dir, trace) {
        if let Some(e) = trace_error.or_else(|| t.finish().err()) {
            eprintln!("error: cannot write {}: {e}", d.join("trace.csv").display());
            ok = false;
        }
    }
    if let Some(d) = &dir {
        if let Err(e) = write_plot(&d.join("plot.png"), s, &record) {
            eprintln!("error: {e}");
            ok = false;
        }
    }
    Ok((result, ok))
}

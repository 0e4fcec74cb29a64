//! A batch of test scenarios, as `hillsim test` runs it with any runner.
//!
//! Owns the batch's rules: every scenario is loaded and checked against the runner before any
//! runs (a bad file, a scenario the runner cannot run, or two scenarios of one name refuse the
//! batch: exit 2); each is run, judged and reported (a line per assertion, and under the output
//! folder a plot with the limits drawn in and a trace); the JUnit and JSON reports at the end;
//! exit 0 when all pass, 1 when any assertion fails or a report cannot be written. It must not
//! run a scenario itself: a [`TestRunner`] (offline, virtual time, a bus) does.

use std::path::{Path, PathBuf};
use std::time::Instant;

use super::console;
use super::evaluate::{evaluate, ScenarioResult};
use super::json::write_json;
use super::junit::write_junit;
use super::offline::{folder_name, EXIT_BAD_SCENARIO, EXIT_FAIL, EXIT_PASS};
use super::plot::write_plot;
use super::record::TestRecord;
use super::scenario::{load_test_scenario, TestScenario};
use crate::report::trace::TraceWriter;
use crate::sim::Sample;

/// Something that runs a test scenario and records it.
pub trait TestRunner {
    /// Why this runner cannot run `ts`, before anything runs (`None`: it can).
    fn refuses(&self, ts: &TestScenario) -> Option<String>;
    /// Runs `ts`, handing every recorded sample to `row` (for the trace).
    fn record(&self, ts: &TestScenario, row: &mut dyn FnMut(&Sample))
        -> Result<TestRecord, String>;
}

/// Loads, checks, runs, judges and reports `scenario_paths` with `runner`; returns the exit code.
pub fn run_batch(
    scenario_paths: &[PathBuf],
    runner: &dyn TestRunner,
    junit: Option<&Path>,
    json: Option<&Path>,
    out_dir: Option<&Path>,
) -> i32 {
    if scenario_paths.is_empty() {
        eprintln!("error: no test scenario given");
        return EXIT_BAD_SCENARIO;
    }
    let mut scenarios: Vec<TestScenario> = Vec::new();
    let mut refused = false;
    for p in scenario_paths {
        let ts = match load_test_scenario(p) {
            Ok(ts) => ts,
            Err(e) => {
                eprintln!("error: {e}");
                refused = true;
                continue;
            }
        };
        if let Some(why) = runner.refuses(&ts) {
            eprintln!("error: {why}");
            refused = true;
        }
        if let Some(other) = scenarios.iter().find(|o| o.name == ts.name) {
            eprintln!(
                "error: {} and {} are both named `{}`: their reports would mix; give one \
                 another `name`",
                other.path.display(),
                ts.path.display(),
                ts.name
            );
            refused = true;
        }
        scenarios.push(ts);
    }
    if refused {
        eprintln!("error: no scenario was run (a scenario was refused; see above)");
        return EXIT_BAD_SCENARIO;
    }
    let mut results: Vec<ScenarioResult> = Vec::new();
    let mut write_failed = false;
    for ts in &scenarios {
        let dir = out_dir.map(|d| d.join(folder_name(&ts.name)));
        match run_one(runner, ts, dir.as_deref()) {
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
    for (path, write) in [
        (
            junit,
            write_junit as fn(&Path, &[ScenarioResult]) -> std::io::Result<()>,
        ),
        (json, write_json),
    ] {
        if let Some(p) = path {
            if let Err(e) = write(p, &results) {
                eprintln!("error: cannot write {}: {e}", p.display());
                write_failed = true;
            }
        }
    }
    if write_failed || results.iter().any(|r| !r.passed) {
        EXIT_FAIL
    } else {
        EXIT_PASS
    }
}

/// Runs, judges and writes one scenario; the flag is false when a file could not be written
/// (the verdicts stand regardless).
fn run_one(
    runner: &dyn TestRunner,
    ts: &TestScenario,
    dir: Option<&Path>,
) -> Result<(ScenarioResult, bool), String> {
    let mut ok = true;
    let mut trace = None;
    if let Some(d) = dir {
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
    let record = runner.record(ts, &mut |row| {
        if let (Some(t), None) = (trace.as_mut(), &trace_error) {
            trace_error = t.row(row).err();
        }
    })?;
    let result = evaluate(ts, &record, started.elapsed().as_secs_f64());
    if let Some(d) = dir {
        if let Some(e) = trace_error.or_else(|| trace.and_then(|t| t.finish().err())) {
            eprintln!("error: cannot write {}: {e}", d.join("trace.csv").display());
            ok = false;
        }
        if let Err(e) = write_plot(&d.join("plot.png"), ts, &record) {
            eprintln!("error: {e}");
            ok = false;
        }
    }
    Ok((result, ok))
}

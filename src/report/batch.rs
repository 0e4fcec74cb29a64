//! A batch of test scenarios, as `hillsim test` runs it with any runner, and what it leaves
//! behind.
//!
//! Owns the batch's rules: every scenario is loaded and checked against the runner before any
//! runs (a bad file, a scenario without assertions or one the runner cannot run, or two
//! scenarios of one name refuse the batch: exit 2); each is run, judged and reported (a line
//! per assertion, and under the output folder, through `super::recorder`, a trace and a plot
//! with the limits drawn in); the JUnit and JSON reports at the end; exit 0 when all pass, 1
//! when any assertion fails or a report cannot be written. It must not run or judge a
//! scenario itself: a `TestRunner` (offline, virtual time, a bus) runs, `crate::testing`
//! judges.

use std::path::{Path, PathBuf};
use std::time::Instant;

use super::console;
use super::json::write_json;
use super::junit::write_junit;
use super::limits::limit_marks;
use super::recorder::{plot_title, Recorder};
use crate::config::{load_test_scenario, Scenario, CONFIG_EXIT_CODE};
use crate::testing::{evaluate, OfflineRunner, ScenarioResult, TestRunner};

/// Exit code: every assertion of every scenario passed.
pub const EXIT_PASS: i32 = 0;
/// Exit code: an assertion failed, or a report could not be written.
pub const EXIT_FAIL: i32 = 1;
/// Exit code: a scenario was refused (bad file, or not runnable by this runner).
pub const EXIT_BAD_SCENARIO: i32 = CONFIG_EXIT_CODE;

/// The `hillsim test --offline` batch: [`run_batch`] with the offline runner.
pub fn run_offline(
    scenario_paths: &[PathBuf],
    junit: Option<&Path>,
    json: Option<&Path>,
    out_dir: Option<&Path>,
) -> i32 {
    run_batch(scenario_paths, &OfflineRunner, junit, json, out_dir)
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
    let mut scenarios: Vec<Scenario> = Vec::new();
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
    s: &Scenario,
    dir: Option<&Path>,
) -> Result<(ScenarioResult, bool), String> {
    let mut ok = true;
    let mut rec = None;
    if let Some(d) = dir {
        match Recorder::create(d) {
            Ok(r) => rec = Some(r),
            Err(e) => {
                // The folder's or the trace's own error, naming the one that failed.
                eprintln!("error: {e}");
                ok = false;
            }
        }
    }
    let started = Instant::now();
    let record = runner.record(s, &mut |row| {
        if let Some(r) = rec.as_mut() {
            r.row(row);
        }
    })?;
    let result = evaluate(s, &record, started.elapsed().as_secs_f64());
    if let Some(r) = rec {
        let title = plot_title(&s.name, &s.description);
        if let Err(e) = r.finish(&title, &limit_marks(s, &record), None) {
            eprintln!("error: {e}");
            ok = false;
        }
    }
    Ok((result, ok))
}

//! A batch of test scenarios, as `hillsim test` runs it with any runner, and what it leaves
//! behind.
//!
//! Owns the batch's rules: every scenario is loaded and checked against the runner before any
//! runs (a bad file, a scenario without assertions or one the runner cannot run, or two
//! scenarios of one name refuse the batch: exit 2); each is run, judged and reported (a line
//! per assertion, and under the output folder, through `super::recorder`, a trace and a plot
//! with the limits drawn in); the JUnit and JSON reports at the end; the [`BatchOutcome`]:
//! passed when all pass, failed when any assertion fails or a report cannot be written,
//! invalid when a scenario's simulation itself was not valid. It must not run or judge a
//! scenario itself: a `TestRunner` (offline, virtual time, a bus) runs, `crate::testing`
//! judges; nor choose exit codes: the binary maps the outcome to one.

use std::path::{Path, PathBuf};
use std::time::Instant;

use super::console;
use super::json::write_json;
use super::junit::write_junit;
use super::limits::limit_marks;
use super::recorder::{plot_title, Recorder};
use super::stdout::print_out;
use crate::config::{load_test_scenario, Scenario};
use crate::testing::{evaluate, OfflineRunner, RunError, ScenarioResult, TestRunner};

/// How a batch ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BatchOutcome {
    /// Every assertion of every scenario passed, and every report was written.
    Passed,
    /// An assertion failed, or a report could not be written.
    Failed,
    /// A scenario was refused before anything ran (bad file, or not runnable by this runner),
    /// or could not be run.
    Refused,
    /// A scenario's simulation itself was not valid (an output not a finite number, or the
    /// energy ledger off by more than 0.1 %, `crate::sim::ENERGY_RESIDUAL_LIMIT`): its figures
    /// cannot be trusted, whatever the verdicts say.
    Invalid,
    /// Ctrl-C or SIGTERM stopped a scenario; it was judged on what it recorded, the scenarios
    /// after it were not run, and the reports were written.
    Interrupted,
}

/// The `hillsim test --offline` batch: [`run_batch`] with the offline runner.
pub fn run_offline(
    scenario_paths: &[PathBuf],
    junit: Option<&Path>,
    json: Option<&Path>,
    out_dir: Option<&Path>,
) -> BatchOutcome {
    run_batch(
        scenario_paths,
        &OfflineRunner,
        junit,
        json,
        out_dir,
        &mut |_| {},
    )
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
///
/// `progress` is told, as the runs go, the fraction of the batch's simulated time done (0 to 1),
/// for a progress display.
pub fn run_batch(
    scenario_paths: &[PathBuf],
    runner: &dyn TestRunner,
    junit: Option<&Path>,
    json: Option<&Path>,
    out_dir: Option<&Path>,
    progress: &mut dyn FnMut(f64),
) -> BatchOutcome {
    if scenario_paths.is_empty() {
        eprintln!("error: no test scenario given");
        return BatchOutcome::Refused;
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
        return BatchOutcome::Refused;
    }
    let mut results: Vec<ScenarioResult> = Vec::new();
    let mut write_failed = false;
    let total_s: f64 = scenarios.iter().map(|s| s.duration_s).sum();
    let mut done_s = 0.0;
    for ts in &scenarios {
        let dir = out_dir.map(|d| d.join(folder_name(&ts.name)));
        let mut at = |t: f64| progress(((done_s + t) / total_s).clamp(0.0, 1.0));
        let run = run_one(runner, ts, dir.as_deref(), &mut at);
        done_s += ts.duration_s;
        match run {
            Ok((r, ok)) => {
                write_failed |= !ok;
                print_out(format_args!("{}", console::scenario_text(&r)));
                results.push(r);
                if crate::node::interrupted() {
                    let left = scenarios.len() - results.len();
                    eprintln!(
                        "interrupted: {} stopped early and judged on what it recorded; {left} \
                         scenario(s) not run; the reports cover what ran",
                        ts.path.display()
                    );
                    break;
                }
            }
            Err(e) => {
                eprintln!("error: {e}");
                return BatchOutcome::Refused;
            }
        }
    }
    print_out(format_args!("{}\n", console::tally(&results)));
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
    if crate::node::interrupted() {
        BatchOutcome::Interrupted
    } else if results.iter().any(|r| !r.validity.valid) {
        BatchOutcome::Invalid
    } else if write_failed || results.iter().any(|r| !r.passed) {
        BatchOutcome::Failed
    } else {
        BatchOutcome::Passed
    }
}

/// Runs, judges and writes one scenario; the flag is false when a file could not be written
/// (the verdicts stand regardless).
fn run_one(
    runner: &dyn TestRunner,
    s: &Scenario,
    dir: Option<&Path>,
    at: &mut dyn FnMut(f64),
) -> Result<(ScenarioResult, bool), RunError> {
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
        at(row.out.t);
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

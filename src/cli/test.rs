//! `hillsim test SCENARIO... [-i IFACE | --virtual | --offline] [--junit F] [--json F]
//! [--out DIR]`: scripted hill-start tests with pass/fail verdicts.
//!
//! Owns the batch: every scenario is loaded and checked against the chosen runner before any
//! runs (a bad one refuses the batch with exit code 2); each is run, judged and reported (a
//! line per assertion with the measured value beside its limit, a plot with the limits drawn
//! in and a trace per scenario under `--out`); JUnit and JSON reports at the end. Exit 0 when
//! all pass, 1 when any fails. It must not run or judge anything itself: the runners are
//! `hsa::offline`, `hil::virtual_test` and `hil::bus_test`, the verdicts `hsa::evaluate`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use clap::Args;

use crate::config::Drive;
use crate::hil::bus_test::record_bus;
use crate::hil::virtual_test::record_virtual;
use crate::hsa::console;
use crate::hsa::evaluate::{evaluate, ScenarioResult};
use crate::hsa::json::write_json;
use crate::hsa::junit::write_junit;
use crate::hsa::offline::{folder_name, offline_scenario, record_offline};
use crate::hsa::plot::write_plot;
use crate::hsa::record::TestRecord;
use crate::hsa::scenario::{load_test_scenario, Ecu, TestScenario};
use crate::report::trace::TraceWriter;
use crate::sim::Sample;

/// Arguments of `hillsim test`.
#[derive(Debug, Args)]
pub struct TestArgs {
    /// Test scenario files (TOML), e.g. scenarios/hsa/*.toml.
    #[arg(required = true)]
    pub scenarios: Vec<PathBuf>,
    /// Run on this CAN interface in real time (the ECU under test on the bus).
    #[arg(short = 'i', long = "interface", conflicts_with_all = ["virtual_time", "offline"])]
    pub interface: Option<String>,
    /// Run in virtual time on the in-process bus, deterministically (the default).
    #[arg(long = "virtual", conflicts_with = "offline")]
    pub virtual_time: bool,
    /// Run without any bus, through the offline simulation (built-in ECUs, no faults).
    #[arg(long)]
    pub offline: bool,
    /// Write a JUnit XML report (one test case per assertion).
    #[arg(long)]
    pub junit: Option<PathBuf>,
    /// Write a JSON report.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write each scenario's plot.png (limits drawn in) and trace.csv under DIR/<name>/.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

#[derive(Debug, Clone)]
enum Runner {
    Offline,
    Virtual,
    Bus(String),
}

impl Runner {
    /// Why `ts` cannot run here, if it cannot.
    fn refuses(&self, ts: &TestScenario) -> Option<String> {
        let place = ts.path.display();
        match self {
            Runner::Offline => offline_scenario(ts).err().map(|e| e.to_string()),
            Runner::Virtual | Runner::Bus(_) if matches!(ts.drive, Drive::Fuel { .. }) => Some(format!(
                "{place}: [fuel] drives the offline engine model, which has no CAN side; run it with --offline or give a [torque] table"
            )),
            Runner::Virtual if !matches!(ts.ecu, Ecu::Builtin { .. }) => Some(format!(
                "{place}: [ecu] kind = \"{}\" is an ECU outside hillsim: run it with -i IFACE",
                ts.ecu.kind_name()
            )),
            _ => None,
        }
    }

    fn record(&self, ts: &TestScenario, row: impl FnMut(&Sample)) -> Result<TestRecord, String> {
        match self {
            Runner::Offline => record_offline(ts, row).map_err(|e| e.to_string()),
            Runner::Virtual => record_virtual(ts, row),
            Runner::Bus(iface) => record_bus(ts, iface, row),
        }
    }
}

/// Runs the command.
pub fn run(args: &TestArgs) -> ExitCode {
    let runner = match (&args.interface, args.offline) {
        (Some(i), _) => Runner::Bus(i.clone()),
        (None, true) => Runner::Offline,
        (None, false) => Runner::Virtual,
    };
    if let Runner::Bus(iface) = &runner {
        if !crate::bus::socketcan_available() {
            eprintln!("error: cannot use {iface}: this kernel has no SocketCAN (errno 97); run with --virtual, or in the VM of scripts/vcan-vm.sh");
            return ExitCode::from(2);
        }
    }
    let mut scenarios: Vec<TestScenario> = Vec::new();
    let mut refused = false;
    for p in &args.scenarios {
        match load_test_scenario(p) {
            Ok(ts) => match runner.refuses(&ts) {
                Some(why) => {
                    eprintln!("error: {why}");
                    refused = true;
                }
                None => {
                    if let Some(other) = scenarios.iter().find(|o| o.name == ts.name) {
                        eprintln!(
                            "error: {} and {} are both named `{}`: their reports would mix; give one another `name`",
                            other.path.display(),
                            ts.path.display(),
                            ts.name
                        );
                        refused = true;
                    }
                    scenarios.push(ts);
                }
            },
            Err(e) => {
                eprintln!("error: {e}");
                refused = true;
            }
        }
    }
    if refused {
        eprintln!("error: no scenario was run (see above)");
        return ExitCode::from(2);
    }
    let mut results: Vec<ScenarioResult> = Vec::new();
    let mut write_failed = false;
    for ts in &scenarios {
        let dir = args.out.as_ref().map(|d| d.join(folder_name(&ts.name)));
        match run_one(&runner, ts, dir.as_deref()) {
            Ok((r, ok)) => {
                write_failed |= !ok;
                print!("{}", console::scenario_text(&r));
                results.push(r);
            }
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(2);
            }
        }
    }
    println!("{}", console::tally(&results));
    if let Some(p) = &args.junit {
        if let Err(e) = write_junit(p, &results) {
            eprintln!("error: cannot write {}: {e}", p.display());
            write_failed = true;
        }
    }
    if let Some(p) = &args.json {
        if let Err(e) = write_json(p, &results) {
            eprintln!("error: cannot write {}: {e}", p.display());
            write_failed = true;
        }
    }
    if write_failed || results.iter().any(|r| !r.passed) {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    }
}

/// Runs, judges and writes one scenario; the flag is false when a file could not be written.
fn run_one(runner: &Runner, ts: &TestScenario, dir: Option<&Path>) -> Result<(ScenarioResult, bool), String> {
    let mut ok = true;
    let mut trace = match dir {
        Some(d) => match std::fs::create_dir_all(d).and_then(|_| TraceWriter::create(&d.join("trace.csv"))) {
            Ok(t) => Some(t),
            Err(e) => {
                eprintln!("error: cannot write {}: {e}", d.join("trace.csv").display());
                ok = false;
                None
            }
        },
        None => None,
    };
    let mut trace_error = None;
    let started = Instant::now();
    let record = runner.record(ts, |row| {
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

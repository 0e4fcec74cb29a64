//! `hillsim test SCENARIO... [-i IFACE | --virtual | --offline] [--junit F] [--json F]
//! [--out DIR]`: scripted hill-start tests with pass/fail verdicts.
//!
//! Owns the choice of runner (virtual time by default) and what each bus runner refuses before
//! anything runs. It must not run or judge anything itself: the batch is `report::batch`, the
//! runners `testing::offline`, `testing::virtual_runner` and `testing::bus_runner`, the verdicts
//! `testing::evaluate`.

use std::path::PathBuf;

use clap::Args;

use super::exit::{refused, Outcome};
use super::progress::Progress;
use hillsim::config::{DriveInput, EcuSpec, Scenario};
use hillsim::report::{run_batch, BatchOutcome};
use hillsim::sim::Sample;
use hillsim::testing::bench_refusal;
use hillsim::testing::record_bus;
use hillsim::testing::record_virtual;
use hillsim::testing::{OfflineRunner, RunError, TestRecord, TestRunner};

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

fn fuel_refusal(s: &Scenario) -> Option<String> {
    matches!(s.drive, DriveInput::Fuel { .. }).then(|| {
        format!(
            "{}: [fuel] drives the offline engine model, which has no CAN side; run it with \
             --offline or give a [torque] table",
            s.path.display()
        )
    })
}

fn pressure_table_refusal(s: &Scenario) -> Option<String> {
    s.ecu().is_none().then(|| {
        format!(
            "{}: [brake] points is a pressure table, not an ECU on the bus: run it with \
             --offline, or name the ECU under test in [ecu]",
            s.path.display()
        )
    })
}

/// Virtual time on the in-process bus.
struct VirtualRunner;

impl TestRunner for VirtualRunner {
    fn refuses(&self, s: &Scenario) -> Option<String> {
        fuel_refusal(s)
            .or_else(|| pressure_table_refusal(s))
            .or_else(|| match s.ecu() {
                Some(e) if !matches!(e, EcuSpec::Builtin { .. }) => Some(format!(
                    "{}: [ecu] kind = \"{}\" is an ECU outside hillsim: run it with -i IFACE",
                    s.path.display(),
                    e.kind_name()
                )),
                _ => None,
            })
            .or_else(|| bench_refusal(s))
    }

    fn record(&self, s: &Scenario, row: &mut dyn FnMut(&Sample)) -> Result<TestRecord, RunError> {
        record_virtual(s, row)
    }
}

/// Real time on a CAN interface.
struct BusRunner(String);

impl TestRunner for BusRunner {
    fn refuses(&self, s: &Scenario) -> Option<String> {
        fuel_refusal(s)
            .or_else(|| pressure_table_refusal(s))
            .or_else(|| bench_refusal(s))
    }

    fn record(&self, s: &Scenario, row: &mut dyn FnMut(&Sample)) -> Result<TestRecord, RunError> {
        record_bus(s, &self.0, row)
    }
}

/// Runs the command.
pub fn run(args: &TestArgs) -> anyhow::Result<Outcome> {
    let bus;
    let runner: &dyn TestRunner = match (&args.interface, args.offline) {
        (Some(iface), _) => {
            if !hillsim::bus::socketcan_available() {
                return Err(refused(format!(
                    "cannot use {iface}: this kernel has no SocketCAN (errno 97); run with \
                     --virtual, or in the VM of scripts/vcan-vm.sh"
                )));
            }
            bus = BusRunner(iface.clone());
            &bus
        }
        (None, true) => &OfflineRunner,
        (None, false) => &VirtualRunner,
    };
    let mut progress = Progress::new("testing", 1000);
    let outcome = run_batch(
        &args.scenarios,
        runner,
        args.junit.as_deref(),
        args.json.as_deref(),
        args.out.as_deref(),
        &mut |done| progress.set((done * 1000.0) as u64),
    );
    progress.finish();
    Ok(match outcome {
        BatchOutcome::Passed => Outcome::Success,
        BatchOutcome::Failed => Outcome::Failed,
        BatchOutcome::Refused => Outcome::Refused,
        BatchOutcome::Invalid => Outcome::Invalid,
        BatchOutcome::Interrupted => Outcome::Interrupted,
    })
}

//! `hillsim demo`: the main job with no hardware and no set-up. The plant, a scripted engine
//! (a wheel-torque ramp) and the paper's brake law as an in-process brake ECU, all on the
//! in-process bus, every value passing through the codec as frames of `dbc/hillsim.dbc`.
//!
//! Owns the demo's fixed set-up and what it prints: the phases as they happen, then the
//! summary; it writes `trace.csv`, `summary.json`, `plot.png` and the candump log `demo.log`.
//! It must not hold plant, codec or bus logic.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Instant, SystemTime};

use clap::Args;

use crate::bus::BusTime;
use crate::config::{Table, TorqueKind};
use crate::control::brake_law::LawKind;
use crate::ecu::{BrakeEcu, Ecu, EngineEcu};
use crate::hil::bench::Bench;
use crate::hil::candump::{CandumpLog, WallClock};
use crate::hil::lockstep::{run_lockstep, LockstepConfig, NoFaults};
use crate::plant::{Phase, VehicleParams};
use crate::report::recorder::Recorder;
use crate::report::summary::{digest, write_json, SummaryDoc};
use crate::sim::{RunResult, Sample};

/// Arguments of `hillsim demo`.
#[derive(Debug, Args)]
pub struct DemoArgs {
    /// Run in virtual time, as fast as the machine goes (deterministic), instead of real time.
    #[arg(long)]
    pub fast: bool,
    /// Output folder for trace.csv, summary.json, plot.png and demo.log.
    #[arg(long, default_value = "out/demo")]
    pub out: PathBuf,
    /// Simulated time [s].
    #[arg(long, default_value_t = 15.0)]
    pub duration: f64,
    /// Wheel torque the engine ramps to [N m], reached at 10 s.
    #[arg(long, default_value_t = 9_000.0)]
    pub torque: f64,
}

const DT: f64 = 1e-3;

/// Runs the command.
pub fn run(args: &DemoArgs) -> ExitCode {
    if !(args.duration > 0.0 && args.duration.is_finite()) {
        eprintln!("error: --duration must be a positive number of seconds");
        return ExitCode::from(2);
    }
    let vehicle = VehicleParams::default();
    let bench = Bench::builtin(vehicle.clone());
    let ramp = match Table::new(vec![(0.0, 0.0), (10.0, args.torque)]) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: --torque: {e}");
            return ExitCode::from(2);
        }
    };
    let engine = EngineEcu::new(&bench.db, ramp, TorqueKind::Wheel, vehicle.clone());
    let brake = BrakeEcu::new(&bench.db, LawKind::Paper, vehicle.clone(), 1.2);
    let (Ok(engine), Ok(brake)) = (engine, brake) else {
        eprintln!("error: dbc/hillsim.dbc lacks a message the demo ECUs use");
        return ExitCode::from(2);
    };
    let mut ecus: Vec<Box<dyn Ecu>> = vec![Box::new(engine), Box::new(brake)];
    let plant0 = match crate::plant::Plant::new(vehicle) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let mut rec = match Recorder::create(
        &args.out,
        plant0.e(),
        plant0.m_k_roll(),
        plant0.outputs(),
        10,
    ) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: cannot write to {}: {e}", args.out.display());
            return ExitCode::from(1);
        }
    };
    let log_path = args.out.join("demo.log");
    let log = match CandumpLog::create(
        &log_path,
        "vbus0",
        WallClock::new(BusTime::ZERO, SystemTime::now()),
    ) {
        Ok(l) => l,
        Err(e) => {
            eprintln!("error: cannot write {}: {e}", log_path.display());
            return ExitCode::from(1);
        }
    };
    println!(
        "hillsim demo: 9,500 kg truck on 10 degrees; engine ramps the wheel torque to {:.0} N m over 10 s; \
         brake ECU runs the paper's law (SPEC 10a); {} time",
        args.torque,
        if args.fast { "virtual" } else { "real" }
    );
    let wall0 = Instant::now();
    let mut phase: Option<Phase> = None;
    let handle = log.handle();
    let cfg = LockstepConfig {
        dt_s: DT,
        duration_s: args.duration,
    };
    let fast = args.fast;
    let result = run_lockstep(
        &bench,
        &mut ecus,
        cfg,
        &mut NoFaults,
        Some(&handle),
        |view| {
            let o = &view.snapshot.outputs;
            if !fast {
                // Real time: each tick waits for its wall-clock slot.
                let due = wall0 + std::time::Duration::from_nanos(view.t.as_nanos());
                if let Some(wait) = due.checked_duration_since(Instant::now()) {
                    std::thread::sleep(wait);
                }
            }
            if phase != Some(o.phase) {
                phase = Some(o.phase);
                println!(
                "  t = {:7.3} s  {:<10}  x = {:8.4} m  v = {:6.3} m/s  M_k = {:7.0} N m  p = {:5.2} bar",
                o.t, o.phase.name(), o.x, o.v, o.m_k, view.latest.brake_pressure
            );
            }
            rec.observe(
                &Sample {
                    out: *o,
                    pressure_bar: view.latest.brake_pressure,
                },
                view.events,
            );
        },
    );
    drop(handle);
    let report = match result {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let lines = log.finish();
    let ledger = report.ledger;
    let doc_name = "demo";
    let summary = rec.finish(
        ledger,
        "hillsim demo: paper's brake law, wheel-torque ramp over CAN frames",
        |path, s| {
            write_json(
                path,
                &SummaryDoc {
                    scenario: doc_name,
                    scenario_file: "built-in demo".into(),
                    dt_s: DT,
                    steps: report.ticks,
                    ended_by_stall: false,
                    summary: s,
                },
            )
        },
    );
    let summary = match summary {
        Ok(s) => s,
        Err(e) => {
            eprintln!(
                "error: cannot write the results in {}: {e}",
                args.out.display()
            );
            return ExitCode::from(1);
        }
    };
    print!(
        "{}",
        digest(
            doc_name,
            &RunResult {
                summary,
                steps: report.ticks,
                stalled: false
            }
        )
    );
    println!(
        "  bus: {} frames ({} received by the plant, {} sent), log {} lines",
        report.frames_on_bus,
        report.rx.total,
        report.tx_sent.iter().map(|(_, n)| n).sum::<u64>(),
        lines.as_ref().map_or(0, |n| *n)
    );
    println!(
        "  wrote {}/trace.csv, summary.json, plot.png and demo.log ({:.2} s wall time)",
        args.out.display(),
        wall0.elapsed().as_secs_f64()
    );
    ExitCode::SUCCESS
}

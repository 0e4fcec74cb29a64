//! `hillsim demo`: the main job with no hardware and no set-up. The plant, a scripted engine
//! (a wheel-torque ramp) and the paper's brake law as an in-process brake ECU, all on the
//! in-process bus, every value passing through the codec as frames of `dbc/hillsim.dbc`.
//! Real time by default (the physics thread and tokio I/O of `hillsim run`); `--fast` runs the
//! same nodes lock-step in virtual time.
//!
//! Owns the demo's fixed set-up and what it prints: the phases as they happen, then the
//! summary; it writes `trace.csv`, `summary.json`, `plot.png` and the candump log `demo.log`.
//! It must not hold plant, codec or bus logic.

use std::path::PathBuf;

use super::exit::{refused, Outcome};
use super::progress::Progress;
use hillsim::time::MonoTime;
use std::sync::mpsc;
use std::time::{Duration, Instant, SystemTime};

use anyhow::Context;
use clap::Args;

use hillsim::bus::VirtualBus;
use hillsim::config::{Table, TorqueKind};
use hillsim::control::LawKind;
use hillsim::ecu::{BrakeEcu, EcuNode, EngineEcu};
use hillsim::node::telemetry_text;
use hillsim::node::Bench;
use hillsim::node::NodeConfig;
use hillsim::node::OutputSnapshot;
use hillsim::node::{io_runtime, Session};
use hillsim::node::{run_lockstep, LockstepConfig, NoFaults};
use hillsim::node::{CandumpLog, LogHandle, WallClock};
use hillsim::plant::{EnergyLedger, Event, Phase, Plant, VehicleParams};
use hillsim::report::plot::PlotMarks;
use hillsim::report::Recorder;
use hillsim::report::{digest, SummaryDoc};
use hillsim::sim::{Analysis, RunResult, Sample};
use hillsim::testing::snapshot_sample;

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

/// Steps per trace row.
const ROW_EVERY: u64 = 10;

/// Prints the phases as they happen and records the run.
struct Watcher {
    rec: Recorder,
    analysis: Analysis,
    seen: u64,
    phase: Option<Phase>,
    ledger: EnergyLedger,
    ticks: u64,
    progress: Progress,
}

impl Watcher {
    fn observe(&mut self, s: &OutputSnapshot, events: &[Event]) {
        let o = &s.outputs;
        self.progress.set((o.t * 1e3) as u64);
        if self.phase != Some(o.phase) {
            self.phase = Some(o.phase);
            self.progress.suspend(|| {
                outln!(
                "  t = {:7.3} s  {:<10}  x = {:8.4} m  v = {:6.3} m/s  M_k = {:7.0} N m  p = {:5.2} bar",
                o.t,
                o.phase.name(),
                o.x,
                o.v,
                o.m_k,
                s.brake_pressure_bar
            );
            });
        }
        self.analysis.observe(o, events);
        self.seen += 1;
        if self.seen.is_multiple_of(ROW_EVERY) {
            self.rec.row(&snapshot_sample(s));
        }
        self.ledger = s.ledger;
        self.ticks = s.ticks;
    }
}

fn ecus(bench: &Bench, torque: f64) -> anyhow::Result<(EngineEcu, BrakeEcu)> {
    let ramp = Table::new(vec![(0.0, 0.0), (10.0, torque)])
        .map_err(|e| refused(format!("--torque: {e}")))?;
    let engine = EngineEcu::new(&bench.db, ramp, TorqueKind::Wheel, bench.vehicle.clone());
    let brake = BrakeEcu::new(&bench.db, LawKind::Paper, bench.vehicle.clone(), 1.2);
    match (engine, brake) {
        (Ok(e), Ok(b)) => Ok((e, b)),
        (Err(e), _) | (_, Err(e)) => Err(refused(format!("dbc/hillsim.dbc: {e}"))),
    }
}

/// Runs the command.
pub fn run(args: &DemoArgs) -> anyhow::Result<Outcome> {
    if !(args.duration > 0.0 && args.duration.is_finite()) {
        return Err(refused("--duration must be a positive number of seconds"));
    }
    let vehicle = VehicleParams::default();
    let bench = Bench::builtin(vehicle.clone());
    let (engine, brake) = ecus(&bench, args.torque)?;
    let plant0 = Plant::new(vehicle)?;
    let mut rec = Recorder::create(&args.out)
        .map_err(|e| anyhow::anyhow!("cannot write to {}: {}", args.out.display(), e.reason()))?;
    rec.row(&Sample::offline(*plant0.outputs(), 0.0));
    let analysis = Analysis::new(plant0.e(), plant0.m_k_roll(), plant0.outputs());
    let log_path = args.out.join("demo.log");
    let wall = if args.fast {
        WallClock::new(MonoTime::ZERO, SystemTime::now())
    } else {
        WallClock::new(MonoTime::now(), SystemTime::now())
    };
    let log = CandumpLog::create(&log_path, "vbus0", wall)
        .with_context(|| format!("cannot write {}", log_path.display()))?;
    outln!(
        "hillsim demo: 9,500 kg truck on 10 degrees; the engine ramps the wheel torque to {:.0} N m \
         over 10 s; the brake ECU runs the paper's law (SPEC 10a); all over CAN frames on an \
         in-process bus, in {} time",
        args.torque,
        if args.fast { "virtual" } else { "real" }
    );
    let wall0 = Instant::now();
    let mut watcher = Watcher {
        rec,
        analysis,
        seen: 0,
        phase: None,
        ledger: EnergyLedger::default(),
        ticks: 0,
        progress: Progress::new("demo", (args.duration * 1e3) as u64),
    };
    let handle = log.handle();
    let result = if args.fast {
        run_fast(&bench, engine, brake, args.duration, &handle, &mut watcher)
    } else {
        run_real_time(
            &bench,
            engine,
            brake,
            args.duration,
            handle.clone(),
            &mut watcher,
        )
    };
    drop(handle);
    let bus_line = result?;
    let lines = log.finish().unwrap_or(0);
    let (ledger, ticks) = (watcher.ledger, watcher.ticks);
    let progress = std::mem::replace(&mut watcher.progress, Progress::new("", 0));
    progress.finish();
    let summary = watcher.analysis.finish(ledger);
    let invalid = summary.validity.problem();
    let doc = SummaryDoc {
        scenario: "demo",
        scenario_file: "built-in demo".into(),
        dt_s: DT,
        steps: ticks,
        ended_by_stall: false,
        summary: &summary,
    };
    watcher
        .rec
        .finish(
            "hillsim demo: paper's brake law, wheel-torque ramp, over CAN frames",
            &PlotMarks::default(),
            Some(&doc),
        )
        .map_err(|e| {
            anyhow::anyhow!(
                "cannot write the results in {}: {}",
                args.out.display(),
                e.reason()
            )
        })?;
    out!(
        "{}",
        digest(
            "demo",
            &RunResult {
                summary,
                steps: ticks,
                stalled: false
            }
        )
    );
    out!("{bus_line}");
    outln!(
        "  wrote {0}/trace.csv, {0}/summary.json, {0}/plot.png and {0}/demo.log ({lines} frames) in {1:.2} s",
        args.out.display(),
        wall0.elapsed().as_secs_f64()
    );
    if hillsim::node::interrupted() {
        eprintln!("interrupted: the demo stopped early; everything up to then was written");
        return Ok(Outcome::Interrupted);
    }
    if let Some(why) = invalid {
        eprintln!("error: demo: {why}");
        return Ok(Outcome::Invalid);
    }
    Ok(Outcome::Success)
}

fn run_fast(
    bench: &Bench,
    engine: EngineEcu,
    brake: BrakeEcu,
    duration: f64,
    log: &LogHandle,
    w: &mut Watcher,
) -> anyhow::Result<String> {
    let mut ecus: Vec<Box<dyn EcuNode>> = vec![Box::new(engine), Box::new(brake)];
    let cfg = LockstepConfig {
        dt_s: DT,
        duration_s: duration,
    };
    let r = run_lockstep(bench, &mut ecus, cfg, &mut NoFaults, Some(log), |v| {
        w.observe(v.snapshot, v.events)
    })?;
    Ok(format!(
        "  bus: {} frames ({} received by the plant, {} sent by it)\n",
        r.frames_on_bus,
        r.rx.total,
        r.tx_sent.iter().map(|(_, n)| n).sum::<u64>()
    ))
}

fn run_real_time(
    bench: &Bench,
    engine: EngineEcu,
    brake: BrakeEcu,
    duration: f64,
    log: LogHandle,
    w: &mut Watcher,
) -> anyhow::Result<String> {
    let runtime = io_runtime().context("cannot start the I/O runtime")?;
    let (snap_tx, snap_rx) = mpsc::channel::<OutputSnapshot>();
    let outcome = std::thread::scope(|scope| {
        scope.spawn(move || {
            for s in snap_rx {
                w.observe(&s, &[]);
            }
        });
        runtime.block_on(async {
            let bus = VirtualBus::new();
            let cfg = NodeConfig::with_dt(Duration::from_secs_f64(DT));
            // Ctrl-C or SIGTERM stops the demo early; everything up to then is written.
            let stop = hillsim::node::stop_signal(Some(Duration::from_secs_f64(duration)));
            Session::new(bench, cfg)
                .log(log)
                .snapshots(snap_tx)
                .ecu(engine, bus.node("engine"))
                .ecu(brake, bus.node("brake"))
                .run(bus.node("plant"), stop)
                .await
        })
    })?;
    Ok(telemetry_text(&outcome))
}

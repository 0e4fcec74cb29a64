//! `hillsim run -i IFACE`: the plant on a real CAN interface (vcan0, or a bench's CAN card) in
//! real time, until Ctrl-C, SIGTERM or `--duration`.
//!
//! Owns the command's arguments, the files it writes (`--log` in candump format, `--trace`
//! CSV), the exit codes (0 after a clean stop, 2 for a bad DBC, binding or vehicle file or an
//! interface that cannot be opened) and the telemetry it prints at the end. It must not hold
//! plant, codec or bus logic.

use std::path::PathBuf;

use super::exit::{refused, Outcome};
use hillsim::time::MonoTime;
use std::sync::mpsc;
use std::time::{Duration, SystemTime};

use anyhow::Context;
use clap::Args;

use hillsim::bus::{socketcan_available, SocketCanBus, SocketCanConfig};
use hillsim::config::load_vehicle;
use hillsim::node::Bench;
use hillsim::node::NodeConfig;
use hillsim::node::OutputSnapshot;
use hillsim::node::TimeoutPolicy;
use hillsim::node::TransmitMode;
use hillsim::node::{io_runtime, Session};
use hillsim::node::{telemetry_json, telemetry_text};
use hillsim::node::{CandumpLog, WallClock};
use hillsim::plant::VehicleParams;
use hillsim::report::TraceWriter;
use hillsim::testing::snapshot_sample;

/// Arguments of `hillsim run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// CAN interface, e.g. vcan0 or can0.
    #[arg(short = 'i', long = "interface")]
    pub interface: String,
    /// Your own DBC file (default: the built-in dbc/hillsim.dbc); needs --binding.
    #[arg(long)]
    pub dbc: Option<PathBuf>,
    /// Binding of the plant's ports to your DBC's signals (TOML, as dbc/hillsim-binding.toml).
    #[arg(long)]
    pub binding: Option<PathBuf>,
    /// Vehicle file (TOML, as scenarios/truck-9500.toml; default: that truck).
    #[arg(long)]
    pub vehicle: Option<PathBuf>,
    /// Write every received and sent frame here, in candump -l format.
    #[arg(long)]
    pub log: Option<PathBuf>,
    /// Write the plant's outputs here as CSV (the columns of `hillsim sim`'s trace.csv), one
    /// row per transmitted cycle.
    #[arg(long)]
    pub trace: Option<PathBuf>,
    /// Plant step and tick period [s].
    #[arg(long, default_value_t = 0.001)]
    pub dt: f64,
    /// Ask for SCHED_FIFO priority N and locked memory for the physics thread.
    #[arg(long)]
    pub rt_priority: Option<i32>,
    /// What a silent input feeds the plant: hold-last (default) or safe (zero torque).
    #[arg(long, value_enum, default_value_t = TimeoutPolicy::HoldLast)]
    pub timeout_policy: TimeoutPolicy,
    /// Input timeout, in cycle times of the input's message.
    #[arg(long, default_value_t = hillsim::node::DEFAULT_TIMEOUT_CYCLES)]
    pub timeout_cycles: f64,
    /// Stop after this many seconds (default: run until Ctrl-C or SIGTERM).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Spin this many microseconds before each tick's deadline instead of sleeping (lower
    /// lateness, more CPU; 0 on a shared or emulated machine).
    #[arg(long, default_value_t = 100)]
    pub spin_us: u64,
    /// Open the interface for CAN FD frames.
    #[arg(long)]
    pub fd: bool,
    /// Where the plant's periodic messages are sent from: `tick` (the physics thread, right
    /// after the tick that made the values) or `thread` (a transmit thread of its own).
    #[arg(long, value_enum, default_value_t = TransmitMode::default())]
    pub transmit: TransmitMode,
}

/// Runs the command.
pub fn run(args: &RunArgs) -> anyhow::Result<Outcome> {
    if !(args.dt > 0.0 && args.dt <= 0.1) {
        return Err(refused(format!(
            "--dt {}: must be above 0 and at most 0.1 s",
            args.dt
        )));
    }
    if !(args.timeout_cycles > 0.0 && args.timeout_cycles.is_finite()) {
        return Err(refused("--timeout-cycles must be a positive number"));
    }
    let vehicle = match &args.vehicle {
        Some(p) => load_vehicle(p)?,
        None => VehicleParams::default(),
    };
    let mut bench = Bench::load(args.dbc.as_deref(), args.binding.as_deref(), vehicle)?;
    bench.policy = args.timeout_policy;
    bench.timeout_cycles = args.timeout_cycles;
    if !socketcan_available() {
        return Err(refused(format!(
            "cannot open {}: this kernel has no SocketCAN (socket(AF_CAN) fails with errno 97). \
             Run `hillsim demo` for the in-process bus, or scripts/vcan-vm.sh to get a vcan0 in a VM",
            args.interface
        )));
    }
    let runtime = io_runtime().context("cannot start the I/O runtime")?;
    runtime.block_on(run_async(args, bench))
}

async fn run_async(args: &RunArgs, bench: Bench) -> anyhow::Result<Outcome> {
    let bus = SocketCanBus::open(SocketCanConfig::new(&args.interface).with_fd(args.fd))
        .map_err(|e| refused(format!("cannot open {}: {e}", args.interface)))?;
    let log = match &args.log {
        Some(p) => match CandumpLog::create(
            p,
            &args.interface,
            WallClock::new(MonoTime::now(), SystemTime::now()),
        ) {
            Ok(l) => Some(l),
            Err(e) => return Err(refused(format!("cannot write {}: {e}", p.display()))),
        },
        None => None,
    };
    let (snap_tx, snap_rx) = mpsc::channel::<OutputSnapshot>();
    let trace = match &args.trace {
        Some(p) => match TraceWriter::create(p) {
            Ok(w) => Some((p.clone(), w)),
            Err(e) => return Err(refused(format!("cannot write {}: {e}", p.display()))),
        },
        None => None,
    };
    let tracer = std::thread::spawn(move || {
        let Some((path, mut w)) = trace else {
            for _ in snap_rx {}
            return Ok(());
        };
        for s in snap_rx {
            w.row(&snapshot_sample(&s))
                .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        }
        w.finish()
            .map(|_| ())
            .map_err(|e| format!("cannot write {}: {e}", path.display()))
    });
    eprintln!(
        "hillsim run: plant on {} (dt {} ms{}); Ctrl-C or SIGTERM stops it",
        args.interface,
        args.dt * 1e3,
        args.duration
            .map_or(String::new(), |d| format!(", for {d} s"))
    );
    let stop = hillsim::node::stop_signal(args.duration.map(hillsim::node::seconds));
    let cfg = NodeConfig {
        dt: Duration::from_secs_f64(args.dt),
        rt_priority: args.rt_priority,
        spin: Duration::from_micros(args.spin_us),
        transmit: args.transmit,
    };
    let mut session = Session::new(&bench, cfg).snapshots(snap_tx);
    if let Some(l) = &log {
        session = session.log(l.handle());
    }
    let outcome = session.run(bus, stop).await;
    let mut code = Outcome::Success;
    let outcome = match outcome {
        Ok(o) => Some(o),
        Err(e) => {
            eprintln!("error: {e}");
            code = Outcome::Failed;
            None
        }
    };
    if let Some(l) = log {
        match l.finish() {
            Ok(n) => eprintln!(
                "  log {}: {n} frames",
                args.log
                    .as_ref()
                    .map_or(String::new(), |p| p.display().to_string())
            ),
            Err(e) => {
                eprintln!("error: the log was not completed: {e}");
                code = Outcome::Failed;
            }
        }
    }
    match tracer.join() {
        Ok(Ok(())) => {}
        Ok(Err(e)) => {
            eprintln!("error: {e}");
            code = Outcome::Failed;
        }
        Err(_) => {
            eprintln!("error: the trace writer panicked");
            code = Outcome::Failed;
        }
    }
    if let Some(o) = outcome {
        out!("{}", telemetry_text(&o));
        outln!("TELEMETRY {}", telemetry_json(&o));
    }
    Ok(code)
}

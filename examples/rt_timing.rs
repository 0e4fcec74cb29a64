//! Timing benchmark driver for `scripts/bench-timing.sh` (tick lateness, input latency, period error).
//!
//! `rt_timing physics --seconds N [--rt-priority P] [--transmit tick|thread]` runs the plant
//! node exactly as `hillsim run` does (`hillsim::node::session`), on the in-process bus: the
//! plant core on the physics thread at 1 kHz, the receive task, and the plant's messages of
//! `dbc/hillsim.dbc` sent either from the physics thread right after each tick
//! (`--transmit tick`) or from a transmit thread of its own (`--transmit thread`). A stimulus
//! node sends EngineTorque and BrakePressure frames at random phases (gaps of 5 to 15 ms), as
//! ECUs would. With `--rt-priority P` the physics thread gets SCHED_FIFO P (and the transmit
//! thread P - 1). It prints tick lateness, step time, input-apply latency and the period error
//! of the 10 ms messages.
//!
//! `rt_timing tokio-interval --seconds N` is the baseline: the same plant stepped from a plain
//! `tokio::time::interval` of 1 ms, lateness measured against the instant each tick was
//! scheduled for.
//!
//! For a soak (`scripts/soak.sh`), `--report-every S` prints one `SOAK|` line every S seconds
//! while the node runs: `SOAK|elapsed_s|ticks|late_ticks|window_late_ticks|window_frames|
//! window_period_err_p99_us|window_period_err_max_us`, the late ticks as the loop counts them
//! (from the published snapshots) and the period error of the plant's 10 ms messages as a
//! monitor node on the bus sees them in that window; `--cycle S` repeats the scripted inputs
//! every S seconds, so a long run keeps passing through HOLD, the elastic zone and ROLL.
//!
//! Lines starting with `ROW|` are `ROW|run|metric|count|p50_us|p99_us|p99.9_us|max_us`, for the
//! script's table; other lines are notes for a person.

use std::collections::HashMap;
use std::hint::black_box;
use std::sync::mpsc;
use std::time::Duration;

use clap::{Parser, Subcommand};
use hillsim::bus::{CanRx, CanTx, Transport, VirtualBus};
use hillsim::codec::CanId;
use hillsim::ecu::MessageIo;
use hillsim::node::Bench;
use hillsim::node::NodeConfig;
use hillsim::node::OutputSnapshot;
use hillsim::node::TransmitMode;
use hillsim::node::{io_runtime, Session};
use hillsim::plant::{Drive, Inputs, Plant, VehicleParams};
use hillsim::rt::{LatencyHistogram, PreciseTimer};
use hillsim::time::MonoTime;

#[derive(Parser)]
struct Args {
    #[command(subcommand)]
    mode: Mode,
}

#[derive(Subcommand)]
enum Mode {
    /// The real-time core: physics thread, mailboxes, transmit scheduler.
    Physics {
        /// Run time [s].
        #[arg(long, default_value_t = 60.0)]
        seconds: f64,
        /// SCHED_FIFO priority for the physics thread (with mlockall).
        #[arg(long)]
        rt_priority: Option<i32>,
        /// Spin before each deadline [us].
        #[arg(long, default_value_t = 100)]
        spin_us: u64,
        /// Name of the run in the table.
        #[arg(long, default_value = "hillsim")]
        label: String,
        /// Where the plant's messages are sent from.
        #[arg(long, value_enum, default_value_t = TransmitMode::default())]
        transmit: TransmitMode,
        /// Print a `SOAK|` line every this many seconds (0: none).
        #[arg(long, default_value_t = 0.0)]
        report_every: f64,
        /// Repeat the scripted inputs every this many seconds (0: never).
        #[arg(long, default_value_t = 0.0)]
        cycle: f64,
    },
    /// Baseline: the plant stepped from a plain tokio::time::interval of 1 ms.
    TokioInterval {
        /// Run time [s].
        #[arg(long, default_value_t = 60.0)]
        seconds: f64,
    },
}

const DT: Duration = Duration::from_millis(1);

fn main() {
    match Args::parse().mode {
        Mode::Physics {
            seconds,
            rt_priority,
            spin_us,
            label,
            transmit,
            report_every,
            cycle,
        } => physics(
            seconds,
            Soak {
                report_every,
                cycle,
            },
            rt_priority,
            spin_us,
            transmit,
            &label,
        ),
        Mode::TokioInterval { seconds } => tokio_interval(seconds),
    }
}

fn row(run: &str, metric: &str, h: &LatencyHistogram) {
    let p = h.percentiles();
    let us = |ns: u64| ns as f64 / 1e3;
    println!(
        "ROW|{run}|{metric}|{}|{:.1}|{:.1}|{:.1}|{:.1}",
        p.count,
        us(p.p50_ns),
        us(p.p99_ns),
        us(p.p999_ns),
        us(p.max_ns)
    );
}

/// A drive torque ramp with the brake held for the first 5 s, so the plant runs through
/// HOLD, the elastic zone and ROLL (step cost differs between them).
fn scripted_inputs(t: f64) -> Inputs {
    Inputs {
        drive: Drive::Wheel((t * 1_500.0).min(9_500.0)),
        brake_pressure_bar: if t < 5.0 { 3.0 } else { 0.0 },
    }
}

/// The soak settings of a physics run.
struct Soak {
    report_every: f64,
    cycle: f64,
}

/// Prints a `SOAK|` line every `every` until `end`: late ticks from the snapshots, the period
/// error of the 10 ms messages (ids in `ids_10ms`) from `rx`.
async fn soak_monitor(
    mut rx: impl CanRx,
    snapshots: mpsc::Receiver<OutputSnapshot>,
    ids_10ms: Vec<CanId>,
    every: Duration,
    t0: MonoTime,
    end: MonoTime,
) {
    let mut last_seen: HashMap<CanId, MonoTime> = HashMap::new();
    let mut window = LatencyHistogram::new();
    let mut frames = 0u64;
    let (mut ticks, mut late, mut late_before) = (0u64, 0u64, 0u64);
    let mut next = t0.plus(every);
    let mut timer = PreciseTimer::new().expect("timerfd");
    loop {
        tokio::select! {
            f = rx.recv() => {
                let Some(f) = f else { return };
                let id = f.frame.id();
                if !ids_10ms.contains(&id) {
                    continue;
                }
                if let Some(prev) = last_seen.insert(id, f.t) {
                    let gap = f.t.saturating_since(prev) as i64;
                    window.record(gap.abs_diff(10_000_000));
                    frames += 1;
                }
            }
            r = timer.sleep_until(next) => {
                r.expect("timer");
                for s in snapshots.try_iter() {
                    ticks = s.ticks;
                    late = s.tick_overruns;
                }
                let p = window.percentiles();
                println!(
                    "SOAK|{:.1}|{ticks}|{late}|{}|{frames}|{:.1}|{:.1}",
                    next.saturating_since(t0) as f64 * 1e-9,
                    late - late_before,
                    p.p99_ns as f64 / 1e3,
                    p.max_ns as f64 / 1e3
                );
                late_before = late;
                window = LatencyHistogram::new();
                frames = 0;
                next = next.plus(every);
                // No sample at the end itself: the node is stopping then.
                if next >= end {
                    return;
                }
            }
        }
    }
}

fn physics(
    seconds: f64,
    soak: Soak,
    rt_priority: Option<i32>,
    spin_us: u64,
    transmit: TransmitMode,
    label: &str,
) {
    let bench = Bench::builtin(VehicleParams::default());
    let torque = MessageIo::new(
        &bench.db,
        "EngineTorque",
        &["EngineTorque", "EngTrqCounter"],
    )
    .expect("EngineTorque in dbc/hillsim.dbc");
    let brake = MessageIo::new(
        &bench.db,
        "BrakePressure",
        &["RearBrakePressure", "BrkPrsCounter"],
    )
    .expect("BrakePressure in dbc/hillsim.dbc");
    let cfg = NodeConfig {
        rt_priority,
        spin: Duration::from_micros(spin_us),
        transmit,
        ..NodeConfig::with_dt(DT)
    };
    let runtime = io_runtime().expect("tokio runtime");
    let run = Duration::from_secs_f64(seconds);
    let ids_10ms: Vec<CanId> = bench
        .tx_messages()
        .iter()
        .filter(|m| m.period_ns == 10_000_000)
        .map(|m| m.bound.message().id)
        .collect();
    let (snap_tx, snap_rx) = mpsc::channel();
    let (outcome, published) = runtime.block_on(async move {
        let bus = VirtualBus::new();
        let (stim_tx, mut stim_rx) = bus.node("stimulus").split();
        let t0 = MonoTime::now();
        let end = t0.plus(run);
        let monitor = (soak.report_every > 0.0).then(|| {
            let (_, rx) = bus.node("monitor").split();
            let every = Duration::from_secs_f64(soak.report_every);
            tokio::spawn(soak_monitor(rx, snap_rx, ids_10ms, every, t0, end))
        });
        // Inputs at random phases: gaps of 5 to 15 ms with nanosecond jitter, so arrivals
        // fall uniformly over the 1 ms tick. The plant's own frames are drained.
        let writer = tokio::spawn(async move {
            let mut timer = PreciseTimer::new().expect("timerfd");
            let mut next = MonoTime::now();
            let mut sent = 0u64;
            while next < end {
                next = next.plus_ns(rand::random_range(5_000_000..15_000_000));
                timer.sleep_until(next).await.expect("timer");
                while stim_rx.try_recv().is_some() {}
                let mut t = next.saturating_since(t0) as f64 * 1e-9;
                if soak.cycle > 0.0 {
                    t %= soak.cycle;
                }
                let inputs = scripted_inputs(t);
                let counter = (sent / 2 % 16) as f64;
                let frame = if sent.is_multiple_of(2) {
                    let Drive::Wheel(m) = inputs.drive else {
                        unreachable!("scripted as wheel torque")
                    };
                    let t_in = hillsim::plant::transmission_torque(&VehicleParams::default(), m);
                    torque.encode(&[t_in, counter])
                } else {
                    brake.encode(&[inputs.brake_pressure_bar, counter])
                };
                if let Some(f) = frame {
                    if stim_tx.send(&f).is_ok() {
                        sent += 1;
                    }
                }
            }
            sent
        });
        let mut session = Session::new(&bench, cfg);
        if monitor.is_some() {
            session = session.snapshots(snap_tx);
        }
        let outcome = session
            .run(bus.node("plant"), tokio::time::sleep(run))
            .await
            .expect("plant node");
        if let Some(m) = monitor {
            m.abort();
        }
        (outcome, writer.await.expect("writer task"))
    });
    match &outcome.rt_refused {
        Some(e) => println!("WARNING: {label}: {e}"),
        None if rt_priority.is_some() => println!(
            "note: {label}: SCHED_FIFO {} and mlockall granted",
            rt_priority.unwrap_or_default()
        ),
        None => println!("note: {label}: normal priority (no --rt-priority)"),
    }
    println!("note: {label}: transmit {transmit:?}, {published} input frames sent");
    let report = &outcome.loop_report;
    let dt_ns = DT.as_nanos() as u64;
    println!(
        "note: {label}: {} ticks, {} late (> 1 ms), {} overdue (caught up), {} skipped, \
         longest late run {}; {} inputs applied, {} overwritten unread, \
         {} applied more than 1 dt after arrival",
        report.ticks,
        report.late_ticks,
        report.overdue_ticks,
        report.skipped_ticks,
        report.longest_late_run,
        report.inputs_applied,
        report.inputs_overwritten,
        report.apply_latency.count_above(dt_ns)
    );
    row(label, "tick lateness, woken ticks", &report.wake_lateness);
    row(label, "tick lateness, all (catch-up too)", &report.lateness);
    row(label, "step time (input+step+output)", &report.step_time);
    row(
        label,
        "input arrival -> applying tick",
        &report.apply_latency,
    );
    let mut all = LatencyHistogram::new();
    for m in &outcome.tx.messages {
        if m.period == Duration::from_millis(10) {
            all.merge(&m.period_error);
        }
        println!(
            "note: {label}: {} sent {}, failed {}, skipped {}",
            m.name, m.sent, m.failed, m.skipped
        );
    }
    row(label, "10 ms tx period error", &all);
}

fn tokio_interval(seconds: f64) {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .expect("tokio runtime");
    let lateness = rt.block_on(async {
        let mut plant = Plant::new(VehicleParams::default()).expect("default vehicle");
        let mut h = LatencyHistogram::new();
        // Burst, tokio's default: a plain interval as one would first write it.
        let mut interval = tokio::time::interval(DT);
        let ticks = (seconds / DT.as_secs_f64()) as u64;
        let t0 = interval.tick().await;
        for k in 1..=ticks {
            let scheduled = interval.tick().await;
            let now = tokio::time::Instant::now();
            h.record(u64::try_from((now - scheduled).as_nanos()).unwrap_or(u64::MAX));
            let t = (scheduled - t0).as_secs_f64();
            black_box(plant.step(&scripted_inputs(t), DT.as_secs_f64()));
            black_box(k);
        }
        h
    });
    row("tokio::time::interval", "tick lateness", &lateness);
}

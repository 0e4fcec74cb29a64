//! Timing benchmark driver for `scripts/bench-timing.sh` (issue 4, item 8).
//!
//! `rt_timing physics --seconds N [--rt-priority P]` runs the real-time core as `hillsim run`
//! will: the real plant on the physics thread at 1 kHz, a tokio I/O thread that writes inputs
//! into the mailbox at random phases (as received frames would arrive) and transmits three
//! 10 ms messages through the transmit scheduler, each built from the output mailbox. With
//! `--rt-priority P` the physics thread gets SCHED_FIFO P and the I/O thread P - 1. It prints
//! tick lateness, step time, input-apply latency and period error.
//!
//! `rt_timing tokio-interval --seconds N` is the baseline: the same plant stepped from a plain
//! `tokio::time::interval` of 1 ms, lateness measured against the instant each tick was
//! scheduled for.
//!
//! Lines starting with `ROW|` are `ROW|run|metric|count|p50_us|p99_us|p99.9_us|max_us`, for the
//! script's table; other lines are notes for a person.

use std::hint::black_box;

use hillsim::time::MonoTime;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Duration;

use clap::{Parser, Subcommand};
use hillsim::plant::{Drive, Inputs, Plant, VehicleParams};
use hillsim::rt::{
    mailbox, LatencyHistogram, LoopConfig, PeriodicMessage, PlantInputs, PlantPhysics,
    PreciseTimer, RealTimeLoop, Snapshot, TxScheduler,
};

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
        } => physics(seconds, rt_priority, spin_us, &label),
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

fn physics(seconds: f64, rt_priority: Option<i32>, spin_us: u64, label: &str) {
    let plant = PlantPhysics::new(Plant::new(VehicleParams::default()).expect("default vehicle"));
    let (mut in_tx, in_rx) = mailbox(PlantInputs::default());
    let (out_tx, mut out_rx) = mailbox(Snapshot::initial(&plant));
    let cfg = LoopConfig {
        spin: Duration::from_micros(spin_us),
        rt_priority,
        ..LoopConfig::with_dt(DT)
    };
    let stop = Arc::new(AtomicBool::new(false));
    let running = RealTimeLoop::spawn(cfg, plant, in_rx, out_tx, stop).expect("spawn physics");
    match running.rt_outcome() {
        None => println!("note: {label}: normal priority (no --rt-priority)"),
        Some(Ok(())) => println!(
            "note: {label}: SCHED_FIFO {} and mlockall granted",
            rt_priority.unwrap_or_default()
        ),
        Some(Err(e)) => println!("WARNING: {label}: {e}"),
    }

    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .expect("tokio runtime");
    let run = Duration::from_secs_f64(seconds);
    // The I/O thread (this one: the runtime is current-thread) one priority below physics, so
    // that transmissions are not delayed by ordinary processes either.
    if let Some(p) = rt_priority {
        match hillsim::rt::request_realtime(p - 1) {
            Ok(()) => println!("note: {label}: I/O thread on SCHED_FIFO {}", p - 1),
            Err(e) => println!("WARNING: {label}: I/O thread: {e}"),
        }
    }
    let tx_report = rt.block_on(async move {
        let t0 = MonoTime::now();
        let end = t0.plus(run);
        // Inputs at random phases: gaps of 5 to 15 ms with nanosecond jitter, so arrivals
        // fall uniformly over the 1 ms tick.
        let writer = tokio::spawn(async move {
            let mut timer = PreciseTimer::new().expect("timerfd");
            let mut next = MonoTime::now();
            while next < end {
                next = next.plus_ns(rand::random_range(5_000_000..15_000_000));
                timer.sleep_until(next).await.expect("timer");
                let t = next.saturating_since(t0) as f64 * 1e-9;
                in_tx.publish(PlantInputs {
                    inputs: scripted_inputs(t),
                    ..PlantInputs::default()
                });
            }
            in_tx.published()
        });
        let sched = TxScheduler::new(
            ["WheelSpeeds", "BodyMotion", "PlantState"]
                .iter()
                .enumerate()
                .map(|(i, name)| PeriodicMessage {
                    name: (*name).into(),
                    period: Duration::from_millis(10),
                    offset: Duration::from_millis(2 * i as u64),
                })
                .collect(),
        )
        .expect("schedule");
        let stop = tokio::time::sleep(run);
        let report = sched
            .run(t0.plus(Duration::from_millis(5)), stop, |i, _ideal| {
                // Stands in for the codec: pack the latest outputs into a frame payload.
                let s = out_rx.poll().latest.value;
                let o = s.output.outputs;
                let v = [o.omega_front, o.x, o.t][i];
                let mut payload = [0u8; 8];
                payload[..4].copy_from_slice(&((v * 1e3) as i32).to_le_bytes());
                payload[4..].copy_from_slice(&(s.tick_index as u32).to_le_bytes());
                black_box(payload);
                true
            })
            .await
            .expect("transmit scheduler");
        let published = writer.await.expect("writer task");
        println!("note: {label}: {published} inputs published");
        report
    });
    let report = running.stop_and_join();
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
    for m in &tx_report.messages {
        all.merge(&m.period_error);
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

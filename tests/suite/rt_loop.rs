//! The physics thread on CLOCK_MONOTONIC: absolute deadlines (no drift), inputs reach the
//! plant through the mailbox, every tick is measured. Timing bounds here are deliberately
//! loose (a loaded CI machine must not flake); the figures are measured by
//! `scripts/bench-timing.sh`.

use hillsim::time::{MonoTime, MonotonicClock};
use std::time::Duration;

use hillsim::node::Bench;
use hillsim::node::LatestInputs;
use hillsim::node::PlantCore;
use hillsim::node::{InputTimeouts, TimeoutPolicy};
use hillsim::plant::transmission_torque;
use hillsim::plant::VehicleParams;
use hillsim::rt::{mailbox, LoopConfig, Physics, RealTimeLoop, Shutdown, Snapshot, TickLoop};

/// Records the time of each step into storage allocated up front.
struct Recorder {
    times: Vec<MonoTime>,
}

impl Recorder {
    fn with_capacity(n: u64) -> Self {
        Recorder {
            times: Vec::with_capacity(n as usize),
        }
    }
}

impl Physics for Recorder {
    type Input = u64;
    type Output = usize;

    fn step(&mut self, _input: &u64, _now: MonoTime, _dt: f64) {
        if self.times.len() < self.times.capacity() {
            self.times.push(MonoTime::now());
        }
    }

    fn output(&self) -> usize {
        self.times.len()
    }
}

#[test]
fn the_thread_ends_at_its_last_absolute_deadline() {
    // 2,000 ticks at 0.5 ms. A loop sleeping a relative 0.5 ms after each step would drift by
    // its per-tick overhead times 2,000; on absolute deadlines the end is start + 2,000 dt
    // plus the last tick's lateness only.
    let n = 2_000u64;
    let physics = Recorder::with_capacity(n);
    let (_tx, rx) = mailbox(0u64);
    let (otx, mut orx) = mailbox(Snapshot::initial(&physics));
    let cfg = LoopConfig {
        max_ticks: Some(n),
        ..LoopConfig::with_dt(Duration::from_micros(500))
    };
    let t0 = MonoTime::now();
    let running = RealTimeLoop::spawn(cfg, physics, rx, otx, Shutdown::new()).expect("spawn");
    assert!(running.rt_outcome().is_none(), "no priority was asked for");
    let report = running.join();
    let elapsed = MonoTime::now().saturating_since(t0);
    // The first deadline is one dt after the start, the last (index n - 1) n dt after it.
    let ideal = n * 500_000;
    assert_eq!(report.ticks + report.skipped_ticks, n);
    assert_eq!(report.lateness.count(), report.ticks);
    let last = orx.poll().latest.value;
    assert_eq!((last.tick_index, last.steps), (n - 1, report.ticks));
    assert!(
        elapsed >= ideal,
        "ended before its last deadline: {elapsed} ns"
    );
    // On absolute deadlines the end is the last deadline plus that tick's lateness (at most
    // the largest lateness seen), plus thread start and join: no per-tick drift. A relative
    // sleep would add its overhead 2,000 times. The slack allows for a loaded CI machine.
    let max_late = report.lateness.percentiles().max_ns;
    assert!(
        elapsed < ideal + max_late + 100_000_000,
        "took {elapsed} ns for {n} ticks (largest lateness {max_late} ns)"
    );
}

#[test]
fn wake_times_stay_on_the_grid() {
    let n = 500u64;
    let dt_ns = 1_000_000u64;
    let (_tx, rx) = mailbox(0u64);
    let physics = Recorder::with_capacity(n);
    let (otx, _orx) = mailbox(Snapshot::initial(&physics));
    let cfg = LoopConfig {
        max_ticks: Some(n),
        ..LoopConfig::default()
    };
    // The same loop as the physics thread, run here to get the recorder back.
    let mut tl = TickLoop::new(cfg, MonotonicClock, physics, rx, otx);
    let start = tl.deadline(0);
    while !tl.finished() {
        tl.tick();
    }
    let report = tl.report().clone();
    let times = &tl.physics().times;
    assert_eq!(times.len() as u64, report.ticks);
    if report.skipped_ticks == 0 {
        for (k, t) in times.iter().enumerate() {
            assert!(*t >= start.plus_ns(k as u64 * dt_ns), "tick {k} ran early");
        }
        // No drift: the last tick is no further off its deadline than a stall allows
        // (loose: 50 ms).
        let off = times
            .last()
            .unwrap()
            .saturating_since(start.plus_ns((n - 1) * dt_ns));
        assert!(off < 50_000_000, "last tick {off} ns off its deadline");
    } else {
        // Only when the machine starved the loop for over 10 ms; the exact grid under skips
        // is checked in rt_virtual.
        eprintln!(
            "NOTE: {} ticks skipped on this loaded machine; checked counts only",
            report.skipped_ticks
        );
        assert_eq!(report.ticks + report.skipped_ticks, n);
    }
}

/// The plant core of the bench, as the physics thread steps it.
fn plant_core() -> PlantCore {
    let bench = Bench::builtin(VehicleParams::default());
    let timeouts = InputTimeouts::new(&bench.db, &bench.binding, 1e6, MonoTime::now());
    PlantCore::new(bench.vehicle, timeouts, TimeoutPolicy::HoldLast).unwrap()
}

#[test]
fn plant_inputs_reach_the_plant_through_the_mailbox() {
    let plant = plant_core();
    let (mut tx, rx) = mailbox(LatestInputs::default());
    let (otx, mut orx) = mailbox(Snapshot::initial(&plant));
    let running =
        RealTimeLoop::spawn(LoopConfig::default(), plant, rx, otx, Shutdown::new()).unwrap();
    let now = MonoTime::now();
    tx.publish(LatestInputs {
        engine_torque: transmission_torque(&VehicleParams::default(), 9_500.0),
        torque_at: Some(now),
        brake_pressure: 0.0,
        brake_at: Some(now),
        ..LatestInputs::default()
    });
    std::thread::sleep(Duration::from_millis(300));
    let s = orx.poll().latest.value;
    let report = running.stop_and_join();
    assert!(s.steps > 50, "only {} steps in 300 ms", s.steps);
    assert!(
        s.output.outputs.m_k > 9_000.0,
        "torque {}",
        s.output.outputs.m_k
    );
    assert!(
        s.output.outputs.x > 0.0,
        "the plant moved: x = {}",
        s.output.outputs.x
    );
    assert_eq!(report.inputs_applied, 1);
    let lat = report.apply_latency_percentiles();
    assert_eq!(lat.count, 1);
    // Loose: within 100 ms (the goal, the next tick, is measured by the benchmark).
    assert!(lat.max_ns < 100_000_000, "applied after {} ns", lat.max_ns);
}

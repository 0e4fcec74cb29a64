//! The tick loop in virtual time: deterministic runs, inputs applied on the next tick, and the
//! catch-up policy of the `rt` module doc under injected slow steps.

use std::time::Duration;

use hillsim::time::{MonoTime, VirtualClock};

use hillsim::node::Bench;
use hillsim::node::PlantCore;
use hillsim::node::{BenchCommand, LatestInputs};
use hillsim::node::{InputTimeouts, TimeoutPolicy};
use hillsim::plant::transmission_torque;
use hillsim::plant::VehicleParams;
use hillsim::rt::{mailbox, LoopConfig, Physics, Snapshot, VirtualLoop};

const MS: u64 = 1_000_000;

/// A physics that counts steps and can make chosen steps take (virtual) time.
struct SlowAt {
    clock: VirtualClock,
    slow: Vec<(u64, Duration)>,
    steps: u64,
    last_input: u64,
}

impl Physics for SlowAt {
    type Input = u64;
    type Output = (u64, u64);

    fn step(&mut self, input: &u64, _now: MonoTime, _dt: f64) {
        self.steps += 1;
        self.last_input = *input;
        for (at, d) in &self.slow {
            if *at == self.steps {
                self.clock.advance(*d);
            }
        }
    }

    fn output(&self) -> (u64, u64) {
        (self.steps, self.last_input)
    }
}

fn slow_loop(slow: Vec<(u64, Duration)>, max_ticks: u64) -> (VirtualLoop<SlowAt>, Vec<u64>) {
    let clock = VirtualClock::default();
    let physics = SlowAt {
        clock: clock.clone(),
        slow,
        steps: 0,
        last_input: 0,
    };
    let (_tx, rx) = mailbox(0u64);
    let (otx, _orx) = mailbox(Snapshot::initial(&physics));
    let cfg = LoopConfig {
        max_ticks: Some(max_ticks),
        ..LoopConfig::default()
    };
    let mut vl = VirtualLoop::with_clock(cfg, clock, physics, rx, otx);
    let mut indices = Vec::new();
    while !vl.finished() {
        indices.push(vl.tick().tick_index);
    }
    (vl, indices)
}

#[test]
fn a_short_stall_is_caught_up_back_to_back() {
    // Step 10 takes 3.5 ms: deadlines 11, 12, 13 pass during it and run back-to-back,
    // 2.5, 1.5 and 0.5 ms late; the first two are over the 1 ms threshold.
    let (vl, indices) = slow_loop(vec![(10, Duration::from_micros(3_500))], 30);
    let r = vl.report();
    assert_eq!(
        indices,
        (0..30).collect::<Vec<_>>(),
        "every deadline executed, in order"
    );
    assert_eq!((r.ticks, r.skipped_ticks, r.late_ticks), (30, 0, 2));
    assert_eq!(r.longest_late_run, 2);
    // Ticks 11, 12, 13 were overdue (not waited for); the others woke exactly on time.
    assert_eq!(r.overdue_ticks, 3);
    let w = r.wake_lateness.percentiles();
    assert_eq!((w.count, w.max_ns), (27, 0));
    let p = r.lateness_percentiles();
    assert_eq!(p.count, 30);
    assert!(
        (2_475_000..=2_500_000).contains(&p.max_ns),
        "max lateness {}",
        p.max_ns
    );
    // Back on the grid: the clock stands at the last deadline.
    assert_eq!(vl.now(), MonoTime::from_nanos(30 * MS));
}

#[test]
fn a_long_stall_skips_all_but_max_catch_up_ticks_and_reports_the_lag() {
    // Step 51 (tick index 50) takes 25.5 ms: deadlines 51..=75 pass during it. Ten are kept
    // (66..=75) and run back-to-back, fifteen (51..=65) are skipped.
    let (vl, indices) = slow_loop(vec![(51, Duration::from_micros(25_500))], 100);
    let r = vl.report();
    let mut expected: Vec<u64> = (0..=50).collect();
    expected.extend(66..100);
    assert_eq!(indices, expected);
    assert_eq!(r.skipped_ticks, 15);
    assert_eq!(r.ticks, 85);
    // 66..=74 are 9.5 .. 1.5 ms late; 75 is 0.5 ms late, under the threshold.
    assert_eq!(r.late_ticks, 9);
    assert_eq!(r.longest_late_run, 9);
    assert_eq!(r.overdue_ticks, 10);
    let p = r.lateness_percentiles();
    assert!(
        (9_400_000..=9_500_000).contains(&p.max_ns),
        "max {}",
        p.max_ns
    );
    // The deadline grid is unchanged: the last tick is at start + 100 ms exactly.
    assert_eq!(vl.now(), MonoTime::from_nanos(100 * MS));
    let text = r.to_string();
    assert!(
        text.contains("85 at 1ms: 9 late, 10 caught up, 15 skipped (plant 0.015 s behind"),
        "{text}"
    );
    // Plant time lags wall time by the skipped ticks.
    let (steps, _) = vl.physics().output();
    assert_eq!(steps, 85);
}

#[test]
fn max_catch_up_zero_skips_every_overdue_tick() {
    let clock = VirtualClock::default();
    let physics = SlowAt {
        clock: clock.clone(),
        slow: vec![(5, Duration::from_micros(4_200))],
        steps: 0,
        last_input: 0,
    };
    let (_tx, rx) = mailbox(0u64);
    let (otx, mut orx) = mailbox(Snapshot::initial(&physics));
    let cfg = LoopConfig {
        max_ticks: Some(20),
        max_catch_up: 0,
        ..LoopConfig::default()
    };
    let mut vl = VirtualLoop::with_clock(cfg, clock, physics, rx, otx);
    vl.run_ticks(100, |_| ());
    let r = vl.report();
    // Deadlines 5..=8 pass during step 5 (index 4, deadline 5 ms; done at 9.2 ms).
    assert_eq!((r.ticks, r.skipped_ticks, r.late_ticks), (16, 4, 0));
    let last = orx.poll().latest.value;
    assert_eq!(
        (last.tick_index, last.steps, last.skipped_ticks),
        (19, 16, 4)
    );
}

#[test]
fn an_input_published_between_ticks_is_applied_by_the_next_tick() {
    let clock = VirtualClock::default();
    let physics = SlowAt {
        clock: clock.clone(),
        slow: vec![],
        steps: 0,
        last_input: 0,
    };
    let (mut tx, rx) = mailbox(0u64);
    let (otx, mut orx) = mailbox(Snapshot::initial(&physics));
    let mut vl = VirtualLoop::with_clock(LoopConfig::default(), clock, physics, rx, otx);
    for k in 1..=50u64 {
        if k.is_multiple_of(5) {
            tx.publish_at(k, vl.now());
        }
        let s = vl.tick();
        let expected = k - k % 5;
        assert_eq!(
            s.output.1, expected,
            "tick {k} applies the value published before it"
        );
        assert_eq!(
            orx.poll().latest.value,
            s,
            "the output mailbox holds the tick's snapshot"
        );
    }
    let r = vl.report();
    assert_eq!(r.inputs_applied, 10);
    let p = r.apply_latency_percentiles();
    assert_eq!(
        (p.count, p.max_ns),
        (10, MS),
        "published at a tick, applied one dt later"
    );
}

/// A scripted run of the real plant core with torque, brake and commands through the mailbox.
fn scripted_run() -> Vec<String> {
    let bench = Bench::builtin(VehicleParams::default());
    let timeouts = InputTimeouts::new(&bench.db, &bench.binding, 1e6, MonoTime::ZERO);
    let plant = PlantCore::new(bench.vehicle.clone(), timeouts, TimeoutPolicy::HoldLast).unwrap();
    let (mut tx, rx) = mailbox(LatestInputs::default());
    let (otx, mut orx) = mailbox(Snapshot::initial(&plant));
    let cfg = LoopConfig {
        max_ticks: Some(6_000),
        ..LoopConfig::default()
    };
    let mut vl = VirtualLoop::new(cfg, plant, rx, otx);
    let mut trace = Vec::new();
    let mut k = 0u64;
    while !vl.finished() {
        if k.is_multiple_of(10) {
            let t = k as f64 * 1e-3;
            let now = vl.now();
            let mut inp = LatestInputs {
                engine_torque: transmission_torque(&bench.vehicle, (t * 2_000.0).min(9_500.0)),
                torque_at: Some(now),
                brake_pressure: if t < 3.0 { 3.0 } else { 0.0 },
                brake_at: Some(now),
                ..LatestInputs::default()
            };
            if (4.0..4.1).contains(&t) {
                inp.command = BenchCommand::Pause;
                inp.command_seq = 1;
            } else if t >= 4.1 {
                inp.command = BenchCommand::Resume;
                inp.command_seq = 2;
            }
            tx.publish_at(inp, now);
        }
        vl.tick();
        trace.push(format!("{:?}", orx.poll().latest.value));
        k += 1;
    }
    let last = orx.poll().latest.value.output;
    assert!(
        last.outputs.x > 0.05,
        "the plant moved uphill: x = {}",
        last.outputs.x
    );
    assert!(!last.paused);
    assert_eq!(last.ticks, 6_000);
    // 100 ms paused: plant time is 0.1 s behind the tick count.
    assert!(
        (last.outputs.t - 5.9).abs() < 1e-9,
        "plant time {}",
        last.outputs.t
    );
    trace
}

#[test]
fn virtual_time_runs_are_bit_identical() {
    let a = scripted_run();
    let b = scripted_run();
    assert_eq!(a.len(), 6_000);
    // Debug prints every f64 in its shortest round-trip form, so equal text is equal bits.
    for (i, (x, y)) in a.iter().zip(&b).enumerate() {
        assert_eq!(x, y, "runs differ at tick {i}");
    }
}

//! Every documented fault kind executed in virtual time: `drop` (every n-th), `delay` (fixed,
//! received and sent; with jitter), `corrupt` (flip_bits, wrong_length, bad_counter),
//! `tx_outage`, `silence` and `freeze`. Each scenario is a TOML string run lock-step with the
//! built-in engine and brake ECUs; the fault account (`FaultFiring`: count, first and last
//! time) is checked exactly, derived from the bus cycle (10 ms, PlantClock 100 ms), the 1 ms
//! tick and the scenario's window, and the plant's reaction is the one the fault must cause
//! (a timeout raised, a counter gap counted, a frame refused, publishing stopped and resumed).
//!
//! Owns these scenarios and their derivations. It must not restate the verdicts
//! (`testing_verdicts.rs`) or the parsing of fault entries (`testing_parse.rs`).
//!
//! Timing the derivations rest on: the ECUs send at 0, 10, 20 ... ms; the plant receives a
//! frame in the tick it was sent in (lock-step); a fault window counts the frames it sees from
//! its own first frame; a held-back frame is handed over in the first tick at or after its due
//! time, which for a 1 ms tick is the due time rounded up to the millisecond.

use std::path::Path;

use hillsim::bus::Frame;
use hillsim::config::parse_test_scenario;
use hillsim::ecu::EcuNode;
use hillsim::node::Bench;
use hillsim::node::TimeoutState;
use hillsim::node::{run_lockstep, LockstepConfig, LockstepReport};
use hillsim::node::{FaultInjector, SplitMix64};
use hillsim::node::{LatestInputs, MessageRxCounts};
use hillsim::sim::FaultFiring;
use hillsim::testing::record_virtual;
use hillsim::testing::{builtin_brake_of, engine_of};
use hillsim::time::MonoTime;

const BRAKE_PRESSURE: u32 = 0x101;
const WHEEL_SPEEDS: u32 = 0x200;
const BODY_MOTION: u32 = 0x201;
const PLANT_STATE: u32 = 0x202;
const PLANT_CLOCK: u32 = 0x203;
const PLANT_IDS: [u32; 4] = [WHEEL_SPEEDS, BODY_MOTION, PLANT_STATE, PLANT_CLOCK];

/// 3 s at 1 ms, the safe law holding the truck while the transmission torque ramps.
fn scenario(seed: u64, faults: &str) -> String {
    format!(
        r#"name = "fault"
duration_s = 3.0
dt_s = 0.001
seed = {seed}
[torque]
kind = "transmission"
points = [[0.0, 0.0], [3.0, 150.0]]
[ecu]
kind = "builtin"
law = "safe"
[[assert]]
kind = "max_rollback_m"
limit = 0.05
{faults}"#
    )
}

/// One tick as the test sees it.
struct Tick {
    /// Tick time [ms] (ticks are on the millisecond).
    ms: u64,
    latest: LatestInputs,
    timeouts: TimeoutState,
    /// Frames on the bus in the tick (as sent, before the plant's faults on reception).
    frames: Vec<(u32, Frame)>,
}

struct Run {
    firings: Vec<FaultFiring>,
    report: LockstepReport,
    ticks: Vec<Tick>,
}

impl Run {
    fn rx(&self, name: &str) -> MessageRxCounts {
        self.report
            .rx
            .by_message
            .iter()
            .find(|(n, _)| n == name)
            .unwrap_or_else(|| panic!("no rx counts for {name}"))
            .1
            .clone()
    }

    fn sent(&self, name: &str) -> u64 {
        self.report
            .tx_sent
            .iter()
            .find(|(n, _)| n == name)
            .unwrap()
            .1
    }

    /// (count, first [ms], last [ms]) of fault `i`.
    fn fired(&self, i: usize) -> (u64, Option<u64>, Option<u64>) {
        let f = &self.firings[i];
        let ms = |t: Option<f64>| t.map(|s| (s * 1e3).round() as u64);
        (f.count, ms(f.first_s), ms(f.last_s))
    }

    /// Times [ms] a frame of `id` appeared on the bus.
    fn on_bus(&self, id: u32) -> Vec<u64> {
        self.ticks
            .iter()
            .flat_map(|t| t.frames.iter().filter(|(i, _)| *i == id).map(|_| t.ms))
            .collect()
    }

    /// The frames of `id` sent on the bus, with their time [ms].
    fn sent_frames(&self, id: u32) -> Vec<(u64, Frame)> {
        self.ticks
            .iter()
            .flat_map(|t| {
                t.frames
                    .iter()
                    .filter(|(i, _)| *i == id)
                    .map(|(_, f)| (t.ms, *f))
            })
            .collect()
    }

    /// Ticks [ms] at which an input was flagged as timed out.
    fn timed_out(&self, which: impl Fn(&TimeoutState) -> bool) -> Vec<u64> {
        self.ticks
            .iter()
            .filter(|t| which(&t.timeouts))
            .map(|t| t.ms)
            .collect()
    }

    /// Arrival stamps [ns] of the frames the plant accepted for one input, from the change of
    /// its `*_at` stamp tick by tick.
    fn accepted_ns(&self, at: impl Fn(&LatestInputs) -> Option<MonoTime>) -> Vec<u64> {
        let mut out = Vec::new();
        let mut last = None;
        for t in &self.ticks {
            let a = at(&t.latest);
            if let Some(stamp) = a.filter(|_| a != last) {
                out.push(stamp.as_nanos());
            }
            last = a;
        }
        out
    }

    /// As [`Run::accepted_ns`], in whole milliseconds.
    fn accepted_ms(&self, at: impl Fn(&LatestInputs) -> Option<MonoTime>) -> Vec<u64> {
        let ns = self.accepted_ns(at);
        assert!(ns.iter().all(|n| n % 1_000_000 == 0), "stamps off the ms");
        ns.iter().map(|n| n / 1_000_000).collect()
    }
}

fn torque_at(l: &LatestInputs) -> Option<MonoTime> {
    l.torque_at
}

fn brake_at(l: &LatestInputs) -> Option<MonoTime> {
    l.brake_at
}

fn run(seed: u64, faults: &str) -> Run {
    let text = scenario(seed, faults);
    let s = parse_test_scenario(&text, Path::new("fault.toml")).unwrap_or_else(|e| panic!("{e}"));
    let bench = Bench::builtin(s.vehicle.clone());
    let mut ecus: Vec<Box<dyn EcuNode>> = vec![
        Box::new(engine_of(&s, &bench).unwrap()),
        Box::new(builtin_brake_of(&s, &bench).unwrap().unwrap()),
    ];
    let mut injector = FaultInjector::new(&bench.db, &s.faults, s.seed).unwrap();
    let cfg = LockstepConfig {
        dt_s: s.dt_s,
        duration_s: s.duration_s,
    };
    let mut ticks = Vec::new();
    let report = run_lockstep(&bench, &mut ecus, cfg, &mut injector, None, |v| {
        ticks.push(Tick {
            ms: v.t.as_nanos() / 1_000_000,
            latest: *v.latest,
            timeouts: v.snapshot.timeouts,
            frames: v
                .frames
                .iter()
                .map(|f| (f.frame.id().id, f.frame))
                .collect(),
        });
    })
    .unwrap();
    assert_eq!(ticks.len(), 3000);
    Run {
        firings: injector.firings(),
        report,
        ticks,
    }
}

/// 10 ms frames sent in [from, to) ms: from, from + 10, ...
fn cycle(from: u64, to: u64) -> Vec<u64> {
    (from..to).step_by(10).collect()
}

#[test]
fn without_faults_every_input_frame_is_accepted_in_sequence() {
    // The baseline the fault scenarios differ from: 300 frames of each input in 3 s, no
    // counter anomaly, no timeout, every plant message published on its cycle.
    let r = run(1, "");
    for name in ["EngineTorque", "BrakePressure"] {
        let c = r.rx(name);
        assert_eq!(
            (
                c.accepted,
                c.counter_gaps,
                c.counter_repeats,
                c.wrong_length
            ),
            (300, 0, 0, 0),
            "{name}"
        );
    }
    assert!(r.timed_out(|t| t.torque || t.brake).is_empty());
    assert_eq!(r.on_bus(WHEEL_SPEEDS), cycle(0, 3000));
    assert_eq!(
        r.on_bus(PLANT_CLOCK),
        (0..3000).step_by(100).collect::<Vec<_>>()
    );
}

#[test]
fn drop_every_nth_drops_exactly_those_frames_and_each_leaves_a_counter_gap() {
    // Window [1, 2) s sees the 100 EngineTorque frames at 1000, 1010, ... 1990 ms; every 4th
    // of them (the 4th, 8th, ... 100th) is dropped: 25 frames, the first at 1030 ms, the last
    // at 1990 ms. A lost frame is a 20 ms gap, under the 30 ms timeout (3 cycles): no timeout,
    // but the next frame's rolling counter skips one: one counter gap per drop.
    let r = run(
        1,
        r#"[[fault]]
kind = "drop"
message = "EngineTorque"
every_nth = 4
from_s = 1.0
to_s = 2.0
"#,
    );
    assert_eq!(r.fired(0), (25, Some(1030), Some(1990)));
    let c = r.rx("EngineTorque");
    assert_eq!(
        (c.accepted, c.counter_gaps, c.counter_repeats),
        (275, 25, 0)
    );
    let dropped: Vec<u64> = (1030..2000).step_by(40).collect();
    let expected: Vec<u64> = cycle(0, 3000)
        .into_iter()
        .filter(|t| !dropped.contains(t))
        .collect();
    assert_eq!(r.accepted_ms(torque_at), expected);
    assert!(r.timed_out(|t| t.torque).is_empty());
    // The other input is untouched.
    assert_eq!(r.rx("BrakePressure").counter_gaps, 0);
}

#[test]
fn a_fixed_delay_on_a_received_message_raises_its_timeout_and_reorders_at_the_end() {
    // BrakePressure delayed 25 ms in [1, 2) s: the 100 frames of the window are held, the first
    // at 1000 ms, the last at 1990 ms. Each arrives 25 ms late (1025 ... 2015 ms).
    // Timeout: the last undelayed frame came at 990 ms, the next at 1025 ms; the input is
    // silent for more than 30 ms from 1021 ms to 1024 ms: four ticks flagged.
    // Order: after the window the frames of 2000 and 2010 ms are not held and overtake those
    // of 1980 and 1990 ms (due 2005, 2015 ms): arrivals 1995 (c), 2000 (c+3), 2005 (c+1),
    // 2010 (c+4), 2015 (c+2), 2020 (c+5) are five counter gaps.
    let r = run(
        1,
        r#"[[fault]]
kind = "delay"
message = "BrakePressure"
fixed_ms = 25
from_s = 1.0
to_s = 2.0
"#,
    );
    assert_eq!(r.fired(0), (100, Some(1000), Some(1990)));
    assert_eq!(r.timed_out(|t| t.brake), vec![1021, 1022, 1023, 1024]);
    assert!(r.timed_out(|t| t.torque).is_empty());
    let mut expected = cycle(0, 1000);
    expected.extend([1025, 1035, 1045]);
    assert_eq!(r.accepted_ms(brake_at)[..103], expected[..]);
    let c = r.rx("BrakePressure");
    assert_eq!((c.accepted, c.counter_gaps, c.counter_repeats), (300, 5, 0));
}

#[test]
fn a_fixed_delay_on_a_sent_message_puts_it_on_the_bus_late() {
    // BodyMotion delayed 15 ms in [1, 1.5) s: the 50 frames built at 1000 ... 1490 ms reach the
    // bus at 1015 ... 1505 ms; outside the window it is on its 10 ms grid.
    let r = run(
        1,
        r#"[[fault]]
kind = "delay"
message = "BodyMotion"
fixed_ms = 15
from_s = 1.0
to_s = 1.5
"#,
    );
    assert_eq!(r.fired(0), (50, Some(1000), Some(1490)));
    let mut expected = cycle(0, 1000);
    expected.extend((1015..1506).step_by(10));
    expected.extend(cycle(1500, 3000));
    expected.sort_unstable();
    assert_eq!(r.on_bus(BODY_MOTION), expected);
    assert_eq!(r.on_bus(WHEEL_SPEEDS), cycle(0, 3000));
}

#[test]
fn a_jittered_delay_holds_each_frame_by_its_seeded_draw() {
    // EngineTorque delayed 5 ms plus a uniform draw in [0, 10) ms in [1, 2) s: 100 frames.
    // The only random draws of the run are this fault's, one per frame, from SplitMix64 of the
    // seed; frame k is stamped as arriving at exactly 1000 + 10 k + 5 + 10 u_k ms (to the
    // nanosecond) and handed over in the first tick at or after that. Delays within [5, 15) ms
    // keep the held frames in order and every gap under the 30 ms timeout; only at the end of
    // the window can an unheld frame overtake a held one, and the counter supervision counts
    // exactly the breaks of the arrival order.
    let seed = 7;
    let r = run(
        seed,
        r#"[[fault]]
kind = "delay"
message = "EngineTorque"
fixed_ms = 5
jitter_ms = 10
from_s = 1.0
to_s = 2.0
"#,
    );
    assert_eq!(r.fired(0), (100, Some(1000), Some(1990)));
    let mut rng = SplitMix64::new(seed);
    // (arrival [ns], frame index k = send time / 10 ms)
    let mut expected: Vec<(u64, u64)> = cycle(0, 3000)
        .into_iter()
        .map(|sent| {
            let delay_ns = if (1000..2000).contains(&sent) {
                ((5.0 + 10.0 * rng.unit()) * 1e6) as u64
            } else {
                0
            };
            (sent * 1_000_000 + delay_ns, sent / 10)
        })
        .collect();
    expected.sort_unstable();
    let measured = r.accepted_ns(torque_at);
    let arrivals: Vec<u64> = expected.iter().map(|e| e.0).collect();
    assert_eq!(measured, arrivals);
    // The draws do spread: the delays span most of 5..15 ms.
    let delays: Vec<u64> = expected
        .iter()
        .map(|(at, k)| at - k * 10_000_000)
        .filter(|d| *d > 0)
        .collect();
    let (lo, hi) = (delays.iter().min().unwrap(), delays.iter().max().unwrap());
    assert!(*lo < 6_000_000 && *hi > 14_000_000, "delays {lo}..{hi} ns");
    // The rolling counter (4 bits) in arrival order: a break is a gap, an equal a repeat.
    let (mut gaps, mut repeats) = (0, 0);
    for w in expected.windows(2) {
        let (a, b) = (w[0].1 % 16, w[1].1 % 16);
        if a == b {
            repeats += 1;
        } else if b != (a + 1) % 16 {
            gaps += 1;
        }
    }
    let c = r.rx("EngineTorque");
    assert_eq!(
        (c.accepted, c.counter_gaps, c.counter_repeats),
        (300, gaps, repeats)
    );
    assert!(
        gaps > 0,
        "seed {seed}: the end of the window should reorder"
    );
    assert!(r.timed_out(|t| t.torque).is_empty());
}

#[test]
fn corrupt_flip_bits_changes_the_value_the_plant_uses_by_the_drawn_bit() {
    // Every 2nd BrakePressure frame in [1, 2) s gets one bit flipped, the bit drawn from the
    // seeded generator (one draw per corrupted frame, no other draws): 50 frames, the first at
    // 1010 ms, the last at 1990 ms. A bit in 0..15 changes RearBrakePressure (raw, 0.01 bar),
    // one in 56..59 the rolling counter; the plant accepts the frame (its length is right) and
    // uses the changed pressure.
    let seed = 3;
    let r = run(
        seed,
        r#"[[fault]]
kind = "corrupt"
mode = "flip_bits"
message = "BrakePressure"
every_nth = 2
from_s = 1.0
to_s = 2.0
"#,
    );
    assert_eq!(r.fired(0), (50, Some(1010), Some(1990)));
    let mut rng = SplitMix64::new(seed);
    let bits: Vec<u64> = (0..50).map(|_| rng.next_u64() % 64).collect();
    let raw = |f: &Frame| u16::from_le_bytes([f.data()[0], f.data()[1]]);
    let sent = r.sent_frames(BRAKE_PRESSURE);
    let mut pressure_hits = 0;
    let mut counters = Vec::new();
    for (ms, frame) in &sent {
        let tick = &r.ticks[*ms as usize];
        let used = (tick.latest.brake_pressure / 0.01).round() as u16;
        let corrupted = (1010..2000).contains(ms) && (*ms - 1010) % 20 == 0;
        let bit = corrupted.then(|| bits[((*ms - 1010) / 20) as usize]);
        let mut expected = raw(frame);
        let mut counter = frame.data()[7] & 0x0F;
        match bit {
            Some(b) if b < 16 => {
                pressure_hits += 1;
                expected ^= 1 << b;
            }
            Some(b) if (56..60).contains(&b) => counter ^= 1 << (b - 56),
            _ => {}
        }
        counters.push(counter);
        // A flipped high bit can exceed the DBC range (12 bar): the plant clamps it.
        assert_eq!(used, expected.min(1200), "BrakePressure at {ms} ms");
    }
    let counter_hits = bits.iter().filter(|b| (56..60).contains(*b)).count();
    assert!(
        pressure_hits > 0 && counter_hits > 0,
        "seed {seed}: pick one that hits both"
    );
    let (mut gaps, mut repeats) = (0, 0);
    for w in counters.windows(2) {
        if w[0] == w[1] {
            repeats += 1;
        } else if w[1] != (w[0] + 1) % 16 {
            gaps += 1;
        }
    }
    let c = r.rx("BrakePressure");
    assert_eq!(
        (c.accepted, c.counter_gaps, c.counter_repeats),
        (300, gaps, repeats),
        "{counter_hits} counter bits flipped"
    );
}

#[test]
fn corrupt_wrong_length_frames_are_refused_and_counted() {
    // Every 5th EngineTorque frame in [1, 2) s is shortened by 1 to 3 bytes: 20 frames, the
    // first at 1040 ms, the last at 1990 ms. The plant refuses each (wrong length), so the
    // next accepted frame's counter skips one: 20 gaps. Its FramesDropped count (PlantClock)
    // reaches 20.
    let r = run(
        1,
        r#"[[fault]]
kind = "corrupt"
mode = "wrong_length"
message = "EngineTorque"
every_nth = 5
from_s = 1.0
to_s = 2.0
"#,
    );
    assert_eq!(r.fired(0), (20, Some(1040), Some(1990)));
    let c = r.rx("EngineTorque");
    assert_eq!(
        (c.accepted, c.wrong_length, c.counter_gaps),
        (280, 20, 20),
        "{c:?}"
    );
    assert_eq!(r.report.rx.wrong_length, 20);
    let dropped = |f: &Frame| u16::from_le_bytes([f.data()[6], f.data()[7]]);
    let clocks = r.sent_frames(PLANT_CLOCK);
    let (_, last) = clocks.last().unwrap();
    assert_eq!(dropped(last), 20, "PlantClock.FramesDropped at the end");
    let before: Vec<u16> = clocks
        .iter()
        .filter(|(ms, _)| *ms < 1040)
        .map(|(_, f)| dropped(f))
        .collect();
    assert!(before.iter().all(|d| *d == 0), "{before:?}");
    assert!(r.timed_out(|t| t.torque).is_empty());
}

#[test]
fn corrupt_bad_counter_is_counted_as_two_gaps_per_frame() {
    // Every 10th BrakePressure frame in [1, 2) s has its counter advanced by 2..6 instead of
    // 1: 10 frames, the first at 1090 ms, the last at 1990 ms. Each breaks the sequence on
    // itself and on the next frame (which is again in order): 20 gaps, no repeat; the frames
    // are accepted.
    let r = run(
        1,
        r#"[[fault]]
kind = "corrupt"
mode = "bad_counter"
message = "BrakePressure"
every_nth = 10
from_s = 1.0
to_s = 2.0
"#,
    );
    assert_eq!(r.fired(0), (10, Some(1090), Some(1990)));
    let c = r.rx("BrakePressure");
    assert_eq!(
        (c.accepted, c.counter_gaps, c.counter_repeats),
        (300, 20, 0)
    );
    assert_eq!(r.rx("EngineTorque").counter_gaps, 0);
}

#[test]
fn tx_outage_stops_every_plant_message_and_publishing_resumes_after_it() {
    // Bus-off in [1, 1.5) s: WheelSpeeds, BodyMotion and PlantState (10 ms) lose 50 frames
    // each, PlantClock (100 ms) 5: 155 suppressed, the first at 1000 ms, the last at 1490 ms.
    // No plant frame is on the bus in the window; each message is back on its grid at 1500 ms.
    let r = run(
        1,
        r#"[[fault]]
kind = "tx_outage"
from_s = 1.0
to_s = 1.5
"#,
    );
    assert_eq!(r.fired(0), (155, Some(1000), Some(1490)));
    for id in PLANT_IDS {
        let period = if id == PLANT_CLOCK { 100 } else { 10 };
        let mut expected: Vec<u64> = (0..1000).step_by(period).collect();
        expected.extend((1500..3000).step_by(period));
        assert_eq!(r.on_bus(id), expected, "id {id:#x}");
    }
    assert_eq!(r.sent("WheelSpeeds"), 250);
    assert_eq!(r.sent("PlantClock"), 25);
    // The inputs are untouched by the plant's outage.
    assert_eq!(r.rx("BrakePressure").accepted, 300);
}

#[test]
fn silence_raises_the_timeout_after_three_cycles_and_clears_it_on_the_first_frame() {
    // BrakePressure silenced in [1, 1.5) s: 50 frames, 1000 ... 1490 ms. The last frame
    // before came at 990 ms; the input is flagged from 1021 ms (more than 30 ms) until the
    // frame of 1500 ms arrives: 1021 ... 1499 ms, 479 ticks. The counter skips 50: one gap.
    let r = run(
        1,
        r#"[[fault]]
kind = "silence"
message = "BrakePressure"
from_s = 1.0
to_s = 1.5
"#,
    );
    assert_eq!(r.fired(0), (50, Some(1000), Some(1490)));
    assert_eq!(r.timed_out(|t| t.brake), (1021..1500).collect::<Vec<_>>());
    let c = r.rx("BrakePressure");
    assert_eq!((c.accepted, c.counter_gaps), (250, 1));
}

#[test]
fn freeze_replaces_the_value_the_plant_uses_in_its_window() {
    // RearBrakePressure frozen at 7.5 bar in [1, 2) s: 100 frames, 1000 ... 1990 ms. The
    // plant uses 7.5 bar in exactly those ticks and the ECU's value outside them.
    let r = run(
        1,
        r#"[[fault]]
kind = "freeze"
message = "BrakePressure"
signal = "RearBrakePressure"
value = 7.5
from_s = 1.0
to_s = 2.0
"#,
    );
    assert_eq!(r.fired(0), (100, Some(1000), Some(1990)));
    let raw = |f: &Frame| u16::from_le_bytes([f.data()[0], f.data()[1]]);
    let mut sent_other = 0;
    for (ms, frame) in r.sent_frames(BRAKE_PRESSURE) {
        let used = (r.ticks[ms as usize].latest.brake_pressure / 0.01).round() as u16;
        if (1000..2000).contains(&ms) {
            assert_eq!(used, 750, "{ms} ms");
        } else {
            assert_eq!(used, raw(&frame), "{ms} ms");
            sent_other += u64::from(raw(&frame) != 750);
        }
    }
    assert!(
        sent_other > 0,
        "the ECU's own pressure must differ from 7.5 bar somewhere"
    );
}

#[test]
fn the_virtual_runner_reports_the_same_account_as_the_injector() {
    // `hillsim test --virtual`'s record carries the injector's account unchanged and the
    // same timeout flags; its bus monitor sees all 300 frames the ECU sent (the silence acts
    // at the plant's receiver, not on the bus).
    let text = scenario(
        1,
        r#"[[fault]]
kind = "silence"
message = "BrakePressure"
from_s = 1.0
to_s = 1.5
"#,
    );
    let s = parse_test_scenario(&text, Path::new("fault.toml")).unwrap();
    let mut ticks_flagged = 0;
    let record = record_virtual(&s, |x| ticks_flagged += usize::from(x.brake_timeout)).unwrap();
    let f = &record.faults_fired[0];
    assert_eq!(
        (f.count, f.first_s, f.last_s),
        (50, Some(1.0), Some(1.49)),
        "{f:?}"
    );
    let brake = record
        .messages
        .iter()
        .find(|m| m.name == "BrakePressure")
        .unwrap();
    assert_eq!(brake.frames, 300, "the bus monitor sees the ECU's frames");
    assert_eq!(ticks_flagged, 479);
}

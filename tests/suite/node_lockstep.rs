//! The plant on the in-process bus in virtual time: every value passes through the codec as
//! frames. Closed loop with the scripted engine and the paper's brake law; compared with the
//! offline simulation of the same scenario; deterministic; supervision counters.

use std::path::Path;

use hillsim::time::MonoTime;

use hillsim::bus::{Frame, TimestampedFrame};
use hillsim::codec::CanId;
use hillsim::config::{load_scenario, Table, TorqueKind};
use hillsim::control::LawKind;
use hillsim::ecu::{BrakeEcu, EcuNode, EngineEcu};
use hillsim::node::Bench;
use hillsim::node::{run_lockstep, LockstepConfig, NoFaults};
use hillsim::node::{RxOutcome, RxSupervisor};
use hillsim::plant::{Phase, VehicleParams};
use hillsim::sim::run_scenario;

fn ecus(bench: &Bench) -> Vec<Box<dyn EcuNode>> {
    let ramp = Table::new(vec![(0.0, 0.0), (10.0, 9_000.0)]).unwrap();
    vec![
        Box::new(
            EngineEcu::new(&bench.db, ramp, TorqueKind::Wheel, bench.vehicle.clone()).unwrap(),
        ),
        Box::new(BrakeEcu::new(&bench.db, LawKind::Paper, bench.vehicle.clone(), 1.2).unwrap()),
    ]
}

fn closed_loop() -> (Vec<(f64, f64, Phase)>, hillsim::node::LockstepReport) {
    let bench = Bench::builtin(VehicleParams::default());
    let mut ecus = ecus(&bench);
    let mut trace = Vec::new();
    let cfg = LockstepConfig {
        dt_s: 1e-3,
        duration_s: 15.0,
    };
    let report = run_lockstep(&bench, &mut ecus, cfg, &mut NoFaults, None, |v| {
        let o = &v.snapshot.outputs;
        trace.push((o.t, o.x, o.phase));
    })
    .unwrap();
    (trace, report)
}

#[test]
fn closed_loop_over_frames_matches_the_offline_run() {
    let (trace, report) = closed_loop();
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/wheel-torque-ramp.toml");
    let s = load_scenario(&scenario).unwrap();
    let mut offline = Vec::new();
    run_scenario(&s, |row| offline.push((row.out.t, row.out.x))).unwrap();
    // Phases as offline: never a roll-back.
    let mut phases: Vec<Phase> = Vec::new();
    for (_, _, p) in &trace {
        if phases.last() != Some(p) {
            phases.push(*p);
        }
    }
    assert_eq!(phases, [Phase::Stationary, Phase::Elastic, Phase::Rolling]);
    // Over the bus the engine torque is a 10 ms zero-order hold (a mean delay of 5 ms, at most
    // 10 ms) quantised to 0.1 N m, and the law sees x up to 10 ms late: x(t) agrees with the
    // offline run within 20 ms of time shift plus 1 mm.
    for &(t, x_off) in offline.iter().step_by(50).filter(|(t, _)| *t <= 14.9) {
        let near: Vec<f64> = trace
            .iter()
            .filter(|(tb, _, _)| (tb - t).abs() <= 0.02)
            .map(|s| s.1)
            .collect();
        let (lo, hi) = near
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                (a.min(*x), b.max(*x))
            });
        assert!(
            x_off >= lo - 1e-3 && x_off <= hi + 1e-3,
            "t = {t}: offline x = {x_off}, bus x in [{lo}, {hi}]"
        );
    }
    // Every frame sent was received and accepted.
    let by_name = |n: &str| {
        report
            .rx
            .by_message
            .iter()
            .find(|(m, _)| m == n)
            .unwrap()
            .1
            .clone()
    };
    assert_eq!(by_name("EngineTorque").accepted, 1_500);
    assert_eq!(by_name("BrakePressure").accepted, 1_500);
    assert_eq!(
        by_name("EngineTorque").counter_gaps + by_name("BrakePressure").counter_gaps,
        0
    );
    let sent = |n: &str| report.tx_sent.iter().find(|(m, _)| m == n).unwrap().1;
    assert_eq!(sent("WheelSpeeds"), 1_500);
    assert_eq!(sent("PlantClock"), 150);
}

#[test]
fn virtual_time_runs_are_bit_identical() {
    let (a, ra) = closed_loop();
    let (b, rb) = closed_loop();
    assert_eq!(a.len(), b.len());
    assert!(a.iter().zip(&b).all(|(p, q)| p.0.to_bits() == q.0.to_bits()
        && p.1.to_bits() == q.1.to_bits()
        && p.2 == q.2));
    assert_eq!(ra.frames_on_bus, rb.frames_on_bus);
}

#[test]
fn malformed_frames_are_counted_and_dropped() {
    let bench = Bench::builtin(VehicleParams::default());
    let mut rx = RxSupervisor::new(&bench.db, &bench.binding);
    let at = |ms: u64, frame: Frame| TimestampedFrame {
        t: MonoTime::from_nanos(ms * 1_000_000),
        frame,
    };
    let id = |raw: u32| CanId::standard(raw);
    // A good torque frame: 100.0 N m (raw 1000 at 0.1 N m), counter 0.
    let good = |counter: u8| {
        let raw: i16 = 1000;
        let b = raw.to_le_bytes();
        Frame::classic(id(0x100), &[b[0], b[1], 0, 0, 0, 0, 0, counter]).unwrap()
    };
    let first = rx.on_frame(&at(0, good(0)));
    assert_eq!(
        first,
        RxOutcome::Accepted,
        "layout of EngineTorque in dbc/hillsim.dbc changed?"
    );
    assert_eq!(
        rx.on_frame(&at(1, Frame::classic(id(0x100), &[1, 2, 3]).unwrap())),
        RxOutcome::WrongLength
    );
    assert_eq!(
        rx.on_frame(&at(2, Frame::classic(id(0x555), &[0; 8]).unwrap())),
        RxOutcome::UnknownId
    );
    let ext = Frame::classic(CanId::extended(0x100), &[0; 8]).unwrap();
    assert_eq!(rx.on_frame(&at(3, ext)), RxOutcome::UnknownId);
    assert_eq!(rx.on_frame(&at(10, good(1))), RxOutcome::Accepted);
    assert_eq!(rx.on_frame(&at(20, good(1))), RxOutcome::Accepted); // repeat
    assert_eq!(rx.on_frame(&at(30, good(5))), RxOutcome::Accepted); // gap
    let c = rx.counts();
    assert_eq!((c.total, c.unknown_id, c.wrong_length), (7, 2, 1));
    let t = &c
        .by_message
        .iter()
        .find(|(n, _)| n == "EngineTorque")
        .unwrap()
        .1;
    assert_eq!((t.accepted, t.counter_repeats, t.counter_gaps), (4, 1, 1));
    assert_eq!(rx.latest().engine_torque, 100.0);
}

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
    // Tolerances, derived from the bus (10 ms cycle) and the DBC's quantisation:
    // * Time shift T = 2 cycles = 20 ms: the engine torque reaches the plant as a 10 ms
    //   zero-order hold (at most one cycle late), and the brake law decides its release on an
    //   x up to one cycle old. (Measured: 10 ms suffices; 5 ms leaves 1.23 mm at 1 m/s.)
    // * Amplitude: in the elastic zone the body sticks and breaks away (Karnopp, MODEL.md
    //   section 5) where the drive torque passes the brake's hold, and x then stands at
    //   (M_k - M_fw0) / (c_t r_dw). The torques differ from the offline run by half a bit of
    //   the hold pressure (0.005 bar x k_b = 20 N m; the codec rounds), half a bit of
    //   EngineTorque at the wheels (0.05 N m x u_tr eta_tr = 1.74 N m) and the ramp's rise over
    //   one held cycle (900 N m/s x 10 ms = 9 N m): 30.7 N m / (c_t r_dw = 950,000 N) =
    //   0.0324 mm. BodyDisplacement's 1e-5 m bit reaches only the law's release time, inside
    //   T. Measured: 0.0272 mm at 8.88 s (was judged against 1 mm, every 50th row).
    let p = VehicleParams::default();
    let tol_t = 2.0 * 0.010;
    let torque_nm = 0.005 * p.k_b_nm_per_bar + 0.05 * p.u_tr * p.eta_tr + 900.0 * 0.010;
    let tol_x = torque_nm / (p.c_t * p.r_dw);
    assert!(
        (tol_x - 3.24e-5).abs() < 1e-6,
        "derivation drifted: {tol_x}"
    );
    let mut worst = (0.0f64, 0.0);
    for &(t, x_off) in offline.iter().filter(|(t, _)| *t <= 14.9) {
        let from = trace.partition_point(|s| s.0 < t - tol_t - 1e-9);
        let to = trace.partition_point(|s| s.0 <= t + tol_t + 1e-9);
        let (lo, hi) = trace[from..to]
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), s| {
                (a.min(s.1), b.max(s.1))
            });
        let off = (lo - x_off).max(x_off - hi).max(0.0);
        if off > worst.0 {
            worst = (off, t);
        }
    }
    assert!(
        worst.0 <= tol_x,
        "bus x leaves the offline x by {:.4} mm at t = {} s (limit {:.4} mm within {} ms)",
        worst.0 * 1e3,
        worst.1,
        tol_x * 1e3,
        tol_t * 1e3
    );
    eprintln!(
        "lock-step vs offline: worst {:.4} mm at {} s (limit {:.4} mm)",
        worst.0 * 1e3,
        worst.1,
        tol_x * 1e3
    );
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

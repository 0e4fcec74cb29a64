//! The verdict layer fed by the HIL loop in virtual time (`hil::lockstep`): records built with
//! `hsa::from_hil` from the plant's ticks over the in-process bus give the verdicts the
//! offline path gives, and a missing brake ECU raises the brake timeout that
//! `expect_input_timeout` looks for. (A sketch of the virtual runner's use of this layer; the
//! runner itself, with ECU kinds and faults, is built elsewhere.)

use std::path::Path;

use hillsim::config::Drive;
use hillsim::ecu::{BrakeEcu, Ecu, EngineEcu};
use hillsim::hil::bench::Bench;
use hillsim::hil::lockstep::{run_lockstep, LockstepConfig, NoFaults};
use hillsim::hsa::from_hil::{sample_of_tick, TimingCollector};
use hillsim::hsa::{
    evaluate, load_test_scenario, parse_test_scenario, Direction, Ecu as EcuSpec, ScenarioResult,
    TestRecord, TestScenario,
};
use hillsim::plant::Plant;

/// Runs `s` in virtual time with its engine stimulus and, when `with_brake`, its built-in law
/// as a brake ECU on the bus.
fn run_virtual(s: &TestScenario, with_brake: bool) -> ScenarioResult {
    let bench = Bench::builtin(s.vehicle.clone());
    let Drive::Torque { kind, table } = &s.drive else {
        panic!("a torque scenario")
    };
    let mut ecus: Vec<Box<dyn Ecu>> = vec![Box::new(
        EngineEcu::new(&bench.db, table.clone(), *kind, bench.vehicle.clone()).unwrap(),
    )];
    if with_brake {
        let EcuSpec::Builtin { law, hold_factor } = s.ecu else {
            panic!("a built-in law")
        };
        ecus.push(Box::new(
            BrakeEcu::new(&bench.db, law, bench.vehicle.clone(), hold_factor).unwrap(),
        ));
    }
    let cfg = LockstepConfig {
        dt_s: s.dt_s,
        duration_s: s.duration_s,
    };
    let mut samples = Vec::new();
    run_lockstep(&bench, &mut ecus, cfg, &mut NoFaults, None, |v| {
        samples.push(sample_of_tick(&v))
    })
    .unwrap();
    let plant = Plant::new(s.vehicle.clone()).unwrap();
    let record = TestRecord {
        runner: "virtual".into(),
        samples,
        messages: Vec::new(),
        faults_fired: Vec::new(),
        m_k_roll: plant.m_k_roll(),
        p0_bar: s.vehicle.p0_bar,
        e_m: plant.e(),
    };
    let r = evaluate(s, &record, 0.0);
    for v in &r.verdicts {
        eprintln!("{} (virtual): {}", r.name, v.line());
    }
    r
}

#[test]
fn shipped_builtin_scenarios_give_the_same_verdicts_over_the_virtual_bus() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/hsa");
    for name in ["paper-slow-ramp", "paper-step-4500", "safe-step-4500"] {
        let s = load_test_scenario(&dir.join(format!("{name}.toml"))).unwrap();
        let r = run_virtual(&s, true);
        assert!(r.passed, "{name} over the virtual bus: {r:#?}");
        assert_eq!(r.runner, "virtual");
    }
}

#[test]
fn a_missing_brake_ecu_raises_the_brake_timeout() {
    let text = r#"name = "no-brake-ecu"
duration_s = 1.0
[torque]
kind = "transmission"
points = [[0.0, 0.0]]
[ecu]
kind = "builtin"
law = "safe"
[[assert]]
kind = "expect_input_timeout"
input = "brake"
by_s = 0.1
[[assert]]
kind = "no_input_timeout"
input = "torque"
"#;
    let s = parse_test_scenario(text, Path::new("no-brake-ecu.toml")).unwrap();
    let r = run_virtual(&s, false);
    assert!(r.passed, "{r:#?}");
    let raised = r.verdicts[0].measured.expect("raised");
    assert!(raised > 0.0 && raised <= 0.1, "raised at {raised} s");
    // With the brake ECU on the bus the same scenario fails its expectation.
    let r = run_virtual(&s, true);
    assert!(!r.verdicts[0].passed && r.verdicts[1].passed, "{r:#?}");
}

#[test]
fn timing_collector_measures_watched_messages_only() {
    let mut c = TimingCollector::new();
    c.watch("BodyMotion", 513, Direction::Tx, Some(0.01));
    c.watch("PlantCommand", 272, Direction::Rx, None);
    for i in 0..=50 {
        c.seen(513, i as f64 * 0.01 + if i == 25 { 0.002 } else { 0.0 });
        c.seen(999, i as f64 * 0.01);
    }
    let t = c.finish();
    assert_eq!(t.len(), 2);
    assert_eq!((t[0].name.as_str(), t[0].frames), ("BodyMotion", 51));
    let p = t[0].periods.unwrap();
    assert_eq!(p.count, 50);
    assert!(
        (p.max_s - 0.012).abs() < 1e-9 && (p.min_s - 0.008).abs() < 1e-9,
        "{p:?}"
    );
    assert_eq!((t[1].frames, t[1].periods), (0, None));
}

//! Every assertion kind, passing and failing, on synthetic records (so each check can fail),
//! and the measurements behind them (jerk filter, periods, time in a phase).

use crate::testing_support;

use std::path::Path;

use hillsim::config::{parse_test_scenario, MessageDirection, Scenario};
use hillsim::plant::{Phase, RearMode};
use hillsim::sim::peak_jerk;
use hillsim::testing::{evaluate, MessageTiming, PeriodStats, TestRecord, Verdict};
use testing_support::{record, record_of, samples, M_K_ROLL, P0};

/// A scenario holding the given `[[assert]]` bodies.
fn scenario(asserts: &[&str]) -> Scenario {
    let mut text = String::from(
        "duration_s = 10.0\n[torque]\nkind = \"wheel\"\npoints = [[0.0, 0.0]]\n[ecu]\nkind = \"bus\"\n",
    );
    for a in asserts {
        text += "[[assert]]\n";
        text += a;
        text += "\n";
    }
    parse_test_scenario(&text, Path::new("synthetic.toml")).unwrap_or_else(|e| panic!("{e}"))
}

fn verdict(assert: &str, r: &TestRecord) -> Verdict {
    let res = evaluate(&scenario(&[assert]), r, 0.0);
    let v = res.verdicts.into_iter().next().unwrap();
    eprintln!("{}", v.line());
    v
}

fn passes(assert: &str, r: &TestRecord) -> Verdict {
    let v = verdict(assert, r);
    assert!(v.passed, "expected PASS: {}", v.line());
    assert!(v.line().starts_with("PASS "), "{}", v.line());
    v
}

fn fails(assert: &str, r: &TestRecord) -> Verdict {
    let v = verdict(assert, r);
    assert!(!v.passed, "expected FAIL: {}", v.line());
    assert!(v.line().starts_with("FAIL "), "{}", v.line());
    v
}

/// Rolls back to x = -0.2 m at t = 1 s, then recovers.
fn rolling_back() -> TestRecord {
    record(2.0, |s| {
        s.out.x = -0.2 * (1.0 - (s.out.t - 1.0).abs());
        s.out.v = if s.out.t < 1.0 { -0.2 } else { 0.2 };
    })
}

#[test]
fn max_rollback_m() {
    let r = rolling_back();
    let v = passes("kind = \"max_rollback_m\"\nlimit = 0.25", &r);
    assert!((v.measured.unwrap() - 0.2).abs() < 1e-9);
    assert_eq!(v.message, "measured 0.200 m <= limit 0.250 m");
    let v = fails("kind = \"max_rollback_m\"\nlimit = 0.05", &r);
    assert_eq!(
        v.message,
        "measured 0.200 m > limit 0.050 m (deepest at t = 1.000 s)"
    );
    // Uphill only: no roll-back at all.
    let up = record(1.0, |s| s.out.x = s.out.t);
    let v = passes("kind = \"max_rollback_m\"\nlimit = 0", &up);
    assert_eq!(v.measured, Some(0.0));
}

#[test]
fn min_rollback_m() {
    let r = rolling_back();
    passes("kind = \"min_rollback_m\"\nlimit = 0.1", &r);
    let v = fails("kind = \"min_rollback_m\"\nlimit = 0.5", &r);
    assert_eq!(v.message, "measured 0.200 m < limit 0.500 m");
}

#[test]
fn max_time_to_move_off_s() {
    // x = 0.1 m reached at t = 2 s.
    let r = record(3.0, |s| s.out.x = 0.05 * s.out.t);
    let v = passes("kind = \"max_time_to_move_off_s\"\nlimit = 2.5", &r);
    assert!((v.measured.unwrap() - 2.0).abs() < 1.5e-3, "{v:?}");
    fails("kind = \"max_time_to_move_off_s\"\nlimit = 1.5", &r);
    let never = record(3.0, |s| s.out.x = 0.01);
    let v = fails("kind = \"max_time_to_move_off_s\"\nlimit = 10", &never);
    assert_eq!(v.measured, None);
    assert!(v.message.starts_with("never moved off"), "{}", v.message);
}

#[test]
fn never_phase_with_and_without_the_rear_mode_restriction() {
    // Elastic swing back in HOLD from 1 s to 1.2 s, a real roll-back in ROLL from 3 s to 3.5 s.
    let r = record(5.0, |s| {
        if (1.0..1.2).contains(&s.out.t) {
            s.out.phase = Phase::Rollback;
        }
        if (3.0..3.5).contains(&s.out.t) {
            s.out.phase = Phase::Rollback;
            s.out.rear_mode = RearMode::Roll;
        }
    });
    let v = fails("kind = \"never_phase\"\nphase = \"ROLLBACK\"", &r);
    assert!((v.measured.unwrap() - 0.7).abs() < 3e-3, "{v:?}");
    assert!(v.message.contains("first at t = 1.000 s"), "{}", v.message);
    let v = fails(
        "kind = \"never_phase\"\nphase = \"ROLLBACK\"\nwhile_rear_mode = \"ROLL\"",
        &r,
    );
    assert!((v.measured.unwrap() - 0.5).abs() < 3e-3, "{v:?}");
    assert!(v.message.contains("first at t = 3.000 s"), "{}", v.message);
    passes(
        "kind = \"never_phase\"\nphase = \"ROLLBACK\"\nwhile_rear_mode = \"SLIDE\"",
        &r,
    );
    passes("kind = \"never_phase\"\nphase = \"SLIDING\"", &r);
}

#[test]
fn peak_jerk_of_an_acceleration_step_is_the_step_over_the_window() {
    let r = samples(2.0, |s| {
        s.out.accel = if s.out.t >= 1.0 { 1.0 } else { 0.0 }
    });
    let (j, t) = peak_jerk(&r, 0.05).unwrap();
    assert!((j - 20.0).abs() < 0.5, "peak {j} at {t}");
    assert!((1.0..1.11).contains(&t), "at {t}");
    let (j, _) = peak_jerk(&r, 0.1).unwrap();
    assert!((j - 10.0).abs() < 0.3, "peak {j}");
}

#[test]
fn peak_jerk_of_a_ramp_is_its_slope_and_a_spike_is_filtered() {
    // a = 3 t: jerk 3 m/s^3 everywhere.
    let r = samples(1.0, |s| s.out.accel = 3.0 * s.out.t);
    let (j, _) = peak_jerk(&r, 0.05).unwrap();
    assert!((j - 3.0).abs() < 1e-6, "{j}");
    // One 1 ms sample at 10 m/s^2: a naive derivative says 10^4 m/s^3, the filter
    // at most area / w^2 = 0.01 / 0.0025 = 4 m/s^3.
    let r = samples(1.0, |s| {
        s.out.accel = if (s.out.t - 0.5).abs() < 1e-6 {
            10.0
        } else {
            0.0
        }
    });
    let (j, _) = peak_jerk(&r, 0.05).unwrap();
    assert!(j <= 4.0 + 1e-9 && j > 3.0, "{j}");
    // Too short a record for two windows.
    let r = samples(0.05, |_| {});
    assert!(peak_jerk(&r, 0.05).is_none());
}

#[test]
fn max_peak_jerk_mps3() {
    let r = record(2.0, |s| {
        s.out.accel = if s.out.t >= 1.0 { 1.0 } else { 0.0 }
    });
    let v = passes("kind = \"max_peak_jerk_mps3\"\nlimit = 25.0", &r);
    assert!(v.message.contains("(window 0.050 s)"), "{}", v.message);
    fails("kind = \"max_peak_jerk_mps3\"\nlimit = 15.0", &r);
    passes(
        "kind = \"max_peak_jerk_mps3\"\nlimit = 15.0\nwindow_s = 0.1",
        &r,
    );
    let short = record(0.05, |_| {});
    let v = fails("kind = \"max_peak_jerk_mps3\"\nlimit = 15.0", &short);
    assert_eq!(v.measured, None);
}

/// Torque ramps through M_k,roll at t = 2 s; the pressure falls to 0 at `release` (if any).
fn releasing(release: Option<f64>) -> TestRecord {
    record(5.0, move |s| {
        s.out.m_k = M_K_ROLL * s.out.t / 2.0;
        s.pressure_bar = match release {
            Some(t) if s.out.t >= t => 0.0,
            _ => 3.0,
        };
    })
}

#[test]
fn brake_released_within_s() {
    let r = releasing(Some(2.3));
    let v = passes("kind = \"brake_released_within_s\"\nlimit = 0.5", &r);
    assert!((v.measured.unwrap() - 0.3).abs() < 1.5e-3, "{v:?}");
    assert!(v.message.contains("at t = 2.000 s"), "{}", v.message);
    fails("kind = \"brake_released_within_s\"\nlimit = 0.2", &r);
    // Released before the torque sufficed (the paper's law, SPEC P10): however generous the
    // limit, an early release fails, and the measured figure is how much too early.
    let v = fails(
        "kind = \"brake_released_within_s\"\nlimit = 10",
        &releasing(Some(1.0)),
    );
    assert!((v.measured.unwrap() + 1.0).abs() < 1.5e-3, "{v:?}");
    assert!(v.message.starts_with("released too early"), "{}", v.message);
    assert!(
        v.message.contains("t = 1.000 s with M_k = 4050 N m"),
        "{}",
        v.message
    );
    // Released early and the torque never gets there at all.
    let early_weak = record(5.0, |s| {
        s.out.m_k = 4000.0;
        s.pressure_bar = if s.out.t >= 1.0 { 0.0 } else { 3.0 };
    });
    let v = fails("kind = \"brake_released_within_s\"\nlimit = 1", &early_weak);
    assert!(v.message.contains("M_k never reached it"), "{}", v.message);
    // Before the brake is first applied (a plant waiting for its first brake frame reports
    // 0 bar) nothing is released: only a fall after an application counts.
    let late_hold = record(5.0, |s| {
        s.out.m_k = M_K_ROLL * s.out.t / 2.0;
        s.pressure_bar = if s.out.t < 0.2 || s.out.t >= 2.3 {
            0.0
        } else {
            3.0
        };
    });
    passes(
        "kind = \"brake_released_within_s\"\nlimit = 0.5",
        &late_hold,
    );
    // Released in time, then applied again: not released for good.
    let pumping = record(5.0, |s| {
        s.out.m_k = M_K_ROLL * s.out.t / 2.0;
        s.pressure_bar = if (2.3..3.0).contains(&s.out.t) {
            0.0
        } else {
            3.0
        };
    });
    let v = fails("kind = \"brake_released_within_s\"\nlimit = 0.5", &pumping);
    assert!(
        v.message.contains("applied again at t = 3.000 s"),
        "{}",
        v.message
    );
    // Never released.
    let v = fails(
        "kind = \"brake_released_within_s\"\nlimit = 1",
        &releasing(None),
    );
    assert!(v.message.contains("never fell to p0"), "{}", v.message);
    // Torque never sufficient.
    let weak = record(5.0, |s| s.out.m_k = 4000.0);
    let v = fails("kind = \"brake_released_within_s\"\nlimit = 1", &weak);
    assert!(
        v.message.contains("never reached M_k,roll"),
        "{}",
        v.message
    );
    // Exactly p0 counts as released.
    let at_p0 = record(5.0, |s| {
        s.out.m_k = M_K_ROLL;
        s.pressure_bar = P0;
    });
    passes("kind = \"brake_released_within_s\"\nlimit = 0", &at_p0);
}

/// The brake input times out from t = 3 s.
fn brake_dies() -> TestRecord {
    record(5.0, |s| s.brake_timeout = s.out.t >= 3.0)
}

#[test]
fn no_input_timeout() {
    let r = brake_dies();
    passes("kind = \"no_input_timeout\"\ninput = \"torque\"", &r);
    let v = fails("kind = \"no_input_timeout\"\ninput = \"brake\"", &r);
    assert!(v.message.contains("raised at t = 3.000 s"), "{}", v.message);
    fails("kind = \"no_input_timeout\"", &r);
    passes("kind = \"no_input_timeout\"", &record(5.0, |_| {}));
}

#[test]
fn expect_input_timeout() {
    let r = brake_dies();
    let v = passes("kind = \"expect_input_timeout\"\ninput = \"brake\"", &r);
    assert_eq!(v.measured, Some(3.0));
    passes(
        "kind = \"expect_input_timeout\"\ninput = \"brake\"\nby_s = 3.5",
        &r,
    );
    fails(
        "kind = \"expect_input_timeout\"\ninput = \"brake\"\nby_s = 2.5",
        &r,
    );
    let v = fails("kind = \"expect_input_timeout\"\ninput = \"torque\"", &r);
    assert!(v.message.contains("never raised"), "{}", v.message);
}

fn timing(name: &str, nominal: Option<f64>, periods: &[f64]) -> MessageTiming {
    MessageTiming {
        name: name.into(),
        id: 513,
        direction: MessageDirection::Tx,
        nominal_period_s: nominal,
        frames: periods.len() as u64 + 1,
        periods: PeriodStats::from_periods(periods),
    }
}

#[test]
fn period_statistics() {
    let mut periods = vec![0.010; 99];
    periods.push(0.020);
    let p = PeriodStats::from_periods(&periods).unwrap();
    assert_eq!(p.count, 100);
    assert!((p.mean_s - 0.0101).abs() < 1e-12);
    assert_eq!((p.min_s, p.max_s, p.p99_s), (0.010, 0.020, 0.010));
    periods.push(0.020);
    let p = PeriodStats::from_periods(&periods).unwrap();
    assert_eq!(
        p.p99_s, 0.020,
        "2 of 101 above: the 99th percentile is the long one"
    );
    assert!(PeriodStats::from_periods(&[]).is_none());
}

#[test]
fn cycle_time() {
    let mut r = record(1.0, |_| {});
    let mut periods = vec![0.0100; 95];
    periods.extend([0.0104; 5]);
    r.messages = vec![
        timing("BodyMotion", Some(0.010), &periods),
        timing("PlantCommand", None, &periods),
        timing("PlantClock", Some(0.1), &[]),
    ];
    let v = passes(
        "kind = \"cycle_time\"\nmessage = \"BodyMotion\"\ntolerance_pct = 5",
        &r,
    );
    assert!((v.measured.unwrap() - 4.0).abs() < 1e-6, "{v:?}");
    assert_eq!(v.name, "cycle_time[BodyMotion]");
    fails(
        "kind = \"cycle_time\"\nmessage = \"BodyMotion\"\ntolerance_pct = 3",
        &r,
    );
    let v = fails(
        "kind = \"cycle_time\"\nmessage = \"PlantCommand\"\ntolerance_pct = 10",
        &r,
    );
    assert!(v.message.contains("not periodic"), "{}", v.message);
    let v = fails(
        "kind = \"cycle_time\"\nmessage = \"PlantClock\"\ntolerance_pct = 10",
        &r,
    );
    assert!(v.message.contains("too few"), "{}", v.message);
    let v = fails(
        "kind = \"cycle_time\"\nmessage = \"WheelSpeeds\"\ntolerance_pct = 10",
        &r,
    );
    assert!(v.message.contains("recorded: BodyMotion"), "{}", v.message);
}

#[test]
fn expect_fail_inverts_and_a_scenario_passes_only_if_all_pass() {
    let r = rolling_back();
    let v = passes(
        "kind = \"max_rollback_m\"\nlimit = 0.05\nexpect = \"fail\"",
        &r,
    );
    assert!(
        v.line().starts_with("PASS (failed as expected)"),
        "{}",
        v.line()
    );
    let v = fails(
        "kind = \"max_rollback_m\"\nlimit = 0.5\nexpect = \"fail\"",
        &r,
    );
    assert!(v.line().starts_with("FAIL (expected to fail, but held)"));

    let s = scenario(&[
        "kind = \"max_rollback_m\"\nlimit = 0.5",
        "kind = \"min_rollback_m\"\nlimit = 0.1",
    ]);
    assert!(evaluate(&s, &r, 0.0).passed);
    let s = scenario(&[
        "kind = \"max_rollback_m\"\nlimit = 0.5",
        "kind = \"min_rollback_m\"\nlimit = 0.3",
    ]);
    let res = evaluate(&s, &r, 0.0);
    assert!(!res.passed);
    assert_eq!(
        res.verdicts.iter().map(|v| v.passed).collect::<Vec<_>>(),
        [true, false]
    );
}

#[test]
fn an_empty_record_fails_every_assertion() {
    let r = record_of(&[]);
    let v = fails("kind = \"max_rollback_m\"\nlimit = 1", &r);
    assert!(v.message.contains("no sample"), "{}", v.message);
}

#[test]
fn figures_gathered_sample_by_sample_equal_those_of_the_whole_record() {
    use hillsim::config::{load_test_scenario, InputSel};
    use hillsim::sim::figures;
    use hillsim::sim::RunFigures;
    use hillsim::testing::record_offline;
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/hsa/paper-slow-ramp.toml");
    let s = load_test_scenario(&path).unwrap();
    let mut all = Vec::new();
    let r = record_offline(&s, |x| all.push(*x)).unwrap();
    let f = &r.figures;
    assert_eq!(f.count(), all.len() as u64);
    assert_eq!(f.largest_rollback(), figures::largest_rollback(&all));
    assert_eq!(f.time_to_move_off(), figures::time_to_move_off(&all));
    for phase in [Phase::Rollback, Phase::Stationary, Phase::Sliding] {
        for mode in [None, Some(RearMode::Hold), Some(RearMode::Roll)] {
            assert_eq!(
                f.time_in_phase(phase, mode),
                figures::time_in_phase(&all, phase, mode)
            );
        }
    }
    for input in [InputSel::Torque, InputSel::Brake, InputSel::Any] {
        assert_eq!(f.timeout_time(input), figures::timeout_time(&all, input));
    }
    let b = figures::brake_release(&all, r.m_k_roll, r.p0_bar);
    assert_eq!(f.brake_release().torque_sufficient_s, b.torque_sufficient_s);
    assert_eq!(f.brake_release().released_s, b.released_s);
    // The scenario's jerk window (0.05 s) is tracked, bit for bit as over the whole record;
    // another window was not asked for.
    assert_eq!(f.peak_jerk(0.05), Some(peak_jerk(&all, 0.05)));
    assert!(peak_jerk(&all, 0.05).is_some());
    assert_eq!(f.peak_jerk(0.2), None);
    // Any window gives the same peak gathered one sample at a time, and keeps 2 w of samples.
    let g = RunFigures::of(&all, r.m_k_roll, r.p0_bar, &[0.2, 0.013]);
    assert_eq!(g.peak_jerk(0.2), Some(peak_jerk(&all, 0.2)));
    assert_eq!(g.peak_jerk(0.013), Some(peak_jerk(&all, 0.013)));
    let mut j = hillsim::sim::PeakJerk::new(0.05);
    for x in &all {
        j.observe(x.out.t, x.out.accel);
        assert!(
            j.kept() <= 102,
            "{} samples kept for 2 w = 100 ms at 1 ms",
            j.kept()
        );
    }
}

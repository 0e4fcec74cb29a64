//! Behaviour of the plant beyond the SPEC's figures: no chatter, the phase order of a ramp
//! under the paper's law, P10, every rear mode and transition, the switches D1, D3, D6, the
//! brake lag, snapshots, and refused parameters. Energy ledger checked in every case.

use crate::common;

use common::{assert_energy, run, Brake, Run};
use hillsim::control::LawKind;
use hillsim::plant::{Drive, EventKind, Inputs, Phase, Plant, RearMode, VehicleParams};

fn truck() -> VehicleParams {
    VehicleParams::default()
}

fn toggles(r: &Run) -> usize {
    r.samples
        .windows(2)
        .filter(|w| w[0].stuck != w[1].stuck || w[0].rear_mode != w[1].rear_mode)
        .count()
}

#[test]
fn stuck_in_roll_without_brake_does_not_chatter() {
    // Brake released, torque inside the stuck band of ROLL (below M_k,roll = 8,100 N m).
    let r = run(truck(), 1e-3, 10.0, &|_| 8_000.0, Brake::Pressure(&|_| 0.0));
    let after_first = &r.samples[1..];
    assert!(after_first
        .iter()
        .all(|s| s.stuck && s.rear_mode == RearMode::Roll && s.v == 0.0));
    assert_eq!(toggles(&r), 0);
    assert_energy(&r, "stuck in ROLL");
}

#[test]
fn ramps_under_the_paper_law_never_roll_back() {
    for (ramp_s, top) in [
        (3.0, 9_000.0),
        (10.0, 9_000.0),
        (20.0, 10_000.0),
        (40.0, 12_000.0),
    ] {
        let r = run(
            truck(),
            1e-3,
            ramp_s + 5.0,
            &move |t| (t / ramp_s).min(1.0) * top,
            Brake::Law(LawKind::Paper),
        );
        assert_eq!(
            r.phase_sequence(),
            [Phase::Stationary, Phase::Elastic, Phase::Rolling],
            "ramp to {top} N m over {ramp_s} s"
        );
        assert!(r.samples.iter().all(|s| s.v >= 0.0));
        assert!(r.last().v > 0.0, "moved off");
        assert_energy(&r, "paper-law ramp");
    }
}

#[test]
fn p10_torque_step_rolls_back_under_the_paper_law_not_under_the_safe_law() {
    let step = |law| run(truck(), 1e-3, 8.0, &|_| 4_500.0, Brake::Law(law));
    let paper = step(LawKind::Paper);
    assert!(
        paper.min_x() < -0.5,
        "paper law: rolled back only {} m",
        -paper.min_x()
    );
    assert!(paper
        .samples
        .iter()
        .any(|s| s.phase == Phase::Rollback && s.rear_mode == RearMode::Roll));
    assert_energy(&paper, "P10 paper");

    let safe = step(LawKind::Safe);
    assert!(safe.min_x() > -1e-6, "safe law: x went to {}", safe.min_x());
    assert_eq!(safe.modes_seen(), [RearMode::Hold]);
    // The elastic zone swings about its equilibrium and comes to rest there.
    let p = truck();
    let x_eq = (4_500.0 - 184.9) / (p.c_t * p.r_dw);
    assert!(safe.last().stuck && (safe.last().x - x_eq).abs() < 184.9 / (p.c_t * p.r_dw) * 1.01);
    assert_energy(&safe, "P10 safe");
}

#[test]
fn rollback_is_stopped_by_reapplying_the_brake_and_the_tyre_grips_again() {
    let brake = |t: f64| if t < 1.0 { 0.0 } else { 4.0 };
    let r = run(truck(), 1e-3, 4.0, &|_| 4_000.0, Brake::Pressure(&brake));
    assert!(r.at(0.9).phase == Phase::Rollback && r.at(0.9).rear_mode == RearMode::Roll);
    let last = r.last();
    assert!(last.stuck && last.rear_mode == RearMode::Hold, "{last:?}");
    let regrip = r.events.iter().any(|(t, e)| {
        *t > 1.0
            && matches!(
                e,
                EventKind::ModeChange {
                    from: RearMode::Roll,
                    to: RearMode::Hold
                }
            )
    });
    assert!(regrip, "{:?}", r.events);
    // The tyre carries the static reaction after gripping: F_h = grade - M_k / r_dw.
    let p = truck();
    let needed = p.weight() * p.alpha().sin() - 4_000.0 / p.r_dw;
    assert!(
        (last.f_h - needed).abs() < 1.0,
        "F_h = {} vs {needed}",
        last.f_h
    );
    assert_energy(&r, "roll-back and re-apply");
}

#[test]
fn slide_and_release_to_roll_with_momentum_jump() {
    // A torque beyond the rear tyres' adhesion drags the locked axle (P9 flagged), then the
    // brake is released and the rear wheels spin up (D5).
    let brake = |t: f64| if t < 2.0 { 12.0 } else { 0.0 };
    let r = run(truck(), 1e-3, 3.0, &|_| 30_000.0, Brake::Pressure(&brake));
    assert!(r.at(1.5).rear_mode == RearMode::Slide && r.at(1.5).phase == Phase::Sliding);
    assert!(r.at(1.5).flags.adhesion_exceeded, "P9 flag");
    assert!(
        r.at(1.5).omega_rear == 0.0 && r.at(1.5).v > 0.0,
        "locked wheels, body moving"
    );
    assert_eq!(r.last().rear_mode, RearMode::Roll);
    let l = r.plant.ledger();
    assert!(l.e_impact > 0.0, "spin-up loss booked: {l:?}");
    assert_energy(&r, "slide");
}

#[test]
fn damping_load_transfer_lag_and_locked_clutch_keep_the_ledger() {
    let variants = [
        VehicleParams {
            k_t: 5.0e4,
            ..truck()
        },
        VehicleParams {
            k_i: 1.0,
            ..truck()
        },
        VehicleParams {
            tau_b: 0.15,
            ..truck()
        },
        VehicleParams {
            clutch_locked: true,
            ..truck()
        },
    ];
    for p in variants {
        let label = format!(
            "k_t {} k_i {} tau_b {} locked {}",
            p.k_t, p.k_i, p.tau_b, p.clutch_locked
        );
        let r = run(
            p.clone(),
            1e-3,
            12.0,
            &|t| (t / 8.0).min(1.0) * 10_000.0,
            Brake::Law(LawKind::Safe),
        );
        assert!(r.last().v > 0.0, "{label}: moved off");
        assert_energy(&r, &label);
        if p.k_t > 0.0 {
            assert!(r.plant.ledger().e_damp > 0.0);
        }
    }
    // With inertial load transfer the front axle unloads while accelerating uphill.
    let r = run(
        VehicleParams {
            k_i: 1.0,
            ..truck()
        },
        1e-3,
        3.0,
        &|_| 12_000.0,
        Brake::Pressure(&|_| 0.0),
    );
    let r0 = run(truck(), 1e-3, 3.0, &|_| 12_000.0, Brake::Pressure(&|_| 0.0));
    assert!(r.last().accel > 0.0 && r.last().r_zw < r0.last().r_zw);
}

#[test]
fn brake_lag_follows_first_order() {
    let p = VehicleParams {
        tau_b: 0.2,
        ..truck()
    };
    // Standing braked at 3 bar, then 1 bar from t = 0.5 s: M_tb falls by 1 - 1/e in tau_b.
    let r = run(
        p,
        1e-3,
        1.5,
        &|_| 0.0,
        Brake::Pressure(&|t| if t < 0.5 { 3.0 } else { 1.0 }),
    );
    let (from, to) = (4_000.0 * (3.0 - 0.4), 4_000.0 * (1.0 - 0.4));
    assert_eq!(r.at(0.3).m_tb, from, "settled at the first pressure");
    let at = r.at(0.7).m_tb;
    let expected = to + (from - to) * (-1.0f64).exp();
    assert!(
        (at - expected).abs() < 0.01 * (from - to),
        "M_tb(tau) = {at}, expected {expected}"
    );
}

#[test]
fn transmission_torque_goes_through_the_drivetrain_efficiency() {
    let mut plant = Plant::new(truck()).unwrap();
    plant.step(
        &Inputs {
            drive: Drive::Transmission(200.0),
            brake_pressure_bar: 3.0,
        },
        1e-3,
    );
    assert!((plant.outputs().m_k - 200.0 * 40.0 * 0.87).abs() < 1e-9);
}

#[test]
fn a_snapshot_steps_exactly_like_the_original() {
    let mut a = Plant::new(truck()).unwrap();
    let input = |i: usize| Inputs {
        drive: Drive::Wheel(i as f64 * 3.0),
        brake_pressure_bar: if i < 2_500 { 3.0 } else { 0.0 },
    };
    for i in 0..2_000 {
        a.step(&input(i), 1e-3);
    }
    let mut b = a.clone();
    for i in 2_000..5_000 {
        a.step(&input(i), 1e-3);
        b.step(&input(i), 1e-3);
        assert_eq!(a.outputs(), b.outputs());
    }
    assert_eq!(a.ledger(), b.ledger());
}

#[test]
fn non_finite_inputs_are_flagged_and_taken_as_zero() {
    let mut plant = Plant::new(truck()).unwrap();
    plant.step(
        &Inputs {
            drive: Drive::Wheel(f64::NAN),
            brake_pressure_bar: 3.0,
        },
        1e-3,
    );
    assert!(plant.outputs().flags.input_not_finite);
    assert!(plant.outputs().x == 0.0 && plant.outputs().m_k == 0.0);
}

#[test]
fn parameters_that_would_break_the_state_are_refused_by_name() {
    let cases: Vec<(VehicleParams, &str)> = vec![
        (
            VehicleParams {
                m_a: -1.0,
                ..truck()
            },
            "m_a",
        ),
        (
            VehicleParams {
                c_t: 0.0,
                ..truck()
            },
            "c_t",
        ),
        (
            VehicleParams {
                r_dw: 0.0,
                ..truck()
            },
            "r_dw",
        ),
        (
            VehicleParams {
                k_t: -3.0,
                ..truck()
            },
            "k_t",
        ),
        (
            VehicleParams {
                wheelbase: 4.0,
                ..truck()
            },
            "wheelbase",
        ),
        (
            VehicleParams {
                eta_tr: 1.2,
                ..truck()
            },
            "eta_tr",
        ),
        (
            VehicleParams {
                alpha_deg: 95.0,
                ..truck()
            },
            "alpha_deg",
        ),
        (
            VehicleParams {
                j_kh: f64::NAN,
                ..truck()
            },
            "j_kh",
        ),
        (
            VehicleParams {
                k_i: 0.5,
                ..truck()
            },
            "k_i",
        ),
        (
            VehicleParams {
                c_t: 10.0,
                ..truck()
            },
            "wheelbase",
        ),
    ];
    for (p, name) in cases {
        let err = Plant::new(p).expect_err(name);
        assert_eq!(err.name, name, "{err}");
        assert!(err.to_string().contains(name));
    }
}

//! The acceptance figures of SPEC section 10 (0.5 % unless stated), at dt = 1 ms, and their
//! agreement with dt = 0.1 ms to 1e-3 relative; the energy ledger in every case (figure 8).

use crate::common;

use common::{assert_energy, rel, run, Brake, Run};
use hillsim::plant::{EventKind, Phase, Plant, RearMode, VehicleParams};

const TOL: f64 = 5e-3;

fn truck() -> VehicleParams {
    VehicleParams::default()
}

fn close(got: f64, want: f64, tol: f64, what: &str) {
    assert!(
        rel(got, want) <= tol,
        "{what}: got {got}, SPEC says {want} (tolerance {tol})"
    );
}

#[test]
fn figure_1_static_tyre_deformation() {
    close(truck().static_deformation(), 8.09e-3, TOL, "e");
    close(Plant::new(truck()).unwrap().e(), 8.09e-3, TOL, "plant e");
}

#[test]
fn figure_2_normal_loads_at_rest() {
    let plant = Plant::new(truck()).unwrap();
    let o = plant.outputs();
    close(o.r_zw, 41_097.0, TOL, "R_zw");
    close(o.r_zh, 50_682.0, TOL, "R_zh");
    let p = truck();
    close(
        o.r_zw + o.r_zh,
        p.weight() * p.alpha().cos(),
        1e-12,
        "R_zw + R_zh",
    );
}

/// Brake held at 3 bar (M_tb = 10,400 N m, more than the grade needs) with a constant torque.
fn held(m_k: f64, dt: f64, duration: f64) -> Run {
    run(
        truck(),
        dt,
        duration,
        &move |_| m_k,
        Brake::Pressure(&|_| 3.0),
    )
}

#[test]
fn figure_3_break_away_at_m_fw0_and_no_chatter_below_it() {
    let plant = Plant::new(truck()).unwrap();
    let m_fw0 = plant.outputs().r_zw * truck().a_fw;
    close(m_fw0, 184.9, TOL, "M_fw0");

    // 150 N m held for 10 s: x stays exactly 0, the body stays stuck, nothing toggles.
    let r = held(150.0, 1e-3, 10.0);
    assert!(r.samples.iter().all(|s| s.x == 0.0), "x moved at 150 N m");
    assert!(r
        .samples
        .iter()
        .all(|s| s.stuck && s.rear_mode == RearMode::Hold));
    assert!(r.samples.iter().all(|s| s.phase == Phase::Stationary));
    assert!(r.events.is_empty(), "events while stuck: {:?}", r.events);
    assert_energy(&r, "150 N m held");

    // Just above M_fw0 the body breaks away, just below it does not.
    let above = held(m_fw0 * 1.01, 1e-3, 1.0);
    assert!(above
        .events
        .iter()
        .any(|(_, e)| matches!(e, EventKind::BreakAway { dir, .. } if *dir > 0.0)));
    assert!(above.last().x > 0.0);
    let below = held(m_fw0 * 0.99, 1e-3, 1.0);
    assert!(below.events.is_empty() && below.last().x == 0.0);
}

#[test]
fn figure_4_roll_on_torque_and_holding_pressure() {
    let plant = Plant::new(truck()).unwrap();
    close(plant.m_k_roll(), 8_100.0, TOL, "M_k,roll");
    let p = truck();
    let holding_torque = p.weight() * p.alpha().sin() * p.r_dh;
    close(holding_torque, 7_687.0, TOL, "M_tb needed");
    let holding_pressure = holding_torque / p.k_b_nm_per_bar + p.p0_bar;
    close(holding_pressure, 2.32, TOL, "p needed");

    // Brake released: 1 % above M_k,roll the truck rolls uphill, 1 % below it stays put.
    let released = |m_k: f64| run(truck(), 1e-3, 3.0, &move |_| m_k, Brake::Pressure(&|_| 0.0));
    let up = released(8_100.0 * 1.01);
    assert!(up.last().v > 0.0 && up.last().rear_mode == RearMode::Roll);
    let stays = released(8_100.0 * 0.99);
    assert!(stays.last().stuck && stays.last().v == 0.0 && stays.min_x() >= 0.0);
    // The brake holds the truck with 1 % more than that pressure and not with 1 % less.
    let with = |bar: f64| run(truck(), 1e-3, 3.0, &|_| 0.0, Brake::Pressure(&move |_| bar));
    let holds = with(holding_pressure * 1.01);
    assert!(holds.modes_seen() == [RearMode::Hold] && holds.last().x == 0.0);
    // With 1 % less the brake alone cannot carry the grade and HOLD ends; the rolling
    // resistances still hold the truck (they are not in the SPEC's figure), so it re-grips.
    let slips = with(holding_pressure * 0.99);
    let left_hold = |r: &Run| {
        r.events.iter().any(|(_, e)| {
            matches!(
                e,
                EventKind::ModeChange {
                    from: RearMode::Hold,
                    to: RearMode::Roll
                }
            )
        })
    };
    assert!(left_hold(&slips) && !left_hold(&holds));
    assert!(slips.last().stuck && slips.min_x() > -1e-3);
    // With 10 % less nothing holds it: it rolls back.
    let rolls = with(holding_pressure * 0.9);
    assert!(rolls.last().v < 0.0 && rolls.last().phase == Phase::Rollback);
    for r in [&up, &stays, &holds, &slips, &rolls] {
        assert_energy(r, "figure 4");
    }
}

/// Figure 5: brake held, M_k ramped slowly to 7,000 N m and held: rest position.
fn figure_5_rest(dt: f64) -> Run {
    run(
        truck(),
        dt,
        25.0,
        &|t| (t / 20.0).min(1.0) * 7_000.0,
        Brake::Pressure(&|_| 3.0),
    )
}

#[test]
fn figure_5_elastic_rest_position() {
    let r = figure_5_rest(1e-3);
    assert_eq!(r.modes_seen(), [RearMode::Hold], "HOLD throughout");
    let last = r.last();
    assert!(last.stuck && last.v == 0.0, "at rest at the end");
    let p = truck();
    let lo = (7_000.0 - 184.9) / (p.c_t * p.r_dw);
    let hi = (7_000.0 + 184.9) / (p.c_t * p.r_dw);
    close(lo, 7.17e-3, TOL, "lower bound");
    close(hi, 7.56e-3, TOL, "upper bound");
    assert!(
        last.x >= lo * (1.0 - TOL) && last.x <= hi * (1.0 + TOL),
        "x = {}",
        last.x
    );
    assert_energy(&r, "figure 5");
}

/// Figures 6 and 7: brake released from rest, constant wheel torque; acceleration at t = 3 s.
fn released_accel(m_k: f64, clutch_locked: bool, dt: f64) -> (f64, Run) {
    let p = VehicleParams {
        clutch_locked,
        ..truck()
    };
    let r = run(p, dt, 3.0, &move |_| m_k, Brake::Pressure(&|_| 0.0));
    (r.last().accel, r)
}

#[test]
fn figure_6_steady_acceleration_in_roll() {
    let (a, r) = released_accel(9_000.0, false, 1e-3);
    close(a, 0.186, TOL, "dv/dt with c_L = 0");
    assert_eq!(r.last().rear_mode, RearMode::Roll);
    assert_energy(&r, "figure 6");
    let (a, r) = released_accel(9_000.0, true, 1e-3);
    close(a, 0.096, TOL, "dv/dt with c_L = 1");
    assert_energy(&r, "figure 6, c_L = 1");
}

#[test]
fn figure_7_rollback_acceleration() {
    let (a, r) = released_accel(4_000.0, false, 1e-3);
    close(a, -0.677, TOL, "roll-back dv/dt");
    assert_eq!(r.last().phase, Phase::Rollback);
    assert_energy(&r, "figure 7");
}

#[test]
fn figures_agree_at_1ms_and_0_1ms() {
    let agree = |a: f64, b: f64, what: &str| {
        assert!(rel(a, b) <= 1e-3, "{what}: {a} at 1 ms, {b} at 0.1 ms");
    };
    let (r1, r2) = (figure_5_rest(1e-3), figure_5_rest(1e-4));
    agree(r1.last().x, r2.last().x, "figure 5 rest x");
    for (m_k, locked) in [(9_000.0, false), (9_000.0, true), (4_000.0, false)] {
        let (a1, run1) = released_accel(m_k, locked, 1e-3);
        let (a2, run2) = released_accel(m_k, locked, 1e-4);
        agree(a1, a2, "acceleration");
        agree(run1.last().x, run2.last().x, "x after 3 s");
        agree(run1.last().v, run2.last().v, "v after 3 s");
    }
    let held = |dt: f64| run(truck(), dt, 3.0, &|_| 150.0, Brake::Pressure(&|_| 3.0));
    assert_eq!(held(1e-3).last().x, held(1e-4).last().x);
}

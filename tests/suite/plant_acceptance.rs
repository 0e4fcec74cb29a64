//! The acceptance figures of SPEC section 10 (0.5 % unless stated), at dt = 1 ms, and their
//! agreement with dt = 0.1 ms to 1e-3 relative; the energy ledger in every case (figure 8).
//! In fuel mode (SPEC section 7): the locked steady states of D11 at the end of the paper's
//! Fig. 4 runs, and a run whose clutch locks, unlocks and locks again with the ledger closed.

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

/// A paper Fig. 4 scenario run to its end, and its last output row.
fn fuel_figure(file: &str) -> (hillsim::sim::RunResult, hillsim::plant::Outputs) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(file);
    let scenario = hillsim::config::load_scenario(&path).unwrap_or_else(|e| panic!("{e}"));
    let mut last = None;
    let result = hillsim::sim::run_scenario(&scenario, |s| last = Some(s.out)).unwrap();
    (result, last.expect("rows"))
}

#[test]
fn fuel_figures_end_at_the_locked_steady_states_of_d11() {
    let p = truck();
    let m_k_roll = Plant::new(truck()).unwrap().m_k_roll();
    for (file, h, rpm, v) in [
        ("paper-fig4a.toml", 0.15, 914.9, 1.099),
        ("paper-fig4b.toml", 0.40, 1402.4, 1.684),
    ] {
        let (result, last) = fuel_figure(file);
        assert!(!result.stalled, "{file} stalled");
        assert!(
            last.clutch_locked && last.rear_mode == RearMode::Roll,
            "{file}"
        );
        close(last.engine_rpm, rpm, TOL, "engine speed at the end");
        close(last.v, v, TOL, "v at the end");
        // The same steady state from SPEC section 7's formulas: the governor equilibrium with
        // M_k = M_k,roll, and v from the locked clutch's constraint (D11).
        let n = 700.0 + h * (2650.0 - 700.0) - m_k_roll / (3.0 * p.u_tr * p.eta_tr);
        let r_kw = p.r_dw - p.lambda * m_k_roll;
        close(
            last.engine_rpm,
            n,
            1e-4,
            "engine speed, governor equilibrium",
        );
        close(
            last.v,
            std::f64::consts::PI * n / 30.0 * r_kw / p.u_tr,
            1e-4,
            "v, D11",
        );
        assert_eq!(last.clutch_slip, 0.0, "{file}: a locked clutch has no slip");
        let events = &result.summary.events;
        let locks = events
            .iter()
            .filter(|e| e.kind == EventKind::ClutchLocked)
            .count();
        let unlocks = events
            .iter()
            .filter(|e| e.kind == EventKind::ClutchUnlocked)
            .count();
        assert_eq!((locks, unlocks), (1, 0), "{file}: {events:?}");
        let l = result.summary.energy;
        assert!(l.residual_rel < 1e-3, "{file}: {l:?}");
        for (name, value) in l.losses() {
            assert!(value >= 0.0, "{file}: loss {name} = {value}");
        }
    }
}

/// Fuel supply 40 %, the paper's brake law, and a hard brake pulse after the clutch has
/// locked: the body decelerates so hard that the locked clutch would have to carry more than
/// its capacity (`M_e - J_e u_tr dv/dt / r_kw > T_c,max`), so it unlocks, and locks again once
/// the brake is off.
fn lock_unlock_run() -> (Run, f64) {
    use hillsim::control::{BrakeLaw, LawKind};
    use hillsim::plant::{Drive, Inputs};
    let p = truck();
    let mut plant = Plant::new(p.clone()).unwrap();
    let mut law = BrakeLaw::new(LawKind::Paper, &p, 1.2);
    let dt = 1e-3;
    let mut samples = Vec::new();
    let mut events = Vec::new();
    let mut worst = 0.0f64;
    for i in 0..12_000 {
        let t = i as f64 * dt;
        let pulse = (5.0..5.4).contains(&t);
        let pressure = law.pressure(plant.outputs().x, plant.outputs().m_k);
        let inputs = Inputs {
            drive: Drive::Fuel(0.4),
            brake_pressure_bar: if pulse { 8.0 } else { pressure },
        };
        events.extend(plant.step(&inputs, dt).iter().map(|e| (e.t, e.kind)));
        samples.push(*plant.outputs());
        worst = worst.max(plant.ledger().residual_rel);
    }
    (
        Run {
            plant,
            samples,
            events,
        },
        worst,
    )
}

#[test]
fn fuel_clutch_locks_unlocks_and_locks_again_with_the_ledger_closed() {
    let (r, worst) = lock_unlock_run();
    let clutch: Vec<(f64, EventKind)> = r
        .events
        .iter()
        .copied()
        .filter(|(_, e)| matches!(e, EventKind::ClutchLocked | EventKind::ClutchUnlocked))
        .collect();
    eprintln!("clutch events: {clutch:?}");
    let kinds: Vec<EventKind> = clutch.iter().map(|&(_, e)| e).collect();
    assert_eq!(
        kinds,
        [
            EventKind::ClutchLocked,
            EventKind::ClutchUnlocked,
            EventKind::ClutchLocked
        ],
        "{clutch:?}"
    );
    let (t_lock, t_unlock, t_relock) = (clutch[0].0, clutch[1].0, clutch[2].0);
    assert!(t_lock < 5.0 && (5.0..5.4).contains(&t_unlock) && t_relock > t_unlock);
    assert!(!r.last().flags.stalled && r.last().clutch_locked);
    // Unlocked, the clutch slips; locked, it does not (D11).
    let between = r.at(0.5 * (t_unlock + t_relock));
    assert!(!between.clutch_locked && between.clutch_slip != 0.0);
    assert!(r
        .samples
        .iter()
        .filter(|s| s.clutch_locked)
        .all(|s| s.clutch_slip == 0.0));
    // The ledger closes at every step through the lock, the unlock and the second lock.
    assert!(worst < 1e-3, "largest residual {worst:.3e}");
    assert_energy(&r, "lock, unlock and lock again");
    let l = r.plant.ledger();
    assert!(l.e_clutch != 0.0 && l.e_radius != 0.0, "{l:?}");
}

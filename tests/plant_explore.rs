mod common;
use common::*;
use hillsim::control::brake_law::LawKind;
use hillsim::plant::VehicleParams;

#[test]
fn explore() {
    let p = VehicleParams::default();
    let r = run(p.clone(), 1e-3, 4.0, &|_| 9000.0, Brake::Pressure(&|_| 0.0));
    println!("fig6 a={} ledger={:?}", r.at(3.0).accel, r.plant.ledger());
    let r = run(p.clone(), 1e-3, 4.0, &|_| 4000.0, Brake::Pressure(&|_| 0.0));
    println!("fig7 a={} ledger={:?}", r.at(3.0).accel, r.plant.ledger());
    let r = run(
        p.clone(),
        1e-3,
        25.0,
        &|t| (t / 20.0).min(1.0) * 7000.0,
        Brake::Pressure(&|_| 3.0),
    );
    println!(
        "fig5 x={} v={} modes={:?} events={} ledger={:?}",
        r.last().x,
        r.last().v,
        r.modes_seen(),
        r.events.len(),
        r.plant.ledger()
    );
    let r = run(
        p.clone(),
        1e-3,
        15.0,
        &|t| (t / 10.0).min(1.0) * 9000.0,
        Brake::Law(LawKind::Paper),
    );
    println!(
        "ramp phases={:?} minx={} x={} events={} ledger={:?}",
        r.phase_sequence(),
        r.min_x(),
        r.last().x,
        r.events.len(),
        r.plant.ledger()
    );
    let r = run(
        p.clone(),
        1e-3,
        6.0,
        &|_| 4500.0,
        Brake::Law(LawKind::Paper),
    );
    println!(
        "p10 paper phases={:?} minx={}",
        r.phase_sequence(),
        r.min_x()
    );
    let r = run(p.clone(), 1e-3, 6.0, &|_| 4500.0, Brake::Law(LawKind::Safe));
    println!(
        "p10 safe phases={:?} minx={} x={} ledger={:?}",
        r.phase_sequence(),
        r.min_x(),
        r.last().x,
        r.plant.ledger()
    );
}

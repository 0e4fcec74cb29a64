//! Helpers shared by the plant tests: run the plant under simple input laws and record it.

#![allow(dead_code)]

use hillsim::control::{BrakeLaw, LawKind};
use hillsim::plant::{Drive, EventKind, Inputs, Outputs, Phase, Plant, RearMode, VehicleParams};

/// One recorded run.
pub struct Run {
    pub plant: Plant,
    pub samples: Vec<Outputs>,
    pub events: Vec<(f64, EventKind)>,
}

impl Run {
    pub fn last(&self) -> &Outputs {
        self.samples.last().expect("at least one step")
    }

    /// Phases in order of appearance, repeats collapsed.
    pub fn phase_sequence(&self) -> Vec<Phase> {
        let mut seq: Vec<Phase> = Vec::new();
        for s in &self.samples {
            if seq.last() != Some(&s.phase) {
                seq.push(s.phase);
            }
        }
        seq
    }

    pub fn modes_seen(&self) -> Vec<RearMode> {
        let mut seq: Vec<RearMode> = Vec::new();
        for s in &self.samples {
            if seq.last() != Some(&s.rear_mode) {
                seq.push(s.rear_mode);
            }
        }
        seq
    }

    pub fn min_x(&self) -> f64 {
        self.samples
            .iter()
            .map(|s| s.x)
            .fold(f64::INFINITY, f64::min)
    }

    /// Output at (the step ending nearest to) time `t`.
    pub fn at(&self, t: f64) -> &Outputs {
        self.samples
            .iter()
            .min_by(|a, b| (a.t - t).abs().total_cmp(&(b.t - t).abs()))
            .unwrap()
    }
}

/// Brake command for a run.
pub enum Brake<'a> {
    Pressure(&'a dyn Fn(f64) -> f64),
    Law(LawKind),
}

/// Runs the default truck (or `params`) for `duration` with wheel torque `m_k(t)` and a brake.
pub fn run(
    params: VehicleParams,
    dt: f64,
    duration: f64,
    m_k: &dyn Fn(f64) -> f64,
    brake: Brake,
) -> Run {
    let mut plant = Plant::new(params.clone()).expect("valid parameters");
    let mut law = match brake {
        Brake::Law(kind) => Some(BrakeLaw::new(kind, &params, 1.2)),
        Brake::Pressure(_) => None,
    };
    let steps = (duration / dt).round() as usize;
    let mut samples = Vec::with_capacity(steps);
    let mut events = Vec::new();
    for i in 0..steps {
        let t = i as f64 * dt;
        let torque = m_k(t);
        let pressure = match (&mut law, &brake) {
            (Some(l), _) => l.pressure(plant.outputs().x, torque),
            (None, Brake::Pressure(f)) => f(t),
            (None, Brake::Law(_)) => unreachable!(),
        };
        let ev = plant.step(
            &Inputs {
                drive: Drive::Wheel(torque),
                brake_pressure_bar: pressure,
            },
            dt,
        );
        events.extend(ev.iter().map(|e| (e.t, e.kind)));
        samples.push(*plant.outputs());
    }
    Run {
        plant,
        samples,
        events,
    }
}

/// Asserts the ledger of SPEC section 8: residual below 0.1 % and every loss term >= 0.
pub fn assert_energy(run: &Run, what: &str) {
    let l = run.plant.ledger();
    assert!(
        l.residual_rel < 1e-3,
        "{what}: energy residual {:.3e} of {:.1} J ({l:?})",
        l.residual_rel,
        l.e_abs
    );
    for (name, value) in l.losses() {
        assert!(
            value >= -1e-9 * l.e_abs.max(1.0),
            "{what}: loss {name} = {value} < 0 ({l:?})"
        );
    }
}

/// Relative difference.
pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

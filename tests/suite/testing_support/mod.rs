//! Synthetic records for the verdict and report tests: a truck at rest, reshaped per sample.

#![allow(dead_code)]

use hillsim::plant::{Phase, Plant, RearMode, VehicleParams};
use hillsim::sim::{RunFigures, Sample, Validity};
use hillsim::testing::TestRecord;

/// `M_k,roll` of the synthetic records [N m].
pub const M_K_ROLL: f64 = 8100.0;
/// `p0` of the synthetic records [bar].
pub const P0: f64 = 0.4;

/// A sample of a truck held at rest at time `t`, with the brake at 3 bar.
pub fn sample(t: f64) -> Sample {
    let mut out = *Plant::new(VehicleParams::default())
        .expect("the default truck")
        .outputs();
    out.t = t;
    out.x = 0.0;
    out.v = 0.0;
    out.accel = 0.0;
    out.m_k = 0.0;
    out.m_fw = 0.0;
    out.phase = Phase::Stationary;
    out.rear_mode = RearMode::Hold;
    out.stuck = true;
    Sample::offline(out, 3.0)
}

/// The peak-jerk windows a synthetic record tracks [s].
pub const JERK_WINDOWS: [f64; 2] = [0.05, 0.1];

/// Samples of `duration` s every `step` s, each shaped by `f`.
pub fn samples_every(step: f64, duration: f64, f: impl Fn(&mut Sample)) -> Vec<Sample> {
    let n = (duration / step).round() as usize;
    (0..=n)
        .map(|i| {
            let mut s = sample(i as f64 * step);
            f(&mut s);
            s
        })
        .collect()
}

/// The record of `samples` (a valid simulation, peak jerk over [`JERK_WINDOWS`]).
pub fn record_of(samples: &[Sample]) -> TestRecord {
    let figures = RunFigures::of(samples, M_K_ROLL, P0, &JERK_WINDOWS);
    TestRecord {
        runner: "synthetic".into(),
        validity: Validity::judge(figures.non_finite(), None),
        figures,
        messages: Vec::new(),
        faults_fired: Vec::new(),
        m_k_roll: M_K_ROLL,
        p0_bar: P0,
        e_m: 0.00809,
        start_wait: Default::default(),
    }
}

/// A record of `duration` s sampled every `step` s, each sample shaped by `f`.
pub fn record_every(step: f64, duration: f64, f: impl Fn(&mut Sample)) -> TestRecord {
    record_of(&samples_every(step, duration, f))
}

/// As [`record_every`], every millisecond.
pub fn record(duration: f64, f: impl Fn(&mut Sample)) -> TestRecord {
    record_every(1e-3, duration, f)
}

/// As [`samples_every`], every millisecond.
pub fn samples(duration: f64, f: impl Fn(&mut Sample)) -> Vec<Sample> {
    samples_every(1e-3, duration, f)
}

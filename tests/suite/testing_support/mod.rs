//! Synthetic records for the verdict and report tests: a truck at rest, reshaped per sample.

#![allow(dead_code)]

use hillsim::plant::{Phase, Plant, RearMode, VehicleParams};
use hillsim::sim::Sample;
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

/// A record of `duration` s sampled every `step` s, each sample shaped by `f`.
pub fn record_every(step: f64, duration: f64, f: impl Fn(&mut Sample)) -> TestRecord {
    let n = (duration / step).round() as usize;
    let samples = (0..=n)
        .map(|i| {
            let mut s = sample(i as f64 * step);
            f(&mut s);
            s
        })
        .collect();
    TestRecord {
        runner: "synthetic".into(),
        samples,
        messages: Vec::new(),
        faults_fired: Vec::new(),
        m_k_roll: M_K_ROLL,
        p0_bar: P0,
        e_m: 0.00809,
        start_wait: Default::default(),
    }
}

/// As [`record_every`], every millisecond.
pub fn record(duration: f64, f: impl Fn(&mut Sample)) -> TestRecord {
    record_every(1e-3, duration, f)
}

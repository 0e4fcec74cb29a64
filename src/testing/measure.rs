//! The figures assertions are judged on, computed from a [`TestRecord`]'s samples.
//!
//! Owns the definitions of roll-back, move-off time, time in a phase, peak jerk (filtered, see
//! `Check::MaxPeakJerk`), brake-release delay and timeout flags over a record. It must not
//! compare with limits (that is `super::evaluate`) nor print.

use super::assertion::InputSel;
use super::record::{RecordSample, TestRecord};
use crate::plant::{Phase, RearMode};
use crate::sim::analysis::MOVE_OFF_DISTANCE;

/// Largest distance behind the braked rest position `max(0, -min x)` [m] and where it was.
pub fn largest_rollback(samples: &[RecordSample]) -> (f64, Option<f64>) {
    let deepest = samples
        .iter()
        .min_by(|a, b| a.x.total_cmp(&b.x))
        .filter(|s| s.x < 0.0);
    match deepest {
        Some(s) => (-s.x, Some(s.t)),
        None => (0.0, None),
    }
}

/// First time `x >= MOVE_OFF_DISTANCE` (0.1 m) [s].
pub fn time_to_move_off(samples: &[RecordSample]) -> Option<f64> {
    samples
        .iter()
        .find(|s| s.x >= MOVE_OFF_DISTANCE)
        .map(|s| s.t)
}

/// Time spent in `phase` (in `mode`, if given) [s], and the first sample time there. A sample
/// stands for the interval since the one before it.
pub fn time_in_phase(
    samples: &[RecordSample],
    phase: Phase,
    mode: Option<RearMode>,
) -> (f64, Option<f64>) {
    time_where(samples, |s| {
        s.phase == phase && mode.is_none_or(|m| s.rear_mode == m)
    })
}

/// Peak `|jerk|` [m/s^3] and its time, jerk as defined on `Check::MaxPeakJerk` with window
/// `w`; `None` when the record is shorter than `2 w`.
pub fn peak_jerk(samples: &[RecordSample], w: f64) -> Option<(f64, f64)> {
    if samples.len() < 2 {
        return None;
    }
    // A[i]: trapezoidal integral of the acceleration from the first sample to sample i.
    let mut area = Vec::with_capacity(samples.len());
    area.push(0.0);
    for pair in samples.windows(2) {
        let dt = pair[1].t - pair[0].t;
        let last = area.last().copied().unwrap_or(0.0);
        area.push(last + 0.5 * (pair[0].accel + pair[1].accel) * dt);
    }
    let t0 = samples[0].t;
    // Relative slack so that a window ending exactly on the first sample counts.
    let eps = 1e-9 * w.max(1.0);
    let mut peak: Option<(f64, f64)> = None;
    for (i, s) in samples.iter().enumerate() {
        if s.t - 2.0 * w < t0 - eps {
            continue;
        }
        let a1 = area_at(samples, &area, s.t - w);
        let a2 = area_at(samples, &area, (s.t - 2.0 * w).max(t0));
        let j = ((area[i] - 2.0 * a1 + a2) / (w * w)).abs();
        if peak.is_none_or(|(p, _)| j > p) {
            peak = Some((j, s.t));
        }
    }
    peak
}

/// The integral `A` at time `t`, linear between samples (clamped to the record).
fn area_at(samples: &[RecordSample], area: &[f64], t: f64) -> f64 {
    let k = samples.partition_point(|s| s.t <= t);
    if k == 0 {
        return area[0];
    }
    if k == samples.len() {
        return area[k - 1];
    }
    let (s0, s1) = (&samples[k - 1], &samples[k]);
    let f = (t - s0.t) / (s1.t - s0.t);
    // The exact integral of the linear acceleration over [s0.t, t].
    let a_t = s0.accel + f * (s1.accel - s0.accel);
    area[k - 1] + 0.5 * (s0.accel + a_t) * (t - s0.t)
}

/// When the wheel torque first reached `M_k,roll`, and the first time at or after it that the
/// brake pressure was at or below `p0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BrakeRelease {
    /// First time `M_k >= M_k,roll` [s].
    pub torque_sufficient_s: Option<f64>,
    /// First time at or after it with `p <= p0` [s].
    pub released_s: Option<f64>,
    /// Pressure at the last sample [bar].
    pub final_pressure_bar: f64,
}

/// The brake release figures of a record.
pub fn brake_release(record: &TestRecord) -> BrakeRelease {
    let s = &record.samples;
    let start = s.iter().position(|x| x.m_k >= record.m_k_roll);
    let released = start.and_then(|i| {
        s[i..]
            .iter()
            .find(|x| x.brake_pressure_bar <= record.p0_bar)
            .map(|x| x.t)
    });
    BrakeRelease {
        torque_sufficient_s: start.map(|i| s[i].t),
        released_s: released,
        final_pressure_bar: s.last().map_or(f64::NAN, |x| x.brake_pressure_bar),
    }
}

/// Time the selected timeout flag(s) were up [s], and when first.
pub fn timeout_time(samples: &[RecordSample], input: InputSel) -> (f64, Option<f64>) {
    let up = |s: &RecordSample| match input {
        InputSel::Torque => s.torque_timeout,
        InputSel::Brake => s.brake_timeout,
        InputSel::Any => s.torque_timeout || s.brake_timeout,
    };
    time_where(samples, up)
}

/// Time during which `hit` holds [s] (a sample stands for the interval since the one before
/// it), and the first sample time it holds.
fn time_where(samples: &[RecordSample], hit: impl Fn(&RecordSample) -> bool) -> (f64, Option<f64>) {
    let mut total = 0.0;
    let mut first = None;
    for (i, s) in samples.iter().enumerate() {
        if hit(s) {
            first.get_or_insert(s.t);
            if i > 0 {
                total += s.t - samples[i - 1].t;
            }
        }
    }
    (total, first)
}

//! The figures of a run: what the summary reports and what assertions are judged on, each
//! defined once.
//!
//! Owns the definitions of roll-back and move-off time (as trackers fed one sample at a
//! time, which `super::analysis` uses for the summary, and over a run's samples for the
//! verdicts, so the two cannot disagree), time in a phase, peak jerk (filtered, see
//! `crate::config::Check::MaxPeakJerk`), brake-release delay, timeout time, and the account
//! of what each declared fault did ([`FaultFiring`]). It must not compare with limits (that
//! is `crate::testing::evaluate`) nor print.

use serde::Serialize;

use super::sample::Sample;
use crate::config::{Fault, InputSel};
use crate::plant::{Phase, RearMode};

/// A body has moved off once it is this far uphill of its braked rest position [m].
pub const MOVE_OFF_DISTANCE: f64 = 0.1;

/// The largest distance behind the braked rest position, `max(0, -min x)`, fed one sample
/// at a time.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Rollback {
    /// The lowest `x` so far [m] and the first time it was there [s].
    deepest: Option<(f64, f64)>,
}

impl Rollback {
    /// Takes the displacement `x` [m] at time `t` [s].
    pub fn observe(&mut self, t: f64, x: f64) {
        if self.deepest.is_none_or(|(low, _)| x < low) {
            self.deepest = Some((x, t));
        }
    }

    /// The distance [m] and when it was deepest (`None` when never behind the rest position).
    pub fn largest(&self) -> (f64, Option<f64>) {
        match self.deepest {
            Some((x, t)) if x < 0.0 => (-x, Some(t)),
            _ => (0.0, None),
        }
    }
}

/// The first time the body is [`MOVE_OFF_DISTANCE`] uphill of its rest position, fed one
/// sample at a time.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct MoveOff {
    at: Option<f64>,
}

impl MoveOff {
    /// Takes the displacement `x` [m] at time `t` [s].
    pub fn observe(&mut self, t: f64, x: f64) {
        if self.at.is_none() && x >= MOVE_OFF_DISTANCE {
            self.at = Some(t);
        }
    }

    /// When it moved off [s].
    pub fn time(&self) -> Option<f64> {
        self.at
    }
}

/// Largest distance behind the braked rest position `max(0, -min x)` [m] and where it was.
pub fn largest_rollback(samples: &[Sample]) -> (f64, Option<f64>) {
    let mut r = Rollback::default();
    for s in samples {
        r.observe(s.out.t, s.out.x);
    }
    r.largest()
}

/// First time `x >= MOVE_OFF_DISTANCE` (0.1 m) [s].
pub fn time_to_move_off(samples: &[Sample]) -> Option<f64> {
    let mut m = MoveOff::default();
    for s in samples {
        m.observe(s.out.t, s.out.x);
    }
    m.time()
}

/// Time spent in `phase` (in `mode`, if given) [s], and the first sample time there. A sample
/// stands for the interval since the one before it.
pub fn time_in_phase(
    samples: &[Sample],
    phase: Phase,
    mode: Option<RearMode>,
) -> (f64, Option<f64>) {
    time_where(samples, |s| {
        s.out.phase == phase && mode.is_none_or(|m| s.out.rear_mode == m)
    })
}

/// Peak `|jerk|` [m/s^3] and its time, jerk as defined on `crate::config::Check::MaxPeakJerk` with window
/// `w`; `None` when the record is shorter than `2 w`.
pub fn peak_jerk(samples: &[Sample], w: f64) -> Option<(f64, f64)> {
    if samples.len() < 2 {
        return None;
    }
    // A[i]: trapezoidal integral of the acceleration from the first sample to sample i.
    let mut area = Vec::with_capacity(samples.len());
    area.push(0.0);
    for pair in samples.windows(2) {
        let dt = pair[1].out.t - pair[0].out.t;
        let last = area.last().copied().unwrap_or(0.0);
        area.push(last + 0.5 * (pair[0].out.accel + pair[1].out.accel) * dt);
    }
    let t0 = samples[0].out.t;
    // Relative slack so that a window ending exactly on the first sample counts.
    let eps = 1e-9 * w.max(1.0);
    let mut peak: Option<(f64, f64)> = None;
    for (i, s) in samples.iter().enumerate() {
        let t = s.out.t;
        if t - 2.0 * w < t0 - eps {
            continue;
        }
        let a1 = area_at(samples, &area, t - w);
        let a2 = area_at(samples, &area, (t - 2.0 * w).max(t0));
        let j = ((area[i] - 2.0 * a1 + a2) / (w * w)).abs();
        if peak.is_none_or(|(p, _)| j > p) {
            peak = Some((j, t));
        }
    }
    peak
}

/// The integral `A` at time `t`, linear between samples (clamped to the record).
fn area_at(samples: &[Sample], area: &[f64], t: f64) -> f64 {
    let k = samples.partition_point(|s| s.out.t <= t);
    if k == 0 {
        return area[0];
    }
    if k == samples.len() {
        return area[k - 1];
    }
    let (s0, s1) = (&samples[k - 1].out, &samples[k].out);
    let f = (t - s0.t) / (s1.t - s0.t);
    // The exact integral of the linear acceleration over [s0.t, t].
    let a_t = s0.accel + f * (s1.accel - s0.accel);
    area[k - 1] + 0.5 * (s0.accel + a_t) * (t - s0.t)
}

/// When the wheel torque first reached `M_k,roll`, when the brake was released relative to
/// that, and whether it was applied again afterwards.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BrakeRelease {
    /// First time `M_k >= M_k,roll` [s].
    pub torque_sufficient_s: Option<f64>,
    /// A release before that: the first time the pressure fell to `p0` or below after having
    /// been above it, while `M_k < M_k,roll` (the paper's law, SPEC P10), with `M_k` then
    /// [s, N m]. The samples before the brake was first applied (a plant waiting for its first
    /// brake frame reports 0 bar) are no release.
    pub early: Option<(f64, f64)>,
    /// First time at or after `torque_sufficient_s` with `p <= p0` [s].
    pub released_s: Option<f64>,
    /// First time after `released_s` that the pressure rose above `p0` again, and that
    /// pressure [s, bar]: the brake was not released for good.
    pub reapplied: Option<(f64, f64)>,
    /// Pressure at the last sample [bar].
    pub final_pressure_bar: f64,
}

/// The brake release figures of a run's samples, for a vehicle with roll-on torque
/// `m_k_roll` [N m] and brake threshold `p0_bar` [bar].
pub fn brake_release(s: &[Sample], m_k_roll: f64, p0_bar: f64) -> BrakeRelease {
    let start = s.iter().position(|x| x.out.m_k >= m_k_roll);
    let before = &s[..start.unwrap_or(s.len())];
    let early = before
        .iter()
        .position(|x| x.pressure_bar > p0_bar)
        .and_then(|applied| {
            before[applied..]
                .iter()
                .find(|x| x.pressure_bar <= p0_bar)
                .map(|x| (x.out.t, x.out.m_k))
        });
    let released = start.and_then(|i| {
        s[i..]
            .iter()
            .position(|x| x.pressure_bar <= p0_bar)
            .map(|k| i + k)
    });
    let reapplied = released.and_then(|i| {
        s[i..]
            .iter()
            .find(|x| x.pressure_bar > p0_bar)
            .map(|x| (x.out.t, x.pressure_bar))
    });
    BrakeRelease {
        torque_sufficient_s: start.map(|i| s[i].out.t),
        early,
        released_s: released.map(|i| s[i].out.t),
        reapplied,
        final_pressure_bar: s.last().map_or(f64::NAN, |x| x.pressure_bar),
    }
}

/// Time the selected timeout flag(s) were up [s], and when first.
pub fn timeout_time(samples: &[Sample], input: InputSel) -> (f64, Option<f64>) {
    let up = |s: &Sample| match input {
        InputSel::Torque => s.torque_timeout,
        InputSel::Brake => s.brake_timeout,
        InputSel::Any => s.torque_timeout || s.brake_timeout,
    };
    time_where(samples, up)
}

/// Time during which `hit` holds [s] (a sample stands for the interval since the one before
/// it), and the first sample time it holds.
fn time_where(samples: &[Sample], hit: impl Fn(&Sample) -> bool) -> (f64, Option<f64>) {
    let mut total = 0.0;
    let mut first = None;
    for (i, s) in samples.iter().enumerate() {
        if hit(s) {
            first.get_or_insert(s.out.t);
            if i > 0 {
                total += s.out.t - samples[i - 1].out.t;
            }
        }
    }
    (total, first)
}

/// What one declared fault did during a run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FaultFiring {
    /// Index of the `[[fault]]` entry in the scenario file, from 0.
    pub fault_index: usize,
    /// The fault in words (`Fault::describe`).
    pub description: String,
    /// Times it acted on a frame (or, for a window, frames it suppressed).
    pub count: u64,
    /// First time it acted [s]; `None` when it never did.
    pub first_s: Option<f64>,
    /// Last time it acted [s].
    pub last_s: Option<f64>,
}

impl FaultFiring {
    /// The entry for `fault`, not fired yet (a runner makes one per fault and calls
    /// [`FaultFiring::fired`] each time the fault acts).
    pub fn new(fault: &Fault) -> FaultFiring {
        FaultFiring {
            fault_index: fault.index,
            description: fault.describe(),
            count: 0,
            first_s: None,
            last_s: None,
        }
    }

    /// Notes that the fault acted at time `t_s` [s].
    pub fn fired(&mut self, t_s: f64) {
        self.count += 1;
        self.first_s.get_or_insert(t_s);
        self.last_s = Some(t_s);
    }
}

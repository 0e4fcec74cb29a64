//! The figures of a run: what the summary reports and what assertions are judged on, each
//! defined once.
//!
//! Owns the definitions of roll-back and move-off time, time in a phase, brake-release delay
//! and timeout time, each as a tracker fed one sample at a time (which `super::analysis` uses
//! for the summary and `super::run_figures` for the verdicts, so the two cannot disagree) and
//! over a slice of samples, and the account of what each declared fault did
//! ([`FaultFiring`]). Peak jerk is `super::jerk`'s (re-exported here). It must not compare with limits (that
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

pub use super::jerk::{peak_jerk, PeakJerk};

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

/// The brake release figures, fed one sample at a time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BrakeReleaseTracker {
    m_k_roll: f64,
    p0_bar: f64,
    /// The pressure has been above `p0` (before `M_k,roll` was reached).
    applied: bool,
    figures: BrakeRelease,
}

impl BrakeReleaseTracker {
    /// A tracker for a vehicle with roll-on torque `m_k_roll` [N m] and brake threshold
    /// `p0_bar` [bar].
    pub fn new(m_k_roll: f64, p0_bar: f64) -> Self {
        BrakeReleaseTracker {
            m_k_roll,
            p0_bar,
            applied: false,
            figures: BrakeRelease {
                torque_sufficient_s: None,
                early: None,
                released_s: None,
                reapplied: None,
                final_pressure_bar: f64::NAN,
            },
        }
    }

    /// Takes one sample.
    pub fn observe(&mut self, s: &Sample) {
        let f = &mut self.figures;
        let (t, p) = (s.out.t, s.pressure_bar);
        if f.torque_sufficient_s.is_none() && s.out.m_k >= self.m_k_roll {
            f.torque_sufficient_s = Some(t);
        }
        if f.torque_sufficient_s.is_none() {
            // Before M_k,roll: a fall to p0 after the brake was applied is an early release.
            if p > self.p0_bar {
                self.applied = true;
            } else if self.applied && f.early.is_none() {
                f.early = Some((t, s.out.m_k));
            }
        } else if f.released_s.is_none() {
            if p <= self.p0_bar {
                f.released_s = Some(t);
            }
        } else if f.reapplied.is_none() && p > self.p0_bar {
            f.reapplied = Some((t, p));
        }
        f.final_pressure_bar = p;
    }

    /// The figures so far.
    pub fn figures(&self) -> BrakeRelease {
        self.figures
    }
}

/// The brake release figures of a run's samples, for a vehicle with roll-on torque
/// `m_k_roll` [N m] and brake threshold `p0_bar` [bar].
pub fn brake_release(s: &[Sample], m_k_roll: f64, p0_bar: f64) -> BrakeRelease {
    let mut b = BrakeReleaseTracker::new(m_k_roll, p0_bar);
    for x in s {
        b.observe(x);
    }
    b.figures()
}

/// Time the selected timeout flag(s) were up [s], and when first.
pub fn timeout_time(samples: &[Sample], input: InputSel) -> (f64, Option<f64>) {
    time_where(samples, |s| timeout_up(s, input))
}

/// True when the selected timeout flag(s) are up in `s`.
pub fn timeout_up(s: &Sample, input: InputSel) -> bool {
    match input {
        InputSel::Torque => s.torque_timeout,
        InputSel::Brake => s.brake_timeout,
        InputSel::Any => s.torque_timeout || s.brake_timeout,
    }
}

/// Time during which a condition holds [s] (a sample stands for the interval since the one
/// before it), and the first sample time it holds; fed one sample at a time.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TimeWhere {
    total: f64,
    first: Option<f64>,
}

impl TimeWhere {
    /// Takes whether the condition holds at time `t`, the sample before having been at `prev`.
    pub fn observe(&mut self, hit: bool, t: f64, prev: Option<f64>) {
        if hit {
            self.first.get_or_insert(t);
            if let Some(p) = prev {
                self.total += t - p;
            }
        }
    }

    /// The time [s] and the first time it held.
    pub fn figures(&self) -> (f64, Option<f64>) {
        (self.total, self.first)
    }
}

fn time_where(samples: &[Sample], hit: impl Fn(&Sample) -> bool) -> (f64, Option<f64>) {
    let mut w = TimeWhere::default();
    let mut prev = None;
    for s in samples {
        w.observe(hit(s), s.out.t, prev);
        prev = Some(s.out.t);
    }
    w.figures()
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

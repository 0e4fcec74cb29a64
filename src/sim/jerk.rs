//! Peak jerk of a run, filtered as defined on `crate::config::Check::MaxPeakJerk`: the second
//! difference of the acceleration's running integral over a trailing window `w`, divided by
//! `w^2`, fed one sample at a time.
//!
//! Owns that definition and the [`PeakJerk`] tracker, which keeps only the samples of the last
//! `2 w` (its memory follows the window, not the run). It must not compare with limits (that
//! is `crate::testing::evaluate`) nor know any other figure (`super::figures`).

use std::collections::VecDeque;

use super::sample::Sample;

/// A sample's time, acceleration and the acceleration's integral up to it.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Point {
    t: f64,
    accel: f64,
    area: f64,
}

/// Peak `|jerk|` over window `w`, fed one sample at a time (in time order).
#[derive(Debug, Clone, PartialEq)]
pub struct PeakJerk {
    w: f64,
    /// Relative slack so that a window ending exactly on the first sample counts.
    eps: f64,
    /// Time of the first sample.
    t0: Option<f64>,
    /// The samples from the last one at or before `t - 2 w` on (at least one).
    recent: VecDeque<Point>,
    peak: Option<(f64, f64)>,
}

impl PeakJerk {
    /// A tracker of the peak jerk with window `w` [s].
    pub fn new(w: f64) -> Self {
        PeakJerk {
            w,
            eps: 1e-9 * w.max(1.0),
            t0: None,
            recent: VecDeque::new(),
            peak: None,
        }
    }

    /// The window [s].
    pub fn window(&self) -> f64 {
        self.w
    }

    /// Takes the acceleration `accel` [m/s^2] at time `t` [s].
    pub fn observe(&mut self, t: f64, accel: f64) {
        // A[i]: trapezoidal integral of the acceleration from the first sample to sample i.
        let area = match self.recent.back() {
            Some(p) => p.area + 0.5 * (p.accel + accel) * (t - p.t),
            None => 0.0,
        };
        self.recent.push_back(Point { t, accel, area });
        let t0 = *self.t0.get_or_insert(t);
        let w = self.w;
        if t - 2.0 * w < t0 - self.eps {
            return;
        }
        let low = (t - 2.0 * w).max(t0);
        // Keep the last sample at or before `low`: every later query lies at or after it.
        while self.recent.len() >= 2 && self.recent[1].t <= low {
            self.recent.pop_front();
        }
        let a1 = self.area_at(t - w);
        let a2 = self.area_at(low);
        let j = ((area - 2.0 * a1 + a2) / (w * w)).abs();
        if self.peak.is_none_or(|(p, _)| j > p) {
            self.peak = Some((j, t));
        }
    }

    /// Samples kept: those of the last `2 w`, and one before.
    pub fn kept(&self) -> usize {
        self.recent.len()
    }

    /// Peak `|jerk|` [m/s^3] and its time; `None` while the record is shorter than `2 w`.
    pub fn peak(&self) -> Option<(f64, f64)> {
        self.peak
    }

    /// The integral `A` at time `t`, linear between samples (clamped to the samples kept).
    fn area_at(&self, t: f64) -> f64 {
        let s = &self.recent;
        let k = s.partition_point(|p| p.t <= t);
        if k == 0 {
            return s[0].area;
        }
        if k == s.len() {
            return s[k - 1].area;
        }
        let (s0, s1) = (&s[k - 1], &s[k]);
        let f = (t - s0.t) / (s1.t - s0.t);
        // The exact integral of the linear acceleration over [s0.t, t].
        let a_t = s0.accel + f * (s1.accel - s0.accel);
        s0.area + 0.5 * (s0.accel + a_t) * (t - s0.t)
    }
}

/// Peak `|jerk|` [m/s^3] and its time over `samples`, jerk as defined on
/// `crate::config::Check::MaxPeakJerk` with window `w`; `None` when the record is shorter
/// than `2 w`.
pub fn peak_jerk(samples: &[Sample], w: f64) -> Option<(f64, f64)> {
    if samples.len() < 2 {
        return None;
    }
    let mut p = PeakJerk::new(w);
    for s in samples {
        p.observe(s.out.t, s.out.accel);
    }
    p.peak()
}

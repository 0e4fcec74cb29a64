//! Every figure a verdict can ask of a run, gathered as the samples arrive, so that a run's
//! record stays the same size however long it runs.
//!
//! Owns [`RunFigures`]: the figure trackers of `super::figures` and `super::jerk` (one peak
//! jerk tracker per window asked for, each keeping `2 w` of samples), the search for a
//! non-finite output (`super::validity`), the first and last sample times and the count. It
//! must not define a figure (those modules do) nor compare with a limit
//! (`crate::testing::evaluate` does).

use super::analysis::FlagTimes;
use super::figures::{timeout_up, BrakeRelease, BrakeReleaseTracker, MoveOff, Rollback, TimeWhere};
use super::jerk::PeakJerk;
use super::sample::Sample;
use super::validity::NonFinite;
use crate::config::InputSel;
use crate::plant::{Phase, RearMode};

/// A phase, and a rear mode or any.
type PhaseKey = (Phase, Option<RearMode>);

/// The figures of a run's samples, fed one at a time in time order.
#[derive(Debug, Clone, PartialEq)]
pub struct RunFigures {
    count: u64,
    first_t: f64,
    last_t: f64,
    rollback: Rollback,
    move_off: MoveOff,
    /// Time in each phase, and in each phase with each rear mode, for those seen (a key
    /// first seen late had no time before: its tracker starts then, with the same result).
    phases: Vec<(PhaseKey, TimeWhere)>,
    /// Time with the torque, the brake and any input timed out.
    timeouts: [TimeWhere; 3],
    release: BrakeReleaseTracker,
    jerks: Vec<PeakJerk>,
    non_finite: NonFinite,
    flags: FlagTimes,
}

const INPUTS: [InputSel; 3] = [InputSel::Torque, InputSel::Brake, InputSel::Any];

impl RunFigures {
    /// Figures for a vehicle with roll-on torque `m_k_roll` [N m] and brake threshold
    /// `p0_bar` [bar], with the peak jerk over each of `jerk_windows` [s].
    pub fn new(m_k_roll: f64, p0_bar: f64, jerk_windows: &[f64]) -> Self {
        let mut jerks: Vec<PeakJerk> = Vec::new();
        for &w in jerk_windows {
            if !jerks.iter().any(|j| j.window() == w) {
                jerks.push(PeakJerk::new(w));
            }
        }
        RunFigures {
            count: 0,
            first_t: f64::NAN,
            last_t: f64::NAN,
            rollback: Rollback::default(),
            move_off: MoveOff::default(),
            phases: Vec::new(),
            timeouts: [TimeWhere::default(); 3],
            release: BrakeReleaseTracker::new(m_k_roll, p0_bar),
            jerks,
            non_finite: NonFinite::default(),
            flags: FlagTimes::default(),
        }
    }

    /// [`RunFigures::new`] fed every one of `samples`.
    pub fn of(samples: &[Sample], m_k_roll: f64, p0_bar: f64, jerk_windows: &[f64]) -> Self {
        let mut f = RunFigures::new(m_k_roll, p0_bar, jerk_windows);
        for s in samples {
            f.observe(s);
        }
        f
    }

    /// Takes the next sample.
    pub fn observe(&mut self, s: &Sample) {
        let o = &s.out;
        let prev = (self.count > 0).then_some(self.last_t);
        if self.count == 0 {
            self.first_t = o.t;
        }
        self.count += 1;
        self.last_t = o.t;
        self.rollback.observe(o.t, o.x);
        self.move_off.observe(o.t, o.x);
        self.flags.observe(o.t, &o.flags);
        for (key, w) in &mut self.phases {
            let hit = key.0 == o.phase && key.1.is_none_or(|m| m == o.rear_mode);
            w.observe(hit, o.t, prev);
        }
        for key in [(o.phase, None), (o.phase, Some(o.rear_mode))] {
            if !self.phases.iter().any(|(k, _)| *k == key) {
                let mut w = TimeWhere::default();
                w.observe(true, o.t, prev);
                self.phases.push((key, w));
            }
        }
        for (w, input) in self.timeouts.iter_mut().zip(INPUTS) {
            w.observe(timeout_up(s, input), o.t, prev);
        }
        self.release.observe(s);
        for j in &mut self.jerks {
            j.observe(o.t, o.accel);
        }
        self.non_finite.observe(o);
    }

    /// Samples taken.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// Time of the first sample [s] (NaN before any).
    pub fn start_s(&self) -> f64 {
        self.first_t
    }

    /// Time of the last sample [s] (NaN before any).
    pub fn end_s(&self) -> f64 {
        self.last_t
    }

    /// Largest distance behind the braked rest position [m] and when it was deepest.
    pub fn largest_rollback(&self) -> (f64, Option<f64>) {
        self.rollback.largest()
    }

    /// First time `x >= MOVE_OFF_DISTANCE` [s].
    pub fn time_to_move_off(&self) -> Option<f64> {
        self.move_off.time()
    }

    /// Time in `phase` (in `mode`, if given) [s] and the first time there.
    pub fn time_in_phase(&self, phase: Phase, mode: Option<RearMode>) -> (f64, Option<f64>) {
        self.phases
            .iter()
            .find(|(k, _)| *k == (phase, mode))
            .map_or((0.0, None), |(_, w)| w.figures())
    }

    /// Time the selected timeout flag(s) were up [s], and when first.
    pub fn timeout_time(&self, input: InputSel) -> (f64, Option<f64>) {
        let i = INPUTS.iter().position(|x| *x == input).unwrap_or(2);
        self.timeouts[i].figures()
    }

    /// The brake release figures.
    pub fn brake_release(&self) -> BrakeRelease {
        self.release.figures()
    }

    /// When the plant first raised each of its flags (P8, P9, ...).
    pub fn flags(&self) -> FlagTimes {
        self.flags
    }

    /// Peak jerk over window `w` and its time: `None` inside when the record is shorter than
    /// `2 w`, `None` outside when `w` was not asked for at [`RunFigures::new`].
    pub fn peak_jerk(&self, w: f64) -> Option<Option<(f64, f64)>> {
        self.jerks.iter().find(|j| j.window() == w).map(|j| {
            if self.count < 2 {
                None
            } else {
                j.peak()
            }
        })
    }

    /// The search for a non-finite output.
    pub fn non_finite(&self) -> &NonFinite {
        &self.non_finite
    }
}

//! The record of one executed test scenario: what the verdicts are computed from.
//!
//! Owns [`TestRecord`], the bus timing in it ([`MessageTiming`], [`PeriodStats`]) and the
//! plant's wait for its first brake frame ([`StartWait`]), the one
//! data contract between whoever executes a test scenario (the offline path in
//! `super::offline`, the virtual-time and bus runners) and the verdict layer. Its samples are
//! `crate::sim::Sample`s and its fault account `crate::sim::FaultFiring`s. It must not run
//! anything nor judge anything: runners fill it in, `super::evaluate` reads it. The samples
//! themselves are not kept: a runner feeds each to the record's `crate::sim::RunFigures`,
//! whose size does not grow with the run (the trace, streamed by `crate::report`, is where
//! the samples go).

use serde::Serialize;

use crate::config::{Check, InputSel, MessageDirection, Scenario};
use crate::plant::EnergyLedger;
use crate::sim::{FaultFiring, RunFigures, Validity};

/// Statistics of the measured periods of one message [s].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PeriodStats {
    /// Periods measured (frames seen minus one).
    pub count: u64,
    /// Mean period [s].
    pub mean_s: f64,
    /// Shortest period [s].
    pub min_s: f64,
    /// Longest period [s].
    pub max_s: f64,
    /// 99th percentile of the periods [s].
    pub p99_s: f64,
}

impl PeriodStats {
    /// The statistics of `periods` [s]; `None` when there are none. The p99 is the
    /// nearest-rank percentile (the smallest period with at least 99 % of periods at or below it).
    pub fn from_periods(periods: &[f64]) -> Option<PeriodStats> {
        if periods.is_empty() {
            return None;
        }
        let mut sorted = periods.to_vec();
        sorted.sort_by(f64::total_cmp);
        let n = sorted.len();
        let rank = ((0.99 * n as f64).ceil() as usize).clamp(1, n);
        Some(PeriodStats {
            count: n as u64,
            mean_s: sorted.iter().sum::<f64>() / n as f64,
            min_s: sorted[0],
            max_s: sorted[n - 1],
            p99_s: sorted[rank - 1],
        })
    }
}

/// The measured timing of one message on the bus.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MessageTiming {
    /// Message name (as in the DBC).
    pub name: String,
    /// CAN identifier.
    pub id: u32,
    /// Received or sent by the plant.
    pub direction: MessageDirection,
    /// The DBC's `GenMsgCycleTime` [s]; `None` for an event message (cycle time 0 or unset).
    pub nominal_period_s: Option<f64>,
    /// Frames seen.
    pub frames: u64,
    /// Period statistics; `None` with fewer than two frames.
    pub periods: Option<PeriodStats>,
}

impl MessageTiming {
    /// The timing of a message from the times its frames were seen [s] (in order; a period is
    /// the difference of neighbours). `nominal_period_s` is the DBC's cycle time, `None` or 0
    /// for an event message.
    pub fn from_arrivals(
        name: impl Into<String>,
        id: u32,
        direction: MessageDirection,
        nominal_period_s: Option<f64>,
        arrivals_s: &[f64],
    ) -> MessageTiming {
        let periods: Vec<f64> = arrivals_s.windows(2).map(|w| w[1] - w[0]).collect();
        MessageTiming {
            name: name.into(),
            id,
            direction,
            nominal_period_s: nominal_period_s.filter(|p| *p > 0.0),
            frames: arrivals_s.len() as u64,
            periods: PeriodStats::from_periods(&periods),
        }
    }
}

/// The plant's wait at `t = 0` for its first BrakePressure frame before its first step: it
/// stands braked until the brake ECU has spoken (SPEC section 1), its time standing still, so
/// its samples cannot show how long (an ECU under test that starts late). Zero offline.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct StartWait {
    /// Bus time before the plant's first step [s].
    pub waited_s: f64,
    /// Of that, the time the EngineTorque input's timeout flag was up [s].
    pub torque_timeout_s: f64,
    /// Of that, the time the BrakePressure input's timeout flag was up [s].
    pub brake_timeout_s: f64,
}

impl StartWait {
    /// Time the selected flag(s) were up during the wait [s].
    pub fn timeout_s(&self, input: InputSel) -> f64 {
        match input {
            InputSel::Torque => self.torque_timeout_s,
            InputSel::Brake => self.brake_timeout_s,
            InputSel::Any => self.torque_timeout_s.max(self.brake_timeout_s),
        }
    }
}

/// Everything a runner hands to the verdict layer.
#[derive(Debug, Clone, PartialEq)]
pub struct TestRecord {
    /// Which runner produced it (`"offline"`, `"virtual"`, `"bus"`), for the reports.
    pub runner: String,
    /// The figures of the samples (every plant step, or every published snapshot), in time
    /// order.
    pub figures: RunFigures,
    /// Whether the simulation itself was valid (finite outputs, the ledger balanced).
    pub validity: Validity,
    /// Timing of the messages on the bus; empty offline.
    pub messages: Vec<MessageTiming>,
    /// One entry per declared fault (also those that never fired); empty offline.
    pub faults_fired: Vec<FaultFiring>,
    /// Wheel torque to roll on beyond `e` without brake, `M_k,roll` [N m] (SPEC 10, item 4).
    pub m_k_roll: f64,
    /// Brake pressure below which the brake gives no torque, `p0` [bar] (SPEC section 2).
    pub p0_bar: f64,
    /// Static rear tyre deformation `e` [m] (SPEC 10, item 1).
    pub e_m: f64,
    /// How long the plant waited for its first brake frame (zero offline).
    pub start_wait: StartWait,
}

/// The figures a record of `s` must gather for its verdicts: those of a vehicle with roll-on
/// torque `m_k_roll` and brake threshold `p0_bar`, with the peak jerk over every window its
/// assertions ask for.
pub fn figures_for(s: &Scenario, m_k_roll: f64, p0_bar: f64) -> RunFigures {
    let windows: Vec<f64> = s
        .assertions
        .iter()
        .filter_map(|a| match a.check {
            Check::MaxPeakJerk { window_s, .. } => Some(window_s),
            _ => None,
        })
        .collect();
    RunFigures::new(m_k_roll, p0_bar, &windows)
}

/// The validity of a run with `figures` whose ledger at the end was `ledger`.
pub fn validity_of(figures: &RunFigures, ledger: Option<&EnergyLedger>) -> Validity {
    Validity::judge(figures.non_finite(), ledger)
}

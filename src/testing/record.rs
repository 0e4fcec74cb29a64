//! The record of one executed test scenario: what the verdicts are computed from.
//!
//! Owns [`TestRecord`] and its parts, the one data contract between whoever executes a test
//! scenario (the offline path in `super::offline`, later the bus and virtual-time runners) and
//! the verdict layer. It must not run anything nor judge anything: runners fill it in,
//! `super::evaluate` reads it.

use serde::Serialize;

use super::fault::Fault;
use crate::plant::{Outputs, Phase, RearMode};

/// One sample of the plant as the runner saw it (every plant step, or every output interval).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RecordSample {
    /// Plant time [s].
    pub t: f64,
    /// Body displacement `x` [m], uphill positive, 0 at the braked rest position.
    pub x: f64,
    /// Velocity [m/s].
    pub v: f64,
    /// Acceleration [m/s^2].
    pub accel: f64,
    /// Wheel torque `M_k` [N m] applied by the plant.
    pub m_k: f64,
    /// Resisting moment at the drive wheels `M_fw` [N m] (for the plot).
    pub m_fw: f64,
    /// Brake pressure the plant applied over the step [bar]: the law's command offline, the
    /// received (possibly faulted) value on the bus.
    pub brake_pressure_bar: f64,
    /// Phase (SPEC section 6).
    pub phase: Phase,
    /// Rear axle mode.
    pub rear_mode: RearMode,
    /// Body stuck (Karnopp, D4).
    pub stuck: bool,
    /// The plant's engine-torque input timed out (bus runners only; always false offline).
    pub torque_timeout: bool,
    /// The plant's brake-pressure input timed out (bus runners only; always false offline).
    pub brake_timeout: bool,
}

impl RecordSample {
    /// The sample of the plant's `outputs`, with the brake pressure it applied and the
    /// input-timeout flags.
    pub fn from_outputs(
        o: &Outputs,
        brake_pressure_bar: f64,
        torque_timeout: bool,
        brake_timeout: bool,
    ) -> RecordSample {
        RecordSample {
            t: o.t,
            x: o.x,
            v: o.v,
            accel: o.accel,
            m_k: o.m_k,
            m_fw: o.m_fw,
            brake_pressure_bar,
            phase: o.phase,
            rear_mode: o.rear_mode,
            stuck: o.stuck,
            torque_timeout,
            brake_timeout,
        }
    }
}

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

/// Which way a message goes, seen from the plant.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Direction {
    /// Received by the plant (EngineTorque, BrakePressure, PlantCommand).
    Rx,
    /// Sent by the plant (WheelSpeeds, BodyMotion, PlantState, PlantClock).
    Tx,
}

impl Direction {
    /// `"rx"` or `"tx"`.
    pub fn name(self) -> &'static str {
        match self {
            Direction::Rx => "rx",
            Direction::Tx => "tx",
        }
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
    pub direction: Direction,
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
        direction: Direction,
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

/// What one declared fault did during the run.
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

/// Everything a runner hands to the verdict layer.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TestRecord {
    /// Which runner produced it (`"offline"`, `"virtual"`, `"bus"`), for the reports.
    pub runner: String,
    /// Samples in time order.
    pub samples: Vec<RecordSample>,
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
}

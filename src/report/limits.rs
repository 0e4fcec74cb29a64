//! The limits of a test drawn into its plot: the paper's Fig. 4 curves with the assertions'
//! limits and the fault windows marked.
//!
//! Owns which limit becomes which mark (roll-back limits as displacement lines at `-limit`,
//! time limits as vertical lines, `M_k,roll` as a torque line, fault windows as vertical
//! lines). It must not draw (`super::plot` renders) nor write (`super::recorder` does).

use super::plot::{Axis, Mark, PlotMarks};
use crate::config::{Check, FaultKind, Scenario};
use crate::testing::TestRecord;

/// The marks for `scenario`'s limits over `record`.
pub fn limit_marks(scenario: &Scenario, record: &TestRecord) -> PlotMarks {
    let mut m = PlotMarks::default();
    for a in &scenario.assertions {
        match &a.check {
            Check::MaxRollback { limit_m } => m.hlines.push(Mark::new(
                -limit_m,
                Axis::Displacement,
                format!("roll-back limit -{limit_m} m"),
            )),
            Check::MinRollback { limit_m } => m.hlines.push(Mark::new(
                -limit_m,
                Axis::Displacement,
                format!("roll-back expected -{limit_m} m"),
            )),
            Check::MaxTimeToMoveOff { limit_s } => m.vlines.push(Mark::new(
                *limit_s,
                Axis::Time,
                format!("move-off limit {limit_s} s"),
            )),
            Check::BrakeReleasedWithin { limit_s } => {
                m.hlines.push(Mark::new(
                    record.m_k_roll,
                    Axis::Torque,
                    format!("M_k,roll = {:.0} N m", record.m_k_roll),
                ));
                if let Some(t0) = record.figures.brake_release().torque_sufficient_s {
                    m.vlines.push(Mark::new(
                        t0 + limit_s,
                        Axis::Time,
                        format!("release deadline {:.2} s", t0 + limit_s),
                    ));
                }
            }
            Check::ExpectInputTimeout { by_s: Some(by), .. } => m.vlines.push(Mark::new(
                *by,
                Axis::Time,
                format!("timeout expected by {by} s"),
            )),
            _ => {}
        }
    }
    for f in &scenario.faults {
        if matches!(f.kind, FaultKind::Silence { .. } | FaultKind::TxOutage) {
            m.vlines.push(Mark::new(
                f.window.from_s,
                Axis::Time,
                format!("fault {}: {}", f.index, f.describe()),
            ));
        }
    }
    m
}

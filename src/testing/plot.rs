//! The plot of a test run: the paper's Fig. 4 curves with the assertions' limits drawn in.
//!
//! Owns which limit becomes which mark (roll-back limits as displacement lines at `-limit`,
//! time limits as vertical lines, `M_k,roll` as a torque line, fault windows as vertical
//! lines). It must not draw: `crate::report::plot` renders.

use std::path::Path;

use super::assertion::Check;
use super::fault::FaultKind;
use super::measure;
use super::record::TestRecord;
use super::scenario::TestScenario;
use crate::report::plot::{write_fig4_png, Axis, Fig4Series, Mark, PlotError, PlotMarks};

/// The marks for `scenario`'s limits over `record`.
pub fn limit_marks(scenario: &TestScenario, record: &TestRecord) -> PlotMarks {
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
                if let Some(t0) = measure::brake_release(record).torque_sufficient_s {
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

/// The Fig. 4 series of a record.
pub fn series(record: &TestRecord) -> Fig4Series {
    let mut s = Fig4Series::default();
    for r in &record.samples {
        s.push(r.t, r.m_k, r.m_fw, r.v, r.x, r.phase);
    }
    s
}

/// Writes the plot with the limits drawn in to `path` (PNG).
pub fn write_plot(
    path: &Path,
    scenario: &TestScenario,
    record: &TestRecord,
) -> Result<(), PlotError> {
    let title = if scenario.description.is_empty() {
        scenario.name.clone()
    } else {
        format!("{}: {}", scenario.name, scenario.description)
    };
    write_fig4_png(
        path,
        &title,
        &series(record),
        &limit_marks(scenario, record),
    )
}

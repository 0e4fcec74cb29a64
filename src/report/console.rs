//! The console report: one line per assertion with the measured value beside its limit, the
//! faults that fired, the plant's warnings (worded by `super::summary::warning_lines`), and a
//! closing tally.
//!
//! Owns the wording a person reads in a terminal or CI log. It must not judge (verdicts come
//! from `crate::testing::evaluate`) nor write files.

use std::fmt::Write as _;

use super::summary::warning_lines;
use crate::testing::ScenarioResult;

/// The lines for one scenario, each ending in a newline.
pub fn scenario_text(r: &ScenarioResult) -> String {
    let mut t = String::new();
    let word = if r.passed { "PASS" } else { "FAIL" };
    let _ = writeln!(
        t,
        "{word} scenario {} ({}, {} runner)",
        r.name, r.file, r.runner
    );
    for v in &r.verdicts {
        let _ = writeln!(t, "  {}", v.line());
    }
    for f in &r.faults_fired {
        let _ = match (f.first_s, f.last_s) {
            (Some(a), Some(b)) => writeln!(
                t,
                "  fault {} ({}): fired {} times, from t = {a:.3} s to {b:.3} s",
                f.fault_index, f.description, f.count
            ),
            _ => writeln!(
                t,
                "  fault {} ({}): never fired",
                f.fault_index, f.description
            ),
        };
    }
    for line in warning_lines(&r.flags) {
        let _ = writeln!(t, "  {line}");
    }
    t
}

/// `N of M scenarios passed (K assertions failed)`.
pub fn tally(results: &[ScenarioResult]) -> String {
    let passed = results.iter().filter(|r| r.passed).count();
    let failed: usize = results
        .iter()
        .map(|r| r.verdicts.iter().filter(|v| !v.passed).count())
        .sum();
    format!(
        "{passed} of {} scenarios passed ({failed} assertions failed)",
        results.len()
    )
}

//! The JSON report: every scenario's verdicts, faults fired and message timing (serde).
//!
//! Owns the document's top level. It must not judge nor print; the per-scenario content is
//! `crate::testing::ScenarioResult` as it serializes.

use std::path::Path;

use serde::Serialize;

use crate::testing::ScenarioResult;

/// The document written by `--json`.
#[derive(Debug, Serialize)]
pub struct JsonReport<'a> {
    /// `"hillsim"`.
    pub tool: &'static str,
    /// hillsim's version.
    pub version: &'static str,
    /// True when every scenario passed.
    pub passed: bool,
    /// Scenarios run, in order.
    pub scenarios: &'a [ScenarioResult],
}

impl<'a> JsonReport<'a> {
    /// The report over `scenarios`.
    pub fn new(scenarios: &'a [ScenarioResult]) -> Self {
        JsonReport {
            tool: "hillsim",
            version: env!("CARGO_PKG_VERSION"),
            passed: scenarios.iter().all(|s| s.passed),
            scenarios,
        }
    }
}

/// The report as pretty-printed JSON text.
pub fn to_json(scenarios: &[ScenarioResult]) -> String {
    serde_json::to_string_pretty(&JsonReport::new(scenarios))
        .expect("the report holds only strings, numbers and booleans")
        + "\n"
}

/// Writes the report to `path`.
pub fn write_json(path: &Path, scenarios: &[ScenarioResult]) -> std::io::Result<()> {
    std::fs::write(path, to_json(scenarios))
}

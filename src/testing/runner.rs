//! What a test runner is: something that says which scenarios it cannot run, and runs the
//! others into a [`TestRecord`].
//!
//! Owns the [`TestRunner`] trait that the offline, virtual-time and bus runners implement and
//! the batch of `hillsim test` drives. It must not run, judge or report anything itself.

use super::error::RunError;
use super::record::TestRecord;
use crate::config::Scenario;
use crate::sim::Sample;

/// Something that runs a test scenario and records it.
pub trait TestRunner {
    /// Why this runner cannot run `s`, before anything runs (`None`: it can).
    fn refuses(&self, s: &Scenario) -> Option<String>;
    /// Runs `s`, handing every recorded sample to `row` (for the trace).
    fn record(&self, s: &Scenario, row: &mut dyn FnMut(&Sample)) -> Result<TestRecord, RunError>;
}

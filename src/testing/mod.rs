//! Scenario runs judged: the runners, the record a run produces, and the verdicts on it.
//!
//! Owns the [`TestRunner`]s (offline in `offline`, virtual time in `virtual_runner`, a real
//! interface in `bus_runner`, with what the bus runners share in `record_of`), the
//! [`TestRecord`] every runner hands over (`record`), and the verdicts (`evaluate`). The
//! scenario format is `crate::config`'s, the figures `crate::sim::figures`, and the reports
//! and the batch of `hillsim test` `crate::report`'s. It must not write files or print.

pub mod bus_runner;
pub mod evaluate;
pub mod offline;
pub mod record;
pub mod record_of;
pub mod runner;
pub mod virtual_runner;

pub use evaluate::{evaluate, judge, ScenarioResult, Verdict};
pub use offline::{record_offline, OfflineRunner};
pub use record::{MessageTiming, PeriodStats, StartWait, TestRecord};
pub use runner::TestRunner;

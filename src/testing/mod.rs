//! Scripted HIL test scenarios: their file format, the record a run produces, the verdicts on
//! it and the reports (issue 5, items 2 and 4's report side).
//!
//! Owns `scenarios/hsa/*.toml`'s format (`scenario`, `fault`, `assertion`), the record every
//! runner hands over (`record`), the measurements and verdicts (`measure`, `evaluate`), the
//! reports (`console`, `junit`, `json`, `plot`) and the offline path (`offline`), which runs a
//! scenario with a built-in brake law through `crate::sim` without a bus. It must not drive a
//! bus, apply faults or keep time: the bus and virtual-time runners do, and fill in a
//! [`TestRecord`].

pub mod assertion;
pub mod batch;
pub mod bus_runner;
pub mod console;
pub mod evaluate;
pub mod fault;
pub mod json;
pub mod junit;
pub mod measure;
pub mod offline;
pub mod plot;
pub mod record;
pub mod record_of;
pub mod scenario;
pub mod virtual_runner;

pub use assertion::{Assertion, Check, InputSel};
pub use evaluate::{evaluate, judge, ScenarioResult, Verdict};
pub use fault::{CorruptMode, Fault, FaultKind, Rate, Window};
pub use offline::{record_offline, run_offline};
pub use record::{Direction, FaultFiring, MessageTiming, PeriodStats, RecordSample, TestRecord};
pub use scenario::{load_test_scenario, parse_test_scenario, Ecu, TestScenario};

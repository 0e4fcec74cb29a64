//! Offline simulation and the figures of a run.
//!
//! Owns the closed loop of plant, stimulus tables and brake laws for `hillsim sim` (and the
//! offline test runner), the one per-step [`Sample`], and the figures learnt from a run
//! (roll-back, move-off, jerk, brake release, ...), used alike by the summary and the
//! verdicts. It must not write files or print: the report layer turns its results into
//! trace, summary and plot.

pub mod analysis;
pub mod figures;
pub mod runner;
pub mod sample;

pub use analysis::{Analysis, FlagKind, FlagTimes, Summary};
pub use figures::{FaultFiring, MOVE_OFF_DISTANCE};
pub use runner::{run_scenario, RunResult, SimError};
pub use sample::Sample;

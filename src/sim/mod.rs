//! Offline simulation: a scenario run faster than real time, and what is learnt from it.
//!
//! Owns the closed loop of plant, stimulus tables and brake laws for `hillsim sim`, and the
//! analysis of a run into events and figures. It must not write files or print: `crate::report`
//! turns its results into trace, summary and plot.

pub mod analysis;
pub mod runner;

pub use analysis::{Analysis, Summary};
pub use runner::{run_scenario, RunResult, Sample};

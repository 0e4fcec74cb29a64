//! Configuration files: vehicle files and offline scenario files (TOML), read into checked
//! types with every refusal located at `file:line:col`.
//!
//! Owns file reading and validation of configuration and the piecewise-linear input
//! [`Table`]. It must not run the plant or talk to CAN; it produces `VehicleParams` and
//! [`Scenario`] values for those who do.
//!
//! # Vehicle file
//! Every field of `VehicleParams` is a key (`m_a`, `alpha_deg`, ..., `clutch_locked`); keys
//! left out keep the built-in default (SPEC section 9); unknown keys, wrong types and values
//! breaking `VehicleParams::validate` are refused. `scenarios/truck-9500.toml` lists them all.
//!
//! # Scenario file
//! `name`, `description` (optional); `duration_s` (required), `dt_s` (default 0.001),
//! `output_every_s` (default 0.01; a whole number of steps); `vehicle = "file.toml"` or a
//! `[vehicle]` table with an optional `file` and single-parameter overrides; exactly one of
//! `[torque]` (`kind = "wheel" | "transmission"`, `points = [[t_s, N_m], ...]`) and
//! `[fuel]` (`supply` in 0..=1); `[brake]` with `points = [[t_s, bar], ...]` or
//! `law = "paper" | "safe"` (and optional `hold_factor`, default 1.2).

mod error;
mod scenario;
mod table;
pub(crate) mod toml_reader;
mod vehicle;

pub use error::{ConfigError, Location, CONFIG_EXIT_CODE};
pub use scenario::{
    load_scenario, parse_scenario, BrakeInput, BrakeLaw, Drive, Scenario, TorqueKind, DEFAULT_DT_S,
    DEFAULT_HOLD_FACTOR, DEFAULT_OUTPUT_EVERY_S,
};
pub use table::{Table, TableError};
// For the test-scenario loader of `crate::testing`, which shares the vehicle and stimulus forms.
pub(crate) use scenario::{positive, read_run_basics, RunBasics};
pub use vehicle::{load_vehicle, parse_vehicle};

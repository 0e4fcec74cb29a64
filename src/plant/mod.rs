//! The uphill-start plant of `../shared/model/SPEC.md`: physics only.
//!
//! Owns the vehicle's state, its parameters and the fixed-step integration. It must not know
//! of I/O, clocks, files or CAN: callers hand it inputs and a `dt`, and read its outputs.

pub mod modes;
pub mod params;

pub use modes::{Phase, RearMode};
pub use params::{ParamError, VehicleParams};

//! The uphill-start plant: physics only.
//!
//! Owns the vehicle's state, its parameters and the fixed-step integration. It must not know
//! of I/O, clocks, files or CAN: callers hand it inputs and a `dt`, and read its outputs.
//!
//! The model it implements is stated below (the text of `src/plant/MODEL.md`); code comments
//! cite its labels (D1.., P1..) and its section numbers.
//!
#![doc = include_str!("MODEL.md")]

pub mod brake;
pub mod coefficients;
pub mod drivetrain;
pub mod dynamics;
pub mod energy;
pub mod engine;
pub mod loads;
pub mod locked_clutch;
pub mod model;
pub mod modes;
pub mod outputs;
pub mod params;
pub mod quiet;

pub use energy::EnergyLedger;
pub use model::Plant;
pub use modes::{Phase, RearMode};
pub use outputs::{Drive, Event, EventKind, Flags, Inputs, Outputs, StepEvents};
pub use params::{ParamError, VehicleParams};

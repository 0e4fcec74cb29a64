//! hillsim: a CAN-bus hardware-in-the-loop plant simulator of a heavy two-axle vehicle starting
//! uphill, with elastic braked rear tyres (see `../shared/model/SPEC.md`).
//!
//! The library holds everything; `src/main.rs` is a thin command-line front end over it.

pub mod bus;
pub mod codec;
pub mod config;
pub mod control;
pub mod ecu;
pub mod node;
pub mod plant;
pub mod ports;
pub mod report;
pub mod rt;
pub mod sim;
pub mod testing;

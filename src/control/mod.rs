//! Controllers that drive the plant from outside: the brake laws of SPEC section 10a.
//!
//! Owns the decision logic of a brake ECU, as a pure function of what such an ECU can see
//! (body displacement, wheel torque) and its own latched state. It must not touch the plant:
//! the offline runner, the built-in ECUs and the examples call it and send what it returns.

pub(crate) mod brake_law;
pub use brake_law::{BrakeLaw, LawKind};

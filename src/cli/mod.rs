//! The subcommands of the `hillsim` binary, each a thin layer from arguments to the library.
//!
//! Owns argument structs, exit codes and what is printed. It must not hold physics or codec
//! logic.

pub mod dbc;
pub mod demo;
pub mod ecu;
pub mod exit;
pub mod run;
pub mod sim;
pub mod stop;
pub mod test;

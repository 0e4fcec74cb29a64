//! The subcommands of the `hillsim` binary, each a thin layer from arguments to the library.
//!
//! Owns argument structs, exit codes and what is printed. It must not hold physics or codec
//! logic.

pub(crate) mod dbc;
pub(crate) mod demo;
pub(crate) mod ecu;
pub(crate) mod exit;
pub(crate) mod run;
pub(crate) mod sim;
pub(crate) mod stop;
pub(crate) mod test;

//! Command-line subcommands of `hillsim`, each a thin layer over the library.
//!
//! Owns argument structures and output formatting of each subcommand. It must not hold logic
//! the library should own.

pub mod dbc;

//! The errors of configuration loading: the crate's one located error type.
//!
//! Owns nothing of its own: configuration files are refused with [`LocatedError`] (`location`),
//! as DBC files are. It must not define a second error type for files.

pub use crate::location::{LocatedError, Location};

/// The error of a refused configuration file: the crate's located error.
pub type ConfigError = LocatedError;

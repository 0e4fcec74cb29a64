//! What a run leaves behind: the output folder (CSV trace, JSON summary, plot), the digest a
//! person reads, and the reports of a test batch (console, JUnit, JSON).
//!
//! Owns the file formats and the words a person reads, and the batch of `hillsim test` that
//! writes them. It must not simulate or judge: it is handed samples and summaries by
//! `crate::sim` (offline) and the node (in real or virtual time), records and verdicts by
//! `crate::testing`.

pub mod batch;
pub mod console;
pub mod json;
pub mod junit;
pub mod limits;
pub mod plot;
pub mod recorder;
pub mod summary;
pub mod trace;

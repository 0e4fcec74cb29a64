//! Reports of a run: the CSV trace, the JSON summary with its human digest, and the plot.
//!
//! Owns the file formats and the words a person reads. It must not simulate: it is handed
//! samples and summaries by `crate::sim` (and later by the real-time loop).

pub mod plot;
pub mod recorder;
pub mod summary;
pub mod trace;

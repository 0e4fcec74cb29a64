//! Helpers shared by the codec's integration tests: where the shared DBC corpus lives.

use std::path::PathBuf;

/// `../shared/dbc-corpus/cantools` beside the repository, or `None` after a loud SKIPPED line
/// naming `what` did not run (a failure with `HILLSIM_REQUIRE_RESOURCES=1`).
pub fn corpus_dir(test: &str, what: &str) -> Option<PathBuf> {
    let d = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/dbc-corpus/cantools");
    if d.is_dir() {
        Some(d)
    } else {
        crate::resources::missing(
            test,
            what,
            &format!("../shared/dbc-corpus not found at {}", d.display()),
        );
        None
    }
}

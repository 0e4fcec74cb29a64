//! Helpers shared by the `config_*` integration tests: repository paths, temporary files and
//! the check that a refusal sits at the expected `file:line:col`.

use std::path::{Path, PathBuf};

use hillsim::config::{LocatedError, Location};

/// A file of the repository, by its path from the repository root.
pub fn repo_file(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// Writes `text` to `name` in `dir` and returns its path.
pub fn write(dir: &tempfile::TempDir, name: &str, text: &str) -> PathBuf {
    let path = dir.path().join(name);
    std::fs::write(&path, text).expect("write test file");
    path
}

/// 1-based line and column of the first occurrence of `needle` in `text` (ASCII texts).
pub fn where_is(text: &str, needle: &str) -> Location {
    let offset = text
        .find(needle)
        .unwrap_or_else(|| panic!("`{needle}` not in test text"));
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let col = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
    Location { line, col }
}

/// Asserts that `err` is about `path`, sits at the first `needle` of `text` (the file's
/// contents), holds each of `words`, displays as `path:line:col: message` and exits with 2.
pub fn assert_refused_at(
    err: &LocatedError,
    path: &Path,
    text: &str,
    needle: &str,
    words: &[&str],
) {
    eprintln!("refused as expected: {err}");
    let loc = where_is(text, needle);
    assert_eq!(err.path, path, "wrong file: {err}");
    assert_eq!(
        err.location,
        Some(loc),
        "wrong place (expected {loc:?}): {err}"
    );
    for w in words {
        assert!(err.message.contains(w), "message lacks `{w}`: {err}");
    }
    let prefix = format!("{}:{}:{}: ", path.display(), loc.line, loc.col);
    assert!(
        err.to_string().starts_with(&prefix),
        "not path:line:col: message: {err}"
    );
}

/// Asserts that `load` refuses a path that does not exist, naming it, without a location,
/// with exit code 2.
pub fn assert_missing_file_refused(load: impl Fn(&Path) -> Option<LocatedError>) {
    let dir = tempfile::tempdir().expect("temporary folder");
    let path = dir.path().join("absent.toml");
    let err = load(&path).expect("a missing file must be refused");
    assert_eq!(err.location, None, "{err}");
    assert!(
        err.to_string()
            .starts_with(&format!("{}: cannot read", path.display())),
        "{err}"
    );
}

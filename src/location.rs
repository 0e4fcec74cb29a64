//! The one located error: a file refused at `file:line:col`, for DBC files and TOML files alike.
//!
//! Owns [`LocatedError`] and the translation of a byte offset in a text to a 1-based line and
//! a column counted in characters (so a DBC file and a TOML file with the same non-ASCII text
//! give the same column). It must not know what a DBC file, a vehicle or a scenario is: the
//! loaders build the messages.

use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};

/// A position in a text file, both counted from 1; `col` counts characters, not bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Location {
    /// Line, from 1.
    pub line: usize,
    /// Column in characters, from 1.
    pub col: usize,
}

impl Location {
    /// The location of byte `offset` of `text` (clamped to the text's end, and moved back to
    /// a character boundary).
    pub fn of_offset(text: &str, offset: usize) -> Location {
        let mut offset = offset.min(text.len());
        while !text.is_char_boundary(offset) {
            offset -= 1;
        }
        let before = &text[..offset];
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        let col = before[line_start..].chars().count() + 1;
        Location { line, col }
    }
}

/// A refused input file: which file, where in it (when known) and why.
///
/// Displays as `path:line:col: message`, or `path: message` when the problem has no place in
/// the file (it cannot be read, say).
#[derive(Debug, Clone, PartialEq)]
pub struct LocatedError {
    /// The file the problem is in.
    pub path: PathBuf,
    /// Where in the file, if the problem has a place.
    pub location: Option<Location>,
    /// What is wrong, naming the key or parameter.
    pub message: String,
}

impl LocatedError {
    /// An error at byte `span.start` of `text`, the contents of `path`.
    pub fn at(path: &Path, text: &str, span: Range<usize>, message: impl Into<String>) -> Self {
        LocatedError {
            path: path.to_path_buf(),
            location: Some(Location::of_offset(text, span.start)),
            message: message.into(),
        }
    }

    /// An error at a known line and column (1-based, the column in characters).
    pub fn at_location(path: &Path, location: Location, message: impl Into<String>) -> Self {
        LocatedError {
            path: path.to_path_buf(),
            location: Some(location),
            message: message.into(),
        }
    }

    /// An error about the file as a whole (it cannot be read, for example).
    pub fn file(path: &Path, message: impl Into<String>) -> Self {
        LocatedError {
            path: path.to_path_buf(),
            location: None,
            message: message.into(),
        }
    }

    /// The line, if the error has a place (1-based).
    pub fn line(&self) -> Option<usize> {
        self.location.map(|l| l.line)
    }

    /// The column, if the error has a place (1-based, in characters).
    pub fn col(&self) -> Option<usize> {
        self.location.map(|l| l.col)
    }
}

impl fmt::Display for LocatedError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.location {
            Some(Location { line, col }) => {
                write!(f, "{}:{line}:{col}: {}", self.path.display(), self.message)
            }
            None => write!(f, "{}: {}", self.path.display(), self.message),
        }
    }
}

impl std::error::Error for LocatedError {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offsets_become_one_based_lines_and_character_columns() {
        let text = "a = 1\nbé = 2\n";
        assert_eq!(Location::of_offset(text, 0), Location { line: 1, col: 1 });
        assert_eq!(Location::of_offset(text, 4), Location { line: 1, col: 5 });
        assert_eq!(Location::of_offset(text, 6), Location { line: 2, col: 1 });
        // "é" is two bytes: the '=' after "bé " is the 4th character of line 2.
        assert_eq!(Location::of_offset(text, 10), Location { line: 2, col: 4 });
        // Inside a multi-byte character: moved back to its start.
        assert_eq!(Location::of_offset(text, 8), Location { line: 2, col: 2 });
        assert_eq!(Location::of_offset(text, 999), Location { line: 3, col: 1 });
    }

    #[test]
    fn displays_as_path_line_col_message() {
        let e = LocatedError::at(Path::new("s.toml"), "x\ny = 1", 2..3, "bad `y`");
        assert_eq!(e.to_string(), "s.toml:2:1: bad `y`");
        let e = LocatedError::file(Path::new("s.toml"), "cannot read");
        assert_eq!(e.to_string(), "s.toml: cannot read");
    }
}

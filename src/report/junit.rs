//! The JUnit XML report: one `<testsuite>` per scenario, one `<testcase>` per assertion, a
//! `<failure>` with the verdict's message for each failed one.
//!
//! Owns the XML text and its escaping. It must not judge. Written by hand rather than with an
//! XML crate because the document is a fixed, flat shape of a few elements, and the one
//! subtle part, text that XML 1.0 cannot hold (control characters), needs handling that the
//! escape functions of XML writers leave to the caller anyway.

use std::fmt::Write as _;
use std::path::Path;

use crate::testing::ScenarioResult;

/// `s` escaped for an XML attribute value: `& < > " '` as entities, tab, newline and
/// carriage return as character references (so that the value keeps them), other characters
/// XML 1.0 forbids (C0 controls, U+FFFE, U+FFFF) replaced by U+FFFD.
pub fn escape(s: &str) -> String {
    escape_with(s, false)
}

/// `s` escaped for XML element text: as [`escape`], but tab and newline written as they are
/// (a carriage return stays a reference: a parser would turn a literal one into a newline).
pub fn escape_text(s: &str) -> String {
    escape_with(s, true)
}

fn escape_with(s: &str, literal_whitespace: bool) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\t' | '\n' if literal_whitespace => out.push(c),
            '\t' => out.push_str("&#9;"),
            '\n' => out.push_str("&#10;"),
            '\r' => out.push_str("&#13;"),
            c if (c as u32) < 0x20 || c == '\u{FFFE}' || c == '\u{FFFF}' => out.push('\u{FFFD}'),
            c => out.push(c),
        }
    }
    out
}

/// The JUnit document for `results`.
pub fn to_junit(results: &[ScenarioResult]) -> String {
    let tests: usize = results.iter().map(|r| r.verdicts.len()).sum();
    let failures: usize = results
        .iter()
        .map(|r| r.verdicts.iter().filter(|v| !v.passed).count())
        .sum();
    let time: f64 = results.iter().map(|r| r.wall_time_s).sum();
    let mut x = String::new();
    x.push_str("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        x,
        "<testsuites name=\"hillsim test\" tests=\"{tests}\" failures=\"{failures}\" \
         errors=\"0\" time=\"{time:.3}\">"
    );
    for r in results {
        let failed = r.verdicts.iter().filter(|v| !v.passed).count();
        let _ = writeln!(
            x,
            "  <testsuite name=\"{}\" tests=\"{}\" failures=\"{failed}\" errors=\"0\" \
             skipped=\"0\" time=\"{:.3}\" file=\"{}\">",
            escape(&r.name),
            r.verdicts.len(),
            r.wall_time_s,
            escape(&r.file)
        );
        x.push_str("    <properties>\n");
        for (k, v) in [("runner", &r.runner), ("description", &r.description)] {
            let _ = writeln!(x, "      <property name=\"{k}\" value=\"{}\"/>", escape(v));
        }
        x.push_str("    </properties>\n");
        let classname = escape(&format!("hillsim.{}", r.name));
        for v in &r.verdicts {
            let _ = write!(
                x,
                "    <testcase name=\"{}\" classname=\"{classname}\" time=\"0\"",
                escape(&v.name)
            );
            if v.passed {
                x.push_str("/>\n");
            } else {
                let _ = writeln!(
                    x,
                    ">\n      <failure message=\"{}\" type=\"{}\">{}</failure>\n    </testcase>",
                    escape(&v.message),
                    escape(&v.kind),
                    escape_text(&v.line())
                );
            }
        }
        let mut out = String::new();
        for v in &r.verdicts {
            let _ = writeln!(out, "{}", v.line());
        }
        for f in &r.faults_fired {
            let _ = match f.first_s {
                Some(t0) => writeln!(
                    out,
                    "fault {} ({}): fired {} times, first at t = {t0:.3} s, last at t = {:.3} s",
                    f.fault_index,
                    f.description,
                    f.count,
                    f.last_s.unwrap_or(t0)
                ),
                None => writeln!(
                    out,
                    "fault {} ({}): never fired",
                    f.fault_index, f.description
                ),
            };
        }
        let _ = writeln!(x, "    <system-out>{}</system-out>", escape_text(&out));
        x.push_str("  </testsuite>\n");
    }
    x.push_str("</testsuites>\n");
    x
}

/// Writes the JUnit document to `path`.
pub fn write_junit(path: &Path, results: &[ScenarioResult]) -> std::io::Result<()> {
    std::fs::write(path, to_junit(results))
}

//! Unit strings: which spellings of a unit mean the same thing.
//!
//! Owns normalising a unit as written in a DBC file or declared by a port ("N m", "Nm", "N.m",
//! "m/s^2", "m/s2", "m/s²", "rad/s", ...) so that the binding can compare them. It must not
//! convert between different units: a binding that needs a conversion gives a `scale`.

/// A canonical spelling: no spaces, dots or asterisks between factors, `^`-less exponents,
/// lower-case prefixes where case does not matter, and common aliases folded.
pub fn canonical(unit: &str) -> String {
    let u = unit.trim();
    let mut s: String = u
        .chars()
        .filter(|c| !matches!(c, ' ' | '.' | '*' | '·' | '\u{22c5}' | '^'))
        .map(|c| match c {
            '²' => '2',
            '³' => '3',
            '°' => 'd',
            _ => c,
        })
        .collect();
    // Aliases, after the spelling has been flattened.
    for (from, to) in [
        ("deg", "deg"),
        ("d", "deg"),
        ("degree", "deg"),
        ("degrees", "deg"),
        ("mps", "m/s"),
        ("mps2", "m/s2"),
        ("rad/sec", "rad/s"),
        ("rps", "rad/s"),
        ("msec", "ms"),
        ("Newton", "N"),
        ("Nmm", "Nmm"),
    ] {
        if s == from {
            s = to.to_string();
        }
    }
    if let Some(rest) = s.strip_suffix("/sec") {
        s = format!("{rest}/s");
    }
    s
}

/// True when the two spellings name the same unit.
pub fn same(a: &str, b: &str) -> bool {
    canonical(a) == canonical(b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equivalent_spellings() {
        for (a, b) in [
            ("N m", "Nm"),
            ("N m", "N.m"),
            ("N m", "N*m"),
            ("m/s^2", "m/s2"),
            ("m/s^2", "m/s²"),
            ("rad/s", "rad/sec"),
            ("deg", "°"),
            ("bar", " bar "),
        ] {
            assert!(same(a, b), "{a} vs {b}");
        }
        for (a, b) in [("N m", "N"), ("bar", "kPa"), ("m/s", "m/s2"), ("ms", "s")] {
            assert!(!same(a, b), "{a} vs {b}");
        }
    }
}

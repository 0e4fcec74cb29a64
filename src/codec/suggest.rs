//! "Did you mean" suggestions for names that are not in a DBC file.
//!
//! Owns ranking candidate names by edit distance (the `strsim` crate's Levenshtein distance,
//! compared case-insensitively). It must not know where the names come from.

/// Up to three candidates closest to `wanted`, best first; only reasonably close ones.
pub fn closest<'a>(wanted: &str, candidates: impl IntoIterator<Item = &'a str>) -> Vec<&'a str> {
    let w = wanted.to_lowercase();
    let mut scored: Vec<(usize, &str)> = candidates
        .into_iter()
        .map(|c| (strsim::levenshtein(&w, &c.to_lowercase()), c))
        .filter(|(d, c)| *d <= (w.len().max(c.len()) / 2).max(2))
        .collect();
    scored.sort();
    scored.dedup_by(|a, b| a.1 == b.1);
    scored.into_iter().take(3).map(|(_, c)| c).collect()
}

/// "; did you mean A, B?" or "" when nothing is close.
pub fn did_you_mean<'a>(wanted: &str, candidates: impl IntoIterator<Item = &'a str>) -> String {
    let c = closest(wanted, candidates);
    if c.is_empty() {
        String::new()
    } else {
        format!("; did you mean {}?", c.join(", "))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranks_by_edit_distance() {
        let names = ["WheelSpeedFL", "WheelSpeedFR", "BodyVelocity", "Phase"];
        assert_eq!(
            closest("WheelSpedFL", names),
            vec!["WheelSpeedFL", "WheelSpeedFR"]
        );
        assert!(closest("Zzzzzzzzzzzz", names).is_empty());
        assert_eq!(did_you_mean("phase", names), "; did you mean Phase?");
    }
}

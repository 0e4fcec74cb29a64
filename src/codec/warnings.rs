//! Dubious but loadable DBC content: the checks run at load, reported by `dbc check`.
//!
//! Owns the rules that find the warnings (overlapping signals, a signal past the message
//! length, min > max, an unknown multiplexer, a duplicate ID; their type is `model`'s). It must not
//! refuse a file (that is `load`'s job for what cannot be represented) nor change the database.

use super::model::{Database, LoadWarning, Message, WarningKind};

/// The multiplexer chain of a signal: (multiplexer index, value ranges) from itself upwards.
fn chain(m: &Message, i: usize) -> Vec<(usize, &[(u64, u64)])> {
    let mut out = Vec::new();
    let mut at = i;
    while let Some((p, ids)) = &m.signals[at].mux.parent {
        out.push((*p, ids.as_slice()));
        if *p == at || out.len() > m.signals.len() {
            break;
        }
        at = *p;
    }
    out
}

fn disjoint(a: &[(u64, u64)], b: &[(u64, u64)]) -> bool {
    a.iter()
        .all(|&(a0, a1)| b.iter().all(|&(b0, b1)| a1 < b0 || b1 < a0))
}

/// True when signals `a` and `b` can both take part in one frame.
fn can_coexist(m: &Message, a: usize, b: usize) -> bool {
    let ca = chain(m, a);
    let cb = chain(m, b);
    if ca.iter().chain(cb.iter()).any(|(_, ids)| ids.is_empty()) {
        return false;
    }
    !ca.iter()
        .any(|(pa, ra)| cb.iter().any(|(pb, rb)| pa == pb && disjoint(ra, rb)))
}

/// Every warning for a database.
pub fn check(db: &Database) -> Vec<LoadWarning> {
    let mut out = Vec::new();
    let mut seen: Vec<(u32, &str)> = Vec::new();
    for m in &db.messages {
        let warn = |out: &mut Vec<LoadWarning>, kind, signal: Option<&str>, text: String| {
            out.push(LoadWarning {
                kind,
                message: m.name.clone(),
                signal: signal.map(str::to_string),
                text,
            })
        };
        if let Some((_, first)) = seen.iter().find(|(k, _)| *k == m.id.key()) {
            warn(
                &mut out,
                WarningKind::DuplicateId,
                None,
                format!("ID {} is also used by message {first}", m.id),
            );
        } else {
            seen.push((m.id.key(), &m.name));
        }
        for s in &m.signals {
            let (_, end) = s.byte_range();
            if end > m.length {
                warn(
                    &mut out,
                    WarningKind::PastLength,
                    Some(&s.name),
                    format!(
                        "occupies bytes up to {} but the message has {} bytes; it is never encoded nor decoded",
                        end, m.length
                    ),
                );
            }
            if let (Some(lo), Some(hi)) = (s.min, s.max) {
                if lo > hi {
                    warn(
                        &mut out,
                        WarningKind::MinAboveMax,
                        Some(&s.name),
                        format!("minimum {lo} is greater than maximum {hi}"),
                    );
                }
            }
        }
        let masks: Vec<Vec<(usize, u8)>> = m
            .signals
            .iter()
            .map(|s| s.layout.byte_masks().collect())
            .collect();
        for a in 0..m.signals.len() {
            for b in a + 1..m.signals.len() {
                let shared = masks[a]
                    .iter()
                    .any(|(ba, ma)| masks[b].iter().any(|(bb, mb)| ba == bb && ma & mb != 0));
                if shared && can_coexist(m, a, b) {
                    warn(
                        &mut out,
                        WarningKind::Overlap,
                        Some(&m.signals[a].name),
                        format!("shares bits with signal {}", m.signals[b].name),
                    );
                }
            }
        }
    }
    out
}

//! Dubious but loadable DBC content: the checks run at load, reported by `dbc check`.
//!
//! Owns the list of warnings (overlapping signals, a signal past the message length,
//! min > max, an unknown multiplexer, a duplicate ID) and the rules that find them. It must not
//! refuse a file (that is `load`'s job for what cannot be represented) nor change the database.

use std::fmt;

use super::model::{Database, Message};

/// What is dubious.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WarningKind {
    /// Two signals that can be in the same frame share bits.
    Overlap,
    /// A signal extends past the message's length (it is never encoded nor decoded).
    PastLength,
    /// The signal's minimum is greater than its maximum.
    MinAboveMax,
    /// A signal names a multiplexer that is not in its message (it never takes part).
    UnknownMultiplexer,
    /// Two messages have the same identifier (the first one is found by ID).
    DuplicateId,
}

/// One warning, naming the message and signal.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadWarning {
    /// Kind of problem.
    pub kind: WarningKind,
    /// Message name.
    pub message: String,
    /// Signal name, when it is about a signal.
    pub signal: Option<String>,
    /// Human explanation.
    pub text: String,
}

impl fmt::Display for LoadWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.signal {
            Some(s) => write!(f, "{}.{}: {}", self.message, s, self.text),
            None => write!(f, "{}: {}", self.message, self.text),
        }
    }
}

pub(crate) fn unknown_multiplexer(message: &str, signal: &str, mux: &str) -> LoadWarning {
    LoadWarning {
        kind: WarningKind::UnknownMultiplexer,
        message: message.to_string(),
        signal: Some(signal.to_string()),
        text: format!(
            "multiplexer {mux} is not a signal of this message; the signal never takes part"
        ),
    }
}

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

//! `summary.json` and the short summary printed for a person.
//!
//! Owns the JSON document around a run's [`Summary`], the wording of the printed digest, and
//! the one wording of the plant's warnings ([`warning_lines`]: what each flag means for the
//! result), which `hillsim test`'s console report prints too. It must not compute figures:
//! `crate::sim::analysis` does.

use std::fmt::Write as _;
use std::path::Path;

use serde::Serialize;

use crate::sim::{FlagKind, FlagTimes, RunResult, Summary};

/// The document written to `summary.json`.
#[derive(Debug, Serialize)]
pub struct SummaryDoc<'a> {
    /// Scenario name.
    pub scenario: &'a str,
    /// Scenario file.
    pub scenario_file: String,
    /// Integration step [s].
    pub dt_s: f64,
    /// Steps taken.
    pub steps: u64,
    /// True when the run ended at an engine stall.
    pub ended_by_stall: bool,
    /// Events, figures, flags and ledger.
    #[serde(flatten)]
    pub summary: &'a Summary,
}

/// Writes `summary.json`.
pub fn write_json(path: &Path, doc: &SummaryDoc) -> std::io::Result<()> {
    let text = serde_json::to_string_pretty(doc).map_err(std::io::Error::other)?;
    std::fs::write(path, text + "\n")
}

/// One line per flag the plant raised: what it is, from when, and what it means for the
/// result.
pub fn warning_lines(f: &FlagTimes) -> Vec<String> {
    f.raised()
        .into_iter()
        .map(|(kind, t0)| {
            let (what, meaning) = match kind {
                FlagKind::AdhesionExceeded => (
                    "drive-wheel adhesion exceeded (P9)",
                    "the front wheels would spin, which the model cannot show: the motion from \
                     then on is not physical",
                ),
                FlagKind::CreepLawInvalid => (
                    "eq. 33 outside its validity (P8)",
                    "M_k is beyond the range of the drive tyres' creep law: M_fw and f_kw from \
                     then on are extrapolated, the motion an estimate",
                ),
                FlagKind::Stalled => (
                    "engine stalled",
                    "the run ended there: a figure it never reached (move-off, ...) is \
                     missing, not failed by the vehicle",
                ),
                FlagKind::EventOverflow => (
                    "more events in a step than resolved",
                    "that step was finished as it stood: the trace there is approximate; a \
                     smaller dt_s resolves it",
                ),
                FlagKind::InputNotFinite => (
                    "non-finite input replaced by 0",
                    "the plant ran on 0 instead of the input: the run from then on is not the \
                     one asked for",
                ),
            };
            format!("WARNING: {what} from t = {t0:.3} s: {meaning}")
        })
        .collect()
}

fn opt(v: Option<f64>, unit: &str) -> String {
    v.map_or_else(|| "never".to_string(), |v| format!("{v:.3} {unit}"))
}

/// A few lines for a person: what happened and whether the ledger balanced.
pub fn digest(name: &str, r: &RunResult) -> String {
    let s = &r.summary;
    let mut t = String::new();
    let _ = writeln!(
        t,
        "scenario {name}: {} steps, ended at t = {:.3} s",
        r.steps, s.final_state.t_s
    );
    let phases: Vec<String> = s
        .phases
        .iter()
        .map(|p| format!("{} at {:.3} s", p.phase, p.t_s))
        .collect();
    let _ = writeln!(t, "  phases: {}", phases.join(", "));
    match s.break_away {
        Some(b) => {
            let _ = writeln!(
                t,
                "  break-away at {:.3} s with M_k = {:.1} N m",
                b.t_s, b.m_k_nm
            );
        }
        None => {
            let _ = writeln!(t, "  no break-away uphill");
        }
    }
    let _ = writeln!(
        t,
        "  x = e = {:.2} mm reached: {}",
        s.e_m * 1e3,
        opt(s.x_reached_e_s, "s")
    );
    let _ = writeln!(
        t,
        "  moved off (x >= 0.1 m): {}",
        opt(s.time_to_move_off_s, "s")
    );
    let _ = writeln!(
        t,
        "  largest roll-back behind the rest position: {:.4} m",
        s.largest_rollback_m
    );
    let _ = writeln!(
        t,
        "  final: x = {:.4} m, v = {:.4} m/s, {} ({})",
        s.final_state.x_m, s.final_state.v_mps, s.final_state.phase, s.final_state.rear_mode
    );
    let e = &s.energy;
    let _ = writeln!(
        t,
        "  energy: in {:.1} J, residual {:.2e} of throughput",
        e.e_in, e.residual_rel
    );
    if let Some(why) = s.validity.problem() {
        let _ = writeln!(t, "  INVALID: {why}");
    }
    for line in warning_lines(&s.flags) {
        let _ = writeln!(t, "  {line}");
    }
    t
}

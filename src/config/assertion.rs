//! Assertions of a scenario (`[[assert]]`): what is checked, and its limit.
//!
//! Owns the typed [`Check`] list, each kind's keys and their rules, and the meaning of every
//! kind (documented on [`Check`]'s variants). It must not measure: `crate::sim::figures`
//! computes the figures and `crate::testing::evaluate` compares them with the limits.
//!
//! # Format
//! Every entry has `kind`, and optionally `name` (shown in reports; default: the kind, or
//! `kind[message]` for `cycle_time`) and `expect = "pass" | "fail"` (default "pass"; "fail"
//! inverts the verdict, for a scenario that documents a known defect the bench must catch,
//! such as a frozen brake pressure that is never released). The kinds and their keys:
//! * `max_rollback_m`, `min_rollback_m`: `limit` [m].
//! * `max_time_to_move_off_s`: `limit` [s].
//! * `never_phase`: `phase` (`"ROLLBACK"`, ...), optional `while_rear_mode`
//!   (`"HOLD" | "ROLL" | "SLIDE"`).
//! * `max_peak_jerk_mps3`: `limit` [m/s^3], optional `window_s` (default 0.05).
//! * `brake_released_within_s`: `limit` [s].
//! * `no_input_timeout`: optional `input = "torque" | "brake" | "any"` (default any).
//! * `expect_input_timeout`: optional `input` (default any) and `by_s` (the flag must be up
//!   at or before this time).
//! * `cycle_time`: `message` and `tolerance_pct`.

use serde::Serialize;

use super::toml_reader::{Entry, Fields};
use super::values::{location_of, refuse_for_kind};
use crate::location::{LocatedError, Location};
use crate::plant::{Phase, RearMode};

/// Default width of the jerk filter [s].
pub const DEFAULT_JERK_WINDOW_S: f64 = 0.05;

/// Which input's timeout flag an assertion looks at.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum InputSel {
    /// EngineTorque.
    Torque,
    /// BrakePressure.
    Brake,
    /// Either.
    Any,
}

impl InputSel {
    /// `"torque"`, `"brake"` or `"any"`.
    pub fn name(self) -> &'static str {
        match self {
            InputSel::Torque => "torque",
            InputSel::Brake => "brake",
            InputSel::Any => "any",
        }
    }
}

/// What an assertion checks.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
#[allow(missing_docs)] // each variant's doc names and explains its fields
pub enum Check {
    /// The largest distance behind the braked rest position, `max(0, -min x)` (as
    /// `crate::sim::figures`), must not exceed `limit_m`.
    #[serde(rename = "max_rollback_m")]
    MaxRollback { limit_m: f64 },
    /// The same figure must be at least `limit_m`: documents a roll-back a law is known to
    /// cause (SPEC P10), so that a change that hides it is noticed.
    #[serde(rename = "min_rollback_m")]
    MinRollback { limit_m: f64 },
    /// The first time `x >= 0.1 m` (`crate::sim::figures::MOVE_OFF_DISTANCE`) must be at most
    /// `limit_s`; never moving off fails.
    #[serde(rename = "max_time_to_move_off_s")]
    MaxTimeToMoveOff { limit_s: f64 },
    /// No sample may be in `phase`; with `while_rear_mode`, only samples in that rear mode
    /// count. ROLLBACK is `v < 0` in any mode (SPEC section 6), which includes the elastic
    /// swing back of the held tyres in HOLD; `while_rear_mode = "ROLL"` counts only a real
    /// roll-back with the brake released.
    NeverPhase {
        phase: Phase,
        while_rear_mode: Option<RearMode>,
    },
    /// Peak jerk must not exceed `limit_mps3`. Jerk is the derivative of the acceleration
    /// averaged over a trailing window `w = window_s`:
    /// `j(t) = (a_w(t) - a_w(t - w)) / w` with `a_w(t)` the mean acceleration over
    /// `[t - w, t]`, i.e. `(A(t) - 2 A(t - w) + A(t - 2w)) / w^2` with `A` the time integral
    /// of the acceleration. An acceleration step of `da` gives a peak of `da / w`; noise and
    /// single-step spikes are averaged out.
    #[serde(rename = "max_peak_jerk_mps3")]
    MaxPeakJerk { limit_mps3: f64, window_s: f64 },
    /// After the wheel torque first reaches `M_k,roll` (`TestRecord::m_k_roll`), the brake
    /// pressure must be at or below `p0` within `limit_s` (0 when it already is). Fails if
    /// the torque never gets there, or the brake is never released after it.
    #[serde(rename = "brake_released_within_s")]
    BrakeReleasedWithin { limit_s: f64 },
    /// The plant's input-timeout flag(s) must never be raised.
    NoInputTimeout { input: InputSel },
    /// The input-timeout flag must be raised (at or before `by_s`, if given): the plant must
    /// notice a dead ECU.
    ExpectInputTimeout { input: InputSel, by_s: Option<f64> },
    /// The measured period of `message` (its mean and its 99th percentile) must lie within
    /// `tolerance_pct` % of the DBC's `GenMsgCycleTime`.
    CycleTime { message: String, tolerance_pct: f64 },
}

impl Check {
    /// The `kind` as written in the file.
    pub fn kind_name(&self) -> &'static str {
        match self {
            Check::MaxRollback { .. } => "max_rollback_m",
            Check::MinRollback { .. } => "min_rollback_m",
            Check::MaxTimeToMoveOff { .. } => "max_time_to_move_off_s",
            Check::NeverPhase { .. } => "never_phase",
            Check::MaxPeakJerk { .. } => "max_peak_jerk_mps3",
            Check::BrakeReleasedWithin { .. } => "brake_released_within_s",
            Check::NoInputTimeout { .. } => "no_input_timeout",
            Check::ExpectInputTimeout { .. } => "expect_input_timeout",
            Check::CycleTime { .. } => "cycle_time",
        }
    }
}

/// One `[[assert]]` entry.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Assertion {
    /// Shown in reports (the JUnit test case name).
    pub name: String,
    /// What is checked.
    #[serde(flatten)]
    pub check: Check,
    /// True for `expect = "fail"`: the assertion passes when its check fails.
    pub expect_failure: bool,
    /// Where its `kind` is written in the scenario file.
    #[serde(skip)]
    pub location: Location,
}

const ASSERT_KEYS: &[&str] = &[
    "kind",
    "name",
    "expect",
    "limit",
    "phase",
    "while_rear_mode",
    "window_s",
    "input",
    "by_s",
    "message",
    "tolerance_pct",
];

const KINDS: &str = "max_rollback_m, min_rollback_m, max_time_to_move_off_s, never_phase, \
                     max_peak_jerk_mps3, brake_released_within_s, no_input_timeout, \
                     expect_input_timeout, cycle_time";

/// Reads `[[assert]]` entry `index`.
pub(crate) fn read_assertion(
    mut t: Fields<'_, '_>,
    _index: usize,
) -> Result<Assertion, LocatedError> {
    t.refuse_unknown(ASSERT_KEYS)?;
    let kind = t.require("kind", KINDS)?;
    let own: &[&str] = match kind.string()? {
        "max_rollback_m"
        | "min_rollback_m"
        | "max_time_to_move_off_s"
        | "brake_released_within_s" => &["limit"],
        "never_phase" => &["phase", "while_rear_mode"],
        "max_peak_jerk_mps3" => &["limit", "window_s"],
        "no_input_timeout" => &["input"],
        "expect_input_timeout" => &["input", "by_s"],
        "cycle_time" => &["message", "tolerance_pct"],
        other => {
            return Err(kind.error(format_args!(
                "= \"{other}\" is not an assertion kind; the kinds: {KINDS}"
            )))
        }
    };
    let mut allowed = vec!["kind", "name", "expect"];
    allowed.extend_from_slice(own);
    refuse_for_kind(&mut t, &allowed, &kind)?;

    let check = match kind.string()? {
        "max_rollback_m" => Check::MaxRollback {
            limit_m: limit(&mut t, "m", true)?,
        },
        "min_rollback_m" => Check::MinRollback {
            limit_m: limit(&mut t, "m", false)?,
        },
        "max_time_to_move_off_s" => Check::MaxTimeToMoveOff {
            limit_s: limit(&mut t, "s", false)?,
        },
        "brake_released_within_s" => Check::BrakeReleasedWithin {
            limit_s: limit(&mut t, "s", true)?,
        },
        "never_phase" => {
            let p = t.require("phase", "STATIONARY, ELASTIC, ROLLING, SLIDING or ROLLBACK")?;
            let name = p.string()?;
            let phase = Phase::ALL
                .into_iter()
                .find(|ph| ph.name() == name)
                .ok_or_else(|| {
                    p.error(format_args!(
                        "= \"{name}\" is not a phase; the phases (SPEC section 6): STATIONARY, \
                         ELASTIC, ROLLING, SLIDING, ROLLBACK"
                    ))
                })?;
            let while_rear_mode = match t.get("while_rear_mode") {
                Some(m) => Some(match m.string()? {
                    "HOLD" => RearMode::Hold,
                    "ROLL" => RearMode::Roll,
                    "SLIDE" => RearMode::Slide,
                    other => {
                        return Err(m.error(format_args!(
                            "must be \"HOLD\", \"ROLL\" or \"SLIDE\", found \"{other}\""
                        )))
                    }
                }),
                None => None,
            };
            Check::NeverPhase {
                phase,
                while_rear_mode,
            }
        }
        "max_peak_jerk_mps3" => {
            let limit_mps3 = limit(&mut t, "m/s^3", false)?;
            let window_s = match t.get("window_s") {
                Some(w) => {
                    let x = w.finite_number()?;
                    if x <= 0.0 {
                        return Err(w.error(format_args!("must be greater than 0, found {x}")));
                    }
                    x
                }
                None => DEFAULT_JERK_WINDOW_S,
            };
            Check::MaxPeakJerk {
                limit_mps3,
                window_s,
            }
        }
        "no_input_timeout" => Check::NoInputTimeout {
            input: input(&mut t)?,
        },
        "expect_input_timeout" => {
            let input = input(&mut t)?;
            let by_s = match t.get("by_s") {
                Some(b) => {
                    let x = b.finite_number()?;
                    if x <= 0.0 {
                        return Err(b.error(format_args!("must be greater than 0, found {x}")));
                    }
                    Some(x)
                }
                None => None,
            };
            Check::ExpectInputTimeout { input, by_s }
        }
        _ => {
            let m = t.require("message", "the DBC message whose period is measured")?;
            let message = m.string()?;
            if message.is_empty() || message.chars().any(char::is_whitespace) {
                return Err(m.error(format_args!(
                    "must be a DBC message name, found \"{message}\""
                )));
            }
            let tol = t.require("tolerance_pct", "allowed period error in percent")?;
            let tolerance_pct = tol.finite_number()?;
            if tolerance_pct <= 0.0 {
                return Err(tol.error(format_args!(
                    "must be greater than 0 (10 is 10 %), found {tolerance_pct}"
                )));
            }
            Check::CycleTime {
                message: message.to_string(),
                tolerance_pct,
            }
        }
    };
    let name = match t.get("name") {
        Some(n) => {
            let s = n.string()?;
            if s.trim().is_empty() {
                return Err(n.error("must not be empty"));
            }
            s.to_string()
        }
        None => match &check {
            Check::CycleTime { message, .. } => format!("cycle_time[{message}]"),
            c => c.kind_name().to_string(),
        },
    };
    let expect_failure = match t.get("expect") {
        None => false,
        Some(e) => match e.string()? {
            "pass" => false,
            "fail" => true,
            other => {
                return Err(e.error(format_args!(
                    "must be \"pass\" (the default) or \"fail\" (a known defect the check must \
                     catch), found \"{other}\""
                )))
            }
        },
    };
    Ok(Assertion {
        name,
        check,
        expect_failure,
        location: location_of(&kind),
    })
}

/// The `limit`, a finite number; `zero_ok` admits 0, else it must be > 0.
fn limit(t: &mut Fields<'_, '_>, unit: &str, zero_ok: bool) -> Result<f64, LocatedError> {
    let e: Entry<'_, '_> = t.require("limit", &format!("the limit in {unit}"))?;
    let x = e.finite_number()?;
    if x < 0.0 || (!zero_ok && x == 0.0) {
        let rule = if zero_ok { ">= 0" } else { "> 0" };
        return Err(e.error(format_args!("must be {rule} (in {unit}), found {x}")));
    }
    Ok(x)
}

fn input(t: &mut Fields<'_, '_>) -> Result<InputSel, LocatedError> {
    match t.get("input") {
        None => Ok(InputSel::Any),
        Some(i) => match i.string()? {
            "torque" => Ok(InputSel::Torque),
            "brake" => Ok(InputSel::Brake),
            "any" => Ok(InputSel::Any),
            other => Err(i.error(format_args!(
                "must be \"torque\" (EngineTorque), \"brake\" (BrakePressure) or \"any\", \
                 found \"{other}\""
            ))),
        },
    }
}

//! Verdicts: each assertion of a scenario compared with its figure from a [`TestRecord`].
//!
//! Owns [`Verdict`], [`ScenarioResult`] and the wording of each verdict's message (the
//! measured value beside its limit), and the verdict added when the simulation itself was not
//! valid. It must not compute figures (`crate::sim::figures` does,
//! for the summary alike) nor write files (`crate::report` does).

use serde::Serialize;

use super::record::{MessageTiming, TestRecord};
use crate::config::{Assertion, Check, InputSel, Scenario};
use crate::sim::{FaultFiring, FlagTimes, Validity, MOVE_OFF_DISTANCE};

/// The outcome of one assertion.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Verdict {
    /// The assertion's name.
    pub name: String,
    /// Its kind (`max_rollback_m`, ...).
    pub kind: String,
    /// The limit, in `unit` (`None` for an assertion without a numeric limit).
    pub limit: Option<f64>,
    /// The measured figure, in `unit`; `None` when there is none (never moved off, ...).
    pub measured: Option<f64>,
    /// Unit of `limit` and `measured`.
    pub unit: String,
    /// True when the assertion holds.
    pub passed: bool,
    /// True when the assertion was declared `expect = "fail"` (then `passed` means the check
    /// failed, as expected).
    pub expect_failure: bool,
    /// The measured value beside the limit, in words.
    pub message: String,
}

impl Verdict {
    /// `PASS name: message` or `FAIL name: message`.
    pub fn line(&self) -> String {
        let word = match (self.passed, self.expect_failure) {
            (true, false) => "PASS",
            (false, false) => "FAIL",
            (true, true) => "PASS (failed as expected)",
            (false, true) => "FAIL (expected to fail, but held)",
        };
        format!("{word} {}: {}", self.name, self.message)
    }
}

/// Everything known about one executed scenario.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScenarioResult {
    /// Scenario name.
    pub name: String,
    /// Its description.
    pub description: String,
    /// The scenario file.
    pub file: String,
    /// The runner that executed it.
    pub runner: String,
    /// True when every assertion passed.
    pub passed: bool,
    /// One per assertion, in file order.
    pub verdicts: Vec<Verdict>,
    /// What each declared fault did.
    pub faults_fired: Vec<FaultFiring>,
    /// Message timing measured on the bus.
    pub messages: Vec<MessageTiming>,
    /// Wall-clock time of the run [s] (for JUnit's `time`).
    pub wall_time_s: f64,
    /// Whether the simulation itself was valid; when it was not, the verdicts end with a
    /// failed `simulation_valid` one and the scenario fails.
    pub validity: Validity,
    /// When the plant first raised each of its flags (P8, P9, ...); the console prints them.
    #[serde(skip)]
    pub flags: FlagTimes,
}

/// Judges every assertion of `scenario` on `record`, and the validity of its simulation.
pub fn evaluate(scenario: &Scenario, record: &TestRecord, wall_time_s: f64) -> ScenarioResult {
    let mut verdicts: Vec<Verdict> = scenario
        .assertions
        .iter()
        .map(|a| judge(a, record))
        .collect();
    if let Some(why) = record.validity.problem() {
        verdicts.push(Verdict {
            name: "simulation_valid".to_string(),
            kind: "simulation_valid".to_string(),
            limit: Some(record.validity.energy_residual_limit),
            measured: Some(record.validity.energy_residual_rel),
            unit: "of energy throughput".to_string(),
            passed: false,
            expect_failure: false,
            message: why,
        });
    }
    ScenarioResult {
        name: scenario.name.clone(),
        description: scenario.description.clone(),
        file: scenario.path.display().to_string(),
        runner: record.runner.clone(),
        passed: verdicts.iter().all(|v| v.passed),
        verdicts,
        faults_fired: record.faults_fired.clone(),
        messages: record.messages.clone(),
        wall_time_s,
        validity: record.validity.clone(),
        flags: record.figures.flags(),
    }
}

fn verdict(
    a: &Assertion,
    limit: Option<f64>,
    measured: Option<f64>,
    unit: &str,
    passed: bool,
    message: String,
) -> Verdict {
    Verdict {
        name: a.name.clone(),
        kind: a.check.kind_name().to_string(),
        limit,
        measured,
        unit: unit.to_string(),
        passed,
        expect_failure: false,
        message,
    }
}

/// Judges one assertion on a record; `expect = "fail"` inverts the check's outcome.
pub fn judge(a: &Assertion, r: &TestRecord) -> Verdict {
    let mut v = check(a, r);
    if a.expect_failure {
        v.expect_failure = true;
        v.passed = !v.passed;
    }
    v
}

/// The check's own outcome.
fn check(a: &Assertion, r: &TestRecord) -> Verdict {
    let s = &r.figures;
    if s.count() == 0 {
        return verdict(
            a,
            None,
            None,
            "",
            false,
            "the record holds no sample: nothing to judge".to_string(),
        );
    }
    let end = s.end_s();
    match &a.check {
        Check::MaxRollback { limit_m } => {
            let (m, at) = s.largest_rollback();
            let passed = m <= *limit_m;
            let op = if passed { "<=" } else { ">" };
            let mut msg = format!("measured {m:.3} m {op} limit {limit_m:.3} m");
            if let (false, Some(t)) = (passed, at) {
                msg += &format!(" (deepest at t = {t:.3} s)");
            }
            verdict(a, Some(*limit_m), Some(m), "m", passed, msg)
        }
        Check::MinRollback { limit_m } => {
            let (m, _) = s.largest_rollback();
            let passed = m >= *limit_m;
            let op = if passed { ">=" } else { "<" };
            let msg = format!("measured {m:.3} m {op} limit {limit_m:.3} m");
            verdict(a, Some(*limit_m), Some(m), "m", passed, msg)
        }
        Check::MaxTimeToMoveOff { limit_s } => match s.time_to_move_off() {
            Some(t) => {
                let passed = t <= *limit_s;
                let op = if passed { "<=" } else { ">" };
                let msg = format!("measured {t:.3} s {op} limit {limit_s:.3} s");
                verdict(a, Some(*limit_s), Some(t), "s", passed, msg)
            }
            None => verdict(
                a,
                Some(*limit_s),
                None,
                "s",
                false,
                format!(
                    "never moved off (x >= {MOVE_OFF_DISTANCE} m) in {end:.3} s; limit \
                     {limit_s:.3} s"
                ),
            ),
        },
        Check::NeverPhase {
            phase,
            while_rear_mode,
        } => {
            let (time, first) = s.time_in_phase(*phase, *while_rear_mode);
            let cond = match while_rear_mode {
                Some(m) => format!("{phase} while {m}"),
                None => phase.to_string(),
            };
            let (passed, msg) = match first {
                None => (
                    true,
                    format!("measured 0.000 s in {cond} <= limit 0 s (never)"),
                ),
                Some(t) => (
                    false,
                    format!("measured {time:.3} s in {cond}, first at t = {t:.3} s; limit: never"),
                ),
            };
            verdict(a, Some(0.0), Some(time), "s", passed, msg)
        }
        Check::MaxPeakJerk {
            limit_mps3,
            window_s,
        } => match s.peak_jerk(*window_s) {
            Some(Some((j, t))) => {
                let passed = j <= *limit_mps3;
                let op = if passed { "<=" } else { ">" };
                let msg = format!(
                    "measured {j:.2} m/s^3 at t = {t:.3} s {op} limit {limit_mps3:.2} m/s^3 \
                     (window {window_s:.3} s)"
                );
                verdict(a, Some(*limit_mps3), Some(j), "m/s^3", passed, msg)
            }
            Some(None) => verdict(
                a,
                Some(*limit_mps3),
                None,
                "m/s^3",
                false,
                format!(
                    "the record ({:.3} s) is shorter than two filter windows of {window_s} s",
                    end - s.start_s()
                ),
            ),
            None => verdict(
                a,
                Some(*limit_mps3),
                None,
                "m/s^3",
                false,
                format!("the runner did not track the peak jerk over a window of {window_s} s"),
            ),
        },
        Check::BrakeReleasedWithin { limit_s } => brake_released(a, r, *limit_s),
        Check::NoInputTimeout { input } => {
            let (time, first) = s.timeout_time(*input);
            let what = input_words(*input);
            let waited = r.start_wait.timeout_s(*input);
            let total = time + waited;
            let (passed, msg) = match (first, waited > 0.0) {
                (None, false) => (
                    true,
                    format!("measured 0.000 s of {what} timeout <= limit 0 s"),
                ),
                (_, true) => (
                    false,
                    format!(
                        "{what} timeout up for {waited:.3} s before the plant's first step \
                         ({}), {time:.3} s after it: measured {total:.3} s; limit: never",
                        late_start(r)
                    ),
                ),
                (Some(t), false) => (
                    false,
                    format!(
                        "{what} timeout raised at t = {t:.3} s, up for {time:.3} s; limit: never"
                    ),
                ),
            };
            verdict(a, Some(0.0), Some(total), "s", passed, msg)
        }
        Check::ExpectInputTimeout { input, by_s } => {
            let (_, first) = s.timeout_time(*input);
            let what = input_words(*input);
            let when = |t: f64| {
                if r.start_wait.timeout_s(*input) > 0.0 {
                    format!("raised before the plant's first step ({})", late_start(r))
                } else {
                    format!("raised at t = {t:.3} s")
                }
            };
            match (first, by_s) {
                (None, _) => verdict(
                    a,
                    *by_s,
                    None,
                    "s",
                    false,
                    format!("{what} timeout never raised in {end:.3} s; expected it raised"),
                ),
                (Some(t), Some(by)) => {
                    let passed = t <= *by;
                    let op = if passed { "<=" } else { ">" };
                    let msg = format!(
                        "{what} timeout {}: measured {t:.3} s {op} limit {by:.3} s",
                        when(t)
                    );
                    verdict(a, Some(*by), Some(t), "s", passed, msg)
                }
                (Some(t), None) => verdict(
                    a,
                    None,
                    Some(t),
                    "s",
                    true,
                    format!("{what} timeout {}, as expected", when(t)),
                ),
            }
        }
        Check::CycleTime {
            message,
            tolerance_pct,
        } => cycle_time(a, r, message, *tolerance_pct),
    }
}

/// `brake_released_within_s`: released neither before `M_k,roll` (SPEC P10) nor more than
/// `limit_s` after it, and not applied again.
fn brake_released(a: &Assertion, r: &TestRecord, limit_s: f64) -> Verdict {
    let b = r.figures.brake_release();
    let roll = r.m_k_roll;
    let p0 = r.p0_bar;
    let fail =
        |measured: Option<f64>, msg: String| verdict(a, Some(limit_s), measured, "s", false, msg);
    match (b.torque_sufficient_s, b.early, b.released_s, b.reapplied) {
        (t0, Some((t1, m_k)), _, _) => {
            let when = match t0 {
                Some(t0) => format!("M_k reached it at t = {t0:.3} s, {:.3} s later", t0 - t1),
                None => "M_k never reached it".to_string(),
            };
            fail(
                t0.map(|t0| t1 - t0),
                format!(
                    "released too early: p <= p0 = {p0:.2} bar at t = {t1:.3} s with M_k = \
                 {m_k:.0} N m, below M_k,roll = {roll:.0} N m ({when}); the brake must hold \
                 until M_k >= M_k,roll, then release within {limit_s:.3} s"
                ),
            )
        }
        (None, None, _, _) => fail(
            None,
            format!(
                "the wheel torque never reached M_k,roll = {roll:.0} N m, so the release cannot \
                 be judged; limit {limit_s:.3} s"
            ),
        ),
        (Some(t0), None, None, _) => fail(
            None,
            format!(
                "M_k reached M_k,roll = {roll:.0} N m at t = {t0:.3} s but the brake pressure \
                 never fell to p0 = {p0:.2} bar (still {:.2} bar at the end); limit {limit_s:.3} s",
                b.final_pressure_bar
            ),
        ),
        (Some(t0), None, Some(t1), Some((t2, p))) => fail(
            Some(t1 - t0),
            format!(
                "released at t = {t1:.3} s ({:.3} s after M_k >= M_k,roll = {roll:.0} N m at t = \
                 {t0:.3} s) but applied again at t = {t2:.3} s ({p:.2} bar > p0 = {p0:.2} bar): \
                 not released for good; limit {limit_s:.3} s",
                t1 - t0
            ),
        ),
        (Some(t0), None, Some(t1), None) => {
            let d = t1 - t0;
            let passed = d <= limit_s;
            let op = if passed { "<=" } else { ">" };
            let msg = format!(
                "measured {d:.3} s {op} limit {limit_s:.3} s (M_k >= M_k,roll = {roll:.0} N m at \
                 t = {t0:.3} s, p <= p0 = {p0:.2} bar at t = {t1:.3} s, not before)"
            );
            verdict(a, Some(limit_s), Some(d), "s", passed, msg)
        }
    }
}

/// The plant's wait for its first brake frame, in words.
fn late_start(r: &TestRecord) -> String {
    format!(
        "it stood at t = 0 for {:.3} s waiting for the first BrakePressure frame: the ECU under \
         test started late",
        r.start_wait.waited_s
    )
}

fn input_words(i: InputSel) -> &'static str {
    match i {
        InputSel::Torque => "EngineTorque input",
        InputSel::Brake => "BrakePressure input",
        InputSel::Any => "input",
    }
}

fn cycle_time(a: &Assertion, r: &TestRecord, message: &str, tol: f64) -> Verdict {
    let fail = |why: String| verdict(a, Some(tol), None, "%", false, why);
    let Some(m) = r.messages.iter().find(|m| m.name == message) else {
        let seen: Vec<&str> = r.messages.iter().map(|m| m.name.as_str()).collect();
        return fail(format!(
            "no timing was recorded for message {message} (recorded: {}); limit {tol} %",
            if seen.is_empty() {
                "none".to_string()
            } else {
                seen.join(", ")
            }
        ));
    };
    let Some(nominal) = m.nominal_period_s.filter(|p| *p > 0.0) else {
        return fail(format!(
            "{message} has no cycle time in the DBC (GenMsgCycleTime 0 or unset): it is not \
             periodic"
        ));
    };
    let Some(p) = m.periods else {
        return fail(format!(
            "{message}: {} frame(s) seen, too few to measure a period; nominal {:.3} ms",
            m.frames,
            nominal * 1e3
        ));
    };
    let dev = |x: f64| 100.0 * (x - nominal).abs() / nominal;
    let worst = dev(p.mean_s).max(dev(p.p99_s));
    let passed = worst <= tol;
    let op = if passed { "<=" } else { ">" };
    let msg = format!(
        "{message} ({}) mean {:.3} ms, p99 {:.3} ms, max {:.3} ms over {} periods vs nominal \
         {:.3} ms: measured deviation {worst:.2} % {op} limit {tol:.2} %",
        m.direction.name(),
        p.mean_s * 1e3,
        p.p99_s * 1e3,
        p.max_s * 1e3,
        p.count,
        nominal * 1e3
    );
    verdict(a, Some(tol), Some(worst), "%", passed, msg)
}

//! Test-scenario files: a full good file read into the right values, and each class of bad
//! input refused with a message at the `file:line:col` of the offending key or value.

use std::path::Path;

use hillsim::config::{
    parse_test_scenario, Check, CorruptMode, DriveInput, EcuSpec, FaultKind, InputSel, LawKind,
    LocatedError, Location, MessageDirection, Rate, Scenario, TorqueKind, Window,
};
use hillsim::plant::{Phase, RearMode};

const HEAD: &str = r#"name = "t"
duration_s = 5.0
[torque]
kind = "wheel"
points = [[0.0, 0.0], [5.0, 9000.0]]
"#;

const ECU: &str = r#"[ecu]
kind = "builtin"
law = "safe"
"#;

const ASSERT: &str = r#"[[assert]]
kind = "max_rollback_m"
limit = 0.05
"#;

fn parse(text: &str) -> Result<Scenario, LocatedError> {
    parse_test_scenario(text, Path::new("scen.toml"))
}

/// `text` is refused at the first occurrence of `at` (after `after`, if given), with a
/// message containing `says`.
fn refused_at(text: &str, at: &str, says: &str) -> LocatedError {
    refused_after(text, "", at, says)
}

fn refused_after(text: &str, after: &str, at: &str, says: &str) -> LocatedError {
    let e = match parse(text) {
        Ok(s) => panic!("accepted:\n{text}\n{s:#?}"),
        Err(e) => e,
    };
    let start = text.find(after).expect("`after` is in the text") + after.len();
    let offset = start + text[start..].find(at).expect("`at` is in the text");
    let expected = Location::of_offset(text, offset);
    assert_eq!(
        e.location,
        Some(expected),
        "error `{e}` should point at `{at}` ({}:{})",
        expected.line,
        expected.col
    );
    assert!(e.to_string().starts_with("scen.toml:"), "{e}");
    assert!(e.to_string().contains(says), "`{e}` should say `{says}`");
    e
}

#[test]
fn a_full_file_reads_into_its_values() {
    let text = r#"
name = "full"
description = "every section"
duration_s = 8.0
dt_s = 0.002
seed = 42
[vehicle]
alpha_deg = 12.0
[torque]
kind = "transmission"
points = [[0.0, 0.0], [8.0, 260.0]]
[ecu]
kind = "command"
command = ["python3", "examples/ecu.py", "--iface", "{iface}"]
startup_s = 1.5

[[fault]]
kind = "drop"
message = "EngineTorque"
probability = 0.2
[[fault]]
kind = "delay"
message = "BrakePressure"
fixed_ms = 5
jitter_ms = 2.5
[[fault]]
kind = "freeze"
message = "BrakePressure"
signal = "RearBrakePressure"
value = 3.0
from_s = 1.0
[[fault]]
kind = "corrupt"
message = "BodyMotion"
mode = "bad_counter"
every_nth = 7
[[fault]]
kind = "silence"
message = "MyEcuStatus"
direction = "rx"
from_s = 2.0
to_s = 3.0
[[fault]]
kind = "tx_outage"
from_s = 4.0

[[assert]]
kind = "max_rollback_m"
limit = 0.05
[[assert]]
kind = "min_rollback_m"
limit = 1
[[assert]]
kind = "max_time_to_move_off_s"
limit = 7.0
[[assert]]
kind = "never_phase"
phase = "ROLLBACK"
while_rear_mode = "ROLL"
[[assert]]
kind = "max_peak_jerk_mps3"
limit = 5.0
[[assert]]
kind = "brake_released_within_s"
limit = 0.5
name = "release"
[[assert]]
kind = "no_input_timeout"
input = "torque"
[[assert]]
kind = "expect_input_timeout"
by_s = 2.5
expect = "fail"
[[assert]]
kind = "cycle_time"
message = "BodyMotion"
tolerance_pct = 10
"#;
    let s = parse(text).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.name, "full");
    assert_eq!(s.description, "every section");
    assert_eq!((s.duration_s, s.dt_s, s.seed), (8.0, 0.002, 42));
    assert_eq!(s.vehicle.alpha_deg, 12.0);
    assert!(matches!(
        s.drive,
        DriveInput::Torque {
            kind: TorqueKind::Transmission,
            ..
        }
    ));
    assert_eq!(
        s.ecu().unwrap().command_for("vcan0").unwrap(),
        ["python3", "examples/ecu.py", "--iface", "vcan0"]
    );
    assert!(matches!(s.ecu(), Some(EcuSpec::Command { startup_s, .. }) if *startup_s == 1.5));

    let f = &s.faults;
    assert_eq!(f.len(), 6);
    assert_eq!(
        f[0].kind,
        FaultKind::Drop {
            message: "EngineTorque".into(),
            rate: Rate::Probability(0.2)
        }
    );
    assert_eq!(
        (f[0].direction, f[0].window),
        (MessageDirection::Rx, Window::ALWAYS)
    );
    assert_eq!(
        f[1].kind,
        FaultKind::Delay {
            message: "BrakePressure".into(),
            fixed_ms: 5.0,
            jitter_ms: 2.5
        }
    );
    assert_eq!(f[2].window.from_s, 1.0);
    assert_eq!(
        f[3].kind,
        FaultKind::Corrupt {
            message: "BodyMotion".into(),
            mode: CorruptMode::BadCounter,
            rate: Rate::EveryNth(7)
        }
    );
    assert_eq!(
        f[3].direction,
        MessageDirection::Tx,
        "plant messages default to tx"
    );
    assert_eq!(f[4].direction, MessageDirection::Rx);
    assert_eq!(
        f[4].window,
        Window {
            from_s: 2.0,
            to_s: Some(3.0)
        }
    );
    assert!(f[4].window.contains(2.0) && !f[4].window.contains(3.0));
    assert_eq!(
        (f[5].kind.clone(), f[5].direction),
        (FaultKind::TxOutage, MessageDirection::Tx)
    );
    assert_eq!(
        f[5].location.line,
        text[..text.find("kind = \"tx_outage\"").unwrap()]
            .lines()
            .count()
            + 1
    );
    assert_eq!(f[0].describe(), "drop rx EngineTorque p=0.2");
    assert_eq!(f[4].describe(), "silence rx MyEcuStatus from 2 s to 3 s");
    // The mode as the file spells it, not the Rust variant (`BadCounter`).
    assert_eq!(
        f[3].describe(),
        "corrupt tx BodyMotion bad_counter every 7th"
    );

    let a = &s.assertions;
    assert_eq!(a.len(), 9);
    assert_eq!(a[0].check, Check::MaxRollback { limit_m: 0.05 });
    assert_eq!(a[1].check, Check::MinRollback { limit_m: 1.0 });
    assert_eq!(
        a[3].check,
        Check::NeverPhase {
            phase: Phase::Rollback,
            while_rear_mode: Some(RearMode::Roll)
        }
    );
    assert_eq!(
        a[4].check,
        Check::MaxPeakJerk {
            limit_mps3: 5.0,
            window_s: 0.05
        }
    );
    assert_eq!(a[5].name, "release");
    assert_eq!(
        a[6].check,
        Check::NoInputTimeout {
            input: InputSel::Torque
        }
    );
    assert_eq!(
        a[7].check,
        Check::ExpectInputTimeout {
            input: InputSel::Any,
            by_s: Some(2.5)
        }
    );
    assert!(a[7].expect_failure && !a[6].expect_failure);
    assert_eq!(a[8].name, "cycle_time[BodyMotion]");
    let needs = s.bus_requirements();
    assert_eq!(needs.len(), 1 + 1 + 3, "{needs:?}");
}

#[test]
fn a_builtin_scenario_needs_no_bus_and_defaults_apply() {
    let s = parse(&format!("{HEAD}{ECU}{ASSERT}")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.dt_s, 0.001);
    assert_eq!(s.seed, 0);
    assert_eq!(
        s.ecu(),
        Some(&EcuSpec::Builtin {
            law: LawKind::Safe,
            hold_factor: 1.2
        })
    );
    assert!(s.bus_requirements().is_empty());
    let s = parse(&format!("{HEAD}[ecu]\nkind = \"bus\"\n{ASSERT}")).unwrap();
    assert_eq!(s.bus_requirements(), ["ecu kind = \"bus\""]);
}

#[test]
fn toml_syntax_errors_are_located() {
    let text = format!("{HEAD}{ECU}[[assert]]\nkind = \"max_rollback_m\nlimit = 0.05\n");
    let e = parse(&text).unwrap_err();
    assert!(e.to_string().contains("not valid TOML"), "{e}");
    assert_eq!(e.line(), Some(10), "{e}");
}

#[test]
fn top_level_refusals() {
    refused_at(
        &format!("durration_s = 3\n{HEAD}{ECU}{ASSERT}"),
        "durration_s",
        "did you mean `duration_s`",
    );
    refused_at(
        &format!("{HEAD}[brake]\nlaw = \"paper\"\n{ECU}{ASSERT}"),
        "brake",
        "offline-scenario key",
    );
    let no_duration = format!("{HEAD}{ECU}{ASSERT}").replace("duration_s = 5.0\n", "");
    let e = parse(&no_duration).unwrap_err();
    assert!(e.to_string().contains("`duration_s`"), "{e}");
    refused_at(
        &format!("dt_s = 6.0\n{HEAD}{ECU}{ASSERT}"),
        "6.0",
        "must not exceed duration_s",
    );
    refused_at(
        &format!("seed = -1\n{HEAD}{ECU}{ASSERT}"),
        "-1",
        "must not be negative",
    );
    refused_at(
        &format!("seed = 1.5\n{HEAD}{ECU}{ASSERT}"),
        "1.5",
        "whole number",
    );
    let e = parse(&format!("{HEAD}{ASSERT}")).unwrap_err();
    assert!(e.to_string().contains("[ecu]"), "{e}");
    let e = parse(&format!("{HEAD}{ECU}")).unwrap_err();
    assert!(e.to_string().contains("no [[assert]]"), "{e}");
    refused_at(
        &format!("{HEAD}{ECU}[assert]\nkind = \"max_rollback_m\"\nlimit = 1.0\n"),
        "assert",
        "[[assert]] tables",
    );
    refused_at(
        &format!("{HEAD}[fuel]\nsupply = 0.2\n{ECU}{ASSERT}"),
        "fuel",
        "cannot be given together",
    );
}

#[test]
fn vehicle_refusals_use_the_offline_forms() {
    refused_at(
        &format!("{HEAD}{ECU}{ASSERT}[vehicle]\nalpha_deg = \"steep\"\n"),
        "\"steep\"",
        "must be a number",
    );
    refused_at(
        &format!("{HEAD}{ECU}{ASSERT}[vehicle]\nalpha_dge = 12.0\n"),
        "alpha_dge",
        "did you mean `alpha_deg`",
    );
    refused_at(
        &format!("vehicle = \"no-such-truck.toml\"\n{HEAD}{ECU}{ASSERT}"),
        "\"no-such-truck.toml\"",
        "cannot be read",
    );
}

#[test]
fn ecu_refusals() {
    refused_at(
        &format!("{HEAD}[ecu]\nkind = \"remote\"\n{ASSERT}"),
        "\"remote\"",
        "must be \"builtin\"",
    );
    refused_at(
        &format!("{HEAD}[ecu]\nkind = \"bus\"\nlaw = \"safe\"\n{ASSERT}"),
        "law",
        "does not apply to kind = \"bus\"",
    );
    refused_at(
        &format!("{HEAD}[ecu]\nkind = \"builtin\"\nlaw = \"fast\"\n{ASSERT}"),
        "\"fast\"",
        "\"paper\" or \"safe\"",
    );
    refused_at(
        &format!("{HEAD}[ecu]\nkind = \"command\"\ncommand = []\n{ASSERT}"),
        "[]",
        "at least the program",
    );
    refused_at(
        &format!("{HEAD}[ecu]\nkind = \"command\"\ncommand = [\"ecu\", 3]\n{ASSERT}"),
        "3]",
        "item 1 must be a string",
    );
    refused_at(
        &format!("{HEAD}[ecu]\nkind = \"command\"\ncommand = \"ecu --iface vcan0\"\n{ASSERT}"),
        "\"ecu --iface",
        "list of strings",
    );
    refused_at(
        &format!("{HEAD}[ecu]\nkind = \"command\"\ncommand = [\"e\"]\nstartup_s = -1\n{ASSERT}"),
        "-1",
        "must not be negative",
    );
    refused_at(
        &format!("{HEAD}[ecu]\nkinds = \"bus\"\n{ASSERT}"),
        "kinds",
        "did you mean `kind`",
    );
}

fn with_assert(body: &str) -> String {
    format!("{HEAD}{ECU}[[assert]]\n{body}")
}

#[test]
fn assertion_refusals() {
    refused_at(
        &with_assert("kind = \"max_rollback\"\nlimit = 1.0\n"),
        "\"max_rollback\"",
        "not an assertion kind",
    );
    let e = parse(&with_assert("kind = \"max_rollback_m\"\n")).unwrap_err();
    assert!(e.to_string().contains("assert[0].limit"), "{e}");
    assert!(e.location.is_some(), "{e}");
    refused_at(
        &with_assert("kind = \"max_rollback_m\"\nlimit = -0.1\n"),
        "-0.1",
        "must be >= 0",
    );
    refused_after(
        &with_assert("kind = \"max_time_to_move_off_s\"\nlimit = 0\n"),
        "[[assert]]",
        "0\n",
        "must be > 0",
    );
    refused_at(
        &with_assert("kind = \"max_rollback_m\"\nlimit = \"5 cm\"\n"),
        "\"5 cm\"",
        "must be a number",
    );
    refused_at(
        &with_assert("kind = \"max_rollback_m\"\nlimit = 1.0\nphase = \"ROLLBACK\"\n"),
        "phase",
        "does not apply to kind = \"max_rollback_m\"",
    );
    refused_at(
        &with_assert("kind = \"never_phase\"\nphase = \"rollback\"\n"),
        "\"rollback\"",
        "is not a phase",
    );
    refused_at(
        &with_assert(
            "kind = \"never_phase\"\nphase = \"ROLLBACK\"\nwhile_rear_mode = \"ROLLING\"\n",
        ),
        "\"ROLLING\"",
        "\"HOLD\", \"ROLL\" or \"SLIDE\"",
    );
    refused_after(
        &with_assert("kind = \"max_peak_jerk_mps3\"\nlimit = 5.0\nwindow_s = 0\n"),
        "window_s = ",
        "0\n",
        "greater than 0",
    );
    refused_at(
        &with_assert("kind = \"no_input_timeout\"\ninput = \"engine\"\n"),
        "\"engine\"",
        "\"torque\"",
    );
    refused_at(
        &with_assert("kind = \"cycle_time\"\nmessage = \"Body Motion\"\ntolerance_pct = 5\n"),
        "\"Body Motion\"",
        "DBC message name",
    );
    refused_after(
        &with_assert("kind = \"cycle_time\"\nmessage = \"BodyMotion\"\ntolerance_pct = 0\n"),
        "[[assert]]",
        "0\n",
        "greater than 0",
    );
    refused_at(
        &with_assert("kind = \"max_rollback_m\"\nlimit = 1.0\nexpect = \"xfail\"\n"),
        "\"xfail\"",
        "\"pass\"",
    );
    // The second entry is numbered in the message.
    let text = format!(
        "{}[[assert]]\nkind = \"min_rollback_m\"\nlimt = 1.0\n",
        with_assert("kind = \"max_rollback_m\"\nlimit = 1.0\n")
    );
    let e = refused_at(&text, "limt", "did you mean `limit`");
    assert!(e.to_string().contains("assert[1].limt"), "{e}");
}

fn with_fault(body: &str) -> String {
    format!("{HEAD}{ECU}{ASSERT}[[fault]]\n{body}")
}

#[test]
fn fault_refusals() {
    refused_at(
        &with_fault("kind = \"explode\"\nmessage = \"EngineTorque\"\n"),
        "\"explode\"",
        "must be one of",
    );
    refused_at(
        &with_fault(
            "kind = \"drop\"\nmessage = \"EngineTorque\"\nprobability = 0.2\nevery_nth = 3\n",
        ),
        "every_nth",
        "cannot be given together",
    );
    let e = parse(&with_fault("kind = \"drop\"\nmessage = \"EngineTorque\"\n")).unwrap_err();
    assert!(e.to_string().contains("needs `probability`"), "{e}");
    refused_at(
        &with_fault("kind = \"drop\"\nmessage = \"EngineTorque\"\nprobability = 20\n"),
        "20",
        "0 < p <= 1",
    );
    refused_after(
        &with_fault("kind = \"drop\"\nmessage = \"EngineTorque\"\nevery_nth = 0\n"),
        "[[fault]]",
        "0\n",
        "at least 1",
    );
    refused_at(
        &with_fault("kind = \"drop\"\nmessage = \"EngineTorque\"\nevery_nth = 2.5\n"),
        "2.5",
        "whole number",
    );
    refused_at(
        &with_fault("kind = \"silence\"\nmessage = \"MyStatus\"\nfrom_s = 1.0\n"),
        "\"MyStatus\"",
        "add direction",
    );
    refused_at(
        &with_fault(
            "kind = \"silence\"\nmessage = \"BrakePressure\"\ndirection = \"in\"\nfrom_s = 1.0\n",
        ),
        "\"in\"",
        "\"rx\"",
    );
    let e = parse(&with_fault(
        "kind = \"silence\"\nmessage = \"BrakePressure\"\n",
    ))
    .unwrap_err();
    assert!(e.to_string().contains("fault[0].from_s"), "{e}");
    refused_after(
        &with_fault("kind = \"silence\"\nmessage = \"BrakePressure\"\nfrom_s = 9.0\n"),
        "[[fault]]",
        "9.0",
        "not before the end of the run",
    );
    refused_after(
        &with_fault("kind = \"tx_outage\"\nfrom_s = 2.0\nto_s = 1.0\n"),
        "[[fault]]",
        "1.0",
        "must be after from_s",
    );
    refused_at(
        &with_fault("kind = \"tx_outage\"\nmessage = \"BodyMotion\"\nfrom_s = 1.0\n"),
        "message = \"BodyMotion\"",
        "does not apply to kind = \"tx_outage\"",
    );
    refused_after(
        &with_fault("kind = \"delay\"\nmessage = \"EngineTorque\"\nfixed_ms = 0\n"),
        "[[fault]]",
        "0\n",
        "does nothing",
    );
    refused_at(
        &with_fault("kind = \"corrupt\"\nmessage = \"EngineTorque\"\nmode = \"scramble\"\nprobability = 0.1\n"),
        "\"scramble\"",
        "\"flip_bits\"",
    );
    refused_at(
        &with_fault(
            "kind = \"freeze\"\nmessage = \"BrakePressure\"\nsignal = \"RearBrakePressure\"\n",
        ),
        "[[fault]]",
        "fault[0].value",
    );
}

//! The reports: JUnit XML well-formed and complete (parsed back by roxmltree and by python3's
//! xml.etree), escaping of hostile text, the JSON report, the console lines and the limit marks
//! of the plot.

use crate::plot_support::Picture;
use crate::testing_support;

use std::path::Path;
use std::process::Command;

use hillsim::config::{parse_test_scenario, MessageDirection};
use hillsim::report::limit_marks;
use hillsim::report::plot::{Axis, PlotMarks, MARK_COLOUR};
use hillsim::report::to_json;
use hillsim::report::Recorder;
use hillsim::report::{escape, to_junit};
use hillsim::report::{scenario_text, tally};
use hillsim::sim::{FaultFiring, NonFinite, Validity};
use hillsim::testing::{MessageTiming, PeriodStats, ScenarioResult, Verdict};
use testing_support::{record_of, samples_every};

const HOSTILE: &str = "a<b & c>d \"q\" 'a' \u{1}\u{7}bell\ttab\nline\r\n]]> é ✓";

fn verdict(name: &str, passed: bool, message: &str) -> Verdict {
    Verdict {
        name: name.into(),
        kind: "max_rollback_m".into(),
        limit: Some(0.05),
        measured: Some(0.2),
        unit: "m".into(),
        passed,
        expect_failure: false,
        message: message.into(),
    }
}

fn valid() -> Validity {
    Validity::judge(&NonFinite::default(), None)
}

fn results() -> Vec<ScenarioResult> {
    vec![
        ScenarioResult {
            name: format!("hostile {HOSTILE}"),
            description: HOSTILE.into(),
            file: "scenarios/hsa/<odd>&.toml".into(),
            runner: "offline".into(),
            passed: false,
            verdicts: vec![
                verdict("ok", true, "measured 0.000 m <= limit 0.050 m"),
                verdict(HOSTILE, false, HOSTILE),
            ],
            faults_fired: vec![
                FaultFiring {
                    fault_index: 0,
                    description: "drop rx EngineTorque p=0.2".into(),
                    count: 412,
                    first_s: Some(0.013),
                    last_s: Some(19.99),
                },
                FaultFiring {
                    fault_index: 1,
                    description: format!("silence rx {HOSTILE}"),
                    count: 0,
                    first_s: None,
                    last_s: None,
                },
            ],
            messages: vec![MessageTiming {
                name: "BodyMotion".into(),
                id: 513,
                direction: MessageDirection::Tx,
                nominal_period_s: Some(0.01),
                frames: 3,
                periods: PeriodStats::from_periods(&[0.01, 0.011]),
            }],
            wall_time_s: 0.25,
            validity: valid(),
            flags: Default::default(),
        },
        ScenarioResult {
            name: "plain".into(),
            description: String::new(),
            file: "plain.toml".into(),
            runner: "virtual".into(),
            passed: true,
            verdicts: vec![verdict("only", true, "fine")],
            faults_fired: Vec::new(),
            messages: Vec::new(),
            wall_time_s: 0.5,
            validity: valid(),
            flags: Default::default(),
        },
    ]
}

#[test]
fn escape_handles_markup_quotes_and_forbidden_characters() {
    assert_eq!(escape("a<b&c>\"'"), "a&lt;b&amp;c&gt;&quot;&apos;");
    assert_eq!(escape("\u{1}\t\n\r"), "\u{FFFD}&#9;&#10;&#13;");
    assert_eq!(escape("é ✓"), "é ✓");
}

#[test]
fn junit_parses_back_with_every_suite_case_and_failure() {
    let xml = to_junit(&results());
    let doc = roxmltree::Document::parse(&xml).unwrap_or_else(|e| panic!("{e}\n{xml}"));
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "testsuites");
    assert_eq!(root.attribute("tests"), Some("3"));
    assert_eq!(root.attribute("failures"), Some("1"));
    assert_eq!(root.attribute("time"), Some("0.750"));
    let suites: Vec<_> = root
        .children()
        .filter(|n| n.has_tag_name("testsuite"))
        .collect();
    assert_eq!(suites.len(), 2);
    let expected_name = format!("hostile {HOSTILE}").replace(['\u{1}', '\u{7}'], "\u{FFFD}");
    assert_eq!(suites[0].attribute("name"), Some(expected_name.as_str()));
    assert_eq!(suites[0].attribute("tests"), Some("2"));
    assert_eq!(suites[0].attribute("failures"), Some("1"));
    assert_eq!(
        suites[0].attribute("file"),
        Some("scenarios/hsa/<odd>&.toml")
    );
    let cases: Vec<_> = suites[0]
        .children()
        .filter(|n| n.has_tag_name("testcase"))
        .collect();
    assert_eq!(cases.len(), 2);
    assert!(cases[0].children().all(|c| !c.has_tag_name("failure")));
    let failure = cases[1]
        .children()
        .find(|c| c.has_tag_name("failure"))
        .expect("the failed case has a failure");
    let clean = HOSTILE.replace(['\u{1}', '\u{7}'], "\u{FFFD}");
    assert_eq!(failure.attribute("message"), Some(clean.as_str()));
    assert_eq!(cases[1].attribute("name"), Some(clean.as_str()));
    assert_eq!(
        cases[1].attribute("classname"),
        Some(format!("hillsim.hostile {clean}").as_str())
    );
    let out = suites[0]
        .children()
        .find(|c| c.has_tag_name("system-out"))
        .and_then(|c| c.text())
        .expect("system-out");
    assert!(
        out.contains("fault 0 (drop rx EngineTorque p=0.2): fired 412 times"),
        "{out}"
    );
    assert!(out.contains("never fired"), "{out}");
    let plain: Vec<_> = suites[1]
        .children()
        .filter(|n| n.has_tag_name("testcase"))
        .collect();
    assert_eq!(plain.len(), 1);
}

#[test]
fn junit_is_well_formed_for_python_xml_etree() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("r.xml");
    std::fs::write(&path, to_junit(&results())).unwrap();
    let script = "import sys, xml.etree.ElementTree as E\n\
                  r = E.parse(sys.argv[1]).getroot()\n\
                  print(len(r.findall('testsuite')), len(list(r.iter('testcase'))), len(list(r.iter('failure'))))";
    match Command::new("python3")
        .arg("-c")
        .arg(script)
        .arg(&path)
        .output()
    {
        Ok(out) => {
            assert!(
                out.status.success(),
                "python3 refused the JUnit file: {}",
                String::from_utf8_lossy(&out.stderr)
            );
            assert_eq!(String::from_utf8_lossy(&out.stdout).trim(), "2 3 1");
        }
        Err(e) => crate::resources::missing(
            "junit_is_well_formed_for_python_xml_etree",
            "the check with python3's xml.etree (roxmltree still checked the file)",
            &format!("python3 cannot be run ({e})"),
        ),
    }
}

#[test]
fn json_report_round_trips() {
    let text = to_json(&results());
    let v: serde_json::Value = serde_json::from_str(&text).expect("valid JSON");
    assert_eq!(v["tool"], "hillsim");
    assert_eq!(v["passed"], false);
    let s = &v["scenarios"][0];
    assert_eq!(s["description"], HOSTILE);
    assert_eq!(s["verdicts"][1]["passed"], false);
    assert_eq!(s["verdicts"][1]["measured"], 0.2);
    assert_eq!(s["verdicts"][1]["limit"], 0.05);
    assert_eq!(s["faults_fired"][0]["count"], 412);
    assert_eq!(s["faults_fired"][1]["first_s"], serde_json::Value::Null);
    assert_eq!(s["messages"][0]["direction"], "tx");
    assert_eq!(s["messages"][0]["periods"]["count"], 2);
    assert_eq!(v["scenarios"][1]["passed"], true);
}

#[test]
fn console_lines_show_measured_beside_limit() {
    let r = results();
    let text = scenario_text(&r[1]);
    assert_eq!(
        text,
        "PASS scenario plain (plain.toml, virtual runner)\n  PASS only: fine\n"
    );
    let text = scenario_text(&r[0]);
    assert!(text.starts_with("FAIL scenario hostile"), "{text}");
    assert!(
        text.contains("  PASS ok: measured 0.000 m <= limit 0.050 m\n"),
        "{text}"
    );
    assert!(
        text.contains(
            "fault 0 (drop rx EngineTorque p=0.2): fired 412 times, from t = 0.013 s to 19.990 s"
        ),
        "{text}"
    );
    assert_eq!(tally(&r), "1 of 2 scenarios passed (1 assertions failed)");
}

#[test]
fn the_plot_marks_the_limits() {
    let text = r#"duration_s = 10.0
[torque]
kind = "wheel"
points = [[0.0, 0.0], [10.0, 9000.0]]
[ecu]
kind = "builtin"
law = "paper"
[[fault]]
kind = "silence"
message = "BrakePressure"
from_s = 2.0
[[assert]]
kind = "max_rollback_m"
limit = 0.05
[[assert]]
kind = "max_time_to_move_off_s"
limit = 8.0
[[assert]]
kind = "brake_released_within_s"
limit = 0.5
[[assert]]
kind = "max_peak_jerk_mps3"
limit = 5.0
"#;
    let s = parse_test_scenario(text, Path::new("marks.toml")).unwrap();
    let rows = samples_every(0.01, 10.0, |r| r.out.m_k = 900.0 * r.out.t);
    let record = record_of(&rows);
    let m = limit_marks(&s, &record);
    let h: Vec<(f64, Axis)> = m.hlines.iter().map(|k| (k.value, k.axis)).collect();
    assert_eq!(h, [(-0.05, Axis::Displacement), (8100.0, Axis::Torque)]);
    let v: Vec<(f64, Axis)> = m.vlines.iter().map(|k| (k.value, k.axis)).collect();
    assert_eq!(v.len(), 3, "{v:?}");
    assert_eq!(v[0], (8.0, Axis::Time));
    assert!(
        (v[1].0 - 9.5).abs() < 1e-9,
        "M_k,roll at 9 s, deadline 9.5 s: {v:?}"
    );
    assert_eq!(v[2], (2.0, Axis::Time), "the silence window starts");
    assert!(m.vlines[2].label.contains("silence rx BrakePressure"));

    // The recorder draws them: the marks' colour is in the picture it writes with the marks
    // and absent from the one without (the old check read only the PNG signature, which a
    // picture without any mark or curve has too).
    let plot = |marks: &PlotMarks| {
        let dir = tempfile::tempdir().expect("temp dir");
        let mut rec = Recorder::create(dir.path()).expect("output folder");
        for row in &rows {
            rec.row(row);
        }
        rec.finish(&s.name, marks, None).expect("plot written");
        Picture::read(&dir.path().join("plot.png"))
    };
    let with = plot(&m).count(MARK_COLOUR);
    let without = plot(&PlotMarks::default()).count(MARK_COLOUR);
    eprintln!("mark pixels: {with} with the five marks, {without} without");
    assert_eq!(without, 0);
    // Five dashed lines (8 px on, 5 off) across a plot area of about 1,000 x 500 px.
    assert!(
        with > 1500,
        "only {with} pixels of mark colour for five lines"
    );
}

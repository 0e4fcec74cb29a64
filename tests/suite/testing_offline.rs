//! The offline path end to end on scenarios written for the test: exit codes 1 (an assertion
//! fails, and the JUnit file says which) and 2 (bad file, duplicate names), the vehicle file
//! and overrides, output folder names; and the helpers bus runners fill the record with.

use std::path::{Path, PathBuf};

use hillsim::config::{load_test_scenario, MessageDirection};
use hillsim::report::{folder_name, run_offline, BatchOutcome};
use hillsim::sim::FaultFiring;
use hillsim::testing::record_offline;
use hillsim::testing::MessageTiming;

const STEP: &str = r#"duration_s = 3.0
vehicle = "truck.toml"
[torque]
kind = "wheel"
points = [[0.0, 0.0], [0.5, 0.0], [0.52, 4500.0]]
[ecu]
kind = "builtin"
law = "paper"
"#;

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn folder() -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("temp dir");
    write(dir.path(), "truck.toml", "m_a = 9500.0\nalpha_deg = 10.0\n");
    dir
}

#[test]
fn a_failing_assertion_exits_1_and_the_junit_file_names_it() {
    let dir = folder();
    let p = write(
        dir.path(),
        "step.toml",
        &format!(
            "name = \"step\"\n{STEP}[[assert]]\nkind = \"max_rollback_m\"\nlimit = 0.05\n\
             [[assert]]\nkind = \"min_rollback_m\"\nlimit = 0.1\n"
        ),
    );
    let junit = dir.path().join("j.xml");
    let json = dir.path().join("j.json");
    assert_eq!(
        run_offline(&[p], Some(&junit), Some(&json), None),
        BatchOutcome::Failed
    );
    let xml = std::fs::read_to_string(&junit).unwrap();
    let doc = roxmltree::Document::parse(&xml).unwrap();
    let failures: Vec<_> = doc
        .descendants()
        .filter(|n| n.has_tag_name("failure"))
        .collect();
    assert_eq!(failures.len(), 1, "{xml}");
    assert_eq!(failures[0].attribute("type"), Some("max_rollback_m"));
    let message = failures[0].attribute("message").unwrap();
    assert!(message.contains("> limit 0.050 m"), "{message}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["passed"], false);
    assert_eq!(v["scenarios"][0]["verdicts"][1]["passed"], true);
}

#[test]
fn a_bad_file_or_two_equal_names_exit_2_before_anything_runs() {
    let dir = folder();
    let good = write(
        dir.path(),
        "good.toml",
        &format!("name = \"same\"\n{STEP}[[assert]]\nkind = \"min_rollback_m\"\nlimit = 0.1\n"),
    );
    let bad = write(
        dir.path(),
        "bad.toml",
        &format!("{STEP}[[assert]]\nkind = \"max_rollback\"\nlimit = 0.1\n"),
    );
    let junit = dir.path().join("j.xml");
    assert_eq!(
        run_offline(&[good.clone(), bad], Some(&junit), None, None),
        BatchOutcome::Refused
    );
    assert!(!junit.exists(), "nothing runs, nothing is reported");
    let twin = write(
        dir.path(),
        "twin.toml",
        &format!("name = \"same\"\n{STEP}[[assert]]\nkind = \"min_rollback_m\"\nlimit = 0.1\n"),
    );
    assert_eq!(
        run_offline(&[good.clone(), twin], None, None, None),
        BatchOutcome::Refused
    );
    let missing = dir.path().join("missing.toml");
    assert_eq!(
        run_offline(&[good.clone(), missing], None, None, None),
        BatchOutcome::Refused
    );
    assert_eq!(run_offline(&[], None, None, None), BatchOutcome::Refused);
    assert_eq!(run_offline(&[good], None, None, None), BatchOutcome::Passed);
}

#[test]
fn vehicle_file_and_overrides_reach_the_run() {
    let dir = folder();
    let p = write(
        dir.path(),
        "steep.toml",
        "duration_s = 1.0\n[vehicle]\nfile = \"truck.toml\"\nalpha_deg = 12.0\n[torque]\n\
         kind = \"wheel\"\npoints = [[0.0, 0.0]]\n[ecu]\nkind = \"builtin\"\nlaw = \"safe\"\n\
         [[assert]]\nkind = \"max_rollback_m\"\nlimit = 0.01\n",
    );
    let s = load_test_scenario(&p).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.vehicle.alpha_deg, 12.0);
    assert_eq!(
        s.vehicle_file.as_deref(),
        Some(dir.path().join("truck.toml").as_path())
    );
    let r = record_offline(&s, |_| {}).unwrap();
    // e = G_a sin(alpha) / c_t grows with the slope: 9.79 mm at 12 degrees.
    let e = 9500.0 * 9.81 * 12f64.to_radians().sin() / 2.0e6;
    assert!((r.e_m - e).abs() < 1e-9, "{} vs {e}", r.e_m);
    assert_eq!(r.runner, "offline");
    assert_eq!(
        r.figures.count(),
        1001,
        "every 1 ms step and the initial state"
    );
    assert!(r.messages.is_empty() && r.faults_fired.is_empty());
    // A vehicle rule broken in the override is shown where it is written.
    let p = write(
        dir.path(),
        "heavy.toml",
        "duration_s = 1.0\n[vehicle]\nfile = \"truck.toml\"\nm_a = -5.0\n[torque]\n\
         kind = \"wheel\"\npoints = [[0.0, 0.0]]\n[ecu]\nkind = \"bus\"\n\
         [[assert]]\nkind = \"max_rollback_m\"\nlimit = 0.01\n",
    );
    let e = load_test_scenario(&p).unwrap_err();
    assert_eq!((e.line(), e.col()), (Some(4), Some(1)), "{e}");
    assert!(e.to_string().contains("m_a"), "{e}");
}

#[test]
fn folder_names_stay_inside_the_output_folder() {
    assert_eq!(folder_name("paper-step-4500"), "paper-step-4500");
    assert_eq!(folder_name("../../etc"), ".._.._etc");
    assert_eq!(folder_name(".."), "__");
    assert_eq!(folder_name("a b/c"), "a_b_c");
}

#[test]
fn runner_helpers_measure_periods_and_count_firings() {
    let arrivals: Vec<f64> = (0..101).map(|i| i as f64 * 0.01).collect();
    let m = MessageTiming::from_arrivals(
        "BodyMotion",
        513,
        MessageDirection::Tx,
        Some(0.01),
        &arrivals,
    );
    assert_eq!(m.frames, 101);
    let p = m.periods.unwrap();
    assert_eq!(p.count, 100);
    assert!((p.mean_s - 0.01).abs() < 1e-12 && (p.max_s - 0.01).abs() < 1e-9);
    let event =
        MessageTiming::from_arrivals("PlantCommand", 272, MessageDirection::Rx, Some(0.0), &[1.0]);
    assert_eq!((event.nominal_period_s, event.periods), (None, None));

    let text = format!(
        "{STEP}[[fault]]\nkind = \"drop\"\nmessage = \"EngineTorque\"\nevery_nth = 5\n\
         [[assert]]\nkind = \"min_rollback_m\"\nlimit = 0.1\n"
    );
    let dir = folder();
    let s = hillsim::config::parse_test_scenario(&text, &dir.path().join("f.toml")).unwrap();
    let mut f = FaultFiring::new(&s.faults[0]);
    assert_eq!((f.count, f.first_s), (0, None));
    f.fired(0.05);
    f.fired(0.10);
    assert_eq!((f.count, f.first_s, f.last_s), (2, Some(0.05), Some(0.10)));
    assert_eq!(f.description, "drop rx EngineTorque every 5th");
}

//! The shipped test scenarios of `scenarios/hsa/`: every file parses; the built-in-law ones
//! give their documented verdicts through the offline path; the fault-dependent ones are
//! refused offline with a message naming what they need, and give their documented verdicts
//! in virtual time (`testing::virtual_runner`, faults applied in the plant's bus layer).

use std::path::{Path, PathBuf};

use hillsim::config::load_test_scenario;
use hillsim::report::{run_offline, BatchOutcome};
use hillsim::testing::OfflineError;
use hillsim::testing::{evaluate, ScenarioResult};
use hillsim::testing::{offline_scenario, record_offline};

fn scenario(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios/hsa")
        .join(name)
}

fn run(name: &str) -> ScenarioResult {
    let s = load_test_scenario(&scenario(name)).expect("shipped scenario loads");
    let record = record_offline(&s, |_| {}).expect("built-in scenario runs offline");
    let r = evaluate(&s, &record, 0.0);
    for v in &r.verdicts {
        eprintln!("{name}: {}", v.line());
    }
    r
}

fn verdict<'a>(r: &'a ScenarioResult, name: &str) -> &'a hillsim::testing::Verdict {
    r.verdicts
        .iter()
        .find(|v| v.name == name)
        .unwrap_or_else(|| panic!("no verdict {name} in {}", r.name))
}

#[test]
fn every_shipped_scenario_parses() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/hsa");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).expect("scenarios/hsa exists") {
        let p = e.expect("dir entry").path();
        if p.extension().is_some_and(|x| x == "toml") {
            load_test_scenario(&p).unwrap_or_else(|e| panic!("{e}"));
            n += 1;
        }
    }
    assert_eq!(n, 6, "the six shipped scenarios of scenarios/hsa/");
}

#[test]
fn paper_slow_ramp_passes_without_roll_back() {
    let r = run("paper-slow-ramp.toml");
    assert!(r.passed, "{r:#?}");
    assert_eq!(verdict(&r, "max_rollback_m").measured, Some(0.0));
    let t = verdict(&r, "max_time_to_move_off_s").measured.unwrap();
    assert!((10.0..11.0).contains(&t), "moves off at {t} s");
    // The paper's law releases at x = e, before M_k reaches M_k,roll (SPEC P10).
    let v = verdict(&r, "released_before_M_k_roll_P10");
    assert!(v.expect_failure && v.passed, "{}", v.line());
    assert!(v.message.starts_with("released too early"), "{}", v.message);
    let early = v.measured.unwrap();
    assert!(
        (-0.3..-0.1).contains(&early),
        "released {early} s before M_k,roll"
    );
}

#[test]
fn paper_step_rolls_back_and_documents_p10() {
    let r = run("paper-step-4500.toml");
    assert!(r.passed, "{r:#?}");
    let back = verdict(&r, "rolls_back_P10").measured.unwrap();
    assert!(back > 1.0, "the paper law's roll-back is {back} m");
    let v = verdict(&r, "releases_too_early_P10");
    assert!(v.expect_failure && v.passed);
    assert!(v.measured.unwrap() > 1.0, "rolled back in ROLL for seconds");
}

#[test]
fn safe_step_passes_without_roll_back() {
    let r = run("safe-step-4500.toml");
    assert!(r.passed, "{r:#?}");
    assert_eq!(verdict(&r, "max_rollback_m").measured, Some(0.0));
    assert_eq!(verdict(&r, "never_phase").measured, Some(0.0));
}

#[test]
fn fault_scenarios_are_refused_offline_naming_the_need() {
    for (name, need) in [
        ("dead-brake-ecu.toml", "faults"),
        ("engine-torque-drop-20pct.toml", "cycle_time"),
        ("frozen-brake-pressure.toml", "faults"),
    ] {
        let s = load_test_scenario(&scenario(name)).expect("loads");
        match offline_scenario(&s) {
            Err(e @ OfflineError::NeedsBus { .. }) => {
                let text = e.to_string();
                assert!(text.contains("needs the bus runner: "), "{text}");
                assert!(text.contains(need), "{text}");
            }
            other => panic!("{name}: expected a refusal, got {other:?}"),
        }
    }
}

#[test]
fn run_offline_exit_codes_and_reports() {
    let dir = tempfile::tempdir().expect("temp dir");
    let junit = dir.path().join("report.xml");
    let json = dir.path().join("report.json");
    let builtin: Vec<PathBuf> = [
        "paper-slow-ramp.toml",
        "paper-step-4500.toml",
        "safe-step-4500.toml",
    ]
    .iter()
    .map(|n| scenario(n))
    .collect();
    let code = run_offline(&builtin, Some(&junit), Some(&json), Some(dir.path()));
    assert_eq!(code, BatchOutcome::Passed);
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).expect("json written")).unwrap();
    assert_eq!(doc["passed"], true);
    assert_eq!(doc["scenarios"].as_array().unwrap().len(), 3);
    let xml = std::fs::read_to_string(&junit).expect("junit written");
    assert_eq!(xml.matches("<testsuite ").count(), 3);
    assert_eq!(xml.matches("<testcase ").count(), 5 + 2 + 4);
    for n in ["paper-slow-ramp", "paper-step-4500", "safe-step-4500"] {
        for f in ["plot.png", "trace.csv"] {
            let p = dir.path().join(n).join(f);
            assert!(
                std::fs::metadata(&p).map(|m| m.len() > 0).unwrap_or(false),
                "{}",
                p.display()
            );
        }
    }

    // A scenario needing the bus in the batch: nothing runs, exit 2, no report written.
    let junit2 = dir.path().join("report2.xml");
    let mut mixed = builtin.clone();
    mixed.push(scenario("dead-brake-ecu.toml"));
    assert_eq!(
        run_offline(&mixed, Some(&junit2), None, None),
        BatchOutcome::Refused
    );
    assert!(!junit2.exists());
}

fn run_virtual(name: &str) -> ScenarioResult {
    let s = load_test_scenario(&scenario(name)).expect("shipped scenario loads");
    let record = hillsim::testing::record_virtual(&s, |_| {}).unwrap_or_else(|e| panic!("{e}"));
    let r = evaluate(&s, &record, 0.0);
    eprint!("{}", hillsim::report::scenario_text(&r));
    r
}

#[test]
fn fault_scenarios_give_their_verdicts_in_virtual_time() {
    let r = run_virtual("dead-brake-ecu.toml");
    assert!(r.passed, "{r:#?}");
    let t = verdict(&r, "expect_input_timeout").measured.unwrap();
    assert!((2.0..2.1).contains(&t), "brake timeout raised at {t} s");
    assert!(r.faults_fired[0].count > 0 && r.faults_fired[0].first_s >= Some(2.0));

    let r = run_virtual("engine-torque-drop-20pct.toml");
    assert!(r.passed, "{r:#?}");
    let dropped = r.faults_fired[0].count as f64;
    // 14 s of EngineTorque every 10 ms: 1,400 frames, a fifth of them dropped.
    assert!(
        (200.0..360.0).contains(&dropped),
        "{dropped} frames dropped"
    );

    let r = run_virtual("frozen-brake-pressure.toml");
    assert!(r.passed, "{r:#?}");
    let caught = verdict(&r, "stuck_brake_caught");
    assert!(
        caught.expect_failure && caught.measured.is_none(),
        "{caught:?}"
    );

    // The built-in-law scenarios give the offline verdicts over the virtual bus too.
    for name in [
        "paper-slow-ramp.toml",
        "paper-step-4500.toml",
        "safe-step-4500.toml",
    ] {
        let r = run_virtual(name);
        assert!(r.passed, "{name}: {r:#?}");
        assert_eq!(r.runner, "virtual");
    }
}

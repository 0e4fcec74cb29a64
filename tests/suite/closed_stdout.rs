//! A closed standard output (`hillsim ... | head -1`) ends console output quietly: no panic,
//! the exit code the run earns, and every file the user asked for is written.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Runs hillsim with its standard output a pipe whose reading end is closed before it writes.
fn with_closed_stdout(args: &[&str]) -> (Option<i32>, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_hillsim"))
        .args(args)
        .current_dir(root())
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let out = child.wait_with_output().unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).to_string(),
    )
}

fn assert_quiet(what: &str, code: Option<i32>, stderr: &str, want: i32) {
    assert!(!stderr.contains("panicked"), "{what}: {stderr}");
    assert_eq!(code, Some(want), "{what}: {stderr}");
}

#[test]
fn test_writes_its_reports_when_stdout_is_closed() {
    let dir = tempfile::tempdir().unwrap();
    let (junit, json) = (dir.path().join("j.xml"), dir.path().join("j.json"));
    let (code, err) = with_closed_stdout(&[
        "test",
        "scenarios/hsa/paper-slow-ramp.toml",
        "--junit",
        junit.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
        "--out",
        dir.path().to_str().unwrap(),
    ]);
    assert_quiet("test", code, &err, 0);
    for f in [&junit, &json] {
        assert!(
            std::fs::metadata(f).unwrap().len() > 100,
            "{} not written",
            f.display()
        );
    }
    assert!(dir.path().join("paper-slow-ramp/trace.csv").exists());
}

#[test]
fn sim_demo_and_dbc_end_quietly_when_stdout_is_closed() {
    let dir = tempfile::tempdir().unwrap();
    let sim_out = dir.path().join("sim");
    let (code, err) = with_closed_stdout(&[
        "sim",
        "scenarios/paper-fig4a.toml",
        "--out",
        sim_out.to_str().unwrap(),
    ]);
    assert_quiet("sim", code, &err, 0);
    for f in ["trace.csv", "summary.json", "plot.png"] {
        assert!(sim_out.join(f).exists(), "sim: {f} not written");
    }
    let demo_out = dir.path().join("demo");
    let (code, err) = with_closed_stdout(&[
        "demo",
        "--fast",
        "--duration",
        "2",
        "--out",
        demo_out.to_str().unwrap(),
    ]);
    assert_quiet("demo --fast", code, &err, 0);
    for f in ["trace.csv", "summary.json", "plot.png", "demo.log"] {
        assert!(
            Path::new(&demo_out.join(f)).exists(),
            "demo: {f} not written"
        );
    }
    let (code, err) = with_closed_stdout(&[
        "dbc",
        "encode",
        "dbc/hillsim.dbc",
        "BrakePressure",
        "RearBrakePressure=3.5",
    ]);
    assert_quiet("dbc encode", code, &err, 0);
    let (code, err) = with_closed_stdout(&[
        "dbc",
        "check",
        "dbc/hillsim.dbc",
        "--binding",
        "dbc/hillsim-binding.toml",
    ]);
    assert_quiet("dbc check --binding", code, &err, 0);
}

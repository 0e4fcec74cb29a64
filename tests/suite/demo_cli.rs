//! `hillsim demo --fast` end to end: phases printed as they happen, the summary, and the four
//! files, with a candump log that the codec decodes frame by frame.

use std::process::Command;

use hillsim::bus::Frame;
use hillsim::codec::builtin_database;

#[test]
fn fast_demo_runs_the_closed_loop_over_frames_and_writes_its_files() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("demo");
    let run = Command::new(env!("CARGO_BIN_EXE_hillsim"))
        .args(["demo", "--fast", "--out", out.to_str().unwrap()])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&run.stdout);
    assert!(
        run.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&run.stderr)
    );
    for phase in ["STATIONARY", "ELASTIC", "ROLLING"] {
        assert!(stdout.contains(phase), "{phase} not printed:\n{stdout}");
    }
    assert!(!stdout.contains("ROLLBACK"), "{stdout}");
    for f in ["trace.csv", "summary.json", "plot.png", "demo.log"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let db = builtin_database();
    let log = std::fs::read_to_string(out.join("demo.log")).unwrap();
    assert!(log.ends_with('\n'));
    let mut per_id = std::collections::BTreeMap::new();
    for line in log.lines() {
        let mut parts = line.split(' ');
        let (ts, iface, frame) = (
            parts.next().unwrap(),
            parts.next().unwrap(),
            parts.next().unwrap(),
        );
        assert!(
            ts.starts_with('(') && ts.ends_with(')') && iface == "vbus0",
            "{line}"
        );
        let frame: Frame = frame.parse().unwrap();
        let msg = db
            .message_by_id(frame.id())
            .expect("a message of hillsim.dbc");
        msg.decode(frame.data(), |_, _| ()).expect("decodes");
        *per_id.entry(msg.name.clone()).or_insert(0u32) += 1;
    }
    // 15 s: 10 ms messages 1,500 times each, PlantClock (100 ms) 150 times.
    for (name, n) in [
        ("EngineTorque", 1500),
        ("BrakePressure", 1500),
        ("BodyMotion", 1500),
        ("PlantClock", 150),
    ] {
        assert_eq!(per_id.get(name), Some(&n), "{name}: {per_id:?}");
    }
}

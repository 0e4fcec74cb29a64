//! `hillsim test` end to end in virtual time: the shipped scenarios give their verdicts, the
//! JUnit file parses with one test case per assertion, a failing assertion exits 1, a bad or
//! unrunnable scenario exits 2 before anything runs.

use std::path::{Path, PathBuf};
use std::process::Command;

fn hillsim() -> Command {
    Command::new(env!("CARGO_BIN_EXE_hillsim"))
}

fn shipped() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/hsa");
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    v.sort();
    v
}

#[test]
fn shipped_scenarios_pass_in_virtual_time_with_junit_json_and_plots() {
    let dir = tempfile::tempdir().unwrap();
    let junit = dir.path().join("junit.xml");
    let json = dir.path().join("report.json");
    let out = hillsim()
        .arg("test")
        .args(shipped())
        .args([
            "--virtual",
            "--junit",
            junit.to_str().unwrap(),
            "--json",
            json.to_str().unwrap(),
        ])
        .args(["--out", dir.path().join("out").to_str().unwrap()])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("6 of 6 scenarios passed"), "{stdout}");
    assert!(stdout.contains("measured") && stdout.contains("limit"));
    let xml = std::fs::read_to_string(&junit).unwrap();
    let doc = roxmltree::Document::parse(&xml).unwrap();
    let cases = doc
        .descendants()
        .filter(|n| n.has_tag_name("testcase"))
        .count();
    let suites = doc
        .descendants()
        .filter(|n| n.has_tag_name("testsuite"))
        .count();
    assert_eq!(suites, 6);
    assert!(cases >= 15, "{cases} test cases");
    assert_eq!(
        doc.descendants()
            .filter(|n| n.has_tag_name("failure"))
            .count(),
        0
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert!(report.to_string().contains("dead-brake-ecu"));
    assert!(dir.path().join("out/paper-step-4500/plot.png").is_file());
    assert!(dir.path().join("out/paper-step-4500/trace.csv").is_file());
}

#[test]
fn a_failing_assertion_exits_1_and_a_bad_scenario_exits_2() {
    let dir = tempfile::tempdir().unwrap();
    let src = std::fs::read_to_string(
        shipped()
            .into_iter()
            .find(|p| p.ends_with("paper-step-4500.toml"))
            .unwrap(),
    )
    .unwrap();
    // The same step under the paper's law, now asserting no roll-back: it must fail.
    let failing =
        src.replace(
            "name = \"paper-step-4500\"",
            "name = \"expect-no-rollback\"",
        )
        .replace(
            "vehicle = \"../truck-9500.toml\"",
            &format!(
                "vehicle = {:?}",
                Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/truck-9500.toml")
            ),
        ) + "\n[[assert]]\nkind = \"max_rollback_m\"\nlimit = 0.05\n";
    let f = dir.path().join("failing.toml");
    std::fs::write(&f, failing).unwrap();
    let out = hillsim()
        .args(["test", "--virtual", f.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("FAIL max_rollback_m"));
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "name = \"x\"\nduration_s = -1.0\n").unwrap();
    let out = hillsim()
        .args([
            "test",
            "--virtual",
            bad.to_str().unwrap(),
            f.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("bad.toml:"));
    assert!(
        !String::from_utf8_lossy(&out.stdout).contains("scenarios passed"),
        "nothing ran"
    );
}

#[test]
fn bus_only_scenarios_are_refused_in_virtual_time() {
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scripts/vcan/scenarios/python-ecu-slow-ramp.toml");
    let out = hillsim()
        .args(["test", "--virtual", fixture.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("-i IFACE"));
}

#[test]
fn an_offline_scenario_is_tested_when_it_asserts_and_refused_when_it_does_not() {
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let plain = root.join("scenarios/paper-fig4a.toml");
    let out = hillsim()
        .args(["test", "--offline"])
        .arg(&plain)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains(&*plain.to_string_lossy()) && err.contains("no [[assert]]"),
        "{err}"
    );

    // An offline scenario with an assertion: a torque ramp, a pressure table as the brake.
    let text = r#"name = "ramp-released"
duration_s = 12.0
[torque]
kind = "wheel"
points = [[0.0, 0.0], [10.0, 9000.0]]
[brake]
points = [[0.0, 3.0], [8.0, 3.0], [8.5, 0.0]]
[[assert]]
kind = "max_time_to_move_off_s"
limit = 12.0
"#;
    let asserting = dir.path().join("ramp-released.toml");
    std::fs::write(&asserting, text).unwrap();
    let out = hillsim()
        .args(["test", "--offline"])
        .arg(&asserting)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("PASS max_time_to_move_off_s"), "{stdout}");
    let out = hillsim()
        .args(["test", "--virtual"])
        .arg(&asserting)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("pressure table"), "{err}");
}

/// A test scenario of the safe law holding the truck for `duration_s`, with `extra` added.
fn long_hold(dir: &Path, duration_s: &str, extra: &str) -> PathBuf {
    let path = dir.join(format!("hold-{duration_s}.toml"));
    std::fs::write(
        &path,
        format!(
            "duration_s = {duration_s}\n{extra}[torque]\nkind = \"wheel\"\n\
             points = [[0.0, 0.0], [5.0, 9000.0]]\n[ecu]\nkind = \"builtin\"\nlaw = \"safe\"\n\
             [[assert]]\nkind = \"max_rollback_m\"\nlimit = 0.5\n[[assert]]\n\
             kind = \"max_peak_jerk_mps3\"\nlimit = 1000.0\n"
        ),
    )
    .unwrap();
    path
}

#[test]
fn a_run_of_absurd_length_is_refused_at_load_not_aborted() {
    let dir = tempfile::tempdir().unwrap();
    let path = long_hold(dir.path(), "1e9", "");
    for runner in ["--virtual", "--offline"] {
        let out = hillsim()
            .args(["test", path.to_str().unwrap(), runner])
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{runner}: {stderr}");
        assert!(stderr.contains("limit of 1e8 steps"), "{stderr}");
    }
}

/// Runs `cmd` and returns its exit code and its peak resident memory [kB].
#[allow(clippy::zombie_processes)] // reaped by wait4, which also gives its resource usage
fn peak_rss_kb(cmd: &mut Command) -> (Option<i32>, i64) {
    let child = cmd
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let pid = child.id() as libc::pid_t;
    let mut status = 0;
    // SAFETY: rusage is plain data, all zeros a valid value.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    // SAFETY: `pid` is our child, not waited for yet; both pointers are to live locals.
    let reaped = unsafe { libc::wait4(pid, &mut status, 0, &mut usage) };
    assert_eq!(reaped, pid);
    let code = libc::WIFEXITED(status).then(|| libc::WEXITSTATUS(status));
    (code, usage.ru_maxrss)
}

#[test]
fn memory_does_not_grow_with_the_length_of_an_offline_test() {
    // 1e6 steps, every one a sample: a record of every sample would hold about 250 MB.
    let dir = tempfile::tempdir().unwrap();
    let short = long_hold(dir.path(), "10", "");
    let long = long_hold(dir.path(), "1000", "");
    let (code, short_kb) = peak_rss_kb(hillsim().args(["test", "--offline"]).arg(&short));
    assert_eq!(code, Some(0));
    let (code, long_kb) = peak_rss_kb(hillsim().args(["test", "--offline"]).arg(&long));
    assert_eq!(code, Some(0));
    assert!(
        long_kb < short_kb + 16 * 1024,
        "1000 s peaked at {long_kb} kB, 10 s at {short_kb} kB"
    );
}

#[test]
fn a_blown_up_simulation_fails_its_scenario_with_exit_3_in_every_runner() {
    let dir = tempfile::tempdir().unwrap();
    let path = long_hold(dir.path(), "12", "[vehicle]\nc_t = 1e50\n");
    for runner in ["--virtual", "--offline"] {
        let json = dir.path().join(format!("report{runner}.json"));
        let out = hillsim()
            .args(["test", path.to_str().unwrap(), runner, "--json"])
            .arg(&json)
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert_eq!(out.status.code(), Some(3), "{runner}: {stdout}");
        assert!(
            stdout.contains("FAIL simulation_valid: the simulation itself is not valid"),
            "{stdout}"
        );
        let doc: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        let s = &doc["scenarios"][0];
        assert_eq!(s["passed"], false);
        assert_eq!(s["validity"]["valid"], false, "{s}");
        let last = s["verdicts"].as_array().unwrap().last().unwrap().clone();
        assert_eq!(last["kind"], "simulation_valid", "{last}");
    }
    // The same scenario with the shipped tyre is valid and passes: the check is not always on.
    let fine = long_hold(dir.path(), "12", "");
    let out = hillsim()
        .args(["test", fine.to_str().unwrap(), "--offline"])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
}

/// A test scenario (safe law, torque ramp) with `extra` appended, written into `dir`.
fn write_scenario(dir: &Path, name: &str, extra: &str) -> PathBuf {
    let p = dir.join(format!("{name}.toml"));
    let text = format!(
        "name = \"{name}\"\nduration_s = 2.0\n[torque]\nkind = \"transmission\"\npoints = \
         [[0.0, 0.0], [10.0, 260.0]]\n[ecu]\nkind = \"builtin\"\nlaw = \"safe\"\n{extra}"
    );
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn a_measurement_that_cannot_happen_is_refused_before_anything_runs() {
    let dir = tempfile::tempdir().unwrap();
    let good = write_scenario(
        dir.path(),
        "good",
        "[[assert]]\nkind = \"max_rollback_m\"\nlimit = 0.05\n",
    );
    let no_message = write_scenario(
        dir.path(),
        "no-message",
        "[[assert]]\nkind = \"cycle_time\"\nmessage = \"BodyMotoin\"\ntolerance_pct = 5\n",
    );
    let event = write_scenario(
        dir.path(),
        "event",
        "[[assert]]\nkind = \"cycle_time\"\nmessage = \"PlantCommand\"\ntolerance_pct = 5\n",
    );
    let fault = write_scenario(
        dir.path(),
        "fault",
        "[[fault]]\nkind = \"freeze\"\nmessage = \"BrakePressure\"\nsignal = \"RearBrakePresure\"\n\
         value = 3.0\nfrom_s = 1.0\n\
         [[assert]]\nkind = \"max_rollback_m\"\nlimit = 0.05\n",
    );
    let out = hillsim()
        .arg("test")
        .args([&good, &no_message, &event, &fault])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    eprintln!("{stderr}");
    assert_eq!(out.status.code(), Some(2), "{stdout}\n{stderr}");
    assert!(stdout.is_empty(), "nothing may run: {stdout}");
    for (file, words) in [
        (&no_message, "no-message.toml:10: assertion `cycle_time[BodyMotoin]`: the DBC has no message BodyMotoin; its periodic messages: "),
        (&event, "event.toml:10: assertion `cycle_time[PlantCommand]`: PlantCommand has no cycle time in the DBC"),
        (&fault, "fault.toml: fault 0: the DBC has no signal BrakePressure.RearBrakePresure"),
    ] {
        assert!(stderr.contains(words), "{} not refused with `{words}`:\n{stderr}", file.display());
    }
    assert!(
        stderr.contains("BodyMotion"),
        "the refusal lists the messages: {stderr}"
    );
}

#[test]
fn an_ecu_that_starts_late_is_reported_with_its_wait() {
    let dir = tempfile::tempdir().unwrap();
    // The first BrakePressure frame passes at 0.7 s: the plant stands at t = 0 until then.
    let late = write_scenario(
        dir.path(),
        "late",
        "[[fault]]\nkind = \"silence\"\nmessage = \"BrakePressure\"\nfrom_s = 0.0\nto_s = 0.7\n\
         [[assert]]\nkind = \"no_input_timeout\"\ninput = \"brake\"\n\
         [[assert]]\nkind = \"expect_input_timeout\"\ninput = \"brake\"\n",
    );
    let out = hillsim().arg("test").arg(&late).output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    eprintln!("{stdout}");
    assert_eq!(out.status.code(), Some(1), "{stdout}");
    assert!(!stdout.contains("up for 0.000 s"), "{stdout}");
    // 0.7 s of waiting; the flag is up once three BrakePressure cycles (30 ms) have passed.
    assert!(
        stdout.contains(
            "FAIL no_input_timeout: BrakePressure input timeout up for 0.669 s before the \
             plant's first step (it stood at t = 0 for 0.700 s waiting for the first \
             BrakePressure frame: the ECU under test started late)"
        ),
        "{stdout}"
    );
    assert!(
        stdout.contains("PASS expect_input_timeout: BrakePressure input timeout raised before"),
        "{stdout}"
    );
}

/// The `WARNING` lines of a command's output; each must say, on its own line, what the flag
/// means for the result.
fn warnings(stdout: &str) -> Vec<&str> {
    stdout
        .lines()
        .map(str::trim)
        .filter(|l| l.starts_with("WARNING"))
        .collect()
}

#[test]
fn every_warning_says_what_it_means_for_the_result() {
    let dir = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    // paper-fig4a raises P8 and P9 (the digest of `hillsim sim`).
    let out = hillsim()
        .args([
            "sim",
            root.join("scenarios/paper-fig4a.toml").to_str().unwrap(),
        ])
        .args(["--out", dir.path().join("sim").to_str().unwrap()])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}");
    let sim = warnings(&stdout);
    assert_eq!(sim.len(), 2, "{stdout}");
    assert!(
        sim.contains(
            &"WARNING: drive-wheel adhesion exceeded (P9) from t = 1.748 s: the front wheels \
              would spin, which the model cannot show: the motion from then on is not physical"
        ),
        "{stdout}"
    );
    assert!(
        sim.iter().any(|l| l
            .starts_with("WARNING: eq. 33 outside its validity (P8) from t = 1.129 s: ")
            && l.contains("extrapolated")),
        "{stdout}"
    );
    // paper-step-4500 raises P8 while the ramp carries M_k to 9,000 N m (`hillsim test`).
    let out = hillsim()
        .arg("test")
        .arg(root.join("scenarios/hsa/paper-step-4500.toml"))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(out.status.code(), Some(0), "{stdout}");
    let test = warnings(&stdout);
    assert_eq!(test.len(), 1, "{stdout}");
    assert!(
        test[0].starts_with("WARNING: eq. 33 outside its validity (P8) from t = 5.8")
            && test[0].contains(": M_k is beyond the range of the drive tyres' creep law"),
        "{stdout}"
    );
}

#[test]
fn an_output_folder_that_cannot_be_made_is_named_as_such() {
    let dir = tempfile::tempdir().unwrap();
    let s = write_scenario(
        dir.path(),
        "blocked",
        "[[assert]]\nkind = \"max_rollback_m\"\nlimit = 0.05\n",
    );
    // A file where the scenario's output folder should go.
    let out_dir = dir.path().join("out");
    std::fs::create_dir(&out_dir).unwrap();
    std::fs::write(out_dir.join("blocked"), "").unwrap();
    let out = hillsim()
        .arg("test")
        .arg(&s)
        .args(["--out", out_dir.to_str().unwrap()])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    let folder = out_dir.join("blocked");
    assert!(
        stderr.contains(&format!(
            "error: cannot create output folder {}: File exists (os error 17)",
            folder.display()
        )),
        "{stderr}"
    );
    assert!(!stderr.contains("trace.csv"), "{stderr}");
}

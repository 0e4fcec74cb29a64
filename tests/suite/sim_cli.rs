//! `hillsim sim` end to end: the shipped scenarios run, write their files and move the truck
//! off; bad scenarios are refused with file, line and exit code 2.

use std::path::Path;
use std::process::Command;

use hillsim::config::load_scenario;
use hillsim::report::plot::{MK_COLOUR, V_COLOUR, X_COLOUR};
use hillsim::sim::run_scenario;

use crate::plot_support::Picture;

fn hillsim() -> Command {
    Command::new(env!("CARGO_BIN_EXE_hillsim"))
}

fn scenario(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(name)
}

#[test]
fn paper_scenarios_move_off_with_a_balanced_ledger() {
    for name in [
        "paper-fig4a.toml",
        "paper-fig4b.toml",
        "wheel-torque-ramp.toml",
    ] {
        let s = load_scenario(&scenario(name)).unwrap();
        let mut rows = 0;
        let r = run_scenario(&s, |_| rows += 1).unwrap();
        let sum = &r.summary;
        assert!(!r.stalled, "{name}: stalled");
        assert!(sum.time_to_move_off_s.is_some(), "{name}: never moved off");
        assert!(sum.break_away.is_some() && sum.x_reached_e_s.is_some());
        assert_eq!(sum.largest_rollback_m, 0.0, "{name}");
        assert!(sum.energy.residual_rel < 1e-3, "{name}: {:?}", sum.energy);
        assert!(sum.energy.losses().iter().all(|(_, v)| *v >= 0.0));
        assert_eq!(rows as u64, s.step_count() / s.output_every_steps() + 1);
    }
}

#[test]
fn fuel_supply_40_percent_climbs_faster_than_15_percent() {
    let end = |name| {
        let s = load_scenario(&scenario(name)).unwrap();
        run_scenario(&s, |_| ()).unwrap().summary.final_state.v_mps
    };
    assert!(end("paper-fig4b.toml") > end("paper-fig4a.toml") * 1.2);
}

#[test]
fn sim_writes_trace_summary_and_plot() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fig4a");
    let status = hillsim()
        .args([
            "sim",
            scenario("paper-fig4a.toml").to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let stdout = String::from_utf8_lossy(&status.stdout);
    assert!(
        stdout.contains("ROLLING") && stdout.contains("break-away"),
        "{stdout}"
    );
    let trace = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    let header = trace.lines().next().unwrap();
    for col in [
        "t_s",
        "x_m",
        "v_mps",
        "a_mps2",
        "Mk_Nm",
        "Mfw_Nm",
        "Fh_N",
        "Mtb_Nm",
        "omega_front_radps",
        "omega_rear_radps",
        "rear_mode",
        "phase",
        "Rzw_N",
        "Rzh_N",
        "fkw",
    ] {
        assert!(
            header.split(',').any(|c| c == col),
            "column {col} missing: {header}"
        );
    }
    assert_eq!(trace.lines().count(), 1 + 1 + 1200);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert!(summary["break_away"]["m_k_nm"].as_f64().unwrap() > 180.0);
    assert!(summary["energy"]["residual_rel"].as_f64().unwrap() < 1e-3);
    assert!(summary["events"].as_array().unwrap().len() >= 3);
    // The plot has the run's curves (the old check read only the PNG signature).
    let p = Picture::read(&out.join("plot.png"));
    for (name, colour) in [("M_k", MK_COLOUR), ("v", V_COLOUR), ("x", X_COLOUR)] {
        let n = p.count(colour);
        assert!(n >= 300, "curve {name}: only {n} pixels of its colour");
    }
}

#[test]
fn a_bad_scenario_is_refused_with_file_line_and_exit_code_2() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, "duration_s = 5.0\n[torque]\nkind = \"wheel\"\npoints = [[0, 0], [1, 2]]\n[brake]\nlaw = \"papper\"\n").unwrap();
    let out = hillsim()
        .args(["sim", bad.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("bad.toml:6:"), "{err}");
    let missing = hillsim()
        .args(["sim", "no/such/file.toml"])
        .output()
        .unwrap();
    assert_eq!(missing.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&missing.stderr).contains("no/such/file.toml"));
}

#[test]
fn a_test_scenario_with_a_builtin_ecu_runs_and_one_needing_a_bus_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = hillsim()
        .args(["sim", "scenarios/hsa/safe-step-4500.toml", "--out"])
        .arg(dir.path())
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in ["trace.csv", "summary.json", "plot.png"] {
        assert!(dir.path().join(f).is_file(), "{f} missing");
    }

    for (file, reason) in [
        ("dead-brake-ecu.toml", "faults (1 [[fault]] entry)"),
        ("frozen-brake-pressure.toml", "faults (1 [[fault]] entry)"),
    ] {
        let path = format!("scenarios/hsa/{file}");
        let out = hillsim()
            .args(["sim", &path, "--out"])
            .arg(dir.path().join("refused"))
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{file}: {err}");
        assert!(err.contains(&path) && err.contains(reason), "{file}: {err}");
        assert!(!dir.path().join("refused").exists(), "nothing is written");
    }
}

#[test]
fn summary_and_verdicts_measure_rollback_and_move_off_alike() {
    // The paper's law on a torque step rolls back (P10): both figures are non-trivial.
    let s = hillsim::config::load_scenario(&scenario("hsa/paper-step-4500.toml")).unwrap();
    let every_step = hillsim::config::Scenario {
        output_every_s: s.dt_s,
        ..s.clone()
    };
    let mut samples = Vec::new();
    let r = run_scenario(&every_step, |x| samples.push(*x)).unwrap();
    let (rollback, at) = hillsim::sim::largest_rollback(&samples);
    assert!(rollback > 1.0 && at.is_some(), "{rollback}");
    assert_eq!(r.summary.largest_rollback_m, rollback);
    assert_eq!(
        r.summary.time_to_move_off_s,
        hillsim::sim::time_to_move_off(&samples)
    );
}

#[test]
fn a_scenario_name_never_leads_outside_the_default_output_folder() {
    let work = tempfile::tempdir().unwrap();
    let inside = work.path().join("inside");
    std::fs::create_dir(&inside).unwrap();
    let text = std::fs::read_to_string(scenario("wheel-torque-ramp.toml")).unwrap();
    let vehicle = scenario("truck-9500.toml");
    for (i, name) in ["../../escaped", "/tmp/hillsim-absolute-escape", ".."]
        .iter()
        .enumerate()
    {
        let body: String = text
            .lines()
            .filter(|l| !l.starts_with("name") && !l.starts_with("vehicle ="))
            .collect::<Vec<_>>()
            .join("\n");
        let file = inside.join(format!("s{i}.toml"));
        std::fs::write(
            &file,
            format!(
                "name = {name:?}\nvehicle = {:?}\n{body}\n",
                vehicle.to_str().unwrap()
            ),
        )
        .unwrap();
        let out = hillsim()
            .arg("sim")
            .arg(&file)
            .current_dir(&inside)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let written: Vec<_> = std::fs::read_dir(inside.join("out"))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
            .collect();
        assert!(
            written
                .iter()
                .any(|d| inside.join("out").join(d).join("trace.csv").exists()),
            "{name}: nothing under out/: {written:?}"
        );
    }
    // Nothing outside `inside/out`: not beside it, not two levels up, not at the absolute path.
    let beside: Vec<_> = std::fs::read_dir(work.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(beside, ["inside"], "written beside the working folder");
    let here: Vec<_> = std::fs::read_dir(&inside)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .filter(|n| !n.ends_with(".toml"))
        .collect();
    assert_eq!(here, ["out"]);
    assert!(!Path::new("/tmp/hillsim-absolute-escape").exists());
}

/// A copy of the shipped safe-law test scenario with the rear tyre stiffness `c_t`.
fn stiff_tyre_scenario(dir: &Path, c_t: &str) -> std::path::PathBuf {
    let text = std::fs::read_to_string(scenario("hsa/safe-step-4500.toml")).unwrap();
    let text = text.replace(
        "vehicle = \"../truck-9500.toml\"",
        &format!("[vehicle]\nc_t = {c_t}"),
    );
    assert!(
        text.contains("c_t = "),
        "the scenario names its vehicle file"
    );
    let path = dir.join(format!("ct-{c_t}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn a_blown_up_simulation_exits_3_and_says_so_in_console_and_summary() {
    let dir = tempfile::tempdir().unwrap();
    // c_t = 1e50: the state stays finite but the ledger is off by ~1e71; c_t = 1e300: NaN.
    for (c_t, non_finite) in [("1e50", false), ("1e300", true)] {
        let path = stiff_tyre_scenario(dir.path(), c_t);
        let out_dir = dir.path().join(format!("out-{c_t}"));
        let out = hillsim()
            .args([
                "sim",
                path.to_str().unwrap(),
                "--out",
                out_dir.to_str().unwrap(),
            ])
            .output()
            .unwrap();
        let stdout = String::from_utf8_lossy(&out.stdout);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(
            out.status.code(),
            Some(3),
            "c_t = {c_t}:\n{stdout}\n{stderr}"
        );
        assert!(
            stdout.contains("INVALID: the simulation itself is not valid"),
            "{stdout}"
        );
        assert!(
            stderr.contains("the simulation itself is not valid"),
            "{stderr}"
        );
        assert!(stderr.contains("energy ledger is off"), "{stderr}");
        assert_eq!(
            stderr.contains("is not a finite number"),
            non_finite,
            "{stderr}"
        );
        let doc: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out_dir.join("summary.json")).unwrap())
                .unwrap();
        let v = &doc["validity"];
        assert_eq!(v["valid"], false, "{v}");
        assert_eq!(v["energy_residual_limit"], 1e-3);
        assert_eq!(v["non_finite_output"].is_string(), non_finite, "{v}");
        // The files are still written: the trace is what shows where it went wrong.
        assert!(out_dir.join("trace.csv").exists() && out_dir.join("plot.png").exists());
    }
}

#[test]
fn every_shipped_run_writes_a_valid_validity() {
    for name in [
        "paper-fig4a.toml",
        "paper-fig4b.toml",
        "wheel-torque-ramp.toml",
    ] {
        let s = load_scenario(&scenario(name)).unwrap();
        let r = run_scenario(&s, |_| {}).unwrap();
        let v = &r.summary.validity;
        assert!(v.valid && v.problem().is_none(), "{name}: {v:?}");
        assert!(v.energy_residual_rel <= hillsim::sim::ENERGY_RESIDUAL_LIMIT);
    }
}

//! Scenario files: the shipped scenarios load with the values they state, and every class of
//! bad input is refused at the right `file:line:col` with a message naming the key.

use crate::config_support;

use config_support::{assert_missing_file_refused, assert_refused_at, repo_file, write};
use hillsim::config::{
    load_scenario, BrakeInput, DriveInput, EcuSpec, LawKind, LocatedError, Scenario, TorqueKind,
};
use hillsim::plant::VehicleParams;

/// A temporary folder holding the shipped vehicle file, for scenarios that name it.
fn folder() -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("temporary folder");
    std::fs::copy(
        repo_file("scenarios/truck-9500.toml"),
        dir.path().join("truck-9500.toml"),
    )
    .expect("copy the shipped vehicle file");
    dir
}

fn load(text: &str) -> Result<Scenario, LocatedError> {
    let dir = folder();
    let path = write(&dir, "case.toml", text);
    load_scenario(&path)
}

/// Expects `text` refused at `needle` (in the scenario file) with all of `words` in the
/// message, shown as `path:line:col: message`, exit code 2.
fn refused_at(text: &str, needle: &str, words: &[&str]) {
    let dir = folder();
    let path = write(&dir, "case.toml", text);
    let err = load_scenario(&path).expect_err("the scenario must be refused");
    assert_refused_at(&err, &path, text, needle, words);
}

/// Expects a scenario naming the vehicle file `vehicle_text` refused at `needle` in that
/// vehicle file, with all of `words` in the message.
fn refused_in_vehicle_file(vehicle_text: &str, needle: &str, words: &[&str]) {
    let dir = folder();
    let vehicle_path = write(&dir, "bad-truck.toml", vehicle_text);
    let text = case(&[HEAD, "vehicle = \"bad-truck.toml\"\n", WHEEL, PAPER]);
    let path = write(&dir, "case.toml", &text);
    let err = load_scenario(&path).expect_err("the scenario must be refused");
    assert_refused_at(&err, &vehicle_path, vehicle_text, needle, words);
}

/// A valid scenario body to which each case adds or changes one thing.
const HEAD: &str = "duration_s = 5.0\n";
const WHEEL: &str = "[torque]\nkind = \"wheel\"\npoints = [[0.0, 0.0], [2.0, 9000.0]]\n";
const PAPER: &str = "[brake]\nlaw = \"paper\"\n";

fn case(parts: &[&str]) -> String {
    parts.concat()
}

// ---- the shipped scenarios ----

#[test]
fn paper_fig4a_loads_as_stated() {
    let s = load_scenario(&repo_file("scenarios/paper-fig4a.toml")).unwrap();
    assert_eq!(s.name, "paper-fig4a");
    assert!(!s.description.is_empty());
    assert!((10.0..=15.0).contains(&s.duration_s));
    assert_eq!(s.dt_s, 0.001);
    assert_eq!(s.output_every_s, 0.01);
    assert_eq!(s.output_every_steps(), 10);
    assert_eq!(s.vehicle, VehicleParams::default());
    assert_eq!(s.vehicle_file, Some(repo_file("scenarios/truck-9500.toml")));
    assert_eq!(s.drive, DriveInput::Fuel { supply: 0.15 });
    assert_eq!(
        s.brake,
        BrakeInput::Ecu(EcuSpec::Builtin {
            law: LawKind::Paper,
            hold_factor: 1.2
        })
    );
}

#[test]
fn paper_fig4b_loads_as_stated() {
    let s = load_scenario(&repo_file("scenarios/paper-fig4b.toml")).unwrap();
    assert_eq!(s.name, "paper-fig4b");
    assert!((10.0..=15.0).contains(&s.duration_s));
    assert_eq!(s.vehicle, VehicleParams::default());
    assert_eq!(s.drive, DriveInput::Fuel { supply: 0.40 });
    assert_eq!(
        s.brake,
        BrakeInput::Ecu(EcuSpec::Builtin {
            law: LawKind::Paper,
            hold_factor: 1.2
        })
    );
}

#[test]
fn the_wheel_torque_ramp_loads_as_stated() {
    let s = load_scenario(&repo_file("scenarios/wheel-torque-ramp.toml")).unwrap();
    assert_eq!(s.duration_s, 15.0);
    assert_eq!(s.step_count(), 15_000);
    assert_eq!(s.vehicle, VehicleParams::default());
    assert_eq!(s.vehicle_file, None);
    let DriveInput::Torque { kind, table } = &s.drive else {
        panic!("expected a torque table")
    };
    assert_eq!(*kind, TorqueKind::Wheel);
    assert_eq!(table.eval(0.0), 0.0);
    assert_eq!(table.eval(5.0), 4500.0);
    assert_eq!(table.eval(10.0), 9000.0);
    assert_eq!(table.eval(14.0), 9000.0);
    assert_eq!(
        s.brake,
        BrakeInput::Ecu(EcuSpec::Builtin {
            law: LawKind::Paper,
            hold_factor: 1.2
        })
    );
}

// ---- defaults and accepted forms ----

#[test]
fn defaults_apply_and_the_name_is_the_file_stem() {
    let s = load(&case(&[HEAD, WHEEL, PAPER])).unwrap();
    assert_eq!(s.name, "case");
    assert_eq!(s.description, "");
    assert_eq!((s.dt_s, s.output_every_s), (0.001, 0.01));
    assert_eq!(s.step_count(), 5000);
    assert_eq!(s.vehicle, VehicleParams::default());
}

#[test]
fn a_vehicle_table_overrides_single_parameters_of_its_file() {
    let text = case(&[
        HEAD,
        "[vehicle]\nfile = \"truck-9500.toml\"\nalpha_deg = 12\nk_i = 1.0\n",
        WHEEL,
        PAPER,
    ]);
    let s = load(&text).unwrap();
    let expected = VehicleParams {
        alpha_deg: 12.0,
        k_i: 1.0,
        ..VehicleParams::default()
    };
    assert_eq!(s.vehicle, expected);
    assert!(s.vehicle_file.unwrap().ends_with("truck-9500.toml"));
}

#[test]
fn overrides_apply_over_the_vehicle_file_not_the_default() {
    let dir = folder();
    write(&dir, "steep.toml", "alpha_deg = 15.0\nphi = 0.6\n");
    let text = case(&[
        HEAD,
        "[vehicle]\nfile = \"steep.toml\"\nphi = 0.7\n",
        WHEEL,
        PAPER,
    ]);
    let path = write(&dir, "case.toml", &text);
    let s = load_scenario(&path).unwrap();
    assert_eq!(s.vehicle.alpha_deg, 15.0);
    assert_eq!(s.vehicle.phi, 0.7);
}

#[test]
fn dotted_and_inline_tables_work_too() {
    let text =
        "duration_s = 2\nvehicle.alpha_deg = 8\nbrake = { law = \"safe\", hold_factor = 1.5 }\n\
                [torque]\nkind = \"transmission\"\npoints = [[0, 100]]\n";
    let s = load(text).unwrap();
    assert_eq!(s.vehicle.alpha_deg, 8.0);
    assert_eq!(
        s.brake,
        BrakeInput::Ecu(EcuSpec::Builtin {
            law: LawKind::Safe,
            hold_factor: 1.5
        })
    );
    let DriveInput::Torque { kind, table } = &s.drive else {
        panic!("expected a torque table")
    };
    assert_eq!(*kind, TorqueKind::Transmission);
    assert_eq!(table.eval(1.0), 100.0);
}

#[test]
fn a_brake_pressure_table_is_read() {
    let text = case(&[
        HEAD,
        WHEEL,
        "[brake]\npoints = [[0.0, 3.0], [1.0, 3.0], [1.5, 0.0]]\n",
    ]);
    let s = load(&text).unwrap();
    let BrakeInput::Pressure(table) = &s.brake else {
        panic!("expected a pressure table")
    };
    assert_eq!(table.points(), &[(0.0, 3.0), (1.0, 3.0), (1.5, 0.0)]);
    assert_eq!(table.eval(1.25), 1.5);
}

#[test]
fn an_output_interval_of_whole_steps_is_accepted() {
    let text = case(&[
        "duration_s = 1.0\ndt_s = 0.0001\noutput_every_s = 0.005\n",
        WHEEL,
        PAPER,
    ]);
    let s = load(&text).unwrap();
    assert_eq!(s.output_every_steps(), 50);
    assert_eq!(s.step_count(), 10_000);
}

// ---- refusals: unknown keys ----

#[test]
fn an_unknown_top_level_key_is_refused() {
    // (`seed` was the example here until test scenarios shared the format: it is known now.)
    let text = case(&[HEAD, "gradient = 4\n", WHEEL, PAPER]);
    refused_at(
        &text,
        "gradient",
        &["`gradient`", "not a known key", "duration_s"],
    );
}

#[test]
fn a_misspelt_key_is_refused_as_unknown_with_a_suggestion_not_as_missing() {
    let text = case(&["durration_s = 5.0\n", WHEEL, PAPER]);
    refused_at(
        &text,
        "durration_s",
        &["`durration_s`", "did you mean `duration_s`?"],
    );
}

#[test]
fn an_unknown_key_in_torque_is_refused() {
    let text = case(&[HEAD, WHEEL, "unit = \"Nm\"\n", PAPER]);
    refused_at(
        &text,
        "unit",
        &["`torque.unit`", "not a known key of [torque]"],
    );
}

#[test]
fn an_unknown_key_in_brake_is_refused() {
    let text = case(&[HEAD, WHEEL, PAPER, "lag_s = 0.1\n"]);
    refused_at(
        &text,
        "lag_s",
        &["`brake.lag_s`", "not a known key of [brake]"],
    );
}

#[test]
fn an_unknown_key_in_fuel_is_refused() {
    let text = case(&[HEAD, "[fuel]\nsupply = 0.2\nrpm = 900\n", PAPER]);
    refused_at(&text, "rpm", &["`fuel.rpm`", "not a known key of [fuel]"]);
}

#[test]
fn an_unknown_vehicle_parameter_is_refused_in_the_scenario() {
    let text = case(&[
        HEAD,
        "[vehicle]\nfile = \"truck-9500.toml\"\nslope = 12\n",
        WHEEL,
        PAPER,
    ]);
    refused_at(
        &text,
        "slope",
        &["`vehicle.slope`", "not a vehicle parameter", "alpha_deg"],
    );
}

// ---- refusals: types ----

#[test]
fn a_string_duration_is_refused_at_the_value() {
    let text = case(&["duration_s = \"5\"\n", WHEEL, PAPER]);
    refused_at(
        &text,
        "\"5\"",
        &["`duration_s`", "must be a number", "string"],
    );
}

#[test]
fn a_vehicle_of_the_wrong_type_is_refused() {
    let text = case(&[HEAD, "vehicle = 5\n", WHEEL, PAPER]);
    refused_at(
        &text,
        "5\n[torque]",
        &["`vehicle`", "vehicle file name", "[vehicle] table"],
    );
}

#[test]
fn an_override_of_the_wrong_type_is_refused() {
    let text = case(&[HEAD, "[vehicle]\nclutch_locked = \"yes\"\n", WHEEL, PAPER]);
    refused_at(
        &text,
        "\"yes\"",
        &["`vehicle.clutch_locked`", "true or false"],
    );
}

#[test]
fn torque_points_that_are_not_pairs_are_refused() {
    let text = case(&[
        HEAD,
        "[torque]\nkind = \"wheel\"\npoints = [[0.0, 0.0], [1.0, 2.0, 3.0]]\n",
        PAPER,
    ]);
    refused_at(
        &text,
        "[1.0, 2.0, 3.0]",
        &["`torque.points` point 1", "pair", "3 items"],
    );
}

#[test]
fn a_point_holding_a_string_is_refused_at_the_element() {
    let text = case(&[
        HEAD,
        "[torque]\nkind = \"wheel\"\npoints = [[0.0, \"100\"]]\n",
        PAPER,
    ]);
    refused_at(
        &text,
        "\"100\"",
        &["`torque.points` point 0", "numbers", "string"],
    );
}

#[test]
fn points_that_are_not_a_list_are_refused() {
    let text = case(&[HEAD, "[torque]\nkind = \"wheel\"\npoints = 9000\n", PAPER]);
    refused_at(
        &text,
        "9000",
        &["`torque.points`", "list of [time, value] pairs"],
    );
}

// ---- refusals: values ----

#[test]
fn a_missing_duration_is_refused_at_the_top_of_the_file() {
    let text = case(&["dt_s = 0.001\n", WHEEL, PAPER]);
    refused_at(&text, "dt_s", &["duration_s", "required"]);
}

#[test]
fn a_non_positive_duration_is_refused() {
    let text = case(&["duration_s = 0\n", WHEEL, PAPER]);
    refused_at(&text, "0\n", &["`duration_s`", "greater than 0"]);
}

#[test]
fn an_infinite_step_is_refused() {
    let text = case(&[HEAD, "dt_s = inf\n", WHEEL, PAPER]);
    refused_at(&text, "inf", &["`dt_s`", "finite"]);
}

#[test]
fn a_step_longer_than_the_run_is_refused() {
    let text = case(&[HEAD, "dt_s = 6.0\n", WHEEL, PAPER]);
    refused_at(&text, "6.0", &["`dt_s`", "must not exceed duration_s"]);
}

#[test]
fn an_output_interval_below_the_step_is_refused() {
    let text = case(&[HEAD, "dt_s = 0.002\noutput_every_s = 0.001\n", WHEEL, PAPER]);
    refused_at(&text, "0.001", &["`output_every_s`", "at least dt_s"]);
}

#[test]
fn an_output_interval_of_a_fractional_step_count_is_refused() {
    let text = case(&[HEAD, "output_every_s = 0.0015\n", WHEEL, PAPER]);
    refused_at(
        &text,
        "0.0015",
        &[
            "`output_every_s`",
            "whole number of steps",
            "0.001",
            "0.002",
        ],
    );
}

#[test]
fn a_step_not_dividing_the_default_output_interval_is_refused() {
    let text = case(&[HEAD, "dt_s = 0.003\n", WHEEL, PAPER]);
    refused_at(
        &text,
        "0.003",
        &["`dt_s`", "default output_every_s", "write output_every_s"],
    );
}

#[test]
fn an_empty_name_is_refused() {
    let text = case(&["name = \" \"\n", HEAD, WHEEL, PAPER]);
    refused_at(&text, "\" \"", &["`name`", "empty"]);
}

#[test]
fn torque_and_fuel_together_are_refused_at_the_second() {
    let text = case(&[HEAD, WHEEL, "[fuel]\nsupply = 0.2\n", PAPER]);
    refused_at(&text, "fuel]", &["`fuel`", "exactly one"]);
}

#[test]
fn neither_torque_nor_fuel_is_refused() {
    let text = case(&[HEAD, PAPER]);
    refused_at(&text, "duration_s", &["[torque]", "[fuel]", "exactly one"]);
}

#[test]
fn a_torque_table_without_points_is_refused_at_its_header() {
    let text = case(&[HEAD, "[torque]\nkind = \"wheel\"\n", PAPER]);
    refused_at(
        &text,
        "torque]",
        &["[torque]", "`torque.points`", "required"],
    );
}

#[test]
fn an_unknown_torque_kind_is_refused() {
    let text = case(&[
        HEAD,
        "[torque]\nkind = \"engine\"\npoints = [[0, 0]]\n",
        PAPER,
    ]);
    refused_at(
        &text,
        "\"engine\"",
        &["`torque.kind`", "\"wheel\" or \"transmission\""],
    );
}

#[test]
fn torque_times_that_do_not_increase_are_refused_at_the_point() {
    let text = case(&[
        HEAD,
        "[torque]\nkind = \"wheel\"\npoints = [[0, 0], [2, 10], [2, 20]]\n",
        PAPER,
    ]);
    refused_at(
        &text,
        "[2, 20]",
        &["`torque.points` point 2", "strictly increas"],
    );
}

#[test]
fn a_negative_time_is_refused_at_the_point() {
    let text = case(&[
        HEAD,
        "[torque]\nkind = \"wheel\"\npoints = [[-1, 0]]\n",
        PAPER,
    ]);
    refused_at(&text, "[-1, 0]", &["`torque.points` point 0", "negative"]);
}

#[test]
fn a_non_finite_torque_is_refused_at_the_point() {
    let text = case(&[
        HEAD,
        "[torque]\nkind = \"wheel\"\npoints = [[0, 0], [1, nan]]\n",
        PAPER,
    ]);
    refused_at(&text, "[1, nan]", &["`torque.points` point 1", "finite"]);
}

#[test]
fn an_empty_table_is_refused() {
    let text = case(&[HEAD, "[torque]\nkind = \"wheel\"\npoints = []\n", PAPER]);
    refused_at(&text, "[]", &["`torque.points`", "at least one"]);
}

#[test]
fn a_fuel_supply_above_one_is_refused() {
    let text = case(&[HEAD, "[fuel]\nsupply = 15\n", PAPER]);
    refused_at(&text, "15", &["`fuel.supply`", "between 0 and 1"]);
}

#[test]
fn a_missing_brake_is_refused() {
    let text = case(&[HEAD, WHEEL]);
    refused_at(&text, "duration_s", &["[brake]", "required"]);
}

#[test]
fn brake_points_and_law_together_are_refused_at_the_second() {
    let text = case(&[HEAD, WHEEL, "[brake]\npoints = [[0, 3]]\nlaw = \"paper\"\n"]);
    refused_at(&text, "law", &["`brake.law`", "together"]);
}

#[test]
fn a_brake_without_points_or_law_is_refused() {
    let text = case(&[HEAD, WHEEL, "[brake]\nhold_factor = 1.2\n"]);
    refused_at(&text, "brake]", &["[brake]", "points", "law"]);
}

#[test]
fn a_hold_factor_with_points_is_refused() {
    let text = case(&[
        HEAD,
        WHEEL,
        "[brake]\npoints = [[0, 3]]\nhold_factor = 1.2\n",
    ]);
    refused_at(
        &text,
        "hold_factor",
        &["`brake.hold_factor`", "only to a brake law"],
    );
}

#[test]
fn an_unknown_brake_law_is_refused() {
    let text = case(&[HEAD, WHEEL, "[brake]\nlaw = \"gentle\"\n"]);
    refused_at(
        &text,
        "\"gentle\"",
        &["`brake.law`", "\"paper\" or \"safe\""],
    );
}

#[test]
fn a_non_positive_hold_factor_is_refused() {
    let text = case(&[HEAD, WHEEL, "[brake]\nlaw = \"safe\"\nhold_factor = -2\n"]);
    refused_at(&text, "-2", &["`brake.hold_factor`", "greater than 0"]);
}

#[test]
fn a_negative_brake_pressure_is_refused_at_the_point() {
    let text = case(&[HEAD, WHEEL, "[brake]\npoints = [[0, 3], [1, -0.5]]\n"]);
    refused_at(
        &text,
        "[1, -0.5]",
        &["`brake.points` point 1", "bar", "negative"],
    );
}

// ---- refusals: the vehicle ----

#[test]
fn a_broken_rule_in_an_override_is_shown_at_the_override() {
    let text = case(&[
        HEAD,
        "[vehicle]\nfile = \"truck-9500.toml\"\nphi = -0.1\n",
        WHEEL,
        PAPER,
    ]);
    refused_at(&text, "phi", &["phi", "-0.1", "greater than 0"]);
}

#[test]
fn a_rule_broken_by_an_unwritten_default_is_shown_at_the_vehicle_key() {
    // `a` moves without `wheelbase`; the rule about `wheelbase` fails on its default.
    let text = case(&[HEAD, "[vehicle]\na = 2.5\n", WHEEL, PAPER]);
    refused_at(
        &text,
        "vehicle]",
        &["`vehicle`", "wheelbase", "a + b", "default"],
    );
}

#[test]
fn a_missing_vehicle_file_is_refused_at_the_name() {
    let text = case(&[HEAD, "vehicle = \"lorry.toml\"\n", WHEEL, PAPER]);
    refused_at(
        &text,
        "\"lorry.toml\"",
        &["`vehicle`", "cannot be read", "lorry.toml"],
    );
}

#[test]
fn a_missing_vehicle_file_in_a_table_is_refused_at_the_name() {
    let text = case(&[HEAD, "[vehicle]\nfile = \"lorry.toml\"\n", WHEEL, PAPER]);
    refused_at(
        &text,
        "\"lorry.toml\"",
        &["`vehicle.file`", "cannot be read"],
    );
}

#[test]
fn a_fault_inside_the_vehicle_file_is_shown_in_that_file() {
    refused_in_vehicle_file(
        "m_a = 9500.0\nu_tr = 0.0\n",
        "u_tr",
        &["u_tr", "greater than 0"],
    );
}

#[test]
fn an_unknown_key_inside_the_vehicle_file_is_shown_in_that_file() {
    refused_in_vehicle_file(
        "m_a = 9500.0\nmass = 1.0\n",
        "mass",
        &["`mass`", "not a vehicle"],
    );
}

#[test]
fn a_syntax_error_is_located() {
    let text = "duration_s = 5.0\n[torque\nkind = \"wheel\"\n";
    refused_at(text, "\nkind", &["not valid TOML", "unclosed table"]);
}

#[test]
fn a_missing_scenario_file_is_refused_naming_it() {
    assert_missing_file_refused(|p| load_scenario(p).err());
}

// ---- run lengths no one can run, laws that would divide by zero ----

#[test]
fn a_step_count_beyond_the_limit_is_refused_with_the_limit() {
    // 1e12 steps at the default 1 ms: the written duration is shown.
    refused_at(
        &case(&["duration_s = 1e9\n", WHEEL, PAPER]),
        "1e9",
        &["1.000e12 steps", "limit of 1e8 steps"],
    );
    // A step that makes the count absurd is shown where it is written.
    refused_at(
        &case(&[
            HEAD,
            "dt_s = 1e-300\noutput_every_s = 1e-300\n",
            WHEEL,
            PAPER,
        ]),
        "1e-300",
        &["dt_s", "limit of 1e8 steps", "lengthen dt_s"],
    );
    // At the limit itself the scenario loads (1e8 steps of 1 ms).
    let s = load(&case(&["duration_s = 1e5\n", WHEEL, PAPER])).expect("1e8 steps load");
    assert_eq!(s.step_count() as f64, hillsim::config::MAX_STEPS);
}

#[test]
fn a_brake_law_on_a_vehicle_without_brake_gain_is_refused() {
    let no_gain = "[vehicle]\nk_b_nm_per_bar = 0.0\n";
    refused_at(
        &case(&[HEAD, no_gain, WHEEL, PAPER]),
        "brake",
        &["k_b_nm_per_bar = 0", "divides by zero"],
    );
    // A pressure table needs no gain to be computed: it loads (and simply does not brake).
    load(&case(&[
        HEAD,
        no_gain,
        WHEEL,
        "[brake]\npoints = [[0.0, 3.0]]\n",
    ]))
    .expect("a pressure table with k_b = 0 loads");
}

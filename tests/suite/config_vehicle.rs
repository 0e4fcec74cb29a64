//! Vehicle files: the shipped example equals the built-in default, and every class of bad
//! input is refused at the right `file:line:col` with a message naming the key.

use crate::config_support;

use config_support::{assert_missing_file_refused, assert_refused_at, repo_file, write};
use hillsim::config::{load_vehicle, LocatedError};
use hillsim::plant::VehicleParams;

/// Loads `text` as a vehicle file, expecting a refusal at `needle` whose message holds
/// every one of `words`.
fn refused_at(text: &str, needle: &str, words: &[&str]) -> LocatedError {
    let dir = tempfile::tempdir().expect("temporary folder");
    let path = write(&dir, "vehicle.toml", text);
    let err = load_vehicle(&path).expect_err("the file must be refused");
    assert_refused_at(&err, &path, text, needle, words);
    err
}

/// Loads `text` as a vehicle file in a fresh folder.
fn load(text: &str) -> Result<VehicleParams, LocatedError> {
    let dir = tempfile::tempdir().expect("temporary folder");
    load_vehicle(&write(&dir, "v.toml", text))
}

#[test]
fn the_shipped_truck_equals_the_built_in_default() {
    let params = load_vehicle(&repo_file("scenarios/truck-9500.toml")).unwrap();
    assert_eq!(params, VehicleParams::default());
}

#[test]
fn the_shipped_truck_writes_every_parameter_with_a_unit_or_rule_comment() {
    let text = std::fs::read_to_string(repo_file("scenarios/truck-9500.toml")).unwrap();
    let written: toml::Table = toml::from_str(&text).unwrap();
    let all = toml::Table::try_from(VehicleParams::default()).unwrap();
    let mut written_keys: Vec<&String> = written.keys().collect();
    let mut all_keys: Vec<&String> = all.keys().collect();
    written_keys.sort();
    all_keys.sort();
    assert_eq!(written_keys, all_keys);
    for key in all.keys() {
        let line = text
            .lines()
            .find(|l| l.split('=').next().map(str::trim) == Some(key.as_str()))
            .unwrap_or_else(|| panic!("no line for `{key}`"));
        assert!(line.contains('#'), "`{key}` has no comment: {line}");
    }
}

#[test]
fn keys_left_out_keep_the_default_and_integers_are_numbers() {
    let params = load("alpha_deg = 12\nclutch_locked = true\n").unwrap();
    let expected = VehicleParams {
        alpha_deg: 12.0,
        clutch_locked: true,
        ..VehicleParams::default()
    };
    assert_eq!(params, expected);
}

#[test]
fn an_unknown_key_is_refused_at_the_key() {
    let text = "m_a = 9500.0\nalpha = 10.0\n";
    refused_at(
        text,
        "alpha =",
        &["`alpha`", "not a vehicle parameter", "alpha_deg"],
    );
}

#[test]
fn a_misspelt_parameter_gets_a_suggestion() {
    let text = "m_a = 9500.0\nalpha_dg = 10.0\n";
    refused_at(
        text,
        "alpha_dg",
        &["`alpha_dg`", "did you mean `alpha_deg`?"],
    );
}

#[test]
fn an_unknown_table_is_refused_at_its_header_key() {
    let text = "m_a = 9500.0\n\n[engine]\nj_e = 1.0\n";
    refused_at(text, "engine]", &["`engine`", "not a vehicle parameter"]);
}

#[test]
fn a_string_for_a_number_is_refused_at_the_value() {
    let text = "m_a = 9500.0\nh_g = \"1.1\"\n";
    refused_at(text, "\"1.1\"", &["`h_g`", "must be a number", "string"]);
}

#[test]
fn a_number_for_a_switch_is_refused_at_the_value() {
    let text = "clutch_locked = 1\n";
    refused_at(text, "1", &["`clutch_locked`", "true or false", "integer"]);
}

#[test]
fn a_broken_rule_is_shown_where_the_parameter_is_written() {
    let text = "m_a = 9500.0\n  eta_tr = 1.5 # too good\n";
    refused_at(text, "eta_tr", &["eta_tr", "1.5", "at most 1"]);
}

#[test]
fn a_negative_value_is_refused_naming_the_parameter_and_rule() {
    let text = "# brake\nk_b_nm_per_bar = 4000.0\ntau_b = -0.1\n";
    refused_at(text, "tau_b", &["tau_b", "must not be negative"]);
}

#[test]
fn a_non_finite_value_is_refused() {
    let text = "m_a = nan\n";
    refused_at(text, "m_a", &["m_a", "finite"]);
}

#[test]
fn a_geometry_rule_names_the_written_parameter() {
    // a + b = 3.8 but the file says 4.0: the rule is about `wheelbase`, written on line 3.
    let text = "a = 1.9\nb = 1.9\nwheelbase = 4.0\n";
    refused_at(text, "wheelbase", &["wheelbase", "a + b"]);
}

#[test]
fn a_rule_broken_by_an_unwritten_default_names_the_file_and_parameter() {
    // Only `a` is written; the rule that fails is about the default `wheelbase`.
    let err = load("a = 2.5\n").unwrap_err();
    assert!(err.path.ends_with("v.toml"), "{err}");
    assert_eq!(err.location, None);
    assert!(
        err.message.contains("wheelbase") && err.message.contains("built-in default"),
        "{err}"
    );
}

#[test]
fn a_syntax_error_is_located() {
    let text = "m_a = 9500.0\nphi = = 0.75\n";
    refused_at(text, "= 0.75", &["not valid TOML"]);
}

#[test]
fn a_duplicate_key_is_refused_as_invalid_toml() {
    let text = "phi = 0.75\nphi = 0.8\n";
    refused_at(text, "phi = 0.8", &["not valid TOML", "duplicate"]);
}

#[test]
fn a_missing_file_is_refused_naming_it() {
    assert_missing_file_refused(|p| load_vehicle(p).err());
}

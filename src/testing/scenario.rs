//! Test-scenario files (`scenarios/hsa/*.toml`): the run, the vehicle, the stimulus, the ECU
//! under test, the faults and the assertions, read into a checked [`TestScenario`].
//!
//! Owns the top level of the format and the `[ecu]` table, and what a scenario needs from the
//! runner ([`TestScenario::bus_requirements`]). It reuses `crate::config`'s TOML reader and
//! its vehicle and stimulus forms (one TOML layer, one vehicle override logic); `[[fault]]` is
//! read by `super::fault`, `[[assert]]` by `super::assertion`. It must not run anything.
//!
//! # Format
//! * `name`, `description` (optional; the name defaults to the file stem).
//! * `duration_s` (required), `dt_s` (default 0.001).
//! * `vehicle = "file.toml"` or `[vehicle]` with an optional `file` and parameter overrides,
//!   exactly as in an offline scenario (files relative to this file's folder).
//! * exactly one of `[torque]` (`kind = "wheel" | "transmission"`, `points`) and `[fuel]`
//!   (`supply`), as offline.
//! * `[ecu]`: `kind = "builtin"` with `law = "paper" | "safe"` and optional `hold_factor`
//!   (default 1.2); `kind = "bus"` (an ECU already on the bus); or `kind = "command"` with
//!   `command = ["prog", "arg", ...]` (`{iface}` in an argument is replaced by the interface)
//!   and optional `startup_s` (default 0.5 s: how long the runner waits after spawning it).
//! * `seed` (optional integer, default 0): seeds every random fault.
//! * `[[fault]]` entries (see `super::fault`) and at least one `[[assert]]` (see
//!   `super::assertion`).

use std::ops::Range;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use toml::de::{DeValue, ValueDeserializer};

use super::assertion::{read_assertion, Assertion, Check};
use super::fault::{read_fault, Fault};
use crate::config::toml_reader::{Entry, Fields, Source};
use crate::config::{
    positive, read_run_basics, BrakeLaw, ConfigError, Drive, Location, RunBasics,
    DEFAULT_HOLD_FACTOR,
};
use crate::plant::VehicleParams;

/// How long the runner waits for a spawned ECU before starting the plant, by default [s].
pub const DEFAULT_STARTUP_S: f64 = 0.5;

/// The ECU under test.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Ecu {
    /// One of hillsim's brake laws (SPEC section 10a), run by the runner itself.
    Builtin {
        /// Which law.
        law: BrakeLaw,
        /// Holding torque over `G_a sin(alpha) r_dh`.
        hold_factor: f64,
    },
    /// An ECU already on the bus; the runner only runs the plant.
    Bus,
    /// A program the runner spawns before the run and stops after it.
    Command {
        /// Program and arguments; `{iface}` is replaced by the CAN interface.
        argv: Vec<String>,
        /// Wait after spawning [s].
        startup_s: f64,
    },
}

impl Ecu {
    /// The `kind` as written in the file.
    pub fn kind_name(&self) -> &'static str {
        match self {
            Ecu::Builtin { .. } => "builtin",
            Ecu::Bus => "bus",
            Ecu::Command { .. } => "command",
        }
    }

    /// For `Command`: the arguments with every `{iface}` replaced by `iface`.
    pub fn command_for(&self, iface: &str) -> Option<Vec<String>> {
        match self {
            Ecu::Command { argv, .. } => {
                Some(argv.iter().map(|a| a.replace("{iface}", iface)).collect())
            }
            _ => None,
        }
    }
}

/// A checked test scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct TestScenario {
    /// `name`, or the file's stem.
    pub name: String,
    /// `description`, or empty.
    pub description: String,
    /// The scenario file.
    pub path: PathBuf,
    /// The vehicle file the parameters were read from, if any.
    pub vehicle_file: Option<PathBuf>,
    /// Run length [s].
    pub duration_s: f64,
    /// Plant step [s].
    pub dt_s: f64,
    /// The vehicle, validated.
    pub vehicle: VehicleParams,
    /// Torque table or fuel supply.
    pub drive: Drive,
    /// The ECU under test.
    pub ecu: Ecu,
    /// Seed of the random faults.
    pub seed: u64,
    /// Faults, in file order.
    pub faults: Vec<Fault>,
    /// Assertions, in file order (at least one).
    pub assertions: Vec<Assertion>,
}

impl TestScenario {
    /// Why this scenario cannot run without a bus runner (empty when the offline path can
    /// run it): faults, an ECU that is not built in, and assertions on bus behaviour.
    pub fn bus_requirements(&self) -> Vec<String> {
        let mut needs = Vec::new();
        if !self.faults.is_empty() {
            let n = self.faults.len();
            let entries = if n == 1 { "entry" } else { "entries" };
            needs.push(format!("faults ({n} [[fault]] {entries})"));
        }
        if !matches!(self.ecu, Ecu::Builtin { .. }) {
            needs.push(format!("ecu kind = \"{}\"", self.ecu.kind_name()));
        }
        for a in &self.assertions {
            if matches!(
                a.check,
                Check::CycleTime { .. }
                    | Check::NoInputTimeout { .. }
                    | Check::ExpectInputTimeout { .. }
            ) {
                needs.push(format!(
                    "assertion `{}` (line {}) measures the bus",
                    a.name, a.location.line
                ));
            }
        }
        needs
    }
}

/// Reads and checks a test-scenario file; a vehicle file it names is read relative to it.
pub fn load_test_scenario(path: &Path) -> Result<TestScenario, ConfigError> {
    let src = Source::read(path)?;
    from_source(&src)
}

/// Like [`load_test_scenario`] for text in memory; `path` names it in errors and anchors a
/// relative vehicle file.
pub fn parse_test_scenario(text: &str, path: &Path) -> Result<TestScenario, ConfigError> {
    let src = Source {
        path: path.to_path_buf(),
        text: text.to_string(),
    };
    from_source(&src)
}

const TOP_KEYS: &[&str] = &[
    "name",
    "description",
    "duration_s",
    "dt_s",
    "vehicle",
    "torque",
    "fuel",
    "ecu",
    "seed",
    "fault",
    "assert",
];

fn from_source(src: &Source) -> Result<TestScenario, ConfigError> {
    let doc = src.parse()?;
    let mut top = Fields::new(src, doc.get_ref(), 0..0, String::new());
    if let Some(brake) = top.get("brake") {
        return Err(brake.key_error(
            "is an offline-scenario key; a test scenario names the ECU under test in [ecu] \
             (kind = \"builtin\" with law = \"paper\" or \"safe\")",
        ));
    }
    top.refuse_unknown(TOP_KEYS)?;

    let RunBasics {
        name,
        description,
        duration_s,
        dt_s,
        vehicle,
        vehicle_file,
        drive,
    } = read_run_basics(src, &mut top)?;

    let ecu = match top.get("ecu") {
        Some(e) => read_ecu(&e)?,
        None => {
            return Err(top.error(
                "the file lacks the required table [ecu] (the ECU under test: \
                 kind = \"builtin\", \"bus\" or \"command\")",
            ))
        }
    };
    let seed = match top.get("seed") {
        Some(e) => non_negative_integer(&e)?,
        None => 0,
    };

    let mut faults = Vec::new();
    if let Some(f) = top.get("fault") {
        for (index, item) in array_of_tables(&f, "fault")? {
            faults.push(read_fault(item, index, duration_s)?);
        }
    }
    let mut assertions = Vec::new();
    if let Some(a) = top.get("assert") {
        for (index, item) in array_of_tables(&a, "assert")? {
            assertions.push(read_assertion(item, index)?);
        }
    }
    if assertions.is_empty() {
        return Err(top.error(
            "the file has no [[assert]] entry: a test scenario needs at least one assertion \
             to give a verdict",
        ));
    }

    Ok(TestScenario {
        name,
        description,
        path: src.path.clone(),
        vehicle_file,
        duration_s,
        dt_s,
        vehicle,
        drive,
        ecu,
        seed,
        faults,
        assertions,
    })
}

const ECU_KEYS: &[&str] = &["kind", "law", "hold_factor", "command", "startup_s"];

fn read_ecu(entry: &Entry<'_, '_>) -> Result<Ecu, ConfigError> {
    let mut t = entry.table()?;
    t.refuse_unknown(ECU_KEYS)?;
    let kind = t.require("kind", "\"builtin\", \"bus\" or \"command\"")?;
    let allowed: &[&str] = match kind.string()? {
        "builtin" => &["kind", "law", "hold_factor"],
        "bus" => &["kind"],
        "command" => &["kind", "command", "startup_s"],
        other => {
            return Err(kind.error(format_args!(
                "must be \"builtin\" (a law of SPEC 10a run by hillsim), \"bus\" (an ECU \
                 already on the bus) or \"command\" (a program to spawn), found \"{other}\""
            )))
        }
    };
    refuse_for_kind(&mut t, allowed, &kind)?;
    match kind.string()? {
        "builtin" => {
            let l = t.require("law", "\"paper\" or \"safe\"")?;
            let law = match l.string()? {
                "paper" => BrakeLaw::Paper,
                "safe" => BrakeLaw::Safe,
                other => {
                    return Err(l.error(format_args!(
                        "must be \"paper\" or \"safe\" (SPEC section 10a), found \"{other}\""
                    )))
                }
            };
            let hold_factor = match t.get("hold_factor") {
                Some(h) => positive(&h)?,
                None => DEFAULT_HOLD_FACTOR,
            };
            Ok(Ecu::Builtin { law, hold_factor })
        }
        "bus" => Ok(Ecu::Bus),
        _ => {
            let c = t.require(
                "command",
                "the program and its arguments, e.g. [\"python3\", \"ecu.py\", \"{iface}\"]",
            )?;
            let argv = string_list(&c)?;
            if argv.is_empty() {
                return Err(c.error("must name at least the program to run"));
            }
            if argv[0].trim().is_empty() {
                return Err(c.error("must not start with an empty program name"));
            }
            let startup_s = match t.get("startup_s") {
                Some(s) => non_negative(&s)?,
                None => DEFAULT_STARTUP_S,
            };
            Ok(Ecu::Command { argv, startup_s })
        }
    }
}

/// Refuses keys of the table that are known to the format but do not belong to this `kind`.
pub(super) fn refuse_for_kind(
    t: &mut Fields<'_, '_>,
    allowed: &[&str],
    kind: &Entry<'_, '_>,
) -> Result<(), ConfigError> {
    for e in t.remaining() {
        if !allowed.contains(&e.key) {
            return Err(e.key_error(format_args!(
                "does not apply to kind = \"{}\" (its keys: {})",
                kind.string()?,
                allowed.join(", ")
            )));
        }
    }
    // `remaining` marked everything as read; nothing else reads the table's keys by listing.
    Ok(())
}

/// The tables of `[[key]]` with their index; a single `[key]` table is refused with a hint.
fn array_of_tables<'a, 'i>(
    entry: &Entry<'a, 'i>,
    key: &str,
) -> Result<Vec<(usize, Fields<'a, 'i>)>, ConfigError> {
    let DeValue::Array(items) = entry.value.get_ref() else {
        return Err(entry.key_error(format_args!(
            "must be written as [[{key}]] tables (one per entry), not as {}",
            match entry.value.get_ref() {
                DeValue::Table(_) => "a single [table]",
                _ => "a value",
            }
        )));
    };
    let mut out = Vec::with_capacity(items.len());
    for (i, item) in items.iter().enumerate() {
        let DeValue::Table(t) = item.get_ref() else {
            return Err(entry
                .src
                .error(item.span(), format!("`{key}` entry {i} must be a table")));
        };
        let span = table_span(item.span(), entry);
        out.push((i, Fields::new(entry.src, t, span, format!("{key}[{i}]"))));
    }
    Ok(out)
}

/// Where to point at an array-of-tables item: its own span when toml gives one, else the key.
fn table_span(span: Range<usize>, entry: &Entry<'_, '_>) -> Range<usize> {
    if span.is_empty() && span.start == 0 {
        entry.key_span.clone()
    } else {
        span
    }
}

/// A list of strings.
fn string_list(e: &Entry<'_, '_>) -> Result<Vec<String>, ConfigError> {
    let DeValue::Array(items) = e.value.get_ref() else {
        return Err(e.error("must be a list of strings, e.g. [\"python3\", \"ecu.py\"]"));
    };
    items
        .iter()
        .enumerate()
        .map(|(i, item)| match item.get_ref() {
            DeValue::String(s) => Ok(s.to_string()),
            other => Err(e.src.error(
                item.span(),
                format!(
                    "`{}` item {i} must be a string, found a {}",
                    e.name,
                    other.type_str()
                ),
            )),
        })
        .collect()
}

/// A finite number >= 0.
pub(super) fn non_negative(e: &Entry<'_, '_>) -> Result<f64, ConfigError> {
    let x = e.finite_number()?;
    if x < 0.0 {
        return Err(e.error(format_args!("must not be negative, found {x}")));
    }
    Ok(x)
}

/// A TOML integer >= 0.
pub(super) fn non_negative_integer(e: &Entry<'_, '_>) -> Result<u64, ConfigError> {
    match e.value.get_ref() {
        DeValue::Integer(_) => {
            let i = i64::deserialize(ValueDeserializer::from(e.value.clone()))
                .map_err(|err| e.error(format_args!("is not an integer: {}", err.message())))?;
            u64::try_from(i).map_err(|_| e.error(format_args!("must not be negative, found {i}")))
        }
        other => Err(e.error(format_args!(
            "must be a whole number (an integer, without a decimal point), found a {}",
            other.type_str()
        ))),
    }
}

/// Where an entry's key is written, for runners that must refer back to it.
pub(super) fn location_of(e: &Entry<'_, '_>) -> Location {
    Location::of_offset(&e.src.text, e.key_span.start)
}

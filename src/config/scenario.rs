//! Offline scenario files: run length and step, the vehicle, and the torque (or fuel) and
//! brake inputs of an offline run.
//!
//! Owns the scenario format (documented in `scenarios/*.toml` and in `crate::config`), its
//! defaults and its rules, and the [`Scenario`] it produces. It must not run anything: the
//! simulation and the brake controllers of SPEC section 10a live elsewhere and read a
//! [`Scenario`]. Vehicle keys are read by `super::vehicle`.

use std::ops::Range;
use std::path::{Path, PathBuf};

use super::error::ConfigError;
use super::table::{Table, TableError};
use super::toml_reader::{Entry, Fields, Source};
use super::vehicle::{apply_overrides, check, read_vehicle_source, Origins};
use crate::plant::VehicleParams;

/// Default integration step [s] when `dt_s` is not written.
pub const DEFAULT_DT_S: f64 = 0.001;
/// Default output interval [s] when `output_every_s` is not written.
pub const DEFAULT_OUTPUT_EVERY_S: f64 = 0.01;
/// Default factor of the brake laws' holding torque over `G_a sin(alpha) r_dh` (SPEC 10a).
pub const DEFAULT_HOLD_FACTOR: f64 = 1.2;

/// How far `output_every_s / dt_s` may lie from a whole number.
const MULTIPLE_TOLERANCE: f64 = 1e-9;

/// A checked offline scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// `name`, or the file's stem.
    pub name: String,
    /// `description`, or empty.
    pub description: String,
    /// The scenario file.
    pub path: PathBuf,
    /// The vehicle file the parameters were read from, if any.
    pub vehicle_file: Option<PathBuf>,
    /// Simulated time [s], > 0.
    pub duration_s: f64,
    /// Integration step [s], > 0 and at most `duration_s`.
    pub dt_s: f64,
    /// Output interval [s]: a whole number of steps, at least one.
    pub output_every_s: f64,
    /// The vehicle, validated.
    pub vehicle: VehicleParams,
    /// Torque input or fuel supply.
    pub drive: Drive,
    /// Brake pressure input or brake law.
    pub brake: BrakeInput,
}

impl Scenario {
    /// Steps per output row (`output_every_s / dt_s`, a whole number >= 1).
    pub fn output_every_steps(&self) -> u64 {
        (self.output_every_s / self.dt_s).round() as u64
    }

    /// Steps of the run: `duration_s / dt_s` rounded up (a partial last step is a whole one).
    pub fn step_count(&self) -> u64 {
        let steps = self.duration_s / self.dt_s;
        let nearest = steps.round();
        if (steps - nearest).abs() <= MULTIPLE_TOLERANCE * nearest.max(1.0) {
            nearest as u64
        } else {
            steps.ceil() as u64
        }
    }
}

/// What drives the front axle.
#[derive(Debug, Clone, PartialEq)]
pub enum Drive {
    /// A torque table [N m] over time [s] (SPEC section 3).
    Torque { kind: TorqueKind, table: Table },
    /// The offline engine, governor and clutch of SPEC section 7 at fuel supply `h` in 0..=1.
    Fuel { supply: f64 },
}

/// Where a torque table applies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TorqueKind {
    /// Wheel torque `M_k` at the front axle.
    Wheel,
    /// Torque into the transmission `T_in`; `M_k` follows from `u_tr`, `eta_tr` (SPEC 3).
    Transmission,
}

/// How the rear brake is operated.
#[derive(Debug, Clone, PartialEq)]
pub enum BrakeInput {
    /// Chamber pressure `p` [bar] over time [s].
    Pressure(Table),
    /// A closed-loop brake law of SPEC section 10a, holding with
    /// `M_tb = hold_factor G_a sin(alpha) r_dh` until it releases.
    Law { law: BrakeLaw, hold_factor: f64 },
}

/// The brake laws of SPEC section 10a (the controller's own enum: one list of laws).
pub use crate::control::brake_law::LawKind as BrakeLaw;

/// Reads and checks a scenario file; a vehicle file it names is read relative to the
/// scenario's folder.
pub fn load_scenario(path: &Path) -> Result<Scenario, ConfigError> {
    let src = Source::read(path)?;
    scenario_from_source(&src)
}

/// Like [`load_scenario`], for a file's text already in memory; `path` names it in errors and
/// its folder anchors a relative vehicle file.
pub fn parse_scenario(text: &str, path: &Path) -> Result<Scenario, ConfigError> {
    let src = Source {
        path: path.to_path_buf(),
        text: text.to_string(),
    };
    scenario_from_source(&src)
}

const TOP_KEYS: &[&str] = &[
    "name",
    "description",
    "duration_s",
    "dt_s",
    "output_every_s",
    "vehicle",
    "torque",
    "fuel",
    "brake",
];

fn scenario_from_source(src: &Source) -> Result<Scenario, ConfigError> {
    let doc = src.parse()?;
    let mut top = Fields::new(src, doc.get_ref(), 0..0, String::new());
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
    let output_every_s = match top.get("output_every_s") {
        Some(e) => {
            let out = positive(&e)?;
            check_output_interval(&e, out, dt_s)?;
            out
        }
        None => {
            // The default must suit the step the user chose; refuse rather than silently
            // pick another interval.
            let ratio = DEFAULT_OUTPUT_EVERY_S / dt_s;
            if ratio < 1.0 - MULTIPLE_TOLERANCE || !is_whole(ratio) {
                let e = top
                    .get("dt_s")
                    .expect("only a written dt_s can break the default");
                return Err(e.error(format_args!(
                    "= {dt_s} s is not a whole fraction of the default output_every_s = \
                     {DEFAULT_OUTPUT_EVERY_S} s; write output_every_s as a whole number of steps"
                )));
            }
            DEFAULT_OUTPUT_EVERY_S
        }
    };

    let brake = match top.get("brake") {
        Some(b) => read_brake(&b)?,
        None => {
            return Err(top.error(
                "the file lacks the required table [brake] (write `points = [[0.0, 0.0]]` \
                 under it for no brake)",
            ))
        }
    };

    Ok(Scenario {
        name,
        description,
        path: src.path.clone(),
        vehicle_file,
        duration_s,
        dt_s,
        output_every_s,
        vehicle,
        drive,
        brake,
    })
}

/// What an offline scenario and a test scenario (`crate::testing`) share: `name`, `description`,
/// `duration_s`, `dt_s`, the vehicle and exactly one of `[torque]` and `[fuel]`.
pub(crate) struct RunBasics {
    pub name: String,
    pub description: String,
    pub duration_s: f64,
    pub dt_s: f64,
    pub vehicle: VehicleParams,
    pub vehicle_file: Option<PathBuf>,
    pub drive: Drive,
}

/// Reads the shared keys of `top` (the file's top-level table).
pub(crate) fn read_run_basics(
    src: &Source,
    top: &mut Fields<'_, '_>,
) -> Result<RunBasics, ConfigError> {
    let name = match top.get("name") {
        Some(e) => non_empty(&e)?.to_string(),
        None => src
            .path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
    };
    let description = match top.get("description") {
        Some(e) => e.string()?.to_string(),
        None => String::new(),
    };

    let duration = top.require("duration_s", "simulated time in seconds")?;
    let duration_s = positive(&duration)?;
    let dt_s = match top.get("dt_s") {
        Some(e) => {
            let dt = positive(&e)?;
            if dt > duration_s {
                return Err(e.error(format_args!(
                    "= {dt} s must not exceed duration_s = {duration_s} s"
                )));
            }
            dt
        }
        None if DEFAULT_DT_S > duration_s => {
            return Err(duration.error(format_args!(
                "= {duration_s} s is shorter than one default step dt_s = {DEFAULT_DT_S} s"
            )))
        }
        None => DEFAULT_DT_S,
    };
    let (vehicle, vehicle_file) = read_vehicle(src, top.get("vehicle"))?;

    let drive = match (top.get("torque"), top.get("fuel")) {
        (Some(t), Some(f)) => {
            let second = if f.key_span.start > t.key_span.start {
                &f
            } else {
                &t
            };
            return Err(second.key_error(
                "cannot be given together with the other of [torque] and [fuel]: \
                 write exactly one of them",
            ));
        }
        (Some(t), None) => read_torque(&t)?,
        (None, Some(f)) => read_fuel(&f)?,
        (None, None) => {
            return Err(top.error(
                "the file needs exactly one of [torque] (a torque table) and [fuel] \
                 (a fuel supply for the engine model)",
            ))
        }
    };
    if matches!(drive, Drive::Fuel { .. }) && vehicle.clutch_locked {
        tracing::warn!(
            "{}: vehicle.clutch_locked applies to torque input only; with [fuel] the clutch \
             model of SPEC section 7 decides",
            src.path.display()
        );
    }

    Ok(RunBasics {
        name,
        description,
        duration_s,
        dt_s,
        vehicle,
        vehicle_file,
        drive,
    })
}

fn non_empty<'a>(e: &Entry<'a, '_>) -> Result<&'a str, ConfigError> {
    let s = e.string()?;
    if s.trim().is_empty() {
        return Err(e.error("must not be empty"));
    }
    Ok(s)
}

pub(crate) fn positive(e: &Entry<'_, '_>) -> Result<f64, ConfigError> {
    let x = e.finite_number()?;
    if x <= 0.0 {
        return Err(e.error(format_args!("must be greater than 0, found {x}")));
    }
    Ok(x)
}

fn is_whole(ratio: f64) -> bool {
    (ratio - ratio.round()).abs() <= MULTIPLE_TOLERANCE * ratio.max(1.0)
}

fn check_output_interval(e: &Entry<'_, '_>, out: f64, dt: f64) -> Result<(), ConfigError> {
    let ratio = out / dt;
    if ratio < 1.0 - MULTIPLE_TOLERANCE {
        return Err(e.error(format_args!("= {out} s must be at least dt_s = {dt} s")));
    }
    if !is_whole(ratio) {
        return Err(e.error(format_args!(
            "= {out} s must be a whole number of steps of dt_s = {dt} s (it is {ratio:.6} \
             steps; {} or {} would do)",
            ratio.floor().max(1.0) * dt,
            ratio.ceil() * dt
        )));
    }
    Ok(())
}

/// The vehicle: a file name, a `[vehicle]` table (an optional `file` plus single
/// parameters), or nothing (the built-in default).
fn read_vehicle(
    src: &Source,
    entry: Option<Entry<'_, '_>>,
) -> Result<(VehicleParams, Option<PathBuf>), ConfigError> {
    let Some(entry) = entry else {
        return Ok((VehicleParams::default(), None));
    };
    let mut origins = Origins::default();
    let (file_entry, overrides) = match entry.value.get_ref() {
        toml::de::DeValue::String(_) => (Some(entry.clone()), Vec::new()),
        toml::de::DeValue::Table(_) => {
            let mut table = entry.table()?;
            let file = table.get("file");
            (file, table.remaining())
        }
        _ => {
            return Err(entry.error(
                "must be a vehicle file name (`vehicle = \"truck.toml\"`) or a [vehicle] table",
            ))
        }
    };
    let mut params = VehicleParams::default();
    let mut vehicle_file = None;
    let mut vehicle_src = None;
    if let Some(f) = &file_entry {
        let name = f.string()?;
        if name.trim().is_empty() {
            return Err(f.error("must name a vehicle file"));
        }
        let folder = src.path.parent().unwrap_or(Path::new(""));
        let path = folder.join(name);
        let text = std::fs::read_to_string(&path).map_err(|e| {
            f.error(format_args!(
                "names the file {}, which cannot be read: {e}",
                path.display()
            ))
        })?;
        vehicle_src = Some(Source {
            path: path.clone(),
            text,
        });
        vehicle_file = Some(path);
    }
    if let Some(vsrc) = &vehicle_src {
        params = read_vehicle_source(vsrc, &params, &mut origins)?;
    }
    let params = apply_overrides(&params, overrides, &mut origins)?;
    check(&params, &origins, |e| {
        let whence = if vehicle_file.is_some() {
            "default, set neither here nor in the vehicle file"
        } else {
            "built-in default"
        };
        entry.key_error(format_args!("gives an invalid vehicle: {e} ({whence})"))
    })?;
    Ok((params, vehicle_file))
}

const TORQUE_KEYS: &[&str] = &["kind", "points"];
const FUEL_KEYS: &[&str] = &["supply"];
const BRAKE_KEYS: &[&str] = &["points", "law", "hold_factor"];

fn read_torque(entry: &Entry<'_, '_>) -> Result<Drive, ConfigError> {
    let mut t = entry.table()?;
    t.refuse_unknown(TORQUE_KEYS)?;
    let kind_entry = t.require("kind", "\"wheel\" or \"transmission\"")?;
    let kind = match kind_entry.string()? {
        "wheel" => TorqueKind::Wheel,
        "transmission" => TorqueKind::Transmission,
        other => {
            return Err(kind_entry.error(format_args!(
                "must be \"wheel\" or \"transmission\", found \"{other}\""
            )))
        }
    };
    let points = t.require("points", "[[t_s, N_m], ...]")?;
    let table = read_table(&points, "N m", false)?;
    Ok(Drive::Torque { kind, table })
}

fn read_fuel(entry: &Entry<'_, '_>) -> Result<Drive, ConfigError> {
    let mut f = entry.table()?;
    f.refuse_unknown(FUEL_KEYS)?;
    let supply_entry = f.require("supply", "fuel supply fraction, 0 to 1")?;
    let supply = supply_entry.finite_number()?;
    if !(0.0..=1.0).contains(&supply) {
        return Err(supply_entry.error(format_args!(
            "must lie between 0 and 1 (a fraction of full supply; 0.15 is 15 %), found {supply}"
        )));
    }
    Ok(Drive::Fuel { supply })
}

fn read_brake(entry: &Entry<'_, '_>) -> Result<BrakeInput, ConfigError> {
    let mut b = entry.table()?;
    b.refuse_unknown(BRAKE_KEYS)?;
    let points = b.get("points");
    let law = b.get("law");
    let hold = b.get("hold_factor");
    let input = match (points, law) {
        (Some(p), Some(l)) => {
            let second = if l.key_span.start > p.key_span.start {
                &l
            } else {
                &p
            };
            return Err(second.key_error(
                "cannot be given together with the other of brake.points and brake.law",
            ));
        }
        (Some(p), None) => {
            if let Some(h) = hold {
                return Err(h.key_error("applies only to a brake law (brake.law), not to points"));
            }
            BrakeInput::Pressure(read_table(&p, "bar", true)?)
        }
        (None, Some(l)) => {
            let law = match l.string()? {
                "paper" => BrakeLaw::Paper,
                "safe" => BrakeLaw::Safe,
                other => {
                    return Err(l.error(format_args!(
                        "must be \"paper\" or \"safe\" (SPEC section 10a), found \"{other}\""
                    )))
                }
            };
            let hold_factor = match hold {
                Some(h) => positive(&h)?,
                None => DEFAULT_HOLD_FACTOR,
            };
            BrakeInput::Law { law, hold_factor }
        }
        (None, None) => {
            return Err(b.error(
                "[brake] needs either `points = [[t_s, bar], ...]` or `law = \"paper\"` / \
                 `law = \"safe\"`",
            ))
        }
    };
    Ok(input)
}

/// A piecewise-linear table from `[[t_s, value], ...]`; times must not be negative, and
/// values neither when `non_negative`.
fn read_table(entry: &Entry<'_, '_>, unit: &str, non_negative: bool) -> Result<Table, ConfigError> {
    let pairs = entry.pairs()?;
    let at = |span: &Range<usize>, i: usize, why: String| {
        entry
            .src
            .error(span.clone(), format!("`{}` point {i}: {why}", entry.name))
    };
    for (i, ((t, y), span)) in pairs.iter().enumerate() {
        if t.is_finite() && *t < 0.0 {
            return Err(at(
                span,
                i,
                format!("time {t} s is negative; the run starts at t = 0"),
            ));
        }
        if non_negative && y.is_finite() && *y < 0.0 {
            return Err(at(span, i, format!("{y} {unit} is negative")));
        }
    }
    let spans: Vec<Range<usize>> = pairs.iter().map(|(_, s)| s.clone()).collect();
    Table::new(pairs.into_iter().map(|(p, _)| p).collect()).map_err(|e| match e {
        TableError::Empty => entry.error("needs at least one [t_s, value] point"),
        TableError::NotFinite { index } => at(
            &spans[index],
            index,
            format!("time [s] and value [{unit}] must be finite numbers"),
        ),
        TableError::NotIncreasing { index } => at(
            &spans[index],
            index,
            "time must be greater than the previous point's (times strictly increase)".to_string(),
        ),
    })
}

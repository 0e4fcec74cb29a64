//! The value rules every part of a scenario file shares: positive and non-negative numbers,
//! whole numbers, non-empty strings, lists of strings, `[[key]]` arrays of tables, keys that
//! belong to another `kind`, and the position of a key.
//!
//! Owns those rules and their wording, so that `duration_s`, `hold_factor`, `startup_s`,
//! `seed`, a fault's `from_s` and an assertion's `kind` are refused alike. It must not know
//! which key has which rule: the scenario, input, fault and assertion readers say.

use std::ops::Range;

use serde::Deserialize;
use toml::de::{DeValue, ValueDeserializer};

use super::toml_reader::{Entry, Fields};
use crate::location::{LocatedError, Location};

/// A finite number > 0.
pub(crate) fn positive(e: &Entry<'_, '_>) -> Result<f64, LocatedError> {
    let x = e.finite_number()?;
    if x <= 0.0 {
        return Err(e.error(format_args!("must be greater than 0, found {x}")));
    }
    Ok(x)
}

/// A finite number >= 0.
pub(crate) fn non_negative(e: &Entry<'_, '_>) -> Result<f64, LocatedError> {
    let x = e.finite_number()?;
    if x < 0.0 {
        return Err(e.error(format_args!("must not be negative, found {x}")));
    }
    Ok(x)
}

/// A TOML integer >= 0.
pub(crate) fn non_negative_integer(e: &Entry<'_, '_>) -> Result<u64, LocatedError> {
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

/// A string that is not empty or blank.
pub(crate) fn non_empty<'a>(e: &Entry<'a, '_>) -> Result<&'a str, LocatedError> {
    let s = e.string()?;
    if s.trim().is_empty() {
        return Err(e.error("must not be empty"));
    }
    Ok(s)
}

/// A list of strings.
pub(crate) fn string_list(e: &Entry<'_, '_>) -> Result<Vec<String>, LocatedError> {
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

/// Refuses keys of the table that are known to the format but do not belong to this `kind`.
pub(crate) fn refuse_for_kind(
    t: &mut Fields<'_, '_>,
    allowed: &[&str],
    kind: &Entry<'_, '_>,
) -> Result<(), LocatedError> {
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
pub(crate) fn array_of_tables<'a, 'i>(
    entry: &Entry<'a, 'i>,
    key: &str,
) -> Result<Vec<(usize, Fields<'a, 'i>)>, LocatedError> {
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

/// Where an entry's key is written, for runners that must refer back to it.
pub(crate) fn location_of(e: &Entry<'_, '_>) -> Location {
    Location::of_offset(&e.src.text, e.key_span.start)
}

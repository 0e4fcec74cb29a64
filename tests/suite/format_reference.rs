//! The file format reference, `scenarios/README.md`: every ```toml example in it loads through
//! hillsim's own loaders (the word after `toml` says which: `vehicle`, `scenario` or `test`),
//! and its key tables list exactly the keys the loaders accept (the `*_KEYS` lists of
//! `src/config/*.rs` and the fields of `VehicleParams`), so that a key without documentation,
//! or documentation of a key that is refused, fails here.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use hillsim::config::{parse_scenario, parse_test_scenario, parse_vehicle};
use hillsim::plant::VehicleParams;
use hillsim::testing::bench_refusal;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn reference() -> String {
    std::fs::read_to_string(root().join("scenarios/README.md")).expect("scenarios/README.md")
}

/// The fenced blocks whose info string starts with `toml`: (line of the fence, the word after
/// `toml`, the text).
fn toml_blocks(text: &str) -> Vec<(usize, String, String)> {
    let mut out = Vec::new();
    let mut open: Option<(usize, String, String)> = None;
    for (i, line) in text.lines().enumerate() {
        match &mut open {
            None => {
                if let Some(info) = line.strip_prefix("```toml") {
                    open = Some((i + 1, info.trim().to_string(), String::new()));
                }
            }
            Some((_, _, body)) => {
                if line.trim_start().starts_with("```") {
                    out.extend(open.take());
                } else {
                    body.push_str(line);
                    body.push('\n');
                }
            }
        }
    }
    assert!(
        open.is_none(),
        "scenarios/README.md: a ```toml block is not closed"
    );
    out
}

/// The first-column keys of the table after each `<!-- keys: NAME -->` marker.
fn documented(text: &str) -> Vec<(String, BTreeSet<String>)> {
    let mut out: Vec<(String, BTreeSet<String>)> = Vec::new();
    let mut current: Option<usize> = None;
    for line in text.lines() {
        if let Some(rest) = line.trim().strip_prefix("<!-- keys:") {
            let name = rest.trim_end_matches("-->").trim().to_string();
            out.push((name, BTreeSet::new()));
            current = Some(out.len() - 1);
            continue;
        }
        let Some(k) = current else { continue };
        if line.starts_with('|') {
            let cell = line.split('|').nth(1).unwrap_or("").trim();
            if let Some(key) = cell.strip_prefix('`').and_then(|c| c.strip_suffix('`')) {
                out[k].1.insert(key.to_string());
            }
        } else if !line.trim().is_empty() {
            current = None;
        }
    }
    out
}

/// The `const NAME_KEYS: &[&str] = &[...]` lists of the loaders in `src/config/`.
fn accepted() -> Vec<(String, PathBuf, BTreeSet<String>)> {
    let mut out = Vec::new();
    let dir = root().join("src/config");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "rs"))
        .collect();
    files.sort();
    for file in files {
        let text = std::fs::read_to_string(&file).unwrap();
        let mut rest = text.as_str();
        while let Some(at) = rest.find("const ") {
            rest = &rest[at + "const ".len()..];
            let name: String = rest
                .chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect();
            let Some(body) = rest
                .strip_prefix(name.as_str())
                .and_then(|r| r.trim_start().strip_prefix(": &[&str] = &["))
            else {
                continue;
            };
            let end = body.find("];").expect("a key list ends with `];`");
            let keys = body[..end]
                .split(',')
                .map(|k| k.trim().trim_matches('"').to_string())
                .filter(|k| !k.is_empty())
                .collect();
            out.push((name, file.clone(), keys));
        }
    }
    out
}

#[test]
fn every_example_loads_through_the_real_loaders() {
    let text = reference();
    let blocks = toml_blocks(&text);
    assert!(blocks.len() >= 7, "only {} examples", blocks.len());
    let mut kinds = BTreeSet::new();
    for (line, kind, body) in &blocks {
        // Named as if it sat beside the reference: `vehicle = "truck-9500.toml"` is the
        // shipped truck.
        let path = root().join(format!("scenarios/README.md-line-{line}.toml"));
        let place = format!("scenarios/README.md:{line} (```toml {kind})");
        match kind.as_str() {
            "vehicle" => {
                parse_vehicle(body, &path).unwrap_or_else(|e| panic!("{place}: {e}"));
            }
            "scenario" => {
                parse_scenario(body, &path).unwrap_or_else(|e| panic!("{place}: {e}"));
            }
            "test" => {
                let s = parse_test_scenario(body, &path).unwrap_or_else(|e| panic!("{place}: {e}"));
                // And a bus runner would take it: its messages and signals are the DBC's.
                if let Some(why) = bench_refusal(&s) {
                    panic!("{place}: refused by the bus runners: {why}");
                }
            }
            other => panic!(
                "{place}: say which loader reads it: ```toml vehicle, ```toml scenario or \
                 ```toml test, not `{other}`"
            ),
        }
        kinds.insert(kind.clone());
    }
    assert_eq!(kinds.len(), 3, "examples of every loader: {kinds:?}");
}

#[test]
fn every_key_the_loaders_accept_is_in_the_reference_and_no_other() {
    let tables = documented(&reference());
    let table = |name: &str| -> &BTreeSet<String> {
        &tables
            .iter()
            .find(|(n, _)| n == name)
            .unwrap_or_else(|| {
                panic!("scenarios/README.md has no table of {name} (<!-- keys: {name} -->)")
            })
            .1
    };
    let lists = accepted();
    let names: Vec<&str> = lists.iter().map(|(n, _, _)| n.as_str()).collect();
    for expected in [
        "TOP_KEYS",
        "TORQUE_KEYS",
        "FUEL_KEYS",
        "BRAKE_KEYS",
        "ECU_KEYS",
        "FAULT_KEYS",
        "ASSERT_KEYS",
    ] {
        assert!(
            names.contains(&expected),
            "no {expected} in src/config: {names:?}"
        );
    }
    for (name, file, keys) in &lists {
        let doc = table(name);
        let missing: Vec<&String> = keys.difference(doc).collect();
        let extra: Vec<&String> = doc.difference(keys).collect();
        assert!(
            missing.is_empty() && extra.is_empty(),
            "{name} ({}): keys accepted but not in scenarios/README.md: {missing:?}; \
             documented but refused: {extra:?}",
            file.display()
        );
    }
    // Vehicle parameters: the keys are the fields of VehicleParams (its serde form, as the
    // loader reads them).
    let params: BTreeSet<String> = match serde_json::to_value(VehicleParams::default()) {
        Ok(serde_json::Value::Object(m)) => m.keys().cloned().collect(),
        other => panic!("VehicleParams serializes to an object, not {other:?}"),
    };
    let doc = table("VehicleParams");
    assert_eq!(
        doc, &params,
        "vehicle parameters in scenarios/README.md vs VehicleParams"
    );
    // A [vehicle] table: `file` and the vehicle parameters.
    assert_eq!(
        table("VEHICLE_TABLE"),
        &BTreeSet::from(["file".to_string()])
    );
}

#[test]
fn the_readme_links_the_reference() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let section = readme
        .split("### Scenario files")
        .nth(1)
        .expect("README.md has a Scenario files section");
    assert!(
        section
            .lines()
            .take(4)
            .any(|l| l.contains("(scenarios/README.md)")),
        "README.md's Scenario files section links scenarios/README.md"
    );
}

//! The model's statement, `src/plant/MODEL.md` (the `plant` module's doc), covers what the code
//! cites and states the figures the plant is accepted on.
//!
//! Owns three checks on that text: the `plant` module includes it as its doc; every label `Dn`
//! or `Pn` cited in a comment under `src/` (and every label of the model, D1 to D11 and P1 to
//! P10) has an entry there, a heading or a list item that begins with the label; and the
//! acceptance figures of its section 10 and the steady state of D11 are written in their
//! sections, each agreeing with what the library computes for the example vehicle. It must not
//! run the plant over time (that is `plant_acceptance`) nor read anything outside `src/`.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};

use hillsim::plant::axle_loads;
use hillsim::plant::pressure_for_torque;
use hillsim::plant::{delta, rolling_radius};
use hillsim::plant::{engine_torque, omega_from_rpm, set_speed, STALL_RPM};
use hillsim::plant::{Plant, VehicleParams};

/// The tolerance of the acceptance figures (MODEL.md section 10).
const TOL: f64 = 5e-3;

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

fn model_md() -> String {
    let path = src().join("plant").join("MODEL.md");
    fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn rs_files(dir: &Path, out: &mut Vec<PathBuf>) {
    let entries = fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    for entry in entries {
        let path = entry.expect("a directory entry").path();
        if path.is_dir() {
            rs_files(&path, out);
        } else if path.extension().is_some_and(|x| x == "rs") {
            out.push(path);
        }
    }
}

/// The comments of a Rust source (line and block comments, doc comments included), each piece
/// with the line it starts on. String and char literals are skipped, so that `//` in a string
/// starts no comment.
fn comments(text: &str) -> Vec<(usize, String)> {
    let b: Vec<char> = text.chars().collect();
    let mut out = Vec::new();
    let (mut i, mut line) = (0, 1);
    let newlines = |s: &[char]| s.iter().filter(|&&c| c == '\n').count();
    while i < b.len() {
        let c = b[i];
        let next = b.get(i + 1).copied();
        if c == '/' && next == Some('/') {
            let end = b[i..]
                .iter()
                .position(|&c| c == '\n')
                .map_or(b.len(), |n| i + n);
            out.push((line, b[i + 2..end].iter().collect()));
            i = end;
        } else if c == '/' && next == Some('*') {
            let (start, mut depth, mut j) = (i, 0usize, i);
            while j < b.len() {
                if b[j] == '/' && b.get(j + 1) == Some(&'*') {
                    depth += 1;
                    j += 2;
                } else if b[j] == '*' && b.get(j + 1) == Some(&'/') {
                    depth -= 1;
                    j += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    j += 1;
                }
            }
            out.push((line, b[start + 2..j.min(b.len())].iter().collect()));
            line += newlines(&b[start..j.min(b.len())]);
            i = j;
        } else if c == '"' {
            let mut j = i + 1;
            while j < b.len() && b[j] != '"' {
                j += if b[j] == '\\' { 2 } else { 1 };
            }
            line += newlines(&b[i..j.min(b.len())]);
            i = j + 1;
        } else if c == 'r'
            && (next == Some('"') || next == Some('#'))
            && (i == 0 || !(b[i - 1].is_alphanumeric() || b[i - 1] == '_'))
        {
            // A raw string: r"...", r#"..."#, ...
            let hashes = b[i + 1..].iter().take_while(|&&c| c == '#').count();
            if b.get(i + 1 + hashes) != Some(&'"') {
                i += 1;
                continue;
            }
            let close: Vec<char> = std::iter::once('"')
                .chain(std::iter::repeat_n('#', hashes))
                .collect();
            let body = i + 2 + hashes;
            let end = (body..b.len())
                .find(|&j| b[j..].starts_with(&close))
                .unwrap_or(b.len());
            line += newlines(&b[i..end]);
            i = end + close.len();
        } else if c == '\'' {
            // A char literal ('x', '\n', '\u{..}'), or else a lifetime or label.
            if next == Some('\\') {
                // The escaped character takes at least the one after the backslash.
                let end = b[(i + 3).min(b.len())..].iter().position(|&c| c == '\'');
                i = end.map_or(b.len(), |n| i + 3 + n + 1);
            } else if b.get(i + 2) == Some(&'\'') {
                i += 3;
            } else {
                i += 1;
            }
        } else {
            if c == '\n' {
                line += 1;
            }
            i += 1;
        }
    }
    out
}

/// The labels `D<n>` and `P<n>` in a text, as whole words.
fn labels(text: &str) -> Vec<String> {
    let c: Vec<char> = text.chars().collect();
    let word = |ch: char| ch.is_alphanumeric() || ch == '_';
    let mut out = Vec::new();
    for i in 0..c.len() {
        if !(c[i] == 'D' || c[i] == 'P') || (i > 0 && word(c[i - 1])) {
            continue;
        }
        let digits = c[i + 1..]
            .iter()
            .take_while(|ch| ch.is_ascii_digit())
            .count();
        let after = c.get(i + 1 + digits).copied();
        if digits > 0 && !after.is_some_and(word) {
            out.push(c[i..=i + digits].iter().collect());
        }
    }
    out
}

/// Every label cited in a comment under `src/`, with the places that cite it.
fn cited_labels() -> BTreeMap<String, Vec<String>> {
    let mut files = Vec::new();
    rs_files(&src(), &mut files);
    files.sort();
    let mut cited: BTreeMap<String, Vec<String>> = BTreeMap::new();
    for file in &files {
        let text = fs::read_to_string(file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
        let rel = file
            .strip_prefix(env!("CARGO_MANIFEST_DIR"))
            .unwrap_or(file);
        for (line, comment) in comments(&text) {
            for label in labels(&comment) {
                cited
                    .entry(label)
                    .or_default()
                    .push(format!("{}:{line}", rel.display()));
            }
        }
    }
    cited
}

/// The labels that have an entry in the statement: a heading whose text begins with the label
/// (`### D11: ...`), or a list item that begins with it in bold (`* **P4** ...`).
fn entries(md: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for (line, code) in marked_lines(md) {
        if code {
            continue;
        }
        let line = line.trim_start();
        let text = if let Some((_, text)) = heading(line) {
            text
        } else if let Some(item) = line
            .strip_prefix("* **")
            .or_else(|| line.strip_prefix("- **"))
        {
            match item.split_once("**") {
                Some((bold, _)) => bold,
                None => continue,
            }
        } else {
            continue;
        };
        if let Some(first) = labels(text).into_iter().next() {
            if text.starts_with(&first) {
                out.insert(first);
            }
        }
    }
    out
}

/// The lines of a Markdown text, each marked true when it belongs to a fenced code block
/// (fences included), where a `#` starts no heading.
fn marked_lines(md: &str) -> Vec<(&str, bool)> {
    let mut fenced = false;
    md.lines()
        .map(|line| {
            let fence = line.trim_start().starts_with("```");
            let code = fenced || fence;
            if fence {
                fenced = !fenced;
            }
            (line, code)
        })
        .collect()
}

/// A Markdown heading's level and text.
fn heading(line: &str) -> Option<(usize, &str)> {
    let hashes = line.chars().take_while(|&c| c == '#').count();
    let rest = &line[hashes..];
    (hashes > 0 && rest.starts_with(' ')).then(|| (hashes, rest.trim()))
}

/// The text of the section whose heading begins with `title` (its subsections included), with
/// every run of white space made one space.
fn section(md: &str, title: &str) -> String {
    let mut level = None;
    let mut body = Vec::new();
    for (line, code) in marked_lines(md) {
        let head = if code { None } else { heading(line) };
        match (head, level) {
            (Some((n, _)), Some(open)) if n <= open => break,
            (Some((n, text)), None) if text.starts_with(title) => level = Some(n),
            _ if level.is_some() => body.push(line),
            _ => {}
        }
    }
    assert!(
        level.is_some(),
        "MODEL.md has no section headed \"{title}...\""
    );
    body.join(" ")
        .split_whitespace()
        .collect::<Vec<_>>()
        .join(" ")
}

/// The numbers written in a figure, in order (`41,097` is 41097); the powers of its units
/// (`m/s^2`) are not numbers of the figure.
fn numbers(text: &str) -> Vec<f64> {
    let mut out = Vec::new();
    let mut current = String::new();
    let mut power = false;
    let chars: Vec<char> = text.chars().collect();
    for (i, &c) in chars.iter().enumerate() {
        let digit_follows = chars.get(i + 1).is_some_and(char::is_ascii_digit);
        let part = c.is_ascii_digit()
            || (c == '-' && current.is_empty() && digit_follows)
            || ((c == '.' || c == ',') && !current.is_empty() && digit_follows);
        if part {
            if current.is_empty() {
                power = i > 0 && chars[i - 1] == '^';
            }
            if c != ',' {
                current.push(c);
            }
        } else if !current.is_empty() {
            if !power {
                out.push(current.parse().expect("a number"));
            }
            current.clear();
        }
    }
    if !current.is_empty() && !power {
        out.push(current.parse().expect("a number"));
    }
    out
}

/// A figure as MODEL.md writes it, and the values the library gives for it (in the figure's
/// units, in the order the figure writes them).
struct Figure {
    text: &'static str,
    computed: Vec<f64>,
}

fn figure(text: &'static str, computed: &[f64]) -> Figure {
    Figure {
        text,
        computed: computed.to_vec(),
    }
}

fn check_figures(md: &str, title: &str, figures: &[Figure]) {
    let body = section(md, title);
    for f in figures {
        assert!(
            body.contains(f.text),
            "MODEL.md section \"{title}\" does not state the figure `{}`",
            f.text
        );
        let written = numbers(f.text);
        assert_eq!(written.len(), f.computed.len(), "numbers in `{}`", f.text);
        for (w, c) in written.iter().zip(&f.computed) {
            assert!(
                ((w - c) / c).abs() <= TOL,
                "MODEL.md writes `{}`, the library gives {c}",
                f.text
            );
        }
    }
}

#[test]
fn the_statement_is_the_plant_modules_doc() {
    let mod_rs = fs::read_to_string(src().join("plant").join("mod.rs")).expect("plant/mod.rs");
    assert!(
        mod_rs.contains("#![doc = include_str!(\"MODEL.md\")]"),
        "src/plant/mod.rs does not include MODEL.md as its doc"
    );
}

#[test]
fn every_cited_label_has_an_entry() {
    let cited = cited_labels();
    // The scanner finds what the code is known to cite (else this test would prove nothing).
    for known in ["D4", "D9", "P7", "P10"] {
        assert!(
            cited.contains_key(known),
            "no comment under src/ cites {known}?"
        );
    }
    let have = entries(&model_md());
    let model_labels = (1..=11)
        .map(|n| format!("D{n}"))
        .chain((1..=10).map(|n| format!("P{n}")));
    let mut missing = Vec::new();
    for label in model_labels {
        if !have.contains(&label) {
            missing.push(format!("{label} (a label of the model)"));
        }
    }
    for (label, places) in &cited {
        if !have.contains(label) {
            missing.push(format!("{label} (cited at {})", places.join(", ")));
        }
    }
    assert!(
        missing.is_empty(),
        "labels without an entry in src/plant/MODEL.md:\n  {}",
        missing.join("\n  ")
    );
}

#[test]
fn the_acceptance_figures_are_stated() {
    let p = VehicleParams::default();
    let plant = Plant::new(p.clone()).expect("the example vehicle");
    let rest = plant.outputs();
    let (sin_a, cos_a) = p.alpha().sin_cos();
    let grade = p.weight() * sin_a;
    let m_fw0 = rest.r_zw * p.a_fw;
    let hold = grade * p.r_dh;
    let stop = |m_k: f64| m_k / (p.c_t * p.r_dw) * 1e3;
    // Rolling (d = 0) with the brake released: the equation of motion in ROLL, direction s.
    let rolling = axle_loads(&p, sin_a, cos_a, 0.0, 0.0);
    let roll_accel = |m_k: f64, s: f64, c_l: f64| {
        let r_kw = rolling_radius(&p, m_k, s);
        let f_h = -s * rolling.rear * p.a_fh / p.r_dh;
        let force = (m_k - s * rolling.front * p.a_fw) / p.r_dw - grade + f_h;
        force / (delta(&p, r_kw, c_l, 1.0) * p.m_a)
    };
    let figures = [
        figure("8.09 mm", &[p.static_deformation() * 1e3]),
        figure("41,097 N", &[rest.r_zw]),
        figure("50,682 N", &[rest.r_zh]),
        figure("184.9 N m", &[m_fw0]),
        figure("8,100 N m", &[plant.m_k_roll()]),
        figure("7,687 N m", &[hold]),
        figure("2.32 bar", &[pressure_for_torque(&p, hold)]),
        figure(
            "7.17 to 7.56 mm",
            &[stop(7000.0 - m_fw0), stop(7000.0 + m_fw0)],
        ),
        figure("0.186 m/s^2", &[roll_accel(9000.0, 1.0, 0.0)]),
        figure("0.096 m/s^2", &[roll_accel(9000.0, 1.0, 1.0)]),
        figure("-0.677 m/s^2", &[roll_accel(4000.0, -1.0, 0.0)]),
    ];
    check_figures(&model_md(), "10. Acceptance figures", &figures);
}

#[test]
fn the_steady_state_of_a_locked_clutch_is_stated() {
    let p = VehicleParams::default();
    let m_k_roll = Plant::new(p.clone())
        .expect("the example vehicle")
        .m_k_roll();
    let r_kw = rolling_radius(&p, m_k_roll, 1.0);
    // The engine speed at which the governor gives the torque that rolls the truck on, found
    // on the library's governor by bisection.
    let steady_rpm = |h: f64| {
        let (mut lo, mut hi) = (STALL_RPM, set_speed(h));
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if engine_torque(h, mid) * p.u_tr * p.eta_tr > m_k_roll {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    };
    let speed = |n: f64| omega_from_rpm(n) * r_kw / p.u_tr;
    let (n15, n40) = (steady_rpm(0.15), steady_rpm(0.40));
    let figures = [
        figure("914.9 rpm", &[n15]),
        figure("1.099 m/s", &[speed(n15)]),
        figure("1402.4 rpm", &[n40]),
        figure("1.684 m/s", &[speed(n40)]),
    ];
    check_figures(&model_md(), "D11", &figures);
}

#[test]
fn the_readers_find_what_they_look_for() {
    let code = "let s = \"// D98 \\\" D97\"; // D1 here\n/* P2 /* P3 */ */ let c = '\"'; let q = '\\''; // P4\n";
    let found: Vec<(usize, Vec<String>)> = comments(code)
        .into_iter()
        .map(|(line, text)| (line, labels(&text)))
        .collect();
    assert_eq!(
        found,
        vec![
            (1, vec!["D1".to_string()]),
            (2, vec!["P2".to_string(), "P3".to_string()]),
            (2, vec!["P4".to_string()]),
        ]
    );
    assert_eq!(labels("D2, xD3, D4a, (P10)."), vec!["D2", "P10"]);
    let md = "# T\n## 1. A\nx 1.5 m\n### D7: sub\ny\n```text\n# P9 code\n```\n## 2. B\nz\n\
              * **P5** item\n- **D6** other\n* P8 not bold\n";
    assert_eq!(
        section(md, "1. A"),
        "x 1.5 m ### D7: sub y ```text # P9 code ```"
    );
    assert_eq!(section(md, "D7"), "y ```text # P9 code ```");
    let e: Vec<String> = entries(md).into_iter().collect();
    assert_eq!(e, vec!["D6", "D7", "P5"]);
    assert_eq!(numbers("7.17 to 7.56 mm"), vec![7.17, 7.56]);
    assert_eq!(numbers("-0.677 m/s^2"), vec![-0.677]);
    assert_eq!(numbers("41,097 N / 50,682 N"), vec![41097.0, 50682.0]);
}

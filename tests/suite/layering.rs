//! The library's layers hold: no module uses a module above it, and the files of one module do
//! not import each other in a circle.
//!
//! The layers are the numbered list under "# Layers" in `src/lib.rs`'s doc, bottom up; this test
//! reads them from there, so the doc and the check cannot drift apart. Arrows are the paths the
//! code names (`crate::m::...`, `use crate::{a, b::c}`, `super::x` in a module's file), read from
//! the source with comments and string literals left out. Inside a module, a path to an item the
//! module's `mod.rs` re-exports counts as an arrow to the file that defines it.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// The numbered list of `src/lib.rs`'s "# Layers" section: module names, bottom first.
fn layers(lib_rs: &str) -> Vec<String> {
    let mut in_section = false;
    let mut names = Vec::new();
    for line in lib_rs.lines().skip_while(|l| l.starts_with("#![")) {
        let Some(doc) = line.strip_prefix("//!") else {
            break;
        };
        let doc = doc.trim();
        if doc.starts_with('#') {
            in_section = doc == "# Layers";
            continue;
        }
        if !in_section {
            continue;
        }
        let Some((number, rest)) = doc.split_once(". `") else {
            continue;
        };
        if number.parse::<u32>().is_err() {
            continue;
        }
        let name = rest.split('`').next().unwrap_or_default();
        names.push(name.to_string());
    }
    names
}

/// The source with comments, string and char literals blanked out (lines kept, so the
/// positions in messages stay right).
fn code_only(text: &str) -> String {
    let b = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if c == b'/' && b.get(i + 1) == Some(&b'/') {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if c == b'/' && b.get(i + 1) == Some(&b'*') {
            let mut depth = 0;
            while i < b.len() {
                if b[i] == b'/' && b.get(i + 1) == Some(&b'*') {
                    depth += 1;
                    i += 2;
                } else if b[i] == b'*' && b.get(i + 1) == Some(&b'/') {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    if b[i] == b'\n' {
                        out.push('\n');
                    }
                    i += 1;
                }
            }
        } else if c == b'r'
            && (b.get(i + 1) == Some(&b'"') || b.get(i + 1) == Some(&b'#'))
            && !ident_byte_before(b, i)
        {
            // Raw string r"..." or r#"..."#.
            let mut j = i + 1;
            let mut hashes = 0;
            while b.get(j) == Some(&b'#') {
                hashes += 1;
                j += 1;
            }
            if b.get(j) != Some(&b'"') {
                out.push(c as char);
                i += 1;
                continue;
            }
            j += 1;
            loop {
                if j >= b.len() {
                    break;
                }
                if b[j] == b'"' && (0..hashes).all(|k| b.get(j + 1 + k) == Some(&b'#')) {
                    j += 1 + hashes;
                    break;
                }
                if b[j] == b'\n' {
                    out.push('\n');
                }
                j += 1;
            }
            out.push_str("\"\"");
            i = j;
        } else if c == b'"' {
            i += 1;
            while i < b.len() && b[i] != b'"' {
                if b[i] == b'\\' {
                    i += 1;
                }
                if i < b.len() && b[i] == b'\n' {
                    out.push('\n');
                }
                i += 1;
            }
            i += 1;
            out.push_str("\"\"");
        } else if c == b'\'' {
            // A char literal ('x', '\n', '\u{..}') or a lifetime ('a): blank only the former.
            let end = if b.get(i + 1) == Some(&b'\\') {
                b[i + 2..]
                    .iter()
                    .position(|&x| x == b'\'')
                    .map(|p| i + 2 + p)
            } else if b.get(i + 2) == Some(&b'\'') {
                Some(i + 2)
            } else {
                None
            };
            match end {
                Some(e) => {
                    out.push_str("' '");
                    i = e + 1;
                }
                None => {
                    out.push('\'');
                    i += 1;
                }
            }
        } else {
            // Copy one whole UTF-8 character.
            let len = utf8_len(c);
            out.push_str(&text[i..i + len]);
            i += len;
        }
    }
    out
}

fn ident_byte_before(b: &[u8], i: usize) -> bool {
    i > 0 && (b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_')
}

fn utf8_len(first: u8) -> usize {
    match first {
        0xF0..=0xFF => 4,
        0xE0..=0xEF => 3,
        0xC0..=0xDF => 2,
        _ => 1,
    }
}

/// One path as the code names it: the segments after its root (`crate` or `super`), with the
/// line it stands on. Brace groups (`crate::{a::b, c}`) are expanded, one path a member.
#[derive(Debug, Clone)]
struct NamedPath {
    root: &'static str,
    segments: Vec<String>,
    line: usize,
    /// Inside an inline `mod x { ... }` of the file (a `super::` there names the file itself).
    in_inline_mod: bool,
    /// Inside a `#[cfg(test)]` inline module (unit tests: fixtures may come from anywhere in
    /// their module, so the circle check leaves these out; the layer check does not).
    in_test_mod: bool,
}

fn is_ident_byte(c: u8) -> bool {
    c.is_ascii_alphanumeric() || c == b'_'
}

fn paths(code: &str) -> Vec<NamedPath> {
    let b = code.as_bytes();
    let mut found = Vec::new();
    // Brace depth, and the depths at which inline modules were opened.
    let mut depth = 0usize;
    let mut inline_mods: Vec<(usize, bool)> = Vec::new();
    let mut pending_mod: Option<bool> = None;
    let mut line = 1;
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        match c {
            b'\n' => line += 1,
            b'{' => {
                depth += 1;
                if let Some(is_test) = pending_mod.take() {
                    inline_mods.push((depth, is_test));
                }
            }
            b'}' => {
                if inline_mods.last().map(|m| m.0) == Some(depth) {
                    inline_mods.pop();
                }
                depth = depth.saturating_sub(1);
            }
            b';' => pending_mod = None,
            _ => {}
        }
        if is_ident_byte(c) && (i == 0 || !is_ident_byte(b[i - 1])) {
            let start = i;
            while i < b.len() && is_ident_byte(b[i]) {
                i += 1;
            }
            let word = &code[start..i];
            if word == "mod" {
                let before = code[..start].trim_end();
                pending_mod = Some(before.ends_with("#[cfg(test)]"));
                continue;
            }
            let root = match word {
                "crate" => "crate",
                "super" => "super",
                _ => continue,
            };
            // Not a path segment of something longer (`a::crate` does not occur; `x.super` neither).
            if start >= 2 && &code[start - 2..start] == "::" {
                continue;
            }
            let mut members = Vec::new();
            let end = read_path_tail(code, i, Vec::new(), &mut members);
            for segments in members {
                found.push(NamedPath {
                    root,
                    segments,
                    line,
                    in_inline_mod: !inline_mods.is_empty(),
                    in_test_mod: inline_mods.iter().any(|m| m.1),
                });
            }
            // Count the lines the path spanned (brace groups may span several).
            line += code[i..end].matches('\n').count();
            i = end;
            continue;
        }
        i += 1;
    }
    found
}

/// Reads `::seg::seg` or `::{a, b::c}` after a path's root at `i`; pushes every complete path
/// into `out` and returns where it ended.
fn read_path_tail(
    code: &str,
    mut i: usize,
    prefix: Vec<String>,
    out: &mut Vec<Vec<String>>,
) -> usize {
    let b = code.as_bytes();
    let mut segments = prefix;
    loop {
        let mut j = i;
        while j < b.len() && b[j].is_ascii_whitespace() {
            j += 1;
        }
        if !code[j..].starts_with("::") {
            out.push(segments);
            return i;
        }
        j += 2;
        while j < b.len() && b[j].is_ascii_whitespace() {
            j += 1;
        }
        if b.get(j) == Some(&b'{') {
            j += 1;
            loop {
                while j < b.len() && (b[j].is_ascii_whitespace() || b[j] == b',') {
                    j += 1;
                }
                if j >= b.len() || b[j] == b'}' {
                    return j + 1;
                }
                let start = j;
                while j < b.len() && (is_ident_byte(b[j]) || b[j] == b'*') {
                    j += 1;
                }
                let mut member = segments.clone();
                member.push(code[start..j].to_string());
                j = read_path_tail(code, j, member, out);
                // Skip `as Name` up to the next separator.
                while j < b.len() && b[j] != b',' && b[j] != b'}' {
                    j += 1;
                }
            }
        }
        let start = j;
        while j < b.len() && (is_ident_byte(b[j]) || b[j] == b'*') {
            j += 1;
        }
        if start == j {
            out.push(segments);
            return i;
        }
        segments.push(code[start..j].to_string());
        i = j;
    }
}

/// A source file of the library: its top-level module and, for a file inside a module's folder,
/// its name there (`None` for the module's `mod.rs` or a single-file module).
struct SourceFile {
    path: PathBuf,
    module: String,
    file: Option<String>,
    code: String,
}

fn source_files() -> Vec<SourceFile> {
    let mut files = Vec::new();
    let root = src();
    for entry in fs::read_dir(&root).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        if path.is_dir() {
            if name == "cli" {
                continue; // the binary's, above every layer
            }
            collect_module(&path, &name, &mut files);
        } else if let Some(stem) = name.strip_suffix(".rs") {
            if stem == "lib" || stem == "main" {
                continue;
            }
            files.push(read_source(path.clone(), stem.to_string(), None));
        }
    }
    files
}

fn collect_module(dir: &Path, module: &str, files: &mut Vec<SourceFile>) {
    for entry in fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            collect_module(&path, module, files);
            continue;
        }
        let Some(stem) = path.file_stem().map(|s| s.to_string_lossy().to_string()) else {
            continue;
        };
        if path.extension().is_none_or(|e| e != "rs") {
            continue;
        }
        let file = (stem != "mod").then_some(stem);
        files.push(read_source(path, module.to_string(), file));
    }
}

fn read_source(path: PathBuf, module: String, file: Option<String>) -> SourceFile {
    let text = fs::read_to_string(&path).unwrap();
    SourceFile {
        path,
        module,
        file,
        code: code_only(&text),
    }
}

/// For each module, which file defines each name its `mod.rs` re-exports (`pub use x::A`).
fn reexports(files: &[SourceFile]) -> BTreeMap<String, BTreeMap<String, String>> {
    let mut map: BTreeMap<String, BTreeMap<String, String>> = BTreeMap::new();
    for f in files.iter().filter(|f| f.file.is_none()) {
        let names = map.entry(f.module.clone()).or_default();
        for stmt in f.code.split(';') {
            let stmt = stmt.trim();
            let Some(rest) = stmt
                .strip_prefix("pub use ")
                .or_else(|| stmt.strip_prefix("pub(crate) use "))
            else {
                continue;
            };
            // `child::{A, B as C}` or `child::A` (paths rooted at `self::` too).
            let rest = rest.trim_start_matches("self::");
            let Some((child, items)) = rest.split_once("::") else {
                continue;
            };
            let items = items.trim().trim_start_matches('{').trim_end_matches('}');
            for item in items.split(',') {
                let item = item.trim();
                let exported = item.rsplit(" as ").next().unwrap_or(item).trim();
                let exported = exported.rsplit("::").next().unwrap_or(exported);
                if !exported.is_empty() {
                    names.insert(exported.to_string(), child.trim().to_string());
                }
            }
        }
    }
    map
}

/// Files of the module `module` (names without `.rs`).
fn module_files(files: &[SourceFile], module: &str) -> BTreeSet<String> {
    files
        .iter()
        .filter(|f| f.module == module)
        .filter_map(|f| f.file.clone())
        .collect()
}

#[test]
fn the_layers_are_listed_and_every_module_is_in_them() {
    let lib = fs::read_to_string(src().join("lib.rs")).unwrap();
    let order = layers(&lib);
    assert!(order.len() >= 5, "src/lib.rs lists no layers: {order:?}");
    let modules: BTreeSet<String> = source_files().into_iter().map(|f| f.module).collect();
    let listed: BTreeSet<String> = order.iter().cloned().collect();
    let missing: Vec<_> = modules.difference(&listed).collect();
    assert!(
        missing.is_empty(),
        "modules of src/ not in src/lib.rs's layers: {missing:?}"
    );
    let absent: Vec<_> = listed.difference(&modules).collect();
    assert!(
        absent.is_empty(),
        "layers of src/lib.rs with no module in src/: {absent:?}"
    );
}

#[test]
fn no_module_uses_a_module_above_it() {
    let lib = fs::read_to_string(src().join("lib.rs")).unwrap();
    let order = layers(&lib);
    let rank: BTreeMap<&str, usize> = order
        .iter()
        .enumerate()
        .map(|(i, m)| (m.as_str(), i))
        .collect();
    let mut upward = Vec::new();
    for f in source_files() {
        let Some(&own) = rank.get(f.module.as_str()) else {
            continue; // reported by the test above
        };
        for p in paths(&f.code).into_iter().filter(|p| p.root == "crate") {
            let Some(target) = p.segments.first() else {
                continue;
            };
            if let Some(&other) = rank.get(target.as_str()) {
                if other > own {
                    upward.push(format!(
                        "{}:{}: `{}` (layer {}) uses `{}` (layer {})",
                        f.path
                            .strip_prefix(src().parent().unwrap())
                            .unwrap()
                            .display(),
                        p.line,
                        f.module,
                        own + 1,
                        target,
                        other + 1
                    ));
                }
            }
        }
    }
    upward.dedup();
    assert!(
        upward.is_empty(),
        "arrows that run upwards:\n{}",
        upward.join("\n")
    );
}

#[test]
fn no_circle_between_the_files_of_a_module() {
    let files = source_files();
    let reexports = reexports(&files);
    // Edges file -> file within each module.
    let mut edges: BTreeMap<(String, String), BTreeSet<String>> = BTreeMap::new();
    for f in &files {
        let Some(own) = &f.file else {
            continue;
        };
        let siblings = module_files(&files, &f.module);
        let faces = reexports.get(&f.module);
        for p in paths(&f.code).into_iter().filter(|p| !p.in_test_mod) {
            let tail: &[String] = match p.root {
                "super" if !p.in_inline_mod => &p.segments,
                "crate" if p.segments.first() == Some(&f.module) => &p.segments[1..],
                _ => continue,
            };
            let Some(first) = tail.first() else {
                continue;
            };
            let target = if siblings.contains(first) {
                Some(first.clone())
            } else {
                faces.and_then(|m| m.get(first)).cloned()
            };
            if let Some(target) = target.filter(|t| t != own) {
                edges
                    .entry((f.module.clone(), own.clone()))
                    .or_default()
                    .insert(target);
            }
        }
    }
    let mut found = Vec::new();
    for module in files
        .iter()
        .map(|f| f.module.clone())
        .collect::<BTreeSet<_>>()
    {
        let graph: BTreeMap<String, BTreeSet<String>> = edges
            .iter()
            .filter(|((m, _), _)| *m == module)
            .map(|((_, file), to)| (file.clone(), to.clone()))
            .collect();
        for group in circles(&graph) {
            found.push(format!("src/{module}/: {}", group.join(", ")));
        }
    }
    assert!(
        found.is_empty(),
        "files that import each other in a circle:\n{}",
        found.join("\n")
    );
}

/// The groups of files that import each other in a circle (the strongly connected components
/// of more than one file), each sorted.
fn circles(graph: &BTreeMap<String, BTreeSet<String>>) -> Vec<Vec<String>> {
    // Kosaraju: finish order on the graph, then components on the reversed graph.
    let nodes: BTreeSet<&String> = graph.keys().chain(graph.values().flatten()).collect();
    fn finish<'a>(
        n: &'a String,
        graph: &'a BTreeMap<String, BTreeSet<String>>,
        seen: &mut BTreeSet<&'a String>,
        order: &mut Vec<&'a String>,
    ) {
        if !seen.insert(n) {
            return;
        }
        for m in graph.get(n).into_iter().flatten() {
            finish(m, graph, seen, order);
        }
        order.push(n);
    }
    let mut seen = BTreeSet::new();
    let mut order = Vec::new();
    for n in &nodes {
        finish(n, graph, &mut seen, &mut order);
    }
    let mut reversed: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (a, to) in graph {
        for b in to {
            reversed.entry(b.clone()).or_default().insert(a.clone());
        }
    }
    let mut assigned = BTreeSet::new();
    let mut groups = Vec::new();
    for n in order.into_iter().rev() {
        if assigned.contains(n) {
            continue;
        }
        let mut group = Vec::new();
        let mut stack = vec![n.clone()];
        while let Some(m) = stack.pop() {
            if !assigned.insert(m.clone()) {
                continue;
            }
            stack.extend(reversed.get(&m).into_iter().flatten().cloned());
            group.push(m);
        }
        if group.len() > 1 {
            group.sort();
            groups.push(group);
        }
    }
    groups.sort();
    groups
}

// The reader itself, on small sources: each case would let a real arrow through, or invent one,
// if the reader were wrong.

#[test]
fn the_reader_sees_grouped_and_nested_paths() {
    let code = code_only(
        "use crate::{bus::Frame, codec::{load, Database}, plant};\nfn f() { crate::rt::x(); }",
    );
    let found: Vec<String> = paths(&code).iter().map(|p| p.segments.join("::")).collect();
    assert_eq!(
        found,
        [
            "bus::Frame",
            "codec::load",
            "codec::Database",
            "plant",
            "rt::x"
        ]
    );
}

#[test]
fn the_reader_skips_comments_strings_and_sees_lines() {
    let code = code_only(
        "// crate::report::x\n/* crate::node */ let s = \"crate::testing\";\nlet r = r#\"crate::sim\"#;\nuse crate::plant;",
    );
    let found: Vec<(String, usize)> = paths(&code)
        .iter()
        .map(|p| (p.segments.join("::"), p.line))
        .collect();
    assert_eq!(found, [("plant".to_string(), 4)]);
}

#[test]
fn super_inside_an_inline_module_names_the_file_itself() {
    let code = code_only(
        "use super::a::X;\n#[cfg(test)]\nmod tests {\n    use super::*;\n}\nuse super::b;",
    );
    let found: Vec<(String, bool)> = paths(&code)
        .iter()
        .map(|p| (p.segments.join("::"), p.in_inline_mod))
        .collect();
    assert_eq!(
        found,
        [
            ("a::X".to_string(), false),
            ("*".to_string(), true),
            ("b".to_string(), false)
        ]
    );
}

#[test]
fn a_circle_is_found_and_a_chain_is_not() {
    let g = |edges: &[(&str, &str)]| {
        let mut m: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
        for (a, b) in edges {
            m.entry(a.to_string()).or_default().insert(b.to_string());
        }
        m
    };
    assert!(circles(&g(&[("a", "b"), ("b", "c"), ("a", "c")])).is_empty());
    assert_eq!(
        circles(&g(&[
            ("a", "b"),
            ("b", "c"),
            ("c", "a"),
            ("c", "d"),
            ("d", "e"),
            ("e", "d")
        ])),
        [vec!["a", "b", "c"], vec!["d", "e"]]
    );
}

#[test]
fn the_layer_list_is_read_from_the_doc() {
    let lib = "//! intro\n//!\n//! # Layers\n//!\n//! 1. `time`: a\n//! 2. `plant`: b\n//!\n//! # Other\n//! 3. `nope`\n";
    assert_eq!(layers(lib), ["time", "plant"]);
}

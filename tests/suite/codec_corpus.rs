//! Every file of `../shared/dbc-corpus/cantools/` loads, or is refused with a clear error
//! (file:line:column and what was expected); none panics.

use crate::codec_common;

use std::path::PathBuf;

use hillsim::codec::load_file;

/// Files refused, each with why. Everything else must load.
/// cantools refuses both too; `can-dbc` alone would silently truncate the standard ID.
const REFUSED: &[(&str, &str)] = &[
    (
        "issue_199.dbc",
        "standard frame ID 0x10630000 has more than 11 bits",
    ),
    (
        "issue_199_extended.dbc",
        "extended frame ID 0x7FFFFFFF has more than 29 bits",
    ),
];

#[test]
fn every_corpus_file_loads_or_is_refused_clearly() {
    let Some(dir) = codec_common::corpus_dir(module_path!(), "the corpus test") else {
        return;
    };
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("dbc")))
        .collect();
    files.sort();
    assert!(files.len() > 50, "corpus looks incomplete: {}", files.len());
    let mut failures = Vec::new();
    for f in &files {
        let name = f.file_name().unwrap().to_string_lossy().to_string();
        let result = std::panic::catch_unwind(|| load_file(f));
        let expected_refusal = REFUSED.iter().find(|(n, _)| *n == name);
        match (result, expected_refusal) {
            (Err(_), _) => failures.push(format!("{name}: PANICKED")),
            (Ok(Ok(db)), None) => {
                eprintln!(
                    "{name}: loaded, {} messages, {} warnings",
                    db.messages.len(),
                    db.warnings.len()
                );
            }
            (Ok(Ok(_)), Some((_, why))) => failures.push(format!(
                "{name}: expected to be refused ({why}) but it loaded"
            )),
            (Ok(Err(e)), Some(_)) => {
                eprintln!("{name}: refused as expected: {e}");
                let why = expected_refusal.unwrap().1;
                assert!(e.message.contains(why), "{name}: {e} should say {why}");
                assert!(e.line().unwrap() >= 1 && e.col().unwrap() >= 1, "{e}");
                assert!(e.to_string().starts_with(&f.display().to_string()), "{e}");
            }
            (Ok(Err(e)), None) => failures.push(format!("{name}: unexpectedly refused: {e}")),
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

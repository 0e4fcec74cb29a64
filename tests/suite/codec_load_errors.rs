//! Load errors carry file, line and column and say what was expected; dubious content loads
//! with warnings; Windows-1252 text is read.

use hillsim::codec::WarningKind;
use hillsim::codec::{load_file, load_str};

const GOOD_HEAD: &str = "VERSION \"\"\n\nBU_: A B\n\n";

#[test]
fn syntax_error_names_line_column_and_expectation() {
    let text = format!("{GOOD_HEAD}BO_ 100 Msg: 8 A\n SG_ Sig : 0|8@1+ (1,0) [0|255 \"\" B\n");
    let e = load_str(&text, "bad.dbc").unwrap_err();
    assert_eq!(
        (e.path.to_str().unwrap(), e.line().unwrap()),
        ("bad.dbc", 6),
        "{e}"
    );
    assert!(e.col().unwrap() > 1, "{e}");
    assert!(e.message.contains("expected"), "{e}");
    assert!(e.to_string().starts_with("bad.dbc:6:"), "{e}");
}

#[test]
fn semantic_errors_are_located_at_their_line() {
    let text = format!("{GOOD_HEAD}BO_ 100 Msg: 8 A\n SG_ Sig : 0|0@1+ (1,0) [0|255] \"\" B\n");
    let e = load_str(&text, "zero.dbc").unwrap_err();
    assert_eq!(e.line().unwrap(), 6, "{e}");
    assert!(e.message.contains("size 0 bits, expected 1 to 64"), "{e}");
    let text = format!("{GOOD_HEAD}BO_ 4096 Msg: 8 A\n SG_ Sig : 0|8@1+ (1,0) [0|255] \"\" B\n");
    let e = load_str(&text, "id.dbc").unwrap_err();
    assert_eq!((e.line().unwrap(), e.col().unwrap()), (5, 5), "{e}");
    assert!(e.message.contains("more than 11 bits"), "{e}");
}

#[test]
fn missing_file_is_an_error_naming_it() {
    let e = load_file("/nonexistent/x.dbc").unwrap_err();
    assert!(e.to_string().contains("/nonexistent/x.dbc"), "{e}");
}

#[test]
fn dubious_content_loads_with_one_warning_each() {
    let text = format!(
        "{GOOD_HEAD}BO_ 100 Msg: 2 A\n SG_ A : 0|8@1+ (1,0) [0|255] \"\" B\n SG_ B : 4|8@1+ (1,0) [0|255] \"\" B\n SG_ C : 16|8@1+ (1,0) [0|255] \"\" B\n SG_ D : 12|2@1+ (1,0) [3|1] \"\" B\n"
    );
    let db = load_str(&text, "dubious.dbc").unwrap();
    let kinds: Vec<_> = db
        .warnings
        .iter()
        .map(|w| (w.kind, w.signal.clone()))
        .collect();
    assert!(
        kinds.contains(&(WarningKind::Overlap, Some("A".into()))),
        "{kinds:?}"
    );
    assert!(
        kinds.contains(&(WarningKind::PastLength, Some("C".into()))),
        "{kinds:?}"
    );
    assert!(
        kinds.contains(&(WarningKind::MinAboveMax, Some("D".into()))),
        "{kinds:?}"
    );
    // Nothing else (D, bits 12-13, is clear of B, bits 4-11).
    assert_eq!(db.warnings.len(), 3, "{:?}", db.warnings);
}

#[test]
fn multiplexed_signals_of_different_values_do_not_count_as_overlapping() {
    let text = format!(
        "{GOOD_HEAD}BO_ 100 Msg: 8 A\n SG_ Mux M : 0|8@1+ (1,0) [0|255] \"\" B\n SG_ X m0 : 8|8@1+ (1,0) [0|255] \"\" B\n SG_ Y m1 : 8|8@1+ (1,0) [0|255] \"\" B\n"
    );
    let db = load_str(&text, "mux.dbc").unwrap();
    assert!(db.warnings.is_empty(), "{:?}", db.warnings);
    let m = &db.messages[0];
    let mut seen = Vec::new();
    m.decode(&[1, 42, 0, 0, 0, 0, 0, 0], |i, v| {
        seen.push((m.signals[i].name.clone(), v))
    })
    .unwrap();
    assert_eq!(
        seen,
        vec![("Mux".to_string(), 1.0), ("Y".to_string(), 42.0)]
    );
    // Value 2 selects nothing: an error, as in cantools.
    assert!(m.decode(&[2, 0, 0, 0, 0, 0, 0, 0], |_, _| {}).is_err());
}

#[test]
fn windows_1252_text_is_decoded() {
    let mut bytes =
        format!("{GOOD_HEAD}BO_ 100 Msg: 8 A\n SG_ T : 0|8@1+ (1,0) [0|255] \"").into_bytes();
    bytes.push(0xB0); // degree sign in Windows-1252
    bytes.extend_from_slice(b"C\" B\n");
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("cp.dbc");
    std::fs::write(&p, &bytes).unwrap();
    let db = load_file(&p).unwrap();
    assert_eq!(db.messages[0].signals[0].unit, "\u{b0}C");
}

//! Fuzz target: arbitrary bytes as a DBC file. Loading must return a database or an error,
//! never panic or hang; whatever loads must then encode and decode frames made of the same
//! bytes without panicking.

#![no_main]

use hillsim::codec::decode_text;
use hillsim::codec::{load_str, EncodeMode};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let text = decode_text(data);
    let Ok(db) = load_str(&text, "fuzz.dbc") else {
        return;
    };
    let mut out = [0u8; 64];
    for m in &db.messages {
        let _ = m.decode(data, |_, v| {
            std::hint::black_box(v);
        });
        let _ = m.encode(&mut out, EncodeMode::Saturate, |i| {
            Some(i as f64 * 1.5 - 3.0)
        });
        let _ = m.encode(&mut out, EncodeMode::Strict, |i| {
            data.get(i).map(|b| f64::from(*b))
        });
    }
});

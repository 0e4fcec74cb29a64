//! Fuzz target: arbitrary frames against fixed databases (dbc/hillsim.dbc, and a file with
//! simple and extended multiplexing, Motorola, signed, float and 64-bit signals). The first
//! byte picks the message, the rest is the frame: decoding must return values or an error,
//! never panic; the binding's input path and encoding of the decoded values must not panic.
//! A frame that decodes must round-trip: decoding the frame that its decoded values encode to
//! gives the same values, bit for bit, for every signal whose raw value an f64 holds exactly
//! (floats, and integers of up to 52 bits; wider integers lose low digits through f64 today).

#![no_main]

use std::sync::OnceLock;

use hillsim::codec::ResolvedBinding;
use hillsim::codec::{
    builtin_database, load_str, Binding, BindingSpec, Database, EncodeMode, Message, Signal,
    ValueKind,
};
use libfuzzer_sys::fuzz_target;

const MUX_DBC: &str = r#"VERSION ""
BU_: A B
BO_ 100 Simple: 8 A
 SG_ Mux M : 0|4@1+ (1,0) [0|15] "" B
 SG_ X m0 : 8|16@0- (0.5,-3) [0|0] "" B
 SG_ Y m1 : 8|32@1- (1,0) [0|0] "" B
 SG_ F m2 : 8|32@1- (1,0) [0|0] "" B
BO_ 2147484672 Extended: 64 A
 SG_ Top M : 0|8@1+ (1,0) [0|0] "" B
 SG_ Sub m1M : 8|8@1+ (1,0) [0|0] "" B
 SG_ Leaf m3 : 16|64@1+ (1e-3,0) [0|0] "" B
 SG_ Dbl : 100|64@0- (1,0) [0|0] "" B
SIG_VALTYPE_ 100 F : 1;
SG_MUL_VAL_ 2147484672 Sub Top 1-1;
SG_MUL_VAL_ 2147484672 Leaf Sub 3-3, 5-9;
"#;

fn dbs() -> &'static (Database, Database, ResolvedBinding) {
    static DBS: OnceLock<(Database, Database, ResolvedBinding)> = OnceLock::new();
    DBS.get_or_init(|| {
        let builtin = builtin_database();
        let binding = Binding::resolve(&builtin, &BindingSpec::builtin()).unwrap();
        (builtin, load_str(MUX_DBC, "mux.dbc").unwrap(), binding)
    })
}

/// Whether an f64 holds every raw value of the signal exactly.
fn exact_in_f64(s: &Signal) -> bool {
    matches!(s.kind, ValueKind::Float32 | ValueKind::Float64) || s.size <= 52
}

/// Decoding `frame` (encoded from `values`) gives `values` again, bit for bit, for the signals
/// whose raw values an f64 holds exactly.
fn assert_round_trip(m: &Message, values: &[Option<f64>], frame: &[u8]) {
    let mut again = vec![None; m.signals.len()];
    m.decode(frame, |i, v| again[i] = Some(v))
        .unwrap_or_else(|e| panic!("{}: the re-encoded frame does not decode: {e}", m.name));
    for (i, s) in m.signals.iter().enumerate() {
        if !exact_in_f64(s) {
            continue;
        }
        let (a, b) = (values[i].map(f64::to_bits), again[i].map(f64::to_bits));
        assert_eq!(
            a, b,
            "{}.{}: decoded {:?}, re-encoded and decoded {:?}",
            m.name, s.name, values[i], again[i]
        );
    }
}

fuzz_target!(|data: &[u8]| {
    let Some((&pick, frame)) = data.split_first() else {
        return;
    };
    let (builtin, mux, binding) = dbs();
    let all: Vec<_> = builtin.messages.iter().chain(mux.messages.iter()).collect();
    let m = all[pick as usize % all.len()];
    let mut values = vec![None; m.signals.len()];
    if m.decode(frame, |i, v| values[i] = Some(v)).is_ok() {
        let mut out = [0u8; 64];
        let _ = m.encode(&mut out, EncodeMode::Strict, |i| values[i]);
        let n = m
            .encode(&mut out, EncodeMode::Saturate, |i| values[i])
            .expect("saturating encoding of decoded values cannot fail");
        assert_round_trip(m, &values, &out[..n]);
    }
    let _ = binding.decode_input(m.id, frame, |p, v| {
        std::hint::black_box((p, v));
    });
    for out in binding.output_messages() {
        let mut buf = [0u8; 64];
        let x = f64::from_le_bytes(
            frame
                .get(..8)
                .and_then(|b| b.try_into().ok())
                .unwrap_or([0; 8]),
        );
        out.encode(&mut buf, &|_| x);
    }
});

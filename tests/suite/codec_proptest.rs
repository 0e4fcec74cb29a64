//! Property tests over random signal layouts: 1 to 64 bits, both byte orders, signed and
//! unsigned integers, 32- and 64-bit floats, random factor and offset.
//!
//! Each case writes a one-signal DBC file, loads it through the real loader, and checks that
//! encoding then decoding returns the value within half a step of the factor (floats: exactly,
//! after rounding to the float's precision), and that the bits land where an independent
//! bit-by-bit placement puts them. In 8-byte messages (the compiled word steps of classic
//! frames) decoding and saturating encoding must agree bit for bit with the general path of
//! `Signal` (`bits`, `physical`, `encode_saturating`), for any frame and any value, NaN and
//! out-of-range values included.

use hillsim::codec::{load_str, EncodeMode, ValueKind};
use proptest::prelude::*;

#[derive(Debug, Clone)]
struct Case {
    size: u32,
    intel: bool,
    kind: ValueKind,
    /// Network-order (MSB-first) position for Motorola, LSB position for Intel.
    pos: u32,
    factor: f64,
    offset: f64,
    /// Fraction of the raw range for integers, the value itself for floats.
    u: f64,
}

fn case() -> impl Strategy<Value = Case> {
    let int = (
        1u32..=64,
        any::<bool>(),
        any::<bool>(),
        0u32..512,
        -6i32..6,
        1.0f64..10.0,
        any::<bool>(),
        -1e4f64..1e4,
        0.0f64..=1.0,
    )
        .prop_map(|(size, intel, signed, pos, exp, mant, neg, offset, u)| {
            let factor = mant * 10f64.powi(exp) * if neg { -1.0 } else { 1.0 };
            Case {
                size,
                intel,
                kind: if signed {
                    ValueKind::Signed
                } else {
                    ValueKind::Unsigned
                },
                pos: pos % (512 - size + 1),
                factor,
                offset,
                u,
            }
        });
    let float = (any::<bool>(), any::<bool>(), 0u32..512, -1e6f64..1e6).prop_map(
        |(double, intel, pos, v)| {
            let size = if double { 64 } else { 32 };
            Case {
                size,
                intel,
                kind: if double {
                    ValueKind::Float64
                } else {
                    ValueKind::Float32
                },
                pos: pos % (512 - size + 1),
                factor: 1.0,
                offset: 0.0,
                u: v,
            }
        },
    );
    prop_oneof![3 => int, 1 => float]
}

/// A case in an 8-byte message; a third of the factors are powers of two (exact reciprocal).
fn classic_case() -> impl Strategy<Value = Case> {
    (case(), any::<bool>(), -8i32..8).prop_map(|(mut c, pow2, e)| {
        c.pos %= 64 - c.size + 1;
        if pow2 && !matches!(c.kind, ValueKind::Float32 | ValueKind::Float64) {
            c.factor = 2f64.powi(e) * c.factor.signum();
        }
        c
    })
}

/// Physical values to encode: on and off the grid, out of range, and not numbers.
fn any_value() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -1e6f64..1e6,
        1 => -1e25f64..1e25,
        1 => Just(f64::NAN),
        1 => any::<u64>().prop_map(|p| f64::from_bits(0x7FF0_0000_0000_0001 | p | (p << 63))),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => Just(-0.0),
        1 => (-1000i32..1000).prop_map(|k| f64::from(k) * 0.5),
    ]
}

fn dbc_start_bit(c: &Case) -> u32 {
    if c.intel {
        c.pos
    } else {
        8 * (c.pos / 8) + 7 - c.pos % 8
    }
}

fn dbc_text(c: &Case) -> String {
    dbc_text_len(c, 64)
}

fn dbc_text_len(c: &Case, length: u32) -> String {
    let sign = if c.kind == ValueKind::Signed {
        '-'
    } else {
        '+'
    };
    let valtype = match c.kind {
        ValueKind::Float32 => "SIG_VALTYPE_ 100 S : 1;\n",
        ValueKind::Float64 => "SIG_VALTYPE_ 100 S : 2;\n",
        _ => "",
    };
    format!(
        "VERSION \"\"\n\nBU_: A\n\nBO_ 100 M: {length} A\n SG_ S : {}|{}@{}{} ({:e},{:e}) [0|0] \"\" A\n\n{valtype}",
        dbc_start_bit(c),
        c.size,
        if c.intel { 1 } else { 0 },
        sign,
        c.factor,
        c.offset
    )
}

/// Independent placement: bit k of `raw` (LSB = 0) set one by one.
fn reference_bytes(c: &Case, raw: u64) -> Vec<u8> {
    let mut d = vec![0u8; 64];
    for k in 0..c.size {
        if (raw >> k) & 1 == 0 {
            continue;
        }
        let (byte, bit) = if c.intel {
            let p = c.pos + k;
            (p / 8, p % 8)
        } else {
            let p = c.pos + (c.size - 1 - k);
            (p / 8, 7 - p % 8)
        };
        d[byte as usize] |= 1 << bit;
    }
    d
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn encode_then_decode_returns_the_value(c in case()) {
        let db = load_str(&dbc_text(&c), "prop.dbc").map_err(|e| TestCaseError::fail(e.to_string()))?;
        let m = &db.messages[0];
        let s = &m.signals[0];
        prop_assert_eq!(s.kind, c.kind);
        let (value, raw_bits, exact) = match c.kind {
            ValueKind::Float32 => {
                let v = c.u as f32;
                (f64::from(v), u64::from(v.to_bits()), true)
            }
            ValueKind::Float64 => (c.u, c.u.to_bits(), true),
            _ => {
                let (lo, hi) = s.raw_range().unwrap();
                // A raw value a double holds exactly, inside the range.
                let raw = (lo as f64 + c.u * (hi as f64 - lo as f64)).round();
                let raw = raw.clamp(lo as f64, hi as f64);
                let raw_i = (raw as i128).clamp(lo, hi);
                let mask = if c.size == 64 { u64::MAX } else { (1u64 << c.size) - 1 };
                // Move the value up to a quarter step off the grid: rounding must undo it.
                let jitter = (c.u - 0.5) * 0.5 * c.factor;
                // Where doubles still resolve a quarter step, the raw value must come back exactly.
                let exact = (raw_i.unsigned_abs() as f64) < 1e12 && (c.offset / c.factor).abs() < 1e12;
                (raw_i as f64 * c.factor + c.offset + jitter, (raw_i as i64 as u64) & mask, exact)
            }
        };
        let mut out = [0u8; 64];
        m.encode(&mut out, EncodeMode::Saturate, |_| Some(value)).unwrap();
        let mut got = None;
        m.decode(&out, |_, v| got = Some(v)).unwrap();
        let got = got.unwrap();
        let tol = match c.kind {
            ValueKind::Float32 | ValueKind::Float64 => 0.0,
            _ => c.factor.abs() / 2.0 + 1e-9 * value.abs().max(c.offset.abs()).max(1.0),
        };
        prop_assert!((got - value).abs() <= tol, "sent {} got {} tol {}", value, got, tol);
        // Integers: the bits are exactly the raw value, placed as the reference places them
        // (for floats the raw bits are the float's bits).
        if exact {
            prop_assert_eq!(out.to_vec(), reference_bytes(&c, raw_bits));
        }
    }

    #[test]
    fn decoding_ignores_bits_outside_the_signal(c in case(), noise in proptest::collection::vec(any::<u8>(), 64)) {
        let db = load_str(&dbc_text(&c), "prop.dbc").map_err(|e| TestCaseError::fail(e.to_string()))?;
        let m = &db.messages[0];
        let ones = reference_bytes(&c, u64::MAX);
        let mut clean = [0u8; 64];
        let mut noisy = [0u8; 64];
        for i in 0..64 {
            clean[i] = noise[i] & ones[i];
            noisy[i] = noise[i];
        }
        let mut a = None;
        let mut b = None;
        m.decode_bits(&clean, |_, bits| a = Some(bits)).unwrap();
        m.decode_bits(&noisy, |_, bits| b = Some(bits)).unwrap();
        prop_assert_eq!(a, b);
    }

    #[test]
    fn classic_frame_steps_agree_with_the_general_path(
        c in classic_case(),
        frame in proptest::collection::vec(any::<u8>(), 8),
        value in any_value(),
        half_step in proptest::option::of(-100_000i32..100_000),
    ) {
        // Or a value half a step between two raw values: where rounding is decided.
        let value = half_step.map_or(value, |k| (f64::from(k) + 0.5) * c.factor + c.offset);
        let db = load_str(&dbc_text_len(&c, 8), "prop.dbc").map_err(|e| TestCaseError::fail(e.to_string()))?;
        let m = &db.messages[0];
        let s = &m.signals[0];
        let (mut bits, mut phys) = (None, None);
        m.decode_bits(&frame, |_, b| bits = Some(b)).unwrap();
        m.decode(&frame, |_, v| phys = Some(v)).unwrap();
        prop_assert_eq!(bits, Some(s.bits(&frame)));
        prop_assert_eq!(phys.map(f64::to_bits), Some(s.physical(s.bits(&frame)).to_bits()));
        let mask = if c.size == 64 { u64::MAX } else { (1u64 << c.size) - 1 };
        let mut out = [0u8; 8];
        m.encode(&mut out, EncodeMode::Saturate, |_| Some(value)).unwrap();
        let want = reference_bytes(&c, s.encode_saturating(value) & mask);
        prop_assert_eq!(out.to_vec(), want[..8].to_vec(), "value {}", value);
    }
}

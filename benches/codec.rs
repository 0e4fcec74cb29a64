//! Benchmark: ns per decode and per encode of each `dbc/hillsim.dbc` message, hillsim's
//! runtime codec side by side with the code `dbc-codegen` generates for the same file
//! (`benches/generated/hillsim_dbc_codegen.rs`, kept fresh by `tests/codec_codegen_fresh.rs`).
//! cantools' figures for the same frames come from `scripts/bench-codec-cantools.py`.
//!
//! Decode: frame bytes to every signal's physical value (hillsim: f64 through the compiled
//! plan; dbc-codegen: `TryFrom<&[u8]>` then every getter, f32). Encode: every signal's value
//! to frame bytes (hillsim: `Message::encode` in saturating mode; dbc-codegen: `new(...)`,
//! which range-checks).
//!
//! What is compared, so that both sides do the same work: the same frame bytes and the same
//! values (`FRAMES`, which `scripts/bench-codec-cantools.py` uses too), passed through
//! `black_box` on both sides; both decoders add every signal's value into one f64 sum, both
//! encoders return the 8 frame bytes. Neither side looks up value-table names: hillsim's
//! decoder yields numbers, and dbc-codegen's getters of signals with a value table return an
//! enum that the closure turns back into its number (a `match` each way, which is
//! dbc-codegen's code for the raw value and stays in its time). dbc-codegen is called
//! through opaque function pointers chosen outside the timed loop, so its code is not folded
//! into the loop; its layout constants are compiled into that code, which is its advantage
//! over a runtime codec (hillsim reads its plan from memory per signal). Differences that
//! remain: dbc-codegen computes in f32 and truncates, hillsim in f64 with rounding half to
//! even and clamping (cantools' arithmetic, bit for bit); dbc-codegen refuses out-of-range
//! values with a `Result`, hillsim's saturating mode clamps them.
//!
//! Run: `cargo bench --bench codec`

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use hillsim::codec::{builtin_database, EncodeMode, Message};

#[rustfmt::skip]
#[allow(dead_code, clippy::all)]
#[path = "generated/hillsim_dbc_codegen.rs"]
mod generated;

use generated as g;

/// The frames (cansend syntax) of `scripts/bench-codec-cantools.py`, and the values they hold.
const FRAMES: [(&str, &str, &[f64]); 7] = [
    ("EngineTorque", "D204000000000007", &[123.4, 7.0]),
    ("BrakePressure", "2602000000000003", &[5.5, 3.0]),
    ("PlantCommand", "0101040000000000", &[1.0, 10.25]),
    ("WheelSpeeds", "410142010000FFFF", &[3.21, 3.22, 0.0, -0.01]),
    ("BodyMotion", "87D612002EFBF401", &[12.34567, -1.234, 0.5]),
    (
        "PlantState",
        "123CF6D204050000",
        &[2.0, 1.0, -5000.0, 1234.0, 1.0, 0.0, 1.0, 0.0],
    ),
    ("PlantClock", "40E201000300FFFF", &[123456.0, 3.0, 65535.0]),
];

fn bytes(hex: &str) -> [u8; 8] {
    let mut out = [0u8; 8];
    for (i, b) in out.iter_mut().enumerate() {
        *b = u8::from_str_radix(&hex[2 * i..2 * i + 2], 16).unwrap();
    }
    out
}

/// hillsim: decode every signal (summed, as the dbc-codegen side does).
fn hillsim_decode(m: &Message, frame: &[u8]) -> f64 {
    let mut sum = 0.0;
    m.decode(frame, |_, v| sum += v).unwrap();
    sum
}

fn hillsim_decode_all(m: &Message, frame: &[u8; 8]) -> [f64; 8] {
    let mut out = [0.0; 8];
    m.decode(frame, |i, v| out[i] = v).unwrap();
    out
}

fn hillsim_encode(m: &Message, values: &[f64]) -> [u8; 8] {
    let mut out = [0u8; 8];
    m.encode(&mut out, EncodeMode::Saturate, |i| Some(values[i]))
        .unwrap();
    out
}

/// dbc-codegen: a decoder of every signal of the message named `name` (chosen once, outside
/// the timed loop).
fn codegen_decoder(name: &str) -> fn(&[u8]) -> f64 {
    match name {
        "EngineTorque" => |f| {
            let m = g::EngineTorque::try_from(f).unwrap();
            f64::from(m.engine_torque()) + f64::from(m.eng_trq_counter())
        },
        "BrakePressure" => |f| {
            let m = g::BrakePressure::try_from(f).unwrap();
            f64::from(m.rear_brake_pressure()) + f64::from(m.brk_prs_counter())
        },
        "PlantCommand" => |f| {
            let m = g::PlantCommand::try_from(f).unwrap();
            f64::from(u8::from(m.command())) + f64::from(m.slope_deg())
        },
        "WheelSpeeds" => |f| {
            let m = g::WheelSpeeds::try_from(f).unwrap();
            f64::from(m.wheel_speed_fl())
                + f64::from(m.wheel_speed_fr())
                + f64::from(m.wheel_speed_rl())
                + f64::from(m.wheel_speed_rr())
        },
        "BodyMotion" => |f| {
            let m = g::BodyMotion::try_from(f).unwrap();
            f64::from(m.body_displacement())
                + f64::from(m.body_velocity())
                + f64::from(m.body_acceleration())
        },
        "PlantState" => |f| {
            let m = g::PlantState::try_from(f).unwrap();
            f64::from(u8::from(m.phase()))
                + f64::from(u8::from(m.rear_axle_mode()))
                + f64::from(m.rear_tyre_force())
                + f64::from(m.drive_resistance_torque())
                + f64::from(u8::from(bool::from(m.adhesion_exceeded())))
                + f64::from(u8::from(bool::from(m.torque_timeout())))
                + f64::from(u8::from(bool::from(m.brake_timeout())))
                + f64::from(u8::from(bool::from(m.stuck())))
        },
        "PlantClock" => |f| {
            let m = g::PlantClock::try_from(f).unwrap();
            f64::from(m.sim_time()) + f64::from(m.tick_overruns()) + f64::from(m.frames_dropped())
        },
        other => unreachable!("{other}"),
    }
}

/// dbc-codegen: an encoder of the message named `name` (chosen once, outside the timed loop).
fn codegen_encoder(name: &str) -> fn(&[f64]) -> [u8; 8] {
    match name {
        "EngineTorque" => |v| *g::EngineTorque::new(v[0] as f32, v[1] as u8).unwrap().raw(),
        "BrakePressure" => |v| {
            *g::BrakePressure::new(v[0] as f32, v[1] as u8)
                .unwrap()
                .raw()
        },
        "PlantCommand" => |v| {
            let command = match v[0] as u8 {
                0 => g::PlantCommandCommand::None,
                1 => g::PlantCommandCommand::Reset,
                2 => g::PlantCommandCommand::Pause,
                3 => g::PlantCommandCommand::Resume,
                x => g::PlantCommandCommand::_Other(x),
            };
            *g::PlantCommand::new(command, v[1] as f32).unwrap().raw()
        },
        "WheelSpeeds" => |v| {
            *g::WheelSpeeds::new(v[0] as f32, v[1] as f32, v[2] as f32, v[3] as f32)
                .unwrap()
                .raw()
        },
        "BodyMotion" => |v| {
            *g::BodyMotion::new(v[0] as f32, v[1] as f32, v[2] as f32)
                .unwrap()
                .raw()
        },
        "PlantState" => |v| {
            let phase = match v[0] as u8 {
                0 => g::PlantStatePhase::Stationary,
                1 => g::PlantStatePhase::Elastic,
                2 => g::PlantStatePhase::Rolling,
                3 => g::PlantStatePhase::Sliding,
                4 => g::PlantStatePhase::Rollback,
                x => g::PlantStatePhase::_Other(x),
            };
            let mode = match v[1] as u8 {
                0 => g::PlantStateRearAxleMode::Hold,
                1 => g::PlantStateRearAxleMode::Roll,
                2 => g::PlantStateRearAxleMode::Slide,
                x => g::PlantStateRearAxleMode::_Other(x),
            };
            let flag = |x: f64| x != 0.0;
            *g::PlantState::new(
                phase,
                mode,
                v[2] as i32,
                v[3] as i16,
                g::PlantStateAdhesionExceeded::_Other(flag(v[4])),
                g::PlantStateTorqueTimeout::_Other(flag(v[5])),
                g::PlantStateBrakeTimeout::_Other(flag(v[6])),
                g::PlantStateStuck::_Other(flag(v[7])),
            )
            .unwrap()
            .raw()
        },
        "PlantClock" => |v| {
            *g::PlantClock::new(v[0] as u32, v[1] as u16, v[2] as u16)
                .unwrap()
                .raw()
        },
        other => unreachable!("{other}"),
    }
}

fn bench(c: &mut Criterion) {
    let db = builtin_database();
    for (name, hex, values) in FRAMES {
        let m = db.message_by_name(name).unwrap();
        let frame = bytes(hex);
        // hillsim reproduces the frames exactly (they are what cantools encodes too).
        assert_eq!(hillsim_encode(m, values), frame, "hillsim {name}");
        // Opaque function pointers: the optimiser may not fold the generated code into the
        // timed loop (hillsim's plan is data and cannot be folded either).
        let (cg_decode, cg_encode) = black_box((codegen_decoder(name), codegen_encoder(name)));
        // dbc-codegen works in f32 and truncates instead of rounding: its frame may be one
        // step off (BodyMotion: -1.234 m/s becomes raw -1233). Check it is within one step.
        let theirs = hillsim_decode_all(m, &cg_encode(values));
        for (i, v) in values.iter().enumerate() {
            let step = m.signals[i].factor.abs();
            assert!(
                (theirs[i] - v).abs() <= step * 1.001,
                "dbc-codegen {name} signal {i}"
            );
        }
        let sum: f64 = values.iter().sum();
        assert!(
            (cg_decode(&frame) - sum).abs() <= 1e-3 * sum.abs().max(1.0),
            "{name}"
        );
        let decoded = hillsim_decode_all(m, &frame);
        for (i, v) in values.iter().enumerate() {
            assert!((decoded[i] - v).abs() < 1e-9, "{name} signal {i}");
        }

        let mut group = c.benchmark_group(format!("decode/{name}"));
        group.bench_function("hillsim", |b| {
            b.iter(|| hillsim_decode(m, black_box(&frame[..])))
        });
        group.bench_function("dbc-codegen", |b| {
            b.iter(|| cg_decode(black_box(&frame[..])))
        });
        group.finish();

        let mut group = c.benchmark_group(format!("encode/{name}"));
        group.bench_function("hillsim", |b| {
            b.iter(|| hillsim_encode(m, black_box(values)))
        });
        group.bench_function("dbc-codegen", |b| b.iter(|| cg_encode(black_box(values))));
        group.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);

//! The real-time plant node on the in-process bus (wall-clock time, the physics thread and the
//! tokio side of `hillsim run`): it publishes every message on its cycle, applies inputs,
//! supervises malformed frames, flags a silent input, and stops cleanly. Timing figures are
//! not asserted here (they are measured by scripts/bench-timing.sh); counts are, loosely.

use std::process::Command;
use std::time::Duration;

use hillsim::bus::{CanRx, CanTx, Frame, VirtualBus};
use hillsim::codec::CanId;
use hillsim::node::telemetry_json;
use hillsim::node::Bench;
use hillsim::node::NodeConfig;
use hillsim::node::Session;
use hillsim::node::TransmitMode;
use hillsim::plant::VehicleParams;

fn brake_frame(bar: f64, counter: u8) -> Frame {
    let raw = (bar / 0.01).round() as u16;
    let b = raw.to_le_bytes();
    Frame::classic(
        CanId::standard(0x101),
        &[b[0], b[1], 0, 0, 0, 0, 0, counter],
    )
    .unwrap()
}

#[test]
fn node_publishes_supervises_and_flags_timeouts_transmitting_on_the_tick() {
    node_publishes_supervises_and_flags_timeouts(TransmitMode::Tick);
}

#[test]
fn node_publishes_supervises_and_flags_timeouts_transmitting_from_a_thread() {
    node_publishes_supervises_and_flags_timeouts(TransmitMode::Thread);
}

fn node_publishes_supervises_and_flags_timeouts(transmit: TransmitMode) {
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    let outcome = rt.block_on(async {
        let bus = VirtualBus::new();
        let plant = bus.node("plant");
        let mut ecu = bus.node("brake");
        let bench = Bench::builtin(VehicleParams::default());
        let cfg = NodeConfig {
            transmit,
            ..NodeConfig::with_dt(Duration::from_millis(1))
        };
        let node = tokio::spawn(async move {
            Session::new(&bench, cfg)
                .run(plant, tokio::time::sleep(Duration::from_millis(1500)))
                .await
        });
        // A brake ECU for 0.5 s (holding 3 bar), then silent; plus malformed frames.
        for i in 0..50u8 {
            ecu.send(&brake_frame(3.0, i & 0x0F)).unwrap();
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
        ecu.send(&Frame::classic(CanId::standard(0x101), &[1, 2]).unwrap())
            .unwrap();
        ecu.send(&Frame::classic(CanId::standard(0x333), &[0; 8]).unwrap())
            .unwrap();
        let mut seen = 0u32;
        let deadline = tokio::time::Instant::now() + Duration::from_millis(300);
        while tokio::time::Instant::now() < deadline {
            if let Ok(Some(_)) = tokio::time::timeout(Duration::from_millis(50), ecu.recv()).await {
                seen += 1;
            }
        }
        assert!(
            seen > 50,
            "the plant's frames reach other nodes: {seen} in 0.3 s"
        );
        node.await.unwrap().unwrap()
    });
    let t = telemetry_json(&outcome);
    assert_eq!(t["rx"]["by_message"]["BrakePressure"], 51, "{t}");
    assert_eq!(t["rx"]["wrong_length"], 1);
    assert_eq!(t["rx"]["unknown_id"], 1);
    assert_eq!(t["counter_errors"]["BrakePressure"], 0);
    assert!(
        outcome.last.timeouts.brake,
        "brake silent for ~1 s: timeout flagged"
    );
    assert!(
        outcome.last.timeouts.torque,
        "no torque frame at all: timeout flagged"
    );
    assert!(
        outcome.last.outputs.stuck && outcome.last.outputs.x == 0.0,
        "held by the brake"
    );
    // 10 ms messages over ~1.5 s: about 150 each (loose: the machine may be loaded).
    for m in &outcome.tx.messages {
        let expected = 1.5 / m.period.as_secs_f64();
        assert!(
            m.sent as f64 > 0.5 * expected && (m.sent as f64) < 1.2 * expected,
            "{}: {}",
            m.name,
            m.sent
        );
    }
    assert!(outcome.loop_report.ticks > 500);
}

#[test]
fn run_without_socketcan_says_so_and_exits_2() {
    if hillsim::bus::socketcan_available() {
        crate::resources::missing(
            "run_without_socketcan_says_so_and_exits_2",
            "the refusal without SocketCAN",
            "this kernel has SocketCAN (the refusal cannot happen here)",
        );
        return;
    }
    let out = Command::new(env!("CARGO_BIN_EXE_hillsim"))
        .args(["run", "-i", "vcan0", "--duration", "1"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("vcan0") && err.contains("errno 97"), "{err}");
}

#[test]
fn run_refuses_a_bad_vehicle_file_with_exit_code_2() {
    let dir = tempfile::tempdir().unwrap();
    let bad = dir.path().join("v.toml");
    std::fs::write(&bad, "m_a = -5.0\n").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_hillsim"))
        .args(["run", "-i", "vcan0", "--vehicle", bad.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("v.toml:1:"));
}

//! A hill-start brake ECU in a page: the logic of `hillsim ecu`, written out to copy.
//!
//! It talks to the plant only through CAN frames of `dbc/hillsim.dbc`: it reads the engine
//! torque and the body displacement, and every 10 ms it sends the rear brake pressure. The law
//! is the paper's (SPEC section 10a): hold the truck with 1.2 x the grade torque until the body
//! has moved by the static tyre deformation `e`, then release for good; with `--safe`, release
//! only once the wheel torque can also hold the grade.
//!
//! Run the plant and this ECU on vcan0:
//! `hillsim run -i vcan0 &  cargo run --example brake_ecu -- vcan0 [--safe]`

use std::time::Duration;

use hillsim::bus::{CanRx, CanTx, SocketCanBus, SocketCanConfig, Transport};
use hillsim::codec::builtin_database;
use hillsim::ecu::MessageIo;

// The vehicle the law is tuned for (SPEC section 9).
const MASS: f64 = 9500.0;
const SLOPE_DEG: f64 = 10.0;
const R_DH: f64 = 0.475; // rear wheel radius [m]
const C_T: f64 = 2.0e6; // rear tyre stiffness [N/m]
const U_TR_ETA: f64 = 40.0 * 0.87; // gear ratio times efficiency
const K_B: f64 = 4000.0; // brake gain [N m/bar]
const P0: f64 = 0.4; // brake threshold pressure [bar]
const M_K_ROLL: f64 = 8100.0; // wheel torque that holds the grade (SPEC 10, figure 4) [N m]

#[tokio::main(flavor = "current_thread")]
async fn main() -> Result<(), Box<dyn std::error::Error>> {
    let iface = std::env::args().nth(1).unwrap_or_else(|| "vcan0".into());
    let safe = std::env::args().any(|a| a == "--safe");
    let db = builtin_database();
    let torque_in = MessageIo::new(&db, "EngineTorque", &["EngineTorque"])?;
    let motion_in = MessageIo::new(&db, "BodyMotion", &["BodyDisplacement"])?;
    let brake_out = MessageIo::new(
        &db,
        "BrakePressure",
        &["RearBrakePressure", "BrkPrsCounter"],
    )?;
    let (tx, mut rx) = SocketCanBus::open(SocketCanConfig::new(&iface))?.split();

    let grade_force = MASS * 9.81 * SLOPE_DEG.to_radians().sin();
    let e = grade_force / C_T; // static tyre deformation, 8.09 mm
    let hold_pressure = 1.2 * grade_force * R_DH / K_B + P0;
    let (mut x, mut wheel_torque, mut released, mut counter) = (0.0, 0.0, false, 0u8);
    let mut every_10ms = tokio::time::interval(Duration::from_millis(10));
    loop {
        tokio::select! {
            frame = rx.recv() => {
                let Some(f) = frame else { return Ok(()) };
                if motion_in.matches(&f.frame) {
                    x = motion_in.read(&f.frame, 0).unwrap_or(x);
                } else if torque_in.matches(&f.frame) {
                    wheel_torque = torque_in.read(&f.frame, 0).map_or(wheel_torque, |t| t * U_TR_ETA);
                }
            }
            _ = every_10ms.tick() => {
                // The law: release for good once x reaches e (and, if safe, the torque suffices).
                released |= x >= e && (!safe || wheel_torque >= M_K_ROLL);
                let pressure = if released { 0.0 } else { hold_pressure };
                if let Some(frame) = brake_out.encode(&[pressure, f64::from(counter)]) {
                    let _ = tx.send(&frame); // a failed send is counted by the transport
                }
                counter = (counter + 1) % 16;
            }
        }
    }
}

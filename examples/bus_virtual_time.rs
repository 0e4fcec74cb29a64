//! The virtual bus stepped in virtual time, with no async runtime: how `hillsim demo --fast`
//! and deterministic tests can drive the transport.
//!
//! An "engine" node sends a torque frame every 10 ms of virtual time; a "plant" node ticks every
//! 1 ms, takes whatever arrived (`try_recv`) and answers with a wheel-speed frame every 20 ms.
//! Run: `cargo run --example bus_virtual_time`.

use std::time::Duration;

use hillsim::time::{RunClock, VirtualClock};

use hillsim::bus::{CanRx, CanTx, Frame, VirtualBus};
use hillsim::codec::CanId;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let clock = VirtualClock::new();
    let bus = VirtualBus::with_options(RunClock::Virtual(clock.clone()), 1024);
    let engine = bus.node("engine");
    let mut plant = bus.node("plant");
    let torque_id = CanId::standard(0x100);
    let speed_id = CanId::standard(0x200);

    let tick = Duration::from_millis(1);
    for step in 1..=100u64 {
        let now = clock.advance(tick);
        if step % 10 == 0 {
            let torque = (step * 10) as u16; // a ramp, N m
            engine.send(&Frame::classic(torque_id, &torque.to_le_bytes())?)?;
        }
        while let Some(rx) = plant.try_recv() {
            println!("t={} plant got {} (stamped {})", now, rx.frame, rx.t);
        }
        if step % 20 == 0 {
            plant.send(&Frame::classic(speed_id, &[step as u8])?)?;
        }
    }
    println!("engine: {:?}", CanTx::counters(&engine));
    println!("plant:  {:?}", CanRx::counters(&plant));
    Ok(())
}

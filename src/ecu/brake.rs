//! The brake ECU: reads EngineTorque and BodyMotion from the bus, runs a brake law of SPEC
//! section 10a, and sends BrakePressure (with its rolling counter) every 10 ms.
//!
//! Owns what a brake ECU sees and sends. It must not know the plant's state beyond those
//! frames: displacement from BodyMotion, wheel torque from the engine's frame and the
//! drivetrain ratio it is configured with.

use std::time::Duration;

use crate::bus::{Frame, TimestampedFrame};

use crate::codec::Database;
use crate::control::brake_law::{BrakeLaw, LawKind};
use crate::plant::drivetrain::wheel_torque;
use crate::plant::VehicleParams;
use crate::time::MonoTime;

use super::signals::{MessageIo, MissingSignal};
use super::EcuNode;
use crate::rt::Periodic;

/// Period of the BrakePressure message [ns] (its `GenMsgCycleTime` in `dbc/hillsim.dbc`).
pub const PERIOD_NS: u64 = 10_000_000;

/// A brake ECU running one of the laws.
pub struct BrakeEcu {
    out: MessageIo,
    torque_in: MessageIo,
    motion_in: MessageIo,
    vehicle: VehicleParams,
    law: BrakeLaw,
    schedule: Periodic,
    x: f64,
    m_k: f64,
    counter: u8,
}

impl BrakeEcu {
    /// A brake ECU with `law` for `vehicle` (holding torque `hold_factor G_a sin(alpha) r_dh`).
    pub fn new(
        db: &Database,
        kind: LawKind,
        vehicle: VehicleParams,
        hold_factor: f64,
    ) -> Result<Self, MissingSignal> {
        Ok(BrakeEcu {
            out: MessageIo::new(db, "BrakePressure", &["RearBrakePressure", "BrkPrsCounter"])?,
            torque_in: MessageIo::new(db, "EngineTorque", &["EngineTorque"])?,
            motion_in: MessageIo::new(db, "BodyMotion", &["BodyDisplacement"])?,
            law: BrakeLaw::new(kind, &vehicle, hold_factor),
            vehicle,
            schedule: Periodic::from_first_poll(Duration::from_nanos(PERIOD_NS)),
            x: 0.0,
            m_k: 0.0,
            counter: 0,
        })
    }

    /// True once the law has released the brake.
    pub fn released(&self) -> bool {
        self.law.released()
    }
}

impl EcuNode for BrakeEcu {
    fn name(&self) -> &str {
        "brake"
    }

    fn on_frame(&mut self, f: &TimestampedFrame) {
        if self.motion_in.matches(&f.frame) {
            if let Some(x) = self.motion_in.read(&f.frame, 0) {
                self.x = x;
            }
        } else if self.torque_in.matches(&f.frame) {
            if let Some(t_in) = self.torque_in.read(&f.frame, 0) {
                self.m_k = wheel_torque(&self.vehicle, t_in);
            }
        }
    }

    fn poll(&mut self, now: MonoTime, send: &mut dyn FnMut(Frame)) {
        if self.schedule.poll(now).is_none() {
            return;
        }
        let pressure = self.law.pressure(self.x, self.m_k);
        if let Some(frame) = self.out.encode(&[pressure, f64::from(self.counter)]) {
            send(frame);
        }
        self.counter = (self.counter + 1) & 0x0F;
    }
}

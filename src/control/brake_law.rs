//! The paper's brake law and the safer one (SPEC section 10a, P10).
//!
//! Owns the two hill-start brake laws and their latched release state. It must not know how
//! the pressure reaches the brake (table, CAN frame or direct call).

use serde::{Deserialize, Serialize};

use crate::plant::brake::pressure_for_torque;
use crate::plant::VehicleParams;

/// Which law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LawKind {
    /// Release for good once `x` first reaches `e` (eq. 34; unsafe, P10).
    Paper,
    /// Release only when `x` has reached `e` and `M_k >= M_k,roll`.
    Safe,
}

/// A brake law with its latched state.
#[derive(Debug, Clone, PartialEq)]
pub struct BrakeLaw {
    kind: LawKind,
    e: f64,
    m_k_roll: f64,
    hold_pressure: f64,
    released: bool,
    reached_e: bool,
}

impl BrakeLaw {
    /// The law for a vehicle: holds with `hold_factor` (1.2 in SPEC 10a) times the grade
    /// torque `G_a sin(alpha) r_dh`, releases by the rule of `kind`.
    pub fn new(kind: LawKind, p: &VehicleParams, hold_factor: f64) -> Self {
        let grade = p.weight() * p.alpha().sin();
        let (sin_a, cos_a) = p.alpha().sin_cos();
        // M_k,roll with the loads of a rolling vehicle (d = 0, SPEC section 10 figure 4).
        let loads = crate::plant::loads::axle_loads(p, sin_a, cos_a, 0.0, 0.0);
        let m_k_roll = loads.front * p.a_fw + (grade + loads.rear * p.a_fh / p.r_dh) * p.r_dw;
        BrakeLaw {
            kind,
            e: p.static_deformation(),
            m_k_roll,
            hold_pressure: pressure_for_torque(p, hold_factor * grade * p.r_dh),
            released: false,
            reached_e: false,
        }
    }

    /// The law's kind.
    pub fn kind(&self) -> LawKind {
        self.kind
    }

    /// Pressure to command [bar], given the body displacement `x` [m] and the wheel torque
    /// `m_k` [N m] the ECU sees.
    pub fn pressure(&mut self, x: f64, m_k: f64) -> f64 {
        if !self.released {
            self.reached_e |= x >= self.e;
            self.released = match self.kind {
                LawKind::Paper => self.reached_e,
                LawKind::Safe => self.reached_e && m_k >= self.m_k_roll,
            };
        }
        if self.released {
            0.0
        } else {
            self.hold_pressure
        }
    }

    /// True once the brake has been released.
    pub fn released(&self) -> bool {
        self.released
    }

    /// The wheel torque the safe law waits for [N m].
    pub fn m_k_roll(&self) -> f64 {
        self.m_k_roll
    }
}

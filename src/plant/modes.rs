//! Rear-axle modes and motion phases (SPEC sections 4, 5 and 6).
//!
//! Owns the two small enums every other layer reports: the rear axle's contact mode and the
//! phase of the start. It must not hold any state or physics: the transitions between modes
//! are decided in `plant::events`, the phase is derived from the state in `plant::Plant`.

use serde::Serialize;

/// Contact mode of the braked rear axle (SPEC section 4).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "SCREAMING_SNAKE_CASE")]
pub enum RearMode {
    /// Wheels locked, contact patch adhered: the tyre acts as a spring (the start, SPEC 4).
    #[default]
    Hold,
    /// Brake below adhesion: the rear wheels roll, resisted by brake and rolling torque.
    Roll,
    /// Brake stronger than adhesion: locked wheels slide (SPEC P6, eqs. 27, 28).
    Slide,
}

impl RearMode {
    /// Upper-case name as written in traces and on the bus value tables.
    pub fn name(self) -> &'static str {
        match self {
            RearMode::Hold => "HOLD",
            RearMode::Roll => "ROLL",
            RearMode::Slide => "SLIDE",
        }
    }

    /// Numeric code (the order of the `RearAxleMode` value table in `dbc/hillsim.dbc`).
    pub fn code(self) -> u8 {
        match self {
            RearMode::Hold => 0,
            RearMode::Roll => 1,
            RearMode::Slide => 2,
        }
    }
}

/// Phase of the start, for output and logs (SPEC section 6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "SCREAMING_SNAKE_CASE")]
pub enum Phase {
    /// Stuck in HOLD at the rest position: torque below break-away (eq. 24).
    Stationary,
    /// HOLD with the body displaced: rear tyres unwinding, wheels not rotating.
    Elastic,
    /// ROLL with `v >= 0`.
    Rolling,
    /// SLIDE with `v >= 0`.
    Sliding,
    /// `v < 0` in any mode (SPEC D10).
    Rollback,
}

impl Phase {
    /// Every phase, in value-table order.
    pub const ALL: [Phase; 5] = [
        Phase::Stationary,
        Phase::Elastic,
        Phase::Rolling,
        Phase::Sliding,
        Phase::Rollback,
    ];

    /// Upper-case name as written in traces and on the bus value tables.
    pub fn name(self) -> &'static str {
        match self {
            Phase::Stationary => "STATIONARY",
            Phase::Elastic => "ELASTIC",
            Phase::Rolling => "ROLLING",
            Phase::Sliding => "SLIDING",
            Phase::Rollback => "ROLLBACK",
        }
    }

    /// Numeric code (the order of the `Phase` value table in `dbc/hillsim.dbc`).
    pub fn code(self) -> u8 {
        self as u8
    }
}

impl std::fmt::Display for Phase {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::fmt::Display for RearMode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

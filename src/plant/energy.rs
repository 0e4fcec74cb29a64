//! The energy ledger, the model's self-check (SPEC section 8).
//!
//! Owns the bookkeeping of the discrete energy transfers (momentum jumps, the rear tyre letting
//! go or gripping, the clutch locking, the rolling radius changing with torque) and the
//! assembly of the ledger from the integrated terms. It must not integrate or change the state.
//!
//! Sign convention: SPEC section 8 writes the tyre term as `- dU`, the energy the unwinding
//! tyre gives back; here `delta_u` is `U_end - U_start` and enters with `+`, which is the same
//! balance.

use serde::Serialize;

/// Discrete transfers booked at events, between the integrated terms.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Bookings {
    /// Kinetic energy lost when the rear wheels spin up on entering ROLL (D5), and the crawl
    /// energy dropped when a body below `v_eps` is declared stuck.
    pub impact: f64,
    /// Into the rear contact: the elastic energy released when the tyre lets go (HOLD exit),
    /// minus the energy stored when it grips again already deflected (HOLD entry), and the
    /// spin energy of rear wheels that lock (ROLL to SLIDE).
    pub rear: f64,
    /// Drive-line energy that enters with the engine when the clutch locks (leaves on unlock).
    pub clutch: f64,
    /// Drive-line energy change when eq. 33's rolling radius changes with the torque at a fixed
    /// road speed (the wheels turn faster or slower at once).
    pub radius: f64,
}

/// Reference values at the start of the ledger.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Reference {
    /// Kinetic energy [J].
    pub ke: f64,
    /// Tyre elastic energy [J].
    pub u: f64,
    /// Displacement [m].
    pub x: f64,
}

/// The ledger of SPEC section 8, in joules since the last reset.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct EnergyLedger {
    /// `integral M_k omega_kw dt`.
    pub e_in: f64,
    /// Energy that entered with the engine inertia at clutch lock (offline fuel mode).
    pub e_clutch: f64,
    /// Drive-line energy change from the torque-dependent rolling radius.
    pub e_radius: f64,
    /// Change of kinetic energy of body and rotating parts.
    pub delta_ke: f64,
    /// Potential energy gained, `G_a sin(alpha) dx`.
    pub delta_pe: f64,
    /// Change of the rear tyres' elastic energy `U = F_h^2 / (2 c_t)` (HOLD).
    pub delta_u: f64,
    /// Drive-axle rolling loss.
    pub e_rr: f64,
    /// Drive tyre creep loss.
    pub e_slip: f64,
    /// Rear friction work in ROLL and SLIDE, with the tyre's released energy.
    pub e_rear: f64,
    /// Rear wheel spin-up losses (D5).
    pub e_impact: f64,
    /// Rear tyre damper work (D6).
    pub e_damp: f64,
    /// `integral |M_k omega_kw| dt`, the scale of the residual.
    pub e_abs: f64,
    /// Inputs minus everything booked: should be near 0.
    pub residual: f64,
    /// `|residual| / e_abs` (0 while nothing has gone in).
    pub residual_rel: f64,
}

impl EnergyLedger {
    /// The loss terms that must never be negative, by name.
    pub fn losses(&self) -> [(&'static str, f64); 5] {
        [
            ("e_rr", self.e_rr),
            ("e_slip", self.e_slip),
            ("e_rear", self.e_rear),
            ("e_impact", self.e_impact),
            ("e_damp", self.e_damp),
        ]
    }
}

/// Integrated terms of the ledger, as read from the state vector.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Integrated {
    /// `integral M_k omega_kw dt`.
    pub e_in: f64,
    /// `integral |M_k omega_kw| dt`.
    pub e_abs: f64,
    /// Drive-axle rolling loss.
    pub e_rr: f64,
    /// Drive tyre creep loss.
    pub e_slip: f64,
    /// Rear friction work.
    pub e_rear: f64,
    /// Damper work.
    pub e_damp: f64,
}

/// Assembles the ledger from the integrated terms, the bookings and the current stored energy.
pub fn ledger(
    integ: Integrated,
    book: &Bookings,
    reference: &Reference,
    now: &Reference,
    grade: f64,
) -> EnergyLedger {
    let mut l = EnergyLedger {
        e_in: integ.e_in,
        e_clutch: book.clutch,
        e_radius: book.radius,
        delta_ke: now.ke - reference.ke,
        delta_pe: grade * (now.x - reference.x),
        delta_u: now.u - reference.u,
        e_rr: integ.e_rr,
        e_slip: integ.e_slip,
        e_rear: integ.e_rear + book.rear,
        e_impact: book.impact,
        e_damp: integ.e_damp,
        e_abs: integ.e_abs,
        residual: 0.0,
        residual_rel: 0.0,
    };
    let inputs = l.e_in + l.e_clutch + l.e_radius;
    let booked =
        l.delta_ke + l.delta_pe + l.delta_u + l.e_rr + l.e_slip + l.e_rear + l.e_impact + l.e_damp;
    l.residual = inputs - booked;
    l.residual_rel = if l.e_abs > 0.0 {
        l.residual.abs() / l.e_abs
    } else {
        0.0
    };
    l
}

//! Whether a run's simulation is itself valid: every output finite, and the energy ledger
//! balanced to 0.1 % of `integral |M_k omega_kw| dt` (`src/plant/MODEL.md` section 8).
//!
//! Owns that rule ([`ENERGY_RESIDUAL_LIMIT`]), the per-sample search for a non-finite output
//! ([`NonFinite`]), the [`Validity`] written into `summary.json` and the verdicts, and its
//! wording. It must not decide exit codes (`crate::report::batch` and the binary do) nor
//! print.

use serde::Serialize;

use crate::plant::{EnergyLedger, Outputs};

/// Largest energy residual a valid run may have, relative to `integral |M_k omega_kw| dt`
/// (MODEL.md section 8: "the residual stays below 0.1 %").
pub const ENERGY_RESIDUAL_LIMIT: f64 = 1e-3;

/// The numeric outputs checked for finiteness, by name.
fn numbers(o: &Outputs) -> [(&'static str, f64); 18] {
    [
        ("t", o.t),
        ("x", o.x),
        ("v", o.v),
        ("accel", o.accel),
        ("m_k", o.m_k),
        ("m_fw", o.m_fw),
        ("f_kw", o.f_kw),
        ("f_h", o.f_h),
        ("rear_deformation", o.rear_deformation),
        ("m_tb", o.m_tb),
        ("omega_front", o.omega_front),
        ("omega_rear", o.omega_rear),
        ("r_kw", o.r_kw),
        ("r_zw", o.r_zw),
        ("r_zh", o.r_zh),
        ("engine_rpm", o.engine_rpm),
        ("clutch_torque", o.clutch_torque),
        ("clutch_slip", o.clutch_slip),
    ]
}

/// The first output that was not a finite number, fed one step at a time.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct NonFinite {
    first: Option<(f64, &'static str, f64)>,
    /// Time of the last finite sample, for a first bad sample whose `t` is not finite.
    last_good_t: f64,
}

impl NonFinite {
    /// Takes one step's outputs.
    pub fn observe(&mut self, o: &Outputs) {
        if self.first.is_some() {
            return;
        }
        match numbers(o).into_iter().find(|(_, v)| !v.is_finite()) {
            Some((name, value)) => {
                let t = if o.t.is_finite() {
                    o.t
                } else {
                    self.last_good_t
                };
                self.first = Some((t, name, value));
            }
            None => self.last_good_t = o.t,
        }
    }

    /// When, which output and its value, for the first non-finite output.
    pub fn first(&self) -> Option<(f64, &'static str, f64)> {
        self.first
    }
}

/// Whether the simulation of a run is valid: `summary.json`'s `validity`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Validity {
    /// True when every output stayed finite and the ledger balanced within the limit.
    pub valid: bool,
    /// When the first non-finite output appeared [s] (`null` when none did).
    pub non_finite_at_s: Option<f64>,
    /// Which output it was.
    pub non_finite_output: Option<String>,
    /// The ledger's `|residual| / integral |M_k omega_kw| dt` at the end (`null` when not a
    /// number).
    pub energy_residual_rel: f64,
    /// The limit it is held to, [`ENERGY_RESIDUAL_LIMIT`].
    pub energy_residual_limit: f64,
}

impl Validity {
    /// The validity of a run whose search for non-finite outputs is `nf` and whose ledger at
    /// the end is `ledger` (`None` when the run published none: nothing to hold it to).
    pub fn judge(nf: &NonFinite, ledger: Option<&EnergyLedger>) -> Validity {
        let rel = ledger.map_or(0.0, |l| {
            if l.residual.is_finite() && l.e_abs.is_finite() {
                l.residual_rel
            } else {
                f64::NAN
            }
        });
        let first = nf.first();
        Validity {
            // A NaN residual is not <= the limit: it is off too.
            valid: first.is_none() && rel <= ENERGY_RESIDUAL_LIMIT,
            non_finite_at_s: first.map(|(t, _, _)| t),
            non_finite_output: first.map(|(_, name, _)| name.to_string()),
            energy_residual_rel: rel,
            energy_residual_limit: ENERGY_RESIDUAL_LIMIT,
        }
    }

    /// True when the ledger balanced within the limit (a NaN residual did not).
    pub fn energy_balanced(&self) -> bool {
        self.energy_residual_rel <= self.energy_residual_limit
    }

    /// What is wrong, in words; `None` when valid.
    pub fn problem(&self) -> Option<String> {
        if self.valid {
            return None;
        }
        let mut why = Vec::new();
        if let (Some(t), Some(name)) = (self.non_finite_at_s, &self.non_finite_output) {
            why.push(format!(
                "output {name} is not a finite number from t = {t:.3} s"
            ));
        }
        if !self.energy_balanced() {
            why.push(format!(
                "the energy ledger is off by {:.3e} of its throughput (limit {:.1} %, \
                 MODEL.md section 8)",
                self.energy_residual_rel,
                self.energy_residual_limit * 100.0
            ));
        }
        Some(format!(
            "the simulation itself is not valid: {}; no figure of this run can be trusted",
            why.join("; ")
        ))
    }
}

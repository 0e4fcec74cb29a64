//! Per-vehicle constants and the drive-line coefficients of the right-hand side, computed once
//! (SPEC sections 4 and 8: `delta` of eq. 31 with P7 and D3, `J_w`, reciprocals).
//!
//! Owns the numbers that depend only on the vehicle (precomputed at `Plant::new`) and a
//! one-entry memo of those that depend on the rolling radius and the `c_L`/`c_R` switches,
//! so that a step recomputes them only when `r_kw` or a switch changed. Every value is the
//! same floating-point number the `drivetrain` functions give. It must not hold plant state
//! or decide anything: `plant::model` asks for the coefficients of its present context.

use std::cell::Cell;

use super::drivetrain::{delta_with, drive_inertia, rear_delta};
use super::params::VehicleParams;

/// Numbers that depend only on the vehicle.
#[derive(Debug, Clone, Copy)]
pub struct VehicleConstants {
    /// `1 / r_dw`.
    pub inv_r_dw: f64,
    /// `1 / J_e`.
    pub inv_j_e: f64,
    /// `J_w` for `c_L` = 0 and 1 (SPEC section 8).
    pub j_w: [f64; 2],
    /// The rear axle's term of `delta` for `c_R` = 0 and 1 (P7).
    pub rear: [f64; 2],
}

impl VehicleConstants {
    /// The constants of `p`.
    pub fn new(p: &VehicleParams) -> Self {
        VehicleConstants {
            inv_r_dw: 1.0 / p.r_dw,
            inv_j_e: 1.0 / p.j_e,
            j_w: [drive_inertia(p, 0.0), drive_inertia(p, 1.0)],
            rear: [rear_delta(p, 0.0), rear_delta(p, 1.0)],
        }
    }
}

/// Drive-line coefficients for one rolling radius and one setting of `c_L`, `c_R`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveLine {
    /// Reduced-mass factor `delta`.
    pub delta: f64,
    /// `J_w`.
    pub j_w: f64,
    /// `1 / r_kw`.
    pub inv_r_kw: f64,
    /// `1 / (delta m_a)`.
    pub inv_dm: f64,
    /// `r_dw - r_kw`.
    pub creep: f64,
}

/// A one-entry memo of [`DriveLine`], keyed by `r_kw` (bit for bit), `c_L` and `c_R`.
#[derive(Debug, Clone)]
pub struct DriveLineMemo {
    entry: Cell<Option<(u64, bool, bool, DriveLine)>>,
}

impl DriveLineMemo {
    /// An empty memo.
    pub fn new() -> Self {
        DriveLineMemo {
            entry: Cell::new(None),
        }
    }

    /// The coefficients for `r_kw` with the clutch locked (`c_l`) and the rear axle rolling
    /// (`c_r`), from the memo when nothing changed since the last call.
    pub fn get(
        &self,
        p: &VehicleParams,
        k: &VehicleConstants,
        r_kw: f64,
        c_l: bool,
        c_r: bool,
    ) -> DriveLine {
        let key = r_kw.to_bits();
        if let Some((r, l, c, line)) = self.entry.get() {
            if r == key && l == c_l && c == c_r {
                return line;
            }
        }
        let j_w = k.j_w[usize::from(c_l)];
        let delta = delta_with(p, j_w, r_kw, k.rear[usize::from(c_r)]);
        let line = DriveLine {
            delta,
            j_w,
            inv_r_kw: 1.0 / r_kw,
            inv_dm: 1.0 / (delta * p.m_a),
            creep: p.r_dw - r_kw,
        };
        self.entry.set(Some((key, c_l, c_r, line)));
        line
    }
}

impl Default for DriveLineMemo {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::drivetrain::delta;

    #[test]
    fn memo_gives_the_drivetrain_numbers_bit_for_bit() {
        let p = VehicleParams::default();
        let k = VehicleConstants::new(&p);
        let memo = DriveLineMemo::new();
        for r in [0.475, 0.4731, 0.4769] {
            for (c_l, c_r) in [(false, false), (true, false), (false, true), (true, true)] {
                for _ in 0..2 {
                    let line = memo.get(&p, &k, r, c_l, c_r);
                    let want = delta(&p, r, f64::from(u8::from(c_l)), f64::from(u8::from(c_r)));
                    assert_eq!(line.delta.to_bits(), want.to_bits());
                    assert_eq!(line.inv_dm.to_bits(), (1.0 / (want * p.m_a)).to_bits());
                }
            }
        }
    }
}

//! Rear brake: chamber pressure to brake torque, with an optional first-order lag
//! (SPEC section 2: `M_tb = k_b max(0, p - p0)`, lag `tau_b`).
//!
//! Owns the brake torque state. It must not know of the rear axle's modes: the plant reads the
//! torque and decides what it holds.

use super::params::VehicleParams;

/// Brake torque capacity with its lag state.
#[derive(Debug, Clone, PartialEq)]
pub struct Brake {
    torque: f64,
}

impl Brake {
    /// A brake already settled at `pressure_bar`.
    pub fn settled(p: &VehicleParams, pressure_bar: f64) -> Self {
        Brake {
            torque: target_torque(p, pressure_bar),
        }
    }

    /// Current brake torque capacity `M_tb` [N m].
    pub fn torque(&self) -> f64 {
        self.torque
    }

    /// Advances the lag by `dt` towards the torque of `pressure_bar` (exact for a pressure held
    /// over the step); with `tau_b` = 0 the torque follows at once.
    pub fn advance(&mut self, p: &VehicleParams, pressure_bar: f64, dt: f64) {
        let target = target_torque(p, pressure_bar);
        if p.tau_b <= 0.0 {
            self.torque = target;
        } else {
            let k = (-dt / p.tau_b).exp();
            self.torque = target + (self.torque - target) * k;
        }
    }
}

/// Settled brake torque for a chamber pressure; non-finite pressures count as 0.
pub fn target_torque(p: &VehicleParams, pressure_bar: f64) -> f64 {
    if pressure_bar.is_finite() {
        p.k_b_nm_per_bar * (pressure_bar - p.p0_bar).max(0.0)
    } else {
        0.0
    }
}

/// Pressure that gives brake torque `m_tb` (0 for no torque).
pub fn pressure_for_torque(p: &VehicleParams, m_tb: f64) -> f64 {
    if m_tb <= 0.0 {
        0.0
    } else {
        m_tb / p.k_b_nm_per_bar + p.p0_bar
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pressure_below_threshold_gives_no_torque() {
        let p = VehicleParams::default();
        assert_eq!(target_torque(&p, 0.3), 0.0);
        assert!((target_torque(&p, 2.4) - 8000.0).abs() < 1e-9);
        assert!((target_torque(&p, pressure_for_torque(&p, 7687.0)) - 7687.0).abs() < 1e-9);
    }

    #[test]
    fn lag_approaches_the_target() {
        let p = VehicleParams {
            tau_b: 0.1,
            ..VehicleParams::default()
        };
        let mut b = Brake::settled(&p, 0.0);
        b.advance(&p, 2.4, 0.1);
        assert!((b.torque() - 8000.0 * (1.0 - (-1.0f64).exp())).abs() < 1e-6);
    }
}

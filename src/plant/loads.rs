//! Normal axle loads (SPEC section 4, eq. 5 corrected: P1; inertial transfer switch D1).
//!
//! Owns the one formula for the front and rear normal loads. It must not decide which `d` or
//! `dv/dt` to use: the caller passes the previous step's values (SPEC section 4, no algebraic
//! loop).

use super::params::VehicleParams;

/// Normal loads on the axles [N].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxleLoads {
    /// Front (drive) axle `R_zw`.
    pub front: f64,
    /// Rear (braked) axle `R_zh`.
    pub rear: f64,
}

/// `R_zw` and `R_zh` with `d` the rear contact offset `F_h / c_t` (0 outside HOLD) and `accel`
/// the body acceleration, both of the previous step (eq. 5 corrected, P1; `k_I` is D1).
pub fn axle_loads(p: &VehicleParams, sin_a: f64, cos_a: f64, d: f64, accel: f64) -> AxleLoads {
    let g_a = p.weight();
    let front = (g_a * cos_a * (p.b - d) - g_a * sin_a * p.h_g - p.k_i * p.m_a * accel * p.h_g)
        / (p.wheelbase - d);
    AxleLoads {
        front,
        rear: g_a * cos_a - front,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn loads_sum_to_the_normal_weight() {
        let p = VehicleParams::default();
        let (s, c) = p.alpha().sin_cos();
        let l = axle_loads(&p, s, c, p.static_deformation(), 0.3);
        assert!((l.front + l.rear - p.weight() * c).abs() < 1e-6);
    }
}

//! Drive-line relations of the front axle (SPEC sections 2, 3 and 4).
//!
//! Owns the pure functions that turn transmission torque into wheel torque, give the drive
//! tyres' rolling radius (eq. 33 with D2) and the reduced inertia `delta` (eq. 32 corrected,
//! P7, with the clutch switch D3). It must not hold state or know of modes beyond the two
//! switches it is handed (`c_l`, `c_r`).

use super::params::VehicleParams;

/// Wheel torque `M_k` from the torque delivered into the transmission `T_in` (SPEC section 3):
/// the efficiency reduces forward torque and increases the torque needed when driven back.
pub fn wheel_torque(p: &VehicleParams, t_in: f64) -> f64 {
    if t_in >= 0.0 {
        p.u_tr * p.eta_tr * t_in
    } else {
        p.u_tr * t_in / p.eta_tr
    }
}

/// Transmission torque `T_in` that produces wheel torque `m_k` (inverse of [`wheel_torque`]).
pub fn transmission_torque(p: &VehicleParams, m_k: f64) -> f64 {
    if m_k >= 0.0 {
        m_k / (p.u_tr * p.eta_tr)
    } else {
        m_k * p.eta_tr / p.u_tr
    }
}

/// Smallest rolling radius accepted, as a fraction of `r_dw`: below it eq. 33 is far outside
/// its validity (P8 flags that much earlier), and the radius is held here to keep the state
/// finite (SPEC section 5).
pub const MIN_RADIUS_FRACTION: f64 = 0.5;

/// Rolling radius of the drive wheels `r_kw = r_dw - lambda M_k s` (eq. 33; the factor `s` is
/// D2). `s` is the sign of motion (+1 uphill, -1 roll-back). Held at
/// [`MIN_RADIUS_FRACTION`] `* r_dw` at the least.
pub fn rolling_radius(p: &VehicleParams, m_k: f64, s: f64) -> f64 {
    (p.r_dw - p.lambda * m_k * s).max(MIN_RADIUS_FRACTION * p.r_dw)
}

/// Inertia at the drive wheels `J_w = c_L J_e u^2 eta + J_in u^2 eta + J_kw` (SPEC section 8).
pub fn drive_inertia(p: &VehicleParams, c_l: f64) -> f64 {
    let u2eta = p.u_tr * p.u_tr * p.eta_tr;
    c_l * p.j_e * u2eta + p.j_in * u2eta + p.j_kw
}

/// Reduced-mass factor `delta` of eq. 31 with eq. 32 corrected (P7): body mass, drive line at
/// the drive wheels (`c_l` = 1 only with the clutch locked, D3) and the rear axle (`c_r` = 1
/// only in ROLL).
pub fn delta(p: &VehicleParams, r_kw: f64, c_l: f64, c_r: f64) -> f64 {
    delta_with(p, drive_inertia(p, c_l), r_kw, rear_delta(p, c_r))
}

/// `delta` from the drive-wheel inertia `j_w` and the rear axle's term [`rear_delta`]
/// (precomputed per vehicle by the plant; the same numbers as [`delta`]).
pub fn delta_with(p: &VehicleParams, j_w: f64, r_kw: f64, rear: f64) -> f64 {
    1.0 + j_w / (p.m_a * r_kw * p.r_dw) + rear
}

/// The rear axle's term of `delta`, `c_r J_kh / (m_a r_dh^2)` (P7).
pub fn rear_delta(p: &VehicleParams, c_r: f64) -> f64 {
    c_r * p.j_kh / (p.m_a * p.r_dh * p.r_dh)
}

/// Kinetic energy of body and rotating parts at speed `v` [J] (SPEC section 8): the body,
/// the drive line of inertia `j_w` (at the drive wheels) turning at `v / r_kw`, and the rear
/// axle when it rolls (`c_r` = 1).
pub fn kinetic_energy_with(p: &VehicleParams, v: f64, r_kw: f64, j_w: f64, c_r: f64) -> f64 {
    let w_front = v / r_kw;
    let body_and_front = 0.5 * p.m_a * v * v + 0.5 * j_w * w_front * w_front;
    if c_r == 0.0 {
        // The rear term is an exact 0 here.
        return body_and_front;
    }
    let w_rear = v / p.r_dh;
    body_and_front + 0.5 * c_r * p.j_kh * w_rear * w_rear
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn efficiency_law_is_inverted_exactly() {
        let p = VehicleParams::default();
        for t in [-300.0, -1.0, 0.0, 2.5, 700.0] {
            let back = transmission_torque(&p, wheel_torque(&p, t));
            assert!((back - t).abs() < 1e-9, "{t} -> {back}");
        }
        assert!(wheel_torque(&p, -100.0).abs() > wheel_torque(&p, 100.0).abs());
    }

    #[test]
    fn radius_shrinks_with_forward_torque_and_grows_in_rollback() {
        let p = VehicleParams::default();
        assert!(rolling_radius(&p, 9000.0, 1.0) < p.r_dw);
        assert!(rolling_radius(&p, 9000.0, -1.0) > p.r_dw);
        assert_eq!(rolling_radius(&p, 1e9, 1.0), MIN_RADIUS_FRACTION * p.r_dw);
    }

    #[test]
    fn delta_includes_body_and_rear_axle() {
        let p = VehicleParams::default();
        let r = rolling_radius(&p, 9000.0, 1.0);
        let d_roll = delta(&p, r, 0.0, 1.0);
        let d_hold = delta(&p, r, 0.0, 0.0);
        assert!(d_roll > d_hold && d_hold > 1.0);
        assert!((d_roll - 1.0734).abs() < 1e-3, "{d_roll}");
    }
}

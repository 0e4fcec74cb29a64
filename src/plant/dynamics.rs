//! The equation of motion and its fixed-step RK4 integrator (SPEC sections 4 and 5, D9).
//!
//! Owns the integrated state vector, the right-hand side under a frozen context (rear mode,
//! direction of motion, stuck flag, drive source, rolling radius: all held constant inside a
//! step, D9) and one RK4 step. It must not decide events or transitions: `plant::Plant` does
//! that, and localises events by calling [`rk4`] over shorter intervals.

use nalgebra::SVector;

use super::drivetrain::wheel_torque;
use super::engine::{clutch_capacity, engine_torque, rpm, Clutch};
use super::modes::RearMode;
use super::params::VehicleParams;

/// Number of integrated quantities.
pub const N: usize = 9;
/// The integrated state: motion, engine speed and the energy integrals of SPEC section 8.
pub type State = SVector<f64, N>;

/// Body displacement `x` [m].
pub const X: usize = 0;
/// Body velocity `v` [m/s].
pub const V: usize = 1;
/// Engine speed `omega_e` [rad/s] (offline fuel mode only).
pub const WE: usize = 2;
/// `integral M_k omega_kw dt` [J].
pub const E_IN: usize = 3;
/// `integral |M_k omega_kw| dt` [J], the scale of the residual.
pub const E_ABS: usize = 4;
/// Drive-axle rolling loss `E_rr` [J].
pub const E_RR: usize = 5;
/// Drive tyre creep loss `E_slip` [J] (eq. 33, D2).
pub const E_SLIP: usize = 6;
/// Rear friction work in ROLL and SLIDE `E_rear` [J].
pub const E_REAR: usize = 7;
/// Rear tyre damper work `E_damp` [J] (D6).
pub const E_DAMP: usize = 8;

/// Where the wheel torque comes from during a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TorqueSource {
    /// A wheel torque held over the step [N m] (CAN or table input).
    Held(f64),
    /// The offline engine and clutch (SPEC section 7) at fuel supply `h`.
    Engine { h: f64, clutch: Clutch },
}

/// Everything held constant over one (sub-)step (D9).
#[derive(Debug, Clone, Copy)]
pub struct Frozen {
    /// Rear axle mode.
    pub mode: RearMode,
    /// Direction of motion `s`, +1 or -1 (for `v = 0` the break-away direction).
    pub s: f64,
    /// Body stuck (Karnopp, D4): no motion.
    pub stuck: bool,
    /// Wheel torque source.
    pub torque: TorqueSource,
    /// Plant time at the start of the interval [s] (clutch ramp).
    pub t0: f64,
    /// Rear brake torque capacity `M_tb` [N m].
    pub m_tb: f64,
    /// HOLD anchor `x_a` [m].
    pub x_a: f64,
    /// Front rolling-resistance moment `M_fw0` [N m].
    pub m_fw0: f64,
    /// Rear rolling-resistance moment `M_fh0` [N m].
    pub m_fh0: f64,
    /// Rear normal load `R_zh` [N].
    pub r_zh: f64,
    /// Drive tyre rolling radius `r_kw` [m] (eq. 33, D2), fixed at the interval's start.
    pub r_kw: f64,
    /// Reduced-mass factor `delta` (P7, D3).
    pub delta: f64,
    /// Inertia at the drive wheels `J_w` [kg m^2].
    pub j_w: f64,
    /// Grade force `G_a sin(alpha)` [N].
    pub grade: f64,
}

/// Per-interval constants of the right-hand side, precomputed once so that the four RK4
/// stages do no division.
#[derive(Debug, Clone, Copy)]
pub struct Coefficients {
    inv_r_kw: f64,
    inv_r_dw: f64,
    inv_dm: f64,
    inv_j_e: f64,
    /// `r_dw - r_kw`.
    creep: f64,
    /// `F_h` in ROLL and SLIDE (independent of the state).
    rear_const: f64,
    /// `s M_fw0`.
    s_m_fw0: f64,
}

impl Frozen {
    /// The constants of this interval's right-hand side.
    pub fn coefficients(&self, p: &VehicleParams) -> Coefficients {
        let rear_const = match self.mode {
            RearMode::Hold => 0.0,
            RearMode::Roll => -self.s * (self.m_tb + self.m_fh0) / p.r_dh,
            RearMode::Slide => -self.s * p.phi * self.r_zh,
        };
        Coefficients {
            inv_r_kw: 1.0 / self.r_kw,
            inv_r_dw: 1.0 / p.r_dw,
            inv_dm: 1.0 / (self.delta * p.m_a),
            inv_j_e: 1.0 / p.j_e,
            creep: p.r_dw - self.r_kw,
            rear_const,
            s_m_fw0: self.s * self.m_fw0,
        }
    }
}

/// Quantities the right-hand side computes on the way, for outputs and events.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Aux {
    /// Wheel torque `M_k` [N m].
    pub m_k: f64,
    /// Clutch torque `T_c` [N m] (0 outside fuel mode).
    pub t_c: f64,
    /// Engine torque `M_e` [N m] (0 outside fuel mode).
    pub m_e: f64,
    /// Rear axle force `F_h` [N], positive uphill.
    pub f_h: f64,
    /// Body acceleration `dv/dt` [m/s^2].
    pub accel: f64,
}

/// Rear axle force by mode (SPEC section 4).
pub fn rear_force(p: &VehicleParams, f: &Frozen, x: f64, v: f64) -> f64 {
    match f.mode {
        RearMode::Hold => p.c_t * (f.x_a - x) - p.k_t * v,
        RearMode::Roll => -f.s * (f.m_tb + f.m_fh0) / p.r_dh,
        RearMode::Slide => -f.s * p.phi * f.r_zh,
    }
}

#[inline]
/// Wheel, clutch and engine torques from `source` for the state `y` at plant time `t`.
pub fn torques(p: &VehicleParams, source: TorqueSource, y: &State, t: f64) -> (f64, f64, f64) {
    match source {
        TorqueSource::Held(m_k) => (m_k, 0.0, 0.0),
        TorqueSource::Engine { h, clutch } => {
            let m_e = engine_torque(h, rpm(y[WE]));
            match clutch {
                Clutch::Locked => (wheel_torque(p, m_e), m_e, m_e),
                Clutch::Slipping { slip_sign } => {
                    let t_c = clutch_capacity(t) * f64::from(slip_sign);
                    (wheel_torque(p, t_c), t_c, m_e)
                }
            }
        }
    }
}

/// The right-hand side `dy/dt` at `tau` into the interval, with the auxiliary quantities.
pub fn rhs(p: &VehicleParams, f: &Frozen, y: &State, tau: f64) -> (State, Aux) {
    rhs_with(p, f, &f.coefficients(p), y, tau)
}

fn rhs_with(p: &VehicleParams, f: &Frozen, c: &Coefficients, y: &State, tau: f64) -> (State, Aux) {
    let (m_k, t_c, m_e) = torques(p, f.torque, y, f.t0 + tau);
    let v = if f.stuck { 0.0 } else { y[V] };
    let f_h = match f.mode {
        RearMode::Hold => p.c_t * (f.x_a - y[X]) - p.k_t * v,
        RearMode::Roll | RearMode::Slide => c.rear_const,
    };
    // Equation of motion (SPEC section 4, eq. 31 with P7).
    let accel = if f.stuck {
        0.0
    } else {
        ((m_k - c.s_m_fw0) * c.inv_r_dw - f.grade + f_h) * c.inv_dm
    };
    let w_kw = v * c.inv_r_kw;
    let mut dy = State::zeros();
    dy[X] = v;
    dy[V] = accel;
    dy[WE] = match f.torque {
        TorqueSource::Held(_) => 0.0,
        TorqueSource::Engine {
            clutch: Clutch::Locked,
            ..
        } => p.u_tr * accel * c.inv_r_kw,
        TorqueSource::Engine { .. } => (m_e - t_c) * c.inv_j_e,
    };
    // Energy ledger rates (SPEC section 8).
    let p_in = m_k * w_kw;
    dy[E_IN] = p_in;
    dy[E_ABS] = p_in.abs();
    dy[E_RR] = f.m_fw0 * w_kw.abs();
    let f_x = (m_k - c.s_m_fw0 - f.j_w * accel * c.inv_r_kw) * c.inv_r_dw;
    dy[E_SLIP] = f_x * c.creep * w_kw;
    match f.mode {
        RearMode::Hold => dy[E_DAMP] = p.k_t * v * v,
        RearMode::Roll | RearMode::Slide => dy[E_REAR] = -f_h * v,
    }
    (
        dy,
        Aux {
            m_k,
            t_c,
            m_e,
            f_h,
            accel,
        },
    )
}

/// One classical RK4 step of length `h` from `y` (D9).
pub fn rk4(p: &VehicleParams, f: &Frozen, y: &State, h: f64) -> State {
    let c = f.coefficients(p);
    let (k1, _) = rhs_with(p, f, &c, y, 0.0);
    let (k2, _) = rhs_with(p, f, &c, &(y + k1 * (0.5 * h)), 0.5 * h);
    let (k3, _) = rhs_with(p, f, &c, &(y + k2 * (0.5 * h)), 0.5 * h);
    let (k4, _) = rhs_with(p, f, &c, &(y + k3 * h), h);
    y + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0)
}

//! Vehicle parameters (SPEC sections 2 and 9) and their validation.
//!
//! Owns the parameter set, its built-in default (the example truck of SPEC section 9) and the
//! rules that refuse parameters under which the state could not stay finite (SPEC section 5).
//! It must not read files: `crate::config` parses vehicle files into this type.

use serde::{Deserialize, Serialize};

/// Gravitational acceleration [m/s^2] (SPEC section 2).
pub const G: f64 = 9.81;

/// Every parameter of the model, named after the SPEC's symbols, in SI units except where the
/// name says otherwise (`alpha_deg`, `p0_bar`, `k_b_nm_per_bar`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VehicleParams {
    /// Vehicle mass `m_a` [kg].
    pub m_a: f64,
    /// Slope `alpha` [deg], uphill positive.
    pub alpha_deg: f64,
    /// Wheelbase `L` [m].
    pub wheelbase: f64,
    /// Front axle to centre of mass `a` [m].
    pub a: f64,
    /// Centre of mass to rear axle `b` [m].
    pub b: f64,
    /// Height of the centre of mass `h_g` [m].
    pub h_g: f64,
    /// Dynamic radius of the front (drive) wheels `r_dw` [m].
    pub r_dw: f64,
    /// Dynamic radius of the rear (braked) wheels `r_dh` [m].
    pub r_dh: f64,
    /// Tangential elasticity of the drive tyres `lambda` [m/(N m)] (eq. 33, D2).
    pub lambda: f64,
    /// Longitudinal stiffness of the rear axle's tyres `c_t` [N/m].
    pub c_t: f64,
    /// Rear tyre damping `k_t` [N s/m] (D6; 0 in the paper).
    pub k_t: f64,
    /// Rolling-resistance arm of the front axle `a_fw` [m] (eq. 20).
    pub a_fw: f64,
    /// Rolling-resistance arm of the rear axle `a_fh` [m] (eq. 20).
    pub a_fh: f64,
    /// Adhesion coefficient `phi`; sliding friction equals it (D7).
    pub phi: f64,
    /// Engine inertia `J_e` [kg m^2].
    pub j_e: f64,
    /// Transmission-input inertia `J_in` [kg m^2].
    pub j_in: f64,
    /// Front axle inertia `J_kw` (wheels, shafts, differential) [kg m^2].
    pub j_kw: f64,
    /// Rear axle inertia `J_kh` [kg m^2].
    pub j_kh: f64,
    /// Overall drivetrain ratio `u_tr` (gear x final drive).
    pub u_tr: f64,
    /// Drivetrain efficiency `eta_tr`.
    pub eta_tr: f64,
    /// Brake gain `k_b` [N m/bar]: `M_tb = k_b max(0, p - p0)`.
    pub k_b_nm_per_bar: f64,
    /// Brake threshold pressure `p0` [bar].
    pub p0_bar: f64,
    /// First-order brake lag `tau_b` [s] (0: none).
    pub tau_b: f64,
    /// Inertial load transfer switch `k_I` (D1): 0 static loads, 1 with transfer.
    pub k_i: f64,
    /// Clutch locked in torque-input mode (D3): `c_L = 1` when true. Default false (slipping).
    pub clutch_locked: bool,
}

impl Default for VehicleParams {
    /// The example truck of SPEC section 9 (9,500 kg on 10 degrees).
    fn default() -> Self {
        VehicleParams {
            m_a: 9500.0,
            alpha_deg: 10.0,
            wheelbase: 3.8,
            a: 1.9,
            b: 1.9,
            h_g: 1.1,
            r_dw: 0.475,
            r_dh: 0.475,
            lambda: 2.0e-6,
            c_t: 2.0e6,
            k_t: 0.0,
            a_fw: 0.0045,
            a_fh: 0.0045,
            phi: 0.75,
            j_e: 1.5,
            j_in: 0.05,
            j_kw: 28.0,
            j_kh: 56.0,
            u_tr: 40.0,
            eta_tr: 0.87,
            k_b_nm_per_bar: 4000.0,
            p0_bar: 0.4,
            tau_b: 0.0,
            k_i: 0.0,
            clutch_locked: false,
        }
    }
}

/// A parameter that breaks a rule, with the rule it breaks.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("parameter `{name}` = {value}: {rule}")]
pub struct ParamError {
    /// The parameter's name as written in a vehicle file.
    pub name: &'static str,
    /// The refused value.
    pub value: f64,
    /// The rule, in words.
    pub rule: &'static str,
}

impl VehicleParams {
    /// Slope in radians.
    pub fn alpha(&self) -> f64 {
        self.alpha_deg.to_radians()
    }

    /// Weight `G_a = m_a g` [N].
    pub fn weight(&self) -> f64 {
        self.m_a * G
    }

    /// Static rear tyre deformation `e = G_a sin(alpha) / c_t` (SPEC section 10, figure 1).
    pub fn static_deformation(&self) -> f64 {
        self.weight() * self.alpha().sin() / self.c_t
    }

    /// Refuses parameter sets under which the state could not stay finite (SPEC section 5):
    /// each error names the parameter and the rule.
    pub fn validate(&self) -> Result<(), ParamError> {
        let positive: [(&'static str, f64); 9] = [
            ("m_a", self.m_a),
            ("wheelbase", self.wheelbase),
            ("r_dw", self.r_dw),
            ("r_dh", self.r_dh),
            ("c_t", self.c_t),
            ("phi", self.phi),
            ("u_tr", self.u_tr),
            ("eta_tr", self.eta_tr),
            ("h_g", self.h_g),
        ];
        let non_negative: [(&'static str, f64); 12] = [
            ("lambda", self.lambda),
            ("k_t", self.k_t),
            ("a_fw", self.a_fw),
            ("a_fh", self.a_fh),
            ("j_e", self.j_e),
            ("j_in", self.j_in),
            ("j_kw", self.j_kw),
            ("j_kh", self.j_kh),
            ("k_b_nm_per_bar", self.k_b_nm_per_bar),
            ("p0_bar", self.p0_bar),
            ("tau_b", self.tau_b),
            ("a", self.a),
        ];
        let all = positive.iter().chain(non_negative.iter());
        for &(name, value) in all.clone() {
            if !value.is_finite() {
                return Err(ParamError {
                    name,
                    value,
                    rule: "must be a finite number",
                });
            }
        }
        for (name, value) in [
            ("alpha_deg", self.alpha_deg),
            ("b", self.b),
            ("k_i", self.k_i),
        ] {
            if !value.is_finite() {
                return Err(ParamError {
                    name,
                    value,
                    rule: "must be a finite number",
                });
            }
        }
        for &(name, value) in &positive {
            if value <= 0.0 {
                return Err(ParamError {
                    name,
                    value,
                    rule: "must be greater than 0",
                });
            }
        }
        for &(name, value) in &non_negative {
            if value < 0.0 {
                return Err(ParamError {
                    name,
                    value,
                    rule: "must not be negative",
                });
            }
        }
        if self.eta_tr > 1.0 {
            return Err(ParamError {
                name: "eta_tr",
                value: self.eta_tr,
                rule: "an efficiency must be at most 1",
            });
        }
        if self.alpha_deg.abs() >= 90.0 {
            return Err(ParamError {
                name: "alpha_deg",
                value: self.alpha_deg,
                rule: "must lie strictly between -90 and 90 degrees",
            });
        }
        if self.b <= 0.0 {
            return Err(ParamError {
                name: "b",
                value: self.b,
                rule: "must be greater than 0",
            });
        }
        if ((self.a + self.b) - self.wheelbase).abs() > 1e-6 * self.wheelbase {
            return Err(ParamError {
                name: "wheelbase",
                value: self.wheelbase,
                rule: "must equal a + b (SPEC section 2)",
            });
        }
        if self.k_i != 0.0 && self.k_i != 1.0 {
            return Err(ParamError {
                name: "k_i",
                value: self.k_i,
                rule: "must be 0 or 1 (D1)",
            });
        }
        // L - d must stay positive (SPEC section 5): d never exceeds the largest tyre
        // deflection the rear axle can carry, phi * G_a / c_t.
        let d_max = self.phi * self.weight() / self.c_t;
        if self.wheelbase <= d_max {
            return Err(ParamError {
                name: "wheelbase",
                value: self.wheelbase,
                rule: "must exceed the largest rear tyre deflection phi G_a / c_t (L - d > 0)",
            });
        }
        Ok(())
    }
}

//! The "traditional" independent-joint PID of the paper's introduction: each
//! joint is servoed on its own error, with no model of the coupled dynamics.

use std::sync::Arc;

use nalgebra::Vector3;

use super::{ControlInput, ControlOutput, Controller, check_per_joint, check_step};
use crate::dynamics::Dynamics;
use crate::error::{Error, Result};

/// The parameters of [`Pid`], per joint. The defaults suit the default
/// mechanism (joint inertia about 7e-4 kg m^2); `docs/control.md` gives the
/// closed-loop poles they place.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PidGains {
    /// `K_p`, N m/rad. Default 5.
    pub kp: Vector3<f64>,
    /// `K_i`, N m/(rad s). Default 20.
    pub ki: Vector3<f64>,
    /// `K_d`, N m s/rad. Default 0.2.
    pub kd: Vector3<f64>,
    /// Bound on the integral of the error, rad s: the integrator state is
    /// clamped to `[-limit, limit]` (anti-windup). Default 0.01 rad s, which
    /// lets the default `K_i` hold 0.2 N m, about 2.5 times the largest
    /// gravity torque along the paper's path. Infinity disables the clamp.
    pub integral_limit: Vector3<f64>,
    /// Conditional integration (a second anti-windup): when set, a joint whose
    /// command exceeds its limit in the direction its error drives it keeps
    /// its integrator frozen for that step. The command itself is not
    /// clipped; the actuator limit is the plant's. `None` (default): never frozen.
    pub torque_limit: Option<Vector3<f64>>,
}

impl Default for PidGains {
    fn default() -> Self {
        PidGains {
            kp: Vector3::repeat(5.0),
            ki: Vector3::repeat(20.0),
            kd: Vector3::repeat(0.2),
            integral_limit: Vector3::repeat(0.01),
            torque_limit: None,
        }
    }
}

impl PidGains {
    /// Gains must be finite and non-negative, the bounds positive.
    pub fn validate(&self) -> Result<()> {
        check_per_joint("kp", &self.kp, 0.0, false, "a gain")?;
        check_per_joint("ki", &self.ki, 0.0, false, "a gain")?;
        check_per_joint("kd", &self.kd, 0.0, false, "a gain")?;
        for (i, &x) in self.integral_limit.iter().enumerate() {
            // Infinity is allowed here: it is the "no clamp" setting.
            if x.is_nan() || x <= 0.0 {
                return Err(Error::invalid(
                    "integral_limit",
                    super::fmt_vec3(&self.integral_limit),
                    format!("joint {}: the bound must be positive", i + 1),
                ));
            }
        }
        if let Some(limit) = &self.torque_limit {
            check_per_joint("torque_limit", limit, 0.0, true, "a torque limit")?;
        }
        Ok(())
    }
}

/// Independent-joint PID with optional gravity feed-forward:
///
/// `tau = K_p e + K_i I + K_d de (+ g^(q))`, `e = q_d - q`, `de = qd_d - qd`,
///
/// the derivative taken from the measured rate (no differencing of `e`), the
/// integral `I` by the rectangle rule with the current sample,
/// `I_k = I_{k-1} + e_k dt`, clamped to `integral_limit`.
///
/// The traditional controller is model-free, so the gravity feed-forward is
/// off unless [`Pid::with_gravity_feedforward`] gives it a model; with it,
/// `g^` is evaluated at the measured `q` (PD plus gravity compensation).
pub struct Pid {
    gains: PidGains,
    gravity: Option<Arc<dyn Dynamics>>,
    integral: Vector3<f64>,
}

impl Pid {
    /// A model-free PID; an error names the first invalid parameter.
    pub fn new(gains: PidGains) -> Result<Self> {
        gains.validate()?;
        Ok(Pid {
            gains,
            gravity: None,
            integral: Vector3::zeros(),
        })
    }

    /// Adds `g^(q)` of `estimate`, at the measured state, to the command.
    pub fn with_gravity_feedforward(mut self, estimate: Arc<dyn Dynamics>) -> Self {
        self.gravity = Some(estimate);
        self
    }

    pub fn gains(&self) -> &PidGains {
        &self.gains
    }

    /// The integrator state `I`, rad s.
    pub fn integral(&self) -> Vector3<f64> {
        self.integral
    }

    /// Restores the integrator state (a co-simulation master rolling back).
    pub fn set_integral(&mut self, integral: Vector3<f64>) {
        self.integral = integral;
    }

    /// Whether the command includes the gravity feed-forward.
    pub fn has_gravity_feedforward(&self) -> bool {
        self.gravity.is_some()
    }
}

impl Controller for Pid {
    fn name(&self) -> &str {
        if self.gravity.is_some() {
            "PID+g"
        } else {
            "PID"
        }
    }

    fn reset(&mut self) {
        self.integral = Vector3::zeros();
    }

    fn gain_units(&self) -> (&'static str, &'static str) {
        ("N m/rad", "N m s/rad")
    }

    /// Without integral action the command depends on the sample only.
    fn is_stateless(&self) -> bool {
        self.gains.ki == Vector3::zeros()
    }

    fn step(&mut self, input: &ControlInput, dt: f64) -> Result<ControlOutput> {
        check_step(input, dt)?;
        let g = &self.gains;
        let e = input.position_error();
        let de = input.velocity_error();
        let feedforward = match &self.gravity {
            Some(model) => model.evaluate(&input.q, &input.qd)?.1.gravity,
            None => Vector3::zeros(),
        };
        let old = self.integral;
        let mut integral = (old + e * dt).zip_map(&g.integral_limit, |x, l| x.clamp(-l, l));
        let pd = g.kp.component_mul(&e) + g.kd.component_mul(&de) + feedforward;
        let mut tau = pd + g.ki.component_mul(&integral);
        if let Some(limit) = &g.torque_limit {
            for i in 0..3 {
                // Integrating e_i pushes tau_i towards the sign of e_i (K_i >= 0):
                // past the limit in that direction, the integrator holds.
                if tau[i].abs() > limit[i] && e[i] * tau[i] > 0.0 {
                    integral[i] = old[i];
                    tau[i] = pd[i] + g.ki[i] * old[i];
                }
            }
        }
        self.integral = integral;
        Ok(ControlOutput::with_gains(tau, g.kp, g.kd))
    }
}

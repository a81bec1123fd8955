//! Computed-torque decoupling control with a PD outer loop (paper, section
//! III.A, Fig. 5).

use std::sync::Arc;

use nalgebra::Vector3;

use super::{
    ControlInput, ControlOutput, Controller, IntegralAction, check_per_joint, check_step,
    computed_torque_law, computed_torque_law_integral,
};
use crate::dynamics::Dynamics;
use crate::error::Result;

/// Computed torque, eq. 34:
///
/// `tau = M^(q) (qdd_d + K_D de + K_P e) + c^(q, qd) + g^(q)`,
///
/// with the hats taken from `estimate` at the measured state. With the plant's
/// own model as the estimate the closed loop is exactly `qdd = u` (eq. 26)
/// and the error obeys `e'' + K_D e' + K_P e = 0` (eq. 28); with the paper's
/// lumped estimate the model error enters as the disturbance of eq. 30-33.
///
/// With [`Self::with_integral`], the outer loop gains `K_I z` (`z` the
/// integral of `e`, conditional integration at the torque limit;
/// src/control/integral.rs): no steady error under a constant disturbance.
pub struct ComputedTorque {
    estimate: Arc<dyn Dynamics>,
    kp: Vector3<f64>,
    kd: Vector3<f64>,
    integral: IntegralAction,
    z: Vector3<f64>,
}

impl ComputedTorque {
    /// Default `K_P`, 1/s^2: with [`Self::DEFAULT_KD`], a critically damped
    /// error with natural frequency 20 rad/s.
    pub const DEFAULT_KP: f64 = 400.0;
    /// Default `K_D`, 1/s.
    pub const DEFAULT_KD: f64 = 40.0;

    /// `K_P` (1/s^2) and `K_D` (1/s) per joint, both positive (eq. 27-29 need
    /// them positive definite).
    pub fn new(estimate: Arc<dyn Dynamics>, kp: Vector3<f64>, kd: Vector3<f64>) -> Result<Self> {
        Self::check_gains(&kp, &kd)?;
        Ok(ComputedTorque {
            estimate,
            kp,
            kd,
            integral: IntegralAction::default(),
            z: Vector3::zeros(),
        })
    }

    /// Adds integral action; `K_I` must be below `K_P K_D` on every joint
    /// (the error's characteristic polynomial `s^3 + K_D s^2 + K_P s + K_I`
    /// is Hurwitz only then), an error naming `ki` otherwise.
    pub fn with_integral(mut self, integral: IntegralAction) -> Result<Self> {
        integral.validate(&self.kp, &self.kd)?;
        self.integral = integral;
        Ok(self)
    }

    pub fn integral_action(&self) -> &IntegralAction {
        &self.integral
    }

    /// The integral of the error `z`, rad s.
    pub fn integral(&self) -> Vector3<f64> {
        self.z
    }

    /// `K_P` and `K_D` finite and positive.
    pub fn check_gains(kp: &Vector3<f64>, kd: &Vector3<f64>) -> Result<()> {
        check_per_joint("kp", kp, 0.0, true, "a gain")?;
        check_per_joint("kd", kd, 0.0, true, "a gain")
    }

    /// The default gains with `estimate`.
    pub fn with_default_gains(estimate: Arc<dyn Dynamics>) -> Self {
        ComputedTorque {
            estimate,
            kp: Vector3::repeat(Self::DEFAULT_KP),
            kd: Vector3::repeat(Self::DEFAULT_KD),
            integral: IntegralAction::default(),
            z: Vector3::zeros(),
        }
    }

    pub fn kp(&self) -> Vector3<f64> {
        self.kp
    }

    pub fn kd(&self) -> Vector3<f64> {
        self.kd
    }

    pub fn estimate(&self) -> &Arc<dyn Dynamics> {
        &self.estimate
    }
}

impl Controller for ComputedTorque {
    fn name(&self) -> &str {
        "CT-PD"
    }

    /// Forgets the integral.
    fn reset(&mut self) {
        self.z = Vector3::zeros();
    }

    /// Without integral action the law depends on the sample only.
    fn is_stateless(&self) -> bool {
        !self.integral.is_active()
    }

    fn step(&mut self, input: &ControlInput, dt: f64) -> Result<ControlOutput> {
        check_step(input, dt)?;
        let (_, terms) = self.estimate.evaluate(&input.q, &input.qd)?;
        let tau = if self.integral.is_active() {
            let ki = self.integral.ki;
            let (z, tau) = self
                .integral
                .step(&self.z, &input.position_error(), dt, |z| {
                    computed_torque_law_integral(
                        &terms,
                        input,
                        &self.kp,
                        &self.kd,
                        &ki.component_mul(z),
                    )
                });
            self.z = z;
            tau
        } else {
            computed_torque_law(&terms, input, &self.kp, &self.kd)
        };
        Ok(ControlOutput::with_gains(tau, self.kp, self.kd))
    }
}

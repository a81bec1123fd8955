//! Computed-torque decoupling control with a PD outer loop (paper, section
//! III.A, Fig. 5).

use std::sync::Arc;

use nalgebra::Vector3;

use super::{
    ControlInput, ControlOutput, Controller, check_per_joint, check_step, computed_torque_law,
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
pub struct ComputedTorque {
    estimate: Arc<dyn Dynamics>,
    kp: Vector3<f64>,
    kd: Vector3<f64>,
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
        Ok(ComputedTorque { estimate, kp, kd })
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

    /// The law has no state.
    fn reset(&mut self) {}

    fn is_stateless(&self) -> bool {
        true
    }

    fn step(&mut self, input: &ControlInput, dt: f64) -> Result<ControlOutput> {
        check_step(input, dt)?;
        let (_, terms) = self.estimate.evaluate(&input.q, &input.qd)?;
        Ok(ControlOutput::with_gains(
            computed_torque_law(&terms, input, &self.kp, &self.kd),
            self.kp,
            self.kd,
        ))
    }
}

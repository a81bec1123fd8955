//! Joint-space controllers behind one small trait: the independent-joint PID
//! baseline, computed-torque PD (eq. 34) and the fuzzy self-tuning
//! computed-torque PD of the paper's Fig. 6. `docs/control.md` gives the laws,
//! the default gains and why.
//!
//! Every controller keeps its state in its struct, reads the measured state
//! and the reference, and allocates nothing per step. [`ControllerConfig`]
//! is the serde form (a `[controller]` table) that builds any of them.

mod adaptive;
mod computed_torque;
pub mod config;
pub mod error_dynamics;
mod fuzzy_ct;
mod integral;
mod pid;

pub use adaptive::{
    AdaptationBound, AdaptiveComputedTorque, AdaptiveGains, AdaptiveLaw, RegressorState,
    sampled_limit,
};
pub use computed_torque::ComputedTorque;
pub use config::{BuildContext, ControllerConfig};
pub use fuzzy_ct::{FuzzyComputedTorque, FuzzyGains};
pub use integral::IntegralAction;
pub use pid::{Pid, PidGains};

use nalgebra::Vector3;

use crate::dynamics::DynamicsTerms;
use crate::dynamics::regressor::ParameterVector;
use crate::error::{Error, Result, ensure_finite};
use crate::trajectory::JointPoint;

/// What a controller sees at a sampling instant: the reference and the
/// measured state (what the sensors report, not the plant's true state).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlInput {
    /// Time, s.
    pub t: f64,
    /// Desired `q_d`, `qd_d`, `qdd_d`.
    pub reference: JointPoint,
    /// Measured joint angles, rad.
    pub q: Vector3<f64>,
    /// Measured (or estimated) joint rates, rad/s.
    pub qd: Vector3<f64>,
}

impl ControlInput {
    /// The position error `e = q_d - q`, rad.
    #[inline]
    pub fn position_error(&self) -> Vector3<f64> {
        self.reference.q - self.q
    }

    /// The velocity error `de = qd_d - qd`, rad/s.
    #[inline]
    pub fn velocity_error(&self) -> Vector3<f64> {
        self.reference.qd - self.qd
    }
}

/// The PD gains a controller used at a step, per joint (units of the
/// controller: N m/rad and N m s/rad for the PID, 1/s^2 and 1/s for the
/// computed-torque laws; [`Controller::gain_units`] names them).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PdGains {
    /// Proportional gains `K_P`.
    pub kp: Vector3<f64>,
    /// Derivative gains `K_D`.
    pub kd: Vector3<f64>,
}

/// What a controller commands for the next sampling period, with the gains it
/// used when it has PD gains to report and the parameter estimate it used
/// when it adapts one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlOutput {
    /// Commanded joint torques, N m (before any actuator limit).
    pub tau: Vector3<f64>,
    /// The PD gains used at this step; `None` for a law that has none (the
    /// log then leaves its gain columns empty).
    pub gains: Option<PdGains>,
    /// The lumped parameters `theta^` the torque was computed with, in the
    /// order of [`crate::dynamics::regressor::PARAMETER_NAMES`]; `None` for a
    /// law that adapts nothing (the log then has no `theta_*` columns). A
    /// fixed-size value: carrying it allocates nothing.
    pub estimate: Option<ParameterVector>,
}

impl ControlOutput {
    /// A command with the PD gains that produced it.
    #[inline]
    pub fn with_gains(tau: Vector3<f64>, kp: Vector3<f64>, kd: Vector3<f64>) -> Self {
        ControlOutput {
            tau,
            gains: Some(PdGains { kp, kd }),
            estimate: None,
        }
    }
}

/// A discrete-time joint controller, stepped once per sampling period.
/// Implementations keep their state in the struct and allocate nothing per step.
pub trait Controller: Send {
    /// A short name for tables and legends.
    fn name(&self) -> &str;
    /// Forgets the state of a previous run (integrators, filters).
    fn reset(&mut self);
    /// The command for the period `[t, t + dt)`. A non-finite input, a
    /// non-positive `dt` or a measured state the controller's model refuses
    /// (singular, out of reach) is an error; the simulator stops the run with it.
    fn step(&mut self, input: &ControlInput, dt: f64) -> Result<ControlOutput>;
    /// True when `step` depends on its input only (no integrator or filter
    /// state), so that it may be evaluated as a continuous-time law.
    fn is_stateless(&self) -> bool {
        false
    }
    /// Units of the reported `kp` and `kd`, for tables and figures. Computed
    /// torque gains act on accelerations (1/s^2, 1/s); a PID's on torques.
    fn gain_units(&self) -> (&'static str, &'static str) {
        ("1/s^2", "1/s")
    }
}

/// The checks every controller makes before it acts on a sample.
pub(crate) fn check_step(input: &ControlInput, dt: f64) -> Result<()> {
    if !(dt.is_finite() && dt > 0.0) {
        return Err(Error::invalid(
            "dt",
            dt,
            "the control period must be positive and finite",
        ));
    }
    ensure_finite("reference.q", input.reference.q.as_slice())?;
    ensure_finite("reference.qd", input.reference.qd.as_slice())?;
    ensure_finite("reference.qdd", input.reference.qdd.as_slice())?;
    ensure_finite("measured q", input.q.as_slice())?;
    ensure_finite("measured qd", input.qd.as_slice())
}

/// The computed-torque law, eq. 34:
/// `tau = M^ (qdd_d + K_D de + K_P e) + c^ + g^`, with `terms` the estimate's
/// `M^`, `c^`, `g^` at the measured state and diagonal gains.
#[inline]
pub(crate) fn computed_torque_law(
    terms: &DynamicsTerms,
    input: &ControlInput,
    kp: &Vector3<f64>,
    kd: &Vector3<f64>,
) -> Vector3<f64> {
    // eq. 27: the outer-loop acceleration command u.
    let u = input.reference.qdd
        + kd.component_mul(&input.velocity_error())
        + kp.component_mul(&input.position_error());
    terms.inverse_dynamics(&u)
}

/// [`computed_torque_law`] with the integral term `K_I z` added to the
/// outer-loop command (src/control/integral.rs).
#[inline]
pub(crate) fn computed_torque_law_integral(
    terms: &DynamicsTerms,
    input: &ControlInput,
    kp: &Vector3<f64>,
    kd: &Vector3<f64>,
    ki_z: &Vector3<f64>,
) -> Vector3<f64> {
    let u = input.reference.qdd
        + kd.component_mul(&input.velocity_error())
        + kp.component_mul(&input.position_error())
        + ki_z;
    terms.inverse_dynamics(&u)
}

/// Formats a per-joint value for an error message: `[a, b, c]`.
pub(crate) fn fmt_vec3(v: &Vector3<f64>) -> String {
    format!("[{}, {}, {}]", v.x, v.y, v.z)
}

/// A per-joint parameter must be finite and at least (or above) `min`.
pub(crate) fn check_per_joint(
    key: &str,
    v: &Vector3<f64>,
    min: f64,
    strict: bool,
    what: &str,
) -> Result<()> {
    for (i, &x) in v.iter().enumerate() {
        let bad = !x.is_finite() || x < min || (strict && x == min);
        if bad {
            let reason = if !x.is_finite() {
                format!("joint {}: {what} must be finite", i + 1)
            } else if strict {
                format!("joint {}: {what} must be greater than {min}", i + 1)
            } else {
                format!("joint {}: {what} must be at least {min}", i + 1)
            };
            return Err(Error::invalid(key, fmt_vec3(v), reason));
        }
    }
    Ok(())
}

//! Closed-loop simulation: the plant integrated accurately between sampling
//! instants, the controller sampled at its own rate with a zero-order hold,
//! actuator torque limits, sensors, and a log of every control step.
//!
//! Three levels, each usable alone: [`Plant::advance`] holds a torque over an
//! interval and integrates (an external controller's primitive);
//! [`Simulation::step`] runs one control period of the closed loop (the
//! caller owns the loop, as with MuJoCo's `mj_step`); [`simulate`] runs the
//! loop to its end and keeps the log.
//!
//! The README's library example, which these doc tests keep compiling:
//!
//! ```
//! use nalgebra::Vector3;
//! use spw::dynamics::{Dynamics, FullModel};
//! use spw::kinematics::{KNEE_OUT, inverse_kinematics};
//! use spw::scenario::Scenario;
//! use spw::sim::{Integrator, Outcome, Simulation, Step, state_from};
//! use spw::Mechanism;
//!
//! // Kinematics and dynamics are plain functions of an immutable mechanism.
//! let mech = Mechanism::default();
//! let q = inverse_kinematics(&mech, &Vector3::new(0.01, 0.02, 0.09), KNEE_OUT)?;
//! let model = FullModel::new(mech);
//! let qdd = model.forward_dynamics(&q, &Vector3::zeros(), &Vector3::new(0.06, 0.05, 0.05))?;
//!
//! // The paper's experiment, one control period at a time (the caller owns the loop).
//! let mut setup = Scenario::default().setup()?;
//! let mut sim = Simulation::new(
//!     &setup.plant,
//!     setup.controller.as_mut(),
//!     setup.trajectory.as_ref(),
//!     &setup.settings,
//! )?;
//! let mut worst = 0.0f64;
//! while let Step::Row(row) = sim.step() {
//!     worst = worst.max(row.task_error); // sense, command, hold, integrate
//! }
//! println!("{:?} after {} rows, largest task error {worst:.2e} m", sim.outcome(), sim.rows_logged());
//!
//! // Or step the plant alone with torques of your own: hold tau for 1 ms.
//! let mut integrator = Integrator::new(setup.settings.integrator)?;
//! let x = state_from(&q, &Vector3::zeros());
//! let x = setup.plant.advance(&mut integrator, 0.0, &x, &Vector3::new(0.06, 0.05, 0.05), 1e-3)?;
//! # assert_eq!(sim.outcome(), Some(&Outcome::Completed));
//! # assert!(qdd.iter().chain(x.iter()).all(|v| v.is_finite()) && worst < 3e-3);
//! # Ok::<(), spw::Error>(())
//! ```

pub mod integrator;
pub mod metrics;
pub mod plant;
pub mod sensors;
pub mod simulation;

pub use integrator::{Integrator, IntegratorConfig, State};
pub use metrics::Metrics;
pub use plant::{Disturbance, Friction, MAX_STEPS_PER_ADVANCE, Plant, split_state, state_from};
pub use sensors::{SensorConfig, Sensors, VelocitySource};
pub use simulation::{MAX_CONTROL_STEPS, Simulation, Step, control_periods, simulate};

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::control::PdGains;
use crate::dynamics::regressor::ParameterVector;
use crate::error::{Error, Result};

/// A number for a message: plain when it reads well (`0.001`, `5`, `1000`),
/// in scientific notation when plain would print a long row of digits
/// (`1e12`, `1e-300`).
pub(crate) fn fmt_number(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-3..1e4).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// Settings of a run (the `[sim]` table of a scenario).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimSettings {
    /// Length of the run, s; `None` = the trajectory's duration.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub duration: Option<f64>,
    /// Controller sampling rate, Hz.
    pub control_rate: f64,
    pub integrator: IntegratorConfig,
    /// Actuator torque limit per joint, N m (the command is clipped to +-limit).
    pub torque_limit: [f64; 3],
    /// Initial joint offset from the reference, `q(0) = q_d(0) + offset`, rad.
    pub initial_offset: [f64; 3],
    pub sensors: SensorConfig,
    /// Task-error band that defines settling, m.
    pub settling_band: f64,
    /// A joint rate above this counts as divergence, rad/s.
    pub max_joint_rate: f64,
    /// How the command is held between sampling instants.
    pub hold: Hold,
    /// The reference is checked before the run (every 10 ms, or every control
    /// period if longer, and at its end): it must stay in the workspace with
    /// cond J at most this.
    pub max_reference_cond: f64,
}

/// How the controller's command reaches the plant between sampling instants.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Hold {
    /// The torque computed at `t_k` is applied until `t_{k+1}`, as on a real
    /// digital controller.
    #[default]
    ZeroOrder,
    /// The controller is evaluated at every stage of the integrator with the
    /// true state: the continuous-time control law of the paper's analysis
    /// (eq. 26-29). Only for stateless controllers and ideal sensors; the log
    /// is still sampled at `control_rate`.
    Continuous,
}

impl Default for SimSettings {
    fn default() -> Self {
        SimSettings {
            duration: None,
            control_rate: 1000.0,
            integrator: IntegratorConfig::default(),
            torque_limit: [2.0; 3],
            initial_offset: [0.0; 3],
            sensors: SensorConfig::default(),
            settling_band: 1e-4,
            max_joint_rate: 1e3,
            hold: Hold::ZeroOrder,
            max_reference_cond: 100.0,
        }
    }
}

impl SimSettings {
    /// Checks every value, naming the key that is wrong.
    pub fn validate(&self) -> Result<()> {
        if let Some(d) = self.duration
            && !(d.is_finite() && d > 0.0)
        {
            return Err(Error::invalid(
                "sim.duration",
                d,
                "must be a positive number of seconds",
            ));
        }
        let r = self.control_rate;
        if !(r.is_finite() && r > 0.0) {
            return Err(Error::invalid(
                "sim.control_rate",
                r,
                "must be a positive number of hertz",
            ));
        }
        if let Some(d) = self.duration {
            control_periods(d, r)?;
        }
        self.integrator.validate()?;
        plant::check_steps_per_period(
            &self.integrator,
            1.0 / r,
            "one control period, 1 / sim.control_rate",
        )?;
        for v in self.torque_limit {
            if v.is_nan() || v <= 0.0 {
                return Err(Error::invalid(
                    "sim.torque_limit",
                    v,
                    "must be positive (inf for none)",
                ));
            }
        }
        for v in self.initial_offset {
            if !v.is_finite() {
                return Err(Error::invalid("sim.initial_offset", v, "must be finite"));
            }
        }
        self.sensors.validate()?;
        if !(self.settling_band.is_finite() && self.settling_band > 0.0) {
            return Err(Error::invalid(
                "sim.settling_band",
                self.settling_band,
                "must be a positive number of metres",
            ));
        }
        if !(self.max_reference_cond.is_finite() && self.max_reference_cond > 1.0) {
            return Err(Error::invalid(
                "sim.max_reference_cond",
                self.max_reference_cond,
                "must be a finite number above 1",
            ));
        }
        if self.max_joint_rate.is_nan() || self.max_joint_rate <= 0.0 {
            return Err(Error::invalid(
                "sim.max_joint_rate",
                self.max_joint_rate,
                "must be positive",
            ));
        }
        Ok(())
    }
}

/// One control step of the log, SI units. `q`, `qd`, `p` are the plant's true state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LogRow {
    pub t: f64,
    pub q_ref: Vector3<f64>,
    pub q: Vector3<f64>,
    pub qd_ref: Vector3<f64>,
    pub qd: Vector3<f64>,
    /// Torque applied from this row's `t` until the next row's (after the limit).
    pub tau: Vector3<f64>,
    /// The PD gains the controller used at this step, if it reports any.
    pub gains: Option<PdGains>,
    /// The parameter estimate the controller used at this step, if it adapts
    /// one (`theta_*` columns of `timeseries.csv`).
    pub estimate: Option<ParameterVector>,
    pub p_ref: Vector3<f64>,
    pub p: Vector3<f64>,
    /// `|p_ref - p|`, m.
    pub task_error: f64,
    /// What the sensors reported.
    pub q_measured: Vector3<f64>,
    pub qd_measured: Vector3<f64>,
    /// The command exceeded the torque limit on some joint.
    pub saturated: bool,
}

/// Why a run stopped early.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Failure {
    /// The state became non-finite or a joint rate exceeded `max_joint_rate`.
    Diverged,
    /// The plant reached a singular configuration.
    Singular,
    /// The plant or the reference left the workspace.
    LeftWorkspace,
    /// The controller could not compute a command.
    Controller,
}

/// How a run ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    Completed,
    Stopped {
        t: f64,
        failure: Failure,
        message: String,
    },
}

/// A finished (or stopped) run: the log up to its end and how it ended.
#[derive(Clone, Debug)]
pub struct SimResult {
    pub rows: Vec<LogRow>,
    pub outcome: Outcome,
    pub control_period: f64,
    pub integrator_steps: usize,
    pub integrator_rejected: usize,
    pub saturated_steps: usize,
}

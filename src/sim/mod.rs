//! Closed-loop simulation: the plant integrated accurately between sampling
//! instants, the controller sampled at its own rate with a zero-order hold,
//! actuator torque limits, sensors, and a log of every control step.

pub mod integrator;
pub mod metrics;
pub mod plant;
pub mod sensors;

pub use integrator::{Integrator, IntegratorConfig, State};
pub use metrics::Metrics;
pub use plant::{Disturbance, Friction, Plant};
pub use sensors::{SensorConfig, Sensors, VelocitySource};

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::control::{ControlInput, Controller};
use crate::dynamics::Dynamics;
use crate::error::{Error, Result};
use crate::kinematics::forward_kinematics;
use crate::trajectory::JointTrajectory;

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
        self.integrator.validate()?;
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
    pub kp: Vector3<f64>,
    pub kd: Vector3<f64>,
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

fn classify(e: &Error) -> Failure {
    match e {
        Error::Singular { .. } => Failure::Singular,
        Error::Unreachable { .. } | Error::Degenerate(_) => Failure::LeftWorkspace,
        _ => Failure::Diverged,
    }
}

/// Runs the closed loop: at each sampling instant `t_k = k / control_rate`
/// the sensors read the plant, the controller commands a torque, the limit
/// clips it, and the plant is integrated to `t_{k+1}` with that torque held.
///
/// Errors before the first step (bad settings, a reference that fails at
/// `t = 0`) are `Err`; a failure during the run stops it with the log kept.
/// `progress` is called with the completed fraction now and then.
pub fn simulate(
    plant: &Plant,
    controller: &mut dyn Controller,
    reference: &dyn JointTrajectory,
    settings: &SimSettings,
    progress: &mut dyn FnMut(f64),
) -> Result<SimResult> {
    settings.validate()?;
    let mech = plant.model.mechanism();
    let duration = settings.duration.unwrap_or(reference.duration());
    let dt = 1.0 / settings.control_rate;
    let steps = (duration / dt).round() as usize;
    if steps == 0 {
        return Err(Error::invalid(
            "sim.duration",
            duration,
            "is shorter than one control period",
        ));
    }
    let continuous = settings.hold == Hold::Continuous;
    if continuous && !controller.is_stateless() {
        return Err(Error::invalid(
            "sim.hold",
            "\"continuous\"",
            format!(
                "needs a stateless controller; {} keeps state between steps",
                controller.name()
            ),
        ));
    }
    if continuous && !settings.sensors.is_ideal() {
        return Err(Error::invalid(
            "sim.hold",
            "\"continuous\"",
            "needs ideal sensors (no noise, quantization or differencing)",
        ));
    }
    let mut integ = Integrator::new(settings.integrator)?;
    let mut sensors = Sensors::new(settings.sensors)?;
    controller.reset();
    let r0 = reference.joint_point(0.0)?;
    let mut x = State::zeros();
    x.fixed_rows_mut::<3>(0)
        .copy_from(&(r0.q + Vector3::from(settings.initial_offset)));
    x.fixed_rows_mut::<3>(3).copy_from(&r0.qd);
    let limit = Vector3::from(settings.torque_limit);
    let mut rows = Vec::with_capacity(steps + 1);
    let mut saturated_steps = 0;
    let mut outcome = Outcome::Completed;
    let report_every = (steps / 100).max(1);
    for k in 0..=steps {
        let t = k as f64 * dt;
        let q = x.fixed_rows::<3>(0).into_owned();
        let qd = x.fixed_rows::<3>(3).into_owned();
        let stop = |failure, message: String| Outcome::Stopped {
            t,
            failure,
            message,
        };
        let pose = match forward_kinematics(mech, &q) {
            Ok(p) => p,
            Err(e) => {
                outcome = stop(classify(&e), format!("the plant at t = {t:.4} s: {e}"));
                break;
            }
        };
        let (reference_point, p_ref) = match reference
            .joint_point(t)
            .and_then(|r| Ok((r, reference.task_position(t)?)))
        {
            Ok(v) => v,
            Err(e) => {
                outcome = stop(
                    Failure::LeftWorkspace,
                    format!("the reference at t = {t:.4} s: {e}"),
                );
                break;
            }
        };
        let (q_measured, qd_measured) = sensors.measure(&q, &qd, dt);
        let input = ControlInput {
            t,
            reference: reference_point,
            q: q_measured,
            qd: qd_measured,
        };
        let command = match controller.step(&input, dt) {
            Ok(c) if c.tau.iter().all(|v| v.is_finite()) => c,
            Ok(_) => {
                outcome = stop(
                    Failure::Controller,
                    format!("the controller commanded a non-finite torque at t = {t:.4} s"),
                );
                break;
            }
            Err(e) => {
                outcome = stop(
                    Failure::Controller,
                    format!("the controller at t = {t:.4} s: {e}"),
                );
                break;
            }
        };
        let tau = command.tau.zip_map(&limit, |u, l| u.clamp(-l, l));
        let saturated = tau != command.tau;
        saturated_steps += saturated as usize;
        rows.push(LogRow {
            t,
            q_ref: reference_point.q,
            q,
            qd_ref: reference_point.qd,
            qd,
            tau,
            kp: command.kp,
            kd: command.kd,
            p_ref,
            p: pose.position,
            task_error: (p_ref - pose.position).norm(),
            q_measured,
            qd_measured,
            saturated,
        });
        if k == steps {
            break;
        }
        let advanced = if continuous {
            let mut f = |s: f64, state: &State| {
                let input = ControlInput {
                    t: s,
                    reference: reference.joint_point(s)?,
                    q: state.fixed_rows::<3>(0).into_owned(),
                    qd: state.fixed_rows::<3>(3).into_owned(),
                };
                let u = controller
                    .step(&input, dt)?
                    .tau
                    .zip_map(&limit, |u, l| u.clamp(-l, l));
                plant.derivative(s, state, &u)
            };
            integ.advance(&mut f, t, t + dt, &mut x)
        } else {
            let mut f = |s: f64, state: &State| plant.derivative(s, state, &tau);
            integ.advance(&mut f, t, t + dt, &mut x)
        };
        if let Err(e) = advanced {
            outcome = stop(
                classify(&e),
                format!("the plant between t = {t:.4} s and {:.4} s: {e}", t + dt),
            );
            break;
        }
        if x.iter().any(|v| !v.is_finite()) || x.fixed_rows::<3>(3).amax() > settings.max_joint_rate
        {
            outcome = Outcome::Stopped {
                t: t + dt,
                failure: Failure::Diverged,
                message: format!(
                    "diverged at t = {:.4} s: joint rates {:?} rad/s exceed {} rad/s",
                    t + dt,
                    x.fixed_rows::<3>(3).as_slice(),
                    settings.max_joint_rate
                ),
            };
            break;
        }
        if k % report_every == 0 {
            progress(k as f64 / steps as f64);
        }
    }
    progress(1.0);
    Ok(SimResult {
        rows,
        outcome,
        control_period: dt,
        integrator_steps: integ.steps,
        integrator_rejected: integ.rejected,
        saturated_steps,
    })
}

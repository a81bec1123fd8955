//! The closed loop one control period at a time, in the manner of MuJoCo's
//! `mj_step`: the caller owns the loop, and [`simulate`] is the short loop
//! that runs it to the end and keeps the log.

use std::ops::{Deref, DerefMut};

use nalgebra::Vector3;

use super::integrator::{Integrator, State};
use super::plant::{Plant, split_state, state_from};
use super::sensors::Sensors;
use super::{Failure, Hold, LogRow, Outcome, SimResult, SimSettings, fmt_number};
use crate::control::{ControlInput, Controller, PdGains};
use crate::dynamics::Dynamics;
use crate::error::{Error, Result};
use crate::kinematics::forward_kinematics;
use crate::trajectory::JointTrajectory;

/// What one [`Simulation::step`] gives.
#[derive(Clone, Debug, PartialEq)]
// The row is returned by value: boxing it would allocate on every step.
#[allow(clippy::large_enum_variant)]
pub enum Step {
    /// The row logged at the sampling instant the step started from; the
    /// plant has been integrated to the next instant (unless this was the
    /// last row, or the integration failed: the next call says so).
    Row(LogRow),
    /// The run is over (completed or stopped); every later call says the same.
    Done(Outcome),
}

/// A closed-loop run in progress: the plant, the controller, the reference,
/// the settings, and the state of the loop (plant state, integrator,
/// sensors, counters). Each [`step`](Self::step) is one control period:
/// sense, command, clip, log, hold, integrate.
///
/// The parts are held through any pointer: borrowed (`&Plant`,
/// `&mut dyn Controller`, `&TaskSpace<..>`) as [`simulate`] does, or owned
/// (`Arc<Plant>`, `Box<dyn Controller>`, `Box<dyn JointTrajectory>`) for a
/// binding that keeps the run between calls.
///
/// ```
/// use spw::scenario::Scenario;
/// use spw::sim::{Simulation, Step};
///
/// let scenario = Scenario::from_toml_str("[sim]\nduration = 0.05\n", std::path::Path::new("."))?;
/// let mut setup = scenario.setup()?;
/// let mut sim = Simulation::new(
///     &setup.plant,
///     setup.controller.as_mut(),
///     setup.trajectory.as_ref(),
///     &setup.settings,
/// )?;
/// let mut worst = 0.0f64;
/// while let Step::Row(row) = sim.step() {
///     worst = worst.max(row.task_error);
/// }
/// assert_eq!(sim.outcome(), Some(&spw::sim::Outcome::Completed));
/// assert_eq!(sim.rows_logged(), 51);
/// assert!(worst < 3e-3, "task error {worst} m");
/// # Ok::<(), spw::Error>(())
/// ```
pub struct Simulation<P, C, R> {
    plant: P,
    controller: C,
    reference: R,
    settings: SimSettings,
    integrator: Integrator,
    sensors: Sensors,
    limit: Vector3<f64>,
    period: f64,
    /// Control periods of the run: rows `0..=periods`.
    periods: usize,
    /// Index of the next row.
    k: usize,
    x: State,
    tau: Option<Vector3<f64>>,
    gains: Option<PdGains>,
    saturated_steps: usize,
    outcome: Option<Outcome>,
}

impl<P, C, R, D> Simulation<P, C, R>
where
    P: Deref<Target = Plant<D>>,
    D: Dynamics,
    C: DerefMut,
    C::Target: Controller,
    R: Deref,
    R::Target: JointTrajectory,
{
    /// Starts a run: checks the settings and every size they imply before
    /// anything is allocated, resets the controller, and puts the plant at
    /// `q(0) = q_d(0) + initial_offset`, `qd(0) = qd_d(0)`.
    ///
    /// Errors (nothing has run): an invalid setting (naming its key); more
    /// than [`MAX_CONTROL_STEPS`] control steps or more integrator steps per
    /// period than the plant allows; a `sim.duration` longer than the
    /// reference; a continuous hold with a controller that keeps state or
    /// with non-ideal sensors; a reference that fails at `t = 0`.
    pub fn new(plant: P, mut controller: C, reference: R, settings: &SimSettings) -> Result<Self> {
        settings.validate()?;
        let reference_duration = reference.duration();
        let duration = settings.duration.unwrap_or(reference_duration);
        // Sizes first: nothing below allocates more than this allows.
        let periods = control_periods(duration, settings.control_rate)?;
        // The reference is defined (and checked before the run) up to its
        // end only: past it, a path would be extrapolated.
        if duration > reference_duration {
            return Err(Error::invalid(
                "sim.duration",
                format!("{} s", fmt_number(duration)),
                format!(
                    "is longer than the reference, which ends at {} s; lengthen the trajectory \
                     (`trajectory.duration`) or shorten `sim.duration` (without it a run lasts \
                     as long as its trajectory)",
                    fmt_number(reference_duration)
                ),
            ));
        }
        if periods == 0 {
            return Err(Error::invalid(
                "sim.duration",
                duration,
                "is shorter than one control period",
            ));
        }
        let period = 1.0 / settings.control_rate;
        if settings.hold == Hold::Continuous {
            if !controller.is_stateless() {
                return Err(Error::invalid(
                    "sim.hold",
                    "\"continuous\"",
                    format!(
                        "needs a stateless controller; {} keeps state between steps",
                        controller.name()
                    ),
                ));
            }
            if !settings.sensors.is_ideal() {
                return Err(Error::invalid(
                    "sim.hold",
                    "\"continuous\"",
                    "needs ideal sensors (no noise, quantization or differencing)",
                ));
            }
        }
        let integrator = Integrator::new(settings.integrator)?;
        let sensors = Sensors::new(settings.sensors)?;
        controller.reset();
        let r0 = reference.joint_point(0.0)?;
        let x = state_from(&(r0.q + Vector3::from(settings.initial_offset)), &r0.qd);
        Ok(Simulation {
            plant,
            controller,
            reference,
            settings: settings.clone(),
            integrator,
            sensors,
            limit: Vector3::from(settings.torque_limit),
            period,
            periods,
            k: 0,
            x,
            tau: None,
            gains: None,
            saturated_steps: 0,
            outcome: None,
        })
    }

    /// One control period from `t_k = k / control_rate`: the sensors read the
    /// plant, the controller commands a torque, the limit clips it, the row
    /// is logged, and the plant is integrated to `t_{k+1}` with the torque
    /// held (or, under [`Hold::Continuous`], with the law evaluated at every
    /// integrator stage). Returns the row, or how the run ended. Allocates
    /// nothing while the run goes on.
    pub fn step(&mut self) -> Step {
        if let Some(outcome) = &self.outcome {
            return Step::Done(outcome.clone());
        }
        match self.advance_one() {
            Ok(row) => Step::Row(row),
            Err(outcome) => {
                self.outcome = Some(outcome.clone());
                Step::Done(outcome)
            }
        }
    }

    /// The body of [`step`](Self::step): the row, or the outcome when the run
    /// stops before a row could be logged. A run that ends after its row
    /// (the last row, or a failed integration) records the outcome for the
    /// next call.
    #[inline]
    fn advance_one(&mut self) -> Result<LogRow, Outcome> {
        let k = self.k;
        let dt = self.period;
        let t = k as f64 * dt;
        let stop = |failure, message: String| Outcome::Stopped {
            t,
            failure,
            message,
        };
        let (q, qd) = split_state(&self.x);
        let plant: &Plant<D> = &self.plant;
        let reference: &R::Target = &self.reference;
        let pose = forward_kinematics(plant.model.mechanism(), &q)
            .map_err(|e| stop(classify(&e), format!("the plant at t = {t:.4} s: {e}")))?;
        let (reference_point, p_ref) = reference
            .joint_point(t)
            .and_then(|r| Ok((r, reference.task_position(t)?)))
            .map_err(|e| {
                stop(
                    Failure::LeftWorkspace,
                    format!("the reference at t = {t:.4} s: {e}"),
                )
            })?;
        let (q_measured, qd_measured) = self.sensors.measure(&q, &qd, dt);
        let input = ControlInput {
            t,
            reference: reference_point,
            q: q_measured,
            qd: qd_measured,
        };
        let command = match self.controller.step(&input, dt) {
            Ok(c) if c.tau.iter().all(|v| v.is_finite()) => c,
            Ok(_) => {
                return Err(stop(
                    Failure::Controller,
                    format!("the controller commanded a non-finite torque at t = {t:.4} s"),
                ));
            }
            Err(e) => {
                return Err(stop(
                    Failure::Controller,
                    format!("the controller at t = {t:.4} s: {e}"),
                ));
            }
        };
        let limit = self.limit;
        let tau = command.tau.zip_map(&limit, |u, l| u.clamp(-l, l));
        let saturated = tau != command.tau;
        self.saturated_steps += saturated as usize;
        self.tau = Some(tau);
        self.gains = command.gains;
        let row = LogRow {
            t,
            q_ref: reference_point.q,
            q,
            qd_ref: reference_point.qd,
            qd,
            tau,
            gains: command.gains,
            estimate: command.estimate,
            p_ref,
            p: pose.position,
            task_error: (p_ref - pose.position).norm(),
            q_measured,
            qd_measured,
            saturated,
        };
        self.k = k + 1;
        if k == self.periods {
            self.outcome = Some(Outcome::Completed);
            return Ok(row);
        }
        let t1 = t + dt;
        let max_rate = self.settings.max_joint_rate;
        // Set when an integrator stage meets a joint rate past the bound, so
        // that a diverging loop stops there rather than overflowing later.
        let mut runaway: Option<(f64, f64)> = None;
        let mut guard = |s: f64, state: &State| {
            let rate = state.fixed_rows::<3>(3).amax();
            if rate > max_rate || rate.is_nan() {
                runaway = Some((s, rate));
                return Err(Error::Numerical(
                    "joint rate past sim.max_joint_rate".into(),
                ));
            }
            Ok(())
        };
        let continuous = self.settings.hold == Hold::Continuous;
        let integrator = &mut self.integrator;
        let controller = &mut self.controller;
        let x = &mut self.x;
        let advanced = if continuous {
            plant.integrate(integrator, t, t1, x, |s, state| {
                guard(s, state)?;
                let (q, qd) = split_state(state);
                let input = ControlInput {
                    t: s,
                    reference: reference.joint_point(s)?,
                    q,
                    qd,
                };
                Ok(controller
                    .step(&input, dt)?
                    .tau
                    .zip_map(&limit, |u, l| u.clamp(-l, l)))
            })
        } else {
            plant.integrate(integrator, t, t1, x, |s, state| {
                guard(s, state)?;
                Ok(tau)
            })
        };
        if let Some((s, rate)) = runaway {
            self.outcome = Some(self.diverged(s, rate));
            return Ok(row);
        }
        if let Err(e) = advanced {
            self.outcome = Some(stop(
                classify(&e),
                format!("the plant between t = {t:.4} s and {t1:.4} s: {e}"),
            ));
            return Ok(row);
        }
        let rate = self.x.fixed_rows::<3>(3).amax();
        if self.x.iter().any(|v| !v.is_finite()) || rate > max_rate {
            self.outcome = Some(self.diverged(t1, rate));
        }
        Ok(row)
    }

    /// The outcome of a run whose joint rate passed `max_joint_rate` at `t`,
    /// with what the saturation says about the cause.
    #[cold]
    fn diverged(&self, t: f64, rate: f64) -> Outcome {
        let n = self.saturated_steps;
        let rows = self.k;
        let cause = if n > 0 {
            format!(
                "; the torque saturated on {n} of {rows} control steps: the gain is too high for \
                 the control rate (lower the controller's gains or raise sim.control_rate)"
            )
        } else {
            "; the torque never saturated".to_string()
        };
        Outcome::Stopped {
            t,
            failure: Failure::Diverged,
            message: format!(
                "diverged at t = {t:.4} s: a joint rate of {rate:.4e} rad/s passed \
                 sim.max_joint_rate = {} rad/s{cause}",
                self.settings.max_joint_rate
            ),
        }
    }

    /// Time of the plant's current state, s: the sampling instant the next
    /// [`step`](Self::step) starts from (or where the run stopped).
    pub fn time(&self) -> f64 {
        self.k as f64 * self.period
    }

    /// The plant's true state `[q, qd]` at [`time`](Self::time).
    pub fn state(&self) -> &State {
        &self.x
    }

    /// The torque applied over the last period (after the limit), N m;
    /// `None` before the first step.
    pub fn torque(&self) -> Option<Vector3<f64>> {
        self.tau
    }

    /// The PD gains the controller used at the last step, if it reports any.
    pub fn gains(&self) -> Option<PdGains> {
        self.gains
    }

    /// Whether the run is over (every later [`step`](Self::step) gives `Done`).
    pub fn is_done(&self) -> bool {
        self.outcome.is_some()
    }

    /// How the run ended, once it has.
    pub fn outcome(&self) -> Option<&Outcome> {
        self.outcome.as_ref()
    }

    /// The sampling period `1 / control_rate`, s.
    pub fn control_period(&self) -> f64 {
        self.period
    }

    /// Rows a complete run logs: `duration x control_rate + 1`.
    pub fn control_steps(&self) -> usize {
        self.periods + 1
    }

    /// Rows logged so far.
    pub fn rows_logged(&self) -> usize {
        self.k
    }

    /// Logged steps whose command hit the torque limit.
    pub fn saturated_steps(&self) -> usize {
        self.saturated_steps
    }

    /// The plant's integrator, with its work counters.
    pub fn integrator(&self) -> &Integrator {
        &self.integrator
    }

    pub fn plant(&self) -> &Plant<D> {
        &self.plant
    }

    pub fn controller(&self) -> &C::Target {
        &self.controller
    }

    pub fn reference(&self) -> &R::Target {
        &self.reference
    }

    pub fn settings(&self) -> &SimSettings {
        &self.settings
    }

    /// The result of the run from its log (`rows`, as collected from the
    /// steps), with the outcome (`Completed` if the run has not ended) and
    /// the counters.
    pub fn into_result(self, rows: Vec<LogRow>) -> SimResult {
        SimResult {
            rows,
            outcome: self.outcome.unwrap_or(Outcome::Completed),
            control_period: self.period,
            integrator_steps: self.integrator.steps,
            integrator_rejected: self.integrator.rejected,
            saturated_steps: self.saturated_steps,
        }
    }
}

/// Most control steps a run may have: `duration x control_rate` above this is
/// refused before anything is allocated. The log holds one [`LogRow`] (under
/// 400 bytes) per step and `timeseries.csv` about 600 bytes (about 850 with
/// an adaptive controller's estimate), so a run at the bound needs about
/// 0.4 GB for its log and 0.6 to 0.85 GB for its CSV.
pub const MAX_CONTROL_STEPS: f64 = 1e6;

/// The control periods of a run of `duration` seconds at `control_rate` Hz
/// (the run logs one more row than this), refused above
/// [`MAX_CONTROL_STEPS`] with the keys and the product.
pub fn control_periods(duration: f64, control_rate: f64) -> Result<usize> {
    // The same rounding as the sampling instants `t_k = k / control_rate`.
    let n = (duration / (1.0 / control_rate)).round();
    if n <= MAX_CONTROL_STEPS {
        return Ok(n as usize);
    }
    Err(Error::invalid(
        "sim.duration x sim.control_rate",
        format!(
            "{} s x {} Hz = {} control steps",
            fmt_number(duration),
            fmt_number(control_rate),
            fmt_number(n)
        ),
        format!(
            "at most {}: the log keeps one row per step; shorten the run or lower the control rate",
            fmt_number(MAX_CONTROL_STEPS)
        ),
    ))
}

fn classify(e: &Error) -> Failure {
    match e.root() {
        Error::Singular { .. } => Failure::Singular,
        Error::Unreachable { .. } | Error::Degenerate(_) => Failure::LeftWorkspace,
        _ => Failure::Diverged,
    }
}

/// Runs the closed loop to its end: [`Simulation::new`], then
/// [`Simulation::step`] until the run is done, keeping every row.
///
/// Errors before the first step (bad settings, a size past its bound, a
/// reference that fails at `t = 0`) are `Err`; a failure during the run
/// stops it with the log kept. `progress` is called with the completed
/// fraction now and then (about 100 times a run, and with 1 at the end).
///
/// ```
/// use spw::scenario::Scenario;
/// use spw::sim::{Outcome, simulate};
///
/// let scenario = Scenario::from_toml_str("[sim]\nduration = 0.05\n", std::path::Path::new("."))?;
/// let mut setup = scenario.setup()?;
/// let result = simulate(
///     &setup.plant,
///     setup.controller.as_mut(),
///     setup.trajectory.as_ref(),
///     &setup.settings,
///     &mut |_| {},
/// )?;
/// assert_eq!(result.outcome, Outcome::Completed);
/// assert_eq!(result.rows.len(), 51);
/// # Ok::<(), spw::Error>(())
/// ```
pub fn simulate<D: Dynamics>(
    plant: &Plant<D>,
    controller: &mut dyn Controller,
    reference: &dyn JointTrajectory,
    settings: &SimSettings,
    progress: &mut dyn FnMut(f64),
) -> Result<SimResult> {
    let mut sim = Simulation::new(plant, controller, reference, settings)?;
    let mut rows = Vec::with_capacity(sim.control_steps());
    let periods = sim.control_steps() - 1;
    let report_every = (periods / 100).max(1);
    while let Step::Row(row) = sim.step() {
        rows.push(row);
        let k = rows.len() - 1;
        if k % report_every == 0 && k < periods && !sim.is_done() {
            progress(k as f64 / periods as f64);
        }
    }
    progress(1.0);
    Ok(sim.into_result(rows))
}

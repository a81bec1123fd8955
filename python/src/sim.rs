//! `spw.Simulation`, the steppable closed loop, and `spw.Plant`, the
//! scenario's plant alone, stepped by a controller written in Python.

use std::sync::Mutex;
use std::time::Instant;

use nalgebra::Vector3;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use spw::control::Controller;
use spw::dynamics::{Dynamics, FullModel};
use spw::scenario::RunOutput;
use spw::sim::{Integrator, Plant, State, state_from};
use spw::sim::{LogRow, Metrics, Outcome, SimResult, Simulation, Step};
use spw::trajectory::JointTrajectory;

use crate::convert::{ArrayArg, rows, vec3};
use crate::errors::{input, to_py};
use crate::scenario::{PyRunResult, PyScenario, columns, row_dict, run_result};

/// A (3,) array argument as a vector, naming it in errors.
pub fn one_vec3(name: &str, a: &ArrayArg<'_>) -> PyResult<Vector3<f64>> {
    let r = rows(name, a, 3)?;
    if !r.single {
        return Err(input(format!(
            "`{name}` must have shape (3,), got ({}, 3)",
            r.n
        )));
    }
    Ok(vec3(&r, 0))
}

fn array3<'py>(py: Python<'py>, v: &[f64]) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
    crate::convert::vector(py, v)
}

/// The plant of a scenario (its `[mechanism]` with the `[plant]` changes, the
/// full rigid-body model, friction and disturbance) and the scenario's
/// integrator, for a controller written in Python: the paper's co-simulation,
/// with spw as the virtual prototype.
///
/// ```python
/// plant = spw.Plant(sc)
/// plant.reset(q0, qd0)          # rad, rad/s; time back to 0
/// q, qd = plant.advance(tau, dt)  # hold tau (N m) for dt (s)
/// ```
///
/// The torque is applied as given: the scenario's `sim.torque_limit` (see
/// `torque_limit`) is the controller's to respect, as in the closed loop.
#[pyclass(module = "spw", name = "Plant")]
pub struct PyPlant {
    plant: Plant,
    integrator: Integrator,
    config: spw::sim::IntegratorConfig,
    t: f64,
    x: State,
    torque_limit: [f64; 3],
}

#[pymethods]
impl PyPlant {
    #[new]
    fn new(sc: &Bound<'_, PyScenario>) -> PyResult<Self> {
        let sc = &sc.borrow().scenario;
        let plant = Plant::new(
            FullModel::new(sc.plant_mechanism().map_err(to_py)?),
            sc.plant.friction,
            sc.plant.disturbance,
        )
        .map_err(to_py)?;
        let config = sc.sim.integrator;
        Ok(PyPlant {
            plant,
            integrator: Integrator::new(config).map_err(to_py)?,
            config,
            t: 0.0,
            x: State::zeros(),
            torque_limit: sc.sim.torque_limit,
        })
    }

    /// Puts the plant at joint angles `q0` (rad) and rates `qd0` (rad/s) at
    /// time `t0` (s, default 0), with a fresh integrator.
    #[pyo3(signature = (q0, qd0 = None, t0 = 0.0))]
    fn reset(&mut self, q0: ArrayArg<'_>, qd0: Option<ArrayArg<'_>>, t0: f64) -> PyResult<()> {
        let q = one_vec3("q0", &q0)?;
        let qd = match qd0 {
            Some(a) => one_vec3("qd0", &a)?,
            None => Vector3::zeros(),
        };
        spw::error::ensure_finite("q0", q.as_slice()).map_err(to_py)?;
        spw::error::ensure_finite("qd0", qd.as_slice()).map_err(to_py)?;
        if !t0.is_finite() {
            return Err(input(format!("`t0` must be finite, got {t0}")));
        }
        // The kinematics must accept the state (a clear error now, not at the first advance).
        spw::kinematics::KinematicsData::compute(self.plant.model.mechanism(), &q, &qd)
            .map_err(to_py)?;
        self.integrator = Integrator::new(self.config).map_err(to_py)?;
        self.t = t0;
        self.x = state_from(&q, &qd);
        Ok(())
    }

    /// Holds the torque `tau` (N m, shape (3,)) for `dt` seconds and
    /// integrates with the scenario's integrator; returns `(q, qd)` at the
    /// new time `t + dt` (rad, rad/s). On error the plant keeps its state.
    ///
    /// `t` (s) restarts the clock before the step (default: the plant's
    /// time). A controller that samples at `t_k = k dt` passes `t=k*dt`, as
    /// the closed loop does, so that rounding in a sum of `dt` cannot shift
    /// the integrator's steps by an ulp.
    #[pyo3(signature = (tau, dt, *, t = None))]
    fn advance<'py>(
        &mut self,
        py: Python<'py>,
        tau: ArrayArg<'py>,
        dt: f64,
        t: Option<f64>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let t0 = t.unwrap_or(self.t);
        if !t0.is_finite() {
            return Err(input(format!("`t` must be finite, got {t0}")));
        }
        let tau = one_vec3("tau", &tau)?;
        let x = self
            .plant
            .advance(&mut self.integrator, t0, &self.x, &tau, dt)
            .map_err(to_py)?;
        self.x = x;
        self.t = t0 + dt;
        Ok((
            array3(py, &x.as_slice()[..3])?.into_any(),
            array3(py, &x.as_slice()[3..])?.into_any(),
        ))
    }

    /// Joint angles, rad.
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
        array3(py, &self.x.as_slice()[..3])
    }

    /// Joint rates, rad/s.
    #[getter]
    fn qd<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
        array3(py, &self.x.as_slice()[3..])
    }

    /// Time, s.
    #[getter]
    fn t(&self) -> f64 {
        self.t
    }

    /// The scenario's actuator torque limit per joint, N m (`sim.torque_limit`).
    #[getter]
    fn torque_limit<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
        array3(py, &self.torque_limit)
    }

    /// Integrator steps taken since the last reset.
    #[getter]
    fn integrator_steps(&self) -> usize {
        self.integrator.steps
    }
}

/// A closed loop in progress, owning its parts (the binding keeps it between calls).
type Loop = Simulation<Box<Plant>, Box<dyn Controller>, Box<dyn JointTrajectory>>;

struct Running {
    sim: Loop,
    rows: Vec<LogRow>,
    /// Wall-clock time spent stepping, s.
    elapsed: f64,
}

/// The steppable closed loop of a scenario, in the manner of MuJoCo's
/// `mj_step`: the caller owns the loop.
///
/// ```python
/// sim = spw.Simulation(sc)
/// while not sim.done:
///     row = sim.step()      # dict of the timeseries columns at this control step
/// res = sim.result()        # the same RunResult as sc.run()
/// ```
///
/// Each `step()` is one control period: the sensors read the plant, the
/// controller commands a torque, the limit clips it, the row is logged and
/// the plant is integrated to the next sampling instant. A failure during
/// the run ends it (`done`, with `outcome` saying why), as in `Scenario.run()`.
#[pyclass(module = "spw", name = "Simulation")]
pub struct PySimulation {
    running: Mutex<Running>,
    name: String,
    controller: String,
    settling_band: f64,
    columns: Vec<String>,
}

impl PySimulation {
    fn lock(&self) -> PyResult<std::sync::MutexGuard<'_, Running>> {
        self.running
            .lock()
            .map_err(|_| input("the simulation was poisoned by an earlier panic"))
    }
}

fn outcome_dict<'py>(py: Python<'py>, outcome: &Outcome) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    match outcome {
        Outcome::Completed => d.set_item("status", "completed")?,
        Outcome::Stopped {
            t,
            failure,
            message,
        } => {
            d.set_item("status", "stopped")?;
            d.set_item("t", *t)?;
            let kind = serde_json::to_value(failure).map_err(|e| input(e.to_string()))?;
            d.set_item("kind", kind.as_str().unwrap_or("unknown"))?;
            d.set_item("message", message)?;
        }
    }
    Ok(d)
}

#[pymethods]
impl PySimulation {
    /// Starts the scenario's run: builds the plant, estimate, reference and
    /// controller, checks the reference, and puts the plant at
    /// `q(0) = q_d(0) + initial_offset`. Bad settings raise here.
    #[new]
    fn new(sc: &Bound<'_, PyScenario>) -> PyResult<Self> {
        let sc = &sc.borrow().scenario;
        let setup = sc.setup().map_err(to_py)?;
        let controller = setup.controller.name().to_string();
        let sim = Simulation::new(
            Box::new(setup.plant),
            setup.controller,
            setup.trajectory,
            &setup.settings,
        )
        .map_err(to_py)?;
        let rows = Vec::with_capacity(sim.control_steps());
        Ok(PySimulation {
            running: Mutex::new(Running {
                sim,
                rows,
                elapsed: 0.0,
            }),
            name: sc.name.clone(),
            controller,
            settling_band: sc.sim.settling_band,
            columns: columns(),
        })
    }

    /// True once the run is over (completed or stopped).
    #[getter]
    fn done(&self) -> PyResult<bool> {
        Ok(self.lock()?.sim.is_done())
    }

    /// One control period; returns the row logged at its start (a dict of
    /// the timeseries columns, SI), or None when the run was already over.
    fn step<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let mut r = self.lock()?;
        let start = Instant::now();
        let step = r.sim.step();
        r.elapsed += start.elapsed().as_secs_f64();
        match step {
            Step::Row(row) => {
                r.rows.push(row);
                Ok(Some(row_dict(py, &self.columns, &row)?))
            }
            Step::Done(_) => Ok(None),
        }
    }

    /// Steps to the end of the run without the GIL; returns `result()`.
    fn run(&self, py: Python<'_>) -> PyResult<PyRunResult> {
        {
            let mut guard = self.lock()?;
            let r = &mut *guard;
            py.detach(|| {
                let start = Instant::now();
                while let Step::Row(row) = r.sim.step() {
                    r.rows.push(row);
                }
                r.elapsed += start.elapsed().as_secs_f64();
            });
        }
        self.result(py)
    }

    /// The run so far as a `RunResult` (the rows logged, the metrics, how it
    /// ended; an unfinished run is reported as stopped nowhere yet: check `done`).
    fn result(&self, py: Python<'_>) -> PyResult<PyRunResult> {
        let r = self.lock()?;
        let sim = &r.sim;
        let result = SimResult {
            rows: r.rows.clone(),
            outcome: sim.outcome().cloned().unwrap_or(Outcome::Completed),
            control_period: sim.control_period(),
            integrator_steps: sim.integrator().steps,
            integrator_rejected: sim.integrator().rejected,
            saturated_steps: sim.saturated_steps(),
        };
        let metrics = Metrics::from_result(&result, self.settling_band, r.elapsed);
        let out = RunOutput {
            result,
            metrics,
            controller: self.controller.clone(),
            gain_units: ("", ""),
        };
        run_result(py, &self.name, &out)
    }

    /// Time of the plant's current state, s (the instant the next step starts from).
    #[getter]
    fn t(&self) -> PyResult<f64> {
        Ok(self.lock()?.sim.time())
    }

    /// The plant's true joint angles, rad.
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
        array3(py, &self.lock()?.sim.state().as_slice()[..3])
    }

    /// The plant's true joint rates, rad/s.
    #[getter]
    fn qd<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, numpy::PyArray1<f64>>> {
        array3(py, &self.lock()?.sim.state().as_slice()[3..])
    }

    /// The torque applied over the last period (after the limit), N m; None before the first step.
    #[getter]
    fn tau<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, numpy::PyArray1<f64>>>> {
        self.lock()?
            .sim
            .torque()
            .map(|t| array3(py, t.as_slice()))
            .transpose()
    }

    /// `(kp, kd)` the controller used at the last step, or None (before the
    /// first step, or a controller without PD gains).
    #[getter]
    #[allow(clippy::type_complexity)]
    fn gains<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<
        Option<(
            Bound<'py, numpy::PyArray1<f64>>,
            Bound<'py, numpy::PyArray1<f64>>,
        )>,
    > {
        self.lock()?
            .sim
            .gains()
            .map(|g| Ok((array3(py, g.kp.as_slice())?, array3(py, g.kd.as_slice())?)))
            .transpose()
    }

    /// None while the run goes on; then a dict with `status` ("completed" or
    /// "stopped") and, for a stopped run, `t` (s), `kind` and `message`.
    #[getter]
    fn outcome<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        match self.lock()?.sim.outcome() {
            None => Ok(None),
            Some(o) => Ok(Some(outcome_dict(py, o)?)),
        }
    }

    /// Rows a complete run logs (duration x control rate + 1).
    #[getter]
    fn control_steps(&self) -> PyResult<usize> {
        Ok(self.lock()?.sim.control_steps())
    }

    /// Rows logged so far.
    #[getter]
    fn rows_logged(&self) -> PyResult<usize> {
        Ok(self.lock()?.sim.rows_logged())
    }

    /// The sampling period, s.
    #[getter]
    fn control_period(&self) -> PyResult<f64> {
        Ok(self.lock()?.sim.control_period())
    }
}

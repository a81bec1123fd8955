//! `spw.Plant`: the scenario's plant alone, stepped by a controller written in Python.

use nalgebra::Vector3;
use pyo3::prelude::*;
use spw::dynamics::{Dynamics, FullModel};
use spw::sim::{Integrator, Plant, State};

use crate::convert::{ArrayArg, rows, vec3};
use crate::errors::{input, to_py};
use crate::scenario::PyScenario;

/// A (3,) array argument as a vector, naming it in errors.
pub fn one_vec3(name: &str, a: &ArrayArg<'_>) -> PyResult<Vector3<f64>> {
    let r = rows(name, a, 3)?;
    if !r.single {
        return Err(input(format!(
            "`{name}` must have shape (3,), got ({}, 3)",
            r.view.nrows()
        )));
    }
    Ok(vec3(&r, 0))
}

fn array3<'py>(py: Python<'py>, v: &[f64]) -> Bound<'py, numpy::PyArray1<f64>> {
    numpy::PyArray1::from_slice(py, v)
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
        self.x.fixed_rows_mut::<3>(0).copy_from(&q);
        self.x.fixed_rows_mut::<3>(3).copy_from(&qd);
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
        spw::error::ensure_finite("tau", tau.as_slice()).map_err(to_py)?;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(input(format!(
                "`dt` must be a positive, finite number of seconds, got {dt}"
            )));
        }
        let mut x = self.x;
        let plant = &self.plant;
        let mut f = |s: f64, state: &State| plant.derivative(s, state, &tau);
        self.integrator
            .advance(&mut f, t0, t0 + dt, &mut x)
            .map_err(to_py)?;
        if x.iter().any(|v| !v.is_finite()) {
            return Err(crate::errors::NumericalError::new_err(format!(
                "the plant state became non-finite between t = {t0} s and {} s",
                t0 + dt
            )));
        }
        self.x = x;
        self.t = t0 + dt;
        Ok((
            array3(py, &x.as_slice()[..3]).into_any(),
            array3(py, &x.as_slice()[3..]).into_any(),
        ))
    }

    /// Joint angles, rad.
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        array3(py, &self.x.as_slice()[..3])
    }

    /// Joint rates, rad/s.
    #[getter]
    fn qd<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        array3(py, &self.x.as_slice()[3..])
    }

    /// Time, s.
    #[getter]
    fn t(&self) -> f64 {
        self.t
    }

    /// The scenario's actuator torque limit per joint, N m (`sim.torque_limit`).
    #[getter]
    fn torque_limit<'py>(&self, py: Python<'py>) -> Bound<'py, numpy::PyArray1<f64>> {
        array3(py, &self.torque_limit)
    }

    /// Integrator steps taken since the last reset.
    #[getter]
    fn integrator_steps(&self) -> usize {
        self.integrator.steps
    }
}

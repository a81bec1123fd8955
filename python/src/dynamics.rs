//! `spw.FullModel` and `spw.LumpedModel`: `tau = M(q) qdd + c(q, qd) + g(q)` (eq. 7).

use std::sync::Arc;

use nalgebra::{Matrix3, Vector3};
use pyo3::prelude::*;
use spw::Payload;
use spw::dynamics::{Dynamics, FullModel, LumpedModel, LumpedVariant};

use crate::convert::{ArrayArg, agree, rows, run_rows, run_rows_into, to_array, vec3};
use crate::errors::{input, to_py};
use crate::mechanism::{PyMechanism, write_matrix};

/// A dynamics model of the wrist (the base of `FullModel` and `LumpedModel`).
///
/// Every method takes one state, arrays of shape (3,), or a batch of shape
/// (N, 3) (all arguments alike) and returns the same leading shape. Units:
/// `q` rad, `qd` rad/s, `qdd` rad/s^2, `tau` N m, `M` kg m^2, energies J.
#[pyclass(frozen, subclass, module = "spw", name = "Model")]
pub struct PyModel {
    pub model: Arc<dyn Dynamics>,
    mechanism: Py<PyMechanism>,
}

#[pymethods]
impl PyModel {
    /// The mechanism the model describes (with the payload, for a full model given one).
    #[getter]
    fn mechanism(&self, py: Python<'_>) -> Py<PyMechanism> {
        self.mechanism.clone_ref(py)
    }

    /// The cost of a call without its work, for python/bench.py: the same
    /// three arguments as `forward_dynamics`, taken as they come and not
    /// looked at; returns None. What any PyO3 method call costs on this
    /// machine (argument tuple, method lookup, `self` check).
    fn _noop(&self, _q: &Bound<'_, PyAny>, _qd: &Bound<'_, PyAny>, _tau: &Bound<'_, PyAny>) {}

    /// `_noop` plus the conversions of `forward_dynamics`: the three
    /// arguments read as (3,) states and a new (3,) array of zeros returned.
    /// `forward_dynamics` minus this is the physics.
    fn _noop_arrays<'py>(
        &self,
        py: Python<'py>,
        q: ArrayArg<'py>,
        qd: ArrayArg<'py>,
        tau: ArrayArg<'py>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (q, qd, tau) = (
            rows("q", &q, 3)?,
            rows("qd", &qd, 3)?,
            rows("tau", &tau, 3)?,
        );
        let (single, n) = agree(&[("q", &q), ("qd", &qd), ("tau", &tau)])?;
        run_rows(py, n, single, &[3], |_, _| Ok(()))
    }

    /// `M(q)`, the joint-space mass matrix, kg m^2: (3, 3), or (N, 3, 3) for `q` (N, 3).
    fn mass_matrix<'py>(&self, py: Python<'py>, q: ArrayArg<'py>) -> PyResult<Bound<'py, PyAny>> {
        let q = rows("q", &q, 3)?;
        let m = self.model.as_ref();
        run_rows(py, q.n, q.single, &[3, 3], |i, o| {
            write_matrix(&m.mass_matrix(&vec3(&q, i))?, o);
            Ok(())
        })
    }

    /// `c(q, qd) = C(q, qd) qd`, the velocity-product (Coriolis and centripetal) torques, N m.
    fn velocity_product<'py>(
        &self,
        py: Python<'py>,
        q: ArrayArg<'py>,
        qd: ArrayArg<'py>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (q, qd) = (rows("q", &q, 3)?, rows("qd", &qd, 3)?);
        let (single, n) = agree(&[("q", &q), ("qd", &qd)])?;
        let m = self.model.as_ref();
        run_rows(py, n, single, &[3], |i, o| {
            let (_, t) = m.evaluate(&vec3(&q, i), &vec3(&qd, i))?;
            o.copy_from_slice(t.velocity_product.as_slice());
            Ok(())
        })
    }

    /// `g(q)`, the gravity torques (the gradient of the potential energy), N m.
    fn gravity<'py>(&self, py: Python<'py>, q: ArrayArg<'py>) -> PyResult<Bound<'py, PyAny>> {
        let q = rows("q", &q, 3)?;
        let m = self.model.as_ref();
        run_rows(py, q.n, q.single, &[3], |i, o| {
            let (_, t) = m.evaluate(&vec3(&q, i), &Vector3::zeros())?;
            o.copy_from_slice(t.gravity.as_slice());
            Ok(())
        })
    }

    /// `tau = M(q) qdd + c(q, qd) + g(q)` (eq. 7), N m.
    fn inverse_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: ArrayArg<'py>,
        qd: ArrayArg<'py>,
        qdd: ArrayArg<'py>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (q, qd, qdd) = (
            rows("q", &q, 3)?,
            rows("qd", &qd, 3)?,
            rows("qdd", &qdd, 3)?,
        );
        let (single, n) = agree(&[("q", &q), ("qd", &qd), ("qdd", &qdd)])?;
        let m = self.model.as_ref();
        run_rows(py, n, single, &[3], |i, o| {
            let tau = m.inverse_dynamics(&vec3(&q, i), &vec3(&qd, i), &vec3(&qdd, i))?;
            o.copy_from_slice(tau.as_slice());
            Ok(())
        })
    }

    /// `qdd = M(q)^-1 (tau - c(q, qd) - g(q))`, rad/s^2, by Cholesky factorisation of `M`.
    fn forward_dynamics<'py>(
        &self,
        py: Python<'py>,
        q: ArrayArg<'py>,
        qd: ArrayArg<'py>,
        tau: ArrayArg<'py>,
    ) -> PyResult<Bound<'py, PyAny>> {
        let (q, qd, tau) = (
            rows("q", &q, 3)?,
            rows("qd", &qd, 3)?,
            rows("tau", &tau, 3)?,
        );
        let (single, n) = agree(&[("q", &q), ("qd", &qd), ("tau", &tau)])?;
        let m = self.model.as_ref();
        run_rows(py, n, single, &[3], |i, o| {
            let qdd = m.forward_dynamics(&vec3(&q, i), &vec3(&qd, i), &vec3(&tau, i))?;
            o.copy_from_slice(qdd.as_slice());
            Ok(())
        })
    }

    /// `(kinetic, potential)`, J: the kinetic energy `qd^T M qd / 2` and the
    /// potential energy (zero with every centre of mass at z = 0). Floats for
    /// one state, two arrays of shape (N,) for a batch.
    fn energy<'py>(
        &self,
        py: Python<'py>,
        q: ArrayArg<'py>,
        qd: ArrayArg<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let (q, qd) = (rows("q", &q, 3)?, rows("qd", &qd, 3)?);
        let (single, n) = agree(&[("q", &q), ("qd", &qd)])?;
        let m = self.model.as_ref();
        let f = |i: usize, o: &mut [f64]| -> spw::Result<()> {
            let e = m.energy(&vec3(&q, i), &vec3(&qd, i))?;
            o[0] = e.kinetic;
            o[1] = e.potential;
            Ok(())
        };
        if single {
            let mut out = [0.0; 2];
            run_rows_into(py, 1, 2, true, &mut out, f)?;
            return Ok((
                out[0].into_pyobject(py)?.into_any(),
                out[1].into_pyobject(py)?.into_any(),
            ));
        }
        let mut out = vec![0.0; 2 * n];
        run_rows_into(py, n, 2, false, &mut out, f)?;
        let kinetic = out.iter().step_by(2).copied().collect();
        let potential = out.iter().skip(1).step_by(2).copied().collect();
        Ok((
            to_array(py, kinetic, false, n, &[])?,
            to_array(py, potential, false, n, &[])?,
        ))
    }
}

/// The full rigid-body model, the virtual prototype that stands in for ADAMS:
/// three rotors, three master links, three driven links, the platform and an
/// optional payload, on the exact kinematics (docs/model.md section 4).
///
/// `payload_mass` (kg), `payload_offset` (m, platform frame, 3 numbers) and
/// `payload_inertia` (kg m^2 about its centre, platform axes, 3x3) replace the
/// mechanism's payload keys that they name; the others keep the mechanism's
/// values (zero without a payload).
#[pyclass(frozen, extends = PyModel, module = "spw", name = "FullModel")]
pub struct PyFullModel;

#[pymethods]
impl PyFullModel {
    #[new]
    #[pyo3(signature = (mech = None, *, payload_mass = None, payload_offset = None, payload_inertia = None))]
    fn new(
        py: Python<'_>,
        mech: Option<&Bound<'_, PyMechanism>>,
        payload_mass: Option<f64>,
        payload_offset: Option<[f64; 3]>,
        payload_inertia: Option<[[f64; 3]; 3]>,
    ) -> PyResult<PyClassInitializer<Self>> {
        let base = match mech {
            Some(m) => m.get().mech.clone(),
            None => spw::Mechanism::new(spw::MechanismParams::default()).map_err(to_py)?,
        };
        let mechanism =
            if payload_mass.is_some() || payload_offset.is_some() || payload_inertia.is_some() {
                let old = base.payload().cloned().unwrap_or(Payload {
                    mass: 0.0,
                    offset: Vector3::zeros(),
                    inertia: Matrix3::zeros(),
                });
                let payload = Payload {
                    mass: payload_mass.unwrap_or(old.mass),
                    offset: payload_offset.map(Vector3::from).unwrap_or(old.offset),
                    inertia: payload_inertia
                        .map(|r| Matrix3::from_fn(|i, j| r[i][j]))
                        .unwrap_or(old.inertia),
                };
                base.with_payload(Some(payload)).map_err(to_py)?
            } else {
                base
            };
        let model: Arc<dyn Dynamics> = Arc::new(FullModel::new(mechanism.clone()));
        Ok(PyClassInitializer::from(PyModel {
            model,
            mechanism: Py::new(py, PyMechanism { mech: mechanism })?,
        })
        .add_subclass(PyFullModel))
    }

    fn __repr__(&self) -> &'static str {
        "spw.FullModel(...)"
    }
}

/// The paper's lumped estimate (eq. 1-14, corrected; docs/model.md section 5):
/// half of each driven link's mass at the tip of its master link, half at the
/// platform joint. What a controller believes.
///
/// `variant="paper"` takes eq. 14's velocity products as the paper has them;
/// `"consistent"` adds the platform's rotational terms (energy-consistent).
/// The lumped model has no payload: a mechanism with one is an error.
#[pyclass(frozen, extends = PyModel, module = "spw", name = "LumpedModel")]
pub struct PyLumpedModel {
    variant: &'static str,
}

#[pymethods]
impl PyLumpedModel {
    #[new]
    #[pyo3(signature = (mech = None, *, variant = "paper"))]
    fn new(
        py: Python<'_>,
        mech: Option<&Bound<'_, PyMechanism>>,
        variant: &str,
    ) -> PyResult<PyClassInitializer<Self>> {
        let (v, name) = match variant {
            "paper" => (LumpedVariant::Paper, "paper"),
            "consistent" => (LumpedVariant::Consistent, "consistent"),
            other => {
                return Err(input(format!(
                    "`variant` must be \"paper\" or \"consistent\", got {other:?}"
                )));
            }
        };
        let mechanism = match mech {
            Some(m) => m.get().mech.clone(),
            None => spw::Mechanism::new(spw::MechanismParams::default()).map_err(to_py)?,
        };
        let model: Arc<dyn Dynamics> =
            Arc::new(LumpedModel::with_variant(mechanism.clone(), v).map_err(to_py)?);
        Ok(PyClassInitializer::from(PyModel {
            model,
            mechanism: Py::new(py, PyMechanism { mech: mechanism })?,
        })
        .add_subclass(PyLumpedModel { variant: name }))
    }

    /// `"paper"` or `"consistent"`.
    #[getter]
    fn variant(&self) -> &'static str {
        self.variant
    }

    fn __repr__(&self) -> String {
        format!("spw.LumpedModel(..., variant={:?})", self.variant)
    }
}

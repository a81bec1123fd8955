//! `spw.Mechanism` and the kinematics: inverse and forward position, the Jacobian.

use nalgebra::Vector3;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use spw::kinematics::{
    KinematicsData, KneeMode, WorkingMode, forward_kinematics, inverse_kinematics,
};
use spw::{Mechanism, MechanismConfig};

use crate::convert::{ArrayArg, from_toml, rows, run_rows, run_rows_into, to_array, to_toml, vec3};
use crate::errors::{input, to_py};

/// The wrist's parameters, validated (SI units throughout).
///
/// Keyword arguments are the keys of a scenario's `[mechanism]` table; every
/// one is optional and defaults to the paper's prototype:
/// `base_radius`, `platform_radius` (m, 0.02), `master_length`,
/// `driven_length` (m, 0.1), `master_mass` (kg, 0.02), `driven_mass`
/// (kg, 0.015), `platform_mass` (kg, 0.05), `motor_inertia` (kg m^2, 1e-4),
/// `gravity` (m/s^2, 9.81), `master_link_inertia`, `driven_link_inertia`
/// (kg m^2 about the link centres; default uniform rods m L^2 / 12), and the
/// payload `payload_mass` (kg), `payload_offset` (m, platform frame),
/// `payload_inertia` (kg m^2 about its centre, platform axes).
///
/// Immutable: make a new one to change a parameter.
#[pyclass(frozen, module = "spw", name = "Mechanism")]
pub struct PyMechanism {
    pub mech: Mechanism,
}

impl PyMechanism {
    pub fn from_config(config: &MechanismConfig) -> PyResult<Self> {
        Ok(PyMechanism {
            mech: config.build().map_err(to_py)?,
        })
    }
}

/// A `[mechanism]`-style table from keyword arguments.
pub fn config_from_kwargs(kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<MechanismConfig> {
    let Some(kwargs) = kwargs else {
        return Ok(MechanismConfig::default());
    };
    let table = to_toml(kwargs.as_any(), "mechanism")?;
    table
        .try_into()
        .map_err(|e: toml::de::Error| input(format!("Mechanism: {}", e.message())))
}

#[pymethods]
impl PyMechanism {
    #[new]
    #[pyo3(signature = (**kwargs))]
    fn new(kwargs: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        PyMechanism::from_config(&config_from_kwargs(kwargs)?)
    }

    /// Every parameter, SI, as a dict of the `[mechanism]` keys (the link
    /// inertias resolved to their values; the payload keys only with a payload).
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let config = MechanismConfig::from_params(self.mech.params());
        let value = toml::Value::try_from(&config)
            .map_err(|e| input(format!("cannot describe the mechanism: {e}")))?;
        from_toml(py, &value)
    }

    fn __repr__(&self) -> String {
        let p = self.mech.params();
        format!(
            "spw.Mechanism(base_radius={:?}, platform_radius={:?}, master_length={:?}, driven_length={:?}, \
             platform_mass={:?}{})",
            p.base_radius,
            p.platform_radius,
            p.master_length,
            p.driven_length,
            p.platform_mass,
            if p.payload.is_some() {
                ", with payload"
            } else {
                ""
            }
        )
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other
            .cast::<PyMechanism>()
            .is_ok_and(|o| o.get().mech == self.mech)
    }
}

/// The working mode from `"out"`, `"in"` or three of them (one per leg).
fn working_mode(knee: &Bound<'_, PyAny>) -> PyResult<WorkingMode> {
    let one = |v: &Bound<'_, PyAny>| -> PyResult<KneeMode> {
        match v.extract::<String>().as_deref() {
            Ok("out") => Ok(KneeMode::Out),
            Ok("in") => Ok(KneeMode::In),
            _ => Err(input(format!(
                "`knee` must be \"out\" or \"in\" (or three of them, one per leg), got {}",
                v.repr()?
            ))),
        }
    };
    if knee.is_instance_of::<PyString>() {
        return Ok([one(knee)?; 3]);
    }
    let legs: Vec<Bound<'_, PyAny>> = knee
        .try_iter()
        .and_then(|it| it.collect())
        .map_err(|_| input("`knee` must be \"out\" or \"in\" (or three of them, one per leg)"))?;
    if legs.len() != 3 {
        return Err(input(format!(
            "`knee` must name one mode per leg (3), got {}",
            legs.len()
        )));
    }
    Ok([one(&legs[0])?, one(&legs[1])?, one(&legs[2])?])
}

/// Inverse kinematics: the joint angles `q` (rad, in (-pi, pi]) that put the
/// platform centre at `p` (m).
///
/// `p` has shape (3,) or (N, 3); `q` has the same shape. `knee` is the
/// working mode, `"out"` (the prototype's) or `"in"`, or one per leg.
/// An unreachable point raises `spw.UnreachableError` naming the leg and by
/// how far it is out of reach.
#[pyfunction]
#[pyo3(signature = (mech, p, knee = None))]
#[pyo3(name = "inverse_kinematics")]
pub fn inverse_kinematics_py<'py>(
    py: Python<'py>,
    mech: &Bound<'py, PyMechanism>,
    p: ArrayArg<'py>,
    knee: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let mode = match knee {
        None => [KneeMode::Out; 3],
        Some(k) => working_mode(k)?,
    };
    let mech = &mech.get().mech;
    let p = rows("p", &p, 3)?;
    run_rows(py, p.n, p.single, &[3], |i, o| {
        let q = inverse_kinematics(mech, &vec3(&p, i), mode)?;
        o.copy_from_slice(q.as_slice());
        Ok(())
    })
}

/// Forward kinematics: the platform centre `p` (m) at joint angles `q` (rad).
///
/// `q` has shape (3,) or (N, 3); `p` has the same shape. Use
/// `forward_kinematics_pose` for the platform's rotation too.
#[pyfunction]
#[pyo3(name = "forward_kinematics")]
pub fn forward_kinematics_py<'py>(
    py: Python<'py>,
    mech: &Bound<'py, PyMechanism>,
    q: ArrayArg<'py>,
) -> PyResult<Bound<'py, PyAny>> {
    let mech = &mech.get().mech;
    let q = rows("q", &q, 3)?;
    run_rows(py, q.n, q.single, &[3], |i, o| {
        let pose = forward_kinematics(mech, &vec3(&q, i))?;
        o.copy_from_slice(pose.position.as_slice());
        Ok(())
    })
}

/// Forward kinematics with the rotation: `(p, R)`, the platform centre (m)
/// and the rotation matrix from the platform frame to the base frame, of
/// shapes (3,), (3, 3) or, for `q` of shape (N, 3), (N, 3) and (N, 3, 3).
#[pyfunction]
pub fn forward_kinematics_pose<'py>(
    py: Python<'py>,
    mech: &Bound<'py, PyMechanism>,
    q: ArrayArg<'py>,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let mech = &mech.get().mech;
    let q = rows("q", &q, 3)?;
    let n = q.n;
    let mut out = vec![0.0; 12 * n];
    run_rows_into(py, n, 12, q.single, &mut out, |i, o| {
        let pose = forward_kinematics(mech, &vec3(&q, i))?;
        o[..3].copy_from_slice(pose.position.as_slice());
        for r in 0..3 {
            for c in 0..3 {
                o[3 + 3 * r + c] = pose.rotation[(r, c)];
            }
        }
        Ok(())
    })?;
    let (mut p, mut rot) = (Vec::with_capacity(3 * n), Vec::with_capacity(9 * n));
    for row in out.chunks(12) {
        p.extend_from_slice(&row[..3]);
        rot.extend_from_slice(&row[3..]);
    }
    Ok((
        to_array(py, p, q.single, n, &[3])?,
        to_array(py, rot, q.single, n, &[3, 3])?,
    ))
}

/// The Jacobian `J` at `q` (rad): `dp/dt = J dq/dt` (eq. 22), m/rad.
///
/// `q` of shape (3,) gives (3, 3); (N, 3) gives (N, 3, 3). A configuration
/// too close to a singularity raises `spw.SingularError`.
#[pyfunction]
pub fn jacobian<'py>(
    py: Python<'py>,
    mech: &Bound<'py, PyMechanism>,
    q: ArrayArg<'py>,
) -> PyResult<Bound<'py, PyAny>> {
    let mech = &mech.get().mech;
    let q = rows("q", &q, 3)?;
    run_rows(py, q.n, q.single, &[3, 3], |i, o| {
        let k = KinematicsData::compute(mech, &vec3(&q, i), &Vector3::zeros())?;
        write_matrix(&k.jacobian, o);
        Ok(())
    })
}

/// A 3x3 matrix into 9 numbers, row-major (NumPy's order).
#[inline]
pub fn write_matrix(m: &nalgebra::Matrix3<f64>, o: &mut [f64]) {
    for r in 0..3 {
        for c in 0..3 {
            o[3 * r + c] = m[(r, c)];
        }
    }
}

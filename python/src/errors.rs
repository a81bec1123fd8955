//! spw's errors as Python exceptions: `spw.SpwError` (a `ValueError`) and a
//! subclass per kind a caller may want to catch. The message is spw's own.

use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};

pyo3::create_exception!(
    spw,
    SpwError,
    PyValueError,
    "Bad input to spw, with spw's message (a ValueError)."
);
pyo3::create_exception!(
    spw,
    UnreachableError,
    SpwError,
    "A point outside the reach of a leg of the wrist."
);
pyo3::create_exception!(
    spw,
    SingularError,
    SpwError,
    "A configuration at or too close to a singularity, or degenerate (no defined kinematics)."
);
pyo3::create_exception!(
    spw,
    FisError,
    SpwError,
    "A MATLAB .fis file spw cannot read: the message names the file and the line."
);
pyo3::create_exception!(
    spw,
    NumericalError,
    SpwError,
    "A numerical failure of the model (for example a mass matrix that is not positive definite)."
);

/// `spw.FileError`: a file that cannot be read or written. Both an
/// `SpwError` (so a `ValueError`) and an `OSError`, which `create_exception!`
/// cannot express: the class is made by `type()` when the module loads.
static FILE_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();

pub fn file_error_type(py: Python<'_>) -> PyResult<&Bound<'_, PyType>> {
    FILE_ERROR
        .get_or_try_init(py, || {
            let bases = PyTuple::new(
                py,
                [
                    py.get_type::<SpwError>().into_any(),
                    py.get_type::<PyOSError>().into_any(),
                ],
            )?;
            let attrs = PyDict::new(py);
            attrs.set_item("__module__", "spw")?;
            attrs.set_item(
                "__doc__",
                "A file spw cannot read or write (an SpwError and an OSError).",
            )?;
            let ty = py
                .get_type::<PyType>()
                .call1(("FileError", bases, attrs))?
                .cast_into::<PyType>()?;
            Ok(ty.unbind())
        })
        .map(|t| t.bind(py))
}

/// A `spw.FileError` with `message`.
pub fn file_error(message: String) -> PyErr {
    Python::attach(|py| match file_error_type(py) {
        Ok(ty) => PyErr::from_type(ty.clone(), message),
        Err(e) => e,
    })
}

/// The Python exception for a library error, keeping its message.
pub fn to_py(e: spw::Error) -> PyErr {
    with_context(e, "")
}

/// [`to_py`] with `prefix` before the message (for example `"row 7: "`).
/// The class follows the kind of the error behind any added context
/// ([`spw::Error::root`]); the message keeps the whole chain.
pub fn with_context(e: spw::Error, prefix: &str) -> PyErr {
    let message = format!("{prefix}{e}");
    match e.root() {
        spw::Error::Unreachable { .. } => UnreachableError::new_err(message),
        spw::Error::Singular { .. } | spw::Error::Degenerate(_) => SingularError::new_err(message),
        spw::Error::Numerical(_) | spw::Error::NonFinite(_) => NumericalError::new_err(message),
        spw::Error::Fis { .. } => FisError::new_err(message),
        spw::Error::Io { .. } => file_error(message),
        _ => SpwError::new_err(message),
    }
}

/// An `SpwError` from any message.
pub fn input(message: impl Into<String>) -> PyErr {
    SpwError::new_err(message.into())
}

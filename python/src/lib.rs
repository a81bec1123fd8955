//! The Python package `spw`: the wrist, its models, its controllers and its
//! simulator from Python and NumPy. A thin shell over the `spw` library: it
//! converts arrays and values, maps errors to exceptions, runs batches
//! without returning to Python per row, and adds no physics of its own.

mod convert;
mod dynamics;
mod errors;
mod fuzzy;
mod mechanism;
mod scenario;
mod sim;

use pyo3::prelude::*;

#[pymodule]
fn _spw(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("SpwError", py.get_type::<errors::SpwError>())?;
    m.add(
        "UnreachableError",
        py.get_type::<errors::UnreachableError>(),
    )?;
    m.add("SingularError", py.get_type::<errors::SingularError>())?;
    m.add("FisError", py.get_type::<errors::FisError>())?;
    m.add("NumericalError", py.get_type::<errors::NumericalError>())?;
    m.add("FileError", errors::file_error_type(py)?)?;

    m.add_class::<mechanism::PyMechanism>()?;
    m.add_function(wrap_pyfunction!(mechanism::inverse_kinematics_py, m)?)?;
    m.add_function(wrap_pyfunction!(mechanism::forward_kinematics_py, m)?)?;
    m.add_function(wrap_pyfunction!(mechanism::forward_kinematics_pose, m)?)?;
    m.add_function(wrap_pyfunction!(mechanism::jacobian, m)?)?;

    m.add_class::<dynamics::PyModel>()?;
    m.add_class::<dynamics::PyFullModel>()?;
    m.add_class::<dynamics::PyLumpedModel>()?;

    m.add_class::<fuzzy::PyFuzzySystem>()?;

    m.add_class::<scenario::PyScenario>()?;
    m.add_class::<scenario::PyRunResult>()?;
    m.add_class::<sim::PyPlant>()?;
    m.add_class::<sim::PySimulation>()?;
    m.add_function(wrap_pyfunction!(scenario::compare, m)?)?;
    m.add_function(wrap_pyfunction!(scenario::sweep, m)?)?;
    Ok(())
}

//! NumPy arrays in and out, and Python values to and from TOML and JSON.
//!
//! Every per-state function takes one state, an array of shape `(w,)`, or a
//! batch `(N, w)`, and runs the batch here without returning to Python per
//! row: large batches release the GIL and use every core.

use numpy::ndarray::{ArrayView2, ArrayViewD, Axis, IxDyn};
use numpy::{AllowTypeChange, IntoPyArray, PyArrayLikeDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use rayon::prelude::*;

use crate::errors::{input, with_context};

/// An array argument: anything NumPy turns into `float64` (arrays, lists, ints).
pub type ArrayArg<'py> = PyArrayLikeDyn<'py, f64, AllowTypeChange>;

/// Batches at least this long release the GIL.
const DETACH_ROWS: usize = 256;
/// Batches at least this long are split across threads, in chunks of this many rows.
const PARALLEL_CHUNK: usize = 2048;

/// One argument seen as rows of width `w`: a single `(w,)` or a batch `(N, w)`.
pub struct Rows<'a> {
    pub view: ArrayView2<'a, f64>,
    pub single: bool,
}

/// Checks the shape of `a` (named `name`): `(width,)` or `(N, width)`.
pub fn rows<'a>(name: &str, a: &'a ArrayArg<'_>, width: usize) -> PyResult<Rows<'a>> {
    let view: ArrayViewD<'a, f64> = a.as_array();
    let shape = view.shape().to_vec();
    let bad = || {
        input(format!(
            "`{name}` must have shape ({width},) or (N, {width}), got {}",
            shape_text(&shape)
        ))
    };
    match shape.as_slice() {
        [w] if *w == width => Ok(Rows {
            view: view
                .into_shape_with_order(IxDyn(&[1, width]))
                .map_err(|_| bad())?
                .into_dimensionality()
                .map_err(|_| bad())?,
            single: true,
        }),
        [_, w] if *w == width => Ok(Rows {
            view: view.into_dimensionality().map_err(|_| bad())?,
            single: false,
        }),
        _ => Err(bad()),
    }
}

/// `(3,)`, `(2, 3)`, `()`.
pub fn shape_text(shape: &[usize]) -> String {
    match shape {
        [n] => format!("({n},)"),
        _ => format!(
            "({})",
            shape
                .iter()
                .map(|n| n.to_string())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}

/// Checks that the arguments are all single or all batches of one length;
/// returns `(single, N)`.
pub fn agree(args: &[(&str, &Rows<'_>)]) -> PyResult<(bool, usize)> {
    let (first_name, first) = args[0];
    for (name, r) in &args[1..] {
        if r.single != first.single || r.view.nrows() != first.view.nrows() {
            return Err(input(format!(
                "`{first_name}` and `{name}` must have the same shape (both (3,) or both (N, 3)), got {} and {}",
                shape_text(&shape_of(first)),
                shape_text(&shape_of(r))
            )));
        }
    }
    Ok((first.single, first.view.nrows()))
}

fn shape_of(r: &Rows<'_>) -> Vec<usize> {
    if r.single {
        vec![r.view.ncols()]
    } else {
        vec![r.view.nrows(), r.view.ncols()]
    }
}

/// Evaluates `f` on every row `i < n`, writing `out_len` numbers per row, and
/// returns the numbers, or the error of the first row that failed (its
/// message prefixed with the row index when `single` is false).
pub fn run_rows<F>(
    py: Python<'_>,
    n: usize,
    out_len: usize,
    single: bool,
    f: F,
) -> PyResult<Vec<f64>>
where
    F: Fn(usize, &mut [f64]) -> spw::Result<()> + Sync,
{
    let mut out = vec![0.0; n * out_len];
    let work = |out: &mut [f64]| -> Result<(), (usize, spw::Error)> {
        if n >= 2 * PARALLEL_CHUNK {
            // The first failing row in row order, whichever thread finds it.
            let failures: Vec<(usize, spw::Error)> = out
                .par_chunks_mut(PARALLEL_CHUNK * out_len)
                .enumerate()
                .filter_map(|(c, chunk)| {
                    let start = c * PARALLEL_CHUNK;
                    chunk
                        .chunks_mut(out_len)
                        .enumerate()
                        .find_map(|(k, o)| f(start + k, o).err().map(|e| (start + k, e)))
                })
                .collect();
            match failures.into_iter().min_by_key(|(i, _)| *i) {
                Some(fail) => Err(fail),
                None => Ok(()),
            }
        } else {
            for (i, o) in out.chunks_mut(out_len.max(1)).enumerate().take(n) {
                f(i, o).map_err(|e| (i, e))?;
            }
            Ok(())
        }
    };
    let result = if n >= DETACH_ROWS {
        py.detach(|| work(&mut out))
    } else {
        work(&mut out)
    };
    match result {
        Ok(()) => Ok(out),
        Err((_, e)) if single => Err(with_context(e, "")),
        Err((i, e)) => Err(with_context(e, &format!("row {i}: "))),
    }
}

/// The numbers of [`run_rows`] as an array of shape `tail` (single) or `(N, *tail)`.
pub fn to_array<'py>(
    py: Python<'py>,
    values: Vec<f64>,
    single: bool,
    n: usize,
    tail: &[usize],
) -> PyResult<Bound<'py, PyAny>> {
    let mut shape = Vec::with_capacity(tail.len() + 1);
    if !single {
        shape.push(n);
    }
    shape.extend_from_slice(tail);
    let a = numpy::ndarray::ArrayD::from_shape_vec(IxDyn(&shape), values)
        .map_err(|e| input(format!("internal shape error: {e}")))?;
    Ok(a.into_pyarray(py).into_any())
}

/// Row `i` of a width-3 argument.
#[inline]
pub fn vec3(r: &Rows<'_>, i: usize) -> nalgebra::Vector3<f64> {
    let row = r.view.index_axis(Axis(0), i);
    nalgebra::Vector3::new(row[0], row[1], row[2])
}

/// A Python value as TOML: bool, int, float, str, list/tuple, dict, and
/// NumPy arrays and scalars (through `tolist()`).
pub fn to_toml(v: &Bound<'_, PyAny>, what: &str) -> PyResult<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return match v.extract::<i64>() {
            Ok(i) => Ok(toml::Value::Integer(i)),
            Err(_) => Err(input(format!(
                "`{what}`: the integer {v} does not fit in 64 bits"
            ))),
        };
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(v.extract()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, x) in d.iter() {
            let key: String = k
                .extract()
                .map_err(|_| input(format!("`{what}`: keys must be strings, got {k}")))?;
            let inner = format!("{what}.{key}");
            t.insert(key, to_toml(&x, &inner)?);
        }
        return Ok(toml::Value::Table(t));
    }
    if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        let items: Vec<toml::Value> = v
            .try_iter()?
            .map(|x| to_toml(&x?, what))
            .collect::<PyResult<_>>()?;
        return Ok(toml::Value::Array(items));
    }
    if v.hasattr("tolist")? {
        let plain = v.call_method0("tolist")?;
        if !plain.is(v) {
            return to_toml(&plain, what);
        }
    }
    Err(input(format!(
        "`{what}`: {} is not a value spw can take (numbers, strings, booleans, lists and dicts of them)",
        v.repr()?
    )))
}

/// A TOML value as a Python value (tables become dicts, arrays lists).
pub fn from_toml<'py>(py: Python<'py>, v: &toml::Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        toml::Value::String(s) => s.into_pyobject(py)?.into_any(),
        toml::Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        toml::Value::Float(x) => x.into_pyobject(py)?.into_any(),
        toml::Value::Boolean(b) => b.into_pyobject(py)?.to_owned().into_any(),
        toml::Value::Datetime(d) => d.to_string().into_pyobject(py)?.into_any(),
        toml::Value::Array(a) => {
            let l = PyList::empty(py);
            for x in a {
                l.append(from_toml(py, x)?)?;
            }
            l.into_any()
        }
        toml::Value::Table(t) => {
            let d = PyDict::new(py);
            for (k, x) in t {
                d.set_item(k, from_toml(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// A JSON value as a Python value (`null` is `None`).
pub fn from_json<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    use serde_json::Value;
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => b.into_pyobject(py)?.to_owned().into_any(),
        Value::Number(n) => {
            if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any()
            } else if let Some(u) = n.as_u64() {
                u.into_pyobject(py)?.into_any()
            } else {
                n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any()
            }
        }
        Value::String(s) => s.into_pyobject(py)?.into_any(),
        Value::Array(a) => {
            let l = PyList::empty(py);
            for x in a {
                l.append(from_json(py, x)?)?;
            }
            l.into_any()
        }
        Value::Object(o) => {
            let d = PyDict::new(py);
            for (k, x) in o {
                d.set_item(k, from_json(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// The width of a `(N, w)` or `(w,)` array argument, for arguments whose width
/// is the system's (the fuzzy inputs).
pub fn width(a: &ArrayArg<'_>) -> Option<usize> {
    a.shape().last().copied()
}

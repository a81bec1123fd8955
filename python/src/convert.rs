//! NumPy arrays in and out, and Python values to and from TOML and JSON.
//!
//! Every per-state function takes one state, an array of shape `(w,)`, or a
//! batch `(N, w)`, and runs the batch here without returning to Python per
//! row: large batches release the GIL and use every core.
//!
//! The conversions are what a call from Python costs beyond the physics
//! (about 450 ns for a forward-dynamics evaluation), so they take the short
//! way for the common case, a `float64` NumPy array: a small one-dimensional
//! array (one state) is read in place, a batch is a read-only view of
//! NumPy's memory (no copy, any strides), and results are written straight
//! into the NumPy array that is returned. Anything else (lists, integers,
//! other dtypes) is converted by NumPy first, as `numpy.asarray` would.

use numpy::ndarray::{ArrayView2, Axis, Ix2, IxDyn};
use numpy::npyffi::{self, NPY_ARRAY_FORCECAST, NpyTypes, PY_ARRAY_API, npy_intp};
use numpy::{
    Element, IntoPyArray, PyArray1, PyArrayDescr, PyArrayDescrMethods, PyArrayDyn, PyArrayMethods,
    PyReadonlyArrayDyn, PyUntypedArrayMethods,
};
use pyo3::ffi;
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple, PyType};
use rayon::prelude::*;

use crate::errors::{input, with_context};

/// Batches at least this long release the GIL (below it, detaching and
/// re-attaching costs more than the work: about 100 ns against 450 ns a row).
const DETACH_ROWS: usize = 256;
/// Batches at least this long are split across threads, in chunks of this many rows.
const PARALLEL_CHUNK: usize = 2048;
/// One-dimensional arrays up to this long are copied out while the GIL is held.
const SMALL: usize = 4;

/// An array argument: a `float64` NumPy array taken as it is, or anything
/// NumPy turns into one (lists, numbers, integer arrays).
pub struct ArrayArg<'py>(Repr<'py>);

enum Repr<'py> {
    /// A scalar (`ndim` 0) or a one-dimensional array of at most [`SMALL`]
    /// numbers, copied out of the array while the GIL is held. No Rust
    /// reference to the array's memory outlives the copy, so the read needs
    /// none of NumPy's borrow bookkeeping (which costs more than the copy).
    Small {
        values: [f64; SMALL],
        len: usize,
        ndim: usize,
    },
    /// Anything larger: a read-only view of the array's own memory, borrowed
    /// through numpy's borrow checker (it may be read without the GIL).
    Array(PyReadonlyArrayDyn<'py, f64>),
}

/// `numpy.ndarray` and the `float64` descriptor, looked up once: an exact
/// type and a descriptor pointer are then two comparisons per argument
/// (against about 130 instructions for the general checks).
struct Numpy {
    ndarray: Py<PyType>,
    float64: Py<PyArrayDescr>,
}

static NUMPY: PyOnceLock<Numpy> = PyOnceLock::new();

fn numpy_types(py: Python<'_>) -> &Numpy {
    NUMPY.get_or_init(py, || Numpy {
        // SAFETY: the type object of `numpy.ndarray`, from NumPy's C API table.
        ndarray: unsafe {
            Bound::from_borrowed_ptr(
                py,
                npyffi::get_type_object(py, NpyTypes::PyArray_Type).cast(),
            )
            .cast_into_unchecked::<PyType>()
        }
        .unbind(),
        float64: f64::get_dtype(py).unbind(),
    })
}

impl<'a, 'py> FromPyObject<'a, 'py> for ArrayArg<'py> {
    type Error = PyErr;

    fn extract(ob: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        let py = ob.py();
        let np = numpy_types(py);
        // The common case first: exactly an ndarray, with the float64 descriptor.
        // SAFETY: `ob` is a live object; if its type is ndarray, it is a PyArrayObject.
        unsafe {
            if ffi::Py_TYPE(ob.as_ptr()) == np.ndarray.as_ptr().cast() {
                let fields = &*npyffi::_PyArray_GET_ITEM_DATA(ob.as_ptr().cast());
                if fields.descr == np.float64.as_ptr().cast() {
                    return ArrayArg::from_array(&ob.cast_unchecked::<PyArrayDyn<f64>>());
                }
            }
        }
        // Any float64 array (a subclass, another descriptor object).
        if let Ok(array) = ob.cast::<PyArrayDyn<f64>>() {
            return ArrayArg::from_array(&array);
        }
        // Not a float64 array: NumPy converts it (and raises its own error
        // for what it cannot convert, e.g. a string).
        let converted = unsafe {
            let ptr = PY_ARRAY_API.PyArray_FromAny(
                py,
                ob.as_ptr(),
                np.float64.clone_ref(py).into_bound(py).into_dtype_ptr(),
                0,
                0,
                NPY_ARRAY_FORCECAST,
                std::ptr::null_mut(),
            );
            Bound::from_owned_ptr_or_err(py, ptr)?
        };
        ArrayArg::from_array(&converted.cast_into::<PyArrayDyn<f64>>()?)
    }
}

impl<'py> ArrayArg<'py> {
    fn from_array(array: &Bound<'py, PyArrayDyn<f64>>) -> PyResult<Self> {
        // SAFETY: `array` is a live float64 ndarray (checked by the cast) and
        // the GIL is held: its fields, and `len` elements at `stride` bytes
        // apart from `data`, are valid to read. Unaligned reads, since NumPy
        // allows unaligned arrays.
        unsafe {
            let fields = &*npyffi::_PyArray_GET_ITEM_DATA(array.as_array_ptr());
            let ndim = fields.nd as usize;
            let (len, stride) = match ndim {
                0 => (1, 0),
                1 => (*fields.dimensions as usize, *fields.strides),
                _ => (usize::MAX, 0),
            };
            if len <= SMALL {
                let mut values = [0.0; SMALL];
                let data = fields.data.cast::<u8>().cast_const();
                for (k, v) in values[..len].iter_mut().enumerate() {
                    *v = data
                        .offset(k as isize * stride)
                        .cast::<f64>()
                        .read_unaligned();
                }
                return Ok(ArrayArg(Repr::Small { values, len, ndim }));
            }
        }
        array
            .try_readonly()
            .map(|a| ArrayArg(Repr::Array(a)))
            .map_err(|e| input(format!("cannot read the array: {e}")))
    }

    /// The number of dimensions.
    pub fn ndim(&self) -> usize {
        match &self.0 {
            Repr::Small { ndim, .. } => *ndim,
            Repr::Array(a) => a.ndim(),
        }
    }

    /// The shape.
    pub fn shape(&self) -> Vec<usize> {
        match &self.0 {
            Repr::Small { ndim: 0, .. } => vec![],
            Repr::Small { len, .. } => vec![*len],
            Repr::Array(a) => a.shape().to_vec(),
        }
    }

    /// The length of the last axis (`None` for a scalar).
    pub fn width(&self) -> Option<usize> {
        match &self.0 {
            Repr::Small { ndim: 0, .. } => None,
            Repr::Small { len, .. } => Some(*len),
            Repr::Array(a) => a.shape().last().copied(),
        }
    }

    /// Every number, in NumPy's (C) order.
    pub fn to_vec(&self) -> Vec<f64> {
        match &self.0 {
            Repr::Small { values, len, .. } => values[..*len].to_vec(),
            Repr::Array(a) => a.as_array().iter().copied().collect(),
        }
    }
}

/// One argument seen as rows of width `w`: a single `(w,)` or a batch `(N, w)`.
pub struct Rows<'a> {
    data: RowData<'a>,
    /// The number of rows (1 for a single state).
    pub n: usize,
    /// A single `(w,)` state rather than a batch.
    pub single: bool,
    width: usize,
}

enum RowData<'a> {
    /// Row-major, contiguous: row `i` is `[i w, (i + 1) w)`.
    Slice(&'a [f64]),
    /// Any strides.
    View(ArrayView2<'a, f64>),
}

impl Rows<'_> {
    /// Row `i` as a slice: in place when contiguous, else copied into `buf`.
    #[inline]
    pub fn row<'b>(&'b self, i: usize, buf: &'b mut Vec<f64>) -> &'b [f64] {
        match &self.data {
            RowData::Slice(s) => &s[i * self.width..(i + 1) * self.width],
            RowData::View(v) => {
                let row = v.index_axis(Axis(0), i);
                match row.to_slice() {
                    Some(s) => s,
                    None => {
                        buf.clear();
                        buf.extend(row.iter().copied());
                        buf
                    }
                }
            }
        }
    }
}

/// Checks the shape of `a` (named `name`): `(width,)` or `(N, width)`.
pub fn rows<'a>(name: &str, a: &'a ArrayArg<'_>, width: usize) -> PyResult<Rows<'a>> {
    let bad = || {
        input(format!(
            "`{name}` must have shape ({width},) or (N, {width}), got {}",
            shape_text(&a.shape())
        ))
    };
    match &a.0 {
        Repr::Small {
            values,
            len,
            ndim: 1,
        } if *len == width => Ok(Rows {
            data: RowData::Slice(&values[..width]),
            n: 1,
            single: true,
            width,
        }),
        Repr::Small { .. } => Err(bad()),
        Repr::Array(array) => {
            let view = array.as_array();
            match *view.shape() {
                [w] if w == width => {
                    // A long single row (more than SMALL numbers), seen as (1, w).
                    let v = view.insert_axis(Axis(0)).into_dimensionality::<Ix2>();
                    let v = v.map_err(|_| bad())?;
                    let data = match v.to_slice() {
                        Some(s) => RowData::Slice(s),
                        None => RowData::View(v),
                    };
                    Ok(Rows {
                        data,
                        n: 1,
                        single: true,
                        width,
                    })
                }
                [n, w] if w == width => {
                    let v = view.into_dimensionality::<Ix2>().map_err(|_| bad())?;
                    let data = match v.to_slice() {
                        Some(s) => RowData::Slice(s),
                        None => RowData::View(v),
                    };
                    Ok(Rows {
                        data,
                        n,
                        single: false,
                        width,
                    })
                }
                _ => Err(bad()),
            }
        }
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
        if r.single != first.single || r.n != first.n {
            return Err(input(format!(
                "`{first_name}` and `{name}` must have the same shape (both (3,) or both (N, 3)), got {} and {}",
                shape_text(&shape_of(first)),
                shape_text(&shape_of(r))
            )));
        }
    }
    Ok((first.single, first.n))
}

fn shape_of(r: &Rows<'_>) -> Vec<usize> {
    if r.single {
        vec![r.width]
    } else {
        vec![r.n, r.width]
    }
}

/// Evaluates `f` on every row `i < n`, writing `out_len` numbers per row
/// into `out` (`n * out_len` long), or returns the error of the first row
/// that failed (its message prefixed with the row index when `single` is
/// false). One row runs here, under the GIL; long batches release it, and
/// longer ones are split across threads (each row is computed alone, so
/// the numbers do not depend on the split).
pub fn run_rows_into<F>(
    py: Python<'_>,
    n: usize,
    out_len: usize,
    single: bool,
    out: &mut [f64],
    f: F,
) -> PyResult<()>
where
    F: Fn(usize, &mut [f64]) -> spw::Result<()> + Sync,
{
    debug_assert_eq!(out.len(), n * out_len);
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
        py.detach(|| work(out))
    } else {
        work(out)
    };
    match result {
        Ok(()) => Ok(()),
        Err((_, e)) if single => Err(with_context(e, "")),
        Err((i, e)) => Err(with_context(e, &format!("row {i}: "))),
    }
}

/// [`run_rows_into`] into a new array of shape `tail` (single) or
/// `(N, *tail)`, which is returned: the results are written in place.
pub fn run_rows<'py, F>(
    py: Python<'py>,
    n: usize,
    single: bool,
    tail: &[usize],
    f: F,
) -> PyResult<Bound<'py, PyAny>>
where
    F: Fn(usize, &mut [f64]) -> spw::Result<()> + Sync,
{
    let out_len = tail.iter().product();
    let (array, data, len) = new_array(py, single, n, tail)?;
    // SAFETY: `data` holds `len` zeroed f64 owned by `array`, which no one
    // else has yet and which outlives the slice.
    let out: &mut [f64] = if len == 0 {
        &mut []
    } else {
        unsafe { std::slice::from_raw_parts_mut(data, len) }
    };
    run_rows_into(py, n, out_len, single, out, f)?;
    Ok(array)
}

/// A new C-order float64 array of shape `tail` (single) or `(n, *tail)`,
/// zeroed, with the address and count of its numbers. Made by `PyArray_NewFromDescr` with the cached
/// ndarray type and descriptor (what `numpy.empty` does, without its
/// argument parsing).
fn new_array<'py>(
    py: Python<'py>,
    single: bool,
    n: usize,
    tail: &[usize],
) -> PyResult<(Bound<'py, PyAny>, *mut f64, usize)> {
    let np = numpy_types(py);
    let mut dims: [npy_intp; 4] = [0; 4];
    let mut nd = 0;
    if !single {
        dims[0] = n as npy_intp;
        nd = 1;
    }
    for &d in tail {
        dims[nd] = d as npy_intp;
        nd += 1;
    }
    let len: usize = dims[..nd].iter().map(|&d| d as usize).product();
    // SAFETY: NumPy's C API with the GIL held; the descriptor reference is
    // stolen by the call (hence the new reference). The array owns `len`
    // contiguous f64 at `data`, zeroed here.
    unsafe {
        let ptr = PY_ARRAY_API.PyArray_NewFromDescr(
            py,
            np.ndarray.as_ptr().cast(),
            np.float64.clone_ref(py).into_ptr().cast(),
            nd as std::os::raw::c_int,
            dims.as_mut_ptr(),
            std::ptr::null_mut(),
            std::ptr::null_mut(),
            0,
            std::ptr::null_mut(),
        );
        let array = Bound::from_owned_ptr_or_err(py, ptr)?;
        let data = (*npyffi::_PyArray_GET_ITEM_DATA(ptr.cast()))
            .data
            .cast::<f64>();
        if len > 0 {
            std::ptr::write_bytes(data, 0, len);
        }
        Ok((array, data, len))
    }
}

/// A new (len,) float64 array holding `values` (the cached path of
/// [`run_rows`], for results that are already computed).
pub fn vector<'py>(py: Python<'py>, values: &[f64]) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (array, data, len) = new_array(py, true, 1, &[values.len()])?;
    // SAFETY: `data` holds `len == values.len()` f64 owned by the new array.
    unsafe { std::ptr::copy_nonoverlapping(values.as_ptr(), data, len) };
    // SAFETY: a one-dimensional float64 ndarray, made above.
    Ok(unsafe { array.cast_into_unchecked() })
}

/// Numbers (`n * prod(tail)` of them) as an array of shape `tail` (single) or `(N, *tail)`.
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
    match &r.data {
        RowData::Slice(s) => {
            let row = &s[3 * i..3 * i + 3];
            nalgebra::Vector3::new(row[0], row[1], row[2])
        }
        RowData::View(v) => nalgebra::Vector3::new(v[[i, 0]], v[[i, 1]], v[[i, 2]]),
    }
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

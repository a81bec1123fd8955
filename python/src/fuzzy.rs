//! `spw.FuzzySystem`: MATLAB-compatible fuzzy inference, `.fis` files.

use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use spw::fuzzy::{
    CompiledSystem, Connection, FuzzySystem, Resolution, Variable, default_self_tuning, read_fis,
    write_fis,
};

use crate::convert::{ArrayArg, rows, run_rows, shape_text};
use crate::errors::{FisError, file_error, input, to_py};

/// A fuzzy inference system (Mamdani or Sugeno), as a MATLAB `.fis` file holds it.
///
/// `FuzzySystem.load(path)` reads a `.fis` file, `FuzzySystem.from_fis(text)`
/// its text, `FuzzySystem.default_self_tuning()` gives the self-tuning system
/// of the paper's controller (inputs E and EC, outputs dKp and dKd). Inputs
/// are used as given (no clipping), as MATLAB's `evalfis` does.
#[pyclass(frozen, module = "spw", name = "FuzzySystem")]
pub struct PyFuzzySystem {
    system: FuzzySystem,
    /// The last compiled resolution (compiling costs far more than evaluating).
    compiled: Mutex<Option<Arc<CompiledSystem>>>,
}

impl PyFuzzySystem {
    fn new(system: FuzzySystem) -> PyResult<Self> {
        system
            .validate()
            .map_err(|e| FisError::new_err(e.to_string()))?;
        Ok(PyFuzzySystem {
            system,
            compiled: Mutex::new(None),
        })
    }

    fn compiled(&self, resolution: Resolution) -> PyResult<Arc<CompiledSystem>> {
        let mut slot = self
            .compiled
            .lock()
            .map_err(|_| input("fuzzy system lock poisoned"))?;
        if let Some(c) = slot.as_ref()
            && c.resolution() == resolution
        {
            return Ok(c.clone());
        }
        let c = Arc::new(CompiledSystem::new(&self.system, resolution).map_err(to_py)?);
        *slot = Some(c.clone());
        Ok(c)
    }
}

fn variables<'py>(py: Python<'py>, vars: &[Variable]) -> PyResult<Bound<'py, PyList>> {
    let list = PyList::empty(py);
    for v in vars {
        let d = PyDict::new(py);
        d.set_item("name", &v.name)?;
        d.set_item("range", v.range.to_vec())?;
        let terms = PyList::empty(py);
        for t in &v.terms {
            let td = PyDict::new(py);
            td.set_item("name", &t.name)?;
            td.set_item("type", t.mf.type_name())?;
            td.set_item("params", t.mf.params())?;
            terms.append(td)?;
        }
        d.set_item("terms", terms)?;
        list.append(d)?;
    }
    Ok(list)
}

#[pymethods]
impl PyFuzzySystem {
    /// Reads a MATLAB `.fis` file. A file that cannot be read raises
    /// `spw.FileError`; one that is not a valid `.fis` raises `spw.FisError`
    /// naming the file and the line.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        let text = std::fs::read_to_string(&path)
            .map_err(|e| file_error(format!("reading {}: {e}", path.display())))?;
        let system =
            read_fis(&text).map_err(|e| FisError::new_err(format!("{}: {e}", path.display())))?;
        PyFuzzySystem::new(system)
    }

    /// Parses the text of a `.fis` file (`spw.FisError` naming the line if it is not valid).
    #[staticmethod]
    fn from_fis(text: &str) -> PyResult<Self> {
        let system = read_fis(text).map_err(|e| FisError::new_err(e.to_string()))?;
        PyFuzzySystem::new(system)
    }

    /// The default self-tuning system of the fuzzy computed-torque PD
    /// (docs/control.md): inputs E, EC; outputs dKp, dKd; 7 terms each, 49 rules.
    #[staticmethod]
    fn default_self_tuning() -> PyResult<Self> {
        PyFuzzySystem::new(default_self_tuning())
    }

    /// Writes the system as a MATLAB `.fis` file, whole or not at all
    /// (`spw.FileError` if it cannot be written).
    fn save(&self, path: PathBuf) -> PyResult<()> {
        let text = write_fis(&self.system);
        let dir = path
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(std::path::Path::new("."));
        if !dir.is_dir() {
            return Err(file_error(format!(
                "cannot write {}: the folder {} does not exist",
                path.display(),
                dir.display()
            )));
        }
        spw::report::output::atomic_write(&path, text.as_bytes())
            .map_err(|e| file_error(format!("{e}")))
    }

    /// The `.fis` text of the system.
    fn to_fis(&self) -> String {
        write_fis(&self.system)
    }

    /// The system's name.
    #[getter]
    fn name(&self) -> &str {
        &self.system.name
    }

    /// `"mamdani"` or `"sugeno"`.
    #[getter]
    fn kind(&self) -> &'static str {
        self.system.kind.matlab_name()
    }

    /// The input variables: dicts with `name`, `range` ([min, max]) and
    /// `terms` (dicts with `name`, `type` (MATLAB's: "trimf", "gaussmf", ...), `params`).
    #[getter]
    fn inputs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        variables(py, &self.system.inputs)
    }

    /// The output variables, as `inputs`.
    #[getter]
    fn outputs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        variables(py, &self.system.outputs)
    }

    /// The rules: dicts with `antecedent` and `consequent` (MATLAB's 1-based
    /// term indices, negative for "not", 0 for "don't care"), `weight`,
    /// `connection` ("and" or "or") and `text` (the rule in words).
    #[getter]
    fn rules<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let list = PyList::empty(py);
        for r in &self.system.rules {
            let d = PyDict::new(py);
            d.set_item("antecedent", r.antecedent.clone())?;
            d.set_item("consequent", r.consequent.clone())?;
            d.set_item("weight", r.weight)?;
            d.set_item(
                "connection",
                match r.connection {
                    Connection::And => "and",
                    Connection::Or => "or",
                },
            )?;
            d.set_item("text", self.system.rule_text(r))?;
            list.append(d)?;
        }
        Ok(list)
    }

    /// The methods: dict with `and`, `or`, `implication`, `aggregation`,
    /// `defuzzification` (MATLAB's names).
    #[getter]
    fn methods<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = &self.system;
        let d = PyDict::new(py);
        d.set_item("and", s.and_method.matlab_name())?;
        d.set_item("or", s.or_method.matlab_name())?;
        d.set_item("implication", s.imp_method.matlab_name())?;
        d.set_item("aggregation", s.agg_method.matlab_name())?;
        d.set_item("defuzzification", s.defuzz_method.matlab_name())?;
        Ok(d)
    }

    /// Evaluates the system: `x` of shape (n_inputs,) gives (n_outputs,);
    /// (N, n_inputs) gives (N, n_outputs). `samples` is MATLAB's
    /// `NumSamplePoints` (default 101) for Mamdani defuzzification; 0 is the
    /// exact continuous result.
    #[pyo3(signature = (x, samples = 101))]
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        x: ArrayArg<'py>,
        samples: usize,
    ) -> PyResult<Bound<'py, PyAny>> {
        let resolution = Resolution::from_samples(samples).map_err(to_py)?;
        let compiled = self.compiled(resolution)?;
        let (n_in, n_out) = (compiled.num_inputs(), compiled.num_outputs());
        if x.width() != Some(n_in) || x.ndim() > 2 {
            return Err(input(format!(
                "`x` must have shape ({n_in},) or (N, {n_in}) for the fuzzy system '{}' of {n_in} inputs, got {}",
                self.system.name,
                shape_text(&x.shape())
            )));
        }
        let x = rows("x", &x, n_in)?;
        // One workspace per thread: evaluation allocates nothing.
        thread_local! {
            // The system is kept with its workspace, so that its address
            // cannot be reused by another while cached.
            static WS: std::cell::RefCell<Option<(Arc<CompiledSystem>, spw::fuzzy::Workspace)>> =
                const { std::cell::RefCell::new(None) };
        }
        run_rows(py, x.n, x.single, &[n_out], |i, o| {
            let mut strided = Vec::new();
            let slice = x.row(i, &mut strided);
            WS.with(|cell| {
                let mut cell = cell.borrow_mut();
                if cell
                    .as_ref()
                    .is_none_or(|(c, _)| !Arc::ptr_eq(c, &compiled))
                {
                    *cell = Some((compiled.clone(), compiled.workspace()));
                }
                let (_, ws) = cell.as_mut().expect("set above");
                compiled.evaluate(slice, o, ws)
            })
        })
    }

    /// A description in words (what `spw fuzzy show` prints).
    fn describe(&self) -> String {
        self.system.describe()
    }

    fn __repr__(&self) -> String {
        format!(
            "spw.FuzzySystem('{}', {}, {} inputs, {} outputs, {} rules)",
            self.system.name,
            self.system.kind.matlab_name(),
            self.system.inputs.len(),
            self.system.outputs.len(),
            self.system.rules.len()
        )
    }
}

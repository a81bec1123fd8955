//! `spw.Scenario` and its runs, `spw.compare`, `spw.sweep`.

use std::path::PathBuf;

use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use spw::report::metrics::METRICS;
use spw::report::run::{summary_json, timeseries_header};
use spw::scenario::{RunOutput, Scenario, get_path};
use spw::sim::LogRow;
use toml::Value;

use crate::convert::{ArrayArg, from_json, from_toml, run_rows_into, to_array, to_toml};
use crate::errors::{file_error, input, to_py};

/// The values of one log row in the order of `timeseries.csv`'s columns
/// (`saturated` as 0.0 or 1.0; the gains NaN for a controller without PD
/// gains, whose CSV columns are empty).
pub fn row_values(r: &LogRow) -> Vec<f64> {
    let mut v = Vec::with_capacity(40);
    v.push(r.t);
    for i in 0..3 {
        let (kp, kd) = r.gains.map_or((f64::NAN, f64::NAN), |g| (g.kp[i], g.kd[i]));
        v.extend([r.q_ref[i], r.q[i], r.qd_ref[i], r.qd[i], r.tau[i], kp, kd]);
    }
    v.extend([
        r.p_ref.x,
        r.p_ref.y,
        r.p_ref.z,
        r.p.x,
        r.p.y,
        r.p.z,
        r.task_error,
    ]);
    for i in 0..3 {
        v.extend([r.q_measured[i], r.qd_measured[i]]);
    }
    v.push(if r.saturated { 1.0 } else { 0.0 });
    v
}

/// The column names of `timeseries.csv`.
pub fn columns() -> Vec<String> {
    timeseries_header().split(',').map(String::from).collect()
}

/// A row as a dict of column -> float.
pub fn row_dict<'py>(
    py: Python<'py>,
    names: &[String],
    r: &LogRow,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in names.iter().zip(row_values(r)) {
        d.set_item(k, v)?;
    }
    Ok(d)
}

/// The log as a dict of column -> array of shape (rows,).
pub fn timeseries<'py>(py: Python<'py>, rows: &[LogRow]) -> PyResult<Bound<'py, PyDict>> {
    let names = columns();
    let mut cols: Vec<Vec<f64>> = vec![Vec::with_capacity(rows.len()); names.len()];
    for r in rows {
        for (c, v) in cols.iter_mut().zip(row_values(r)) {
            c.push(v);
        }
    }
    let d = PyDict::new(py);
    for (k, c) in names.iter().zip(cols) {
        d.set_item(k, c.into_pyarray(py))?;
    }
    Ok(d)
}

/// A finished (or stopped) run of a scenario.
///
/// `timeseries`: dict of the columns of `timeseries.csv` (one value per
/// control step, SI, float64 arrays; `saturated` is 0.0 or 1.0; the gain
/// columns `kp_i`, `kd_i` are NaN for a controller without PD gains);
/// `summary`: dict of `summary.json` (metrics, status, failure, counts).
#[pyclass(frozen, module = "spw", name = "RunResult")]
pub struct PyRunResult {
    #[pyo3(get)]
    timeseries: Py<PyDict>,
    #[pyo3(get)]
    summary: Py<PyAny>,
    /// The controller's name.
    #[pyo3(get)]
    controller: String,
}

#[pymethods]
impl PyRunResult {
    /// True when the run reached its end (else `summary["failure"]` says why it stopped).
    #[getter]
    fn completed(&self, py: Python<'_>) -> PyResult<bool> {
        let status = self.summary.bind(py).get_item("status")?;
        Ok(status.extract::<String>()? == "completed")
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let n = self
            .timeseries
            .bind(py)
            .get_item("t")?
            .map_or(0, |t| t.len().unwrap_or(0));
        Ok(format!(
            "spw.RunResult(controller={:?}, control_steps={n}, completed={})",
            self.controller,
            if self.completed(py)? { "True" } else { "False" }
        ))
    }
}

pub fn run_result(py: Python<'_>, name: &str, out: &RunOutput) -> PyResult<PyRunResult> {
    let summary = summary_json(name, &out.controller, &out.result, &out.metrics);
    Ok(PyRunResult {
        timeseries: timeseries(py, &out.result.rows)?.unbind(),
        summary: from_json(py, &summary)?.unbind(),
        controller: out.controller.clone(),
    })
}

/// One simulated run: the mechanism, the plant, the controller's estimate,
/// the reference, the controller and the simulation settings (a TOML
/// scenario file; docs/simulation.md).
///
/// `Scenario.load(path)` reads a file (every key optional, on top of the
/// paper's experiment), `Scenario.default()` is the paper's experiment,
/// `Scenario.from_toml(text)` parses text. `set("controller.kp", [500, 500, 500])`
/// changes a key by its dotted path and validates the result again.
#[pyclass(module = "spw", name = "Scenario")]
#[derive(Clone)]
pub struct PyScenario {
    pub scenario: Scenario,
}

#[pymethods]
impl PyScenario {
    /// Reads a scenario file; relative paths in it (CSV, .fis) are resolved
    /// against its folder. `spw.FileError` if it cannot be read.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        if let Err(e) = std::fs::File::open(&path) {
            return Err(file_error(format!(
                "cannot read scenario {}: {e}",
                path.display()
            )));
        }
        Ok(PyScenario {
            scenario: Scenario::from_file(&path).map_err(to_py)?,
        })
    }

    /// The paper's experiment (`scenarios/paper.toml`).
    #[staticmethod]
    fn default() -> Self {
        PyScenario {
            scenario: Scenario::default(),
        }
    }

    /// A scenario from TOML text, on top of the paper's experiment; relative
    /// paths resolve against `base_dir`.
    #[staticmethod]
    #[pyo3(signature = (text, base_dir = PathBuf::from(".")))]
    fn from_toml(text: &str, base_dir: PathBuf) -> PyResult<Self> {
        Ok(PyScenario {
            scenario: Scenario::from_toml_str(text, &base_dir).map_err(to_py)?,
        })
    }

    /// Sets the key at a dotted path (`"plant.platform_mass"`,
    /// `"controller.kp"`, `"sim.sensors.angle_noise"`) and validates the
    /// scenario again; on error the scenario is unchanged.
    fn set(&mut self, path: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let v = to_toml(value, path)?;
        self.scenario = self
            .scenario
            .with_overrides(&[(path.to_string(), v)])
            .map_err(to_py)?;
        Ok(())
    }

    /// The value at a dotted path of the fully resolved scenario.
    fn get<'py>(&self, py: Python<'py>, path: &str) -> PyResult<Bound<'py, PyAny>> {
        let table = self.scenario.resolved_table().map_err(to_py)?;
        match get_path(&table, path) {
            Some(v) => from_toml(py, v),
            None => Err(input(format!("the scenario has no key `{path}`"))),
        }
    }

    /// The fully resolved scenario as TOML (every default written out): read
    /// back, it reproduces the run.
    fn to_toml(&self) -> PyResult<String> {
        self.scenario.to_toml_string().map_err(to_py)
    }

    /// The fully resolved scenario as a dict.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let table = self.scenario.resolved_table().map_err(to_py)?;
        from_toml(py, &Value::Table(table))
    }

    /// The scenario's name (it names the output folder of `spw simulate`).
    #[getter]
    fn name(&self) -> &str {
        &self.scenario.name
    }

    /// What may make this scenario's numbers mean less than they seem (a
    /// list of str; empty when nothing): today, an RK4 step outside RK4's
    /// stability region for the plant's friction. `spw simulate` prints the
    /// same lines to stderr; here they are returned, not printed.
    fn warnings(&self) -> PyResult<Vec<String>> {
        self.scenario.warnings().map_err(to_py)
    }

    /// Runs the scenario to its end (or until it fails) without the GIL;
    /// returns a `RunResult`. Bad settings or a reference that fails its
    /// pre-run check raise; a failure during the run stops it with the log kept.
    fn run(&self, py: Python<'_>) -> PyResult<PyRunResult> {
        let sc = &self.scenario;
        let out = py.detach(|| sc.run(&mut |_| {})).map_err(to_py)?;
        run_result(py, &sc.name, &out)
    }

    /// The reference the controller follows, at times `t` (s; a number or a
    /// 1-D array): a dict of `q` (rad), `qd` (rad/s), `qdd` (rad/s^2) and `p`
    /// (m, the platform-centre reference), each of shape (3,) for a number
    /// or (N, 3) for N times. Planned on the nominal mechanism, as the run's.
    fn reference<'py>(&self, py: Python<'py>, t: ArrayArg<'py>) -> PyResult<Bound<'py, PyDict>> {
        let sc = &self.scenario;
        let single = t.ndim() == 0;
        if t.ndim() > 1 {
            return Err(input(format!(
                "`t` must be a number or a 1-D array of times, got shape {}",
                crate::convert::shape_text(&t.shape())
            )));
        }
        let times = t.to_vec();
        let nominal = sc.nominal_mechanism().map_err(to_py)?;
        let reference = sc.trajectory.build(&nominal, &sc.base_dir).map_err(to_py)?;
        let n = times.len();
        let mut out = vec![0.0; 12 * n];
        run_rows_into(py, n, 12, single, &mut out, |i, o| {
            let t = times[i];
            if !t.is_finite() {
                return Err(spw::Error::NonFinite("t".into()));
            }
            let r = reference.joint_point(t)?;
            let p = reference.task_position(t)?;
            o[..3].copy_from_slice(r.q.as_slice());
            o[3..6].copy_from_slice(r.qd.as_slice());
            o[6..9].copy_from_slice(r.qdd.as_slice());
            o[9..].copy_from_slice(p.as_slice());
            Ok(())
        })?;
        let d = PyDict::new(py);
        for (j, key) in ["q", "qd", "qdd", "p"].into_iter().enumerate() {
            let col: Vec<f64> = out
                .chunks(12)
                .flat_map(|row| row[3 * j..3 * j + 3].iter().copied())
                .collect();
            d.set_item(key, to_array(py, col, single, n, &[3])?)?;
        }
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!("spw.Scenario({:?})", self.scenario.name)
    }

    fn __copy__(&self) -> Self {
        self.clone()
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
        self.clone()
    }
}

/// The scenario under the four controllers of `spw compare` (PID, computed-
/// torque PD, fuzzy computed-torque PD, each on the lumped estimate, and the
/// ideal computed torque on the full model), run in parallel without the GIL.
///
/// Returns a dict: `rows`, the table of `compare.csv` (one dict per
/// controller: `controller`, `label`, `status` and the metrics, SI, `None`
/// where a metric has no value), and `runs`, a dict of controller name ->
/// `RunResult`.
#[pyfunction]
pub fn compare<'py>(py: Python<'py>, sc: &Bound<'py, PyScenario>) -> PyResult<Bound<'py, PyDict>> {
    let base = sc.borrow().scenario.clone();
    let comparison = py
        .detach(|| spw::report::compare::compare(&base))
        .map_err(to_py)?;
    let rows = PyList::empty(py);
    let runs = PyDict::new(py);
    for (variant, out) in &comparison.runs {
        let m = &out.metrics;
        let row = PyDict::new(py);
        row.set_item("controller", variant.key)?;
        row.set_item("label", variant.label)?;
        row.set_item("status", if m.completed { "completed" } else { "stopped" })?;
        let values = serde_json::to_value(m).map_err(|e| input(e.to_string()))?;
        let keys = METRICS.iter().map(|m| m.key).chain(["run_time_s"]);
        for key in keys {
            let v = values.get(key).cloned().unwrap_or(serde_json::Value::Null);
            row.set_item(key, from_json(py, &v)?)?;
        }
        rows.append(row)?;
        runs.set_item(
            variant.key,
            Py::new(py, run_result(py, &variant.scenario.name, out)?)?,
        )?;
    }
    let d = PyDict::new(py);
    d.set_item("rows", rows)?;
    d.set_item("runs", runs)?;
    Ok(d)
}

/// A field of `runs.csv` as a Python value: empty is `None`, integers and
/// numbers as such, `true`/`false` as booleans, text as text.
fn field<'py>(py: Python<'py>, s: &str) -> PyResult<Bound<'py, PyAny>> {
    if s.is_empty() {
        return Ok(py.None().into_bound(py));
    }
    if let Ok(i) = s.parse::<i64>() {
        return Ok(i.into_pyobject(py)?.into_any());
    }
    if let Ok(u) = s.parse::<u64>() {
        return Ok(u.into_pyobject(py)?.into_any());
    }
    if let Ok(x) = s.parse::<f64>() {
        return Ok(x.into_pyobject(py)?.into_any());
    }
    match s {
        "true" => Ok(true.into_pyobject(py)?.to_owned().into_any()),
        "false" => Ok(false.into_pyobject(py)?.to_owned().into_any()),
        _ => Ok(s.into_pyobject(py)?.into_any()),
    }
}

/// Runs a study file (`spw sweep`'s): `runs` selects run indices (default
/// all), `threads` the number of threads (default one per core). Runs in
/// parallel without the GIL and writes nothing.
///
/// Returns a dict: `columns` (those of `runs.csv`), `rows` (one dict per run,
/// in run order, with the values of `runs.csv`) and `summary` (what
/// `summary.json` holds for these runs: percentiles per controller and grid point).
#[pyfunction]
#[pyo3(signature = (path, runs = None, threads = None))]
pub fn sweep<'py>(
    py: Python<'py>,
    path: PathBuf,
    runs: Option<&Bound<'py, PyAny>>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    use spw::study::manifest::Manifest;
    use spw::study::record::header;
    use spw::study::run::{check_plans, in_pool, run_all};
    use spw::study::summary::Summary;

    if let Err(e) = std::fs::File::open(&path) {
        return Err(file_error(format!(
            "cannot read study {}: {e}",
            path.display()
        )));
    }
    let study = spw::study::spec::Study::from_file(&path).map_err(to_py)?;
    let total = study.run_count();
    let indices: Vec<usize> = match runs {
        None => (0..total).collect(),
        Some(r) => {
            let mut v = Vec::new();
            for x in r.try_iter()? {
                let k: i64 = x?.extract()?;
                if k < 0 || k as u64 >= total as u64 {
                    return Err(input(format!(
                        "run {k} does not exist: the study `{}` has runs 0 to {}",
                        study.name,
                        total - 1
                    )));
                }
                v.push(k as usize);
            }
            v.sort_unstable();
            v.dedup();
            v
        }
    };
    let manifest = Manifest::of(&study).map_err(to_py)?;
    let records = py
        .detach(|| {
            in_pool(threads, || {
                check_plans(&study, &indices)?;
                run_all(&study, &indices, &|_, _, _| Ok(()))
            })
            .and_then(|r| r)
        })
        .map_err(to_py)?;
    let names = header(&manifest);
    let rows = PyList::empty(py);
    for r in &records {
        let d = PyDict::new(py);
        for (k, f) in names.iter().zip(r.fields(&manifest, false)) {
            d.set_item(k, field(py, &f)?)?;
        }
        rows.append(d)?;
    }
    let summary = Summary::of(&manifest, &records).to_json();
    let summary: serde_json::Value =
        serde_json::from_str(&summary).map_err(|e| input(e.to_string()))?;
    let d = PyDict::new(py);
    d.set_item("columns", names)?;
    d.set_item("rows", rows)?;
    d.set_item("summary", from_json(py, &summary)?)?;
    Ok(d)
}

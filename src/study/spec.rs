//! The study file: a base scenario, what varies, which controllers, and how
//! results are reported. Parsed into a validated [`Study`]: every path checked
//! against the scenario, every distribution and grid checked, every grid
//! value tried on the scenario, so that a bad study fails before any run.
//!
//! ```toml
//! name = "paper-robustness"
//! seed = 2026
//! base = "../scenarios/paper.toml"   # default: the embedded paper experiment
//! draws = 500                        # Monte Carlo draws (absent: the nominal plant)
//!
//! [scenario.sim.integrator]          # keys set on the base scenario
//! kind = "rk4"
//! step = 1e-3
//!
//! [[controller]]                     # each merged onto the base [controller]
//! label = "PD"
//! kind = "computed_torque"
//!
//! [[vary]]
//! path = "plant.platform_mass"
//! distribution = "uniform"
//! min = 0.8
//! max = 1.2
//! scale = "relative"
//!
//! [[grid]]
//! path = "controller.kp"
//! values = [200, 400, 800]
//! ```
//!
//! The runs of a study are every combination of a draw `d` (of `D`), a grid
//! point `g` (of `G`, the cartesian product of the grids, the first grid
//! varying slowest) and a controller `c` (of `C`), numbered
//! `k = (d G + g) C + c`: every controller and grid point meets the same
//! draws (common random numbers).

use std::path::{Path, PathBuf};

use crate::error::{Context, IoContext as _, Result, bail, ensure, err};
use serde::{Deserialize, Serialize};
use toml::{Table, Value};

use super::draw::{Distribution, Elements, Scale, Truncation, Variation};
use super::paths::{check_path, numbers};
use super::summary::metric;
use super::tune::{TuneSettings, TuneSpec};
use crate::scenario::{Scenario, merge_tables};

/// Most runs a study may have.
pub const MAX_RUNS: usize = 1 << 32;

/// Most values one `[[grid]]` axis may have (`count` of a range).
pub const MAX_GRID_VALUES: usize = 1_000_000;

/// `[report]`: what the summary and the figures show.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReportSettings {
    /// Metrics drawn as distributions and heat maps, and tabulated in `summary.md`
    /// (`summary.json` always has every metric).
    pub metrics: Vec<String>,
    /// The percentile of a grid point's draws a heat-map cell shows.
    pub heatmap_percentile: f64,
    /// Write the figures (PNG and SVG).
    pub figures: bool,
}

impl Default for ReportSettings {
    fn default() -> Self {
        ReportSettings {
            metrics: [
                "rms_task_error",
                "max_task_error",
                "settling_time",
                "peak_torque",
                "control_energy",
            ]
            .map(String::from)
            .to_vec(),
            heatmap_percentile: 50.0,
            figures: true,
        }
    }
}

/// One compared controller: a `[[controller]]` table merged onto the base.
#[derive(Clone, Debug)]
pub struct ControllerCase {
    /// How tables, legends and `runs.csv` name it.
    pub label: String,
    /// Its resolved `[controller]` table (kind and every setting).
    pub table: Table,
    /// The base scenario under this controller.
    pub scenario: Scenario,
    /// That scenario's resolved table (the base values of the parameters).
    pub resolved: Table,
    /// The controller's own short name (`CT-PD`, ...).
    pub name: String,
    /// Units of its `K_P` and `K_D`.
    pub gain_units: (String, String),
}

/// One `[[grid]]`: a parameter and the values it takes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GridAxis {
    pub path: String,
    /// The values as given (and as `runs.csv` shows them).
    pub values: Vec<Value>,
    /// For an array parameter (of this many elements), a number in `values`
    /// sets every element.
    pub splat: Option<usize>,
    /// The values are spaced geometrically: figures use a log axis.
    pub log: bool,
}

impl GridAxis {
    /// Value `i` as it is set on the scenario.
    pub fn setting(&self, i: usize) -> Value {
        splat(&self.values[i], self.splat)
    }
}

fn splat(v: &Value, len: Option<usize>) -> Value {
    match (len, value_number(v)) {
        (Some(n), Some(x)) => Value::Array(vec![Value::Float(x); n]),
        _ => v.clone(),
    }
}

/// Where run `k` sits in the study.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RunId {
    pub run: usize,
    pub draw: usize,
    pub grid_point: usize,
    pub controller: usize,
}

/// A validated study.
#[derive(Clone, Debug)]
pub struct Study {
    pub name: String,
    pub description: Option<String>,
    pub seed: u64,
    /// Monte Carlo draws; `None`: one run of the nominal scenario per case.
    pub draws: Option<usize>,
    /// The base scenario (with `[scenario]` applied).
    pub base: Scenario,
    pub controllers: Vec<ControllerCase>,
    pub vary: Vec<Variation>,
    pub grid: Vec<GridAxis>,
    pub report: ReportSettings,
    pub tune: Option<TuneSettings>,
    /// The study file's text, as read.
    pub source: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct StudyFile {
    name: Option<String>,
    description: Option<String>,
    #[serde(default = "default_seed")]
    seed: u64,
    base: Option<PathBuf>,
    draws: Option<usize>,
    #[serde(default)]
    scenario: Table,
    #[serde(default)]
    controller: Vec<Table>,
    #[serde(default)]
    vary: Vec<VarySpec>,
    #[serde(default)]
    grid: Vec<GridSpec>,
    #[serde(default)]
    report: ReportSettings,
    tune: Option<TuneSpec>,
}

fn default_seed() -> u64 {
    1
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct VarySpec {
    path: String,
    distribution: String,
    min: Option<f64>,
    max: Option<f64>,
    mean: Option<f64>,
    std: Option<f64>,
    mu: Option<f64>,
    sigma: Option<f64>,
    median: Option<f64>,
    lower: Option<f64>,
    upper: Option<f64>,
    #[serde(default)]
    truncate: Truncation,
    #[serde(default)]
    scale: Scale,
    relative_to: Option<String>,
    #[serde(default)]
    elements: Elements,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
enum Spacing {
    #[default]
    Linear,
    Log,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GridSpec {
    path: String,
    values: Option<Vec<Value>>,
    min: Option<f64>,
    max: Option<f64>,
    count: Option<usize>,
    spacing: Option<Spacing>,
}

/// Whether positive values are spaced by a constant ratio (within 1 %).
fn geometric(values: &[Value]) -> bool {
    let Some(mut v) = values
        .iter()
        .map(value_number)
        .collect::<Option<Vec<f64>>>()
    else {
        return false;
    };
    if v.len() < 3 || v.iter().any(|&x| x <= 0.0) {
        return false;
    }
    v.sort_by(f64::total_cmp);
    let ratios: Vec<f64> = v.windows(2).map(|w| w[1] / w[0]).collect();
    let mean = ratios.iter().sum::<f64>() / ratios.len() as f64;
    mean > 1.0 && ratios.iter().all(|r| (r / mean - 1.0).abs() < 0.01)
}

fn valid_name(s: &str) -> bool {
    !s.is_empty()
        && s != "."
        && s != ".."
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
}

/// A value as written in tables and `runs.csv`: numbers plainly, anything
/// else as inline TOML.
pub fn value_text(v: &Value) -> String {
    match v {
        Value::Float(x) => format!("{x:?}"),
        Value::Integer(i) => i.to_string(),
        Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// The value of each grid at grid point `g` of their cartesian product (the
/// first grid varies slowest).
pub fn grid_values(axes: &[GridAxis], g: usize) -> Vec<&Value> {
    axes.iter()
        .zip(grid_indices(axes, g))
        .map(|(a, i)| &a.values[i])
        .collect()
}

/// The index into each grid's values at grid point `g`.
pub fn grid_indices(axes: &[GridAxis], g: usize) -> Vec<usize> {
    let mut rest = g;
    let mut out = vec![0; axes.len()];
    for (slot, axis) in out.iter_mut().zip(axes).rev() {
        *slot = rest % axis.values.len();
        rest /= axis.values.len();
    }
    out
}

/// A number, if the value is one.
pub fn value_number(v: &Value) -> Option<f64> {
    match v {
        Value::Float(x) => Some(*x),
        Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

impl Study {
    /// Reads a study file; a relative `base` is resolved against its folder.
    pub fn from_file(path: &Path) -> Result<Study> {
        let text = std::fs::read_to_string(path).io("cannot read study", path)?;
        let dir = path
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned());
        Study::parse(&text, dir, stem.as_deref())
            .with_context(|| format!("study {}", path.display()))
    }

    /// Parses a study from TOML text; `dir` is the folder a relative `base`
    /// is resolved against, `fallback_name` the name when the text has none.
    pub fn from_toml_str(text: &str, dir: &Path, fallback_name: Option<&str>) -> Result<Study> {
        Study::parse(text, dir, fallback_name)
    }

    fn parse(text: &str, dir: &Path, fallback_name: Option<&str>) -> Result<Study> {
        let file: StudyFile = toml::from_str(text)
            .map_err(|e| err!("not a valid study file: {}", e.to_string().trim_end()))?;
        let name = file
            .name
            .clone()
            .or(fallback_name.map(String::from))
            .unwrap_or_else(|| "study".into());
        ensure!(
            valid_name(&name),
            "name = {name:?} must be letters, digits, '-', '_' or '.' (it names the output folder)"
        );
        if let Some(0) = file.draws {
            bail!(
                "draws = 0: a Monte Carlo study needs at least one draw (leave `draws` out for the nominal plant only)"
            );
        }
        ensure!(
            file.draws.is_some() || file.vary.is_empty(),
            "[[vary]] needs `draws = N`: how many Monte Carlo draws to make"
        );

        let base = base_scenario(&file, dir)?;
        let controllers = controller_cases(&file, &base)?;
        let mut study = Study {
            name,
            description: file.description.clone(),
            seed: file.seed,
            draws: file.draws,
            base,
            controllers,
            vary: Vec::new(),
            grid: Vec::new(),
            report: file.report.clone(),
            tune: None,
            source: text.to_string(),
        };
        for (i, spec) in file.vary.iter().enumerate() {
            let v = study.variation(spec, i)?;
            study.vary.push(v);
        }
        for (i, spec) in file.grid.iter().enumerate() {
            let axis = study.grid_axis(spec, i)?;
            study.grid.push(axis);
        }
        study.check_report()?;
        study.check_size()?;
        if let Some(t) = &file.tune {
            study.tune = Some(TuneSettings::from_spec(t, &study).context("[tune]")?);
        }
        Ok(study)
    }

    /// Every path the study sets per run, with where it is set.
    fn claimed_paths(&self) -> impl Iterator<Item = (&str, &'static str)> {
        self.vary
            .iter()
            .map(|v| (v.path.as_str(), "[[vary]]"))
            .chain(self.grid.iter().map(|g| (g.path.as_str(), "[[grid]]")))
    }

    /// Checks a path set per run: known to every controller's scenario, not
    /// set twice, not one the study manages itself. Returns its base value
    /// under each controller.
    pub(crate) fn check_varied_path(&self, path: &str, what: &str) -> Result<Vec<Value>> {
        if path == "controller" || path == "controller.kind" {
            bail!(
                "{what}: `{path}` cannot vary within a study: list the controllers as [[controller]] tables"
            );
        }
        if path == "name" || path == "description" || path.starts_with("output") {
            bail!("{what}: `{path}` does not change a run");
        }
        if self.draws.is_some() && path == "sim.sensors.seed" {
            bail!("{what}: a Monte Carlo study sets `sim.sensors.seed` from each draw's seed");
        }
        if let Some((_, place)) = self.claimed_paths().find(|(p, _)| *p == path) {
            bail!("{what}: `{path}` is already set by {place}");
        }
        let several = self.controllers.len() > 1;
        self.controllers
            .iter()
            .map(|c| {
                check_path(&c.resolved, path, what).map_err(|e| {
                    if several {
                        err!("{e} (under controller `{}`)", c.label)
                    } else {
                        e
                    }
                })
            })
            .collect()
    }

    fn variation(&self, s: &VarySpec, i: usize) -> Result<Variation> {
        let what = format!("[[vary]] {} (`{}`)", i + 1, s.path);
        let given = [
            ("min", s.min),
            ("max", s.max),
            ("mean", s.mean),
            ("std", s.std),
            ("mu", s.mu),
            ("sigma", s.sigma),
            ("median", s.median),
        ];
        let take = |allowed: &[&str], required: &[&str]| -> Result<()> {
            for (key, v) in given {
                if v.is_some() && !allowed.contains(&key) {
                    bail!(
                        "{what}: `{key}` does not apply to a {} distribution (it takes {})",
                        s.distribution,
                        allowed.join(", ")
                    );
                }
            }
            for key in required {
                if given.iter().any(|(k, v)| k == key && v.is_none()) {
                    bail!("{what}: a {} distribution needs `{key}`", s.distribution);
                }
            }
            Ok(())
        };
        let distribution = match s.distribution.as_str() {
            "uniform" => {
                take(&["min", "max"], &["min", "max"])?;
                Distribution::Uniform {
                    min: s.min.unwrap(),
                    max: s.max.unwrap(),
                }
            }
            "normal" => {
                take(&["mean", "std"], &["mean", "std"])?;
                Distribution::Normal {
                    mean: s.mean.unwrap(),
                    std: s.std.unwrap(),
                }
            }
            "lognormal" => {
                take(&["mu", "median", "sigma"], &["sigma"])?;
                let mu = match (s.mu, s.median) {
                    (Some(mu), None) => mu,
                    (None, Some(m)) if m > 0.0 && m.is_finite() => m.ln(),
                    (None, Some(m)) => bail!("{what}: lognormal needs median > 0, got {m}"),
                    (Some(_), Some(_)) => {
                        bail!("{what}: give a lognormal either `mu` or `median`, not both")
                    }
                    (None, None) => {
                        bail!("{what}: a lognormal distribution needs `mu` or `median`")
                    }
                };
                Distribution::LogNormal {
                    mu,
                    sigma: s.sigma.unwrap(),
                }
            }
            other => bail!(
                "{what}: unknown distribution {other:?} (known: \"uniform\", \"normal\", \"lognormal\")"
            ),
        };
        let bases = self.check_varied_path(&s.path, &what)?;
        let mut shape = None;
        for base in &bases {
            let Some(nums) = numbers(base) else {
                let kind = if base.is_integer() {
                    "an integer setting"
                } else {
                    "not a number or an array of numbers"
                };
                bail!(
                    "{what}: `{}` = {base} is {kind}; draws give real numbers",
                    s.path
                );
            };
            let this = (nums.len(), base.is_array());
            ensure!(
                shape.is_none_or(|s| s == this),
                "{what}: `{}` has a different shape under different controllers",
                s.path
            );
            shape = Some(this);
            ensure!(!nums.is_empty(), "{what}: `{}` is an empty array", s.path);
        }
        let (len, is_array) = shape.expect("a study has at least one controller");
        if s.relative_to.is_some() && s.scale != Scale::Relative {
            bail!("{what}: `relative_to` needs scale = \"relative\"");
        }
        if s.scale == Scale::Relative {
            let reference = s.relative_to.as_deref().unwrap_or(&s.path);
            for c in &self.controllers {
                let v = check_path(&c.resolved, reference, &what)?;
                let nums = numbers(&v).ok_or_else(|| {
                    err!(
                        "{what}: relative to `{reference}` = {v}, which is not a number or an array of numbers"
                    )
                })?;
                ensure!(
                    nums.len() == 1 || nums.len() == len,
                    "{what}: relative to `{reference}` of {} elements, but `{}` has {len}",
                    nums.len(),
                    s.path
                );
                ensure!(
                    nums.iter().any(|&x| x != 0.0),
                    "{what}: scale = \"relative\" multiplies `{reference}` = {v}, which is zero: every draw would be zero (give `relative_to` another parameter, or draw absolute values)"
                );
            }
        }
        let v = Variation {
            path: s.path.clone(),
            distribution,
            lower: s.lower,
            upper: s.upper,
            truncate: s.truncate,
            scale: s.scale,
            relative_to: s.relative_to.clone(),
            elements: s.elements,
            len,
            is_array,
        };
        v.validate(&what)?;
        Ok(v)
    }

    fn grid_axis(&self, s: &GridSpec, i: usize) -> Result<GridAxis> {
        let what = format!("[[grid]] {} (`{}`)", i + 1, s.path);
        let values = match (&s.values, s.min, s.max, s.count) {
            (Some(v), None, None, None) => v.clone(),
            (None, Some(lo), Some(hi), Some(n)) => {
                ensure!(
                    n >= 2,
                    "{what}: count = {n}, a range needs at least 2 values"
                );
                // Checked before the values are made: a count near 2^32
                // would ask for over 100 GB before check_size saw it.
                ensure!(
                    n <= MAX_GRID_VALUES,
                    "{what}: count = {n}, a grid axis has at most {MAX_GRID_VALUES} values"
                );
                ensure!(
                    lo.is_finite() && hi.is_finite() && lo < hi,
                    "{what}: a range needs finite min < max, got min = {lo}, max = {hi}"
                );
                let t = |k: usize| k as f64 / (n - 1) as f64;
                let log = s.spacing == Some(Spacing::Log);
                ensure!(
                    !log || lo > 0.0,
                    "{what}: log spacing needs min > 0, got {lo}"
                );
                (0..n)
                    .map(|k| {
                        // The ends exactly; between them, 12 significant digits
                        // (so that 4000 is not 3999.9999999999995).
                        let x = match k {
                            0 => lo,
                            k if k == n - 1 => hi,
                            k if log => (lo.ln() + t(k) * (hi.ln() - lo.ln())).exp(),
                            k => lo + t(k) * (hi - lo),
                        };
                        Value::Float(
                            format!("{x:.11e}")
                                .parse()
                                .expect("a formatted float parses"),
                        )
                    })
                    .collect()
            }
            _ => bail!("{what}: give either `values = [...]` or `min`, `max` and `count`"),
        };
        ensure!(
            !values.is_empty(),
            "{what}: the grid is empty (`values = []`)"
        );
        for (a, va) in values.iter().enumerate() {
            if let Some(b) = values[a + 1..].iter().position(|vb| vb == va) {
                bail!(
                    "{what}: value {} is listed twice (positions {} and {})",
                    value_text(va),
                    a + 1,
                    a + b + 2
                );
            }
        }
        let bases = self.check_varied_path(&s.path, &what)?;
        let splat_len = match &bases[0] {
            Value::Array(items) if numbers(&bases[0]).is_some() => Some(items.len()),
            _ => None,
        };
        // Each value must make a valid scenario, and a controller, under each controller.
        for c in &self.controllers {
            for v in &values {
                let at = |e: String| {
                    err!(
                        "{what}: value {} does not make a valid scenario{}: {e}",
                        value_text(v),
                        if self.controllers.len() > 1 {
                            format!(" under controller `{}`", c.label)
                        } else {
                            String::new()
                        }
                    )
                };
                c.scenario
                    .with_overrides(&[(s.path.clone(), splat(v, splat_len))])
                    .and_then(|sc| sc.setup().map(|_| ()))
                    .map_err(|e| at(e.to_string()))?;
            }
        }
        let log = match s.spacing {
            Some(Spacing::Log) => {
                ensure!(
                    values
                        .iter()
                        .all(|v| value_number(v).is_some_and(|x| x > 0.0)),
                    "{what}: spacing = \"log\" needs positive numbers"
                );
                true
            }
            Some(Spacing::Linear) => false,
            None => geometric(&values),
        };
        Ok(GridAxis {
            path: s.path.clone(),
            values,
            splat: splat_len,
            log,
        })
    }

    fn check_report(&self) -> Result<()> {
        for m in &self.report.metrics {
            metric(m).with_context(|| "[report] metrics".to_string())?;
        }
        let p = self.report.heatmap_percentile;
        ensure!(
            (0.0..=100.0).contains(&p),
            "[report] heatmap_percentile = {p} must be within 0..=100"
        );
        Ok(())
    }

    fn check_size(&self) -> Result<()> {
        let n = self
            .draw_count()
            .checked_mul(self.grid_size())
            .and_then(|n| n.checked_mul(self.controllers.len()))
            .filter(|&n| n <= MAX_RUNS);
        ensure!(
            n.is_some(),
            "the study has too many runs ({} draws x {} grid points x {} controllers; at most {MAX_RUNS})",
            self.draw_count(),
            self.grid
                .iter()
                .map(|g| g.values.len().to_string())
                .collect::<Vec<_>>()
                .join(" x "),
            self.controllers.len()
        );
        Ok(())
    }

    /// Draws per case (1 without Monte Carlo).
    pub fn draw_count(&self) -> usize {
        self.draws.unwrap_or(1)
    }

    /// Grid points (1 without a grid).
    pub fn grid_size(&self) -> usize {
        self.grid.iter().map(|g| g.values.len()).product()
    }

    /// Cases: grid points x controllers.
    pub fn case_count(&self) -> usize {
        self.grid_size() * self.controllers.len()
    }

    /// Runs of the whole study.
    pub fn run_count(&self) -> usize {
        self.draw_count() * self.case_count()
    }

    /// Where run `k` sits.
    pub fn run_id(&self, run: usize) -> RunId {
        let c = self.controllers.len();
        let g = self.grid_size();
        RunId {
            run,
            draw: run / (g * c),
            grid_point: (run / c) % g,
            controller: run % c,
        }
    }

    /// The value of each grid at grid point `g` (the first grid varies slowest).
    pub fn grid_values(&self, g: usize) -> Vec<&Value> {
        grid_values(&self.grid, g)
    }

    /// A fingerprint of everything that decides the runs' results: the study
    /// text, the base scenario and each controller's scenario (resolved), and
    /// the toolkit version. Shards and partial outputs are joined only when
    /// their fingerprints agree.
    pub fn fingerprint(&self) -> Result<String> {
        let mut h = Fnv64::new();
        h.update(env!("CARGO_PKG_VERSION").as_bytes());
        h.update(self.source.as_bytes());
        h.update(self.base.to_toml_string()?.as_bytes());
        for c in &self.controllers {
            h.update(c.label.as_bytes());
            h.update(c.scenario.to_toml_string()?.as_bytes());
        }
        Ok(format!("{:016x}", h.0))
    }
}

/// 64-bit FNV-1a: a hash whose value is fixed by its definition (unlike
/// `std`'s, which may change between releases).
struct Fnv64(u64);

impl Fnv64 {
    fn new() -> Self {
        Fnv64(0xcbf2_9ce4_8422_2325)
    }

    fn update(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
        // A separator, so that ("ab", "c") and ("a", "bc") differ.
        self.0 ^= 0xff;
        self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
    }
}

/// The base scenario: the file named by `base` (or the default experiment)
/// with the study's `[scenario]` keys merged on top.
fn base_scenario(file: &StudyFile, dir: &Path) -> Result<Scenario> {
    match &file.base {
        None => Scenario::from_table(&file.scenario, dir)
            .map_err(|e| err!("[scenario] on the default experiment: {e}")),
        Some(rel) => {
            let path = dir.join(rel);
            let text = std::fs::read_to_string(&path)
                .io("reading", &path)
                .with_context(|| format!("base = {rel:?}"))?;
            let mut table: Table = toml::from_str(&text)
                .map_err(|e| err!("base = {:?}: not a valid TOML scenario: {e}", rel))?;
            if !table.contains_key("name")
                && let Some(stem) = path.file_stem()
            {
                table.insert("name".into(), Value::String(stem.to_string_lossy().into()));
            }
            let base_dir = path
                .parent()
                .filter(|p| !p.as_os_str().is_empty())
                .unwrap_or(Path::new("."));
            merge_tables(&mut table, &file.scenario);
            Scenario::from_table(&table, base_dir)
                .map_err(|e| err!("base = {:?} with the study's [scenario]: {e}", rel))
        }
    }
}

fn controller_cases(file: &StudyFile, base: &Scenario) -> Result<Vec<ControllerCase>> {
    let resolved = base.resolved_table()?;
    let base_ctl = resolved
        .get("controller")
        .and_then(Value::as_table)
        .cloned()
        .unwrap_or_default();
    let specs: Vec<(Option<String>, Table)> = if file.controller.is_empty() {
        vec![(None, Table::new())]
    } else {
        file.controller
            .iter()
            .enumerate()
            .map(|(i, t)| {
                let mut t = t.clone();
                let label = match t.remove("label") {
                    None => None,
                    Some(Value::String(s))
                        if !s.trim().is_empty() && !s.chars().any(char::is_control) =>
                    {
                        Some(s)
                    }
                    Some(other) => bail!(
                        "[[controller]] {}: label = {other} must be a non-empty string on one line",
                        i + 1
                    ),
                };
                Ok((label, t))
            })
            .collect::<Result<_>>()?
    };
    let mut cases: Vec<ControllerCase> = Vec::with_capacity(specs.len());
    for (i, (label, over)) in specs.into_iter().enumerate() {
        let what = format!("[[controller]] {}", i + 1);
        // A different kind replaces the base's controller whole.
        let mut table = match (base_ctl.get("kind"), over.get("kind")) {
            (Some(a), Some(b)) if a != b => Table::new(),
            _ => base_ctl.clone(),
        };
        merge_tables(&mut table, &over);
        let scenario = base
            .with_overrides(&[("controller".into(), Value::Table(table))])
            .map_err(|e| err!("{what}: {e}"))?;
        let resolved = scenario.resolved_table()?;
        let table = resolved
            .get("controller")
            .and_then(Value::as_table)
            .cloned()
            .unwrap_or_default();
        let kind = table
            .get("kind")
            .and_then(Value::as_str)
            .unwrap_or("controller")
            .to_string();
        let label = label.unwrap_or(kind);
        if let Some(j) = cases.iter().position(|c| c.label == label) {
            bail!(
                "{what} and [[controller]] {} are both labelled `{label}`: give each a distinct `label`",
                j + 1
            );
        }
        let setup = scenario
            .setup()
            .map_err(|e| err!("{what} (`{label}`): {e}"))?;
        let units = setup.controller.gain_units();
        cases.push(ControllerCase {
            name: setup.controller.name().to_string(),
            gain_units: (units.0.to_string(), units.1.to_string()),
            label,
            table,
            scenario,
            resolved,
        });
    }
    Ok(cases)
}

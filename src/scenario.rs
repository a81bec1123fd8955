//! A scenario: everything one simulated run needs, read from a TOML file
//! whose every section and key is optional. What a file leaves out takes the
//! value of the default experiment (the paper's, `scenarios/paper.toml`,
//! embedded in the binary).
//!
//! ```
//! use spw::scenario::Scenario;
//!
//! // A file's text (every key optional), on top of the paper's experiment.
//! let mut s = Scenario::from_toml_str("[sim]\nduration = 0.2\n", ".".as_ref())?;
//! s.set("plant.platform_mass", 0.06.into())?; // a typed key, validated
//! let out = s.run(&mut |_fraction| {})?;
//! assert!(out.metrics.completed && out.result.rows.len() == 201);
//! // The resolved scenario reproduces the run when read back.
//! let again = Scenario::from_toml_str(&s.to_toml_string()?, ".".as_ref())?;
//! assert_eq!(again.run(&mut |_| {})?.result.rows, out.result.rows);
//! # Ok::<(), spw::Error>(())
//! ```

use std::path::{Path, PathBuf};
use std::sync::{Arc, mpsc};
use std::time::Instant;

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use toml::{Table, Value};

use crate::control::Controller;
use crate::control::config::{BuildContext, ControllerConfig};
use crate::dynamics::{Dynamics, FullModel, LumpedModel, LumpedVariant, ModelKind};
use crate::error::{Error, Result};
use crate::mechanism::{Mechanism, MechanismConfig};
use crate::sim::integrator::RK4_STABILITY_LIMIT;
use crate::sim::{
    Disturbance, Friction, IntegratorConfig, LogRow, Metrics, Plant, SimResult, SimSettings,
    Simulation, Step, control_periods, fmt_number, simulate,
};
use crate::trajectory::JointTrajectory;
use crate::trajectory::{Prefetched, TrajectoryConfig, check_trajectory};

/// Sampling step of the pre-run check of the reference, s. Coarser than the
/// control period so that thousands of runs of a study do not each pay for a
/// full pass; anything that falls between two samples still stops the run
/// at the moment it happens.
const REFERENCE_CHECK_STEP: f64 = 0.01;

/// The default experiment, as shipped in `scenarios/paper.toml`.
pub const PAPER_SCENARIO: &str = include_str!("../scenarios/paper.toml");

const SECTIONS: [&str; 8] = [
    "mechanism",
    "plant",
    "estimate",
    "trajectory",
    "controller",
    "sim",
    "output",
    "description",
];

/// The real machine: differences from `[mechanism]`, friction, disturbance.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PlantSection {
    /// `[mechanism]` keys whose value differs in the real machine (and its payload).
    pub overrides: MechanismConfig,
    pub friction: Friction,
    pub disturbance: Disturbance,
}

/// What the controller believes.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EstimateSection {
    pub model: ModelKind,
    /// For the lumped model: the paper's velocity products or the energy-consistent ones.
    pub variant: LumpedVariantName,
    /// `[mechanism]` keys whose value the controller gets wrong.
    pub overrides: MechanismConfig,
}

/// The name of a [`LumpedVariant`] in a scenario file.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum LumpedVariantName {
    #[default]
    Paper,
    Consistent,
}

/// `[output]`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputSettings {
    /// Write the figures (PNG and SVG).
    pub figures: bool,
    /// Output folder; default `out/<name>`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dir: Option<PathBuf>,
}

impl Default for OutputSettings {
    fn default() -> Self {
        OutputSettings {
            figures: true,
            dir: None,
        }
    }
}

/// A complete, validated description of one run.
#[derive(Clone, Debug)]
pub struct Scenario {
    pub name: String,
    pub description: Option<String>,
    pub mechanism: MechanismConfig,
    pub plant: PlantSection,
    pub estimate: EstimateSection,
    pub trajectory: TrajectoryConfig,
    pub controller: ControllerConfig,
    pub sim: SimSettings,
    pub output: OutputSettings,
    /// Folder against which relative paths in the file (CSV, .fis) are resolved.
    pub base_dir: PathBuf,
}

/// A scenario turned into the objects a run needs.
pub struct Setup {
    pub plant: Plant,
    pub estimate: Arc<dyn Dynamics>,
    pub trajectory: Box<dyn JointTrajectory>,
    pub controller: Box<dyn Controller>,
    pub settings: SimSettings,
}

/// A finished run with its metrics.
pub struct RunOutput {
    pub result: SimResult,
    pub metrics: Metrics,
    /// The controller's name.
    pub controller: String,
    /// Units of its reported gains `(K_P, K_D)`.
    pub gain_units: (&'static str, &'static str),
}

impl Default for Scenario {
    fn default() -> Self {
        Scenario::from_toml_str(PAPER_SCENARIO, Path::new("."))
            .expect("the embedded paper scenario is valid")
    }
}

/// Rows per chunk that [`StartedRun::run_overlapped`] hands to the other
/// thread: small enough that the last one (formatted after the loop ends)
/// costs little, large enough that waking the thread is rare.
const CHUNK_ROWS: usize = 128;

/// What takes a run's log as [`StartedRun::run_overlapped`] writes it: on
/// another thread, every row once, in order, in chunks. A sink that fails
/// keeps its error for its caller: the run goes on.
pub trait RowSink: Send {
    fn rows(&mut self, chunk: &[LogRow]);
}

/// The reference of a [`StartedRun`]: shared by the loop, which reads it,
/// and the thread that fills its table.
type SharedReference = Arc<Prefetched<Box<dyn JointTrajectory>>>;

/// A run whose scenario has passed every check that comes before the first
/// step ([`Scenario::start`]).
pub struct StartedRun {
    sim: Simulation<Box<Plant>, Box<dyn Controller>, SharedReference>,
    reference: SharedReference,
    settling_band: f64,
}

impl StartedRun {
    /// Runs to the end on this thread, the same steps as [`Scenario::run`]
    /// (so the same result, bit for bit), while a second thread first
    /// computes the reference at the sampling instants ahead of the loop
    /// ([`Prefetched`]) and then hands the log to `sink` in chunks of
    /// [`CHUNK_ROWS`] as the loop logs them, keeping the rows for the result.
    /// On two cores the loop then pays for neither: what `spw simulate`
    /// uses to format `timeseries.csv` while the wrist is simulated.
    /// `progress` gets the fraction done, as in [`Scenario::run`].
    pub fn run_overlapped(
        self,
        progress: &mut dyn FnMut(f64),
        sink: &mut dyn RowSink,
    ) -> RunOutput {
        let StartedRun {
            mut sim,
            reference,
            settling_band,
        } = self;
        let rows_expected = sim.control_steps();
        let (full, to_format) = mpsc::channel::<Vec<LogRow>>();
        let (recycle, emptied) = mpsc::channel::<Vec<LogRow>>();
        let start = Instant::now();
        let (rows, elapsed) = std::thread::scope(|s| {
            let reference = &reference;
            let worker = s.spawn(move || {
                reference.fill();
                let mut rows = Vec::with_capacity(rows_expected);
                for mut chunk in to_format {
                    sink.rows(&chunk);
                    rows.extend_from_slice(&chunk);
                    chunk.clear();
                    // The loop may have ended and stopped taking chunks back.
                    let _ = recycle.send(chunk);
                }
                rows
            });
            // The loop of `simulate`, its progress calls included.
            let periods = rows_expected - 1;
            let report_every = (periods / 100).max(1);
            let mut chunk = Vec::with_capacity(CHUNK_ROWS);
            let mut k = 0;
            while let Step::Row(row) = sim.step() {
                chunk.push(row);
                if chunk.len() == CHUNK_ROWS {
                    let next = emptied
                        .try_recv()
                        .unwrap_or_else(|_| Vec::with_capacity(CHUNK_ROWS));
                    // A worker that is gone has panicked: join says so below.
                    let _ = full.send(std::mem::replace(&mut chunk, next));
                }
                if k % report_every == 0 && k < periods && !sim.is_done() {
                    progress(k as f64 / periods as f64);
                }
                k += 1;
            }
            progress(1.0);
            let elapsed = start.elapsed().as_secs_f64();
            reference.stop();
            if !chunk.is_empty() {
                let _ = full.send(chunk);
            }
            drop(full);
            let rows = worker
                .join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
            (rows, elapsed)
        });
        let controller = sim.controller().name().to_string();
        let gain_units = sim.controller().gain_units();
        let result = sim.into_result(rows);
        let metrics = Metrics::from_result(&result, settling_band, elapsed);
        RunOutput {
            result,
            metrics,
            controller,
            gain_units,
        }
    }
}

/// Merges `over` into `base`, key by key; a table whose `kind` changes is
/// replaced whole (the rule of scenario files, and of studies' overrides).
pub fn merge_tables(base: &mut Table, over: &Table) {
    for (key, value) in over {
        match (base.get_mut(key), value) {
            (Some(Value::Table(b)), Value::Table(o)) => {
                let kind_changes =
                    matches!((b.get("kind"), o.get("kind")), (Some(x), Some(y)) if x != y);
                if kind_changes {
                    base.insert(key.clone(), value.clone());
                } else {
                    merge_tables(b, o);
                }
            }
            _ => {
                base.insert(key.clone(), value.clone());
            }
        }
    }
}

/// Deserialises `table[key]` (an empty table if absent); errors name the
/// section as `[label]`.
fn section<T: for<'de> Deserialize<'de>>(table: &Table, key: &str, label: &str) -> Result<T> {
    let value = table
        .get(key)
        .cloned()
        .unwrap_or(Value::Table(Table::new()));
    value
        .try_into()
        .map_err(|e: toml::de::Error| Error::InvalidInput(format!("[{label}]: {}", e.message())))
}

/// What a key takes, in words, for the keys whose serde expectation
/// (`f64`, `u64`, a length) would not tell a user what to write.
const EXPECTED: [(&str, &str); 12] = [
    ("sim.control_rate", "a number of control steps per second"),
    ("sim.duration", "a number of seconds"),
    (
        "sim.torque_limit",
        "an array of 3 torque limits in N m, one per joint",
    ),
    (
        "sim.initial_offset",
        "an array of 3 joint offsets in rad, one per joint",
    ),
    ("sim.settling_band", "a task-error band in m"),
    ("sim.max_joint_rate", "a joint rate in rad/s"),
    ("sim.max_reference_cond", "a condition number"),
    (
        "sim.sensors.encoder_counts",
        "a whole number of encoder counts per revolution, at least 0",
    ),
    ("sim.sensors.seed", "a whole number"),
    (
        "controller.kp",
        "a gain: a number, or an array of 3 numbers (one per joint)",
    ),
    (
        "controller.kd",
        "a gain: a number, or an array of 3 numbers (one per joint)",
    ),
    (
        "plant.friction.viscous",
        "a number, or an array of 3 numbers (one per joint)",
    ),
];

/// At most this many characters of a value in a message.
const EXCERPT: usize = 60;

/// A value as a message shows it: its type in words and a short excerpt.
fn describe(v: &Value) -> String {
    let text = match v {
        Value::String(s) => format!("the string {:?}", s),
        Value::Integer(i) => format!("the integer {i}"),
        Value::Float(x) => format!("the number {x}"),
        Value::Boolean(b) => format!("the boolean {b}"),
        Value::Datetime(d) => format!("the date {d}"),
        Value::Array(a) => format!("an array of {} value(s) {v}", a.len()),
        Value::Table(_) => format!("a table {v}"),
    };
    excerpt(&text)
}

/// `text` cut to a short excerpt (`EXCERPT` characters, marked with an ellipsis).
pub fn excerpt(text: &str) -> String {
    if text.chars().count() <= EXCERPT {
        return text.to_string();
    }
    let cut: String = text.chars().take(EXCERPT).collect();
    format!("{cut}... ({} characters in all)", text.chars().count())
}

/// The leaf key paths of a table (`a.b.c` for nested tables), in order.
fn leaves(t: &Table, prefix: &str, out: &mut Vec<(String, Value)>) {
    for (k, v) in t {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            Value::Table(sub) if !sub.is_empty() => leaves(sub, &path, out),
            _ => out.push((path, v.clone())),
        }
    }
}

/// The 1-based line of the key at a dotted path in `text`, if the text sets it.
fn line_of(text: &str, path: &str) -> Option<usize> {
    use toml::de::{DeTable, DeValue};
    let root = DeTable::parse(text).ok()?;
    let mut table: &DeTable = root.get_ref();
    let parts: Vec<&str> = path.split('.').collect();
    for (i, part) in parts.iter().enumerate() {
        let (key, value) = table.iter().find(|(k, _)| k.get_ref() == part)?;
        if i + 1 == parts.len() {
            let at = key.span().start;
            return Some(text[..at.min(text.len())].matches('\n').count() + 1);
        }
        match value.get_ref() {
            DeValue::Table(t) => table = t,
            _ => return None,
        }
    }
    None
}

/// Finds the key of the user's `[key]` table that makes the section fail,
/// and says what it takes and what it got, at which line of `text`.
fn key_error<T: for<'de> Deserialize<'de>>(
    text: &str,
    user: &Table,
    defaults: &Table,
    key: &str,
    fallback: Error,
) -> Error {
    let Some(Value::Table(mine)) = user.get(key) else {
        return fallback;
    };
    let mut found = Vec::new();
    leaves(mine, "", &mut found);
    for (path, value) in found {
        // The default section with only this key of the user's (the default
        // of the user's `kind` when it changes the kind).
        let mut alone = defaults
            .get(key)
            .and_then(Value::as_table)
            .cloned()
            .unwrap_or_default();
        if let Some(kind) = mine.get("kind")
            && alone.get("kind") != Some(kind)
        {
            alone = Table::from_iter([("kind".to_string(), kind.clone())]);
        }
        if set_path(&mut alone, &path, value.clone()).is_err() {
            continue;
        }
        let Err(e) = Value::Table(alone).try_into::<T>() else {
            continue;
        };
        let full = format!("{key}.{path}");
        let serde = e.message().to_string();
        let expected = EXPECTED
            .iter()
            .find(|(k, _)| *k == full)
            .map(|(_, what)| what.to_string())
            .or_else(|| {
                serde
                    .split_once(", expected ")
                    .map(|(_, what)| what.trim().to_string())
            });
        let what = match (serde.strip_prefix("unknown field "), expected) {
            (Some(rest), _) => {
                let known = rest.split_once(", expected one of ").map_or("", |(_, k)| k);
                format!("unknown key (the keys here are {})", known.replace('`', ""))
            }
            (None, Some(what)) => format!("expected {what}, got {}", describe(&value)),
            (None, None) => excerpt(&serde),
        };
        let line = line_of(text, &full).map_or(String::new(), |n| format!("line {n}: "));
        return Error::InvalidInput(format!("{line}{full}: {what}"));
    }
    fallback
}

/// The wrist of a scenario file: its `[mechanism]` table on top of the
/// paper's geometry (the file's other sections are not read). What the
/// kinematic commands take as `--mechanism FILE`.
pub fn mechanism_from_file(path: &Path) -> Result<Mechanism> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io("reading", path, e))?;
    let user: Table = toml::from_str(&text)
        .map_err(|e| Error::InvalidInput(format!("parsing {}: {e}", path.display())))?;
    let config: MechanismConfig = section(&user, "mechanism", "mechanism")
        .map_err(|e| key_error::<MechanismConfig>(&text, &user, &Table::new(), "mechanism", e))
        .map_err(|e| Error::InvalidInput(format!("{} {e}", path.display())))?;
    config
        .build()
        .map_err(|e| e.context(format!("{}: [mechanism]", path.display())))
}

/// Splits `extra` keys out of a table, deserialising the rest as mechanism keys.
fn mechanism_overrides(
    table: &Table,
    name: &str,
    extra: &[&str],
) -> Result<(MechanismConfig, Table)> {
    let mut rest = table
        .get(name)
        .and_then(Value::as_table)
        .cloned()
        .unwrap_or_default();
    let mut taken = Table::new();
    for key in extra {
        if let Some(v) = rest.remove(*key) {
            taken.insert(key.to_string(), v);
        }
    }
    let overrides: MechanismConfig = Value::Table(rest)
        .try_into()
        .map_err(|e: toml::de::Error| Error::InvalidInput(format!("[{name}]: {}", e.message())))?;
    Ok((overrides, taken))
}

impl Scenario {
    /// Reads a scenario file; relative paths in it are resolved against its
    /// folder; an error names the file, the line and the key.
    ///
    /// ```
    /// let e = spw::scenario::Scenario::from_file("no/such.toml".as_ref()).unwrap_err();
    /// assert!(matches!(e.root(), spw::Error::Io { .. }));
    /// ```
    pub fn from_file(path: &Path) -> Result<Scenario> {
        let text =
            std::fs::read_to_string(path).map_err(|e| Error::io("reading scenario", path, e))?;
        let base = path
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned());
        Scenario::parse(&text, base, stem.as_deref()).map_err(|e| match e {
            // `line N: key: ...` reads as `file line N: key: ...`.
            Error::InvalidInput(m) if m.starts_with("line ") => {
                Error::InvalidInput(format!("{} {m}", path.display()))
            }
            e => Error::InvalidInput(format!("{}: {e}", path.display())),
        })
    }

    /// Parses a scenario from TOML text, on top of the default experiment
    /// (a text without `name` takes the default's).
    pub fn from_toml_str(text: &str, base_dir: &Path) -> Result<Scenario> {
        Scenario::parse(text, base_dir, None)
    }

    fn parse(text: &str, base_dir: &Path, fallback_name: Option<&str>) -> Result<Scenario> {
        let user: Table = toml::from_str(text)
            .map_err(|e| Error::InvalidInput(format!("not a valid TOML scenario: {e}")))?;
        for key in user.keys() {
            if key != "name" && !SECTIONS.contains(&key.as_str()) {
                return Err(Error::InvalidInput(format!(
                    "unknown section or key `{key}` (known: name, description, [mechanism], [plant], [estimate], \
                     [trajectory], [controller], [sim], [output])"
                )));
            }
        }
        let defaults: Table =
            toml::from_str(PAPER_SCENARIO).expect("the embedded paper scenario parses");
        let mut table = defaults.clone();
        if let (Some(name), false) = (fallback_name, user.contains_key("name")) {
            table.insert("name".into(), Value::String(name.to_string()));
        }
        merge_tables(&mut table, &user);
        let name = match table.get("name") {
            None => "scenario".to_string(),
            Some(Value::String(s)) if valid_name(s) => s.clone(),
            Some(other) => {
                return Err(Error::invalid(
                    "name",
                    other,
                    "must be a non-empty string of letters, digits, '-', '_' or '.' (it names the output folder)",
                ));
            }
        };
        let description = match table.get("description") {
            None => None,
            Some(Value::String(s)) => Some(s.clone()),
            Some(other) => return Err(Error::invalid("description", other, "must be a string")),
        };
        if let Some(Value::Table(c)) = user.get("controller") {
            crate::control::config::check_renamed_keys(c, "controller")?;
        }
        let mechanism: MechanismConfig = section(&table, "mechanism", "mechanism")?;
        let (plant_overrides, plant_extra) =
            mechanism_overrides(&table, "plant", &["friction", "disturbance"])?;
        let plant = PlantSection {
            overrides: plant_overrides,
            friction: section(&plant_extra, "friction", "plant.friction")?,
            disturbance: section(&plant_extra, "disturbance", "plant.disturbance")?,
        };
        let (estimate_overrides, estimate_extra) =
            mechanism_overrides(&table, "estimate", &["model", "variant"])?;
        let model = match estimate_extra.get("model") {
            None => ModelKind::Lumped,
            Some(v) => v.clone().try_into().map_err(|_| {
                Error::invalid("estimate.model", v, "must be \"lumped\" or \"full\"")
            })?,
        };
        let variant = match estimate_extra.get("variant") {
            None => LumpedVariantName::Paper,
            Some(v) => v.clone().try_into().map_err(|_| {
                Error::invalid("estimate.variant", v, "must be \"paper\" or \"consistent\"")
            })?,
        };
        if estimate_overrides.has_payload_keys() {
            return Err(Error::InvalidInput(
                "[estimate]: the estimate has no payload (payload_mass, payload_offset, payload_inertia belong in [plant])"
                    .into(),
            ));
        }
        let scenario = Scenario {
            name,
            description,
            mechanism,
            plant,
            estimate: EstimateSection {
                model,
                variant,
                overrides: estimate_overrides,
            },
            trajectory: section(&table, "trajectory", "trajectory")?,
            controller: section(&table, "controller", "controller").map_err(|e| {
                key_error::<ControllerConfig>(text, &user, &defaults, "controller", e)
            })?,
            sim: section(&table, "sim", "sim")
                .map_err(|e| key_error::<SimSettings>(text, &user, &defaults, "sim", e))?,
            output: section(&table, "output", "output")?,
            base_dir: base_dir.to_path_buf(),
        };
        scenario.validate()?;
        Ok(scenario)
    }

    /// Checks every value that can be checked without running.
    pub fn validate(&self) -> Result<()> {
        self.sim.validate()?;
        self.trajectory.validate()?;
        self.controller.validate()?;
        self.plant.friction.validate()?;
        self.plant.disturbance.validate()?;
        self.nominal_mechanism()
            .map_err(|e| Error::InvalidInput(format!("[mechanism]: {e}")))?;
        self.plant_mechanism()
            .map_err(|e| Error::InvalidInput(format!("[plant]: {e}")))?;
        self.estimate_mechanism()
            .map_err(|e| Error::InvalidInput(format!("[estimate]: {e}")))?;
        Ok(())
    }

    /// The mechanism as designed (`[mechanism]`, without payload).
    pub fn nominal_mechanism(&self) -> Result<Mechanism> {
        self.mechanism.build()
    }

    /// The real machine: `[mechanism]` with the `[plant]` overrides.
    pub fn plant_mechanism(&self) -> Result<Mechanism> {
        self.mechanism.overlay(&self.plant.overrides).build()
    }

    /// What the controller believes: `[mechanism]` with the `[estimate]` overrides.
    pub fn estimate_mechanism(&self) -> Result<Mechanism> {
        let mut m = self.mechanism.overlay(&self.estimate.overrides);
        m.payload_mass = None;
        m.payload_offset = None;
        m.payload_inertia = None;
        m.build()
    }

    /// The estimate model the controller uses.
    pub fn estimate_model(&self) -> Result<Arc<dyn Dynamics>> {
        let mech = self.estimate_mechanism()?;
        Ok(match self.estimate.model {
            ModelKind::Full => Arc::new(FullModel::new(mech)),
            ModelKind::Lumped => {
                let v = match self.estimate.variant {
                    LumpedVariantName::Paper => LumpedVariant::Paper,
                    LumpedVariantName::Consistent => LumpedVariant::Consistent,
                };
                Arc::new(LumpedModel::with_variant(mech, v)?)
            }
        })
    }

    /// Builds the plant, the estimate, the reference and the controller: the
    /// parts of a [`crate::sim::Simulation`] for a caller that owns the loop.
    ///
    /// ```
    /// use spw::scenario::Scenario;
    /// use spw::sim::{Simulation, Step};
    ///
    /// let s = Scenario::from_toml_str("[sim]\nduration = 0.05\n", ".".as_ref())?;
    /// let mut setup = s.setup()?;
    /// let mut sim = Simulation::new(
    ///     &setup.plant,
    ///     setup.controller.as_mut(),
    ///     setup.trajectory.as_ref(),
    ///     &setup.settings,
    /// )?;
    /// let mut rows = 0;
    /// while let Step::Row(_) = sim.step() {
    ///     rows += 1;
    /// }
    /// assert_eq!(rows, 51); // t = 0, 1 ms, ..., 50 ms
    /// # Ok::<(), spw::Error>(())
    /// ```
    pub fn setup(&self) -> Result<Setup> {
        let plant = Plant::new(
            FullModel::new(self.plant_mechanism()?),
            self.plant.friction,
            self.plant.disturbance,
        )?;
        let estimate = self.estimate_model()?;
        // The reference is planned on the nominal mechanism: what the designer
        // knows. A reference that leaves the workspace or nears a singularity
        // is refused before the run, with the time and the measure.
        let nominal = self.nominal_mechanism()?;
        let trajectory = self.trajectory.build(&nominal, &self.base_dir)?;
        check_trajectory(
            &nominal,
            trajectory.as_ref(),
            REFERENCE_CHECK_STEP.max(1.0 / self.sim.control_rate),
            self.sim.max_reference_cond,
        )
        .map_err(|e| {
            Error::InvalidInput(format!(
                "[trajectory]: the reference fails its pre-run check {e}"
            ))
        })?;
        let controller =
            self.build_controller(estimate.clone(), &self.base_dir, Some(trajectory.as_ref()))?;
        Ok(Setup {
            plant,
            estimate,
            trajectory,
            controller,
            settings: self.sim.clone(),
        })
    }

    /// The scenario's controller, built knowing its loop: the actuators'
    /// limit (the integral action's anti-windup), the control period and,
    /// when given, the reference (the adaptation's stability bound along it).
    /// `base_dir` resolves the controller's files (`.fis`); the FMU passes its
    /// resources folder.
    pub fn build_controller(
        &self,
        estimate: Arc<dyn Dynamics>,
        base_dir: &Path,
        reference: Option<&dyn JointTrajectory>,
    ) -> Result<Box<dyn Controller>> {
        let context = BuildContext {
            torque_limit: Some(Vector3::from(self.sim.torque_limit)),
            control_period: Some(1.0 / self.sim.control_rate),
            reference,
        };
        self.controller.build_in(estimate, base_dir, &context)
    }

    /// The largest RK4 step that stays inside RK4's stability region for the
    /// plant's friction along the reference, s: `RK4_STABILITY_LIMIT / lambda`
    /// with `lambda` the largest friction damping rate
    /// ([`Friction::damping_rate`]) at the reference's poses, sampled as the
    /// pre-run check samples them. `None` without friction. The plant's own
    /// masses count (payload, model error), not the estimate's.
    pub fn rk4_friction_step_limit(&self) -> Result<Option<f64>> {
        let friction = self.plant.friction;
        if friction.is_zero() {
            return Ok(None);
        }
        let model = FullModel::new(self.plant_mechanism()?);
        let trajectory = self
            .trajectory
            .build(&self.nominal_mechanism()?, &self.base_dir)?;
        let step = REFERENCE_CHECK_STEP.max(1.0 / self.sim.control_rate);
        let end = trajectory.duration();
        // At most 10,000 poses: a day-long reference is sampled more coarsely.
        let n = ((end / step).ceil() as usize).clamp(1, 10_000);
        let mut rate = 0.0f64;
        for k in 0..=n {
            let q = trajectory.joint_point(end * k as f64 / n as f64)?.q;
            rate = rate.max(friction.damping_rate(&model.mass_matrix(&q)?)?);
        }
        Ok((rate > 0.0).then(|| RK4_STABILITY_LIMIT / rate))
    }

    /// What may make this scenario's numbers mean less than they seem, for the
    /// caller to show before the run; the run itself goes ahead. Today one
    /// check: an RK4 step (`min(step, control period)`) outside RK4's
    /// stability region for the plant's Coulomb or viscous friction, where
    /// the integration rings at every velocity reversal (docs/simulation.md
    /// measures 1.6e-4 rad of error for RK4 at 1 ms with `coulomb = 0.005` on
    /// the paper's path, and 1.3e-12 rad for Dormand-Prince at 1e-10).
    /// Dormand-Prince controls its error and gets no warning.
    pub fn warnings(&self) -> Result<Vec<String>> {
        let mut warnings = Vec::new();
        if let IntegratorConfig::Rk4 { step } = self.sim.integrator {
            let h = step.min(1.0 / self.sim.control_rate);
            if let Some(limit) = self.rk4_friction_step_limit()?
                && h > limit
            {
                let period = 1.0 / self.sim.control_rate;
                warnings.push(format!(
                    "sim.integrator.step = {} s is outside RK4's stability region for the \
                     plant's friction: near zero joint rate, plant.friction (viscous + coulomb / \
                     smoothing_velocity) damps the wrist at up to {:.3e} 1/s, and RK4 needs step \
                     times that rate below {RK4_STABILITY_LIMIT}, so the run rings at every \
                     velocity reversal. Use sim.integrator.step <= {:.2e} s, or kind = \
                     \"dormand_prince\" with rtol = atol = 1e-10 and max_step = {} \
                     (docs/simulation.md, or measure with `spw bench integrators`)",
                    fmt_number(h),
                    RK4_STABILITY_LIMIT / limit,
                    // Rounded down to a step that divides the control period.
                    period / (period / limit).ceil(),
                    fmt_number(period),
                ));
            }
        }
        Ok(warnings)
    }

    /// Runs the scenario, timing it; `progress` gets the fraction done.
    /// A run that stops early (divergence, singularity, left workspace) is
    /// an `Ok` with [`crate::sim::Outcome::Stopped`] and the log so far; an
    /// `Err` is a scenario that cannot start.
    ///
    /// ```
    /// use spw::scenario::Scenario;
    ///
    /// let s = Scenario::from_toml_str("[sim]\nduration = 0.1\n", ".".as_ref())?;
    /// let out = s.run(&mut |_| {})?;
    /// println!("RMS task error {:.4} mm", out.metrics.rms_task_error * 1e3);
    /// # Ok::<(), spw::Error>(())
    /// ```
    pub fn run(&self, progress: &mut dyn FnMut(f64)) -> Result<RunOutput> {
        let mut setup = self.setup()?;
        let start = Instant::now();
        let result = simulate(
            &setup.plant,
            setup.controller.as_mut(),
            setup.trajectory.as_ref(),
            &setup.settings,
            progress,
        )?;
        let elapsed = start.elapsed().as_secs_f64();
        let metrics = Metrics::from_result(&result, self.sim.settling_band, elapsed);
        Ok(RunOutput {
            result,
            metrics,
            controller: setup.controller.name().to_string(),
            gain_units: setup.controller.gain_units(),
        })
    }

    /// Starts the scenario's run: [`Self::setup`] and [`Simulation::new`],
    /// so that every error of a scenario that cannot start comes here (the
    /// errors of [`Self::run`]); [`StartedRun::run_overlapped`] then runs
    /// it with its log handed to another thread as it grows.
    pub fn start(&self) -> Result<StartedRun> {
        let setup = self.setup()?;
        let settings = setup.settings.clone();
        let period = 1.0 / settings.control_rate;
        let duration = settings
            .duration
            .unwrap_or_else(|| setup.trajectory.duration());
        // The rows of a complete run; a size past the bound (or a setting
        // that gives none) gets no table here and its error from
        // Simulation::new just below.
        let instants = control_periods(duration, settings.control_rate).map_or(0, |n| n + 1);
        let reference = Arc::new(Prefetched::new(setup.trajectory, period, instants));
        let sim = Simulation::new(
            Box::new(setup.plant),
            setup.controller,
            reference.clone(),
            &settings,
        )?;
        Ok(StartedRun {
            sim,
            reference,
            settling_band: self.sim.settling_band,
        })
    }

    /// The fully resolved scenario as TOML: every default written out, so
    /// that reading it back reproduces the run.
    pub fn to_toml_string(&self) -> Result<String> {
        let mut t = Table::new();
        t.insert("name".into(), Value::String(self.name.clone()));
        if let Some(d) = &self.description {
            t.insert("description".into(), Value::String(d.clone()));
        }
        let nominal = self.nominal_mechanism()?;
        // A payload written in [mechanism] stays there: the plant inherits it.
        let mech = MechanismConfig::from_params(nominal.params());
        t.insert("mechanism".into(), to_value("mechanism", &mech)?);
        let mut plant = match to_value("plant", &self.plant.overrides)? {
            Value::Table(t) => t,
            _ => Table::new(),
        };
        plant.insert(
            "friction".into(),
            to_value("plant.friction", &self.plant.friction)?,
        );
        plant.insert(
            "disturbance".into(),
            to_value("plant.disturbance", &self.plant.disturbance)?,
        );
        t.insert("plant".into(), Value::Table(plant));
        let mut estimate = match to_value("estimate", &self.estimate.overrides)? {
            Value::Table(t) => t,
            _ => Table::new(),
        };
        estimate.insert("model".into(), to_value("estimate", &self.estimate.model)?);
        estimate.insert(
            "variant".into(),
            to_value("estimate", &self.estimate.variant)?,
        );
        t.insert("estimate".into(), Value::Table(estimate));
        t.insert(
            "trajectory".into(),
            to_value("trajectory", &self.trajectory)?,
        );
        t.insert(
            "controller".into(),
            to_value("controller", &self.controller)?,
        );
        let mut sim = self.sim.clone();
        if sim.duration.is_none() {
            sim.duration = Some(self.trajectory.build(&nominal, &self.base_dir)?.duration());
        }
        t.insert("sim".into(), to_value("sim", &sim)?);
        t.insert("output".into(), to_value("output", &self.output)?);
        toml::to_string(&t)
            .map_err(|e| Error::InvalidInput(format!("cannot write the scenario: {e}")))
    }

    /// The fully resolved scenario as a TOML table (what [`Self::to_toml_string`] writes).
    pub fn resolved_table(&self) -> Result<Table> {
        toml::from_str(&self.to_toml_string()?)
            .map_err(|e| Error::InvalidInput(format!("cannot re-read the scenario: {e}")))
    }

    /// A scenario from a complete or partial table, on top of the default experiment.
    pub fn from_table(table: &Table, base_dir: &Path) -> Result<Scenario> {
        let text = toml::to_string(table)
            .map_err(|e| Error::InvalidInput(format!("cannot write the scenario: {e}")))?;
        Scenario::from_toml_str(&text, base_dir)
    }

    /// This scenario with some keys set by dotted path (`"plant.platform_mass"`,
    /// `"controller.kp"`, `"sim.sensors.angle_noise"`), validated again: each
    /// key by [`Self::set`], a whole section given as a table through the
    /// scenario's TOML form (merged on top of the default experiment, as a
    /// file's section is).
    ///
    /// ```
    /// use spw::scenario::Scenario;
    ///
    /// let heavy = Scenario::default().with_overrides(&[
    ///     ("plant.payload_mass".into(), 0.02.into()),
    ///     ("sim.duration".into(), 1.0.into()),
    /// ])?;
    /// assert_eq!(heavy.sim.duration, Some(1.0));
    /// # Ok::<(), spw::Error>(())
    /// ```
    pub fn with_overrides(&self, overrides: &[(String, Value)]) -> Result<Scenario> {
        let mut out = self.clone();
        let (whole, keys): (Vec<_>, Vec<_>) = overrides
            .iter()
            .partition(|(path, _)| !path.contains('.') && SECTIONS.contains(&path.as_str()));
        if !whole.is_empty() {
            let mut table = out.resolved_table()?;
            for (path, value) in whole {
                set_path(&mut table, path, value.clone())?;
            }
            out = Scenario::from_table(&table, &self.base_dir)?;
        }
        for (path, value) in keys {
            out.set_key(path, value.clone())?;
        }
        out.validate()?;
        Ok(out)
    }

    /// Sets one key by dotted path on the typed scenario (no TOML text is
    /// written or read), then validates the whole scenario; on an error the
    /// scenario is unchanged. Setting `kind` of `[controller]` or
    /// `[trajectory]` starts that section afresh from the new kind's
    /// defaults. What the scenario derives (link inertias from masses, the
    /// run's duration from the reference) is fixed at its current value
    /// first, so a set key means what the same edit of the resolved
    /// `scenario.toml` of a run means. What studies and tuning use for every
    /// run.
    ///
    /// ```
    /// use spw::scenario::Scenario;
    ///
    /// let mut s = Scenario::default();
    /// s.set("plant.platform_mass", 0.06.into())?;
    /// s.set("controller.kind", "computed_torque".into())?;
    /// s.set("controller.kp", toml::Value::Array(vec![300.0.into(); 3]))?;
    /// assert!(s.to_toml_string()?.contains("kp = [300.0, 300.0, 300.0]"));
    /// let e = s.set("controller.kpp", 1.0.into()).unwrap_err();
    /// assert!(e.to_string().starts_with("controller.kpp: unknown key"), "{e}");
    /// # Ok::<(), spw::Error>(())
    /// ```
    pub fn set(&mut self, path: &str, value: Value) -> Result<()> {
        let mut next = self.clone();
        next.set_key(path, value)?;
        next.validate()?;
        *self = next;
        Ok(())
    }

    /// [`Self::set`] without the validation of the whole scenario.
    fn set_key(&mut self, path: &str, value: Value) -> Result<()> {
        // What the scenario derives is fixed first, as the resolved file
        // writes it out (see `to_toml_string`): a new mass keeps the link
        // inertias, a new reference keeps the run's duration. A set key then
        // means what the same edit of the run's `scenario.toml` means, and a
        // study's runs do not depend on how their keys were set.
        let nominal = self.nominal_mechanism()?;
        self.mechanism = MechanismConfig::from_params(nominal.params());
        if self.sim.duration.is_none() {
            self.sim.duration = Some(self.trajectory.build(&nominal, &self.base_dir)?.duration());
        }
        let (head, rest) = match path.split_once('.') {
            Some((h, r)) => (h, Some(r)),
            None => (path, None),
        };
        let rest = rest.filter(|r| !r.is_empty()).ok_or_else(|| match head {
            "name" | "description" => Error::InvalidInput(String::new()),
            _ => Error::InvalidInput(format!(
                "`{path}` is not a key path (use `section.key`, e.g. `sim.duration`)"
            )),
        });
        match (head, rest) {
            ("name", _) => match &value {
                Value::String(s) if valid_name(s) => self.name = s.clone(),
                other => {
                    return Err(Error::invalid(
                        "name",
                        other,
                        "must be a non-empty string of letters, digits, '-', '_' or '.' (it names the output folder)",
                    ));
                }
            },
            ("description", _) => match value {
                Value::String(s) => self.description = Some(s),
                other => return Err(Error::invalid("description", other, "must be a string")),
            },
            (_, Err(e)) => return Err(e),
            ("mechanism", Ok(r)) => set_in(&mut self.mechanism, "mechanism", r, value)?,
            ("plant", Ok(r)) => match r.split_once('.') {
                Some(("friction", k)) => {
                    set_in(&mut self.plant.friction, "plant.friction", k, value)?
                }
                Some(("disturbance", k)) => {
                    set_in(&mut self.plant.disturbance, "plant.disturbance", k, value)?
                }
                _ if r == "friction" || r == "disturbance" => {
                    return Err(Error::InvalidInput(format!(
                        "`{path}` is a table: set its keys (`{path}.KEY`)"
                    )));
                }
                _ => set_in(&mut self.plant.overrides, "plant", r, value)?,
            },
            ("estimate", Ok("model")) => {
                self.estimate.model = value.clone().try_into().map_err(|_| {
                    Error::invalid("estimate.model", &value, "must be \"lumped\" or \"full\"")
                })?
            }
            ("estimate", Ok("variant")) => {
                self.estimate.variant = value.clone().try_into().map_err(|_| {
                    Error::invalid(
                        "estimate.variant",
                        &value,
                        "must be \"paper\" or \"consistent\"",
                    )
                })?
            }
            ("estimate", Ok(r)) => set_in(&mut self.estimate.overrides, "estimate", r, value)?,
            ("trajectory", Ok("kind")) => self.trajectory = fresh_kind("trajectory", value)?,
            ("trajectory", Ok(r)) => set_in(&mut self.trajectory, "trajectory", r, value)?,
            ("controller", Ok("kind")) => self.controller = fresh_kind("controller", value)?,
            ("controller", Ok(r)) => {
                let mut one = Table::new();
                set_path(&mut one, r, value.clone())?;
                crate::control::config::check_renamed_keys(&one, "controller")?;
                set_in(&mut self.controller, "controller", r, value)?
            }
            ("sim", Ok(r)) => set_in(&mut self.sim, "sim", r, value)?,
            ("output", Ok(r)) => set_in(&mut self.output, "output", r, value)?,
            _ => {
                return Err(Error::InvalidInput(format!(
                    "unknown section `{head}` in `{path}` (known: name, description, mechanism, plant, \
                     estimate, trajectory, controller, sim, output)"
                )));
            }
        }
        Ok(())
    }

    /// The output folder: `[output] dir`, else `out/<name>`.
    pub fn output_dir(&self) -> PathBuf {
        self.output
            .dir
            .clone()
            .unwrap_or_else(|| Path::new("out").join(&self.name))
    }
}

/// Sets `key` (a dotted path inside the section) of a typed section by way
/// of its serde form, and reads the section back; an error names
/// `section.key`, what it takes and what it got.
fn set_in<T: Serialize + for<'de> Deserialize<'de>>(
    target: &mut T,
    section: &str,
    key: &str,
    value: Value,
) -> Result<()> {
    let mut table = match to_value(section, &*target)? {
        Value::Table(t) => t,
        _ => Table::new(),
    };
    let current = table.clone();
    set_path(&mut table, key, value.clone())?;
    match Value::Table(table).try_into::<T>() {
        Ok(v) => {
            *target = v;
            Ok(())
        }
        Err(e) => {
            let mut mine = Table::new();
            set_path(&mut mine, key, value)?;
            let user = Table::from_iter([(section.to_string(), Value::Table(mine))]);
            let defaults = Table::from_iter([(section.to_string(), Value::Table(current))]);
            let fallback = Error::InvalidInput(format!("{section}.{key}: {}", e.message()));
            Err(key_error::<T>("", &user, &defaults, section, fallback))
        }
    }
}

/// A tagged section (`[controller]`, `[trajectory]`) of the kind `value`
/// names, with that kind's defaults.
fn fresh_kind<T: for<'de> Deserialize<'de>>(section: &str, value: Value) -> Result<T> {
    let table = Table::from_iter([("kind".to_string(), value.clone())]);
    Value::Table(table)
        .try_into()
        .map_err(|e: toml::de::Error| {
            Error::invalid(format!("{section}.kind"), &value, e.message())
        })
}

/// The value at a dotted path of a table, if any.
pub fn get_path<'a>(table: &'a Table, path: &str) -> Option<&'a Value> {
    let mut parts = path.split('.');
    let mut value = table.get(parts.next()?)?;
    for part in parts {
        value = value.as_table()?.get(part)?;
    }
    Some(value)
}

/// Sets the value at a dotted path, creating tables on the way.
pub fn set_path(table: &mut Table, path: &str, value: Value) -> Result<()> {
    let parts: Vec<&str> = path.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(Error::InvalidInput(format!(
            "`{path}` is not a valid dotted key path"
        )));
    }
    let (last, init) = parts.split_last().expect("split yields at least one part");
    let mut t = table;
    for part in init {
        let entry = t
            .entry(part.to_string())
            .or_insert_with(|| Value::Table(Table::new()));
        t = entry
            .as_table_mut()
            .ok_or_else(|| Error::InvalidInput(format!("`{path}`: `{part}` is not a table")))?;
    }
    t.insert(last.to_string(), value);
    Ok(())
}

fn valid_name(s: &str) -> bool {
    !s.is_empty()
        && s != "."
        && s != ".."
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c))
}

/// One piece of a scenario as a TOML value.
fn to_value<T: Serialize>(what: &str, v: &T) -> Result<Value> {
    Value::try_from(v).map_err(|e| Error::InvalidInput(format!("cannot write [{what}]: {e}")))
}

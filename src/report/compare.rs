//! One scenario under the four controllers of the paper's discussion, on the
//! same plant and reference: the traditional PID, computed-torque PD and fuzzy
//! computed-torque PD on the lumped estimate, and computed-torque PD on the
//! full model (the ideal case, whose joint error obeys eq. 28).
//!
//! ```
//! use spw::report::compare::{compare, variants};
//! use spw::scenario::Scenario;
//!
//! let base = Scenario::from_toml_str("[sim]\nduration = 0.01", std::path::Path::new("."))?;
//! let names: Vec<&str> = variants(&base)?.iter().map(|v| v.key).collect();
//! assert_eq!(names, ["pid", "ct_pd", "fuzzy_ct_pd", "ct_pd_full"]);
//! let comparison = compare(&base)?;
//! assert!(comparison.markdown().contains("| computed-torque PD, full model (ideal) |"));
//! let check = comparison.error_equation_check().expect("the ideal run is there");
//! assert!(check.deviation < check.initial_error);
//! # Ok::<(), spw::Error>(())
//! ```

use std::fmt::Write as _;
use std::path::Path;

use rayon::prelude::*;

use super::metrics::{METRICS, metric};
use crate::control::config::{ComputedTorqueConfig, ControllerConfig, FuzzyComputedTorqueConfig};
use crate::control::error_dynamics::pd_error_response;
use crate::dynamics::ModelKind;
use crate::error::{Context as _, IoContext as _, Result};
use crate::report::plot::save_figure;
use crate::scenario::{RunOutput, Scenario};
use crate::sim::LogRow;

/// One compared controller: its folder name, its label and its scenario.
#[derive(Clone, Debug)]
pub struct Variant {
    /// Folder name and `compare.csv` key (`pid`, `ct_pd`, `fuzzy_ct_pd`, `ct_pd_full`).
    pub key: &'static str,
    /// Human-readable label (tables, legends).
    pub label: &'static str,
    pub scenario: Scenario,
}

/// The four variants of `base`: the same plant, reference and settings, with
/// the controller and the estimate model changed. PD and fuzzy PD share the
/// base gains `kp`, `kd` of `base`'s controller (when it is one of them) so
/// that only the self-tuning differs; a controller of `base`'s own kind is
/// kept whole.
pub fn variants(base: &Scenario) -> Result<Vec<Variant>> {
    let pd_gains = match &base.controller {
        ControllerConfig::ComputedTorque(c) => Some((c.kp, c.kd)),
        ControllerConfig::FuzzyComputedTorque(c) => Some((c.kp, c.kd)),
        _ => None,
    };
    let pd = ControllerConfig::ComputedTorque(match pd_gains {
        Some((kp, kd)) => ComputedTorqueConfig {
            kp,
            kd,
            ..Default::default()
        },
        None => ComputedTorqueConfig::default(),
    });
    let fuzzy = match &base.controller {
        c @ ControllerConfig::FuzzyComputedTorque(_) => c.clone(),
        _ => {
            let mut c = FuzzyComputedTorqueConfig::default();
            if let Some((kp, kd)) = pd_gains {
                (c.kp, c.kd) = (kp, kd);
            }
            ControllerConfig::FuzzyComputedTorque(c)
        }
    };
    let pid = match &base.controller {
        c @ ControllerConfig::Pid(_) => c.clone(),
        _ => ControllerConfig::Pid(Default::default()),
    };
    let variant = |key, label, controller: ControllerConfig, model| -> Result<Variant> {
        let mut scenario = base.clone();
        scenario.controller = controller;
        scenario.estimate.model = model;
        scenario
            .validate()
            .with_context(|| format!("building the {label} variant"))?;
        Ok(Variant {
            key,
            label,
            scenario,
        })
    };
    Ok(vec![
        variant("pid", "PID (independent joints)", pid, ModelKind::Lumped)?,
        variant(
            "ct_pd",
            "computed-torque PD, lumped estimate",
            pd.clone(),
            ModelKind::Lumped,
        )?,
        variant(
            "fuzzy_ct_pd",
            "fuzzy computed-torque PD, lumped estimate",
            fuzzy,
            ModelKind::Lumped,
        )?,
        variant(
            "ct_pd_full",
            "computed-torque PD, full model (ideal)",
            pd,
            ModelKind::Full,
        )?,
    ])
}

/// The finished comparison: each variant with its run.
pub struct Comparison {
    /// The base scenario's name.
    pub name: String,
    /// The settling band of the runs, m.
    pub settling_band: f64,
    /// What makes the ideal run depart from eq. 28 in this scenario.
    pub departure_causes: Vec<&'static str>,
    pub runs: Vec<(Variant, RunOutput)>,
}

/// How far the ideal run's joint error departs from the solution of eq. 28
/// (`e'' + K_D e' + K_P e = 0`) from its initial condition.
#[derive(Clone, Debug, PartialEq)]
pub struct ErrorEquationCheck {
    /// The label of the run checked.
    pub label: &'static str,
    /// Largest deviation over the run and the joints, rad.
    pub deviation: f64,
    /// Largest initial joint error, rad.
    pub initial_error: f64,
}

/// The `compare.csv` columns after `controller`, `label`, `status`: the
/// metrics of [`METRICS`], then the wall-clock time.
fn csv_columns() -> impl Iterator<Item = &'static str> {
    METRICS
        .iter()
        .map(|m| m.key)
        .chain(std::iter::once("run_time_s"))
}

/// The `compare.md` columns, by metric key.
const TABLE: [&str; 7] = [
    "rms_task_error",
    "max_task_error",
    "rms_joint_error",
    "settling_time",
    "settled_rms_task_error",
    "peak_torque",
    "control_energy",
];

/// Runs the four variants of `base` in parallel (rayon's current pool).
///
/// ```
/// use spw::report::compare::compare;
/// use spw::scenario::Scenario;
///
/// let base = Scenario::from_toml_str("[sim]\nduration = 0.05", ".".as_ref())?;
/// let c = compare(&base)?;
/// let csv = String::from_utf8(c.csv()?).unwrap();
/// assert_eq!(csv.lines().count(), 1 + 4); // the header and one row per controller
/// assert!(csv.starts_with("controller,label,status,rms_task_error,"));
/// # Ok::<(), spw::Error>(())
/// ```
pub fn compare(base: &Scenario) -> Result<Comparison> {
    let variants = variants(base)?;
    let outputs: Vec<RunOutput> = variants
        .par_iter()
        .map(|v| {
            v.scenario
                .run(&mut |_| {})
                .with_context(|| format!("running {}", v.label))
        })
        .collect::<Result<_>>()?;
    Ok(Comparison {
        name: base.name.clone(),
        settling_band: base.sim.settling_band,
        departure_causes: departure_causes(base),
        runs: variants.into_iter().zip(outputs).collect(),
    })
}

impl Comparison {
    /// `compare.csv`: one row per variant, every metric in SI units at full
    /// precision (empty where a run has no value, such as a settling time it
    /// never reached); labels with commas are quoted.
    pub fn csv(&self) -> Result<Vec<u8>> {
        let mut csv = csv::Writer::from_writer(Vec::new());
        csv.write_record(
            ["controller", "label", "status"]
                .into_iter()
                .chain(csv_columns()),
        )?;
        for (v, out) in &self.runs {
            let values = serde_json::to_value(&out.metrics)?;
            let mut record = vec![
                v.key.to_string(),
                v.label.to_string(),
                status(out).to_string(),
            ];
            record.extend(csv_columns().map(|name| match values.get(name) {
                Some(serde_json::Value::Null) | None => String::new(),
                Some(x) => x.to_string(),
            }));
            csv.write_record(&record)?;
        }
        Ok(csv.into_inner()?)
    }

    /// `compare.md`: the table of the main metrics in display units, the
    /// settling band, and the eq. 28 check of the ideal run.
    pub fn markdown(&self) -> String {
        let mut md = format!(
            "Scenario `{}`: the same plant and reference under four controllers.\n\n| controller |",
            self.name
        );
        let columns: Vec<_> = TABLE
            .iter()
            .map(|k| metric(k).expect("TABLE names known metrics"))
            .collect();
        for c in &columns {
            let _ = write!(md, " {} [{}] |", c.title, c.unit);
        }
        md.push_str(" status |\n|---|");
        md.push_str(&"---|".repeat(columns.len() + 1));
        md.push('\n');
        for (v, out) in &self.runs {
            let _ = write!(md, "| {} |", v.label);
            for c in &columns {
                let cell = match (c.get)(&out.metrics) {
                    None => "never".to_string(),
                    Some(x) if c.key == "control_energy" => format!("{:.5}", x * c.scale),
                    Some(x) => format!("{:.4}", x * c.scale),
                };
                let _ = write!(md, " {cell} |");
            }
            let _ = writeln!(md, " {} |", status(out));
        }
        let _ = writeln!(
            md,
            "\nSettling: the first time after which the task error stays within {:.3} mm.",
            self.settling_band * 1e3
        );
        if let Some(c) = self.error_equation_check() {
            let _ = writeln!(
                md,
                "{}: the joint error departs from the solution of e'' + K_D e' + K_P e = 0 (eq. 28) from its \
                 initial condition by at most {:.3e} rad, against an initial error of {:.3e} rad \
                 (what is left comes from {}).",
                c.label,
                c.deviation,
                c.initial_error,
                self.departure_causes.join(", ")
            );
        }
        md
    }

    /// The eq. 28 check of the ideal run (`ct_pd_full`), if it logged a step.
    pub fn error_equation_check(&self) -> Option<ErrorEquationCheck> {
        let (v, out) = self.runs.iter().find(|(v, _)| v.key == "ct_pd_full")?;
        let (deviation, initial_error) = deviation_from_error_equation(&out.result.rows)?;
        Some(ErrorEquationCheck {
            label: v.label,
            deviation,
            initial_error,
        })
    }

    /// Writes the comparison into `dir` (a folder being staged): each run's
    /// files in its folder, `compare.csv`, `compare.md` and, with `figures`,
    /// the overlaid errors (`errors.png`, `errors.svg`) and each run's figures.
    pub fn write(&self, dir: &Path, figures: bool) -> Result<()> {
        for (v, out) in &self.runs {
            let sub = dir.join(v.key);
            std::fs::create_dir_all(&sub).io("creating folder", &sub)?;
            super::run::write_run_files(&sub, &v.scenario, out, figures)?;
        }
        let put = |name: &str, bytes: &[u8]| {
            let path = dir.join(name);
            std::fs::write(&path, bytes).io("writing", &path)
        };
        put("compare.csv", &self.csv()?)?;
        put("compare.md", self.markdown().as_bytes())?;
        if figures {
            let runs: Vec<(&str, &[LogRow])> = self
                .runs
                .iter()
                .map(|(v, out)| (v.label, out.result.rows.as_slice()))
                .collect();
            save_figure(
                &super::figures::comparison(&runs, &self.name),
                dir,
                "errors",
            )?;
            let runs: Vec<_> = self
                .runs
                .iter()
                .map(|(v, o)| (v.key, v.label, &v.scenario, o))
                .collect();
            let page = super::html::compare_page(&self.name, &runs)?;
            let path = dir.join("report.html");
            std::fs::write(&path, page).io("writing", &path)?;
        }
        Ok(())
    }
}

/// What makes the ideal computed torque depart from its error equation in
/// this scenario (the footnote of compare.md): the hold, and whatever the
/// full model does not know or the loop adds.
pub fn departure_causes(base: &Scenario) -> Vec<&'static str> {
    let mut causes = Vec::new();
    if base.sim.hold == crate::sim::Hold::ZeroOrder {
        causes.push("the zero-order hold at the control rate");
    }
    let plant = &base.plant.overrides;
    if plant.has_payload_keys() {
        causes.push("the payload the model does not know");
    }
    let mut without_payload = plant.clone();
    without_payload.payload_mass = None;
    without_payload.payload_offset = None;
    without_payload.payload_inertia = None;
    if without_payload != crate::MechanismConfig::default()
        || base.estimate.overrides != crate::MechanismConfig::default()
    {
        causes.push("the plant parameters the model gets wrong");
    }
    if base.plant.friction != crate::sim::plant::Friction::default() {
        causes.push("friction");
    }
    if !base.plant.disturbance.is_zero() {
        causes.push("the disturbance");
    }
    if base.sim.sensors != crate::sim::sensors::SensorConfig::default() {
        causes.push("the sensors");
    }
    if causes.is_empty() {
        causes.push("the integrator's truncation error");
    }
    causes
}

fn status(out: &RunOutput) -> &'static str {
    if out.metrics.completed {
        "completed"
    } else {
        "stopped"
    }
}

/// Largest deviation of a run's joint error from the analytic solution of
/// eq. 28 with the run's own (constant) gains, and the largest initial error.
fn deviation_from_error_equation(rows: &[LogRow]) -> Option<(f64, f64)> {
    let first = rows.first()?;
    let gains = first.gains?;
    let e0 = first.q_ref - first.q;
    let v0 = first.qd_ref - first.qd;
    let mut worst = 0.0f64;
    for r in rows {
        for i in 0..3 {
            let exact = pd_error_response(gains.kp[i], gains.kd[i], e0[i], v0[i], r.t - first.t);
            worst = worst.max((r.q_ref[i] - r.q[i] - exact).abs());
        }
    }
    Some((worst, e0.amax()))
}

//! How far the estimate the controller uses is from the full model (the
//! plant) along a scenario's reference motion: `model_error.csv`, the table
//! of maximum and RMS relative errors, and the figure.
//!
//! ```
//! use spw::report::model_error::ModelErrorReport;
//! use spw::scenario::Scenario;
//!
//! let report = ModelErrorReport::of(&Scenario::default(), 0.05)?;
//! assert_eq!(report.samples.len(), 101);
//! let rows = report.table();
//! assert_eq!(rows[0].quantity, "M");
//! assert!(rows.iter().all(|r| r.rms <= r.max));
//! # Ok::<(), spw::Error>(())
//! ```

use std::fmt::Write as _;
use std::path::Path;

use super::plot::{Figure, Panel, Series, save_figure};
use crate::dynamics::model_error::{ModelErrorSample, model_error_along, stats};
use crate::dynamics::{FullModel, ModelKind};
use crate::error::{Error, IoContext as _, Result};
use crate::scenario::Scenario;

/// The estimate against the full model, sampled along the reference.
pub struct ModelErrorReport {
    /// The scenario's name.
    pub name: String,
    /// `"lumped"` or `"full"`: the estimate compared.
    pub estimate: &'static str,
    /// The trajectory kind.
    pub trajectory: &'static str,
    pub samples: Vec<ModelErrorSample>,
}

/// One line of the table: a quantity's largest and RMS relative error (fractions).
#[derive(Clone, Debug, PartialEq)]
pub struct ModelErrorRow {
    pub quantity: &'static str,
    pub max: f64,
    pub rms: f64,
}

/// Picks one relative error out of a sample.
type Pick = fn(&ModelErrorSample) -> f64;

/// The quantities of the table, in order.
const QUANTITIES: [(&str, Pick); 4] = [
    ("M", |s| s.mass_matrix),
    ("c", |s| s.velocity_product),
    ("g", |s| s.gravity),
    ("tau of the desired motion", |s| s.torque),
];

impl ModelErrorReport {
    /// Samples the scenario's plant (full model) and estimate every `step`
    /// seconds along its reference motion.
    pub fn of(scenario: &Scenario, step: f64) -> Result<Self> {
        if !(step.is_finite() && step > 0.0) {
            return Err(Error::invalid(
                "step",
                step,
                "must be a positive number of seconds",
            ));
        }
        let plant = FullModel::new(scenario.plant_mechanism()?);
        let estimate = scenario.estimate_model()?;
        let motion = scenario
            .trajectory
            .build(&scenario.nominal_mechanism()?, &scenario.base_dir)?;
        let samples = model_error_along(&plant, estimate.as_ref(), motion.as_ref(), step)?;
        Ok(ModelErrorReport {
            name: scenario.name.clone(),
            estimate: match scenario.estimate.model {
                ModelKind::Lumped => "lumped",
                ModelKind::Full => "full",
            },
            trajectory: scenario.trajectory.kind(),
            samples,
        })
    }

    /// The largest and the RMS relative error of `M`, `c`, `g` and the torque.
    pub fn table(&self) -> Vec<ModelErrorRow> {
        QUANTITIES
            .iter()
            .map(|(quantity, f)| {
                let (max, rms) = stats(self.samples.iter().map(f));
                ModelErrorRow { quantity, max, rms }
            })
            .collect()
    }

    /// The table in Markdown, errors in percent.
    pub fn markdown(&self) -> String {
        let mut md =
            String::from("| quantity | max relative error | RMS relative error |\n|---|---|---|\n");
        for r in self.table() {
            let _ = writeln!(
                md,
                "| {} | {:.3} % | {:.3} % |",
                r.quantity,
                100.0 * r.max,
                100.0 * r.rms
            );
        }
        md
    }

    /// `model_error.csv`: per sample the relative errors (fractions) and both torques, N m.
    pub fn csv(&self) -> String {
        let mut csv = String::from(
            "t,mass_matrix,velocity_product,gravity,torque,tau_full_1,tau_full_2,tau_full_3,tau_est_1,tau_est_2,tau_est_3\n",
        );
        for s in &self.samples {
            let (r, e) = (s.torque_reference, s.torque_estimate);
            let _ = writeln!(
                csv,
                "{},{},{},{},{},{},{},{},{},{},{}",
                s.t,
                s.mass_matrix,
                s.velocity_product,
                s.gravity,
                s.torque,
                r.x,
                r.y,
                r.z,
                e.x,
                e.y,
                e.z
            );
        }
        csv
    }

    /// The relative errors over time, in percent.
    pub fn figure(&self) -> Figure {
        let series = |label: &str, f: Pick| Series {
            label: label.into(),
            x: self.samples.iter().map(|s| s.t).collect(),
            y: self.samples.iter().map(|s| 100.0 * f(s)).collect(),
            dashed: false,
        };
        Figure {
            title: format!("Lumped estimate against the full model, {}", self.name),
            panels: vec![
                Panel {
                    title: "relative error of M, g and the torque of the desired motion".into(),
                    x_label: "time t [s]".into(),
                    y_label: "relative error [%]".into(),
                    series: vec![
                        series("M (Frobenius)", |s| s.mass_matrix),
                        series("g", |s| s.gravity),
                        series("tau = M qdd + c + g", |s| s.torque),
                    ],
                    ..Panel::default()
                },
                Panel {
                    title: "relative error of c = C(q, qd) qd".into(),
                    x_label: "time t [s]".into(),
                    y_label: "relative error [%]".into(),
                    series: vec![series("c", |s| s.velocity_product)],
                    ..Panel::default()
                },
            ],
            width: 1000,
            panel_height: 320,
        }
    }

    /// Writes `model_error.csv` and the figure into `dir` (a folder being staged).
    pub fn write(&self, dir: &Path) -> Result<()> {
        let path = dir.join("model_error.csv");
        std::fs::write(&path, self.csv()).io("writing", &path)?;
        save_figure(&self.figure(), dir, "model_error")
    }
}

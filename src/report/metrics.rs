//! The one list of a run's metrics: the key each has in `summary.json`,
//! `runs.csv` and `compare.csv`, the title and unit tables and figures show,
//! used alike by run summaries, `spw compare` and studies.

use crate::error::{Result, bail};
use crate::sim::Metrics;

/// A metric of a run: its key in `summary.json`, how tables and figures show it.
pub struct MetricInfo {
    pub key: &'static str,
    pub title: &'static str,
    /// Display unit, after multiplying the SI value by `scale`.
    pub unit: &'static str,
    pub scale: f64,
    pub get: fn(&Metrics) -> Option<f64>,
    /// A run without a value never reached the event (settling) within its
    /// duration: it ranks above every value (as `+inf`) instead of being left out.
    pub never: bool,
}

impl MetricInfo {
    /// The run's value, `+inf` for an event never reached.
    pub fn value(&self, m: &Metrics) -> Option<f64> {
        match (self.get)(m) {
            None if self.never => Some(f64::INFINITY),
            v => v,
        }
    }
}

const MM: f64 = 1e3;
const DEG: f64 = 180.0 / std::f64::consts::PI;

/// The metrics of a run that summaries, comparisons and studies report, in order.
pub const METRICS: [MetricInfo; 11] = [
    MetricInfo {
        key: "rms_task_error",
        title: "RMS task error",
        unit: "mm",
        scale: MM,
        get: |m| Some(m.rms_task_error),
        never: false,
    },
    MetricInfo {
        key: "max_task_error",
        title: "max task error",
        unit: "mm",
        scale: MM,
        get: |m| Some(m.max_task_error),
        never: false,
    },
    MetricInfo {
        key: "rms_joint_error",
        title: "RMS joint error",
        unit: "deg",
        scale: DEG,
        get: |m| Some(m.rms_joint_error),
        never: false,
    },
    MetricInfo {
        key: "max_joint_error",
        title: "max joint error",
        unit: "deg",
        scale: DEG,
        get: |m| Some(m.max_joint_error),
        never: false,
    },
    MetricInfo {
        key: "settling_time",
        title: "settling time",
        unit: "s",
        scale: 1.0,
        get: |m| m.settling_time,
        never: true,
    },
    MetricInfo {
        key: "settled_rms_task_error",
        title: "RMS task error after settling",
        unit: "mm",
        scale: MM,
        get: |m| m.settled_rms_task_error,
        never: false,
    },
    MetricInfo {
        key: "settled_max_task_error",
        title: "max task error after settling",
        unit: "mm",
        scale: MM,
        get: |m| m.settled_max_task_error,
        never: false,
    },
    MetricInfo {
        key: "final_task_error",
        title: "final task error",
        unit: "mm",
        scale: MM,
        get: |m| Some(m.final_task_error),
        never: false,
    },
    MetricInfo {
        key: "peak_torque",
        title: "peak joint torque",
        unit: "N m",
        scale: 1.0,
        get: |m| Some(m.peak_torque),
        never: false,
    },
    MetricInfo {
        key: "control_energy",
        title: "control energy",
        unit: "N^2 m^2 s",
        scale: 1.0,
        get: |m| Some(m.control_energy),
        never: false,
    },
    MetricInfo {
        key: "saturated_steps",
        title: "saturated control steps",
        unit: "steps",
        scale: 1.0,
        get: |m| Some(m.saturated_steps as f64),
        never: false,
    },
];

/// The metric of that key, or an error listing the known ones.
pub fn metric(key: &str) -> Result<&'static MetricInfo> {
    match METRICS.iter().find(|m| m.key == key) {
        Some(m) => Ok(m),
        None => bail!(
            "unknown metric {key:?} (known: {})",
            METRICS.map(|m| m.key).join(", ")
        ),
    }
}

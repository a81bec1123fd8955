//! The files of one run: `timeseries.csv` and `summary.json`.

use std::fmt::Write as _;

use serde_json::{Value, json};

use crate::sim::{Metrics, Outcome, SimResult};

/// The column names of `timeseries.csv`, in order.
pub fn timeseries_header() -> String {
    let mut cols = vec!["t".to_string()];
    for i in 1..=3 {
        for c in ["q_ref", "q", "dq_ref", "dq", "tau", "kp", "kd"] {
            cols.push(format!("{c}_{i}"));
        }
    }
    for c in [
        "p_ref_x",
        "p_ref_y",
        "p_ref_z",
        "p_x",
        "p_y",
        "p_z",
        "task_error",
    ] {
        cols.push(c.to_string());
    }
    for i in 1..=3 {
        cols.push(format!("q_meas_{i}"));
        cols.push(format!("dq_meas_{i}"));
    }
    cols.push("saturated".to_string());
    cols.join(",")
}

/// `timeseries.csv`: one row per control step, SI units, every number at full
/// precision (shortest round-trip formatting).
pub fn timeseries_csv(result: &SimResult) -> String {
    let mut out = String::with_capacity(result.rows.len() * 600);
    out.push_str(&timeseries_header());
    out.push('\n');
    for r in &result.rows {
        let _ = write!(out, "{}", r.t);
        for i in 0..3 {
            let _ = write!(
                out,
                ",{},{},{},{},{}",
                r.q_ref[i], r.q[i], r.qd_ref[i], r.qd[i], r.tau[i]
            );
            // A controller without PD gains leaves their columns empty.
            match &r.gains {
                Some(g) => {
                    let _ = write!(out, ",{},{}", g.kp[i], g.kd[i]);
                }
                None => out.push_str(",,"),
            }
        }
        let _ = write!(
            out,
            ",{},{},{},{},{},{},{}",
            r.p_ref.x, r.p_ref.y, r.p_ref.z, r.p.x, r.p.y, r.p.z, r.task_error
        );
        for i in 0..3 {
            let _ = write!(out, ",{},{}", r.q_measured[i], r.qd_measured[i]);
        }
        let _ = writeln!(out, ",{}", r.saturated as u8);
    }
    out
}

/// `summary.json`: the metrics, how the run ended, and the integrator's work.
pub fn summary_json(name: &str, controller: &str, result: &SimResult, metrics: &Metrics) -> Value {
    let mut v = serde_json::to_value(metrics).expect("metrics serialise");
    let obj = v.as_object_mut().expect("metrics are an object");
    obj.insert("scenario".into(), json!(name));
    obj.insert("controller".into(), json!(controller));
    let (status, failure) = match &result.outcome {
        Outcome::Completed => (json!("completed"), Value::Null),
        Outcome::Stopped {
            t,
            failure,
            message,
        } => (
            json!("stopped"),
            json!({ "t": t, "kind": failure, "message": message }),
        ),
    };
    obj.insert("status".into(), status);
    obj.insert("failure".into(), failure);
    obj.insert("control_steps".into(), json!(result.rows.len()));
    obj.insert("integrator_steps".into(), json!(result.integrator_steps));
    obj.insert(
        "integrator_rejected_steps".into(),
        json!(result.integrator_rejected),
    );
    v
}

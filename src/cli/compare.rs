//! `spw compare`: one scenario under the four controllers of the paper's
//! discussion, on the same plant and reference.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use rayon::prelude::*;
use spw::control::error_dynamics::pd_error_response;
use spw::report::figures;
use spw::report::output::StagedDir;
use spw::report::plot::save_figure;
use spw::scenario::{RunOutput, Scenario};
use toml::{Table, Value};

use super::simulate::{load_scenario, print_summary};

#[derive(Args)]
pub struct CompareArgs {
    /// Scenario file (default: the paper's experiment).
    file: Option<PathBuf>,
    /// Output folder (default: out/<scenario name>-compare/).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Skip the figures.
    #[arg(long)]
    no_figures: bool,
}

/// The compared variants: folder name, label, controller table, estimate model.
fn variants(base: &Scenario) -> Result<Vec<(&'static str, &'static str, Table, &'static str)>> {
    let resolved = base.resolved_table()?;
    let ctl = resolved
        .get("controller")
        .and_then(Value::as_table)
        .cloned()
        .unwrap_or_default();
    let kind = ctl.get("kind").and_then(Value::as_str).unwrap_or("");
    // PD and fuzzy PD share their base gains so that only the self-tuning differs.
    let (kp, kd) = match kind {
        "fuzzy_computed_torque" => (ctl.get("kp0").cloned(), ctl.get("kd0").cloned()),
        "computed_torque" => (ctl.get("kp").cloned(), ctl.get("kd").cloned()),
        _ => (None, None),
    };
    let mut pd = Table::new();
    pd.insert("kind".into(), Value::String("computed_torque".into()));
    if let (Some(kp), Some(kd)) = (&kp, &kd) {
        pd.insert("kp".into(), kp.clone());
        pd.insert("kd".into(), kd.clone());
    }
    let fuzzy = if kind == "fuzzy_computed_torque" {
        ctl.clone()
    } else {
        let mut t = Table::new();
        t.insert("kind".into(), Value::String("fuzzy_computed_torque".into()));
        if let (Some(kp), Some(kd)) = (&kp, &kd) {
            t.insert("kp0".into(), kp.clone());
            t.insert("kd0".into(), kd.clone());
        }
        t
    };
    let pid = if kind == "pid" {
        ctl.clone()
    } else {
        let mut t = Table::new();
        t.insert("kind".into(), Value::String("pid".into()));
        t
    };
    Ok(vec![
        ("pid", "PID (independent joints)", pid, "lumped"),
        (
            "ct_pd",
            "computed-torque PD, lumped estimate",
            pd.clone(),
            "lumped",
        ),
        (
            "fuzzy_ct_pd",
            "fuzzy computed-torque PD, lumped estimate",
            fuzzy,
            "lumped",
        ),
        (
            "ct_pd_full",
            "computed-torque PD, full model (ideal)",
            pd,
            "full",
        ),
    ])
}

const METRICS: [&str; 11] = [
    "rms_task_error",
    "max_task_error",
    "rms_joint_error",
    "max_joint_error",
    "settling_time",
    "settled_rms_task_error",
    "final_task_error",
    "peak_torque",
    "control_energy",
    "saturated_steps",
    "run_time_s",
];

fn metric_value(metrics: &serde_json::Value, name: &str) -> String {
    match metrics.get(name) {
        Some(serde_json::Value::Null) | None => String::new(),
        Some(x) => x.to_string(),
    }
}

pub fn compare(a: CompareArgs) -> Result<()> {
    let base = load_scenario(a.file.as_deref())?;
    let target = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(format!("{}-compare", base.name)));
    let figures_on = base.output.figures && !a.no_figures;
    let scenarios: Vec<(&str, &str, Scenario)> = variants(&base)?
        .into_iter()
        .map(|(dir, label, ctl, estimate)| {
            let s = base
                .with_overrides(&[
                    ("controller".into(), Value::Table(ctl)),
                    ("estimate.model".into(), Value::String(estimate.into())),
                ])
                .with_context(|| format!("building the {label} variant"))?;
            Ok((dir, label, s))
        })
        .collect::<Result<_>>()?;
    let outputs: Vec<RunOutput> = scenarios
        .par_iter()
        .map(|(_, label, s)| {
            s.run(&mut |_| {})
                .with_context(|| format!("running {label}"))
        })
        .collect::<Result<_>>()?;
    let dir = StagedDir::new(&target)?;
    for ((sub, _, s), out) in scenarios.iter().zip(&outputs) {
        let path = dir.path(sub);
        std::fs::create_dir_all(&path)?;
        super::simulate::write_run_files(&path, s, out, figures_on)?;
    }
    // The labels hold commas: the csv crate quotes them.
    let mut csv = csv::Writer::from_writer(Vec::new());
    csv.write_record(["controller", "label", "status"].into_iter().chain(METRICS))?;
    let mut md = format!(
        "Scenario `{}`: the same plant and reference under four controllers.\n\n",
        base.name
    );
    md.push_str("| controller | RMS task error [mm] | max task error [mm] | RMS joint error [deg] | settling time [s] | RMS error after settling [mm] | peak torque [N m] | control energy [N^2 m^2 s] | status |\n");
    md.push_str("|---|---|---|---|---|---|---|---|---|\n");
    for ((sub, label, _), out) in scenarios.iter().zip(&outputs) {
        let m = &out.metrics;
        let status = if m.completed { "completed" } else { "stopped" };
        let values = serde_json::to_value(m)?;
        let mut record = vec![sub.to_string(), label.to_string(), status.to_string()];
        record.extend(METRICS.iter().map(|name| metric_value(&values, name)));
        csv.write_record(&record)?;
        let opt = |v: Option<f64>, s: f64| v.map_or("never".into(), |x| format!("{:.4}", x * s));
        writeln!(
            md,
            "| {label} | {:.4} | {:.4} | {:.4} | {} | {} | {:.4} | {:.5} | {status} |",
            m.rms_task_error * 1e3,
            m.max_task_error * 1e3,
            m.rms_joint_error.to_degrees(),
            opt(m.settling_time, 1.0),
            opt(m.settled_rms_task_error, 1e3),
            m.peak_torque,
            m.control_energy
        )?;
    }
    writeln!(
        md,
        "\nSettling: the first time after which the task error stays within {:.3} mm.",
        base.sim.settling_band * 1e3
    )?;
    if let Some(((_, label, _), ideal)) = scenarios
        .iter()
        .zip(&outputs)
        .find(|((sub, _, _), _)| *sub == "ct_pd_full")
    {
        let (deviation, largest) = deviation_from_error_equation(&ideal.result.rows);
        writeln!(
            md,
            "{label}: the joint error departs from the solution of e'' + K_D e' + K_P e = 0 (eq. 28) from its \
             initial condition by at most {deviation:.3e} rad, against an initial error of {largest:.3e} rad \
             (what is left comes from the zero-order hold at the control rate)."
        )?;
    }
    dir.write("compare.csv", &csv.into_inner()?)?;
    dir.write("compare.md", md.as_bytes())?;
    if figures_on {
        let runs: Vec<(&str, &[spw::sim::LogRow])> = scenarios
            .iter()
            .zip(&outputs)
            .map(|((_, label, _), out)| (*label, out.result.rows.as_slice()))
            .collect();
        save_figure(
            &figures::comparison(&runs, &base.name),
            &dir.path(""),
            "errors",
        )?;
    }
    let written = dir.commit()?;
    for ((sub, _, s), out) in scenarios.iter().zip(&outputs) {
        print_summary(s, out, &written.join(sub));
    }
    say!();
    print!("{md}");
    say!("wrote {}", written.display());
    Ok(())
}

/// Largest deviation of a run's joint error from the analytic solution of
/// eq. 28 with the run's own (constant) gains, and the largest initial error.
fn deviation_from_error_equation(rows: &[spw::sim::LogRow]) -> (f64, f64) {
    let Some((first, gains)) = rows.first().and_then(|r| Some((r, r.gains?))) else {
        return (f64::NAN, f64::NAN);
    };
    let e0 = first.q_ref - first.q;
    let v0 = first.qd_ref - first.qd;
    let mut worst = 0.0f64;
    for r in rows {
        for i in 0..3 {
            let exact = pd_error_response(gains.kp[i], gains.kd[i], e0[i], v0[i], r.t - first.t);
            worst = worst.max((r.q_ref[i] - r.q[i] - exact).abs());
        }
    }
    (worst, e0.amax())
}

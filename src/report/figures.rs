//! The figures of a run (the paper's Fig. 7-12) and of a comparison.

use std::path::Path;

use anyhow::Result;

use super::plot::{Figure, Panel, Series, save_figure};
use crate::sim::LogRow;

const AXES: [&str; 3] = ["x", "y", "z"];

fn series(
    label: impl Into<String>,
    rows: &[LogRow],
    y: impl Fn(&LogRow) -> f64,
    dashed: bool,
) -> Series {
    Series {
        label: label.into(),
        x: rows.iter().map(|r| r.t).collect(),
        y: rows.iter().map(y).collect(),
        dashed,
    }
}

fn panel(title: impl Into<String>, y_label: impl Into<String>, series: Vec<Series>) -> Panel {
    Panel {
        title: title.into(),
        x_label: "time t [s]".into(),
        y_label: y_label.into(),
        series,
    }
}

fn figure(title: String, panels: Vec<Panel>) -> Figure {
    Figure {
        title,
        panels,
        width: 1000,
        panel_height: 300,
    }
}

/// Task-space tracking: desired and actual x, y, z (the paper's Fig. 7 and 9).
pub fn tracking(rows: &[LogRow], who: &str) -> Figure {
    let panels = (0..3)
        .map(|k| {
            panel(
                format!("platform centre {}", AXES[k]),
                format!("{} [mm]", AXES[k]),
                vec![
                    series(
                        format!("{} desired", AXES[k]),
                        rows,
                        |r| r.p_ref[k] * 1e3,
                        true,
                    ),
                    series(format!("{} actual", AXES[k]), rows, |r| r.p[k] * 1e3, false),
                ],
            )
        })
        .collect();
    figure(format!("Task-space tracking, {who}"), panels)
}

/// Tracking error: task error, its components and the joint errors (the paper's Fig. 8 and 10).
pub fn tracking_error(rows: &[LogRow], who: &str) -> Figure {
    let components = (0..3)
        .map(|k| {
            series(
                format!("{} error", AXES[k]),
                rows,
                |r| (r.p_ref[k] - r.p[k]) * 1e3,
                false,
            )
        })
        .collect();
    let joints = (0..3)
        .map(|i| {
            series(
                format!("joint {} error", i + 1),
                rows,
                |r| (r.q_ref[i] - r.q[i]).to_degrees(),
                false,
            )
        })
        .collect();
    figure(
        format!("Tracking error, {who}"),
        vec![
            panel(
                "task error |p_ref - p|",
                "task error [mm]",
                vec![series("|p_ref - p|", rows, |r| r.task_error * 1e3, false)],
            ),
            panel("task error by axis, p_ref - p", "error [mm]", components),
            panel("joint error q_ref - q", "error [deg]", joints),
        ],
    )
}

/// The gains used at every step (the paper's Fig. 11 for K_P, Fig. 12 for K_D).
pub fn gains(rows: &[LogRow], who: &str, derivative: bool, unit: &str) -> Figure {
    let (name, pick): (&str, fn(&LogRow, usize) -> f64) = if derivative {
        ("K_D", |r, i| r.gains.map_or(f64::NAN, |g| g.kd[i]))
    } else {
        ("K_P", |r, i| r.gains.map_or(f64::NAN, |g| g.kp[i]))
    };
    let s = (0..3)
        .map(|i| {
            series(
                format!("{name} joint {}", i + 1),
                rows,
                |r| pick(r, i),
                false,
            )
        })
        .collect();
    figure(
        format!("{name} over time, {who}"),
        vec![panel(
            format!("{name} per joint"),
            format!("{name} [{unit}]"),
            s,
        )],
    )
}

/// Writes the four figures of a run into `dir`.
pub fn write_run_figures(
    dir: &Path,
    rows: &[LogRow],
    who: &str,
    gain_units: (&str, &str),
) -> Result<()> {
    save_figure(&tracking(rows, who), dir, "tracking")?;
    save_figure(&tracking_error(rows, who), dir, "tracking_error")?;
    // A controller without PD gains has no gain figures.
    if rows.iter().any(|r| r.gains.is_some()) {
        save_figure(&gains(rows, who, false, gain_units.0), dir, "gain_kp")?;
        save_figure(&gains(rows, who, true, gain_units.1), dir, "gain_kd")?;
    }
    Ok(())
}

/// Overlaid errors of several runs of one scenario.
pub fn comparison(runs: &[(&str, &[LogRow])], scenario: &str) -> Figure {
    let task = runs
        .iter()
        .map(|(name, rows)| series(*name, rows, |r| r.task_error * 1e3, false))
        .collect();
    let joint = runs
        .iter()
        .map(|(name, rows)| series(*name, rows, |r| (r.q_ref - r.q).norm().to_degrees(), false))
        .collect();
    figure(
        format!("Tracking error by controller, {scenario}"),
        vec![
            panel("task error |p_ref - p|", "task error [mm]", task),
            panel("joint error |q_ref - q|", "joint error [deg]", joint),
        ],
    )
}

//! The figures of a run (the paper's Fig. 7-12) and of a comparison.
//!
//! Every series stays visible where curves coincide (the plot module gives
//! the solid ones decreasing widths and dash patterns, references on top);
//! errors, which fall over decades as a run settles, are drawn on a log
//! axis; gain figures exist only for controllers whose gains change, with a
//! panel zoomed on the transient; a run that stopped is marked where it stopped.

use std::path::Path;

use crate::dynamics::regressor::{PARAMETER_NAMES, ParameterVector};
use crate::error::Result;

use super::plot::{Figure, Mark, Panel, Series, save_figure};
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
        ..Panel::default()
    }
}

fn log_panel(title: impl Into<String>, y_label: impl Into<String>, series: Vec<Series>) -> Panel {
    Panel {
        log_y: true,
        ..panel(title, y_label, series)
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

/// Marks `stop` (time and reason) on every panel.
fn mark_stop(mut fig: Figure, stop: Option<(f64, &str)>) -> Figure {
    if let Some((t, why)) = stop {
        for p in &mut fig.panels {
            p.marks.push(Mark {
                x: t,
                label: format!("stopped at {t} s: {why}"),
            });
        }
    }
    fig
}

/// Task-space tracking: desired and actual x, y, z (the paper's Fig. 7 and 9).
pub fn tracking(rows: &[LogRow], who: &str) -> Figure {
    let panels = (0..3)
        .map(|k| {
            panel(
                format!("platform centre {}", AXES[k]),
                format!("{} [mm]", AXES[k]),
                vec![
                    series(format!("{} actual", AXES[k]), rows, |r| r.p[k] * 1e3, false),
                    series(
                        format!("{} desired", AXES[k]),
                        rows,
                        |r| r.p_ref[k] * 1e3,
                        true,
                    ),
                ],
            )
        })
        .collect();
    figure(format!("Task-space tracking, {who}"), panels)
}

/// Tracking error: task error (log axis), its components and the joint
/// errors (the paper's Fig. 8 and 10).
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
            log_panel(
                "task error |p_ref - p| (log scale)",
                "task error [mm]",
                vec![series("|p_ref - p|", rows, |r| r.task_error * 1e3, false)],
            ),
            panel("task error by axis, p_ref - p", "error [mm]", components),
            panel("joint error q_ref - q", "error [deg]", joints),
        ],
    )
}

/// Whether the controller reports PD gains and any of them changes during
/// the run (PID and PD runs hold theirs).
pub fn gains_change(rows: &[LogRow]) -> bool {
    rows.first()
        .is_some_and(|r0| r0.gains.is_some() && rows.iter().any(|r| r.gains != r0.gains))
}

fn kp(r: &LogRow, i: usize) -> f64 {
    r.gains.map_or(f64::NAN, |g| g.kp[i])
}

fn kd(r: &LogRow, i: usize) -> f64 {
    r.gains.map_or(f64::NAN, |g| g.kd[i])
}

/// The end of the gains' transient: the first time after which every gain
/// stays within 2 % of its range from its final value, times 1.5 (at least
/// 20 control steps), capped at the run's end.
pub fn gain_transient_end(rows: &[LogRow]) -> f64 {
    let (Some(first), Some(last)) = (rows.first(), rows.last()) else {
        return 0.0;
    };
    let mut settled = first.t;
    for j in 0..6 {
        let g = |r: &LogRow| if j < 3 { kp(r, j) } else { kd(r, j - 3) };
        let (lo, hi) = rows
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), r| {
                (a.min(g(r)), b.max(g(r)))
            });
        if !(lo.is_finite() && hi.is_finite()) {
            continue;
        }
        let band = 0.02 * (hi - lo);
        let end = g(last);
        if let Some(r) = rows.iter().rev().find(|r| (g(r) - end).abs() > band) {
            settled = settled.max(r.t);
        }
    }
    let step = rows.get(1).map_or(0.0, |r| r.t - first.t);
    (first.t + 1.5 * (settled - first.t))
        .max(first.t + 20.0 * step)
        .min(last.t)
}

/// The gains used at every step (the paper's Fig. 11 for K_P, Fig. 12 for
/// K_D): the transient, zoomed, above the whole run.
pub fn gains(rows: &[LogRow], who: &str, derivative: bool, unit: &str) -> Figure {
    let (name, pick): (&str, fn(&LogRow, usize) -> f64) =
        if derivative { ("K_D", kd) } else { ("K_P", kp) };
    let s: Vec<Series> = (0..3)
        .map(|i| {
            series(
                format!("{name} joint {}", i + 1),
                rows,
                |r| pick(r, i),
                false,
            )
        })
        .collect();
    let t0 = rows.first().map_or(0.0, |r| r.t);
    let t1 = gain_transient_end(rows);
    let zoom = Panel {
        x_range: Some((t0, t1)),
        ..panel(
            format!("{name} per joint, the transient (first {t1:.3} s)"),
            format!("{name} [{unit}]"),
            s.clone(),
        )
    };
    figure(
        format!("{name} over time, {who}"),
        vec![
            zoom,
            panel(
                format!("{name} per joint, the whole run"),
                format!("{name} [{unit}]"),
                s,
            ),
        ],
    )
}

/// The parameter estimate of an adaptive controller over the run (the
/// `theta_*` columns of `timeseries.csv`): the platform body's mass and its
/// first moment `h = m c`, each with the plant's true value dashed when
/// `truth` is given (both are exact for either plant model: gravity sees
/// the driven links as two halves at their ends), and the other adapted
/// parameters relative to their initial (nominal) value. `None` when the
/// run has no estimate.
pub fn estimate(rows: &[LogRow], who: &str, truth: Option<&ParameterVector>) -> Option<Figure> {
    let start = rows.iter().find_map(|r| r.estimate)?;
    let th = |r: &LogRow, j: usize| r.estimate.map_or(f64::NAN, |t| t[j]);
    let constant = |label: String, v: f64| Series {
        label,
        x: vec![rows[0].t, rows[rows.len() - 1].t],
        y: vec![v, v],
        dashed: true,
    };
    let mut mass = vec![series("estimate m^", rows, |r| th(r, 2) * 1e3, false)];
    let mut moment: Vec<Series> = (0..3)
        .map(|k| {
            series(
                format!("estimate h^_{}", AXES[k]),
                rows,
                move |r| th(r, 3 + k) * 1e6,
                false,
            )
        })
        .collect();
    if let Some(t) = truth {
        mass.push(constant(format!("plant: {:.2} g", t[2] * 1e3), t[2] * 1e3));
        for k in 0..3 {
            moment.push(constant(
                format!("plant h_{}: {:.1} g mm", AXES[k], t[3 + k] * 1e6),
                t[3 + k] * 1e6,
            ));
        }
    }
    // The rest, relative to where it started (the nominal estimate), for
    // those that start away from zero and move.
    let others: Vec<Series> = [0usize, 1, 6, 7, 8, 9, 10, 11]
        .into_iter()
        .filter(|&j| start[j] != 0.0 && rows.iter().any(|r| th(r, j) != start[j]))
        .map(|j| {
            series(
                format!("{} / nominal", PARAMETER_NAMES[j].0),
                rows,
                move |r| th(r, j) / start[j],
                false,
            )
        })
        .collect();
    let mut panels = vec![
        panel(
            "platform body mass m (platform, driven-link halves, payload)",
            "mass [g]",
            mass,
        ),
        panel(
            "first moment h = m c of the platform body",
            "h [g mm]",
            moment,
        ),
    ];
    if !others.is_empty() {
        panels.push(panel(
            "the other adapted parameters, relative to nominal",
            "estimate / nominal [-]",
            others,
        ));
    }
    Some(figure(format!("Parameter estimate, {who}"), panels))
}

/// Writes the estimate figure (`estimate.png`, `.svg`) of a run whose
/// controller adapts one, with the plant's values `truth`; returns its stem,
/// or `None` (nothing written) for a run without an estimate.
pub fn write_estimate_figure(
    dir: &Path,
    rows: &[LogRow],
    who: &str,
    truth: Option<&ParameterVector>,
    stop: Option<(f64, &str)>,
) -> Result<Option<&'static str>> {
    match estimate(rows, who, truth) {
        Some(fig) => {
            save_figure(&mark_stop(fig, stop), dir, "estimate")?;
            Ok(Some("estimate"))
        }
        None => Ok(None),
    }
}

/// Writes the figures of a run into `dir`: tracking and tracking error, and
/// the gain figures for a controller whose gains change. `stop` (time,
/// reason) marks where a stopped run stopped. Returns the stems written.
pub fn write_run_figures(
    dir: &Path,
    rows: &[LogRow],
    who: &str,
    gain_units: (&str, &str),
    stop: Option<(f64, &str)>,
) -> Result<Vec<&'static str>> {
    save_figure(&mark_stop(tracking(rows, who), stop), dir, "tracking")?;
    save_figure(
        &mark_stop(tracking_error(rows, who), stop),
        dir,
        "tracking_error",
    )?;
    let mut stems = vec!["tracking", "tracking_error"];
    if gains_change(rows) {
        save_figure(
            &mark_stop(gains(rows, who, false, gain_units.0), stop),
            dir,
            "gain_kp",
        )?;
        save_figure(
            &mark_stop(gains(rows, who, true, gain_units.1), stop),
            dir,
            "gain_kd",
        )?;
        stems.extend(["gain_kp", "gain_kd"]);
    }
    Ok(stems)
}

/// Overlaid errors of several runs of one scenario, on log axes.
pub fn comparison(runs: &[(&str, &[LogRow])], scenario: &str) -> Figure {
    let task = runs
        .iter()
        .map(|(name, rows)| series(*name, rows, |r| r.task_error * 1e3, false))
        .collect();
    let joint = runs
        .iter()
        .map(|(name, rows)| series(*name, rows, |r| (r.q_ref - r.q).norm().to_degrees(), false))
        .collect();
    Figure {
        panel_height: 380,
        ..figure(
            format!("Tracking error by controller, {scenario}"),
            vec![
                log_panel(
                    "task error |p_ref - p| (log scale)",
                    "task error [mm]",
                    task,
                ),
                log_panel(
                    "joint error |q_ref - q| (log scale)",
                    "joint error [deg]",
                    joint,
                ),
            ],
        )
    }
}

/// The title of a run's figures: the controller, what it believes of the
/// dynamics (for the model-based ones) and the scenario, so that the lumped
/// and the full-model run of a comparison are told apart.
pub fn run_title(scenario: &crate::scenario::Scenario, controller: &str) -> String {
    use crate::dynamics::ModelKind;
    let kind = scenario.resolved_table().ok().and_then(|t| {
        t.get("controller")
            .and_then(|c| c.get("kind"))
            .and_then(|k| k.as_str().map(str::to_string))
    });
    let estimate = match (kind.as_deref(), scenario.estimate.model) {
        (Some("pid"), _) => String::new(),
        (_, ModelKind::Lumped) => ", lumped estimate".into(),
        (_, ModelKind::Full) => ", full model (ideal)".into(),
    };
    format!("{controller}{estimate} ({})", scenario.name)
}

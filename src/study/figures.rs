//! The figures of a study: per reported metric, its distribution in each
//! case side by side (box plots), and for a study with exactly two numeric
//! grids, a heat map per controller of a percentile of the metric over the
//! draws at each grid point.

use std::path::Path;

use crate::error::Result;

use super::manifest::Manifest;
use super::paths::units;
use super::record::{RunRecord, Status};
use super::spec::value_text;
use super::spec::{GridAxis, value_number};
use super::summary::{CaseSummary, MetricInfo, Summary, metric, ranked_percentile};
use serde_json::{Value, json};

use crate::report::output::atomic_write;
use crate::report::plot::{Distributions, Heatmap, save_distributions, save_heatmap};

/// Most cases drawn side by side in one distribution figure.
pub const MAX_BOXES: usize = 48;

/// A file-name-safe form of a label.
pub fn slug(label: &str) -> String {
    let s: String = label
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '-'
            }
        })
        .collect();
    let parts: Vec<&str> = s.split('-').filter(|p| !p.is_empty()).collect();
    if parts.is_empty() {
        "controller".into()
    } else {
        parts.join("-")
    }
}

/// Writes the figures into `dir`; returns the stems written and notes on
/// figures left out.
pub fn write_figures(
    dir: &Path,
    m: &Manifest,
    summary: &Summary,
    records: &[RunRecord],
) -> Result<(Vec<String>, Vec<String>)> {
    let mut stems = Vec::new();
    let mut notes = Vec::new();
    let mut page_heatmaps: Vec<Value> = Vec::new();
    let n_ctl = m.controllers.len();
    let metrics: Vec<&MetricInfo> = m
        .report
        .metrics
        .iter()
        .map(|k| metric(k))
        .collect::<Result<_>>()?;
    // Completed runs' metric values per case, in display units.
    let values = |info: &MetricInfo, case: usize| -> Vec<f64> {
        records
            .iter()
            .filter(|r| {
                r.grid_point * n_ctl + r.controller == case && r.status == Status::Completed
            })
            .filter_map(|r| info.value(&r.metrics))
            .map(|v| v * info.scale)
            .collect()
    };

    if m.case_count() <= MAX_BOXES {
        for info in &metrics {
            let groups: Vec<(String, Vec<f64>)> = summary
                .cases
                .iter()
                .enumerate()
                .map(|(i, c)| (short_label(m, c), values(info, i)))
                .collect();
            let keys: Vec<&str> = m.grid.iter().map(|g| g.path.as_str()).collect();
            let per = match (m.controllers.len() > 1, keys.is_empty()) {
                (_, true) => "per controller".to_string(),
                (true, false) => format!("per controller and {}", keys.join(", ")),
                (false, false) => format!("per {}", keys.join(", ")),
            };
            let d = Distributions {
                title: format!(
                    "{}: {} {per} ({}{})",
                    m.study,
                    info.title,
                    draws_text(m),
                    if info.never {
                        ", runs that settled"
                    } else {
                        ""
                    }
                ),
                y_label: format!("{} ({})", info.title, info.unit),
                groups,
            };
            let stem = format!("dist_{}", info.key);
            save_distributions(&d, dir, &stem)?;
            stems.push(stem);
            // Paired: where the controllers ran on the same draws, each one's
            // difference to the first controller, draw by draw.
            if n_ctl > 1
                && m.draws.is_some()
                && let Some(d) = paired_distributions(m, records, info)
            {
                let stem = format!("paired_{}", info.key);
                save_distributions(&d, dir, &stem)?;
                stems.push(stem);
            }
        }
    } else {
        notes.push(format!(
            "distribution figures left out: {} cases, at most {MAX_BOXES} fit side by side",
            m.case_count()
        ));
    }

    if m.grid.len() == 2 {
        let axes: Option<Vec<Vec<f64>>> = m
            .grid
            .iter()
            .map(|a| a.values.iter().map(value_number).collect())
            .collect();
        match axes {
            None => notes.push("heat maps left out: a grid has values that are not numbers".into()),
            Some(axes) => {
                let order = |v: &[f64]| {
                    let mut idx: Vec<usize> = (0..v.len()).collect();
                    idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
                    idx
                };
                let (ox, oy) = (order(&axes[0]), order(&axes[1]));
                let ny = axes[1].len();
                let p = m.report.heatmap_percentile;
                for (c, ctl) in m.controllers.iter().enumerate() {
                    let gu = (ctl.gain_units[0].as_str(), ctl.gain_units[1].as_str());
                    let label = |axis: &GridAxis| {
                        let path = axis.path.as_str();
                        let name = match units(path, gu) {
                            Some(u) => format!("{path} ({u})"),
                            None => path.to_string(),
                        };
                        if axis.log {
                            format!("{name}, log spacing")
                        } else {
                            name
                        }
                    };
                    let coord = |axis: &GridAxis, x: f64| if axis.log { x.log10() } else { x };
                    for info in &metrics {
                        let mut cells = Vec::with_capacity(ox.len() * oy.len());
                        for &j in &oy {
                            for &i in &ox {
                                // The first grid varies slowest: g = i * ny + j.
                                let case = (i * ny + j) * n_ctl + c;
                                let mut v = values(info, case);
                                v.retain(|x| !x.is_nan());
                                v.sort_by(f64::total_cmp);
                                // Never settled ranks last; such a cell is grey.
                                cells.push(if v.is_empty() {
                                    f64::NAN
                                } else {
                                    ranked_percentile(&v, p)
                                });
                            }
                        }
                        let grey = if !cells.iter().any(|v| !v.is_finite()) {
                            ""
                        } else if info.never {
                            "; grey: not settled"
                        } else {
                            "; grey: no completed run"
                        };
                        let h = Heatmap {
                            title: format!(
                                "{}: {} of {} ({}{grey})",
                                ctl.label,
                                percentile_name(p),
                                info.title,
                                draws_text(m),
                            ),
                            x_label: label(&m.grid[0]),
                            y_label: label(&m.grid[1]),
                            value_label: format!("{} ({})", info.title, info.unit),
                            x: ox.iter().map(|&i| coord(&m.grid[0], axes[0][i])).collect(),
                            y: oy.iter().map(|&j| coord(&m.grid[1], axes[1][j])).collect(),
                            values: cells,
                            x_ticks: ox.iter().map(|&i| format!("{}", axes[0][i])).collect(),
                            y_ticks: oy.iter().map(|&j| format!("{}", axes[1][j])).collect(),
                            log_colour: true,
                            paths: Vec::new(),
                        };
                        let stem = format!("heatmap_{}_{}", info.key, slug(&ctl.label));
                        let text = |axis: &[f64], idx: &[usize]| -> Vec<String> {
                            idx.iter().map(|&i| format!("{}", axis[i])).collect()
                        };
                        let rows: Vec<Vec<Option<f64>>> = h
                            .values
                            .chunks(ox.len())
                            .map(|r| r.iter().map(|v| v.is_finite().then_some(*v)).collect())
                            .collect();
                        page_heatmaps.push(json!({
                            "key": stem,
                            "title": h.title,
                            "x_title": m.grid[0].path,
                            "y_title": m.grid[1].path,
                            "value_title": h.value_label,
                            "x": text(&axes[0], &ox),
                            "y": text(&axes[1], &oy),
                            "z": rows,
                        }));
                        save_heatmap(&h, dir, &stem)?;
                        stems.push(stem);
                    }
                }
            }
        }
    } else if m.grid.len() > 2 {
        notes.push(format!(
            "heat maps left out: they show two grids, the study has {}",
            m.grid.len()
        ));
    }
    let page = sweep_page(m, records, &metrics, page_heatmaps)?;
    atomic_write(&dir.join("report.html"), page.as_bytes())?;
    Ok((stems, notes))
}

/// The paired differences of `info` between each controller and the first,
/// draw by draw (the same draw index is the same sampled plant and
/// disturbance), per grid point; `None` when no draw completed under both.
fn paired_distributions(
    m: &Manifest,
    records: &[RunRecord],
    info: &MetricInfo,
) -> Option<Distributions> {
    let n_ctl = m.controllers.len();
    let draws = m.draws.unwrap_or(1).max(1);
    let mut v = vec![vec![None; draws]; m.case_count()];
    for r in records.iter().filter(|r| r.status == Status::Completed) {
        let case = r.grid_point * n_ctl + r.controller;
        if let (Some(slot), Some(x)) = (
            v.get_mut(case).and_then(|c| c.get_mut(r.draw)),
            info.value(&r.metrics),
        ) {
            *slot = Some(x * info.scale);
        }
    }
    let mut groups = Vec::new();
    for case in (0..m.case_count()).filter(|c| c % n_ctl != 0) {
        let first = case - case % n_ctl;
        let d: Vec<f64> = v[case]
            .iter()
            .zip(&v[first])
            .filter_map(|(a, b)| Some((*a)? - (*b)?))
            .collect();
        // As the distribution figures label a case: controller, grid values.
        let mut parts = Vec::new();
        if n_ctl > 2 || m.grid.is_empty() {
            parts.push(m.controllers[case % n_ctl].label.clone());
        }
        let mut rest = case / n_ctl;
        let mut values = Vec::new();
        for axis in m.grid.iter().rev() {
            let i = rest % axis.values.len();
            rest /= axis.values.len();
            values.push(match value_number(&axis.values[i]) {
                Some(x) => format!("{x}"),
                None => value_text(&axis.values[i]),
            });
        }
        values.reverse();
        if !values.is_empty() {
            parts.push(values.join(", "));
        }
        let label = parts.join(": ");
        groups.push((label, d));
    }
    if groups.iter().all(|(_, d)| d.is_empty()) {
        return None;
    }
    Some(Distributions {
        title: format!(
            "{}: {}{} minus {}'s, the same draw{} ({})",
            m.study,
            if n_ctl == 2 {
                format!("{}'s ", m.controllers[1].label)
            } else {
                String::new()
            },
            info.title,
            m.controllers[0].label,
            if m.grid.is_empty() {
                String::new()
            } else {
                let keys: Vec<&str> = m.grid.iter().map(|g| g.path.as_str()).collect();
                format!(", per {}", keys.join(", "))
            },
            draws_text(m)
        ),
        y_label: format!("difference of {} ({})", info.title, info.unit),
        groups,
    })
}

/// Most cases shown as box plots on the page.
const MAX_PAGE_BOXES: usize = 400;

/// The study's `report.html`: per metric the distribution of each case, and
/// where the controllers ran on the same draws, the paired differences to the
/// first controller (one value per draw); the heat maps on a log colour scale.
fn sweep_page(
    m: &Manifest,
    records: &[RunRecord],
    metrics: &[&MetricInfo],
    heatmaps: Vec<Value>,
) -> Result<String> {
    let n_ctl = m.controllers.len();
    let cases = m.case_count().min(MAX_PAGE_BOXES);
    // value[case][draw] of the completed runs, display units.
    let by_case = |info: &MetricInfo| -> Vec<Vec<Option<f64>>> {
        let draws = m.draws.unwrap_or(1).max(1);
        let mut v = vec![vec![None; draws]; m.case_count()];
        for r in records.iter().filter(|r| r.status == Status::Completed) {
            let case = r.grid_point * n_ctl + r.controller;
            if let (Some(slot), Some(x)) = (
                v.get_mut(case).and_then(|c| c.get_mut(r.draw)),
                info.value(&r.metrics),
            ) {
                *slot = Some(x * info.scale);
            }
        }
        v
    };
    let grid_text = |g: usize| -> String {
        let mut rest = g;
        let mut parts = Vec::new();
        for axis in m.grid.iter().rev() {
            let i = rest % axis.values.len();
            rest /= axis.values.len();
            parts.push(match value_number(&axis.values[i]) {
                Some(x) => format!("{}={x}", axis.path),
                None => format!("{}={}", axis.path, value_text(&axis.values[i])),
            });
        }
        parts.reverse();
        parts.join(", ")
    };
    let case_label = |case: usize| -> String {
        let (g, c) = (case / n_ctl, case % n_ctl);
        match (m.grid.is_empty(), n_ctl > 1) {
            (true, _) => m.controllers[c].label.clone(),
            (false, true) => format!("{}: {}", m.controllers[c].label, grid_text(g)),
            (false, false) => grid_text(g),
        }
    };
    let mut metric_json = Vec::new();
    for info in metrics {
        let v = by_case(info);
        let boxes: Vec<Value> = (0..cases)
            .map(|case| {
                json!({
                    "label": case_label(case),
                    "controller": case % n_ctl,
                    "values": v[case].iter().flatten().collect::<Vec<_>>(),
                })
            })
            .collect();
        // Paired: the same draw under controller c and controller 0.
        let mut paired = Vec::new();
        if n_ctl > 1 && m.draws.is_some() {
            for case in (0..cases).filter(|c| c % n_ctl != 0) {
                let first = case - case % n_ctl;
                let d: Vec<f64> = v[case]
                    .iter()
                    .zip(&v[first])
                    .filter_map(|(a, b)| Some((*a)? - (*b)?))
                    .collect();
                let g = case / n_ctl;
                let at = if m.grid.is_empty() {
                    String::new()
                } else {
                    format!(" ({})", grid_text(g))
                };
                paired.push(json!({
                    "label": format!(
                        "{} − {}{at}",
                        m.controllers[case % n_ctl].label, m.controllers[0].label
                    ),
                    "values": d,
                }));
            }
        }
        let all_positive = v.iter().flatten().flatten().all(|x| *x > 0.0);
        let spread = {
            let vals: Vec<f64> = v.iter().flatten().flatten().copied().collect();
            let lo = vals.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = vals.iter().copied().fold(0.0f64, f64::max);
            hi / lo
        };
        metric_json.push(json!({
            "key": info.key,
            "title": info.title,
            "unit": info.unit,
            "log": all_positive && spread > 30.0,
            "cases": boxes,
            "paired": paired,
        }));
    }
    let note = format!(
        "{} runs: {}{}.",
        records.len(),
        draws_text(m),
        if m.case_count() > MAX_PAGE_BOXES {
            format!(
                ", the first {MAX_PAGE_BOXES} of {} cases shown",
                m.case_count()
            )
        } else {
            String::new()
        }
    );
    let data = json!({
        "kind": "sweep",
        "title": m.study,
        "note": note,
        "metrics": metric_json,
        "heatmaps": heatmaps,
    });
    Ok(crate::report::html::page(
        &format!("spw sweep: {}", m.study),
        &data,
    ))
}

/// A box's label: the controller (when there are several) and the grid
/// values, which the title names.
fn short_label(m: &Manifest, case: &CaseSummary) -> String {
    let mut parts: Vec<String> = Vec::new();
    if m.controllers.len() > 1 || case.grid.is_empty() {
        parts.push(case.controller.clone());
    }
    let values: Vec<String> = case
        .grid
        .iter()
        .map(|g| match value_number(&g.value) {
            Some(x) => format!("{x}"),
            None => value_text(&g.value),
        })
        .collect();
    if !values.is_empty() {
        parts.push(values.join(", "));
    }
    parts.join(": ")
}

fn draws_text(m: &Manifest) -> String {
    match m.draws {
        Some(1) => "1 draw".into(),
        Some(d) => format!("{d} draws"),
        None => "nominal plant".into(),
    }
}

fn percentile_name(p: f64) -> String {
    if p == 50.0 {
        "median".into()
    } else {
        format!("{p}th percentile")
    }
}

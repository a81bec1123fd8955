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
                            format!("log10 of {name}")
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
                        };
                        let stem = format!("heatmap_{}_{}", info.key, slug(&ctl.label));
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
    Ok((stems, notes))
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

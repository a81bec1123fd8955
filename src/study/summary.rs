//! `summary.json` and `summary.md`: per case (controller at a grid point) the
//! 5th, 50th and 95th percentiles of each metric over the runs that
//! completed, and how many runs failed, saturated or never settled, with the
//! reasons of the failures.
//!
//! Percentiles interpolate linearly between order statistics (R type 7,
//! numpy's default; [`crate::report::plot::percentile`]). A stopped run's
//! metrics cover only the part before it stopped, so stopped runs are
//! counted, not pooled with the others.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use serde::{Deserialize, Serialize};

use super::manifest::Manifest;
use super::record::{RunRecord, Status};
use super::spec::value_text;
pub use crate::report::metrics::{METRICS, MetricInfo, metric};
use crate::report::plot::percentile;
use crate::sim::{Failure, Metrics};

/// The `p`-th percentile of ascending values that may end in `+inf` (never
/// reached), by linear interpolation between order statistics (R type 7):
/// `+inf` when the interpolation touches an infinite one.
pub fn ranked_percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let h = (sorted.len() - 1) as f64 * (p / 100.0).clamp(0.0, 1.0);
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(sorted.len() - 1);
    let frac = h - lo as f64;
    if frac == 0.0 {
        return sorted[lo];
    }
    if sorted[hi].is_infinite() {
        return f64::INFINITY;
    }
    percentile(sorted, p)
}

/// Percentiles of a metric over a case's completed runs that have it. For
/// settling, a run that never settles ranks last: a percentile it reaches is
/// `+inf` in memory, `null` in `summary.json` (as is a percentile without
/// values; the case's `completed` and `never_settled` tell which).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Percentiles {
    /// Runs that have a value (for settling: every completed run).
    pub n: usize,
    pub p5: Option<f64>,
    pub p50: Option<f64>,
    pub p95: Option<f64>,
}

impl Percentiles {
    /// Of the values (NaN left out, `+inf` ranked last).
    pub fn of(values: &[f64]) -> Percentiles {
        let mut v: Vec<f64> = values.iter().copied().filter(|x| !x.is_nan()).collect();
        v.sort_by(f64::total_cmp);
        let p = |q: f64| (!v.is_empty()).then(|| ranked_percentile(&v, q));
        Percentiles {
            n: v.len(),
            p5: p(5.0),
            p50: p(50.0),
            p95: p(95.0),
        }
    }
}

/// Stopped runs by kind.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Failures {
    pub diverged: usize,
    pub singular: usize,
    pub left_workspace: usize,
    pub controller: usize,
}

impl Failures {
    pub fn total(&self) -> usize {
        self.diverged + self.singular + self.left_workspace + self.controller
    }
}

/// Why one run stopped.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Reason {
    pub run: usize,
    pub kind: String,
    pub message: String,
}

/// A grid parameter's value at a case.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GridSetting {
    pub path: String,
    pub value: toml::Value,
}

/// One controller at one grid point.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CaseSummary {
    pub controller: String,
    pub grid: Vec<GridSetting>,
    pub runs: usize,
    pub completed: usize,
    pub failures: Failures,
    /// Runs with at least one saturated control step (they still have metrics).
    pub saturated: usize,
    /// Completed runs whose task error never stayed within the settling band.
    pub never_settled: usize,
    /// The first stopped runs of the case, by run index.
    pub reasons: Vec<Reason>,
    /// Percentiles per metric key.
    pub metrics: BTreeMap<String, Percentiles>,
}

/// `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    pub study: String,
    /// Runs in this output.
    pub runs: usize,
    /// Runs of the whole study.
    pub study_runs: usize,
    pub complete: bool,
    pub cases: Vec<CaseSummary>,
}

/// Reasons kept per case.
const MAX_REASONS: usize = 20;

impl Summary {
    /// What `spw sweep` prints: one line per case (at most `shown`, then a
    /// count of the rest) with its runs, failures by kind, saturated runs
    /// and the 5th, 50th and 95th percentiles of the RMS task error.
    pub fn overview(&self, m: &Manifest, shown: usize) -> String {
        let (s, mut out) = (self, String::new());
        for c in s.cases.iter().take(shown) {
            let f = &c.failures;
            let rms = &c.metrics["rms_task_error"];
            let rms = match (rms.p5, rms.p50, rms.p95) {
                (Some(a), Some(b), Some(d)) => {
                    format!("{:.4} / {:.4} / {:.4} mm", a * 1e3, b * 1e3, d * 1e3)
                }
                _ => "no value".into(),
            };
            let _ = writeln!(
                out,
                "  {}: {} runs, {} completed ({} diverged, {} singular, {} left the workspace, {} controller errors), {} saturated; RMS task error p5/p50/p95 {rms}",
                case_label(m, c),
                c.runs,
                c.completed,
                f.diverged,
                f.singular,
                f.left_workspace,
                f.controller,
                c.saturated
            );
        }
        if s.cases.len() > shown {
            let _ = writeln!(
                out,
                "  ... and {} more cases (summary.md)",
                s.cases.len() - shown
            );
        }
        out
    }

    /// The summary of `records` (sorted by run index).
    pub fn of(m: &Manifest, records: &[RunRecord]) -> Summary {
        let n_ctl = m.controllers.len();
        let mut cases: Vec<Vec<&RunRecord>> = vec![Vec::new(); m.case_count()];
        for r in records {
            cases[r.grid_point * n_ctl + r.controller].push(r);
        }
        let cases = cases
            .iter()
            .enumerate()
            .map(|(i, runs)| {
                let (g, c) = (i / n_ctl, i % n_ctl);
                let mut failures = Failures::default();
                let mut reasons = Vec::new();
                for r in runs {
                    if let Status::Stopped(kind) = r.status {
                        *match kind {
                            Failure::Diverged => &mut failures.diverged,
                            Failure::Singular => &mut failures.singular,
                            Failure::LeftWorkspace => &mut failures.left_workspace,
                            Failure::Controller => &mut failures.controller,
                        } += 1;
                        if reasons.len() < MAX_REASONS {
                            reasons.push(Reason {
                                run: r.run,
                                kind: r.status.as_str().to_string(),
                                message: r.failure_message.clone().unwrap_or_default(),
                            });
                        }
                    }
                }
                let completed: Vec<&Metrics> = runs
                    .iter()
                    .filter(|r| r.status == Status::Completed)
                    .map(|r| &r.metrics)
                    .collect();
                let metrics = METRICS
                    .iter()
                    .map(|info| {
                        let v: Vec<f64> = completed.iter().filter_map(|x| info.value(x)).collect();
                        (info.key.to_string(), Percentiles::of(&v))
                    })
                    .collect();
                CaseSummary {
                    controller: m.controllers[c].label.clone(),
                    grid: m
                        .grid
                        .iter()
                        .zip(m.grid_values(g))
                        .map(|(a, v)| GridSetting {
                            path: a.path.clone(),
                            value: v.clone(),
                        })
                        .collect(),
                    runs: runs.len(),
                    completed: completed.len(),
                    failures,
                    saturated: runs
                        .iter()
                        .filter(|r| r.metrics.saturated_steps > 0)
                        .count(),
                    never_settled: completed
                        .iter()
                        .filter(|x| x.settling_time.is_none())
                        .count(),
                    reasons,
                    metrics,
                }
            })
            .collect();
        Summary {
            study: m.study.clone(),
            runs: records.len(),
            study_runs: m.runs,
            complete: records.len() == m.runs,
            cases,
        }
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("a summary serialises") + "\n"
    }
}

/// A number with 4 significant digits, for tables.
pub fn sig(x: f64) -> String {
    if !x.is_finite() {
        return x.to_string();
    }
    if x == 0.0 {
        return "0".into();
    }
    let mag = x.abs().log10().floor();
    if !(-3.0..5.0).contains(&mag) {
        return format!("{x:.3e}");
    }
    let decimals = (3.0 - mag).max(0.0) as usize;
    format!("{x:.decimals$}")
}

/// How a case is named in tables and figures: its controller (when the study
/// has several) and its grid values.
pub fn case_label(m: &Manifest, case: &CaseSummary) -> String {
    let grid: Vec<String> = case
        .grid
        .iter()
        .map(|g| {
            let key = g.path.rsplit('.').next().unwrap_or(&g.path);
            format!("{key} = {}", value_text(&g.value))
        })
        .collect();
    match (m.controllers.len() > 1 || grid.is_empty(), grid.is_empty()) {
        (true, true) => case.controller.clone(),
        (true, false) => format!("{}, {}", case.controller, grid.join(", ")),
        (false, _) => grid.join(", "),
    }
}

/// `summary.md`: failures, then the percentiles of the report's metrics.
pub fn markdown(m: &Manifest, s: &Summary) -> String {
    let mut md = format!("# Study `{}`\n\n", m.study);
    if let Some(d) = &m.description {
        md.push_str(d.trim());
        md.push_str("\n\n");
    }
    let grid_dims: Vec<String> = m.grid.iter().map(|g| g.values.len().to_string()).collect();
    let draws = match m.draws {
        Some(d) => format!("{d} Monte Carlo draws (seed {})", m.seed),
        None => "the nominal plant".to_string(),
    };
    let _ = write!(
        md,
        "{} runs: {draws} x {} grid point{} x {} controller{}.",
        m.runs,
        if grid_dims.is_empty() {
            "1".to_string()
        } else {
            grid_dims.join(" x ")
        },
        if m.grid_size() == 1 { "" } else { "s" },
        m.controllers.len(),
        if m.controllers.len() == 1 { "" } else { "s" },
    );
    if !s.complete {
        let _ = write!(
            md,
            " **This output holds {} of them** (join the parts with `spw sweep merge`).",
            s.runs
        );
    }
    md.push_str("\n\nControllers:\n\n");
    for c in &m.controllers {
        let settings: Vec<String> = c
            .controller
            .iter()
            .map(|(k, v)| format!("{k} = {}", value_text(v)))
            .collect();
        let _ = writeln!(md, "- `{}` ({}): {}", c.label, c.name, settings.join(", "));
    }
    if !m.vary.is_empty() {
        md.push_str("\nVaried per draw:\n\n");
        for v in &m.vary {
            let _ = writeln!(md, "- `{}`: {}", v.path, describe_variation(v));
        }
    }

    md.push_str("\n## Failures\n\n");
    md.push_str("| case | runs | completed | diverged | singular | left workspace | controller error | saturated | never settled |\n");
    md.push_str("|---|---|---|---|---|---|---|---|---|\n");
    for c in &s.cases {
        let f = &c.failures;
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            case_label(m, c),
            c.runs,
            c.completed,
            f.diverged,
            f.singular,
            f.left_workspace,
            f.controller,
            c.saturated,
            c.never_settled
        );
    }
    let stopped: Vec<(&CaseSummary, &Reason)> = s
        .cases
        .iter()
        .flat_map(|c| c.reasons.iter().map(move |r| (c, r)))
        .collect();
    if !stopped.is_empty() {
        md.push_str("\nStopped runs (the first of each case):\n\n");
        for (c, r) in stopped {
            let _ = writeln!(
                md,
                "- run {} ({}): {}: {}",
                r.run,
                case_label(m, c),
                r.kind,
                r.message
            );
        }
    }

    md.push_str("\n## Metrics\n\n5th / 50th / 95th percentiles over the completed runs (\"never\": that share of the runs never settled).\n\n| case |");
    let shown: Vec<&MetricInfo> = m
        .report
        .metrics
        .iter()
        .filter_map(|k| metric(k).ok())
        .collect();
    for info in &shown {
        let _ = write!(md, " {} ({}) |", info.title, info.unit);
    }
    md.push_str("\n|---|");
    for _ in &shown {
        md.push_str("---|");
    }
    md.push('\n');
    for c in &s.cases {
        let _ = write!(md, "| {} |", case_label(m, c));
        for info in &shown {
            let p = &c.metrics[info.key];
            let show = |x: f64| {
                if x.is_infinite() {
                    "never".to_string()
                } else {
                    sig(x * info.scale)
                }
            };
            let cell = match (p.p5, p.p50, p.p95) {
                (Some(a), Some(b), Some(d)) => format!("{} / {} / {}", show(a), show(b), show(d)),
                _ => "no value".to_string(),
            };
            let _ = write!(md, " {cell} |");
        }
        md.push('\n');
    }
    md
}

fn describe_variation(v: &super::draw::Variation) -> String {
    use super::draw::{Distribution, Elements, Scale, Truncation};
    let mut s = match v.distribution {
        Distribution::Uniform { min, max } => format!("uniform on [{min}, {max}]"),
        Distribution::Normal { mean, std } => format!("normal, mean {mean}, std {std}"),
        Distribution::LogNormal { mu, sigma } => {
            format!("log-normal, median {}, sigma {sigma}", sig(mu.exp()))
        }
    };
    if v.lower.is_some() || v.upper.is_some() {
        let how = match v.truncate {
            Truncation::Reject => "truncated",
            Truncation::Clamp => "clamped",
        };
        let _ = write!(
            s,
            ", {how} to [{}, {}]",
            v.lower.map_or("-inf".into(), |x| x.to_string()),
            v.upper.map_or("inf".into(), |x| x.to_string())
        );
    }
    if v.scale == Scale::Relative {
        let _ = write!(
            s,
            ", times the base value of `{}`",
            v.relative_to.as_deref().unwrap_or(&v.path)
        );
    }
    if v.is_array && v.len > 1 {
        s.push_str(match v.elements {
            Elements::Independent => ", each element drawn independently",
            Elements::Same => ", one draw for all elements",
        });
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_interpolate_between_order_statistics() {
        let p = Percentiles::of(&[4.0, 1.0, 3.0, 2.0, f64::NAN, 5.0]);
        assert_eq!(p.n, 5);
        // h = (n - 1) p: 0.2 -> 1.2, 2 -> 3, 3.8 -> 4.8.
        assert_eq!(p.p5, Some(1.2));
        assert_eq!(p.p50, Some(3.0));
        assert_eq!(p.p95, Some(4.8));
        assert_eq!(Percentiles::of(&[]).p50, None);
        // Never settled ranks last.
        let inf = f64::INFINITY;
        let p = Percentiles::of(&[0.2, inf, 0.1, inf]);
        assert_eq!(p.n, 4);
        assert_eq!(p.p5, Some(0.1 + 0.15 * 0.1));
        assert_eq!(p.p50, Some(inf));
        assert_eq!(ranked_percentile(&[0.1, 0.2, inf], 50.0), 0.2);
        assert_eq!(ranked_percentile(&[0.1, 0.2, inf], 51.0), inf);
    }

    #[test]
    fn table_numbers_keep_four_significant_digits() {
        assert_eq!(sig(0.23756), "0.2376");
        assert_eq!(sig(123.456), "123.5");
        assert_eq!(sig(0.0), "0");
        assert_eq!(sig(1.5e-6), "1.500e-6");
    }
}

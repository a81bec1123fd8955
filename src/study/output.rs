//! The files of a finished study output, written the same way by `spw sweep`
//! and `spw sweep merge`:
//!
//! - `study.json`: the manifest ([`Manifest`]);
//! - `study.toml`: the study file as given; `scenario.toml`: the base
//!   scenario, resolved;
//! - `runs.csv`: one row per run, sorted by run index; `timing.csv`: the
//!   wall-clock time of each run;
//! - `summary.json`, `summary.md`;
//! - figures (PNG and SVG), unless `[report] figures = false`.

use std::path::Path;

use crate::error::{Context, Result};

use super::figures::write_figures;
use super::manifest::Manifest;
use super::record::{RunRecord, runs_csv, timing_csv};
use super::summary::{Summary, markdown};
use crate::report::output::atomic_write;

/// The texts a study output copies verbatim.
pub struct Sources<'a> {
    /// The study file.
    pub study_toml: &'a str,
    /// The base scenario, resolved.
    pub scenario_toml: &'a str,
}

/// What was written.
pub struct Written {
    pub summary: Summary,
    pub figures: Vec<String>,
    /// Figures left out, and why.
    pub notes: Vec<String>,
}

/// Writes a study output into `dir` (a staging folder); `records` sorted by run.
pub fn write_output(
    dir: &Path,
    m: &Manifest,
    sources: &Sources,
    records: &[RunRecord],
    figures: bool,
) -> Result<Written> {
    let put = |name: &str, text: &str| {
        atomic_write(&dir.join(name), text.as_bytes()).with_context(|| format!("writing {name}"))
    };
    put("study.json", &m.to_json())?;
    put("study.toml", sources.study_toml)?;
    put("scenario.toml", sources.scenario_toml)?;
    put("runs.csv", &runs_csv(m, records))?;
    put("timing.csv", &timing_csv(records))?;
    let summary = Summary::of(m, records);
    put("summary.json", &summary.to_json())?;
    let (figures, notes) = if figures && m.report.figures && !records.is_empty() {
        write_figures(dir, m, &summary, records)?
    } else {
        (Vec::new(), Vec::new())
    };
    let mut md = markdown(m, &summary);
    if !notes.is_empty() {
        md.push_str("\nFigures: ");
        md.push_str(&notes.join("; "));
        md.push_str(".\n");
    }
    put("summary.md", &md)?;
    Ok(Written {
        summary,
        figures,
        notes,
    })
}

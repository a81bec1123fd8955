//! `spw report DIR`: rebuilds `DIR/report.html` from the files of a run
//! (`scenario.toml`, `timeseries.csv`, `summary.json`) or of a comparison
//! (`compare.csv` and one such folder per controller).

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::Args;
use spw::report::html::{self, LoadedRun};

#[derive(Args)]
pub struct ReportArgs {
    /// A folder written by `spw simulate` or `spw compare`.
    dir: PathBuf,
}

pub fn report(a: ReportArgs) -> Result<()> {
    let dir = &a.dir;
    let page = if dir.join("compare.csv").is_file() {
        let mut reader = csv::Reader::from_path(dir.join("compare.csv"))
            .with_context(|| format!("reading {}", dir.join("compare.csv").display()))?;
        let mut names = Vec::new();
        for record in reader.records() {
            let record = record.context("reading compare.csv")?;
            names.push((record[0].to_string(), record[1].to_string()));
        }
        let loaded: Vec<LoadedRun> = names
            .iter()
            .map(|(name, _)| LoadedRun::read(&dir.join(name)))
            .collect::<spw::Result<_>>()?;
        let views: Vec<_> = loaded
            .iter()
            .zip(&names)
            .map(|(run, (name, label))| run.view(name, label))
            .collect();
        let scenario = loaded.first().map_or("", |r| r.scenario.name.as_str());
        html::runs_page(&format!("spw compare: {scenario}"), &views)?
    } else if dir.join("timeseries.csv").is_file() {
        let run = LoadedRun::read(dir)?;
        let controller = run.controller();
        html::runs_page(
            &format!("spw simulate: {}, {controller}", run.scenario.name),
            &[run.view(".", &controller)],
        )?
    } else {
        bail!(
            "{} holds neither a run (timeseries.csv) nor a comparison (compare.csv)",
            dir.display()
        );
    };
    let path = dir.join("report.html");
    html::write_page(&path, &page)?;
    say!("wrote {}", path.display());
    Ok(())
}

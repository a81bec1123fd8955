//! `spw report DIR`: rebuilds `DIR/report.html` from the files of a run
//! (`scenario.toml`, `timeseries.csv`, `summary.json`) or of a comparison
//! (`compare.csv` and one such folder per controller).

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

#[derive(Args)]
pub struct ReportArgs {
    /// A folder written by `spw simulate` or `spw compare`.
    dir: PathBuf,
}

pub fn report(a: ReportArgs) -> Result<()> {
    let path = spw::report::html::rebuild(&a.dir)?;
    say!("wrote {}", path.display());
    Ok(())
}

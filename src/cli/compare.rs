//! `spw compare`: one scenario under the four controllers of the paper's
//! discussion ([`spw::report::compare`]).

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use spw::report::compare::compare as run_comparison;
use spw::report::output::{StagedDir, check_destination};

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

pub fn compare(a: CompareArgs) -> Result<()> {
    let base = load_scenario(a.file.as_deref())?;
    let target = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(format!("{}-compare", base.name)));
    check_destination(&target)?;
    let comparison = run_comparison(&base)?;
    let dir = StagedDir::new(&target)?;
    comparison.write(&dir.path(""), base.output.figures && !a.no_figures)?;
    let written = dir.commit()?;
    for (v, out) in &comparison.runs {
        print_summary(&v.scenario, out, &written.join(v.key));
    }
    say!();
    print!("{}", comparison.markdown());
    say!("wrote {}", written.display());
    Ok(())
}

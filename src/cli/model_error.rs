//! `spw model-error`: the lumped estimate against the full model along the
//! scenario's reference motion ([`spw::report::model_error`]).

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;
use spw::report::model_error::ModelErrorReport;
use spw::report::output::{StagedDir, check_destination};

use super::simulate::load_scenario;

#[derive(Args)]
pub struct ModelErrorArgs {
    /// Scenario file whose plant, estimate and trajectory are compared (default: the paper's experiment).
    file: Option<PathBuf>,
    /// Output folder (default: out/model-error/).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Sampling step along the trajectory, s.
    #[arg(long, default_value_t = 0.001)]
    step: f64,
}

pub fn model_error(a: ModelErrorArgs) -> Result<()> {
    anyhow::ensure!(
        a.step.is_finite() && a.step > 0.0,
        "--step must be a positive number of seconds, got {}",
        a.step
    );
    let scenario = load_scenario(a.file.as_deref())?;
    let target = a.out.unwrap_or_else(|| PathBuf::from("out/model-error"));
    check_destination(&target)?;
    let report = ModelErrorReport::of(&scenario, a.step)?;
    let dir = StagedDir::new(&target)?;
    report.write(&dir.path(""))?;
    let written = dir.commit()?;
    say!(
        "{} estimate against the full model (the plant), along the {} trajectory, {} samples:",
        report.estimate,
        report.trajectory,
        report.samples.len()
    );
    print!("{}", report.markdown());
    say!("wrote {}", written.display());
    Ok(())
}

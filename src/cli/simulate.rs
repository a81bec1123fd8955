//! `spw simulate` and `spw compare`.

use std::path::{Path, PathBuf};

use anyhow::{Result, bail};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use spw::report::output::check_destination;
use spw::report::run;
use spw::scenario::{RunOutput, Scenario};
use spw::sim::Outcome;

#[derive(Args)]
pub struct SimulateArgs {
    /// Scenario file (TOML); default: the paper's experiment.
    file: Option<PathBuf>,
    /// Output folder (default: out/<scenario name>/).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Skip the figures (for benchmarks).
    #[arg(long)]
    no_figures: bool,
}

/// The scenario of a command line: a file, or the embedded default, with
/// its warnings ([`Scenario::warnings`]) on standard error.
pub fn load_scenario(file: Option<&Path>) -> Result<Scenario> {
    let scenario = match file {
        Some(f) => Scenario::from_file(f)?,
        None => Scenario::default(),
    };
    print_warnings(&scenario);
    Ok(scenario)
}

/// Prints a scenario's warnings to standard error, one line each. A scenario
/// whose warnings cannot be computed (a reference that leaves the workspace,
/// say) gets none here: the run's own checks refuse it, with more context.
pub fn print_warnings(scenario: &Scenario) {
    for w in scenario.warnings().unwrap_or_default() {
        eprintln!("warning: {w}");
    }
}

fn progress_bar(label: &str) -> ProgressBar {
    let bar = ProgressBar::new(1000);
    bar.set_style(
        ProgressStyle::with_template(
            "{prefix:>12} [{bar:40}] {percent:>3}% {elapsed_precise} (eta {eta})",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    bar.set_prefix(label.to_string());
    bar
}

/// The one-screen summary of a run, and where its files are.
pub fn print_summary(scenario: &Scenario, out: &RunOutput, dir: &Path) {
    print!("{}", run::summary_text(scenario, out));
    say!("  wrote {}", dir.display());
}

pub fn simulate(a: SimulateArgs) -> Result<()> {
    let scenario = load_scenario(a.file.as_deref())?;
    let target = a.out.clone().unwrap_or_else(|| scenario.output_dir());
    let figures_on = scenario.output.figures && !a.no_figures;
    check_destination(&target)?;
    let bar = progress_bar(&scenario.name);
    let (dir, out) = run::run_to_folder(&scenario, &target, figures_on, &mut |f| {
        bar.set_position((f * 1000.0) as u64)
    })?;
    bar.finish_and_clear();
    if figures_on && !out.result.rows.is_empty() {
        dir.write(
            "report.html",
            spw::report::html::simulate_page(&scenario, &out)?.as_bytes(),
        )?;
    }
    let written = dir.commit()?;
    print_summary(&scenario, &out, &written);
    if let Outcome::Stopped { message, .. } = &out.result.outcome {
        bail!(
            "the run stopped early: {message} (the log up to that moment is in {})",
            written.display()
        );
    }
    Ok(())
}

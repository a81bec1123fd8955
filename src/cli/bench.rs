//! `spw bench integrators`: the work-precision study of the plant's
//! integrators ([`spw::study::bench`]).

use std::path::PathBuf;

use anyhow::Result;
use clap::{Args, Subcommand};
use spw::report::output::{StagedDir, check_destination};
use spw::study::bench::{default_methods, work_precision};

use super::simulate::load_scenario;

#[derive(Subcommand)]
pub enum BenchCommand {
    /// Joint error against a far tighter reference, and wall time, for RK4 at several steps
    /// and Dormand-Prince 5(4) at several tolerances; writes the work-precision figure and table.
    Integrators(IntegratorsArgs),
}

#[derive(Args)]
pub struct IntegratorsArgs {
    /// Scenario file (default: the paper's experiment).
    file: Option<PathBuf>,
    /// Output folder (default: out/bench-integrators/).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Timed runs per setting (the median is kept).
    #[arg(long, default_value_t = 5)]
    repeats: usize,
}

pub fn run(cmd: BenchCommand) -> Result<()> {
    let BenchCommand::Integrators(a) = cmd;
    let scenario = load_scenario(a.file.as_deref())?;
    let target = a
        .out
        .unwrap_or_else(|| PathBuf::from("out/bench-integrators"));
    check_destination(&target)?;
    let period = 1.0 / scenario.sim.control_rate;
    let study = work_precision(
        &scenario,
        &default_methods(period),
        a.repeats,
        &mut |label| eprintln!("  running {label}"),
    )?;
    let dir = StagedDir::new(&target)?;
    study.write(&dir.path(""))?;
    let written = dir.commit()?;
    say!("{}", study.headline());
    say!(
        "wall time: median of {} runs of the closed loop",
        study.repeats
    );
    print!("{}", study.markdown());
    say!("wrote {}", written.display());
    Ok(())
}

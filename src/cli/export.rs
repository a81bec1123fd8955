//! `spw export fmu` and `spw export mjcf`: a scenario's wrist and controller
//! in other tools' standards (docs/cosimulation.md).

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use spw::export::{fmu, mjcf};
use spw::report::output::atomic_write;

use super::simulate::load_scenario;

#[derive(Subcommand)]
pub enum ExportCommand {
    /// An FMI 2.0 co-simulation FMU of the plant (the full model) or of the controller.
    Fmu(FmuArgs),
    /// The wrist as a MuJoCo MJCF model (ten bodies, loops closed by equality constraints).
    Mjcf(MjcfArgs),
}

#[derive(Args)]
pub struct FmuArgs {
    /// Scenario file (TOML); default: the paper's experiment.
    file: Option<PathBuf>,
    /// Which unit: the plant or the controller.
    #[arg(long, value_parser = ["plant", "controller"])]
    part: String,
    /// The FMU to write (.fmu).
    #[arg(long)]
    out: PathBuf,
    /// The shared library of the spw-fmu crate (default: libspw_fmu.so beside
    /// this executable, where `cargo build --release -p spw-fmu` puts it).
    #[arg(long)]
    library: Option<PathBuf>,
}

#[derive(Args)]
pub struct MjcfArgs {
    /// Scenario file (TOML); default: the paper's experiment.
    file: Option<PathBuf>,
    /// The MJCF file to write (.xml).
    #[arg(long)]
    out: PathBuf,
}

pub fn run(cmd: ExportCommand) -> Result<()> {
    match cmd {
        ExportCommand::Fmu(a) => export_fmu(a),
        ExportCommand::Mjcf(a) => export_mjcf(a),
    }
}

fn export_fmu(a: FmuArgs) -> Result<()> {
    let scenario = load_scenario(a.file.as_deref())?;
    let part = fmu::Part::parse(&a.part)?;
    let library = match a.library {
        Some(l) => l,
        None => fmu::default_library().with_context(|| {
            format!(
                "no {} beside this executable: build it with `cargo build --release -p spw-fmu`, \
                 or name it with --library",
                fmu::LIBRARY_NAME
            )
        })?,
    };
    let d = fmu::write_fmu(&scenario, part, &library, &a.out)
        .with_context(|| format!("exporting the {} FMU", part.name()))?;
    say!(
        "wrote {} ({} unit of scenario {}, {} variables, GUID {})",
        a.out.display(),
        part.name(),
        scenario.name,
        d.variables.len(),
        d.guid
    );
    Ok(())
}

fn export_mjcf(a: MjcfArgs) -> Result<()> {
    let scenario = load_scenario(a.file.as_deref())?;
    let model = mjcf::Mjcf::from_scenario(&scenario).context("building the MJCF model")?;
    atomic_write(&a.out, model.xml.as_bytes())?;
    say!(
        "wrote {} (MuJoCo model of scenario {}: {} bodies, keyframe at q = {:?} rad)",
        a.out.display(),
        scenario.name,
        model.bodies,
        model.keyframe_q
    );
    Ok(())
}

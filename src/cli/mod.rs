//! Command-line interface: parsing and printing only; every computation is a
//! library call.

/// `println!` for the human-readable output: a closed pipe (`spw ... | head`)
/// ends the output quietly instead of panicking; another failure is reported
/// on standard error.
macro_rules! say {
    () => {
        say!("")
    };
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        if let Err(e) = writeln!(std::io::stdout().lock(), $($arg)*) {
            if e.kind() != std::io::ErrorKind::BrokenPipe {
                eprintln!("warning: writing standard output: {e}");
            }
        }
    }};
}

mod bench;
mod compare;
mod eval;
mod export;
mod fuzzy;
mod kinematics;
mod model_error;
mod report;
mod simulate;
mod study;

use std::process::ExitCode;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "spw",
    version,
    about = "The 3-RSR spheroid parallel wrist: kinematics, dynamics, control, simulation"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Replace an output folder (or a file in its place) that spw did not write.
    #[arg(long, global = true)]
    force: bool,
}

#[derive(Subcommand)]
enum Command {
    /// Inverse kinematics: joint angles for a platform centre (mm by default).
    Ik(kinematics::IkArgs),
    /// Forward kinematics: platform pose for joint angles (degrees by default).
    Fk(kinematics::FkArgs),
    /// Sample the reachable workspace (knee out) on a grid, write a CSV and print a summary.
    Workspace(kinematics::WorkspaceArgs),
    /// Joint angles along the paper's trajectory (the paper's section IV).
    Trajectory(kinematics::TrajectoryArgs),
    /// Fuzzy inference systems (MATLAB .fis files or `default`): evaluate, view the rules, show, plot, draw the surface.
    Fuzzy {
        #[command(subcommand)]
        cmd: fuzzy::FuzzyCommand,
    },
    /// Run a scenario (default: the paper's experiment) and write its log, summary and figures.
    Simulate(simulate::SimulateArgs),
    /// How far the lumped estimate is from the full model along the scenario's trajectory.
    ModelError(model_error::ModelErrorArgs),
    /// Run a scenario under PID, computed-torque PD, fuzzy computed-torque PD and the ideal computed torque.
    Compare(compare::CompareArgs),
    /// Run a study of many runs (Monte Carlo draws, grids, several controllers) in parallel;
    /// `spw sweep merge` joins the outputs of its shards.
    Sweep(study::SweepArgs),
    /// Choose controller settings that minimise a study's [tune] objective over its draws.
    Tune(study::TuneArgs),
    /// Export the wrist and its controller: FMI 2.0 co-simulation FMUs, a MuJoCo MJCF model.
    Export {
        #[command(subcommand)]
        cmd: export::ExportCommand,
    },
    /// Rebuild report.html (3D view, interactive plots) from the files of a run or comparison.
    Report(report::ReportArgs),
    /// Benchmarks: `spw bench integrators`, the integrators' work-precision study.
    Bench {
        #[command(subcommand)]
        cmd: bench::BenchCommand,
    },
    /// Machine-readable interface: JSON Lines requests on stdin, one JSON reply per line on stdout.
    Eval,
}

/// Writes a command's text to standard output. A reader that closed the pipe
/// early (`spw trajectory | head`) has all it wanted: not an error, and no panic
/// as `println!` would.
pub fn emit(text: &str) -> anyhow::Result<()> {
    use anyhow::Context;
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        result => result.context("writing standard output"),
    }
}

/// Parses the command line and runs it; errors print as one clear message.
pub fn main() -> ExitCode {
    let matches = Cli::command().get_matches();
    let cli = Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit());
    // The command's name, as recorded in the manifest of its output folders.
    let name = matches.subcommand_name().unwrap_or("spw");
    spw::report::output::set_writer(name, cli.force);
    // An interrupted command leaves no staging folder behind (the old output
    // stays, or the new one is complete); exit status 130 as after SIGINT.
    // Not for `spw eval`, which writes no file: the handler is a thread, and
    // a thread's first allocation makes glibc reserve a 64 MB malloc arena,
    // which under the 100 MB `ulimit -v` of the eval memory tests left too
    // little room whenever that thread started before the cache had filled
    // (one run in 20 to 40 failed a 5.6 MB allocation).
    if !matches!(cli.command, Command::Eval)
        && let Err(e) = ctrlc::set_handler(|| {
            spw::report::output::remove_staging();
            std::process::exit(130);
        })
    {
        eprintln!("warning: cannot catch SIGINT/SIGTERM: {e}");
    }
    let result = match cli.command {
        Command::Ik(a) => kinematics::ik(a),
        Command::Fk(a) => kinematics::fk(a),
        Command::Workspace(a) => kinematics::workspace(a),
        Command::Trajectory(a) => kinematics::trajectory(a),
        Command::Fuzzy { cmd } => fuzzy::run(cmd),
        Command::Simulate(a) => simulate::simulate(a),
        Command::ModelError(a) => model_error::model_error(a),
        Command::Compare(a) => compare::compare(a),
        Command::Sweep(a) => study::sweep(a),
        Command::Tune(a) => study::tune(a),
        Command::Export { cmd } => export::run(cmd),
        Command::Report(a) => report::report(a),
        Command::Bench { cmd } => bench::run(cmd),
        Command::Eval => eval::run(),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // Formatted by hand: anyhow's Debug form would print a backtrace when RUST_BACKTRACE is set.
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

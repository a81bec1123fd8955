//! `spw sweep`, `spw sweep merge` and `spw tune`: studies of many runs.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use clap::{Args, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use spw::report::output::check_destination;
use spw::study::summary::Summary;
use spw::study::tune::Evaluation;
use spw::study::{Manifest, Study, Subset, SweepOptions};

#[derive(Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SweepArgs {
    #[command(subcommand)]
    command: Option<SweepCommand>,
    /// Study file (TOML, see docs/studies.md).
    #[arg(required = true)]
    study: Option<PathBuf>,
    /// Output folder (default: out/<study name>/, or out/<name>-shard-K-of-N/ for a shard).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Only these runs, e.g. 17,42,100-120; each also gets its full log in run-<k>/.
    #[arg(long)]
    runs: Option<String>,
    /// Only part K of N disjoint parts (1 <= K <= N), e.g. for a Slurm array job.
    #[arg(long, conflicts_with = "runs")]
    shard: Option<String>,
    /// Worker threads (default: one per core).
    #[arg(long)]
    threads: Option<usize>,
    /// Discard the unfinished output of an earlier invocation instead of resuming it.
    #[arg(long)]
    restart: bool,
    /// Skip the figures.
    #[arg(long)]
    no_figures: bool,
}

#[derive(Subcommand)]
enum SweepCommand {
    /// Join the outputs of a study's shards into the output of the whole study.
    Merge(MergeArgs),
}

#[derive(Args)]
struct MergeArgs {
    /// The shards' output folders.
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    /// The merged output folder.
    #[arg(long)]
    out: PathBuf,
    /// Skip the figures.
    #[arg(long)]
    no_figures: bool,
}

#[derive(Args)]
pub struct TuneArgs {
    /// Study file with a [tune] section (see docs/studies.md).
    study: PathBuf,
    /// Output folder (default: out/<study name>-tune/).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Optimiser iterations (default: [tune] iterations).
    #[arg(long)]
    iterations: Option<u64>,
    /// Worker threads (default: one per core).
    #[arg(long)]
    threads: Option<usize>,
    /// Skip the history figure.
    #[arg(long)]
    no_figures: bool,
}

fn progress_bar() -> ProgressBar {
    let bar = ProgressBar::new(0);
    bar.set_style(
        ProgressStyle::with_template(
            "{prefix} [{bar:40}] {pos}/{len} runs, {per_sec}, {elapsed} elapsed, eta {eta}",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    bar
}

fn print_cases(m: &Manifest, s: &Summary) {
    print!("{}", s.overview(m, 12));
}

pub fn sweep(a: SweepArgs) -> Result<()> {
    if let Some(SweepCommand::Merge(m)) = a.command {
        return merge(m);
    }
    let file = a.study.expect("clap requires the study file");
    let study = Study::from_file(&file)?;
    // The base scenario's warnings; a variation can change friction per run.
    super::simulate::print_warnings(&study.base);
    let subset = match (&a.runs, &a.shard) {
        (Some(r), _) => Subset::parse_runs(r)?,
        (None, Some(s)) => Subset::parse_shard(s)?,
        (None, None) => Subset::All,
    };
    let target = a.out.clone().unwrap_or_else(|| {
        let name = match subset.tag() {
            Some(tag) => format!("{}-{tag}", study.name),
            None => study.name.clone(),
        };
        Path::new("out").join(name)
    });
    check_destination(&target)?;
    let bar = progress_bar();
    bar.set_prefix(study.name.clone());
    let started = |done: usize, todo: usize| {
        if done > 0 {
            bar.println(format!("resuming: {done} runs already done"));
        }
        bar.set_length(todo as u64);
        bar.reset_eta();
    };
    let figures = !a.no_figures;
    let on_run = |_: &spw::study::PlannedRun, _: &spw::scenario::RunOutput, _: &Path| {
        bar.inc(1);
        Ok(())
    };
    let clock = Instant::now();
    let result = spw::study::sweep(
        &study,
        &target,
        &SweepOptions {
            subset,
            threads: a.threads,
            restart: a.restart,
            figures,
            started: Some(&started),
            on_run: Some(&on_run),
        },
    );
    bar.finish_and_clear();
    let result = result.with_context(|| format!("study `{}`", study.name))?;
    let m = Manifest::of(&study)?;
    say!(
        "study {}: {} of {} runs ({} now, {} resumed) in {:.1} s",
        study.name,
        result.records.len(),
        study.run_count(),
        result.ran,
        result.resumed,
        clock.elapsed().as_secs_f64()
    );
    print_cases(&m, &result.written.summary);
    for note in &result.written.notes {
        say!("  note: {note}");
    }
    say!("wrote {}", result.dir.display());
    Ok(())
}

fn merge(a: MergeArgs) -> Result<()> {
    let result = spw::study::merge(&a.dirs, &a.out, !a.no_figures)?;
    let text = std::fs::read_to_string(result.dir.join("study.json"))?;
    let m = Manifest::from_json(&text)?;
    say!(
        "merged {} folders: {} runs of study {}",
        a.dirs.len(),
        result.records.len(),
        m.study
    );
    print_cases(&m, &result.written.summary);
    say!("wrote {}", result.dir.display());
    Ok(())
}

fn show(values: &[f64], study: &Study) -> String {
    let t = study.tune.as_ref().expect("checked by tune");
    t.parameters
        .iter()
        .zip(values)
        .map(|(p, v)| format!("{} = {v:.6}", p.path))
        .collect::<Vec<_>>()
        .join(", ")
}

pub fn tune(a: TuneArgs) -> Result<()> {
    let study = Study::from_file(&a.study)?;
    super::simulate::print_warnings(&study.base);
    let target = a
        .out
        .clone()
        .unwrap_or_else(|| Path::new("out").join(format!("{}-tune", study.name)));
    check_destination(&target)?;
    let best = std::sync::Mutex::new(f64::INFINITY);
    let on_eval = |e: &Evaluation| {
        let mut b = best.lock().expect("no panic holds the lock");
        *b = b.min(e.objective);
        say!(
            "eval {:>4}: {} -> objective {:.6} (best {:.6}; {} of {} runs stopped)",
            e.index,
            show(&e.values, &study),
            e.objective,
            *b,
            e.stopped,
            e.runs
        );
    };
    if let Some(t) = &study.tune {
        say!(
            "tuning `{}` of study {} over {} draw(s): minimise {}",
            study.controllers[t.controller].label,
            study.name,
            study.draw_count(),
            t.describe()
        );
        if !study.grid.is_empty() {
            say!("  ([[grid]] is ignored by tune: it searches the settings itself)");
        }
    }
    let result = spw::study::tune(&study, a.iterations, a.threads, Some(&on_eval))?;
    let snippet = result.snippet(&study)?;
    let written = result.write(&study, &target, !a.no_figures)?;
    let b = &result.evaluations[result.best];
    say!(
        "\nbest of {} evaluations ({}): evaluation {}, objective {:.6}: {}",
        result.evaluations.len(),
        result.termination,
        b.index,
        b.objective,
        show(&b.values, &study)
    );
    say!("\n{snippet}");
    say!("wrote {}", written.display());
    Ok(())
}

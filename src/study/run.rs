//! Running a study: each run planned from the study seed and its index alone,
//! runs spread over a thread pool, every finished run appended to a journal
//! so that an interrupted study resumes where it stopped, and the output
//! folder written only when every selected run has finished.
//!
//! While a study runs, its output `out/NAME/` is built in `out/NAME.partial/`:
//! `partial.json` (what is being run) and `journal.csv` (one line per
//! finished run, appended as each finishes). Nothing deletes it on an
//! interruption; the next `spw sweep` of the same study and selection skips
//! the runs it holds. Once all have run, the output is written to a staging
//! folder, renamed into place, and the partial folder removed.

use std::fs::{self, OpenOptions};
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use crate::error::{Context, IoContext as _, Result, bail, ensure, err};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use toml::Value;

use super::draw::{draw_seed, sample_draw};
use super::manifest::Manifest;
use super::output::{Sources, Written, write_output};
use super::paths::{base_value, numbers};
use super::record::{RunRecord, Status, csv_line, header, read_rows};
use super::spec::{RunId, Study, grid_indices};
use crate::report::output::{StagedDir, atomic_write};
use crate::scenario::{RunOutput, Scenario};
use crate::sim::Outcome;

/// Which runs of a study to run.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Subset {
    All,
    /// These run indices.
    Runs(Vec<usize>),
    /// Part `index` (1-based) of `count` disjoint parts: the runs `k` with
    /// `k mod count = index - 1`.
    Shard {
        index: usize,
        count: usize,
    },
}

impl Subset {
    /// `"17,42,100-120"`: indices and inclusive ranges.
    pub fn parse_runs(list: &str) -> Result<Subset> {
        let mut runs = Vec::new();
        for part in list.split(',').map(str::trim) {
            let bad = || err!("--runs {list:?}: `{part}` is not a run index or a range a-b");
            if let Some((a, b)) = part.split_once('-') {
                let (a, b): (usize, usize) = (
                    a.trim().parse().map_err(|_| bad())?,
                    b.trim().parse().map_err(|_| bad())?,
                );
                ensure!(a <= b, "--runs {list:?}: the range {a}-{b} is empty");
                runs.extend(a..=b);
            } else {
                runs.push(part.parse().map_err(|_| bad())?);
            }
        }
        runs.sort_unstable();
        runs.dedup();
        Ok(Subset::Runs(runs))
    }

    /// `"K/N"`, `1 <= K <= N`.
    pub fn parse_shard(s: &str) -> Result<Subset> {
        let bad = || err!("--shard {s:?}: expected K/N with 1 <= K <= N, for example 3/8");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let (index, count): (usize, usize) = (
            k.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        );
        if !(count >= 1 && (1..=count).contains(&index)) {
            return Err(bad());
        }
        Ok(Subset::Shard { index, count })
    }

    /// The selected run indices, ascending, of a study of `total` runs.
    pub fn indices(&self, total: usize) -> Result<Vec<usize>> {
        match self {
            Subset::All => Ok((0..total).collect()),
            Subset::Runs(runs) => {
                if let Some(&k) = runs.iter().find(|&&k| k >= total) {
                    bail!(
                        "--runs: run {k} does not exist (the study has runs 0 to {})",
                        total - 1
                    );
                }
                Ok(runs.clone())
            }
            Subset::Shard { index, count } => Ok((index - 1..total).step_by(*count).collect()),
        }
    }

    /// A name for the selection (`None` for the whole study).
    pub fn tag(&self) -> Option<String> {
        match self {
            Subset::All => None,
            Subset::Runs(runs) => {
                let shown: Vec<String> = runs.iter().take(8).map(usize::to_string).collect();
                let more = if runs.len() > 8 { "-etc" } else { "" };
                Some(format!("runs-{}{more}", shown.join("-")))
            }
            Subset::Shard { index, count } => Some(format!("shard-{index}-of-{count}")),
        }
    }
}

/// A run with everything decided: its scenario and what was drawn.
#[derive(Clone, Debug)]
pub struct PlannedRun {
    pub id: RunId,
    /// The draw's seed (Monte Carlo studies).
    pub seed: Option<u64>,
    /// The varied values, in `runs.csv` column order.
    pub varied: Vec<f64>,
    pub scenario: Scenario,
}

/// What a draw sets on a controller's scenario.
pub(crate) struct DrawSettings {
    /// The draw's seed (Monte Carlo studies).
    pub seed: Option<u64>,
    /// The varied values, in `runs.csv` column order.
    pub varied: Vec<f64>,
    /// The scenario keys to set: the varied values and the sensors' seed.
    pub overrides: Vec<(String, Value)>,
}

/// What draw `draw` sets on controller `controller`'s scenario.
pub(crate) fn draw_overrides(
    study: &Study,
    draw: usize,
    controller: usize,
) -> Result<DrawSettings> {
    if study.draws.is_none() {
        return Ok(DrawSettings {
            seed: None,
            varied: Vec::new(),
            overrides: Vec::new(),
        });
    }
    let seed = draw_seed(study.seed, draw as u64);
    let drawn = sample_draw(&study.vary, seed)?;
    let resolved = &study.controllers[controller].resolved;
    let mut varied = Vec::new();
    let mut overrides = Vec::with_capacity(study.vary.len() + 1);
    for (v, q) in study.vary.iter().zip(&drawn) {
        let reference_path = v.relative_to.as_deref().unwrap_or(&v.path);
        let reference = base_value(resolved, reference_path)
            .as_ref()
            .and_then(numbers)
            .ok_or_else(|| err!("`{reference_path}` has no numeric base value"))?;
        let values = v.value(q, &reference)?;
        overrides.push((v.path.clone(), v.to_toml(&values)));
        varied.extend(values);
    }
    // TOML integers are signed 64-bit: the sensors get the seed's top 63 bits.
    overrides.push((
        "sim.sensors.seed".into(),
        Value::Integer((seed >> 1) as i64),
    ));
    Ok(DrawSettings {
        seed: Some(seed),
        varied,
        overrides,
    })
}

/// Plans run `run` of the study.
pub fn plan(study: &Study, run: usize) -> Result<PlannedRun> {
    let id = study.run_id(run);
    let mut overrides: Vec<(String, Value)> = study
        .grid
        .iter()
        .zip(grid_indices(&study.grid, id.grid_point))
        .map(|(a, i)| (a.path.clone(), a.setting(i)))
        .collect();
    let DrawSettings {
        seed,
        varied,
        overrides: drawn,
    } = draw_overrides(study, id.draw, id.controller)?;
    overrides.extend(drawn);
    let case = &study.controllers[id.controller];
    let scenario = if overrides.is_empty() {
        case.scenario.clone()
    } else {
        case.scenario
            .with_overrides(&overrides)
            .map_err(|e| err!("{e}"))?
    };
    Ok(PlannedRun {
        id,
        seed,
        varied,
        scenario,
    })
}

/// The record of a finished run.
pub fn record(p: &PlannedRun, out: &RunOutput) -> RunRecord {
    let (status, failure_time, failure_message) = match &out.result.outcome {
        Outcome::Completed => (Status::Completed, None, None),
        Outcome::Stopped {
            t,
            failure,
            message,
        } => (
            Status::Stopped(*failure),
            Some(*t),
            // One line per run in the CSV files.
            Some(message.replace(['\n', '\r'], " ")),
        ),
    };
    RunRecord {
        run: p.id.run,
        draw: p.id.draw,
        grid_point: p.id.grid_point,
        controller: p.id.controller,
        seed: p.seed,
        varied: p.varied.clone(),
        status,
        failure_time,
        failure_message,
        metrics: out.metrics.clone(),
        control_steps: out.result.rows.len(),
        integrator_steps: out.result.integrator_steps,
        integrator_rejected_steps: out.result.integrator_rejected,
    }
}

fn describe(study: &Study, id: RunId) -> String {
    let mut s = format!(
        "run {} (controller `{}`",
        id.run, study.controllers[id.controller].label
    );
    if study.draws.is_some() {
        s.push_str(&format!(", draw {}", id.draw));
    }
    if !study.grid.is_empty() {
        s.push_str(&format!(", grid point {}", id.grid_point));
    }
    s + ")"
}

/// Plans and runs one run.
pub fn execute(study: &Study, run: usize) -> Result<(PlannedRun, RunOutput)> {
    let p = plan(study, run).with_context(|| describe(study, study.run_id(run)))?;
    let out = p
        .scenario
        .run(&mut |_| {})
        .map_err(|e| err!("{}: {e}", describe(study, p.id)))?;
    Ok((p, out))
}

/// Runs `f` on a pool of `threads` threads (`None`: rayon's global pool, one per core).
pub fn in_pool<R: Send>(threads: Option<usize>, f: impl FnOnce() -> R + Send) -> Result<R> {
    match threads {
        None => Ok(f()),
        Some(n) => {
            ensure!(n >= 1, "--threads must be at least 1");
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .context("starting the thread pool")?;
            Ok(pool.install(f))
        }
    }
}

/// Checks that every run in `runs` can be planned, naming the first that cannot.
pub fn check_plans(study: &Study, runs: &[usize]) -> Result<()> {
    let mut errors: Vec<(usize, crate::Error)> = runs
        .par_iter()
        .filter_map(|&k| {
            plan(study, k)
                .err()
                .map(|e| (k, e.context(describe(study, study.run_id(k)))))
        })
        .collect();
    errors.sort_by_key(|(k, _)| *k);
    match errors.into_iter().next() {
        None => Ok(()),
        Some((_, e)) => Err(e.context("a draw does not make a valid scenario")),
    }
}

/// Runs `runs` in parallel (in the current pool) and returns their records
/// sorted by run index; `done` is called as each finishes, from the thread
/// that ran it (an error from it stops the study).
pub fn run_all(
    study: &Study,
    runs: &[usize],
    done: &(dyn Fn(&PlannedRun, &RunOutput, &RunRecord) -> Result<()> + Sync),
) -> Result<Vec<RunRecord>> {
    let records = Mutex::new(Vec::with_capacity(runs.len()));
    runs.par_iter().try_for_each(|&k| -> Result<()> {
        let (p, out) = execute(study, k)?;
        let r = record(&p, &out);
        done(&p, &out, &r)?;
        records.lock().expect("no panic holds the lock").push(r);
        Ok(())
    })?;
    let mut records = records.into_inner().expect("no panic holds the lock");
    records.sort_by_key(|r| r.run);
    Ok(records)
}

/// A callback on each finished run: its plan, its output and the partial folder.
pub type OnRun<'a> = &'a (dyn Fn(&PlannedRun, &RunOutput, &Path) -> Result<()> + Sync);

/// Options of [`sweep`].
pub struct SweepOptions<'a> {
    pub subset: Subset,
    /// Threads (`None`: one per core).
    pub threads: Option<usize>,
    /// Discard a partial output of an earlier invocation instead of resuming it.
    pub restart: bool,
    /// Write the figures (also needs `[report] figures`).
    pub figures: bool,
    /// Called once the runs to do are known, with (already done, to do).
    pub started: Option<&'a (dyn Fn(usize, usize) + Sync)>,
    /// Called after each run is journaled (and, for [`Subset::Runs`], its
    /// full log written into `run-<k>/`), with its plan, output and the
    /// partial folder; a folder `run-*` it makes there moves into the output.
    /// An error stops the study (its journal is kept).
    pub on_run: Option<OnRun<'a>>,
}

impl Default for SweepOptions<'_> {
    fn default() -> Self {
        SweepOptions {
            subset: Subset::All,
            threads: None,
            restart: false,
            figures: true,
            started: None,
            on_run: None,
        }
    }
}

/// What a sweep did.
pub struct SweepResult {
    /// The output folder.
    pub dir: PathBuf,
    pub records: Vec<RunRecord>,
    /// Runs found finished in a partial output.
    pub resumed: usize,
    /// Runs run now.
    pub ran: usize,
    pub written: Written,
}

/// `partial.json`: what a partial output is the partial output of.
#[derive(Debug, PartialEq, Serialize, Deserialize)]
struct PartialInfo {
    study: String,
    fingerprint: String,
    selection: String,
    runs: usize,
}

/// The folder a study output is built in while it runs.
pub fn partial_dir(target: &Path) -> Result<PathBuf> {
    let name = target
        .file_name()
        .with_context(|| format!("{} is not a folder path", target.display()))?;
    Ok(target.with_file_name(format!("{}.partial", name.to_string_lossy())))
}

const JOURNAL: &str = "journal.csv";

/// Reads a journal, dropping a last line cut short by an interruption (and
/// truncating the file to its complete lines).
fn read_journal(path: &Path, m: &Manifest) -> Result<Vec<RunRecord>> {
    let bytes = fs::read(path).io("reading", path)?;
    let complete = bytes.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    let text = std::str::from_utf8(&bytes[..complete])
        .with_context(|| format!("{}: not UTF-8", path.display()))?;
    if complete < bytes.len() {
        OpenOptions::new()
            .write(true)
            .open(path)
            .and_then(|f| f.set_len(complete as u64))
            .io("truncating", path)?;
    }
    if text.is_empty() {
        atomic_write(path, journal_header(m).as_bytes())?;
        return Ok(Vec::new());
    }
    read_rows(m, text, true, &path.display().to_string())
}

fn journal_header(m: &Manifest) -> String {
    let mut h = header(m);
    h.push("run_time_s".into());
    csv_line(&h)
}

/// Runs the selected runs of a study (resuming a partial output of the same
/// study and selection) and writes the output folder `target`.
pub fn sweep(study: &Study, target: &Path, o: &SweepOptions) -> Result<SweepResult> {
    let manifest = Manifest::of(study)?;
    let selected = o.subset.indices(study.run_count())?;
    crate::report::output::check_destination(target)?;
    let partial = partial_dir(target)?;
    let info = PartialInfo {
        study: study.name.clone(),
        fingerprint: manifest.fingerprint.clone(),
        selection: o.subset.tag().unwrap_or_else(|| "all".into()),
        runs: selected.len(),
    };
    let journal_path = partial.join(JOURNAL);
    let info_path = partial.join("partial.json");
    let fresh = !partial.exists();
    fs::create_dir_all(&partial).io("creating", &partial)?;
    // One sweep at a time per output: the lock goes with the process, even
    // when it is killed.
    let lock_path = partial.join(".lock");
    let lock = OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&lock_path)
        .io("creating", &lock_path)?;
    match lock.try_lock() {
        Ok(()) => {
            // The holder's process id, for the message of a sweep that finds it locked.
            let _ = lock
                .set_len(0)
                .and_then(|()| (&lock).write_all(std::process::id().to_string().as_bytes()));
        }
        Err(fs::TryLockError::WouldBlock) => {
            let holder = fs::read_to_string(&lock_path).unwrap_or_default();
            let holder = holder.trim();
            bail!(
                "another spw sweep{} is writing {} (it holds the lock {}): wait for it to finish, \
                 or give this one another --out",
                if holder.is_empty() {
                    String::new()
                } else {
                    format!(" (process {holder})")
                },
                target.display(),
                lock_path.display()
            )
        }
        Err(fs::TryLockError::Error(e)) => {
            return Err(e).io("locking", &lock_path);
        }
    }
    if o.restart && !fresh {
        for entry in fs::read_dir(&partial).io("reading folder", &partial)? {
            let path = entry.io("reading folder", &partial)?.path();
            if path == lock_path {
                continue;
            }
            if path.is_dir() {
                fs::remove_dir_all(&path)
            } else {
                fs::remove_file(&path)
            }
            .io("removing", &path)?;
        }
    }
    let done: Vec<RunRecord> = if !fresh && info_path.exists() {
        let text = fs::read_to_string(&info_path)
            .io("reading", &info_path)
            .with_context(|| {
                format!(
                    "{} exists but has no readable partial.json: remove it, or pass --restart",
                    partial.display()
                )
            })?;
        let found: PartialInfo = serde_json::from_str(&text).with_context(|| {
            format!(
                "{} is corrupt: pass --restart to discard the unfinished study and start again",
                info_path.display()
            )
        })?;
        if found != info {
            bail!(
                "{} holds an unfinished run of {} (study `{}`, fingerprint {}, selection {}), not of this one \
                 (fingerprint {}, selection {}): finish that one, remove the folder, or pass --restart",
                partial.display(),
                if found.fingerprint == info.fingerprint {
                    "another selection"
                } else {
                    "another study"
                },
                found.study,
                found.fingerprint,
                found.selection,
                info.fingerprint,
                info.selection
            );
        }
        if journal_path.exists() {
            read_journal(&journal_path, &manifest).with_context(|| {
                format!(
                    "the journal of the unfinished study is corrupt: pass --restart to discard {} and start again",
                    partial.display()
                )
            })?
        } else {
            atomic_write(&journal_path, journal_header(&manifest).as_bytes())?;
            Vec::new()
        }
    } else {
        atomic_write(
            &info_path,
            (serde_json::to_string_pretty(&info)? + "\n").as_bytes(),
        )?;
        atomic_write(&journal_path, journal_header(&manifest).as_bytes())?;
        Vec::new()
    };

    let mut is_done = vec![false; study.run_count()];
    for r in &done {
        ensure!(
            selected.binary_search(&r.run).is_ok(),
            "{}: run {} is not part of this selection",
            journal_path.display(),
            r.run
        );
        ensure!(
            !is_done[r.run],
            "{}: run {} is journaled twice",
            journal_path.display(),
            r.run
        );
        is_done[r.run] = true;
    }
    let todo: Vec<usize> = selected.iter().copied().filter(|&k| !is_done[k]).collect();
    if let Some(f) = o.started {
        f(done.len(), todo.len());
    }

    let journal = Mutex::new(
        OpenOptions::new()
            .append(true)
            .open(&journal_path)
            .io("opening", &journal_path)?,
    );
    let record_run = |p: &PlannedRun, out: &RunOutput, r: &RunRecord| -> Result<()> {
        let line = csv_line(&r.fields(&manifest, true));
        // One write per line: an interruption can cut only the last line short.
        journal
            .lock()
            .expect("no panic holds the lock")
            .write_all(line.as_bytes())
            .io("appending to", &journal_path)?;
        // Chosen runs (`--runs`) are the ones a user looks into: each keeps
        // its full log, in `run-<k>/` of the output.
        if matches!(o.subset, Subset::Runs(_)) {
            let dir = partial.join(format!("run-{}", p.id.run));
            std::fs::create_dir_all(&dir).io("creating folder", &dir)?;
            crate::report::run::write_run_files(&dir, &p.scenario, out, o.figures)?;
        }
        if let Some(f) = o.on_run {
            f(p, out, &partial)?;
        }
        Ok(())
    };
    let new = in_pool(o.threads, || -> Result<Vec<RunRecord>> {
        check_plans(study, &todo)?;
        run_all(study, &todo, &record_run)
    })?
    .with_context(|| {
        format!(
            "finished runs are kept in {}; run the same command again to resume",
            partial.display()
        )
    })?;
    drop(journal);

    let resumed = done.len();
    let ran = new.len();
    let mut records = done;
    records.extend(new);
    records.sort_by_key(|r| r.run);

    let staged = StagedDir::new(target)?;
    let written = write_output(
        &staged.path(""),
        &manifest,
        &Sources {
            study_toml: &study.source,
            scenario_toml: &study.base.to_toml_string()?,
        },
        &records,
        o.figures,
    )?;
    for entry in fs::read_dir(&partial).io("reading folder", &partial)? {
        let entry = entry.io("reading folder", &partial)?;
        let name = entry.file_name();
        if entry.file_type().io("reading folder", &partial)?.is_dir()
            && name.to_string_lossy().starts_with("run-")
        {
            fs::rename(entry.path(), staged.path(&name.to_string_lossy()))
                .io("moving", &entry.path())?;
        }
    }
    let dir = staged.commit()?;
    drop(lock);
    fs::remove_dir_all(&partial).io("removing", &partial)?;
    Ok(SweepResult {
        dir,
        records,
        resumed,
        ran,
        written,
    })
}

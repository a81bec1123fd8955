//! `spw sweep merge`: joins the outputs of a study's shards into the output
//! the whole study gives. The parts must come from the same study (equal
//! manifests: same study text, scenarios and toolkit version), hold disjoint
//! runs, and together hold every run.

use std::fs;
use std::path::{Path, PathBuf};

use crate::error::{Context, IoContext as _, Result, bail, ensure};

use super::manifest::Manifest;
use super::output::{Sources, Written, write_output};
use super::record::{RunRecord, read_rows, read_timing};
use crate::report::output::StagedDir;

/// What a merge did.
pub struct MergeResult {
    pub dir: PathBuf,
    pub records: Vec<RunRecord>,
    pub written: Written,
}

fn read(dir: &Path, name: &str) -> Result<String> {
    let path = dir.join(name);
    fs::read_to_string(&path).io("reading", &path)
}

/// Merges the study outputs in `dirs` into `target`.
pub fn merge(dirs: &[PathBuf], target: &Path, figures: bool) -> Result<MergeResult> {
    ensure!(
        !dirs.is_empty(),
        "nothing to merge: give the shards' output folders"
    );
    let mut manifest: Option<Manifest> = None;
    let mut first_dir = &dirs[0];
    let mut owner: Vec<Option<usize>> = Vec::new();
    let mut records = Vec::new();
    for (i, dir) in dirs.iter().enumerate() {
        let m = Manifest::from_json(&read(dir, "study.json")?)
            .with_context(|| format!("{}/study.json", dir.display()))?;
        match &manifest {
            None => {
                owner = vec![None; m.runs];
                manifest = Some(m);
                first_dir = dir;
            }
            Some(first) if *first != m => bail!(
                "{} and {} are outputs of different studies (fingerprints {} and {}{}): only the shards of one study merge",
                first_dir.display(),
                dir.display(),
                first.fingerprint,
                m.fingerprint,
                if first.fingerprint == m.fingerprint {
                    ", other settings"
                } else {
                    ""
                }
            ),
            Some(_) => {}
        }
        let m = manifest.as_ref().expect("set above");
        let what = format!("{}/runs.csv", dir.display());
        let mut rows = read_rows(m, &read(dir, "runs.csv")?, false, &what)?;
        let timing = read_timing(
            &read(dir, "timing.csv")?,
            &format!("{}/timing.csv", dir.display()),
        )?;
        ensure!(
            timing.len() == rows.len(),
            "{}: timing.csv has {} rows but runs.csv has {}",
            dir.display(),
            timing.len(),
            rows.len()
        );
        for (r, (run, t)) in rows.iter_mut().zip(timing) {
            ensure!(
                r.run == run,
                "{}: timing.csv and runs.csv list different runs ({run} against {})",
                dir.display(),
                r.run
            );
            ensure!(
                r.run < m.runs,
                "{what}: run {} does not exist in the study",
                r.run
            );
            if let Some(j) = owner[r.run] {
                bail!(
                    "run {} is in both {} and {}: the parts overlap",
                    r.run,
                    dirs[j].display(),
                    dir.display()
                );
            }
            owner[r.run] = Some(i);
            r.metrics.run_time_s = t;
        }
        records.extend(rows);
    }
    let m = manifest.expect("at least one folder");
    let missing: Vec<usize> = (0..m.runs).filter(|&k| owner[k].is_none()).collect();
    if !missing.is_empty() {
        let shown: Vec<String> = missing.iter().take(10).map(usize::to_string).collect();
        bail!(
            "the parts hold {} of the study's {} runs; missing: {}{} (is a shard left out?)",
            m.runs - missing.len(),
            m.runs,
            shown.join(", "),
            if missing.len() > 10 { ", ..." } else { "" }
        );
    }
    records.sort_by_key(|r| r.run);
    let study_toml = read(first_dir, "study.toml")?;
    let scenario_toml = read(first_dir, "scenario.toml")?;
    let staged = StagedDir::new(target)?;
    let written = write_output(
        &staged.path(""),
        &m,
        &Sources {
            study_toml: &study_toml,
            scenario_toml: &scenario_toml,
        },
        &records,
        figures,
    )?;
    let dir = staged.commit()?;
    Ok(MergeResult {
        dir,
        records,
        written,
    })
}

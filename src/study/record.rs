//! The result of one run of a study, and its row in `runs.csv`.
//!
//! Every number is written at full precision (the shortest text that reads
//! back to the same `f64`), so that a row read back and written again is the
//! same bytes: a resumed study, or merged shards, give exactly the file one
//! uninterrupted run gives. The wall-clock time of a run is the one number
//! that differs between two runs of the same study; it is kept out of
//! `runs.csv`, in `timing.csv`.

use crate::error::{Context, Result, bail, ensure, err};

use super::manifest::Manifest;
use super::spec::value_text;
use crate::sim::{Failure, Metrics};

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    Completed,
    Stopped(Failure),
}

impl Status {
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Completed => "completed",
            Status::Stopped(Failure::Diverged) => "diverged",
            Status::Stopped(Failure::Singular) => "singular",
            Status::Stopped(Failure::LeftWorkspace) => "left_workspace",
            Status::Stopped(Failure::Controller) => "controller",
        }
    }

    fn parse(s: &str) -> Result<Status> {
        Ok(match s {
            "completed" => Status::Completed,
            "diverged" => Status::Stopped(Failure::Diverged),
            "singular" => Status::Stopped(Failure::Singular),
            "left_workspace" => Status::Stopped(Failure::LeftWorkspace),
            "controller" => Status::Stopped(Failure::Controller),
            other => bail!("unknown status {other:?}"),
        })
    }
}

/// One finished run.
#[derive(Clone, Debug, PartialEq)]
pub struct RunRecord {
    pub run: usize,
    pub draw: usize,
    pub grid_point: usize,
    pub controller: usize,
    /// The draw's seed (Monte Carlo studies only).
    pub seed: Option<u64>,
    /// The varied values, in the order of [`Manifest::varied_columns`].
    pub varied: Vec<f64>,
    pub status: Status,
    /// When a stopped run stopped, s.
    pub failure_time: Option<f64>,
    pub failure_message: Option<String>,
    /// The run's metrics (`run_time_s` included).
    pub metrics: Metrics,
    pub control_steps: usize,
    pub integrator_steps: usize,
    pub integrator_rejected_steps: usize,
}

/// Metric columns of `runs.csv`, in order: the fields of [`Metrics`] but the wall-clock time.
const METRIC_COLUMNS: [&str; 17] = [
    "rms_task_error",
    "max_task_error",
    "rms_joint_error",
    "max_joint_error",
    "settling_time",
    "settled_rms_task_error",
    "settled_max_task_error",
    "final_task_error",
    "peak_torque",
    "control_energy",
    "saturated_steps",
    "settling_band",
    "simulated_time",
    "completed",
    "control_steps",
    "integrator_steps",
    "integrator_rejected_steps",
];

/// Shortest round-trip text of a number.
pub fn num(x: f64) -> String {
    format!("{x:?}")
}

fn opt(x: Option<f64>) -> String {
    x.map_or(String::new(), num)
}

/// The header of `runs.csv` for a study.
pub fn header(m: &Manifest) -> Vec<String> {
    let mut h: Vec<String> = ["run", "draw", "grid_point", "controller", "seed"]
        .map(String::from)
        .to_vec();
    h.extend(m.grid.iter().map(|g| g.path.clone()));
    h.extend(m.varied_columns());
    h.extend(["status", "failure_time", "failure_message"].map(String::from));
    h.extend(METRIC_COLUMNS.map(String::from));
    h
}

impl RunRecord {
    /// The fields of its `runs.csv` row (plus `run_time_s` when `timing`).
    pub fn fields(&self, m: &Manifest, timing: bool) -> Vec<String> {
        let x = &self.metrics;
        let mut f = vec![
            self.run.to_string(),
            self.draw.to_string(),
            self.grid_point.to_string(),
            m.controllers[self.controller].label.clone(),
            self.seed.map_or(String::new(), |s| s.to_string()),
        ];
        f.extend(m.grid_values(self.grid_point).into_iter().map(value_text));
        f.extend(self.varied.iter().map(|&v| num(v)));
        f.push(self.status.as_str().to_string());
        f.push(opt(self.failure_time));
        f.push(self.failure_message.clone().unwrap_or_default());
        f.extend([
            num(x.rms_task_error),
            num(x.max_task_error),
            num(x.rms_joint_error),
            num(x.max_joint_error),
            opt(x.settling_time),
            opt(x.settled_rms_task_error),
            opt(x.settled_max_task_error),
            num(x.final_task_error),
            num(x.peak_torque),
            num(x.control_energy),
            x.saturated_steps.to_string(),
            num(x.settling_band),
            num(x.simulated_time),
            x.completed.to_string(),
            self.control_steps.to_string(),
            self.integrator_steps.to_string(),
            self.integrator_rejected_steps.to_string(),
        ]);
        if timing {
            f.push(num(x.run_time_s));
        }
        f
    }

    /// Reads a row written by [`Self::fields`]; `run_time_s` is taken from the
    /// row when `timing`, else set to NaN (unknown).
    pub fn from_fields(m: &Manifest, f: &[&str], timing: bool) -> Result<RunRecord> {
        let expected = header(m).len() + timing as usize;
        ensure!(
            f.len() == expected,
            "{} fields where the study has {expected} columns",
            f.len()
        );
        let mut it = f.iter().copied();
        let mut next = |name: &str| -> Result<(&str, String)> {
            Ok((
                it.next().ok_or_else(|| err!("no `{name}`"))?,
                name.to_string(),
            ))
        };
        fn parse<T: std::str::FromStr>((s, name): (&str, String)) -> Result<T> {
            s.parse()
                .map_err(|_| err!("`{name}` = {s:?} is not a valid value"))
        }
        fn parse_opt<T: std::str::FromStr>((s, name): (&str, String)) -> Result<Option<T>> {
            if s.is_empty() {
                Ok(None)
            } else {
                parse((s, name)).map(Some)
            }
        }
        let run: usize = parse(next("run")?)?;
        let draw: usize = parse(next("draw")?)?;
        let grid_point: usize = parse(next("grid_point")?)?;
        let (label, _) = next("controller")?;
        let controller = m
            .controllers
            .iter()
            .position(|c| c.label == label)
            .ok_or_else(|| err!("controller {label:?} is not one of the study's"))?;
        ensure!(
            grid_point < m.grid_size(),
            "grid_point {grid_point} is out of range"
        );
        let seed: Option<u64> = parse_opt(next("seed")?)?;
        for (axis, v) in m.grid.iter().zip(m.grid_values(grid_point)) {
            let (s, _) = next(&axis.path)?;
            ensure!(
                s == value_text(v),
                "`{}` = {s:?} is not the value of grid point {grid_point}",
                axis.path
            );
        }
        let varied = m
            .varied_columns()
            .iter()
            .map(|c| parse::<f64>(next(c)?))
            .collect::<Result<Vec<_>>>()?;
        let (status, _) = next("status")?;
        let status = Status::parse(status)?;
        let failure_time = parse_opt(next("failure_time")?)?;
        let (message, _) = next("failure_message")?;
        let failure_message = (!message.is_empty()).then(|| message.to_string());
        let metrics = Metrics {
            rms_task_error: parse(next("rms_task_error")?)?,
            max_task_error: parse(next("max_task_error")?)?,
            rms_joint_error: parse(next("rms_joint_error")?)?,
            max_joint_error: parse(next("max_joint_error")?)?,
            settling_time: parse_opt(next("settling_time")?)?,
            settled_rms_task_error: parse_opt(next("settled_rms_task_error")?)?,
            settled_max_task_error: parse_opt(next("settled_max_task_error")?)?,
            final_task_error: parse(next("final_task_error")?)?,
            peak_torque: parse(next("peak_torque")?)?,
            control_energy: parse(next("control_energy")?)?,
            saturated_steps: parse(next("saturated_steps")?)?,
            settling_band: parse(next("settling_band")?)?,
            simulated_time: parse(next("simulated_time")?)?,
            completed: parse(next("completed")?)?,
            run_time_s: f64::NAN,
        };
        let control_steps = parse(next("control_steps")?)?;
        let integrator_steps = parse(next("integrator_steps")?)?;
        let integrator_rejected_steps = parse(next("integrator_rejected_steps")?)?;
        let mut record = RunRecord {
            run,
            draw,
            grid_point,
            controller,
            seed,
            varied,
            status,
            failure_time,
            failure_message,
            metrics,
            control_steps,
            integrator_steps,
            integrator_rejected_steps,
        };
        if timing {
            record.metrics.run_time_s = parse(next("run_time_s")?)?;
        }
        Ok(record)
    }
}

/// One CSV line (with its newline) of the given fields.
pub fn csv_line(fields: &[String]) -> String {
    let mut w = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    w.write_record(fields).expect("writing to memory");
    String::from_utf8(w.into_inner().expect("writing to memory")).expect("fields are UTF-8")
}

/// `runs.csv` of the records (sorted by run index).
pub fn runs_csv(m: &Manifest, records: &[RunRecord]) -> String {
    let mut out = csv_line(&header(m));
    for r in records {
        out.push_str(&csv_line(&r.fields(m, false)));
    }
    out
}

/// `timing.csv`: the wall-clock time of each run, s.
pub fn timing_csv(records: &[RunRecord]) -> String {
    let mut out = String::from("run,run_time_s\n");
    for r in records {
        out.push_str(&format!("{},{}\n", r.run, num(r.metrics.run_time_s)));
    }
    out
}

/// Reads CSV rows of records; `header_extra` names columns past the study's
/// (the journal's `run_time_s`). Errors name the line.
pub fn read_rows(m: &Manifest, text: &str, timing: bool, what: &str) -> Result<Vec<RunRecord>> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(text.as_bytes());
    let mut expected = header(m);
    if timing {
        expected.push("run_time_s".into());
    }
    let got: Vec<String> = reader
        .headers()
        .with_context(|| format!("{what}: cannot read the header"))?
        .iter()
        .map(String::from)
        .collect();
    ensure!(
        got == expected,
        "{what}: the columns are not those of this study (expected {}, found {})",
        expected.join(","),
        got.join(",")
    );
    let mut out = Vec::new();
    for (i, row) in reader.records().enumerate() {
        let row = row.with_context(|| format!("{what}: line {}", i + 2))?;
        let fields: Vec<&str> = row.iter().collect();
        out.push(
            RunRecord::from_fields(m, &fields, timing)
                .with_context(|| format!("{what}: line {}", i + 2))?,
        );
    }
    Ok(out)
}

/// Reads `timing.csv` into `(run, run_time_s)`.
pub fn read_timing(text: &str, what: &str) -> Result<Vec<(usize, f64)>> {
    let mut lines = text.lines();
    ensure!(
        lines.next() == Some("run,run_time_s"),
        "{what}: not a timing file (expected the header run,run_time_s)"
    );
    lines
        .enumerate()
        .map(|(i, l)| {
            let (a, b) = l
                .split_once(',')
                .ok_or_else(|| err!("{what}: line {}: expected run,run_time_s", i + 2))?;
            Ok((
                a.parse()
                    .map_err(|_| err!("{what}: line {}: bad run {a:?}", i + 2))?,
                b.parse()
                    .map_err(|_| err!("{what}: line {}: bad time {b:?}", i + 2))?,
            ))
        })
        .collect()
}

//! The files of one run: `scenario.toml`, `timeseries.csv`, `summary.json` and its figures.

use std::fmt::Write as _;
use std::fs::File;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use serde_json::{Value, json};

use crate::dynamics::regressor::{
    LumpedParameters, N_PARAMETERS, PARAMETER_NAMES, ParameterVector,
};
use crate::error::{Context as _, Error, IoContext as _, Result};
use crate::report::output::StagedDir;
use crate::scenario::{RowSink, RunOutput, Scenario};
use crate::sim::{LogRow, Metrics, Outcome, SimResult};

/// The column names of `timeseries.csv`, in order.
pub fn timeseries_header() -> String {
    let mut cols = vec!["t".to_string()];
    for i in 1..=3 {
        for c in ["q_ref", "q", "dq_ref", "dq", "tau", "kp", "kd"] {
            cols.push(format!("{c}_{i}"));
        }
    }
    for c in [
        "p_ref_x",
        "p_ref_y",
        "p_ref_z",
        "p_x",
        "p_y",
        "p_z",
        "task_error",
    ] {
        cols.push(c.to_string());
    }
    for i in 1..=3 {
        cols.push(format!("q_meas_{i}"));
        cols.push(format!("dq_meas_{i}"));
    }
    cols.push("saturated".to_string());
    cols.join(",")
}

/// The columns of an adaptive controller's estimate, appended to
/// [`timeseries_header`] when the controller reports one: `theta_<name>`
/// in the order (and with the units) of
/// [`crate::dynamics::regressor::PARAMETER_NAMES`].
pub fn estimate_columns() -> impl Iterator<Item = String> {
    PARAMETER_NAMES
        .iter()
        .map(|(name, _)| format!("theta_{name}"))
}

/// `timeseries.csv`: one row per control step, SI units, every number at full
/// precision (shortest round-trip formatting, byte for byte what Rust's `{}`
/// prints: plain decimal notation, no exponent, no trailing `.0`). The
/// columns are [`timeseries_header`]'s, followed by [`estimate_columns`]
/// when the controller adapts a parameter estimate (empty on a row that has
/// none), and only then.
pub fn timeseries_csv(result: &SimResult) -> String {
    let estimates = result.rows.iter().any(|r| r.estimate.is_some());
    let mut out = String::with_capacity(result.rows.len() * row_bytes(estimates) + 768);
    push_timeseries_header(&mut out, estimates);
    push_timeseries_rows(&mut out, &mut zmij::Buffer::new(), &result.rows, estimates);
    out
}

/// About the bytes of one row of `timeseries.csv` (a little more: what a
/// buffer reserves).
fn row_bytes(estimates: bool) -> usize {
    if estimates { 1000 } else { 700 }
}

/// The header line of `timeseries.csv`, with the estimate's columns or without.
fn push_timeseries_header(out: &mut String, estimates: bool) {
    out.push_str(&timeseries_header());
    if estimates {
        for c in estimate_columns() {
            out.push(',');
            out.push_str(&c);
        }
    }
    out.push('\n');
}

/// The lines of `rows` in `timeseries.csv` (see [`timeseries_csv`]).
fn push_timeseries_rows(
    out: &mut String,
    buf: &mut zmij::Buffer,
    rows: &[LogRow],
    estimates: bool,
) {
    let num = |out: &mut String, buf: &mut zmij::Buffer, x: f64| {
        out.push(',');
        push_decimal(out, buf, x);
    };
    for r in rows {
        push_decimal(out, buf, r.t);
        // Where this row's text of q_i and dq_i is: a measurement without
        // noise is bit for bit the state (the default sensors), and the
        // same number has the same text, copied rather than formatted again.
        let mut state_text = [(0, 0); 6];
        for i in 0..3 {
            for (j, v) in [r.q_ref[i], r.q[i], r.qd_ref[i], r.qd[i], r.tau[i]]
                .into_iter()
                .enumerate()
            {
                let start = out.len() + 1;
                num(out, buf, v);
                match j {
                    1 => state_text[2 * i] = (start, out.len()),
                    3 => state_text[2 * i + 1] = (start, out.len()),
                    _ => {}
                }
            }
            // A controller without PD gains leaves their columns empty.
            match &r.gains {
                Some(g) => {
                    num(out, buf, g.kp[i]);
                    num(out, buf, g.kd[i]);
                }
                None => out.push_str(",,"),
            }
        }
        for v in [
            r.p_ref.x,
            r.p_ref.y,
            r.p_ref.z,
            r.p.x,
            r.p.y,
            r.p.z,
            r.task_error,
        ] {
            num(out, buf, v);
        }
        for i in 0..3 {
            for (k, measured, state) in [
                (2 * i, r.q_measured[i], r.q[i]),
                (2 * i + 1, r.qd_measured[i], r.qd[i]),
            ] {
                if measured.to_bits() == state.to_bits() {
                    out.push(',');
                    let (start, end) = state_text[k];
                    out.extend_from_within(start..end);
                } else {
                    num(out, buf, measured);
                }
            }
        }
        out.push_str(if r.saturated { ",1" } else { ",0" });
        if estimates {
            match &r.estimate {
                Some(theta) => theta.iter().for_each(|&v| num(out, buf, v)),
                None => (0..N_PARAMETERS).for_each(|_| out.push(',')),
            }
        }
        out.push('\n');
    }
}

/// `timeseries.csv` written while the run goes on ([`RowSink`]): each chunk
/// of rows formatted and appended to the file as it comes, so that neither
/// the whole text nor the time to format it waits for the end of the run.
/// The bytes are [`timeseries_csv`]'s: the estimate's columns are decided
/// by the first row (a controller that adapts reports its estimate from the
/// first step on), and should a later row disagree, [`finish`](Self::finish)
/// writes the file again from the whole log.
pub struct TimeseriesWriter {
    path: PathBuf,
    file: Option<File>,
    text: String,
    digits: zmij::Buffer,
    /// Whether the header has the estimate's columns, once the first row came.
    estimates: Option<bool>,
    /// A row came whose estimate the header does not match.
    rewrite: bool,
    error: Option<Error>,
}

impl TimeseriesWriter {
    /// Creates (truncates) `path`, in a folder being staged.
    pub fn create(path: &Path) -> Result<Self> {
        let file = File::create(path).io("writing", path)?;
        Ok(TimeseriesWriter {
            path: path.to_path_buf(),
            file: Some(file),
            text: String::new(),
            digits: zmij::Buffer::new(),
            estimates: None,
            rewrite: false,
            error: None,
        })
    }

    fn write_text(&mut self) {
        if let (None, Some(file)) = (&self.error, &mut self.file)
            && let Err(e) = file.write_all(self.text.as_bytes())
        {
            self.error = Some(Error::io("writing", &self.path, e));
        }
        self.text.clear();
    }

    /// Completes the file for the run's `result` (the rows it was given):
    /// the header of a run without rows, the whole file again in the rare
    /// case above; the first error of a write.
    pub fn finish(mut self, result: &SimResult) -> Result<()> {
        if self.rewrite {
            self.text = timeseries_csv(result);
            self.error = None;
            self.file = Some(File::create(&self.path).io("writing", &self.path)?);
        } else if self.estimates.is_none() {
            push_timeseries_header(&mut self.text, false);
        }
        self.write_text();
        match self.error.take() {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}

impl RowSink for TimeseriesWriter {
    fn rows(&mut self, chunk: &[LogRow]) {
        let Some(first) = chunk.first() else {
            return;
        };
        let estimates = match self.estimates {
            Some(e) => e,
            None => {
                let e = first.estimate.is_some();
                self.estimates = Some(e);
                push_timeseries_header(&mut self.text, e);
                e
            }
        };
        if !estimates && chunk.iter().any(|r| r.estimate.is_some()) {
            self.rewrite = true;
        }
        if self.rewrite || self.error.is_some() {
            return;
        }
        self.text.reserve(chunk.len() * row_bytes(estimates));
        push_timeseries_rows(&mut self.text, &mut self.digits, chunk, estimates);
        self.write_text();
    }
}

/// The number of binary digits after the point of a finite, non-zero `x`
/// (0 or less for an integer); large for zero.
fn fractional_bits(x: f64) -> i64 {
    let bits = x.to_bits();
    let exp = ((bits >> 52) & 0x7ff) as i64;
    let frac = bits & ((1u64 << 52) - 1);
    let (m, e) = if exp == 0 {
        (frac, -1074)
    } else {
        (frac | (1u64 << 52), exp - 1075)
    };
    if m == 0 {
        return i64::MAX;
    }
    -(e + m.trailing_zeros() as i64)
}

/// Appends `x` as Rust's `{}` prints an `f64`: the shortest decimal that reads
/// back as `x` (zmij's digits, which are `{}`'s shortest digits: the unit
/// test below holds the text to `{}`'s on 600,000 numbers), laid out in
/// plain notation (`0.0001`, `1000000`, `-0`, `NaN`, `inf`). zmij rather
/// than ryu: the same digits (equal on 27 million numbers tried) in two
/// thirds of the time. Inlined where it is called: the common case (a
/// number zmij writes as `{}` does) is a few instructions around zmij's;
/// the rest is out of line.
#[doc(hidden)]
#[inline]
pub fn push_decimal(out: &mut String, buf: &mut zmij::Buffer, x: f64) {
    // Two shortest decimals can be equally near x (and a formatter that
    // rounds ties to even and `{}`, ties away, differ) only when the exact
    // decimal expansion of x has at most 18 significant digits. A double with
    // f fractional binary digits has exactly f fractional decimal digits, at
    // least 0.69 f of them significant: so only for f <= 26. From f <= 30 on
    // (integers, halves, ..., and zero, `0` or `-0`) `{}` itself is used.
    if !x.is_finite() || x == 0.0 || fractional_bits(x) <= 30 {
        push_display(out, x);
        return;
    }
    let s = buf.format_finite(x);
    // zmij writes 1e-5 <= |x| < 1e16 in plain notation, which for a number
    // with a fraction is `{}`'s layout already; otherwise its text ends in
    // an exponent of three to five bytes (`e-5`, `e+16`, `e-308`).
    let b = s.as_bytes();
    let n = b.len();
    let e_at = |back: usize| n >= back && b[n - back] == b'e';
    if e_at(3) || e_at(4) || e_at(5) {
        push_exponent_form(out, s, x);
    } else {
        out.push_str(s);
    }
}

/// `{}` itself, for the numbers [`push_decimal`] leaves to it.
#[cold]
#[inline(never)]
fn push_display(out: &mut String, x: f64) {
    let _ = write!(out, "{x}");
}

/// zmij's text `s` of `x` in exponent form, laid out as `{}` does: below,
/// `d.ddde-k` is `0.` and k - 1 zeros before the digits; above, the digits
/// and zeros up to the point.
#[cold]
#[inline(never)]
fn push_exponent_form(out: &mut String, s: &str, x: f64) {
    let b = s.as_bytes();
    let tail = b.len().saturating_sub(5);
    let Some(e) = b[tail..].iter().position(|&c| c == b'e').map(|i| tail + i) else {
        out.push_str(s);
        return;
    };
    let exponent = parse_exponent(&b[e + 1..]);
    let (sign, mantissa) = s[..e].split_at(usize::from(x < 0.0));
    if exponent < 0 && mantissa.is_ascii() {
        out.push_str(sign);
        out.push_str("0.");
        for _ in 1..-exponent {
            out.push('0');
        }
        out.push_str(&mantissa[..1]);
        out.push_str(mantissa.get(2..).unwrap_or(""));
        return;
    }
    let s = s.as_bytes();
    let (neg, s) = match s.split_first() {
        Some((b'-', rest)) => (true, rest),
        _ => (false, s),
    };
    let (mantissa, exponent) = match s.iter().position(|&c| c == b'e') {
        Some(i) => (&s[..i], parse_exponent(&s[i + 1..])),
        None => (s, 0),
    };
    // The digits without the point, and the point's place among them.
    let mut digits = [0u8; 24];
    let mut len = 0;
    let mut point = mantissa.len() as i32;
    for &c in mantissa {
        if c == b'.' {
            point = len as i32;
        } else {
            digits[len] = c;
            len += 1;
        }
    }
    point += exponent;
    let mut start = 0;
    while start + 1 < len && digits[start] == b'0' {
        start += 1;
        point -= 1;
    }
    while len > start + 1 && digits[len - 1] == b'0' {
        len -= 1;
    }
    let digits = &digits[start..len];
    if neg {
        out.push('-');
    }
    // digits are ASCII.
    let text = std::str::from_utf8(digits).unwrap_or("0");
    if digits == b"0" {
        out.push('0');
    } else if point <= 0 {
        out.push_str("0.");
        for _ in 0..-point {
            out.push('0');
        }
        out.push_str(text);
    } else if point as usize >= digits.len() {
        out.push_str(text);
        for _ in 0..point as usize - digits.len() {
            out.push('0');
        }
    } else {
        out.push_str(&text[..point as usize]);
        out.push('.');
        out.push_str(&text[point as usize..]);
    }
}

fn parse_exponent(s: &[u8]) -> i32 {
    let (sign, digits) = match s.split_first() {
        Some((b'-', rest)) => (-1, rest),
        Some((b'+', rest)) => (1, rest),
        _ => (1, s),
    };
    sign * digits
        .iter()
        .fold(0i32, |acc, &c| acc * 10 + (c - b'0') as i32)
}

/// `summary.json`: the metrics, how the run ended, and the integrator's work.
pub fn summary_json(name: &str, controller: &str, result: &SimResult, metrics: &Metrics) -> Value {
    let mut v = serde_json::to_value(metrics).expect("metrics serialise");
    let obj = v.as_object_mut().expect("metrics are an object");
    obj.insert("scenario".into(), json!(name));
    obj.insert("controller".into(), json!(controller));
    let (status, failure) = match &result.outcome {
        Outcome::Completed => (json!("completed"), Value::Null),
        Outcome::Stopped {
            t,
            failure,
            message,
        } => (
            json!("stopped"),
            json!({ "t": t, "kind": failure, "message": message }),
        ),
    };
    obj.insert("status".into(), status);
    obj.insert("failure".into(), failure);
    obj.insert("control_steps".into(), json!(result.rows.len()));
    obj.insert("integrator_steps".into(), json!(result.integrator_steps));
    obj.insert(
        "integrator_rejected_steps".into(),
        json!(result.integrator_rejected),
    );
    v
}

/// The lumped parameters of the scenario's plant (payload included), what an
/// adaptive controller's estimate is drawn against. The mass and first
/// moment are exact for either plant model; the inertias are the lumping's.
pub fn plant_parameters(scenario: &Scenario) -> Result<ParameterVector> {
    let mech = scenario.plant_mechanism()?;
    let mut p = LumpedParameters::of_mechanism(&mech);
    if let Some(load) = mech.payload() {
        p = p.with_payload(load);
    }
    Ok(p.to_vector())
}

/// Writes one run's files into `dir` (a folder that is still being staged):
/// `scenario.toml` (the resolved scenario), `timeseries.csv`, `summary.json`
/// and, with `figures`, the run's figures.
pub fn write_run_files(
    dir: &Path,
    scenario: &Scenario,
    out: &RunOutput,
    figures: bool,
) -> Result<()> {
    let path = dir.join("timeseries.csv");
    std::fs::write(&path, timeseries_csv(&out.result).as_bytes()).io("writing", &path)?;
    write_files_but_timeseries(dir, scenario, out, figures)
}

/// [`write_run_files`] but `timeseries.csv`.
fn write_files_but_timeseries(
    dir: &Path,
    scenario: &Scenario,
    out: &RunOutput,
    figures: bool,
) -> Result<()> {
    let controller = out.controller.as_str();
    let write = |name: &str, bytes: &[u8]| {
        let path = dir.join(name);
        std::fs::write(&path, bytes).io("writing", &path)
    };
    write("scenario.toml", scenario.to_toml_string()?.as_bytes())?;
    let summary = summary_json(&scenario.name, controller, &out.result, &out.metrics);
    write(
        "summary.json",
        (serde_json::to_string_pretty(&summary)? + "\n").as_bytes(),
    )?;
    if figures && !out.result.rows.is_empty() {
        let who = super::figures::run_title(scenario, controller);
        let stop = match &out.result.outcome {
            Outcome::Stopped { t, message, .. } => Some((*t, message.as_str())),
            Outcome::Completed => None,
        };
        super::figures::write_run_figures(dir, &out.result.rows, &who, out.gain_units, stop)?;
        let truth = plant_parameters(scenario)?;
        super::figures::write_estimate_figure(dir, &out.result.rows, &who, Some(&truth), stop)?;
    }
    Ok(())
}

/// Runs `scenario` into a new output folder for `target`, what
/// `spw simulate` does: the run starts ([`Scenario::start`]: a scenario
/// that cannot start is an error in the context "running the scenario",
/// and nothing is written), then the folder is staged
/// ([`StagedDir::new`]), and the run goes on while `timeseries.csv` is
/// formatted and written on a second thread ([`crate::scenario::StartedRun::run_overlapped`],
/// [`TimeseriesWriter`]); then the other files of [`write_run_files`].
/// The files are byte for byte those of [`Scenario::run`] and
/// [`write_run_files`]. The folder is returned uncommitted, for the caller
/// to add to and commit; dropped, it is removed.
pub fn run_to_folder(
    scenario: &Scenario,
    target: &Path,
    figures: bool,
    progress: &mut dyn FnMut(f64),
) -> Result<(StagedDir, RunOutput)> {
    let run = scenario.start().context("running the scenario")?;
    let dir = StagedDir::new(target)?;
    let mut csv = TimeseriesWriter::create(&dir.path("timeseries.csv"))?;
    let out = run.run_overlapped(progress, &mut csv);
    csv.finish(&out.result)?;
    write_files_but_timeseries(&dir.path(""), scenario, &out, figures)?;
    Ok((dir, out))
}

fn fmt_opt(v: Option<f64>, scale: f64, unit: &str) -> String {
    v.map_or("never".to_string(), |x| format!("{:.4} {unit}", x * scale))
}

/// The one-screen summary of a run that `spw simulate` and `spw compare`
/// print: the controller, the time taken, the task and joint errors, the
/// settling, the torque, and why the run stopped if it did.
pub fn summary_text(scenario: &Scenario, out: &RunOutput) -> String {
    let mut s = String::new();
    let m = &out.metrics;
    let controller = &out.controller;
    let _ = writeln!(s, "scenario {} — controller {controller}", scenario.name);
    let _ = writeln!(
        s,
        "  simulated {:.3} s in {:.3} s wall clock ({} control steps, {} plant steps)",
        m.simulated_time,
        m.run_time_s,
        out.result.rows.len(),
        out.result.integrator_steps
    );
    let _ = writeln!(
        s,
        "  task error:  RMS {:.4} mm, max {:.4} mm, final {:.4} mm",
        m.rms_task_error * 1e3,
        m.max_task_error * 1e3,
        m.final_task_error * 1e3
    );
    let _ = writeln!(
        s,
        "  joint error: RMS {:.4} deg, max {:.4} deg",
        m.rms_joint_error.to_degrees(),
        m.max_joint_error.to_degrees()
    );
    let _ = writeln!(
        s,
        "  settling (task error within {:.3} mm): {}; after it RMS {}",
        m.settling_band * 1e3,
        fmt_opt(m.settling_time, 1.0, "s"),
        fmt_opt(m.settled_rms_task_error, 1e3, "mm")
    );
    let _ = writeln!(
        s,
        "  peak torque {:.4} N m, control energy {:.6} N^2 m^2 s, saturated steps {}",
        m.peak_torque, m.control_energy, m.saturated_steps
    );
    if let Outcome::Stopped { message, .. } = &out.result.outcome {
        let _ = writeln!(s, "  STOPPED: {message}");
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    fn same_as_display(x: f64) {
        let mut out = String::new();
        push_decimal(&mut out, &mut zmij::Buffer::new(), x);
        assert_eq!(out, format!("{x}"), "bits {:#x}", x.to_bits());
    }

    #[test]
    fn decimals_are_byte_for_byte_those_of_display() {
        for x in [
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.1,
            1e-7,
            1.5e-7,
            123456.0,
            1e16,
            1.234e16,
            1e21,
            1e22,
            1e-5,
            1e-4,
            0.001234,
            1e300,
            5e-324,
            f64::MAX,
            f64::MIN_POSITIVE,
            f64::EPSILON,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            0.30000000000000004,
            2.5,
            100.0,
        ] {
            same_as_display(x);
            same_as_display(-x);
        }
        for e in -30..30 {
            same_as_display(10f64.powi(e));
            same_as_display(1.2345678901234567 * 10f64.powi(e));
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for _ in 0..200_000 {
            // Any bit pattern, and numbers of the sizes a run logs.
            same_as_display(f64::from_bits(rng.random()));
            same_as_display(rng.random_range(-10.0..10.0) * 10f64.powi(rng.random_range(-12..6)));
            // Few fractional bits: where two shortest decimals can tie.
            let k = rng.random_range(-(1i64 << 53)..(1i64 << 53)) as f64;
            same_as_display(k / 2f64.powi(rng.random_range(0..60)));
        }
    }
}

//! A joint-space reference read from a CSV file `t,q1,q2,q3` and interpolated
//! by a not-a-knot cubic spline per joint.

use std::io::Read;
use std::path::Path;

use nalgebra::Vector3;

use super::spline::CubicSpline3;
use super::{JointPoint, JointTrajectory};
use crate::error::{Error, Result};
use crate::kinematics::forward_kinematics;
use crate::mechanism::Mechanism;

/// The fewest samples a file may have (the not-a-knot spline needs 4).
pub const MIN_ROWS: usize = 4;

/// The columns of a joint-trajectory file, in any order.
const COLUMNS: [&str; 4] = ["t", "q1", "q2", "q3"];

/// A joint-space reference from samples `(t_k, q_k)`, interpolated by a
/// [`CubicSpline3`] (not-a-knot, the end conditions of MATLAB's `spline`), so
/// `q`, `qd`, `qdd` are the spline and its analytic derivatives, continuous up
/// to `qdd`. It passes exactly through every sample.
///
/// The file format: a header naming the columns `t`, `q1`, `q2`, `q3` (in any
/// order, no others; surrounding spaces ignored), then one row per sample:
/// time in s, strictly increasing from exactly 0, and the joint angles
/// `alpha_i` in rad (a value beyond a full turn, `2 pi`, is taken for
/// degrees and refused with that hint); at least [`MIN_ROWS`] rows; lines starting with `#` are
/// comments. A bad file is an error naming the file, the line and what is wrong.
///
/// Before `t = 0` the reference rests at the first sample and after the last
/// sample time at the last one (`qd = qdd = 0` there; a file that should end
/// at rest says so by its samples). The platform-centre reference is the
/// forward kinematics of `q`. Evaluation allocates nothing.
#[derive(Clone, Debug)]
pub struct JointCsv {
    mechanism: Mechanism,
    spline: CubicSpline3,
    first: Vector3<f64>,
    last: Vector3<f64>,
}

impl JointCsv {
    /// Reads and checks the file at `path`.
    pub fn load(path: &Path, mech: &Mechanism) -> Result<Self> {
        let file = std::fs::File::open(path).map_err(|e| {
            Error::Input(format!(
                "cannot open the joint trajectory {}: {e}",
                path.display()
            ))
        })?;
        Self::from_reader(file, &path.display().to_string(), mech)
    }

    /// Reads and checks CSV text from `reader`; `source` names it in errors.
    pub fn from_reader<R: Read>(reader: R, source: &str, mech: &Mechanism) -> Result<Self> {
        let fail = |line: u64, what: String| Error::Input(format!("{source}: line {line}: {what}"));
        let mut rdr = ::csv::ReaderBuilder::new()
            .has_headers(true)
            .trim(::csv::Trim::All)
            .comment(Some(b'#'))
            .flexible(false)
            .from_reader(reader);
        let header = rdr.headers().map_err(|e| csv_error(source, &e))?.clone();
        let header_line = header.position().map_or(1, |p| p.line());
        if header.is_empty() || header.iter().all(|f| f.is_empty()) {
            return Err(Error::Input(format!(
                "{source}: the file is empty; expected a header `t,q1,q2,q3` and at least {MIN_ROWS} rows"
            )));
        }
        for (k, name) in header.iter().enumerate() {
            if !COLUMNS.contains(&name) {
                return Err(fail(
                    header_line,
                    format!(
                        "unknown column `{name}` (column {}); the header must name exactly t, q1, q2, q3",
                        k + 1
                    ),
                ));
            }
            if header.iter().take(k).any(|n| n == name) {
                return Err(fail(
                    header_line,
                    format!("column `{name}` appears twice in the header"),
                ));
            }
        }
        let mut index = [0usize; 4];
        for (c, name) in COLUMNS.iter().enumerate() {
            index[c] = header.iter().position(|n| n == *name).ok_or_else(|| {
                fail(
                    header_line,
                    format!("missing column `{name}`; the header must name t, q1, q2, q3"),
                )
            })?;
        }

        let mut times = Vec::new();
        let mut angles = Vec::new();
        let mut last_line = header_line;
        for record in rdr.records() {
            let record = record.map_err(|e| csv_error(source, &e))?;
            let line = record.position().map_or(last_line + 1, |p| p.line());
            last_line = line;
            let mut row = [0.0; 4];
            for (c, name) in COLUMNS.iter().enumerate() {
                let text = &record[index[c]];
                let v: f64 = text
                    .parse()
                    .map_err(|_| fail(line, format!("`{name}` = `{text}` is not a number")))?;
                if !v.is_finite() {
                    return Err(fail(line, format!("`{name}` = `{text}` is not finite")));
                }
                row[c] = v;
            }
            // A master-link angle beyond a full turn is a unit slip: the
            // samples are degrees (they would otherwise fail later as a
            // singularity or an unreachable pose, with no word of units).
            if let Some(c) = (1..4).find(|&c| row[c].abs() > std::f64::consts::TAU) {
                return Err(fail(
                    line,
                    format!(
                        "`{}` = {} rad is more than a full turn: the angles of a joint trajectory \
                         are in radians and these look like degrees (convert them: q * pi / 180)",
                        COLUMNS[c], row[c]
                    ),
                ));
            }
            let t = row[0];
            match times.last() {
                None if t != 0.0 => {
                    return Err(fail(
                        line,
                        format!("the first time must be 0 s, found t = {t}"),
                    ));
                }
                Some(&prev) if t <= prev => {
                    return Err(fail(
                        line,
                        format!(
                            "time must increase strictly: t = {t} s does not follow t = {prev} s"
                        ),
                    ));
                }
                _ => {}
            }
            times.push(t);
            angles.push(Vector3::new(row[1], row[2], row[3]));
        }
        if times.len() < MIN_ROWS {
            return Err(Error::Input(format!(
                "{source}: too few rows: {} sample(s), at least {MIN_ROWS} are needed for a cubic spline",
                times.len()
            )));
        }
        Self::from_samples(&times, &angles, mech)
    }

    /// The reference through samples given in memory: `times` strictly
    /// increasing from exactly 0, at least [`MIN_ROWS`] of them, all finite.
    pub fn from_samples(times: &[f64], q: &[Vector3<f64>], mech: &Mechanism) -> Result<Self> {
        if let Some(&t0) = times.first()
            && t0 != 0.0
        {
            return Err(Error::Input(format!(
                "a joint trajectory starts at t = 0 s, this one at t = {t0} s"
            )));
        }
        let spline = CubicSpline3::not_a_knot(times, q)?;
        Ok(JointCsv {
            mechanism: mech.clone(),
            spline,
            first: q[0],
            last: q[q.len() - 1],
        })
    }

    /// The sample times, s.
    pub fn times(&self) -> &[f64] {
        self.spline.knots()
    }

    /// The spline through the samples.
    pub fn spline(&self) -> &CubicSpline3 {
        &self.spline
    }

    /// The mechanism whose forward kinematics gives [`JointTrajectory::task_position`].
    pub fn mechanism(&self) -> &Mechanism {
        &self.mechanism
    }
}

fn csv_error(source: &str, e: &::csv::Error) -> Error {
    match e.kind() {
        ::csv::ErrorKind::UnequalLengths {
            pos,
            expected_len,
            len,
        } => {
            let line = pos.as_ref().map_or(0, |p| p.line());
            Error::Input(format!(
                "{source}: line {line}: {len} field(s), expected {expected_len} as in the header"
            ))
        }
        ::csv::ErrorKind::Utf8 { pos, .. } => {
            let line = pos.as_ref().map_or(0, |p| p.line());
            Error::Input(format!(
                "{source}: line {line}: the text is not valid UTF-8"
            ))
        }
        _ => Error::Input(format!("{source}: {e}")),
    }
}

impl JointTrajectory for JointCsv {
    fn duration(&self) -> f64 {
        self.spline.end()
    }

    fn joint_point(&self, t: f64) -> Result<JointPoint> {
        if !t.is_finite() {
            return Err(Error::NonFinite("t".into()));
        }
        let rest = |q| JointPoint {
            q,
            qd: Vector3::zeros(),
            qdd: Vector3::zeros(),
        };
        if t < 0.0 {
            return Ok(rest(self.first));
        }
        if t > self.spline.end() {
            return Ok(rest(self.last));
        }
        let (q, qd, qdd) = self.spline.evaluate(t);
        Ok(JointPoint { q, qd, qdd })
    }

    fn task_position(&self, t: f64) -> Result<Vector3<f64>> {
        let q = self.joint_point(t)?.q;
        Ok(forward_kinematics(&self.mechanism, &q)?.position)
    }
}

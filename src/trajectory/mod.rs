//! Reference trajectories: task-space paths of the platform centre (the
//! paper's, a quintic point-to-point move, a circle) and their joint-space
//! image through the exact kinematics; joint-space samples from a CSV file;
//! the pre-run check; the scenario-file configuration. Evaluation allocates
//! nothing (`docs/trajectory.md`).

mod check;
mod circle;
mod config;
mod csv;
mod paper;
mod prefetch;
mod quintic;
mod spline;

pub use self::csv::{JointCsv, MIN_ROWS};
pub use check::{TrajectoryCheck, check_trajectory};
pub use circle::Circle;
pub use config::{
    CircleConfig, CsvConfig, PaperConfig, QuinticConfig, TrajectoryConfig, WorkingModeConfig,
};
pub use paper::PaperTrajectory;
pub use prefetch::Prefetched;
pub use quintic::{Quintic, quintic_scaling};
pub use spline::CubicSpline3;

use nalgebra::Vector3;

use crate::error::{Error, Result};
use crate::kinematics::{KinematicsData, WorkingMode, inverse_kinematics};
use crate::mechanism::Mechanism;

/// Position, velocity and acceleration of the platform centre, SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskPoint {
    pub p: Vector3<f64>,
    pub v: Vector3<f64>,
    pub a: Vector3<f64>,
}

/// Joint angles, rates and accelerations.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointPoint {
    pub q: Vector3<f64>,
    pub qd: Vector3<f64>,
    pub qdd: Vector3<f64>,
}

/// A path of the platform centre with analytic derivatives.
pub trait TaskTrajectory: Send + Sync {
    /// End time, s (the path starts at `t = 0`).
    fn duration(&self) -> f64;
    /// The platform centre and its derivatives at time `t` (NaN in, NaN out).
    fn task_point(&self, t: f64) -> TaskPoint;
}

impl<T: TaskTrajectory + ?Sized> TaskTrajectory for Box<T> {
    fn duration(&self) -> f64 {
        (**self).duration()
    }
    fn task_point(&self, t: f64) -> TaskPoint {
        (**self).task_point(t)
    }
}

/// A reference in joint space, the form every controller follows.
pub trait JointTrajectory: Send + Sync {
    /// End time, s (the reference starts at `t = 0`).
    fn duration(&self) -> f64;
    /// `q_d`, `qd_d`, `qdd_d` at time `t`.
    fn joint_point(&self, t: f64) -> Result<JointPoint>;
    /// The platform-centre reference at `t`, where the trajectory has one
    /// (task-space trajectories); joint-space ones map it through the forward kinematics.
    fn task_position(&self, t: f64) -> Result<Vector3<f64>>;
}

impl<T: JointTrajectory + ?Sized> JointTrajectory for Box<T> {
    fn duration(&self) -> f64 {
        (**self).duration()
    }
    fn joint_point(&self, t: f64) -> Result<JointPoint> {
        (**self).joint_point(t)
    }
    fn task_position(&self, t: f64) -> Result<Vector3<f64>> {
        (**self).task_position(t)
    }
}

impl<T: JointTrajectory + ?Sized> JointTrajectory for &T {
    fn duration(&self) -> f64 {
        (**self).duration()
    }
    fn joint_point(&self, t: f64) -> Result<JointPoint> {
        (**self).joint_point(t)
    }
    fn task_position(&self, t: f64) -> Result<Vector3<f64>> {
        (**self).task_position(t)
    }
}

/// A task-space trajectory followed in joint space through the exact
/// kinematics in one working mode.
pub struct TaskSpace<T> {
    pub mechanism: Mechanism,
    pub path: T,
    pub mode: WorkingMode,
}

impl<T> TaskSpace<T> {
    /// `path` followed by `mechanism` in working mode `mode`.
    pub fn new(mechanism: Mechanism, path: T, mode: WorkingMode) -> Self {
        TaskSpace {
            mechanism,
            path,
            mode,
        }
    }
}

impl<T: TaskTrajectory> JointTrajectory for TaskSpace<T> {
    fn duration(&self) -> f64 {
        self.path.duration()
    }
    fn joint_point(&self, t: f64) -> Result<JointPoint> {
        task_to_joint(&self.mechanism, &self.path.task_point(t), self.mode)
    }
    fn task_position(&self, t: f64) -> Result<Vector3<f64>> {
        Ok(self.path.task_point(t).p)
    }
}

/// The joint-space image of a task-space point (the paper's section IV):
/// `q = IK(p)`, `qd = J^{-1} v`, `qdd = J^{-1} (a - dJ/dt qd)`.
///
/// The kinematics is computed once, at `(q, 0)`: `J` does not depend on the
/// rates, so the bias `dJ/dt qd` is completed from it
/// ([`KinematicsData::jacobian_dot_qd_at`]) instead of computing the configuration at `q`
/// (three sines and cosines, the mirror centre, the singularity checks) a
/// second time for `(q, qd)`. One LU factorisation of `J` serves both solves.
pub fn task_to_joint(mech: &Mechanism, point: &TaskPoint, mode: WorkingMode) -> Result<JointPoint> {
    let q = inverse_kinematics(mech, &point.p, mode)?;
    let k0 = KinematicsData::compute(mech, &q, &Vector3::zeros())?;
    let lu = k0.jacobian.lu();
    let qd = lu
        .solve(&point.v)
        .ok_or_else(|| Error::Numerical("the Jacobian is singular".into()))?;
    let jacobian_dot_qd = k0.jacobian_dot_qd_at(mech, &qd)?;
    let qdd = lu
        .solve(&(point.a - jacobian_dot_qd))
        .ok_or_else(|| Error::Numerical("the Jacobian is singular".into()))?;
    Ok(JointPoint { q, qd, qdd })
}

/// Most rows [`sample_task_path`] returns (a million).
pub const MAX_SAMPLED_ROWS: f64 = 1e6;

/// One sample of a task-space path: the time, the task point, its joint
/// image by exact inverse kinematics, and `cond J` there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathSample {
    pub t: f64,
    pub task: TaskPoint,
    pub joint: JointPoint,
    pub cond_j: f64,
}

/// `path` every `step` seconds from 0, and at its end whether or not the
/// step divides the duration, mapped to joint space in `mode` (what
/// `spw trajectory` prints). Fails at the first unreachable or singular
/// sample, naming its time; `step` must give at most [`MAX_SAMPLED_ROWS`] rows.
pub fn sample_task_path(
    mech: &Mechanism,
    path: &dyn TaskTrajectory,
    mode: WorkingMode,
    step: f64,
) -> Result<Vec<PathSample>> {
    let duration = path.duration();
    if !(step.is_finite() && step > 0.0) {
        return Err(Error::invalid(
            "step",
            step,
            "must be a positive number of seconds",
        ));
    }
    if duration / step > MAX_SAMPLED_ROWS {
        return Err(Error::invalid(
            "step",
            step,
            format!(
                "gives more than a million rows over {duration} s; use a step of at least {:e} s",
                duration / MAX_SAMPLED_ROWS
            ),
        ));
    }
    // Whole steps short of the end (by more than rounding), then the end itself.
    let whole = (duration / step * (1.0 - 1e-12)).floor() as usize;
    let times = (0..=whole)
        .map(|k| k as f64 * step)
        .chain(std::iter::once(duration));
    times
        .map(|t| {
            let task = path.task_point(t);
            let joint =
                task_to_joint(mech, &task, mode).map_err(|e| e.context(format!("at t = {t} s")))?;
            let cond_j = crate::kinematics::singularity_measures(mech, &joint.q)?.cond_j;
            Ok(PathSample {
                t,
                task,
                joint,
                cond_j,
            })
        })
        .collect()
}

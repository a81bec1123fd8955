//! The summary `spw workspace` prints: reachable volume, the well-conditioned
//! part of it, the range of `cond J`, and how close the paper's trajectory
//! comes to the sampled boundary. Built one sample at a time, so that a
//! caller can stream the grid instead of holding it.
//!
//! ```
//! use spw::Mechanism;
//! use spw::kinematics::workspace::{WorkspaceGrid, sample_workspace};
//! use spw::report::workspace::WorkspaceSummary;
//!
//! let mech = Mechanism::default();
//! let grid = WorkspaceGrid::enclosing(&mech, [9, 9, 9]);
//! let mut summary = WorkspaceSummary::new(&mech, grid.clone(), 100.0)?;
//! for s in sample_workspace(&mech, &grid) {
//!     summary.add(&s);
//! }
//! assert_eq!(summary.points, 729);
//! assert!(summary.reachable > 0 && summary.well_conditioned <= summary.reachable);
//! # Ok::<(), spw::Error>(())
//! ```

use std::fmt::Write as _;

use nalgebra::Vector3;

use crate::error::{Error, Result};
use crate::kinematics::workspace::{WorkspaceGrid, WorkspaceSample, sample_point};
use crate::kinematics::{KNEE_OUT, inverse_kinematics, singularity_measures};
use crate::mechanism::Mechanism;
use crate::trajectory::{PaperTrajectory, TaskTrajectory};

/// Samples of the paper's trajectory checked against the grid.
const TRAJECTORY_SAMPLES: usize = 501;

/// The running summary of a workspace grid.
#[derive(Clone, Debug)]
pub struct WorkspaceSummary {
    pub grid: WorkspaceGrid,
    /// `cond J` above which a reachable point counts as near-singular.
    pub cond_limit: f64,
    /// Points added so far.
    pub points: usize,
    pub reachable: usize,
    /// Reachable points with `cond J <= cond_limit`.
    pub well_conditioned: usize,
    /// Least and largest `cond J` over the reachable points.
    pub cond_range: (f64, f64),
    /// The paper's trajectory: largest `cond J`, least `|det A|` normalised,
    /// least `B_ii / (|p| l)`.
    pub trajectory_cond: f64,
    pub trajectory_det_a: f64,
    pub trajectory_b: f64,
    trajectory: Vec<Vector3<f64>>,
    /// Distance from the trajectory to the nearest point unreachable or worse
    /// conditioned than the limit, m.
    pub nearest_bad: f64,
}

impl WorkspaceSummary {
    /// An empty summary; checks the paper's trajectory on `mech` at once.
    pub fn new(mech: &Mechanism, grid: WorkspaceGrid, cond_limit: f64) -> Result<Self> {
        if !(cond_limit.is_finite() && cond_limit > 1.0) {
            return Err(Error::invalid(
                "cond_limit",
                cond_limit,
                "must be a finite number above 1",
            ));
        }
        let traj = PaperTrajectory::default();
        let mut s = WorkspaceSummary {
            grid,
            cond_limit,
            points: 0,
            reachable: 0,
            well_conditioned: 0,
            cond_range: (f64::INFINITY, 0.0),
            trajectory_cond: 0.0,
            trajectory_det_a: f64::INFINITY,
            trajectory_b: f64::INFINITY,
            trajectory: Vec::with_capacity(TRAJECTORY_SAMPLES),
            nearest_bad: f64::INFINITY,
        };
        for k in 0..TRAJECTORY_SAMPLES {
            let t = traj.duration() * k as f64 / (TRAJECTORY_SAMPLES - 1) as f64;
            let p = traj.task_point(t).p;
            if !sample_point(mech, &p).reachable {
                return Err(Error::InvalidInput(format!(
                    "the paper's trajectory leaves the workspace at t = {t} s"
                )));
            }
            let q = inverse_kinematics(mech, &p, KNEE_OUT)?;
            let m = singularity_measures(mech, &q)?;
            s.trajectory_cond = s.trajectory_cond.max(m.cond_j);
            s.trajectory_det_a = s.trajectory_det_a.min(m.det_a_normalized.abs());
            s.trajectory_b = s.trajectory_b.min(m.b_normalized.min());
            s.trajectory.push(p);
        }
        Ok(s)
    }

    /// Counts one grid sample.
    pub fn add(&mut self, s: &WorkspaceSample) {
        self.points += 1;
        let good = s.reachable && s.cond_j <= self.cond_limit;
        if s.reachable {
            self.reachable += 1;
            self.cond_range = (
                self.cond_range.0.min(s.cond_j),
                self.cond_range.1.max(s.cond_j),
            );
        }
        if good {
            self.well_conditioned += 1;
        } else {
            for p in &self.trajectory {
                self.nearest_bad = self.nearest_bad.min((s.point - p).norm());
            }
        }
    }

    /// The volume of one grid cell, m^3.
    pub fn cell_volume(&self) -> f64 {
        let h = self.grid.spacing();
        h.x * h.y * h.z
    }

    /// The text `spw workspace` prints.
    pub fn text(&self) -> String {
        let n = self.grid.points[0];
        let (g, h) = (&self.grid, self.grid.spacing());
        let cell = self.cell_volume();
        let mut out = String::new();
        let _ = writeln!(
            out,
            "workspace of the spheroid wrist (knee out), {n}^3 grid over"
        );
        let _ = writeln!(
            out,
            "  x, y in [{:.1}, {:.1}] mm, z in [{:.1}, {:.1}] mm, cell {:.3} x {:.3} x {:.3} mm",
            g.min.x * 1e3,
            g.max.x * 1e3,
            g.min.z * 1e3,
            g.max.z * 1e3,
            h.x * 1e3,
            h.y * 1e3,
            h.z * 1e3
        );
        let _ = writeln!(
            out,
            "reachable points: {} of {} -> volume {:.1} cm^3",
            self.reachable,
            self.points,
            self.reachable as f64 * cell * 1e6
        );
        let _ = writeln!(
            out,
            "  of which cond J <= {}: {} -> volume {:.1} cm^3",
            self.cond_limit,
            self.well_conditioned,
            self.well_conditioned as f64 * cell * 1e6
        );
        let _ = writeln!(
            out,
            "cond J over reachable points: min {:.4}, max {:.4e}",
            self.cond_range.0, self.cond_range.1
        );
        let _ = writeln!(
            out,
            "paper's trajectory (0 <= t <= 5 s, {TRAJECTORY_SAMPLES} samples):"
        );
        let _ = writeln!(
            out,
            "  max cond J {:.4}, min |det A| normalized {:.4}, min B_ii/(|p| l) {:.4}",
            self.trajectory_cond, self.trajectory_det_a, self.trajectory_b
        );
        let _ = writeln!(
            out,
            "  distance to the nearest grid point unreachable or with cond J > {}: {:.2} mm",
            self.cond_limit,
            self.nearest_bad * 1e3
        );
        out
    }
}

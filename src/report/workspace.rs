//! `spw workspace`: the reachable workspace (knee out) sampled on a grid,
//! streamed to a CSV one point at a time (never held), summarised, drawn as
//! a 3D page, and measured against the paper's path.
//!
//! ```no_run
//! use spw::Mechanism;
//! use spw::report::workspace::write_workspace;
//!
//! let report = write_workspace(&Mechanism::default(), 41, 100.0, "out/workspace.csv".as_ref(), &mut |_, _| {})?;
//! print!("{report}");
//! # Ok::<(), spw::Error>(())
//! ```

use std::fmt;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use nalgebra::Vector3;

use crate::error::{Error, Result};
use crate::kinematics::workspace::{
    MAX_WORKSPACE_POINTS, WorkspaceGrid, WorkspaceSummary, sample_point,
};
use crate::kinematics::{KNEE_OUT, inverse_kinematics, singularity_measures};
use crate::mechanism::Mechanism;
use crate::report::output::{atomic_write, atomic_write_with};
use crate::trajectory::{PaperTrajectory, TaskTrajectory};

/// Samples of the paper's path measured against the grid.
const PATH_SAMPLES: usize = 500;

/// What `spw workspace` found and wrote.
#[derive(Clone, Debug)]
pub struct WorkspaceReport {
    /// Grid points along each axis.
    pub points: usize,
    pub grid: WorkspaceGrid,
    pub summary: WorkspaceSummary,
    /// Along the paper's path: the largest `cond J`, the least normalised
    /// `|det A|` and the least normalised `B_ii`.
    pub path_max_cond: f64,
    pub path_min_det_a: f64,
    pub path_min_b: f64,
    /// The CSV (x, y, z in m, reachable, cond J, det A in m^3) and the 3D page.
    pub csv: PathBuf,
    pub html: PathBuf,
}

/// Samples the workspace of `mech` on a `points`^3 grid enclosing it,
/// streams every sample to `csv` (written whole or not at all), writes the
/// 3D view beside it (`.html`), and summarises with the given `cond J`
/// limit. `progress(done, total)` is called every 4,096 points.
pub fn write_workspace(
    mech: &Mechanism,
    points: usize,
    cond_limit: f64,
    csv: &Path,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<WorkspaceReport> {
    if !(cond_limit.is_finite() && cond_limit > 1.0) {
        return Err(Error::invalid(
            "cond_limit",
            cond_limit,
            "must be a finite number above 1",
        ));
    }
    let total = points
        .checked_pow(3)
        .filter(|&t| points >= 2 && t <= MAX_WORKSPACE_POINTS);
    let Some(total) = total else {
        return Err(Error::invalid(
            "points",
            points,
            format!(
                "the grid has points^3 samples: at least 2 per axis, at most {MAX_WORKSPACE_POINTS} in all"
            ),
        ));
    };
    let grid = WorkspaceGrid::enclosing(mech, [points; 3]);

    // The paper's path first: the summary measures how close the grid's bad
    // points come to it.
    let traj = PaperTrajectory::default();
    let (mut path_max_cond, mut path_min_det_a, mut path_min_b) =
        (0.0f64, f64::INFINITY, f64::INFINITY);
    let mut path: Vec<Vector3<f64>> = Vec::with_capacity(PATH_SAMPLES + 1);
    for k in 0..=PATH_SAMPLES {
        let t = traj.duration() * k as f64 / PATH_SAMPLES as f64;
        let p = traj.task_point(t).p;
        if !sample_point(mech, &p).reachable {
            return Err(Error::InvalidInput(format!(
                "the paper's trajectory leaves the workspace of this mechanism at t = {t} s"
            )));
        }
        let q = inverse_kinematics(mech, &p, KNEE_OUT)?;
        let m = singularity_measures(mech, &q)?;
        path_max_cond = path_max_cond.max(m.cond_j);
        path_min_det_a = path_min_det_a.min(m.det_a_normalized.abs());
        path_min_b = path_min_b.min(m.b_normalized.min());
        path.push(p);
    }

    let mut summary = WorkspaceSummary::new(cond_limit, path);
    atomic_write_with(csv, |w| {
        w.write_all(b"x,y,z,reachable,cond_j,det_a\n")?;
        for (index, s) in grid.samples(mech).enumerate() {
            writeln!(
                w,
                "{},{},{},{},{},{}",
                s.point.x, s.point.y, s.point.z, s.reachable as u8, s.cond_j, s.det_a
            )?;
            summary.add(&s);
            if index % 4096 == 0 {
                progress(index as u64, total as u64);
            }
        }
        Ok(())
    })?;
    progress(total as u64, total as u64);
    // The 3D view of the same grid, sampled again rather than held.
    let html = csv.with_extension("html");
    let page = crate::report::html::workspace_page(mech, grid.samples(mech), points)?;
    atomic_write(&html, page.as_bytes())?;
    Ok(WorkspaceReport {
        points,
        grid,
        summary,
        path_max_cond,
        path_min_det_a,
        path_min_b,
        csv: csv.to_path_buf(),
        html,
    })
}

impl fmt::Display for WorkspaceReport {
    /// The summary `spw workspace` prints.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (g, s, n) = (&self.grid, &self.summary, self.points);
        let h = g.spacing();
        let cell_cm3 = h.x * h.y * h.z * 1e6;
        writeln!(
            f,
            "workspace of the spheroid wrist (knee out), {n}^3 grid over"
        )?;
        writeln!(
            f,
            "  x, y in [{:.1}, {:.1}] mm, z in [{:.1}, {:.1}] mm, cell {:.3} x {:.3} x {:.3} mm",
            g.min.x * 1e3,
            g.max.x * 1e3,
            g.min.z * 1e3,
            g.max.z * 1e3,
            h.x * 1e3,
            h.y * 1e3,
            h.z * 1e3
        )?;
        writeln!(
            f,
            "reachable points: {} of {} -> volume {:.1} cm^3",
            s.reachable,
            s.samples,
            s.reachable as f64 * cell_cm3
        )?;
        writeln!(
            f,
            "  of which cond J <= {}: {} -> volume {:.1} cm^3",
            s.cond_limit,
            s.well_conditioned,
            s.well_conditioned as f64 * cell_cm3
        )?;
        writeln!(
            f,
            "cond J over reachable points: min {:.4}, max {:.4e}",
            s.cond_min, s.cond_max
        )?;
        writeln!(
            f,
            "paper's trajectory (0 <= t <= 5 s, {} samples):",
            PATH_SAMPLES + 1
        )?;
        writeln!(
            f,
            "  max cond J {:.4}, min |det A| normalized {:.4}, min B_ii/(|p| l) {:.4}",
            self.path_max_cond, self.path_min_det_a, self.path_min_b
        )?;
        writeln!(
            f,
            "  distance to the nearest grid point unreachable or with cond J > {}: {:.2} mm",
            s.cond_limit,
            s.nearest_bad * 1e3
        )?;
        writeln!(f, "wrote {}", self.csv.display())
    }
}

//! `spw workspace`: the reachable workspace (knee out) sampled on a grid,
//! streamed to a CSV one point at a time (never held), summarised, drawn as
//! a 3D page and as two static figures (from above and from the side, each
//! cell coloured by the smallest condition number of `J` along the line of
//! sight, log colour scale, grey where no point of that line is reachable;
//! PNG and SVG), and measured against the paper's path.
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

use crate::error::ensure;
use crate::error::{Error, Result};
use crate::kinematics::workspace::{
    MAX_WORKSPACE_POINTS, WorkspaceGrid, WorkspaceSample, WorkspaceSummary, sample_point,
};
use crate::kinematics::{KNEE_OUT, inverse_kinematics, singularity_measures};
use crate::mechanism::Mechanism;
use crate::report::output::{atomic_write, atomic_write_with};
use crate::report::plot::{Heatmap, save_heatmap};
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
    /// The static figures: `<stem>_top` and `<stem>_side`, PNG and SVG.
    pub figures: Vec<PathBuf>,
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

    let mut summary = WorkspaceSummary::new(cond_limit, path.clone());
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
    // The static figures, from a third pass over the grid.
    let dir = csv.parent().unwrap_or(Path::new("."));
    let stem = csv
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("workspace");
    let figures = save_workspace_figures(&grid, grid.samples(mech), &path, dir, stem)?;
    Ok(WorkspaceReport {
        figures,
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
        writeln!(f, "wrote {}", self.csv.display())?;
        writeln!(f, "wrote {}", self.html.display())?;
        for p in &self.figures {
            writeln!(f, "wrote {}", p.display())?;
        }
        Ok(())
    }
}

/// Gathers the samples of `grid` (x fastest, then y, then z, as
/// [`WorkspaceGrid::samples`] gives them) into the two projections and
/// writes `dir/<stem>_top.{png,svg}` and `dir/<stem>_side.{png,svg}`, with
/// the task path `path` (platform centres, m; the paper's path for
/// `spw workspace`) drawn over both, projected the same way.
pub fn save_workspace_figures(
    grid: &WorkspaceGrid,
    samples: impl IntoIterator<Item = WorkspaceSample>,
    path: &[Vector3<f64>],
    dir: &Path,
    stem: &str,
) -> Result<Vec<PathBuf>> {
    let [nx, ny, nz] = grid.points;
    ensure!(
        nx >= 2 && ny >= 2 && nz >= 2,
        "a workspace figure needs at least 2 grid points per axis"
    );
    let mut top = vec![f64::INFINITY; nx * ny];
    let mut side = vec![f64::INFINITY; nx * nz];
    let mut count = 0usize;
    let mut reachable = 0usize;
    // The reachable points' index box, to crop the drawing to it.
    let (mut lo, mut hi) = ([usize::MAX; 3], [0usize; 3]);
    for (n, s) in samples.into_iter().enumerate() {
        let (i, j, k) = (n % nx, (n / nx) % ny, n / (nx * ny));
        ensure!(k < nz, "more samples than the grid's {nx} x {ny} x {nz}");
        count += 1;
        if s.reachable && s.cond_j.is_finite() {
            reachable += 1;
            for (a, v) in [i, j, k].into_iter().enumerate() {
                lo[a] = lo[a].min(v);
                hi[a] = hi[a].max(v);
            }
            top[j * nx + i] = top[j * nx + i].min(s.cond_j);
            side[k * nx + i] = side[k * nx + i].min(s.cond_j);
        }
    }
    ensure!(
        count == nx * ny * nz,
        "{count} samples for a grid of {nx} x {ny} x {nz}"
    );
    ensure!(reachable > 0, "no reachable grid point to draw");
    let unreached = |v: &mut Vec<f64>| {
        v.iter_mut()
            .filter(|c| c.is_infinite())
            .for_each(|c| *c = f64::NAN)
    };
    unreached(&mut top);
    unreached(&mut side);
    // One empty cell around the reachable box, where the grid has it.
    let range = |a: usize, n: usize| lo[a].saturating_sub(1)..(hi[a] + 2).min(n);
    let (ri, rj, rk) = (range(0, nx), range(1, ny), range(2, nz));
    let crop = |v: &[f64], rows: std::ops::Range<usize>| -> Vec<f64> {
        rows.flat_map(|r| ri.clone().map(move |i| v[r * nx + i]))
            .collect()
    };
    let (top, side) = (crop(&top, rj.clone()), crop(&side, rk.clone()));
    let axis = |k: usize, n: std::ops::Range<usize>| -> Vec<f64> {
        n.map(|i| {
            let mut idx = [0, 0, 0];
            idx[k] = i;
            grid.point(idx[0], idx[1], idx[2])[k] * 1e3
        })
        .collect()
    };
    let (x, y, z) = (axis(0, ri.clone()), axis(1, rj), axis(2, rk));
    let caption = format!("{reachable} of {count} grid points reachable");
    let projected = |a: usize, b: usize| -> Vec<(String, Vec<(f64, f64)>)> {
        if path.is_empty() {
            return Vec::new();
        }
        vec![(
            "the paper's task path".to_string(),
            path.iter().map(|p| (p[a] * 1e3, p[b] * 1e3)).collect(),
        )]
    };
    let figures = [
        (
            "top",
            Heatmap {
                title: format!("workspace from above: smallest cond J along z ({caption})"),
                x_label: "x [mm]".into(),
                y_label: "y [mm]".into(),
                value_label: "cond J".into(),
                x: x.clone(),
                y,
                values: top,
                log_colour: true,
                paths: projected(0, 1),
                ..Default::default()
            },
        ),
        (
            "side",
            Heatmap {
                title: format!("workspace from the side: smallest cond J along y ({caption})"),
                x_label: "x [mm]".into(),
                y_label: "z [mm]".into(),
                value_label: "cond J".into(),
                x,
                y: z,
                values: side,
                log_colour: true,
                paths: projected(0, 2),
                ..Default::default()
            },
        ),
    ];
    let mut written = Vec::new();
    for (view, h) in &figures {
        let name = format!("{stem}_{view}");
        save_heatmap(h, dir, &name)?;
        written.push(dir.join(format!("{name}.png")));
        written.push(dir.join(format!("{name}.svg")));
    }
    Ok(written)
}

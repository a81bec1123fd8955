//! The static figures of `spw workspace`: the reachable workspace seen from
//! above (x-y) and from the side (x-z), each cell coloured by the best
//! (smallest) condition number of `J` along the line of sight, on a log
//! colour scale; grey where no point of that line is reachable. PNG and SVG,
//! like every figure of spw.

use std::path::{Path, PathBuf};

use crate::error::{Result, ensure};
use crate::kinematics::workspace::{WorkspaceGrid, WorkspaceSample};

use super::plot::{Heatmap, save_heatmap};

/// Gathers the samples of `grid` (x fastest, then y, then z, as
/// [`WorkspaceGrid::samples`] gives them) into the two projections and
/// writes `dir/<stem>_top.{png,svg}` and `dir/<stem>_side.{png,svg}`.
pub fn save_workspace_figures(
    grid: &WorkspaceGrid,
    samples: impl IntoIterator<Item = WorkspaceSample>,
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

//! Sampling the reachable workspace (knee out) on a grid, streamed: the
//! samples come one at a time ([`WorkspaceGrid::samples`]) and the summary
//! ([`WorkspaceSummary`]) is gathered as they pass, so a fine grid needs no
//! memory beyond one sample.

use nalgebra::Vector3;

use super::{KNEE_OUT, SingularityLimits, inverse_kinematics, singularity_measures};
use crate::mechanism::Mechanism;

/// A box of platform-centre positions sampled on a regular grid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WorkspaceGrid {
    pub min: Vector3<f64>,
    pub max: Vector3<f64>,
    /// Number of points along x, y, z (at least 2 each).
    pub points: [usize; 3],
}

impl WorkspaceGrid {
    /// A box that holds every reachable point of the upper half-space. The
    /// mirror condition `|p|^2 = 2 p . S_i` puts `p` on the sphere of centre
    /// `S_i` through the origin, so `|p| <= 2 |S_i| <= 2 (R + l)`.
    pub fn enclosing(mech: &Mechanism, points: [usize; 3]) -> Self {
        let reach = 2.0 * (mech.radius() + mech.link_length());
        WorkspaceGrid {
            min: Vector3::new(-reach, -reach, 0.0),
            max: Vector3::new(reach, reach, reach),
            points,
        }
    }

    /// Grid spacing along each axis.
    pub fn spacing(&self) -> Vector3<f64> {
        Vector3::from_fn(|k, _| (self.max[k] - self.min[k]) / (self.points[k] - 1) as f64)
    }

    /// The number of grid points, `None` when it does not fit a `usize`.
    pub fn point_count(&self) -> Option<usize> {
        let [nx, ny, nz] = self.points;
        nx.checked_mul(ny)?.checked_mul(nz)
    }

    /// Every sample of the grid, x fastest, computed as the iterator is advanced.
    pub fn samples<'a>(
        &'a self,
        mech: &'a Mechanism,
    ) -> impl Iterator<Item = WorkspaceSample> + 'a {
        let [nx, ny, nz] = self.points;
        (0..nz).flat_map(move |k| {
            (0..ny)
                .flat_map(move |j| (0..nx).map(move |i| sample_point(mech, &self.point(i, j, k))))
        })
    }

    /// The point of grid index `(i, j, k)`.
    pub fn point(&self, i: usize, j: usize, k: usize) -> Vector3<f64> {
        let h = self.spacing();
        self.min + Vector3::new(i as f64 * h.x, j as f64 * h.y, k as f64 * h.z)
    }
}

/// One sample of the workspace.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WorkspaceSample {
    pub point: Vector3<f64>,
    /// Reachable by all three legs, knee out, and away from singularities.
    pub reachable: bool,
    /// Condition number of `J` (NaN where unreachable).
    pub cond_j: f64,
    /// `det A` in m^3 (NaN where unreachable).
    pub det_a: f64,
}

/// The most grid points `spw workspace` samples (about 7.5 GB of CSV and
/// several minutes): a size the user sets is checked against it before any
/// work starts.
pub const MAX_WORKSPACE_POINTS: usize = 100_000_000;

/// What the summary of `spw workspace` says about the samples, gathered one
/// sample at a time: the reachable volume, the volume with `cond J` at most
/// a limit, the range of `cond J`, and how close a path (given as points)
/// comes to a grid point that is unreachable or worse conditioned than the limit.
#[derive(Clone, Debug)]
pub struct WorkspaceSummary {
    pub cond_limit: f64,
    pub samples: usize,
    pub reachable: usize,
    /// Reachable with `cond J <= cond_limit`.
    pub well_conditioned: usize,
    /// Smallest and largest `cond J` over reachable samples (`inf`, 0 before any).
    pub cond_min: f64,
    pub cond_max: f64,
    /// Distance from the path to the nearest bad sample (`inf` before any).
    pub nearest_bad: f64,
    path: Vec<Vector3<f64>>,
    path_min: Vector3<f64>,
    path_max: Vector3<f64>,
}

impl WorkspaceSummary {
    /// An empty summary for a path given by its points.
    pub fn new(cond_limit: f64, path: Vec<Vector3<f64>>) -> Self {
        let inf = Vector3::repeat(f64::INFINITY);
        let (path_min, path_max) = path
            .iter()
            .fold((inf, -inf), |(lo, hi), p| (lo.inf(p), hi.sup(p)));
        WorkspaceSummary {
            cond_limit,
            samples: 0,
            reachable: 0,
            well_conditioned: 0,
            cond_min: f64::INFINITY,
            cond_max: 0.0,
            nearest_bad: f64::INFINITY,
            path,
            path_min,
            path_max,
        }
    }

    /// Takes one sample into account.
    pub fn add(&mut self, s: &WorkspaceSample) {
        self.samples += 1;
        let good = s.reachable && s.cond_j <= self.cond_limit;
        if s.reachable {
            self.reachable += 1;
            self.cond_min = self.cond_min.min(s.cond_j);
            self.cond_max = self.cond_max.max(s.cond_j);
        }
        if good {
            self.well_conditioned += 1;
            return;
        }
        // The path's bounding box is a lower bound of the distance: most bad
        // samples are far from the path and cost one box test.
        let outside = (self.path_min - s.point)
            .sup(&(s.point - self.path_max))
            .sup(&Vector3::zeros());
        if outside.norm() >= self.nearest_bad {
            return;
        }
        for p in &self.path {
            self.nearest_bad = self.nearest_bad.min((s.point - p).norm());
        }
    }
}

/// The sample at one point.
pub fn sample_point(mech: &Mechanism, point: &Vector3<f64>) -> WorkspaceSample {
    let measures =
        inverse_kinematics(mech, point, KNEE_OUT).and_then(|q| singularity_measures(mech, &q));
    // Reachable means what the kinematics accepts: knee out and no closer to
    // a singularity than the default limits.
    let limits = SingularityLimits::default();
    match measures {
        Ok(m)
            if m.cond_j.is_finite()
                && m.b_normalized.min() >= limits.min_b
                && m.det_a_normalized.abs() >= limits.min_det_a =>
        {
            WorkspaceSample {
                point: *point,
                reachable: true,
                cond_j: m.cond_j,
                det_a: m.det_a,
            }
        }
        _ => WorkspaceSample {
            point: *point,
            reachable: false,
            cond_j: f64::NAN,
            det_a: f64::NAN,
        },
    }
}

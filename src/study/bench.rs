//! Work-precision study of the plant's integrators (`spw bench integrators`):
//! how accurately each integrator setting reproduces a closed-loop run, and
//! at what cost in wall time.
//!
//! Every setting runs the whole closed loop of a scenario (the controller,
//! the zero-order hold, the sensors: the run a user would make), and its
//! joint angles at every sampling instant are compared with a reference run
//! of the same scenario at a far tighter tolerance. The torque is constant
//! over each control period, so the plant's equations are smooth within a
//! period and every integrator restarts at each sampling instant (RK4
//! shortens its last step to land on it; Dormand-Prince re-evaluates its
//! first stage there): one large step per period loses nothing when the
//! error allows it. The study measures whether it does (docs/simulation.md).

use std::path::Path;
use std::time::Instant;

use nalgebra::Vector3;

use crate::error::{Context, Error, Result};
use crate::report::output::atomic_write;
use crate::report::plot::{Figure, Panel, Series, save_figure};
use crate::scenario::{Scenario, Setup};
use crate::sim::{IntegratorConfig, Outcome, Simulation, Step, fmt_number};

/// The reference for a control period of `period` s: Dormand-Prince 5(4)
/// at `rtol = atol = 1e-14` with steps of at most a tenth of a period, so
/// that it cannot coincide with any setting of the study (on the paper's
/// experiment the adaptive integrator meets even 1e-12 with one step per
/// period). [`reference_check`] bounds its own error.
pub fn reference(period: f64) -> IntegratorConfig {
    IntegratorConfig::DormandPrince {
        rtol: 1e-14,
        atol: 1e-14,
        max_step: period / 10.0,
        min_step: 1e-12,
    }
}

/// An independent check of [`reference()`]: RK4 at 40 steps per period (a
/// different method on a different grid). Their distance is what the
/// reference may be off by, rounding included.
pub fn reference_check(period: f64) -> IntegratorConfig {
    IntegratorConfig::Rk4 {
        step: period / 40.0,
    }
}

/// How the reference is described in the study's outputs.
pub const REFERENCE_LABEL: &str = "DP5(4) at rtol = atol = 1e-14, steps of at most 0.1 period";

/// One integrator setting of the study, with the name it is shown under.
#[derive(Clone, Debug, PartialEq)]
pub struct Method {
    /// The family the figure draws as one curve ("RK4", "Dormand-Prince 5(4)").
    pub family: &'static str,
    pub config: IntegratorConfig,
}

impl Method {
    /// What the table shows: the step (and steps per control period) or the tolerance.
    pub fn label(&self, period: f64) -> String {
        match self.config {
            IntegratorConfig::Rk4 { step } => {
                let n = (period / step - 1e-9).ceil().max(1.0);
                format!("RK4, step {} s ({} per period)", fmt_number(step), n)
            }
            IntegratorConfig::DormandPrince { rtol, atol, .. } if rtol == atol => {
                format!("DP5(4), tol {}", fmt_number(rtol))
            }
            IntegratorConfig::DormandPrince { rtol, atol, .. } => {
                format!(
                    "DP5(4), rtol {}, atol {}",
                    fmt_number(rtol),
                    fmt_number(atol)
                )
            }
        }
    }
}

/// The settings the study compares for a control period of `period` s:
/// RK4 at 4, 2 and 1 steps per period and at 5, 10 and 20 (10 is spw's
/// former default, 0.1 ms at 1 kHz), and Dormand-Prince 5(4) at tolerances
/// 1e-6 to 1e-14 with steps of up to one period (the adaptive integrator
/// then takes one step per period where the error allows it).
pub fn default_methods(period: f64) -> Vec<Method> {
    let rk4 = [1.0, 2.0, 4.0, 5.0, 10.0, 20.0]
        .into_iter()
        .map(|n| Method {
            family: "RK4",
            config: IntegratorConfig::Rk4 { step: period / n },
        });
    let dp = [1e-6, 1e-8, 1e-10, 1e-12, 1e-13, 1e-14]
        .into_iter()
        .map(|tol| Method {
            family: "Dormand-Prince 5(4)",
            config: IntegratorConfig::DormandPrince {
                rtol: tol,
                atol: tol,
                max_step: period,
                min_step: 1e-12,
            },
        });
    rk4.chain(dp).collect()
}

/// What one setting gave.
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    pub method: Method,
    /// Largest joint-angle difference from the reference at the last row, rad.
    pub final_error: f64,
    /// Largest joint-angle difference from the reference over every row, rad.
    pub max_error: f64,
    /// Median wall time of the closed-loop run (setup excluded), s.
    pub wall_time: f64,
    /// Accepted and rejected integrator steps, right-hand-side evaluations.
    pub steps: usize,
    pub rejected: usize,
    pub evaluations: usize,
}

/// The study: every setting's point, the reference and how far it may be off.
#[derive(Clone, Debug, PartialEq)]
pub struct WorkPrecision {
    pub scenario: String,
    pub control_period: f64,
    pub rows: usize,
    /// Largest joint-angle difference between [`reference()`] and
    /// [`reference_check`] at the last row and over every row, rad: the
    /// reference's own error is about this or less.
    pub reference_uncertainty: (f64, f64),
    /// Wall-time runs per setting (the median is kept).
    pub repeats: usize,
    pub points: Vec<Point>,
}

/// The joint angles of every row of one closed-loop run, and its work.
struct Run {
    q: Vec<Vector3<f64>>,
    seconds: f64,
    steps: usize,
    rejected: usize,
    evaluations: usize,
}

fn run_once(setup: &mut Setup, config: IntegratorConfig) -> Result<Run> {
    let mut settings = setup.settings.clone();
    settings.integrator = config;
    let start = Instant::now();
    let mut sim = Simulation::new(
        &setup.plant,
        setup.controller.as_mut(),
        setup.trajectory.as_ref(),
        &settings,
    )?;
    let mut q = Vec::with_capacity(sim.control_steps());
    while let Step::Row(row) = sim.step() {
        q.push(row.q);
    }
    let seconds = start.elapsed().as_secs_f64();
    if let Some(Outcome::Stopped { message, .. }) = sim.outcome() {
        return Err(Error::Numerical(format!(
            "the run stopped early: {message}"
        )));
    }
    let integrator = sim.integrator();
    Ok(Run {
        q,
        seconds,
        steps: integrator.steps,
        rejected: integrator.rejected,
        evaluations: integrator.evaluations,
    })
}

/// Largest joint-angle difference at the last row and over every row, rad.
fn errors(run: &[Vector3<f64>], reference: &[Vector3<f64>]) -> (f64, f64) {
    let diff = |(a, b): (&Vector3<f64>, &Vector3<f64>)| (a - b).amax();
    let last = run.last().zip(reference.last()).map_or(f64::NAN, diff);
    let max = run.iter().zip(reference).map(diff).fold(0.0, f64::max);
    (last, max)
}

/// Runs the study on `scenario`: the reference and its check once, then
/// every method `repeats` times (at least once; the median wall time is
/// kept). `progress` is told each method's label as it starts.
///
/// Errors: a scenario that cannot be set up, `repeats` above 100, or a
/// method whose run stops early (named with the reason).
pub fn work_precision(
    scenario: &Scenario,
    methods: &[Method],
    repeats: usize,
    progress: &mut dyn FnMut(&str),
) -> Result<WorkPrecision> {
    if repeats > 100 {
        return Err(Error::invalid("repeats", repeats, "must be at most 100"));
    }
    let repeats = repeats.max(1);
    let mut setup = scenario.setup()?;
    let period = 1.0 / setup.settings.control_rate;
    progress(REFERENCE_LABEL);
    let reference = run_once(&mut setup, reference(period)).context("the reference run")?;
    progress("the reference's check, RK4 at 40 steps per period");
    let check = run_once(&mut setup, reference_check(period)).context("the reference check")?;
    let reference_uncertainty = errors(&check.q, &reference.q);
    let mut points = Vec::with_capacity(methods.len());
    for method in methods {
        let label = method.label(period);
        progress(&label);
        let mut times = Vec::with_capacity(repeats);
        let mut run = None;
        for _ in 0..repeats {
            let r = run_once(&mut setup, method.config).with_context(|| label.clone())?;
            times.push(r.seconds);
            run = Some(r);
        }
        let run = run.expect("at least one repeat");
        times.sort_by(f64::total_cmp);
        let (final_error, max_error) = errors(&run.q, &reference.q);
        points.push(Point {
            method: method.clone(),
            final_error,
            max_error,
            wall_time: times[times.len() / 2],
            steps: run.steps,
            rejected: run.rejected,
            evaluations: run.evaluations,
        });
    }
    Ok(WorkPrecision {
        scenario: scenario.name.clone(),
        control_period: period,
        rows: reference.q.len(),
        reference_uncertainty,
        repeats,
        points,
    })
}

impl WorkPrecision {
    /// The work-precision figure: joint error against wall time, log-log,
    /// one curve per family (the final error, then the largest over the
    /// run), and the largest error against the load-independent work, the
    /// right-hand-side evaluations. A dashed line marks the reference's own
    /// uncertainty: differences near it are rounding, not integration error.
    pub fn figure(&self) -> Figure {
        let families: Vec<&str> = self.points.iter().fold(Vec::new(), |mut v, p| {
            if !v.contains(&p.method.family) {
                v.push(p.method.family);
            }
            v
        });
        let panel =
            |title: &str, x_label: &str, x: fn(&Point) -> f64, y: fn(&Point) -> f64, floor: f64| {
                let mut panel = Panel::new(title, x_label, "joint error (rad)");
                panel.log_x = true;
                panel.log_y = true;
                panel.markers = true;
                for family in &families {
                    let mut pts: Vec<&Point> = self
                        .points
                        .iter()
                        .filter(|p| p.method.family == *family)
                        .collect();
                    pts.sort_by(|a, b| x(a).total_cmp(&x(b)));
                    panel = panel.with(Series::new(
                        *family,
                        pts.iter().map(|p| x(p)).collect(),
                        pts.iter().map(|p| y(p)).collect(),
                    ));
                }
                let xs = self.points.iter().map(x);
                let (lo, hi) = (
                    xs.clone().fold(f64::INFINITY, f64::min),
                    xs.fold(0.0, f64::max),
                );
                panel.with(Series::dashed(
                    "the reference's uncertainty",
                    vec![lo, hi],
                    vec![floor; 2],
                ))
            };
        let time = "wall time of the closed-loop run (ms)";
        let mut figure = Figure::new(
            format!(
                "Work-precision of the plant's integrators, scenario {}",
                self.scenario
            ),
            vec![
                panel(
                    "Joint error at the end of the run, against the reference",
                    time,
                    |p| p.wall_time * 1e3,
                    |p| p.final_error,
                    self.reference_uncertainty.0,
                ),
                panel(
                    "Largest joint error over the run",
                    time,
                    |p| p.wall_time * 1e3,
                    |p| p.max_error,
                    self.reference_uncertainty.1,
                ),
                panel(
                    "Largest joint error against the work",
                    "right-hand-side evaluations (full-model forward dynamics)",
                    |p| p.evaluations as f64,
                    |p| p.max_error,
                    self.reference_uncertainty.1,
                ),
            ],
        );
        figure.panel_height = 300;
        figure
    }

    /// What the table is measured against, in one line.
    pub fn headline(&self) -> String {
        format!(
            "scenario {}: {} rows; reference {REFERENCE_LABEL} (within {:.1e} rad at the end and \
             {:.1e} rad over the run of RK4 at 40 steps per period)",
            self.scenario, self.rows, self.reference_uncertainty.0, self.reference_uncertainty.1
        )
    }

    /// The table of docs/simulation.md, as Markdown.
    pub fn markdown(&self) -> String {
        let mut s = String::from(
            "| integrator | final joint error [rad] | max joint error [rad] | wall time [ms] | steps | evaluations |\n\
             |---|---|---|---|---|---|\n",
        );
        for p in &self.points {
            let steps = if p.rejected > 0 {
                format!("{} (+{} rejected)", p.steps, p.rejected)
            } else {
                p.steps.to_string()
            };
            s += &format!(
                "| {} | {:.1e} | {:.1e} | {:.1} | {} | {} |\n",
                p.method.label(self.control_period),
                p.final_error,
                p.max_error,
                p.wall_time * 1e3,
                steps,
                p.evaluations
            );
        }
        s
    }

    /// Writes `work_precision.png` and `.svg` (the figure) and
    /// `work_precision.md` (the table, with the reference's uncertainty) into `dir`.
    pub fn write(&self, dir: &Path) -> Result<()> {
        save_figure(&self.figure(), dir, "work_precision")?;
        let text = format!(
            "{}; wall time: median of {} runs of the closed loop.\n\n{}",
            self.headline(),
            self.repeats,
            self.markdown()
        );
        atomic_write(&dir.join("work_precision.md"), text.as_bytes())
    }
}

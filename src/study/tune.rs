//! `spw tune`: the controller settings that minimise a stated objective over
//! a study's draws, by Nelder-Mead or particle swarm (argmin).
//!
//! ```toml
//! [tune]
//! controller = "PD"            # label; default: the study's only controller
//! method = "nelder_mead"       # or "particle_swarm"
//! iterations = 40
//!
//! [[tune.parameter]]
//! path = "controller.kp"
//! min = 50.0
//! max = 3000.0
//! log = true                   # search log(kp)
//!
//! [[tune.objective]]           # objective = sum of weight x statistic
//! metric = "rms_task_error"
//! statistic = "p95"            # "mean", "max" or "pNN"
//! weight = 1000.0              # per metre: the term is in millimetres
//! ```
//!
//! Every evaluation runs the chosen controller on every draw of the study
//! (the same draws each time: common random numbers, so the objective is a
//! deterministic function of the settings); `[[grid]]` is ignored. The
//! objective is `sum_i w_i S_i(metric_i) + failure_penalty * (stopped runs /
//! runs)`, the statistics taken over the runs that completed. A run that
//! never settles counts with the settling time of its whole duration.
//!
//! The search works in the unit box: each parameter maps linearly (or
//! logarithmically) from `[min, max]` to `[0, 1]`. Nelder-Mead starts from
//! the simplex of the start point and steps of 0.25 along each axis; a vertex
//! outside the box is evaluated at its projection onto the box, its objective
//! scaled by `1 + (distance outside)` so that the search is pushed back in.
//! Particle swarm keeps its particles in the box and draws them from a
//! stream seeded with the study seed.

use std::sync::Mutex;

use crate::error::{Context, Result, bail, ensure, err};
use argmin::core::{CostFunction, Executor, State};
use argmin::solver::neldermead::NelderMead;
use argmin::solver::particleswarm::ParticleSwarm;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use toml::{Table, Value};

use super::paths::{check_path, numbers};
use super::run::{draw_overrides, in_pool};
use super::spec::Study;
use super::summary::{MetricInfo, metric};
use crate::report::plot::{Figure, Panel, Series, percentile};
use crate::scenario::set_path;
use crate::sim::Metrics;

/// The optimiser.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TuneMethod {
    #[default]
    NelderMead,
    ParticleSwarm,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct TuneSpec {
    controller: Option<String>,
    #[serde(default)]
    method: TuneMethod,
    iterations: Option<u64>,
    particles: Option<usize>,
    failure_penalty: Option<f64>,
    #[serde(default)]
    parameter: Vec<ParameterSpec>,
    #[serde(default)]
    objective: Vec<TermSpec>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ParameterSpec {
    path: String,
    min: f64,
    max: f64,
    #[serde(default)]
    log: bool,
    start: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TermSpec {
    metric: String,
    statistic: String,
    #[serde(default = "one")]
    weight: f64,
}

fn one() -> f64 {
    1.0
}

/// A tuned setting: one number (written to every element of an array setting).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TuneParameter {
    pub path: String,
    pub min: f64,
    pub max: f64,
    pub log: bool,
    pub start: f64,
    /// Elements of the setting (an array gets the value in each).
    pub len: usize,
    pub is_array: bool,
}

impl TuneParameter {
    /// The value at unit coordinate `u` (clamped into `[0, 1]`).
    pub fn at(&self, u: f64) -> f64 {
        let u = u.clamp(0.0, 1.0);
        if self.log {
            (self.min.ln() + u * (self.max.ln() - self.min.ln())).exp()
        } else {
            self.min + u * (self.max - self.min)
        }
        .clamp(self.min, self.max)
    }

    /// The unit coordinate of a value.
    pub fn unit(&self, x: f64) -> f64 {
        if self.log {
            (x.ln() - self.min.ln()) / (self.max.ln() - self.min.ln())
        } else {
            (x - self.min) / (self.max - self.min)
        }
    }

    fn to_toml(&self, x: f64) -> Value {
        if self.is_array {
            Value::Array(vec![Value::Float(x); self.len])
        } else {
            Value::Float(x)
        }
    }
}

/// A statistic over a metric's values in the draws.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub enum Statistic {
    Mean,
    Max,
    Percentile(f64),
}

impl Statistic {
    fn parse(s: &str) -> Result<Statistic> {
        Ok(match s {
            "mean" => Statistic::Mean,
            "max" => Statistic::Max,
            p if p.starts_with('p') => {
                let v: f64 = p[1..]
                    .parse()
                    .map_err(|_| err!("statistic {s:?}: expected \"mean\", \"max\" or \"pNN\""))?;
                ensure!(
                    (0.0..=100.0).contains(&v),
                    "statistic {s:?}: the percentile must be within 0..=100"
                );
                Statistic::Percentile(v)
            }
            _ => bail!("statistic {s:?}: expected \"mean\", \"max\" or \"pNN\" (p95, p50, ...)"),
        })
    }

    fn name(self) -> String {
        match self {
            Statistic::Mean => "mean".into(),
            Statistic::Max => "max".into(),
            Statistic::Percentile(p) => format!("p{p}"),
        }
    }

    /// Of ascending finite values; 0 with none (every run stopped: the failure penalty speaks).
    fn of(self, sorted: &[f64]) -> f64 {
        if sorted.is_empty() {
            return 0.0;
        }
        match self {
            Statistic::Mean => sorted.iter().sum::<f64>() / sorted.len() as f64,
            Statistic::Max => sorted[sorted.len() - 1],
            Statistic::Percentile(p) => percentile(sorted, p),
        }
    }
}

/// One term of the objective: `weight x statistic(metric)`, SI units.
#[derive(Clone, Debug, Serialize)]
pub struct ObjectiveTerm {
    pub metric: String,
    pub statistic: Statistic,
    pub weight: f64,
}

impl ObjectiveTerm {
    fn info(&self) -> &'static MetricInfo {
        metric(&self.metric).expect("validated")
    }

    fn describe(&self) -> String {
        format!(
            "{} x {}({})",
            self.weight,
            self.statistic.name(),
            self.metric
        )
    }
}

/// `[tune]`, validated.
#[derive(Clone, Debug, Serialize)]
pub struct TuneSettings {
    /// Index of the tuned controller.
    pub controller: usize,
    pub method: TuneMethod,
    pub iterations: u64,
    pub particles: usize,
    pub failure_penalty: f64,
    pub parameters: Vec<TuneParameter>,
    pub objective: Vec<ObjectiveTerm>,
}

impl TuneSettings {
    pub(crate) fn from_spec(t: &TuneSpec, study: &Study) -> Result<TuneSettings> {
        let labels = || {
            study
                .controllers
                .iter()
                .map(|c| format!("`{}`", c.label))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let controller = match &t.controller {
            Some(l) => study
                .controllers
                .iter()
                .position(|c| &c.label == l)
                .ok_or_else(|| {
                    err!(
                        "controller = {l:?} is not one of the study's ({})",
                        labels()
                    )
                })?,
            None if study.controllers.len() == 1 => 0,
            None => bail!(
                "the study has several controllers: say which to tune, controller = one of {}",
                labels()
            ),
        };
        let case = &study.controllers[controller];
        ensure!(
            !t.parameter.is_empty(),
            "no [[tune.parameter]]: nothing to tune"
        );
        let mut parameters: Vec<TuneParameter> = Vec::new();
        for (i, p) in t.parameter.iter().enumerate() {
            let what = format!("[[tune.parameter]] {} (`{}`)", i + 1, p.path);
            if parameters.iter().any(|q| q.path == p.path) {
                bail!("{what}: `{}` is listed twice", p.path);
            }
            if study.vary.iter().any(|v| v.path == p.path) {
                bail!(
                    "{what}: `{}` is drawn by [[vary]]; a tuned setting cannot also be drawn",
                    p.path
                );
            }
            if p.path == "controller" || p.path == "controller.kind" {
                bail!("{what}: the controller's kind is not a number to tune");
            }
            let base = check_path(&case.resolved, &p.path, &what)?;
            let nums = numbers(&base).ok_or_else(|| {
                err!(
                    "{what}: `{}` = {base} is not a number or an array of numbers",
                    p.path
                )
            })?;
            ensure!(
                p.min.is_finite() && p.max.is_finite() && p.min < p.max,
                "{what}: needs finite min < max, got min = {}, max = {}",
                p.min,
                p.max
            );
            ensure!(
                !p.log || p.min > 0.0,
                "{what}: log = true needs min > 0, got {}",
                p.min
            );
            let start = p.start.unwrap_or(nums[0]);
            ensure!(
                (p.min..=p.max).contains(&start),
                "{what}: the start {start}{} is outside [min, max] = [{}, {}]",
                if p.start.is_none() {
                    " (the scenario's value)"
                } else {
                    ""
                },
                p.min,
                p.max
            );
            let tp = TuneParameter {
                path: p.path.clone(),
                min: p.min,
                max: p.max,
                log: p.log,
                start,
                len: nums.len(),
                is_array: base.is_array(),
            };
            for x in [tp.min, tp.start, tp.max] {
                case.scenario
                    .with_overrides(&[(tp.path.clone(), tp.to_toml(x))])
                    .map_err(|e| {
                        err!("{what}: the value {x} does not make a valid scenario: {e}")
                    })?;
            }
            parameters.push(tp);
        }
        ensure!(
            !t.objective.is_empty(),
            "no [[tune.objective]]: nothing to minimise"
        );
        let objective = t
            .objective
            .iter()
            .enumerate()
            .map(|(i, o)| {
                let what = format!("[[tune.objective]] {}", i + 1);
                metric(&o.metric).with_context(|| what.clone())?;
                ensure!(
                    o.weight.is_finite() && o.weight > 0.0,
                    "{what}: weight = {} must be positive",
                    o.weight
                );
                Ok(ObjectiveTerm {
                    metric: o.metric.clone(),
                    statistic: Statistic::parse(&o.statistic).with_context(|| what.clone())?,
                    weight: o.weight,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let iterations = t.iterations.unwrap_or(40);
        ensure!(iterations >= 1, "iterations = 0: nothing would be tried");
        let particles = t.particles.unwrap_or(10);
        ensure!(
            particles >= 2,
            "particles = {particles}: a swarm needs at least 2"
        );
        let failure_penalty = t.failure_penalty.unwrap_or(1e3);
        ensure!(
            failure_penalty.is_finite() && failure_penalty >= 0.0,
            "failure_penalty = {failure_penalty} must be finite and not negative"
        );
        Ok(TuneSettings {
            controller,
            method: t.method,
            iterations,
            particles,
            failure_penalty,
            parameters,
            objective,
        })
    }

    /// The objective as a formula.
    pub fn describe(&self) -> String {
        let mut terms: Vec<String> = self.objective.iter().map(ObjectiveTerm::describe).collect();
        if self.failure_penalty > 0.0 {
            terms.push(format!("{} x stopped fraction", self.failure_penalty));
        }
        terms.join(" + ")
    }
}

/// One evaluation of the objective.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Evaluation {
    /// 1-based.
    pub index: usize,
    /// The settings, in the order of the parameters.
    pub values: Vec<f64>,
    pub objective: f64,
    /// Each term's statistic (before its weight), SI units.
    pub terms: Vec<f64>,
    pub runs: usize,
    pub stopped: usize,
}

/// The result of a tuning.
#[derive(Clone, Debug, Serialize)]
pub struct TuneResult {
    pub study: String,
    pub controller: String,
    pub method: TuneMethod,
    pub objective: String,
    pub iterations: u64,
    pub termination: String,
    pub parameters: Vec<TuneParameter>,
    pub evaluations: Vec<Evaluation>,
    /// Position in `evaluations` of the best (0-based; not written out).
    #[serde(skip)]
    pub best: usize,
    /// The `index` (1-based, as printed) of the best evaluation.
    pub best_evaluation: usize,
    /// Units of the tuned controller's `K_P` and `K_D`.
    pub gain_units: [String; 2],
}

fn metric_value(info: &MetricInfo, m: &Metrics) -> Option<f64> {
    if info.key == "settling_time" && m.settling_time.is_none() {
        return Some(m.simulated_time);
    }
    (info.get)(m)
}

/// The objective at the given settings over the study's draws (in the current pool).
pub fn evaluate(
    study: &Study,
    t: &TuneSettings,
    values: &[f64],
) -> Result<(f64, Vec<f64>, usize, usize)> {
    let case = &study.controllers[t.controller];
    let runs: Vec<Metrics> = (0..study.draw_count())
        .into_par_iter()
        .map(|d| -> Result<Metrics> {
            let mut overrides: Vec<(String, Value)> = t
                .parameters
                .iter()
                .zip(values)
                .map(|(p, &x)| (p.path.clone(), p.to_toml(x)))
                .collect();
            overrides.extend(draw_overrides(study, d, t.controller)?.overrides);
            let s = case
                .scenario
                .with_overrides(&overrides)
                .map_err(|e| err!("draw {d}: {e}"))?;
            let out = s.run(&mut |_| {}).map_err(|e| err!("draw {d}: {e}"))?;
            Ok(out.metrics)
        })
        .collect::<Result<_>>()?;
    let stopped = runs.iter().filter(|m| !m.completed).count();
    let mut objective = t.failure_penalty * stopped as f64 / runs.len() as f64;
    let mut terms = Vec::with_capacity(t.objective.len());
    for term in &t.objective {
        let mut v: Vec<f64> = runs
            .iter()
            .filter(|m| m.completed)
            .filter_map(|m| metric_value(term.info(), m))
            .filter(|x| x.is_finite())
            .collect();
        v.sort_by(f64::total_cmp);
        let s = term.statistic.of(&v);
        terms.push(s);
        objective += term.weight * s;
    }
    Ok((objective, terms, runs.len(), stopped))
}

/// The cost function argmin sees, in unit coordinates.
struct Objective<'a> {
    study: &'a Study,
    settings: &'a TuneSettings,
    log: &'a Mutex<Vec<Evaluation>>,
    /// The first error: argmin's Nelder-Mead cannot take one during its
    /// first simplex, so the error is kept here and the search stopped.
    error: &'a Mutex<Option<crate::Error>>,
    on_eval: Option<&'a (dyn Fn(&Evaluation) + Sync)>,
}

impl CostFunction for Objective<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, u: &Vec<f64>) -> Result<f64, argmin::core::Error> {
        if self
            .error
            .lock()
            .expect("no panic holds the lock")
            .is_some()
        {
            return Err(argmin::core::Error::msg("stopped after an error"));
        }
        let values: Vec<f64> = self
            .settings
            .parameters
            .iter()
            .zip(u)
            .map(|(p, &x)| p.at(x))
            .collect();
        let outside: f64 = u.iter().map(|&x| (x - x.clamp(0.0, 1.0)).abs()).sum();
        match evaluate(self.study, self.settings, &values) {
            Ok((objective, terms, runs, stopped)) => {
                let mut log = self.log.lock().expect("no panic holds the lock");
                let e = Evaluation {
                    index: log.len() + 1,
                    values,
                    objective,
                    terms,
                    runs,
                    stopped,
                };
                if let Some(f) = self.on_eval {
                    f(&e);
                }
                log.push(e);
                Ok(objective * (1.0 + outside))
            }
            Err(e) => {
                *self.error.lock().expect("no panic holds the lock") = Some(e);
                Ok(f64::INFINITY)
            }
        }
    }
}

/// Tunes the study's `[tune]` settings; `iterations` overrides its count;
/// `on_eval` is called after each evaluation.
pub fn tune(
    study: &Study,
    iterations: Option<u64>,
    threads: Option<usize>,
    on_eval: Option<&(dyn Fn(&Evaluation) + Sync)>,
) -> Result<TuneResult> {
    let mut t = study.tune.clone().ok_or_else(|| {
        err!("the study has no [tune] section: say what to tune and what to minimise")
    })?;
    if let Some(n) = iterations {
        ensure!(n >= 1, "--iterations 0: nothing would be tried");
        t.iterations = n;
    }
    let log = Mutex::new(Vec::new());
    let error = Mutex::new(None);
    let problem = || Objective {
        study,
        settings: &t,
        log: &log,
        error: &error,
        on_eval,
    };
    let n = t.parameters.len();
    let termination = in_pool(threads, || -> Result<String> {
        let run = match t.method {
            TuneMethod::NelderMead => {
                let u0: Vec<f64> = t.parameters.iter().map(|p| p.unit(p.start)).collect();
                let mut simplex = vec![u0.clone()];
                for i in 0..n {
                    let mut v = u0.clone();
                    v[i] += if v[i] + 0.25 <= 1.0 { 0.25 } else { -0.25 };
                    simplex.push(v);
                }
                let solver = NelderMead::new(simplex).with_sd_tolerance(1e-12)?;
                Executor::new(problem(), solver)
                    .configure(|s| s.max_iters(t.iterations))
                    .run()
                    .map(|r| r.state().get_termination_status().to_string())
            }
            TuneMethod::ParticleSwarm => {
                let solver = ParticleSwarm::new((vec![0.0; n], vec![1.0; n]), t.particles)
                    .with_rng_generator(ChaCha8Rng::seed_from_u64(study.seed));
                Executor::new(problem(), solver)
                    .configure(|s| s.max_iters(t.iterations))
                    .run()
                    .map(|r| r.state().get_termination_status().to_string())
            }
        };
        if let Some(e) = error.lock().expect("no panic holds the lock").take() {
            return Err(e.context("evaluating the objective"));
        }
        run.map_err(|e| err!("the optimiser failed: {e}"))
    })??;
    let evaluations = log.into_inner().expect("no panic holds the lock");
    ensure!(!evaluations.is_empty(), "the optimiser evaluated nothing");
    let best = evaluations
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.objective.total_cmp(&b.1.objective))
        .map(|(i, _)| i)
        .expect("not empty");
    Ok(TuneResult {
        study: study.name.clone(),
        controller: study.controllers[t.controller].label.clone(),
        method: t.method,
        objective: t.describe(),
        iterations: t.iterations,
        termination,
        parameters: t.parameters.clone(),
        best_evaluation: evaluations[best].index,
        evaluations,
        best,
        gain_units: [
            study.controllers[t.controller].gain_units.0.clone(),
            study.controllers[t.controller].gain_units.1.clone(),
        ],
    })
}

impl TuneResult {
    /// The best settings as a scenario snippet: the tuned controller's whole
    /// `[controller]` table with the tuned values, and any other tuned key.
    pub fn snippet(&self, study: &Study) -> Result<String> {
        let case = study
            .controllers
            .iter()
            .find(|c| c.label == self.controller)
            .expect("the tuned controller is the study's");
        let mut t = Table::new();
        t.insert("controller".into(), Value::Table(case.table.clone()));
        let best = &self.evaluations[self.best];
        for (p, &x) in self.parameters.iter().zip(&best.values) {
            set_path(&mut t, &p.path, p.to_toml(x)).map_err(|e| err!("{e}"))?;
        }
        let body = toml::to_string(&t).context("writing the snippet")?;
        Ok(format!(
            "# spw tune {}: controller `{}`, best of {} evaluations, objective {} = {}\n{body}",
            self.study,
            self.controller,
            self.evaluations.len(),
            self.objective,
            best.objective
        ))
    }

    /// Writes the output folder of `spw tune` at `target` (replaced whole,
    /// only if spw wrote it): `best.toml` (the [`Self::snippet`]),
    /// `history.csv`, `tune.json` (this result), `study.toml` (the study
    /// file as given) and, with `figures`, the history figure. Returns the
    /// folder written.
    pub fn write(
        &self,
        study: &Study,
        target: &std::path::Path,
        figures: bool,
    ) -> Result<std::path::PathBuf> {
        let dir = crate::report::output::StagedDir::new(target)?;
        dir.write("best.toml", self.snippet(study)?.as_bytes())?;
        dir.write("history.csv", self.history_csv().as_bytes())?;
        let json = serde_json::to_string_pretty(self).context("writing tune.json")? + "\n";
        dir.write("tune.json", json.as_bytes())?;
        dir.write("study.toml", study.source.as_bytes())?;
        if figures {
            crate::report::plot::save_figure(&self.history_figure(), &dir.path(""), "history")?;
        }
        dir.commit()
    }

    /// The best-so-far objective after each evaluation.
    pub fn best_so_far(&self) -> Vec<f64> {
        let mut best = f64::INFINITY;
        self.evaluations
            .iter()
            .map(|e| {
                best = best.min(e.objective);
                best
            })
            .collect()
    }

    /// `history.csv`: every evaluation.
    pub fn history_csv(&self) -> String {
        use super::record::num;
        let mut h = vec!["evaluation".to_string()];
        h.extend(self.parameters.iter().map(|p| p.path.clone()));
        h.extend(["objective", "best_objective", "runs", "stopped"].map(String::from));
        let mut out = super::record::csv_line(&h);
        for (e, b) in self.evaluations.iter().zip(self.best_so_far()) {
            let mut f = vec![e.index.to_string()];
            f.extend(e.values.iter().map(|&v| num(v)));
            f.extend([
                num(e.objective),
                num(b),
                e.runs.to_string(),
                e.stopped.to_string(),
            ]);
            out.push_str(&super::record::csv_line(&f));
        }
        out
    }

    /// The history figure: the objective of each evaluation and the best so
    /// far (on a log10 axis when they span more than two decades), and the
    /// settings tried.
    pub fn history_figure(&self) -> Figure {
        let x: Vec<f64> = self.evaluations.iter().map(|e| e.index as f64).collect();
        let y: Vec<f64> = self.evaluations.iter().map(|e| e.objective).collect();
        let best = self.best_so_far();
        let (lo, hi) = y
            .iter()
            .filter(|v| v.is_finite())
            .fold((f64::INFINITY, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)));
        let log = lo > 0.0 && hi / lo > 100.0;
        let scale = |v: &[f64]| -> Vec<f64> {
            if log {
                v.iter().map(|x| x.log10()).collect()
            } else {
                v.to_vec()
            }
        };
        let y_label = if log {
            "log10 of objective"
        } else {
            "objective"
        };
        let mut panels = vec![
            Panel::new(
                format!("objective = {}", self.objective),
                "evaluation",
                y_label,
            )
            .with(Series::new("each evaluation", x.clone(), scale(&y)))
            .with(Series::dashed("best so far", x.clone(), scale(&best))),
        ];
        let gu = (self.gain_units[0].as_str(), self.gain_units[1].as_str());
        for (i, p) in self.parameters.iter().enumerate() {
            let v: Vec<f64> = self.evaluations.iter().map(|e| e.values[i]).collect();
            let label = match super::paths::units(&p.path, gu) {
                Some(u) => format!("{} ({u})", p.path),
                None => p.path.clone(),
            };
            let (v, label) = if p.log {
                (
                    v.iter().map(|x| x.log10()).collect(),
                    format!("log10 of {label}"),
                )
            } else {
                (v, label)
            };
            panels.push(
                Panel::new(format!("{} tried", p.path), "evaluation", label).with(Series::new(
                    p.path.clone(),
                    x.clone(),
                    v,
                )),
            );
        }
        let method = match self.method {
            TuneMethod::NelderMead => "Nelder-Mead",
            TuneMethod::ParticleSwarm => "particle swarm",
        };
        Figure::new(
            format!(
                "spw tune {}: controller {}, {method}",
                self.study, self.controller
            ),
            panels,
        )
    }
}

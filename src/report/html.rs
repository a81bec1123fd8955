//! `report.html`: one self-contained page per run, comparison, study or
//! workspace, with a 3D view of the wrist and interactive plots.
//!
//! The page embeds everything it needs: plotly.js (MIT, vendored minified in
//! `assets/js/`, one library for both the 3D mechanism and the 2D plots), its
//! own small script (`assets/js/spw-report.js`) and the data, as JSON. No
//! request leaves the file. What the page shows is spw's own numbers: every
//! point of the drawn mechanism (spherical joints, platform joints, centre,
//! frame) is computed here, by [`forward_kinematics`] of the logged joint
//! angles; the page only looks them up. The hooks a browser test reads
//! (`data-time`, `data-platform-position`, `data-run`) carry the numbers as
//! Rust prints them in `timeseries.csv`, untouched by JavaScript arithmetic
//! (the contract is docs/report.md).
//!
//! Size: what is drawn is decimated, never what is written to CSV. The
//! mechanism gets at most [`MAX_FRAMES`] samples over all runs (every logged
//! sample of the paper's 5,001-step run), each time trace at most
//! [`MAX_TRACE_POINTS`] points; numbers for drawing travel as little-endian
//! `f32` in base64 (6 nm at 0.1 m: far below a pixel).

use std::fmt::Write as _;
use std::path::Path;

use crate::error::{Context, IoContext as _, Result, ensure};
use nalgebra::Vector3;
use serde_json::{Value, json};

use super::fuzzy::{FuzzyTuning, MAX_RULE_FRAMES, fuzzy_json};
use super::output::atomic_write;
use super::run::summary_json;
use crate::control::PdGains;
use crate::dynamics::regressor::ParameterVector;
use crate::kinematics::workspace::WorkspaceSample;
use crate::kinematics::{forward_kinematics, spherical_joints};
use crate::mechanism::Mechanism;
use crate::scenario::{RunOutput, Scenario};
use crate::sim::LogRow;
use crate::trajectory::{PaperTrajectory, TaskTrajectory};

/// plotly.js's gl3d bundle, minified, as published on npm
/// (`plotly.js-gl3d-dist-min`): `scatter`, `scatter3d`, `mesh3d`, `surface`
/// and the other 3D traces, what the pages of runs and of the workspace draw.
/// A third of the full bundle's 4.9 MB: the browser parses it three times
/// faster, which is most of the page's start-up time (docs/report.md).
const PLOTLY_GL3D_JS: &str = include_str!("../../assets/js/plotly-gl3d-3.7.0.min.js");
/// plotly.js's cartesian bundle (`plotly.js-cartesian-dist-min`): `box`,
/// `heatmap`, `scatter` and the other 2D traces, what a sweep's page draws.
const PLOTLY_CARTESIAN_JS: &str = include_str!("../../assets/js/plotly-cartesian-3.7.0.min.js");
/// The page's own script: builds the views from the embedded data.
const PAGE_JS: &str = include_str!("../../assets/js/spw-report.js");

/// Most mechanism frames embedded over all runs of a page.
pub const MAX_FRAMES: usize = 8000;
/// Most points of one drawn time trace.
pub const MAX_TRACE_POINTS: usize = 2000;
/// Numbers per mechanism frame: `S_1..S_3`, `D_1..D_3`, `p`, `R_D` by columns.
const FRAME_LEN: usize = 30;

/// One run to show.
pub struct RunView<'a> {
    /// The run's folder name (`data-run`), e.g. `ct_pd`.
    pub name: &'a str,
    /// What a reader calls it, e.g. "computed-torque PD, lumped estimate".
    pub label: &'a str,
    /// The plant's geometry (the mechanism drawn).
    pub mechanism: &'a Mechanism,
    pub rows: &'a [LogRow],
    /// The run's `summary.json` (metrics, status, failure).
    pub summary: &'a Value,
    /// Units of `K_P` and `K_D`.
    pub gain_units: (&'a str, &'a str),
    /// The fuzzy self-tuning system and scalings, for the rule viewer and
    /// the control surfaces; `None` for another controller.
    pub fuzzy: Option<&'a FuzzyTuning>,
}

/// Little-endian `f32` values in base64 (what the page decodes into a
/// `Float32Array`).
pub(crate) fn b64_f32(values: impl IntoIterator<Item = f64>) -> String {
    let mut bytes = Vec::new();
    for v in values {
        bytes.extend_from_slice(&(v as f32).to_le_bytes());
    }
    base64(&bytes)
}

/// Little-endian `f64` values in base64 (a `Float64Array`): numbers the page
/// shows exactly, as the hooks a test compares.
pub(crate) fn b64_f64(values: impl IntoIterator<Item = f64>) -> String {
    let mut bytes = Vec::new();
    for v in values {
        bytes.extend_from_slice(&v.to_le_bytes());
    }
    base64(&bytes)
}

/// Standard base64 with padding (RFC 4648).
pub(crate) fn base64(bytes: &[u8]) -> String {
    const ABC: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            chunk.get(1).copied().unwrap_or(0),
            chunk.get(2).copied().unwrap_or(0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(ABC[((n >> (18 - 6 * k)) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// Indices `0, s, 2s, ..` and always the last one: at most `max` of `n`.
pub fn decimate(n: usize, max: usize) -> Vec<usize> {
    if n == 0 {
        return Vec::new();
    }
    let max = max.max(2);
    let stride = n.div_ceil(max - 1).max(1);
    let mut idx: Vec<usize> = (0..n).step_by(stride).collect();
    if *idx.last().expect("n > 0") != n - 1 {
        idx.push(n - 1);
    }
    idx
}

/// The mechanism's fixed points for the page: base joints and sizes.
fn mechanism_json(mech: &Mechanism) -> Value {
    let b: Vec<[f64; 3]> = mech
        .legs()
        .iter()
        .map(|l| [l.base_joint.x, l.base_joint.y, l.base_joint.z])
        .collect();
    json!({ "base_joints": b, "radius": mech.radius(), "link": mech.link_length() })
}

/// The drawn points at joint angles `q`: `S_i`, `D_i = p + R_D B_i`, `p`,
/// the columns of `R_D`. `None` where forward kinematics fails (a stopped
/// run's last, degenerate sample).
fn frame(mech: &Mechanism, q: &Vector3<f64>) -> Option<([f64; FRAME_LEN], Vector3<f64>)> {
    let pose = forward_kinematics(mech, q).ok()?;
    let s = spherical_joints(mech, q);
    let mut f = [0.0; FRAME_LEN];
    for i in 0..3 {
        let d = pose.position + pose.rotation * mech.legs()[i].base_joint;
        f[3 * i..3 * i + 3].copy_from_slice(s[i].as_slice());
        f[9 + 3 * i..12 + 3 * i].copy_from_slice(d.as_slice());
        f[21 + 3 * i..24 + 3 * i].copy_from_slice(pose.rotation.column(i).as_slice());
    }
    f[18..21].copy_from_slice(pose.position.as_slice());
    Some((f, pose.position))
}

/// A trace of a 2D plot: name, which run, values (already decimated), style.
struct Trace {
    name: String,
    run: usize,
    y: Vec<f64>,
    dash: &'static str,
    /// Legend group: traces of one run toggle together in a comparison.
    group: String,
}

struct PlotSpec {
    id: String,
    title: String,
    y_title: String,
    /// Errors: drawn on a log axis by default, with a linear/log switch.
    log: bool,
    traces: Vec<Trace>,
}

impl PlotSpec {
    fn new(id: &str, title: &str, y_title: &str, log: bool) -> Self {
        PlotSpec {
            id: id.into(),
            title: title.into(),
            y_title: y_title.into(),
            log,
            traces: Vec::new(),
        }
    }

    fn json(&self) -> Value {
        json!({
            "id": self.id,
            "title": self.title,
            "y_title": self.y_title,
            "log": self.log,
            "traces": self.traces.iter().map(|t| json!({
                "name": t.name, "run": t.run, "y": b64_f32(t.y.iter().copied()),
                "dash": t.dash, "group": t.group,
            })).collect::<Vec<_>>(),
        })
    }
}

const DASHES: [&str; 4] = ["solid", "dash", "dot", "dashdot"];
const AXES: [&str; 3] = ["x", "y", "z"];

/// The page of one run or of several runs of one scenario (a comparison).
pub fn runs_page(title: &str, runs: &[RunView]) -> Result<String> {
    ensure!(!runs.is_empty(), "a report needs at least one run");
    for r in runs {
        ensure!(!r.rows.is_empty(), "run `{}` logged no sample", r.name);
    }
    let several = runs.len() > 1;
    let total: usize = runs.iter().map(|r| r.rows.len()).sum();
    // One stride for every run, so the runs' shown samples share their times.
    let longest = runs.iter().map(|r| r.rows.len()).max().unwrap_or(0);
    let per_run = (MAX_FRAMES * longest / total.max(1)).max(2);
    let fuzzy_runs = runs.iter().filter(|r| r.fuzzy.is_some()).count();
    let mut run_json = Vec::new();
    let mut plots = vec![
        PlotSpec::new(
            "task_error",
            "task error |p_ref − p|",
            "task error [mm]",
            true,
        ),
        PlotSpec::new(
            "joint_error",
            if several {
                "joint error |q_ref − q|"
            } else {
                "joint error |q_ref,i − q_i|"
            },
            "joint error [deg]",
            true,
        ),
    ];
    let mut tracking: Vec<PlotSpec> = (0..3)
        .map(|k| {
            PlotSpec::new(
                &format!("tracking_{}", AXES[k]),
                &format!("platform centre {}: desired and actual", AXES[k]),
                &format!("{} [mm]", AXES[k]),
                false,
            )
        })
        .collect();
    let mut torque = PlotSpec::new("torque", "joint torque τ", "torque [N m]", false);
    let mut kp = PlotSpec::new("gain_kp", "gain K_P per joint", "K_P", false);
    let mut kd = PlotSpec::new("gain_kd", "gain K_D per joint", "K_D", false);
    let mut energy = PlotSpec::new(
        "energy",
        "control energy ∫ |τ|² dt",
        "energy [N² m² s]",
        false,
    );
    for (ri, r) in runs.iter().enumerate() {
        let shown = decimate(r.rows.len(), per_run);
        let mut frames = Vec::with_capacity(shown.len() * FRAME_LEN);
        let mut t_text = String::new();
        let mut p_text = String::new();
        for (k, &i) in shown.iter().enumerate() {
            let row = &r.rows[i];
            let sep = if k == 0 { "" } else { ";" };
            let _ = write!(t_text, "{sep}{}", row.t);
            match frame(r.mechanism, &row.q) {
                Some((f, p)) => {
                    frames.extend_from_slice(&f);
                    let _ = write!(p_text, "{sep}{} {} {}", p.x, p.y, p.z);
                }
                None => {
                    frames.extend_from_slice(&[f64::NAN; FRAME_LEN]);
                    let _ = write!(p_text, "{sep}NaN NaN NaN");
                }
            }
        }
        let traced = decimate(r.rows.len(), MAX_TRACE_POINTS);
        let col = |f: &dyn Fn(&LogRow) -> f64| -> Vec<f64> {
            traced.iter().map(|&i| f(&r.rows[i])).collect()
        };
        let group = if several {
            r.name.to_string()
        } else {
            String::new()
        };
        let prefix = |s: &str| {
            if several {
                format!("{}: {s}", r.label)
            } else {
                s.to_string()
            }
        };
        plots[0].traces.push(Trace {
            name: if several {
                r.label.into()
            } else {
                "|p_ref − p|".into()
            },
            run: ri,
            y: col(&|row| row.task_error * 1e3),
            dash: DASHES[ri % 4],
            group: group.clone(),
        });
        if several {
            plots[1].traces.push(Trace {
                name: r.label.into(),
                run: ri,
                y: col(&|row| (row.q_ref - row.q).norm().to_degrees()),
                dash: DASHES[ri % 4],
                group: group.clone(),
            });
        } else {
            for (j, &dash) in DASHES.iter().take(3).enumerate() {
                plots[1].traces.push(Trace {
                    name: format!("joint {}", j + 1),
                    run: ri,
                    y: col(&|row| (row.q_ref[j] - row.q[j]).abs().to_degrees()),
                    dash,
                    group: group.clone(),
                });
            }
        }
        for (k, plot) in tracking.iter_mut().enumerate() {
            if ri == 0 {
                plot.traces.push(Trace {
                    name: format!("{} desired", AXES[k]),
                    run: ri,
                    y: col(&|row| row.p_ref[k] * 1e3),
                    dash: "dash",
                    group: "desired".into(),
                });
            }
            plot.traces.push(Trace {
                name: prefix(&format!("{} actual", AXES[k])),
                run: ri,
                y: col(&|row| row.p[k] * 1e3),
                dash: if several { DASHES[ri % 4] } else { "solid" },
                group: group.clone(),
            });
        }
        for j in 0..3 {
            torque.traces.push(Trace {
                name: prefix(&format!("τ_{}", j + 1)),
                run: ri,
                y: col(&|row| row.tau[j]),
                dash: DASHES[if several { ri % 4 } else { j }],
                group: group.clone(),
            });
        }
        // Gains: only for a controller whose gains change.
        if crate::report::figures::gains_change(r.rows) {
            for (j, &dash) in DASHES.iter().take(3).enumerate() {
                kp.traces.push(Trace {
                    name: prefix(&format!("K_P joint {} [{}]", j + 1, r.gain_units.0)),
                    run: ri,
                    y: col(&|row| row.gains.map_or(f64::NAN, |g| g.kp[j])),
                    dash,
                    group: group.clone(),
                });
                kd.traces.push(Trace {
                    name: prefix(&format!("K_D joint {} [{}]", j + 1, r.gain_units.1)),
                    run: ri,
                    y: col(&|row| row.gains.map_or(f64::NAN, |g| g.kd[j])),
                    dash,
                    group: group.clone(),
                });
            }
        }
        // Cumulative ∫ |τ|² dt with the torque held over each step (zero-order hold).
        let mut acc = 0.0;
        let mut cumulative = Vec::with_capacity(r.rows.len());
        for (i, row) in r.rows.iter().enumerate() {
            cumulative.push(acc);
            if let Some(next) = r.rows.get(i + 1) {
                acc += row.tau.norm_squared() * (next.t - row.t);
            }
        }
        energy.traces.push(Trace {
            name: if several {
                r.label.into()
            } else {
                "∫ |τ|² dt".into()
            },
            run: ri,
            y: traced.iter().map(|&i| cumulative[i]).collect(),
            dash: DASHES[ri % 4],
            group: group.clone(),
        });
        let stopped = r.summary.get("failure").filter(|f| !f.is_null()).cloned();
        let fuzzy = match r.fuzzy {
            Some(tuning) => fuzzy_json(tuning, r.rows, (MAX_RULE_FRAMES / fuzzy_runs).max(2))
                .with_context(|| format!("the rule viewer of run `{}`", r.name))?,
            None => Value::Null,
        };
        run_json.push(json!({
            "fuzzy": fuzzy,
            "name": r.name,
            "label": r.label,
            "summary": r.summary,
            "stopped": stopped,
            "mechanism": mechanism_json(r.mechanism),
            "t_text": t_text,
            "p_text": p_text,
            "frames": b64_f32(frames),
            "trace_t": b64_f32(traced.iter().map(|&i| r.rows[i].t)),
            "ref_path": b64_f32(shown.iter().flat_map(|&i| {
                let p = r.rows[i].p_ref; [p.x, p.y, p.z]
            })),
        }));
    }
    plots.extend(tracking);
    plots.push(torque);
    if !kp.traces.is_empty() {
        plots.push(kp);
        plots.push(kd);
    }
    plots.push(energy);
    let data = json!({
        "kind": "runs",
        "title": title,
        "runs": run_json,
        "plots": plots.iter().map(PlotSpec::json).collect::<Vec<_>>(),
    });
    Ok(page(title, &data))
}

/// The HTML around the data (`kind` = runs, sweep or workspace): styles,
/// plotly.js (the cartesian bundle for a sweep, the gl3d bundle otherwise),
/// the page script.
pub fn page(title: &str, data: &Value) -> String {
    let plotly = if data.get("kind").and_then(Value::as_str) == Some("sweep") {
        PLOTLY_CARTESIAN_JS
    } else {
        PLOTLY_GL3D_JS
    };
    // `</` cannot end a script element from inside a JSON string when escaped
    // (copied only when there is one: the data is megabytes of base64).
    let mut data = data.to_string();
    if data.contains("</") {
        data = data.replace("</", "<\\/");
    }
    let mut html = String::with_capacity(plotly.len() + data.len() + 16_384);
    html.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    let _ = writeln!(html, "<title>{}</title>", escape(title));
    html.push_str("<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n");
    html.push_str(STYLE);
    html.push_str("<script>\n");
    html.push_str(plotly);
    html.push_str("\n</script>\n</head>\n<body>\n");
    let _ = writeln!(html, "<header><h1>{}</h1></header>", escape(title));
    html.push_str("<main id=\"app\"></main>\n");
    html.push_str("<script type=\"application/json\" id=\"spw-data\">");
    html.push_str(&data);
    html.push_str("</script>\n<script>\n");
    html.push_str(PAGE_JS);
    html.push_str("\n</script>\n</body>\n</html>\n");
    html
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

const STYLE: &str = "<style>
body { font-family: 'DejaVu Sans', Verdana, sans-serif; margin: 0; color: #141414; background: #fafafa; }
header { padding: 8px 16px; background: #1f3550; color: white; }
header h1 { font-size: 20px; margin: 4px 0; }
main { padding: 8px 16px; }
.row { display: flex; flex-wrap: wrap; gap: 12px; }
.view3d { width: 640px; height: 560px; background: white; border: 1px solid #ccc; }
.waiting { color: #777; padding: 16px; margin: 0; }
.panel { background: white; border: 1px solid #ccc; padding: 8px; margin-bottom: 12px; }
.controls { display: flex; align-items: center; gap: 10px; flex-wrap: wrap; margin: 6px 0; }
.controls input[type=range] { width: 420px; }
.state { font-family: 'DejaVu Sans Mono', monospace; font-size: 13px; }
.plot { width: 100%; height: 300px; }
.plots { display: grid; grid-template-columns: repeat(auto-fill, minmax(620px, 1fr)); gap: 8px; }
table { border-collapse: collapse; font-size: 13px; }
td, th { border: 1px solid #ccc; padding: 3px 6px; text-align: right; }
th:first-child, td:first-child { text-align: left; }
.stopped { color: #b00020; font-weight: bold; }
</style>
";

/// Writes `path` (a temporary file, then renamed).
pub fn write_page(path: &Path, html: &str) -> Result<()> {
    atomic_write(path, html.as_bytes()).with_context(|| format!("writing {}", path.display()))
}

/// Rebuilds `dir/report.html` from the files of a run (`scenario.toml`,
/// `timeseries.csv`, `summary.json`) or of a comparison (`compare.csv` and
/// one such folder per controller), as `spw report DIR` does; returns the
/// page's path.
pub fn rebuild(dir: &Path) -> Result<std::path::PathBuf> {
    let page = if dir.join("compare.csv").is_file() {
        let path = dir.join("compare.csv");
        let mut reader =
            csv::Reader::from_path(&path).with_context(|| format!("reading {}", path.display()))?;
        let mut names = Vec::new();
        for record in reader.records() {
            let record = record.with_context(|| format!("reading {}", path.display()))?;
            ensure!(
                record.len() >= 2,
                "{}: a row without controller and label",
                path.display()
            );
            names.push((record[0].to_string(), record[1].to_string()));
        }
        let loaded: Vec<LoadedRun> = names
            .iter()
            .map(|(name, _)| LoadedRun::read(&dir.join(name)))
            .collect::<Result<_>>()?;
        let views: Vec<_> = loaded
            .iter()
            .zip(&names)
            .map(|(run, (name, label))| run.view(name, label))
            .collect();
        let scenario = loaded.first().map_or("", |r| r.scenario.name.as_str());
        runs_page(&format!("spw compare: {scenario}"), &views)?
    } else if dir.join("timeseries.csv").is_file() {
        let run = LoadedRun::read(dir)?;
        let controller = run.controller();
        runs_page(
            &format!("spw simulate: {}, {controller}", run.scenario.name),
            &[run.view(".", &controller)],
        )?
    } else {
        return Err(crate::Error::InvalidInput(format!(
            "{} holds neither a run (timeseries.csv) nor a comparison (compare.csv)",
            dir.display()
        )));
    };
    let path = dir.join("report.html");
    write_page(&path, &page)?;
    Ok(path)
}

/// The page of one run of `scenario` (what `spw simulate` writes as `report.html`).
pub fn simulate_page(scenario: &Scenario, out: &RunOutput) -> Result<String> {
    let mech = scenario.plant_mechanism()?;
    let summary = summary_json(&scenario.name, &out.controller, &out.result, &out.metrics);
    let tuning = FuzzyTuning::of(scenario)?;
    let view = RunView {
        name: ".",
        label: &out.controller,
        mechanism: &mech,
        rows: &out.result.rows,
        summary: &summary,
        gain_units: out.gain_units,
        fuzzy: tuning.as_ref(),
    };
    runs_page(
        &format!("spw simulate: {}, {}", scenario.name, out.controller),
        &[view],
    )
}

/// The page of a comparison (`spw compare`): each run's folder name, label,
/// scenario and output; the runs ghosted in one 3D view, their plots overlaid.
pub fn compare_page(
    scenario_name: &str,
    runs: &[(&str, &str, &Scenario, &RunOutput)],
) -> Result<String> {
    let mechs: Vec<Mechanism> = runs
        .iter()
        .map(|(_, _, s, _)| s.plant_mechanism())
        .collect::<crate::Result<_>>()?;
    let summaries: Vec<Value> = runs
        .iter()
        .map(|(_, _, s, o)| summary_json(&s.name, &o.controller, &o.result, &o.metrics))
        .collect();
    let tunings: Vec<Option<FuzzyTuning>> = runs
        .iter()
        .map(|(_, _, s, _)| FuzzyTuning::of(s))
        .collect::<crate::Result<_>>()?;
    let views: Vec<RunView> = runs
        .iter()
        .enumerate()
        .map(|(i, (name, label, _, o))| RunView {
            name,
            label,
            mechanism: &mechs[i],
            rows: &o.result.rows,
            summary: &summaries[i],
            gain_units: o.gain_units,
            fuzzy: tunings[i].as_ref(),
        })
        .collect();
    runs_page(&format!("spw compare: {scenario_name}"), &views)
}

/// Most workspace points drawn (every other reachable point beyond).
pub const MAX_WORKSPACE_POINTS: usize = 40_000;

/// The page of `spw workspace`: the reachable grid points coloured by the
/// condition number of `J` (log scale) and the paper's path inside them.
pub fn workspace_page(
    mech: &Mechanism,
    samples: impl IntoIterator<Item = WorkspaceSample>,
    grid_points: usize,
) -> Result<String> {
    let reachable: Vec<WorkspaceSample> = samples
        .into_iter()
        .filter(|s| s.reachable && s.cond_j.is_finite())
        .collect();
    ensure!(!reachable.is_empty(), "no reachable grid point to draw");
    let shown = decimate(reachable.len(), MAX_WORKSPACE_POINTS);
    let traj = PaperTrajectory::default();
    let steps = 500;
    let path = (0..=steps).flat_map(|k| {
        let p = traj.task_point(traj.duration() * k as f64 / steps as f64).p;
        [p.x * 1e3, p.y * 1e3, p.z * 1e3]
    });
    let title = format!(
        "reachable workspace (knee out), {grid_points}^3 grid: {} of {} points, coloured by cond J",
        reachable.len(),
        grid_points.pow(3)
    );
    let data = json!({
        "kind": "workspace",
        "title": title,
        "mechanism": mechanism_json(mech),
        "note": format!(
            "{} points drawn; red: the paper's path (x = y = 50 sin t mm, z = 0.2 t^3 + t^2 + 80.19 mm, 0 <= t <= 5 s). \
             Drag to orbit, right-drag to pan, wheel to zoom, hover for cond J.",
            shown.len()
        ),
        "points": b64_f32(shown.iter().flat_map(|&i| {
            let p = reachable[i].point * 1e3;
            [p.x, p.y, p.z]
        })),
        "cond": b64_f32(shown.iter().map(|&i| reachable[i].cond_j)),
        "path": b64_f32(path),
    });
    Ok(page("spw workspace", &data))
}

/// A run as read back from its folder (`scenario.toml`, `timeseries.csv`,
/// `summary.json`), for `spw report DIR`.
pub struct LoadedRun {
    pub scenario: Scenario,
    pub mechanism: Mechanism,
    pub rows: Vec<LogRow>,
    pub summary: Value,
    pub gain_units: (&'static str, &'static str),
    pub fuzzy: Option<FuzzyTuning>,
}

impl LoadedRun {
    /// Reads the three files of the run in `dir`.
    pub fn read(dir: &Path) -> Result<LoadedRun> {
        let scenario = Scenario::from_file(&dir.join("scenario.toml"))?;
        let mechanism = scenario.plant_mechanism()?;
        let gain_units = scenario
            .setup()
            .with_context(|| format!("building the run of {}", dir.display()))?
            .controller
            .gain_units();
        let csv_path = dir.join("timeseries.csv");
        let text = std::fs::read_to_string(&csv_path).io("reading", &csv_path)?;
        let rows = parse_timeseries(&text).with_context(|| format!("in {}", csv_path.display()))?;
        let summary_path = dir.join("summary.json");
        let summary: Value = serde_json::from_str(
            &std::fs::read_to_string(&summary_path).io("reading", &summary_path)?,
        )
        .with_context(|| format!("parsing {}", summary_path.display()))?;
        let fuzzy = FuzzyTuning::of(&scenario)?;
        Ok(LoadedRun {
            fuzzy,
            scenario,
            mechanism,
            rows,
            summary,
            gain_units,
        })
    }

    /// The controller's name as `summary.json` gives it.
    pub fn controller(&self) -> String {
        self.summary
            .get("controller")
            .and_then(Value::as_str)
            .unwrap_or("controller")
            .to_string()
    }

    pub fn view<'a>(&'a self, name: &'a str, label: &'a str) -> RunView<'a> {
        RunView {
            name,
            label,
            mechanism: &self.mechanism,
            rows: &self.rows,
            summary: &self.summary,
            gain_units: self.gain_units,
            fuzzy: self.fuzzy.as_ref(),
        }
    }
}

/// Reads `timeseries.csv` (the columns of [`super::run::timeseries_header`], by name).
pub fn parse_timeseries(text: &str) -> Result<Vec<LogRow>> {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().context("empty file")?.split(',').collect();
    let col = |name: &str| -> Result<usize> {
        header
            .iter()
            .position(|h| *h == name)
            .with_context(|| format!("no column `{name}`"))
    };
    let t = col("t")?;
    let per_joint = |base: &str| -> Result<[usize; 3]> {
        Ok([
            col(&format!("{base}_1"))?,
            col(&format!("{base}_2"))?,
            col(&format!("{base}_3"))?,
        ])
    };
    let axes = |base: &str| -> Result<[usize; 3]> {
        Ok([
            col(&format!("{base}_x"))?,
            col(&format!("{base}_y"))?,
            col(&format!("{base}_z"))?,
        ])
    };
    let (q_ref, q, dq_ref, dq, tau, kp_col, kd_col) = (
        per_joint("q_ref")?,
        per_joint("q")?,
        per_joint("dq_ref")?,
        per_joint("dq")?,
        per_joint("tau")?,
        per_joint("kp")?,
        per_joint("kd")?,
    );
    let (q_meas, dq_meas) = (per_joint("q_meas")?, per_joint("dq_meas")?);
    let (p_ref, p) = (axes("p_ref")?, axes("p")?);
    let (task_error, saturated) = (col("task_error")?, col("saturated")?);
    // An adaptive controller's estimate, when the file has its columns.
    let theta_cols: Option<Vec<usize>> = super::run::estimate_columns()
        .map(|c| header.iter().position(|h| *h == c))
        .collect();
    let mut rows = Vec::new();
    for (n, line) in lines.enumerate() {
        if line.is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.split(',').collect();
        ensure!(
            fields.len() == header.len(),
            "line {}: {} fields, the header has {}",
            n + 2,
            fields.len(),
            header.len()
        );
        let num = |i: usize| -> Result<f64> {
            fields[i].parse::<f64>().with_context(|| {
                format!(
                    "line {}, column `{}`: `{}` is not a number",
                    n + 2,
                    header[i],
                    fields[i]
                )
            })
        };
        let v3 = |c: [usize; 3]| -> Result<Vector3<f64>> {
            Ok(Vector3::new(num(c[0])?, num(c[1])?, num(c[2])?))
        };
        // A controller without PD gains leaves their columns empty.
        let gains = if fields[kp_col[0]].is_empty() {
            None
        } else {
            Some(PdGains {
                kp: v3(kp_col)?,
                kd: v3(kd_col)?,
            })
        };
        let estimate = match &theta_cols {
            Some(cols) if !fields[cols[0]].is_empty() => {
                let mut theta = ParameterVector::zeros();
                for (j, &c) in cols.iter().enumerate() {
                    theta[j] = num(c)?;
                }
                Some(theta)
            }
            _ => None,
        };
        rows.push(LogRow {
            t: num(t)?,
            q_ref: v3(q_ref)?,
            q: v3(q)?,
            qd_ref: v3(dq_ref)?,
            qd: v3(dq)?,
            tau: v3(tau)?,
            gains,
            estimate,
            p_ref: v3(p_ref)?,
            p: v3(p)?,
            task_error: num(task_error)?,
            q_measured: v3(q_meas)?,
            qd_measured: v3(dq_meas)?,
            saturated: num(saturated)? != 0.0,
        });
    }
    ensure!(!rows.is_empty(), "no rows");
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_rfc_4648_vectors() {
        for (input, expected) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(input.as_bytes()), expected);
        }
    }

    #[test]
    fn decimation_keeps_both_ends_and_the_bound() {
        assert_eq!(decimate(5, 10), vec![0, 1, 2, 3, 4]);
        assert_eq!(decimate(0, 10), Vec::<usize>::new());
        for n in [1, 2, 3, 1000, 5001, 12345] {
            for max in [2, 3, 7, 2000, 8000] {
                let d = decimate(n, max);
                assert!(d.len() <= max.max(2).min(n), "n {n} max {max}: {}", d.len());
                assert_eq!(d[0], 0);
                assert_eq!(*d.last().unwrap(), n - 1);
                assert!(d.windows(2).all(|w| w[0] < w[1]));
            }
        }
    }
}

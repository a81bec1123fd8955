//! `spw ik`, `spw fk`, `spw workspace`, `spw trajectory`.

use std::fmt::Write as _;
use std::fs::File;
use std::io::{BufWriter, Write as _};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use nalgebra::Vector3;
use serde_json::json;
use spw::kinematics::workspace::{
    MAX_WORKSPACE_POINTS, WorkspaceGrid, WorkspaceSummary, sample_point,
};
use spw::kinematics::{
    KNEE_OUT, KneeMode, forward_kinematics, inverse_kinematics, singularity_measures,
};
use spw::trajectory::{PaperTrajectory, TaskTrajectory, task_to_joint};
use spw::{Mechanism, MechanismConfig};

use super::emit;

#[derive(Clone, Copy, ValueEnum)]
pub enum Mode {
    Out,
    In,
}

/// Options shared by the kinematic commands.
#[derive(Args)]
pub struct Common {
    /// SI units (m, rad) in and out instead of mm and degrees.
    #[arg(long)]
    si: bool,
    /// Print one JSON object (always SI) instead of text.
    #[arg(long)]
    json: bool,
    /// A scenario file whose [mechanism] table gives the geometry (default: the paper's).
    #[arg(long, value_name = "FILE")]
    mechanism: Option<PathBuf>,
}

impl Common {
    fn mechanism(&self) -> Result<Mechanism> {
        load_mechanism(self.mechanism.as_deref())
    }
}

/// The `[mechanism]` table of a TOML file, or the defaults.
pub fn load_mechanism(path: Option<&std::path::Path>) -> Result<Mechanism> {
    let Some(path) = path else {
        return Ok(Mechanism::default());
    };
    #[derive(serde::Deserialize)]
    struct OnlyMechanism {
        #[serde(default)]
        mechanism: MechanismConfig,
    }
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let parsed: toml::Table =
        toml::from_str(&text).with_context(|| format!("parsing {}", path.display()))?;
    let mech_only = toml::Table::from_iter(
        parsed
            .get("mechanism")
            .map(|v| ("mechanism".to_string(), v.clone())),
    );
    let m: OnlyMechanism = mech_only
        .try_into()
        .with_context(|| format!("{}: [mechanism]", path.display()))?;
    m.mechanism
        .build()
        .with_context(|| format!("{}: [mechanism]", path.display()))
}

#[derive(Args)]
pub struct IkArgs {
    /// Platform centre x (mm, or m with --si).
    #[arg(allow_negative_numbers = true)]
    x: f64,
    /// Platform centre y.
    #[arg(allow_negative_numbers = true)]
    y: f64,
    /// Platform centre z.
    #[arg(allow_negative_numbers = true)]
    z: f64,
    /// Working mode of every leg.
    #[arg(long, value_enum, default_value = "out")]
    mode: Mode,
    #[command(flatten)]
    common: Common,
}

pub fn ik(a: IkArgs) -> Result<()> {
    let mech = a.common.mechanism()?;
    let scale = if a.common.si { 1.0 } else { 1e-3 };
    let p = Vector3::new(a.x, a.y, a.z) * scale;
    let mode = match a.mode {
        Mode::Out => KneeMode::Out,
        Mode::In => KneeMode::In,
    };
    let q = inverse_kinematics(&mech, &p, [mode; 3])?;
    let s = singularity_measures(&mech, &q)?;
    if a.common.json {
        return emit(&format!(
            "{}\n",
            json!({"q": [q.x, q.y, q.z], "cond_j": s.cond_j, "det_a": s.det_a, "b": [s.b.x, s.b.y, s.b.z]})
        ));
    }
    let mut out = String::new();
    if a.common.si {
        writeln!(out, "p = [{:.9}, {:.9}, {:.9}] m", p.x, p.y, p.z)?;
        writeln!(out, "q = [{:.9}, {:.9}, {:.9}] rad", q.x, q.y, q.z)?;
    } else {
        writeln!(out, "p = [{:.4}, {:.4}, {:.4}] mm", a.x, a.y, a.z)?;
        let d = q.map(f64::to_degrees);
        writeln!(out, "q = [{:.6}, {:.6}, {:.6}] deg", d.x, d.y, d.z)?;
    }
    write_measures(&mut out, &s)?;
    emit(&out)
}

#[derive(Args)]
pub struct FkArgs {
    /// Joint angle alpha_1 (degrees, or rad with --si).
    #[arg(allow_negative_numbers = true)]
    a1: f64,
    /// Joint angle alpha_2.
    #[arg(allow_negative_numbers = true)]
    a2: f64,
    /// Joint angle alpha_3.
    #[arg(allow_negative_numbers = true)]
    a3: f64,
    #[command(flatten)]
    common: Common,
}

pub fn fk(a: FkArgs) -> Result<()> {
    let mech = a.common.mechanism()?;
    let q = Vector3::new(a.a1, a.a2, a.a3);
    let q = if a.common.si {
        q
    } else {
        q.map(f64::to_radians)
    };
    let pose = forward_kinematics(&mech, &q)?;
    let s = singularity_measures(&mech, &q)?;
    let warnings = singularity_warnings(&s);
    for w in &warnings {
        eprintln!("warning: {w}");
    }
    let r = &pose.rotation;
    let p = pose.position;
    if a.common.json {
        let mut reply = json!({"p": [p.x, p.y, p.z],
               "R": [[r[(0,0)], r[(0,1)], r[(0,2)]], [r[(1,0)], r[(1,1)], r[(1,2)]], [r[(2,0)], r[(2,1)], r[(2,2)]]],
               "cond_j": s.cond_j, "det_a": s.det_a, "b": [s.b.x, s.b.y, s.b.z]});
        if !warnings.is_empty() {
            reply["warnings"] = json!(warnings);
        }
        return emit(&format!("{reply}\n"));
    }
    let mut out = String::new();
    if a.common.si {
        writeln!(out, "p = [{:.9}, {:.9}, {:.9}] m", p.x, p.y, p.z)?;
    } else {
        writeln!(
            out,
            "p = [{:.6}, {:.6}, {:.6}] mm",
            p.x * 1e3,
            p.y * 1e3,
            p.z * 1e3
        )?;
    }
    writeln!(out, "R_D (platform to base) =")?;
    for i in 0..3 {
        writeln!(
            out,
            "    [{:+.9}, {:+.9}, {:+.9}]",
            r[(i, 0)],
            r[(i, 1)],
            r[(i, 2)]
        )?;
    }
    let tilt = r[(2, 2)].clamp(-1.0, 1.0).acos().to_degrees();
    writeln!(
        out,
        "platform tilt (angle of its normal from z) = {tilt:.4} deg"
    )?;
    let modes: Vec<&str> = (0..3)
        .map(|i| if s.b[i] > 0.0 { "out" } else { "in" })
        .collect();
    writeln!(
        out,
        "working mode (legs 1, 2, 3) = knee {}, {}, {}",
        modes[0], modes[1], modes[2]
    )?;
    write_measures(&mut out, &s)?;
    emit(&out)
}

/// How close to a singularity a configuration may come before `spw fk`
/// warns (dimensionless measures; the kinematics refuses only below 1e-6).
const WARN_SINGULARITY: f64 = 0.01;

/// Warnings for a configuration near a serial (`B_ii = 0`) or parallel
/// (`det A = 0`) singularity: forward kinematics still has an answer there,
/// but the working mode and the velocity maps do not.
fn singularity_warnings(s: &spw::kinematics::SingularityMeasures) -> Vec<String> {
    let mut out = Vec::new();
    let legs: Vec<String> = (0..3)
        .filter(|&i| s.b_normalized[i].abs() < WARN_SINGULARITY)
        .map(|i| (i + 1).to_string())
        .collect();
    if !legs.is_empty() {
        out.push(format!(
            "serial singularity: B_ii / (|p| l) = [{:.4}, {:.4}, {:.4}], within {WARN_SINGULARITY} of 0 \
             for leg(s) {}: there the knee-out and knee-in branches meet (the working mode is \
             undefined) and the leg's joint rate does not move the platform to first order",
            s.b_normalized.x,
            s.b_normalized.y,
            s.b_normalized.z,
            legs.join(", ")
        ));
    }
    if s.det_a_normalized.abs() < WARN_SINGULARITY {
        out.push(format!(
            "parallel singularity: det A normalized = {:.4}, within {WARN_SINGULARITY} of 0: \
             the platform can move with the joints locked",
            s.det_a_normalized
        ));
    }
    out
}

fn write_measures(out: &mut String, s: &spw::kinematics::SingularityMeasures) -> std::fmt::Result {
    writeln!(out, "cond J = {:.4}", s.cond_j)?;
    writeln!(
        out,
        "det A = {:.6e} m^3 (normalized {:.4})",
        s.det_a, s.det_a_normalized
    )?;
    writeln!(
        out,
        "B_ii / (|p| l) = [{:.4}, {:.4}, {:.4}]",
        s.b_normalized.x, s.b_normalized.y, s.b_normalized.z
    )
}

#[derive(Args)]
pub struct WorkspaceArgs {
    /// Grid points along each axis (the grid has this number cubed, at most 1e8).
    #[arg(long, default_value_t = 41, value_parser = clap::value_parser!(u64).range(2..))]
    points: u64,
    /// Condition number of J above which a point counts as near-singular in the summary.
    #[arg(long, default_value_t = 100.0)]
    cond_limit: f64,
    /// Output CSV (point in m, reachable, cond J, det A in m^3).
    #[arg(long, default_value = "out/workspace.csv")]
    out: PathBuf,
    /// A scenario file whose [mechanism] table gives the geometry (default: the paper's).
    #[arg(long, value_name = "FILE")]
    mechanism: Option<PathBuf>,
}

pub fn workspace(a: WorkspaceArgs) -> Result<()> {
    anyhow::ensure!(
        a.cond_limit.is_finite() && a.cond_limit > 1.0,
        "--cond-limit must be a finite number above 1, got {}",
        a.cond_limit
    );
    // The size first, before anything is read, allocated or written.
    let n = a.points;
    let total = n
        .checked_pow(3)
        .filter(|&t| t <= MAX_WORKSPACE_POINTS as u64);
    let Some(total) = total else {
        let most = (MAX_WORKSPACE_POINTS as f64).cbrt().floor() as u64;
        anyhow::bail!(
            "--points {n} asks for {n}^3 = {:.3e} grid points (about {:.0} GB of CSV); \
             at most {MAX_WORKSPACE_POINTS} ({most}^3): use --points {most} or fewer",
            (n as f64).powi(3),
            (n as f64).powi(3) * 75e-9,
        );
    };
    let mech = load_mechanism(a.mechanism.as_deref())?;
    let n = n as usize;
    let grid = WorkspaceGrid::enclosing(&mech, [n, n, n]);

    // The paper's trajectory, checked and sampled first: the summary measures
    // how close the grid's bad points come to it.
    let traj = PaperTrajectory::default();
    let mut worst_cond = 0.0f64;
    let mut min_det = f64::INFINITY;
    let mut min_b = f64::INFINITY;
    let steps = 500;
    let mut path = Vec::with_capacity(steps + 1);
    for k in 0..=steps {
        let t = traj.duration() * k as f64 / steps as f64;
        let p = traj.task_point(t).p;
        let s = sample_point(&mech, &p);
        anyhow::ensure!(
            s.reachable,
            "the paper's trajectory leaves the workspace at t = {t} s"
        );
        let q = inverse_kinematics(&mech, &p, KNEE_OUT)?;
        let m = singularity_measures(&mech, &q)?;
        worst_cond = worst_cond.max(m.cond_j);
        min_det = min_det.min(m.det_a_normalized.abs());
        min_b = min_b.min(m.b_normalized.min());
        path.push(p);
    }

    // The grid, streamed to the CSV and into the summary, one sample at a time.
    let mut summary = WorkspaceSummary::new(a.cond_limit, path);
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template(
            "   workspace [{bar:40}] {percent:>3}% {human_pos}/{human_len} points (eta {eta})",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    write_file_atomically(&a.out, |w| {
        w.write_all(b"x,y,z,reachable,cond_j,det_a\n")?;
        for (index, s) in grid.samples(&mech).enumerate() {
            writeln!(
                w,
                "{},{},{},{},{},{}",
                s.point.x, s.point.y, s.point.z, s.reachable as u8, s.cond_j, s.det_a
            )?;
            summary.add(&s);
            if index % 4096 == 0 {
                bar.set_position(index as u64);
            }
        }
        Ok(())
    })?;
    bar.finish_and_clear();
    // The 3D view of the same grid, sampled again rather than held.
    let page = spw::report::html::workspace_page(&mech, grid.samples(&mech), n)?;
    spw::report::html::write_page(&a.out.with_extension("html"), &page)?;
    // The static figures (from above and from the side), sampled once more.
    let dir = a.out.parent().unwrap_or(std::path::Path::new("."));
    let stem = a
        .out
        .file_stem()
        .and_then(|s| s.to_str())
        .unwrap_or("workspace");
    let figures =
        spw::report::workspace::save_workspace_figures(&grid, grid.samples(&mech), dir, stem)?;

    let h = grid.spacing();
    let cell = h.x * h.y * h.z;
    let mut out = String::new();
    writeln!(
        out,
        "workspace of the spheroid wrist (knee out), {n}^3 grid over"
    )?;
    writeln!(
        out,
        "  x, y in [{:.1}, {:.1}] mm, z in [{:.1}, {:.1}] mm, cell {:.3} x {:.3} x {:.3} mm",
        grid.min.x * 1e3,
        grid.max.x * 1e3,
        grid.min.z * 1e3,
        grid.max.z * 1e3,
        h.x * 1e3,
        h.y * 1e3,
        h.z * 1e3
    )?;
    writeln!(
        out,
        "reachable points: {} of {} -> volume {:.1} cm^3",
        summary.reachable,
        summary.samples,
        summary.reachable as f64 * cell * 1e6
    )?;
    writeln!(
        out,
        "  of which cond J <= {}: {} -> volume {:.1} cm^3",
        a.cond_limit,
        summary.well_conditioned,
        summary.well_conditioned as f64 * cell * 1e6
    )?;
    writeln!(
        out,
        "cond J over reachable points: min {:.4}, max {:.4e}",
        summary.cond_min, summary.cond_max
    )?;
    writeln!(out, "paper's trajectory (0 <= t <= 5 s, 501 samples):")?;
    writeln!(
        out,
        "  max cond J {worst_cond:.4}, min |det A| normalized {min_det:.4}, min B_ii/(|p| l) {min_b:.4}"
    )?;
    writeln!(
        out,
        "  distance to the nearest grid point unreachable or with cond J > {}: {:.2} mm",
        a.cond_limit,
        summary.nearest_bad * 1e3
    )?;
    writeln!(out, "wrote {}", a.out.display())?;
    writeln!(out, "wrote {}", a.out.with_extension("html").display())?;
    for f in &figures {
        writeln!(out, "wrote {}", f.display())?;
    }
    emit(&out)
}

/// Writes a file through `write` into a temporary file beside `path`, then
/// renames it into place: whole or not at all (removed on any error).
fn write_file_atomically(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
) -> Result<()> {
    let dir = path
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).with_context(|| format!("creating folder {}", dir.display()))?;
    let name = path
        .file_name()
        .with_context(|| format!("{} does not end in a file name", path.display()))?;
    let tmp = dir.join(format!(
        ".{}.{}.tmp",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| -> Result<()> {
        let file = File::create(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
        let mut w = BufWriter::with_capacity(1 << 16, file);
        write(&mut w).with_context(|| format!("writing {}", tmp.display()))?;
        let file = w
            .into_inner()
            .map_err(|e| e.into_error())
            .with_context(|| format!("writing {}", tmp.display()))?;
        file.sync_all()
            .with_context(|| format!("writing {}", tmp.display()))?;
        std::fs::rename(&tmp, path)
            .with_context(|| format!("renaming {} to {}", tmp.display(), path.display()))
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

#[derive(Args)]
pub struct TrajectoryArgs {
    /// Time step of the printed table, s.
    #[arg(long, default_value_t = 0.25)]
    step: f64,
    #[command(flatten)]
    common: Common,
}

pub fn trajectory(a: TrajectoryArgs) -> Result<()> {
    anyhow::ensure!(
        a.step.is_finite() && a.step > 0.0,
        "--step must be a positive number of seconds, got {}",
        a.step
    );
    let mech = a.common.mechanism()?;
    let traj = PaperTrajectory::default();
    let duration = traj.duration();
    anyhow::ensure!(
        duration / a.step <= 1e6,
        "--step {} s would print more than a million rows; use a step of at least {:e} s",
        a.step,
        duration / 1e6
    );
    // Whole steps short of the end, then the end itself, whether or not the
    // step divides the duration.
    let whole = (duration / a.step * (1.0 - 1e-12)).floor() as usize;
    let times = (0..=whole)
        .map(|k| k as f64 * a.step)
        .chain(std::iter::once(duration));
    let mut rows = Vec::new();
    let mut worst_cond = 0.0f64;
    for t in times {
        let tp = traj.task_point(t);
        let jp = task_to_joint(&mech, &tp, KNEE_OUT).with_context(|| format!("at t = {t} s"))?;
        let s = singularity_measures(&mech, &jp.q)?;
        worst_cond = worst_cond.max(s.cond_j);
        rows.push((t, tp, jp, s.cond_j));
    }
    if a.common.json {
        let items: Vec<_> = rows
            .iter()
            .map(|(t, tp, jp, c)| {
                json!({"t": t, "p": [tp.p.x, tp.p.y, tp.p.z], "q": [jp.q.x, jp.q.y, jp.q.z],
                       "qd": [jp.qd.x, jp.qd.y, jp.qd.z], "qdd": [jp.qdd.x, jp.qdd.y, jp.qdd.z], "cond_j": c})
            })
            .collect();
        return emit(&format!("{}\n", serde_json::Value::Array(items)));
    }
    let (pu, qu, ps, qs) = if a.common.si {
        ("m", "rad", 1.0, 1.0)
    } else {
        ("mm", "deg", 1e3, 180.0 / std::f64::consts::PI)
    };
    let mut out = String::new();
    writeln!(
        out,
        "the paper's trajectory (section IV), joint angles by exact inverse kinematics, knee out"
    )?;
    writeln!(
        out,
        "{:>6} {:>10} {:>10} {:>10} {:>11} {:>11} {:>11} {:>7}",
        "t [s]",
        format!("x [{pu}]"),
        format!("y [{pu}]"),
        format!("z [{pu}]"),
        format!("a1 [{qu}]"),
        format!("a2 [{qu}]"),
        format!("a3 [{qu}]"),
        "cond J"
    )?;
    let prec = if a.common.si { 6 } else { 3 };
    for (t, tp, jp, c) in &rows {
        writeln!(
            out,
            "{:>6.2} {:>10.prec$} {:>10.prec$} {:>10.prec$} {:>11.prec$} {:>11.prec$} {:>11.prec$} {:>7.3}",
            t,
            tp.p.x * ps,
            tp.p.y * ps,
            tp.p.z * ps,
            jp.q.x * qs,
            jp.q.y * qs,
            jp.q.z * qs,
            c
        )?;
    }
    writeln!(out, "reachable all along; max cond J = {worst_cond:.4}")?;
    emit(&out)
}

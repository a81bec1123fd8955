//! `spw ik`, `spw fk`, `spw workspace`, `spw trajectory`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Result;
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use nalgebra::Vector3;
use serde_json::json;
use spw::Mechanism;
use spw::kinematics::workspace::MAX_WORKSPACE_POINTS;
use spw::kinematics::{
    KNEE_OUT, KneeMode, forward_kinematics, inverse_kinematics, singularity_measures,
};
use spw::trajectory::{PaperTrajectory, sample_task_path};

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

/// The `[mechanism]` table of a scenario file, or the paper's geometry.
pub fn load_mechanism(path: Option<&Path>) -> Result<Mechanism> {
    Ok(match path {
        Some(path) => spw::scenario::mechanism_from_file(path)?,
        None => Mechanism::default(),
    })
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
    let warnings = s.warnings();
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
    if n.checked_pow(3)
        .is_none_or(|t| t > MAX_WORKSPACE_POINTS as u64)
    {
        let most = (MAX_WORKSPACE_POINTS as f64).cbrt().floor() as u64;
        anyhow::bail!(
            "--points {n} asks for {n}^3 = {:.3e} grid points (about {:.0} GB of CSV); \
             at most {MAX_WORKSPACE_POINTS} ({most}^3): use --points {most} or fewer",
            (n as f64).powi(3),
            (n as f64).powi(3) * 75e-9,
        );
    }
    let mech = load_mechanism(a.mechanism.as_deref())?;
    let bar = ProgressBar::new(0);
    bar.set_style(
        ProgressStyle::with_template(
            "   workspace [{bar:40}] {percent:>3}% {human_pos}/{human_len} points (eta {eta})",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    let report = spw::report::workspace::write_workspace(
        &mech,
        n as usize,
        a.cond_limit,
        &a.out,
        &mut |done, total| {
            bar.set_length(total);
            bar.set_position(done);
        },
    );
    bar.finish_and_clear();
    emit(&report?.to_string())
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
    let rows = sample_task_path(&mech, &PaperTrajectory::default(), KNEE_OUT, a.step)?;
    let worst_cond = rows.iter().map(|r| r.cond_j).fold(0.0, f64::max);
    if a.common.json {
        let items: Vec<_> = rows
            .iter()
            .map(|r| {
                let (p, j) = (&r.task.p, &r.joint);
                json!({"t": r.t, "p": [p.x, p.y, p.z], "q": [j.q.x, j.q.y, j.q.z],
                       "qd": [j.qd.x, j.qd.y, j.qd.z], "qdd": [j.qdd.x, j.qdd.y, j.qdd.z], "cond_j": r.cond_j})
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
    for r in &rows {
        let (p, q) = (&r.task.p, &r.joint.q);
        writeln!(
            out,
            "{:>6.2} {:>10.prec$} {:>10.prec$} {:>10.prec$} {:>11.prec$} {:>11.prec$} {:>11.prec$} {:>7.3}",
            r.t,
            p.x * ps,
            p.y * ps,
            p.z * ps,
            q.x * qs,
            q.y * qs,
            q.z * qs,
            r.cond_j
        )?;
    }
    writeln!(out, "reachable all along; max cond J = {worst_cond:.4}")?;
    emit(&out)
}

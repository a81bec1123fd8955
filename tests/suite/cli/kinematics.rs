//! End-to-end tests of the kinematic commands of the `spw` binary: `ik`, `fk`,
//! `trajectory`, `workspace` and `eval` (docs/eval.md). Every number the
//! binary prints is checked against the library: exactly where it is printed
//! in full (JSON, CSV), to the printed precision in text.

use std::f64::consts::PI;
use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Output, Stdio};

use nalgebra::{Matrix3, Vector3};
use serde_json::Value;
use spw::kinematics::workspace::{WorkspaceGrid, sample_point};
use spw::kinematics::{
    KNEE_OUT, KinematicsData, KneeMode, forward_kinematics, inverse_kinematics,
    singularity_measures,
};
use spw::trajectory::{PaperTrajectory, TaskTrajectory, task_to_joint};
use spw::{Mechanism, MechanismConfig};

fn spw(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_spw"))
        .args(args)
        .env_remove("RUST_BACKTRACE")
        .output()
        .expect("running spw")
}

fn stdout(o: &Output) -> String {
    String::from_utf8(o.stdout.clone()).expect("UTF-8 output")
}

fn stderr(o: &Output) -> String {
    String::from_utf8(o.stderr.clone()).expect("UTF-8 output")
}

/// Runs a command that must succeed, returning its standard output.
fn ok(args: &[&str]) -> String {
    let o = spw(args);
    assert!(
        o.status.success(),
        "spw {args:?} failed: {}{}",
        stdout(&o),
        stderr(&o)
    );
    assert_eq!(stderr(&o), "", "spw {args:?}");
    stdout(&o)
}

/// Runs a command that must fail with status 1 and nothing on standard output,
/// returning its error message.
fn fails(args: &[&str]) -> String {
    let o = spw(args);
    assert_eq!(o.status.code(), Some(1), "spw {args:?}: {}", stdout(&o));
    assert_eq!(stdout(&o), "", "spw {args:?}");
    let e = stderr(&o);
    assert!(e.starts_with("error: ") && !e.contains("panicked"), "{e}");
    assert!(
        !e.contains("stack backtrace"),
        "the error must not print a backtrace: {e}"
    );
    e
}

/// A fresh scratch folder for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("cli_kinematics_{name}"));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The numbers between the brackets of the line that starts with `prefix`.
fn numbers_after(text: &str, prefix: &str) -> Vec<f64> {
    let line = text
        .lines()
        .find(|l| l.trim_start().starts_with(prefix))
        .unwrap_or_else(|| panic!("no line starting with {prefix:?} in\n{text}"));
    let inside = &line[line.find('[').unwrap() + 1..line.find(']').unwrap()];
    inside
        .split(',')
        .map(|x| x.trim().parse().unwrap())
        .collect()
}

/// The three numbers between the brackets of the line that starts with `prefix`.
fn vector_after(text: &str, prefix: &str) -> Vector3<f64> {
    Vector3::from_column_slice(&numbers_after(text, prefix))
}

/// The number after `key` in `text` (up to the next space or comma).
fn number_after(text: &str, key: &str) -> f64 {
    let start = text
        .find(key)
        .unwrap_or_else(|| panic!("{key:?} not in\n{text}"))
        + key.len();
    let rest = text[start..].trim_start();
    let end = rest.find([' ', ',', '\n']).unwrap_or(rest.len());
    rest[..end]
        .parse()
        .unwrap_or_else(|e| panic!("{key:?}: {e}"))
}

fn vec3(v: &Value) -> Vector3<f64> {
    let a = v.as_array().expect("an array");
    assert_eq!(a.len(), 3);
    Vector3::from_fn(|i, _| a[i].as_f64().unwrap())
}

fn mat3(v: &Value) -> Matrix3<f64> {
    let rows = v.as_array().expect("an array of rows");
    assert_eq!(rows.len(), 3);
    Matrix3::from_rows(&[0, 1, 2].map(|i| vec3(&rows[i]).transpose()))
}

// ---------------------------------------------------------------- spw ik

#[test]
fn ik_text_si_and_json_agree_with_the_library() {
    let m = Mechanism::default();
    let p = Vector3::new(0.01, 0.02, 0.1);
    let q = inverse_kinematics(&m, &p, KNEE_OUT).unwrap();
    let s = singularity_measures(&m, &q).unwrap();

    let text = ok(&["ik", "10", "20", "100"]);
    assert_eq!(numbers_after(&text, "p ="), vec![10.0, 20.0, 100.0]);
    assert!(text.contains("] mm") && text.contains("] deg"), "{text}");
    let q_deg = vector_after(&text, "q =");
    assert!((q_deg - q.map(f64::to_degrees)).amax() <= 5e-7, "{text}");
    assert!((number_after(&text, "cond J =") - s.cond_j).abs() <= 5e-5);
    let bn = vector_after(&text, "B_ii / (|p| l) =");
    assert!((bn - s.b_normalized).amax() <= 5e-5, "{text}");

    let text = ok(&["ik", "0.01", "0.02", "0.1", "--si"]);
    assert!(text.contains("] m\n") && text.contains("] rad"), "{text}");
    assert!((vector_after(&text, "q =") - q).amax() <= 5e-10, "{text}");

    let json: Value = serde_json::from_str(&ok(&["ik", "10", "20", "100", "--json"])).unwrap();
    assert_eq!(vec3(&json["q"]), q);
    assert_eq!(json["cond_j"].as_f64().unwrap(), s.cond_j);
    assert_eq!(json["det_a"].as_f64().unwrap(), s.det_a);
    assert_eq!(vec3(&json["b"]), s.b);

    let json: Value =
        serde_json::from_str(&ok(&["ik", "10", "20", "100", "--json", "--mode", "in"])).unwrap();
    let q_in = inverse_kinematics(&m, &p, [KneeMode::In; 3]).unwrap();
    assert_eq!(vec3(&json["q"]), q_in);
    assert!(vec3(&json["b"]).max() < 0.0);
}

#[test]
fn ik_refuses_bad_points_and_arguments() {
    let e = fails(&["ik", "0", "0", "300"]);
    assert!(
        e.contains("unreachable point [0.000000, 0.000000, 0.300000] m")
            && e.contains("leg 1 cannot reach it")
            && e.contains(" mm"),
        "{e}"
    );
    let e = fails(&["ik", "0", "0", "0"]);
    assert!(e.contains("base centre"), "{e}");
    for args in [
        &["ik", "0", "nan", "100"][..],
        &["ik", "0", "inf", "100"],
        &["ik", "--", "0", "-inf", "100"],
    ] {
        let e = fails(args);
        assert!(e.contains("non-finite number in `p`"), "{args:?}: {e}");
    }
    // clap rejects malformed command lines with its own status 2
    for args in [
        &["ik", "1", "2"][..],
        &["ik", "1", "2", "x"],
        &["ik", "1", "2", "3", "--mode", "sideways"],
    ] {
        let o = spw(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(stderr(&o).contains("error"), "{args:?}");
    }
}

// ---------------------------------------------------------------- spw fk

#[test]
fn fk_text_si_and_json_agree_with_the_library() {
    let m = Mechanism::default();
    let q = Vector3::new(30.0f64, 40.0, 50.0).map(f64::to_radians);
    let pose = forward_kinematics(&m, &q).unwrap();
    let s = singularity_measures(&m, &q).unwrap();

    let text = ok(&["fk", "30", "40", "50"]);
    let p = vector_after(&text, "p =");
    assert!((p - pose.position * 1e3).amax() <= 5e-7, "{text}");
    assert!(text.contains("] mm"), "{text}");
    let rows: Vec<_> = text
        .lines()
        .skip_while(|l| !l.starts_with("R_D"))
        .skip(1)
        .take(3)
        .map(|l| vector_after(l, "[").transpose())
        .collect();
    let r = Matrix3::from_rows(&rows);
    assert!((r - pose.rotation).amax() <= 5e-10, "{text}");
    let tilt = pose.rotation[(2, 2)].acos().to_degrees();
    assert!(
        (number_after(&text, "from z) =") - tilt).abs() <= 5e-5,
        "{text}"
    );
    assert!(text.contains("working mode (legs 1, 2, 3) = knee out, out, out"));
    assert!((number_after(&text, "cond J =") - s.cond_j).abs() <= 5e-5);

    let text = ok(&["fk", "0.5", "0.6", "0.7", "--si"]);
    let q_si = Vector3::new(0.5, 0.6, 0.7);
    let pose_si = forward_kinematics(&m, &q_si).unwrap();
    let p = vector_after(&text, "p =");
    assert!((p - pose_si.position).amax() <= 5e-10, "{text}");

    let json: Value = serde_json::from_str(&ok(&["fk", "30", "40", "50", "--json"])).unwrap();
    assert_eq!(vec3(&json["p"]), pose.position);
    assert_eq!(mat3(&json["R"]), pose.rotation);
    assert_eq!(json["cond_j"].as_f64().unwrap(), s.cond_j);
    assert_eq!(vec3(&json["b"]), s.b);

    // a knee-in configuration is reported as such
    let text = ok(&["fk", "150", "150", "150"]);
    assert!(text.contains("knee in, in, in"), "{text}");
}

#[test]
fn fk_refuses_degenerate_and_non_finite_angles() {
    let e = fails(&["fk", "0", "0", "0"]);
    assert!(e.contains("degenerate") && e.contains("p = 0"), "{e}");
    let a = (-0.2f64).acos().to_degrees().to_string();
    let e = fails(&["fk", &a, &a, &a]);
    assert!(e.contains("collinear"), "{e}");
    let e = fails(&["fk", "10", "nan", "10"]);
    assert!(e.contains("non-finite number in `q`"), "{e}");
}

// ---------------------------------------------------------------- spw trajectory

#[test]
fn trajectory_table_follows_the_library() {
    let m = Mechanism::default();
    let traj = PaperTrajectory::default();
    let text = ok(&["trajectory"]);
    let rows: Vec<Vec<f64>> = text
        .lines()
        .filter(|l| {
            l.trim_start()
                .starts_with(|c: char| c.is_ascii_digit() || c == '-')
        })
        .map(|l| l.split_whitespace().map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 21, "{text}");
    let mut worst = 0.0f64;
    for (k, row) in rows.iter().enumerate() {
        let t = 0.25 * k as f64;
        assert_eq!(row[0], t);
        let tp = traj.task_point(t);
        let jp = task_to_joint(&m, &tp, KNEE_OUT).unwrap();
        for i in 0..3 {
            assert!((row[1 + i] - tp.p[i] * 1e3).abs() <= 5e-4, "t = {t}");
            assert!((row[4 + i] - jp.q[i].to_degrees()).abs() <= 5e-4, "t = {t}");
        }
        let c = singularity_measures(&m, &jp.q).unwrap().cond_j;
        assert!((row[7] - c).abs() <= 5e-4);
        worst = worst.max(c);
    }
    let printed = number_after(&text, "max cond J =");
    assert!((printed - worst).abs() <= 5e-5 && printed <= 2.4, "{text}");
    assert!(
        text.contains("x [mm]") && text.contains("a1 [deg]"),
        "{text}"
    );
    let si = ok(&["trajectory", "--si", "--step", "1"]);
    assert!(si.contains("x [m]") && si.contains("a1 [rad]"), "{si}");
}

#[test]
fn trajectory_json_is_exact_and_ends_at_the_end() {
    let m = Mechanism::default();
    let traj = PaperTrajectory::default();
    // 0.35 s does not divide 5 s: the table still ends at t = 5 (found by this
    // test: it stopped at 4.9 s).
    let json: Value =
        serde_json::from_str(&ok(&["trajectory", "--json", "--step", "0.35"])).unwrap();
    let items = json.as_array().unwrap();
    assert_eq!(items.len(), 16);
    for (k, item) in items.iter().enumerate() {
        let t = item["t"].as_f64().unwrap();
        let expected = if k == 15 { 5.0 } else { 0.35 * k as f64 };
        assert_eq!(t, expected);
        let tp = traj.task_point(t);
        let jp = task_to_joint(&m, &tp, KNEE_OUT).unwrap();
        assert_eq!(vec3(&item["p"]), tp.p);
        assert_eq!(vec3(&item["q"]), jp.q);
        assert_eq!(vec3(&item["qd"]), jp.qd);
        assert_eq!(vec3(&item["qdd"]), jp.qdd);
        assert_eq!(
            item["cond_j"].as_f64().unwrap(),
            singularity_measures(&m, &jp.q).unwrap().cond_j
        );
    }
    for step in ["0.25", "0.1", "5", "10"] {
        let json: Value =
            serde_json::from_str(&ok(&["trajectory", "--json", "--step", step])).unwrap();
        let items = json.as_array().unwrap();
        let times: Vec<f64> = items.iter().map(|i| i["t"].as_f64().unwrap()).collect();
        assert_eq!(times[0], 0.0);
        assert_eq!(*times.last().unwrap(), 5.0, "step {step}");
        assert!(
            times.windows(2).all(|w| w[1] > w[0]),
            "step {step}: {times:?}"
        );
    }
}

#[test]
fn trajectory_refuses_bad_steps() {
    for step in ["0", "nan", "inf", "-0.5"] {
        let e = fails(&["trajectory", &format!("--step={step}")]);
        assert!(
            e.contains("--step must be a positive number"),
            "{step}: {e}"
        );
    }
    // Refused at once (found by this test: it set out to build 5e9 rows); a
    // regression fails here after 60 s instead of hanging the suite.
    let mut child = Command::new(env!("CARGO_BIN_EXE_spw"))
        .args(["trajectory", "--step", "1e-9"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() {
        if start.elapsed() > std::time::Duration::from_secs(60) {
            child.kill().unwrap();
            panic!("spw trajectory --step 1e-9 still running after 60 s");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("more than a million rows"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn output_to_a_closed_pipe_is_not_a_panic() {
    // `spw trajectory | head -1`: the reader leaves after one line (found by
    // this test: println! panicked on the broken pipe).
    let mut child = Command::new(env!("CARGO_BIN_EXE_spw"))
        .args(["trajectory", "--step", "0.0001"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stderr(&o).contains("panicked"), "{}", stderr(&o));
}

// ---------------------------------------------------------------- spw workspace

#[test]
fn workspace_writes_the_grid_and_a_summary() {
    let dir = scratch("workspace");
    let csv_path = dir.join("ws.csv");
    let text = ok(&[
        "workspace",
        "--points",
        "15",
        "--out",
        csv_path.to_str().unwrap(),
    ]);
    let m = Mechanism::default();
    let grid = WorkspaceGrid::enclosing(&m, [15, 15, 15]);
    let csv = std::fs::read_to_string(&csv_path).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("x,y,z,reachable,cond_j,det_a"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 15 * 15 * 15);
    let mut reachable = 0;
    for (index, row) in rows.iter().enumerate() {
        assert_eq!(row.len(), 6);
        let (i, j, k) = (index % 15, (index / 15) % 15, index / 225);
        let point = grid.point(i, j, k);
        let x: Vec<f64> = row[..3].iter().map(|v| v.parse().unwrap()).collect();
        assert_eq!(Vector3::new(x[0], x[1], x[2]), point, "row {index}");
        let sample = sample_point(&m, &point);
        assert_eq!(row[3], if sample.reachable { "1" } else { "0" });
        if sample.reachable {
            reachable += 1;
            assert_eq!(row[4].parse::<f64>().unwrap(), sample.cond_j);
            assert_eq!(row[5].parse::<f64>().unwrap(), sample.det_a);
            assert!(sample.cond_j >= 1.0);
        } else {
            assert_eq!((row[4], row[5]), ("NaN", "NaN"));
        }
    }
    assert!(reachable > 100, "{reachable}");
    assert!(
        text.starts_with("workspace of the spheroid wrist (knee out), 15^3 grid over\n"),
        "{text}"
    );
    assert!(
        text.contains(
            "x, y in [-240.0, 240.0] mm, z in [0.0, 240.0] mm, cell 34.286 x 34.286 x 17.143 mm"
        ),
        "{text}"
    );
    assert!(
        text.contains(&format!("reachable points: {reachable} of 3375 -> volume")),
        "{text}"
    );
    assert!(text.contains("of which cond J <= 100: "), "{text}");
    assert!(number_after(&text, "max cond J") <= 2.4, "{text}");
    assert!(number_after(&text, "min B_ii/(|p| l)") > 0.4, "{text}");
    assert!(
        text.contains(&format!("wrote {}\n", csv_path.display())),
        "{text}"
    );
    // Then the 3D view and the static figures, each named.
    let stem = csv_path.with_extension("");
    assert!(
        text.ends_with(&format!(
            "wrote {s}.html\nwrote {s}_top.png\nwrote {s}_top.svg\nwrote {s}_side.png\nwrote {s}_side.svg\n",
            s = stem.display()
        )),
        "{text}"
    );
    // nothing but the CSV, its 3D view and figures is left in the folder (written atomically)
    let mut names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "ws.csv",
            "ws.html",
            "ws_side.png",
            "ws_side.svg",
            "ws_top.png",
            "ws_top.svg"
        ]
        .map(std::ffi::OsString::from)
    );
}

#[test]
fn workspace_refuses_bad_options_and_writes_nothing() {
    let dir = scratch("workspace_bad");
    let out = dir.join("ws.csv");
    let out = out.to_str().unwrap();
    let e = fails(&[
        "workspace",
        "--points",
        "15",
        "--cond-limit",
        "0.5",
        "--out",
        out,
    ]);
    assert!(
        e.contains("--cond-limit must be a finite number above 1"),
        "{e}"
    );
    // too fine a grid is refused before anything is written (see also
    // regression::workspace)
    let e = fails(&["workspace", "--points=465", "--out", out]);
    assert!(
        e.contains("--points 465 asks for 465^3 = 1.005e8 grid points"),
        "{e}"
    );
    for points in ["1", "-3", "many"] {
        let o = spw(&["workspace", &format!("--points={points}"), "--out", out]);
        assert_eq!(o.status.code(), Some(2), "{points}");
    }
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
}

// ---------------------------------------------------------------- --mechanism files

#[test]
fn mechanism_files_set_the_geometry_and_bad_ones_are_named() {
    let dir = scratch("mechanism");
    let good = dir.join("big.toml");
    std::fs::write(
        &good,
        "[mechanism]\nbase_radius = 0.03\nplatform_radius = 0.03\nmaster_length = 0.12\ndriven_length = 0.12\n\n[other]\nkept = true\n",
    )
    .unwrap();
    let m = MechanismConfig {
        base_radius: Some(0.03),
        platform_radius: Some(0.03),
        master_length: Some(0.12),
        driven_length: Some(0.12),
        ..Default::default()
    }
    .build()
    .unwrap();
    let json: Value = serde_json::from_str(&ok(&[
        "ik",
        "0.01",
        "0.02",
        "0.15",
        "--si",
        "--json",
        "--mechanism",
        good.to_str().unwrap(),
    ]))
    .unwrap();
    let q = inverse_kinematics(&m, &Vector3::new(0.01, 0.02, 0.15), KNEE_OUT).unwrap();
    assert_eq!(vec3(&json["q"]), q);

    let cases = [
        (
            "typo.toml",
            "[mechanism]\nbase_raduis = 0.03\n",
            "base_raduis",
        ),
        (
            "negative.toml",
            "[mechanism]\nmaster_mass = -1.0\n",
            "master_mass",
        ),
        ("nan.toml", "[mechanism]\ngravity = nan\n", "gravity"),
        (
            "design.toml",
            "[mechanism]\nplatform_radius = 0.03\n",
            "R = r",
        ),
        ("broken.toml", "[mechanism\nbase_radius = 0.03\n", "parsing"),
        (
            "type.toml",
            "[mechanism]\nbase_radius = \"big\"\n",
            "base_radius",
        ),
    ];
    for (name, content, expected) in cases {
        let path = dir.join(name);
        std::fs::write(&path, content).unwrap();
        let e = fails(&["ik", "0", "0", "100", "--mechanism", path.to_str().unwrap()]);
        assert!(e.contains(name) && e.contains(expected), "{name}: {e}");
    }
    let missing = dir.join("missing.toml");
    let e = fails(&[
        "fk",
        "10",
        "20",
        "30",
        "--mechanism",
        missing.to_str().unwrap(),
    ]);
    assert!(e.contains("missing.toml"), "{e}");
}

// ---------------------------------------------------------------- spw eval

/// Feeds `input` to `spw eval`; returns one parsed reply per output line.
fn eval(input: &str) -> Vec<Value> {
    let mut child = Command::new(env!("CARGO_BIN_EXE_spw"))
        .arg("eval")
        .env_remove("RUST_BACKTRACE")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(stderr(&o), "");
    stdout(&o)
        .lines()
        .map(|l| {
            let v: Value = serde_json::from_str(l).unwrap_or_else(|e| panic!("{l}: {e}"));
            assert!(v.is_object(), "{l}");
            v
        })
        .collect()
}

/// The error message of a reply, which must be `{"error": ...}` and nothing else.
fn error_of(reply: &Value) -> &str {
    let o = reply.as_object().unwrap();
    assert_eq!(o.len(), 1, "{reply}");
    o["error"]
        .as_str()
        .unwrap_or_else(|| panic!("not an error: {reply}"))
}

#[test]
fn eval_answers_every_line_in_order() {
    let m = Mechanism::default();
    let big = MechanismConfig {
        base_radius: Some(0.03),
        platform_radius: Some(0.03),
        ..Default::default()
    }
    .build()
    .unwrap();
    let right = PI / 2.0;
    // (request line, what the reply must be)
    enum Expect {
        Ik(Box<Mechanism>, Vector3<f64>, KneeMode),
        Fk(Vector3<f64>),
        Jacobian(Vector3<f64>),
        Error(&'static [&'static str]),
    }
    use Expect::*;
    let cases: Vec<(String, Expect)> = vec![
        (r#"{"op":"ik","p":[0.01,0.02,0.1]}"#.into(), Ik(Box::new(m.clone()), Vector3::new(0.01, 0.02, 0.1), KneeMode::Out)),
        (r#"{"op":"ik","p":[0.01,0.02,0.1],"mode":"in"}"#.into(), Ik(Box::new(m.clone()), Vector3::new(0.01, 0.02, 0.1), KneeMode::In)),
        (r#"{"op":"fk","q":[0.5,0.6,0.7]}"#.into(), Fk(Vector3::new(0.5, 0.6, 0.7))),
        (r#"{"op":"jacobian","q":[0.5,0.6,0.7]}"#.into(), Jacobian(Vector3::new(0.5, 0.6, 0.7))),
        (r#"{"op":"twist","q":[0,0,0]}"#.into(), Error(&["line 5:", "unknown op \"twist\""])),
        ("{not json".into(), Error(&["line 6:", "not valid JSON"])),
        (r#"{"op":"ik","p":[0.01,0.02]}"#.into(), Error(&["line 7:", "\"p\" must hold 3 numbers, got 2"])),
        (r#"{"op":"fk","q":[1e999,0,0]}"#.into(), Error(&["line 8:", "number out of range"])),
        (r#"{"op":"ik","p":[0,0,0.1],"extra":1}"#.into(), Error(&["line 9:", "unknown key \"extra\""])),
        (r#"{"op":"ik","p":[0,0,0.1],"mechanism":{"mass":1}}"#.into(), Error(&["line 10:", "\"mechanism\"", "unknown field `mass`"])),
        (r#"{"op":"ik","p":[0,0,0.3]}"#.into(), Error(&["line 11:", "unreachable point", "leg 1 cannot reach it", "mm"])),
        (
            r#"{"op":"dynamics","model":"lumped","q":[0.3,0.4,0.5],"qd":[0,0,0],"mechanism":{"payload_mass":0.1}}"#.into(),
            Error(&["line 12:", "payload", "full model only"]),
        ),
        (r#"{"op":"ik","p":[0.01,0.02,0.15],"mechanism":{"base_radius":0.03,"platform_radius":0.03}}"#.into(), Ik(Box::new(big), Vector3::new(0.01, 0.02, 0.15), KneeMode::Out)),
        (r#"{"op":"fk","q":[0.5,0.6,0.7],"mechanism":{"master_mass":-1}}"#.into(), Error(&["line 14:", "master_mass", "must be positive"])),
        (format!(r#"{{"op":"jacobian","q":[{right},{right},{right}]}}"#), Error(&["line 15:", "singular configuration", "B_11 / (|p| l)"])),
        (r#"{"op":"jacobian","q":[1e-7,1e-7,1e-7]}"#.into(), Error(&["line 16:", "singular configuration", "det A"])),
        (r#"{"op":"fk","q":[0,0,0]}"#.into(), Error(&["line 17:", "degenerate"])),
        (r#"{"op":"fk","q":[0,"a",0]}"#.into(), Error(&["line 18:", "\"q\"[1] must be a finite number"])),
        ("{}".into(), Error(&["line 19:", "missing \"op\""])),
        ("[1,2,3]".into(), Error(&["line 20:", "must be a JSON object"])),
        (r#"{"q":[0,0,0]}"#.into(), Error(&["line 21:", "missing \"op\""])),
        (r#"{"op":"energy","q":[0,0,0],"qd":[0,0,0]}"#.into(), Error(&["line 22:", "degenerate"])),
        (r#"{"op":"forward_dynamics"}"#.into(), Error(&["line 23:", "missing \"q\""])),
        (r#"{"op":"fuzzy","inputs":[0]}"#.into(), Error(&["line 24:", "\"inputs\" must hold 2 numbers"])),
        (r#"{"op":"ik","p":[0,0,0.1],"mode":"sideways"}"#.into(), Error(&["line 25:", "\"mode\" must be \"out\" or \"in\""])),
        (r#"{"op":"ik","p":null}"#.into(), Error(&["line 26:", "\"p\" must be an array"])),
        (r#"{"op":"ik","p":[0,0,0.1],"mechanism":{"platform_radius":0.03}}"#.into(), Error(&["line 27:", "unsupported mechanism", "R = r"])),
        (r#"{"op":"ik","p":[1e300,-1e300,1e300]}"#.into(), Error(&["line 28:", "unreachable point", "e300"])),
        (r#"{"op":"ik"}"#.into(), Error(&["line 29:", "missing \"p\""])),
        (r#"{"op":"fk","q":[0.5,0.6,0.7],"mechanism":"default"}"#.into(), Error(&["line 30:", "\"mechanism\" must be an object"])),
        (r#"{"op":7}"#.into(), Error(&["line 31:", "\"op\" must be a string"])),
        (r#"{"op":"ik","p":[0.01,0.02,0.1]}"#.into(), Ik(Box::new(m.clone()), Vector3::new(0.01, 0.02, 0.1), KneeMode::Out)),
    ];
    let mut input: String = cases.iter().map(|(line, _)| format!("{line}\n")).collect();
    // the last line may lack its newline
    input.push_str(r#"{"op":"fk","q":[0.5,0.6,0.7]}"#);
    let replies = eval(&input);
    assert_eq!(replies.len(), cases.len() + 1, "one reply per line");
    for (k, ((line, expect), reply)) in cases.iter().zip(&replies).enumerate() {
        let context = format!("line {}: {line} -> {reply}", k + 1);
        match expect {
            Ik(mech, p, mode) => {
                assert_eq!(reply.as_object().unwrap().len(), 1, "{context}");
                let q = inverse_kinematics(mech, p, [*mode; 3]).unwrap();
                assert_eq!(vec3(&reply["q"]), q, "{context}");
            }
            Fk(q) => {
                let pose = forward_kinematics(&m, q).unwrap();
                assert_eq!(vec3(&reply["p"]), pose.position, "{context}");
                assert_eq!(mat3(&reply["R"]), pose.rotation, "{context}");
            }
            Jacobian(q) => {
                let k = KinematicsData::compute(&m, q, &Vector3::zeros()).unwrap();
                assert_eq!(mat3(&reply["J"]), k.jacobian, "{context}");
            }
            Error(parts) => {
                let e = error_of(reply);
                for part in *parts {
                    assert!(e.contains(part), "{context}: missing {part:?}");
                }
                assert!(!e.contains("NaN") && !e.contains("inf"), "{context}");
            }
        }
    }
    let last = replies.last().unwrap();
    assert_eq!(
        vec3(&last["p"]),
        forward_kinematics(&m, &Vector3::new(0.5, 0.6, 0.7))
            .unwrap()
            .position
    );
}

/// Numbers are read exactly: each of these shortest representations came back
/// one ulp off through serde_json's default parser (found by this test; fixed
/// with its `float_roundtrip` feature), so `spw eval` computed on other inputs
/// than it was sent.
#[test]
fn eval_reads_numbers_exactly() {
    let m = Mechanism::default();
    let text = [
        "1.0376927847035857",
        "0.37635619673870635",
        "-0.0073529865747353415",
    ];
    let q = Vector3::from_fn(|i, _| text[i].parse::<f64>().unwrap());
    let replies = eval(&format!(
        "{{\"op\":\"fk\",\"q\":[{}]}}\n{{\"op\":\"jacobian\",\"q\":[{}]}}\n",
        text.join(","),
        text.join(",")
    ));
    let pose = forward_kinematics(&m, &q).unwrap();
    assert_eq!(vec3(&replies[0]["p"]), pose.position);
    assert_eq!(mat3(&replies[0]["R"]), pose.rotation);
    let k = KinematicsData::compute(&m, &q, &Vector3::zeros()).unwrap();
    assert_eq!(mat3(&replies[1]["J"]), k.jacobian);
}

#[test]
fn eval_on_empty_input_answers_nothing() {
    assert!(eval("").is_empty());
}

/// Many requests in one stream: replies stay in order (a sweep of the paper's path).
#[test]
fn eval_streams_in_order() {
    let m = Mechanism::default();
    let traj = PaperTrajectory::default();
    let points: Vec<Vector3<f64>> = (0..=400)
        .map(|k| traj.task_point(k as f64 / 80.0).p)
        .collect();
    let input: String = points
        .iter()
        .map(|p| format!("{{\"op\":\"ik\",\"p\":[{},{},{}]}}\n", p.x, p.y, p.z))
        .collect();
    let replies = eval(&input);
    assert_eq!(replies.len(), points.len());
    for (p, reply) in points.iter().zip(&replies) {
        assert_eq!(
            vec3(&reply["q"]),
            inverse_kinematics(&m, p, KNEE_OUT).unwrap()
        );
    }
}

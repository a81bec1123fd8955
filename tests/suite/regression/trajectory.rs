//! Joint trajectories from CSV files (issue 9, item 10).

use std::process::Command;

use spw::Mechanism;
use spw::kinematics::KNEE_OUT;
use spw::trajectory::{JointCsv, PaperTrajectory, TaskTrajectory, task_to_joint};

/// The paper's path as joint angles every 0.25 s, in degrees.
fn paper_path_in_degrees() -> String {
    let m = Mechanism::default();
    let traj = PaperTrajectory::default();
    let mut text = String::from("t,q1,q2,q3\n");
    for k in 0..=20 {
        let t = 0.25 * k as f64;
        let q = task_to_joint(&m, &traj.task_point(t), KNEE_OUT).unwrap().q;
        let d = q.map(f64::to_degrees);
        text.push_str(&format!("{t},{},{},{}\n", d.x, d.y, d.z));
    }
    text
}

/// Written in degrees, the paper's path failed with "det A changes sign (a
/// parallel singularity)" and no word of units.
#[test]
fn a_csv_trajectory_in_degrees_failed_with_no_hint_of_units() {
    let text = paper_path_in_degrees();
    let q1: f64 = text
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .nth(1)
        .unwrap()
        .parse()
        .unwrap();
    let e = JointCsv::from_reader(text.as_bytes(), "deg.csv", &Mechanism::default())
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        format!(
            "deg.csv: line 2: `q1` = {q1} rad is more than a full turn: the angles of a joint \
             trajectory are in radians and these look like degrees (convert them: q * pi / 180)"
        )
    );

    // and so through `spw simulate`, naming the file
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("regression_csv_degrees");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("deg.csv"), &text).unwrap();
    std::fs::write(
        dir.join("deg.toml"),
        "[trajectory]\nkind = \"csv\"\npath = \"deg.csv\"\n",
    )
    .unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_spw"))
        .args(["simulate", "--no-figures", "--out"])
        .arg(dir.join("out"))
        .arg(dir.join("deg.toml"))
        .env_remove("RUST_BACKTRACE")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("deg.csv: line 2: `q1` = ") && stderr.contains("these look like degrees"),
        "{stderr}"
    );
    assert!(!dir.join("out").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// The same path in radians still loads (the bound is a full turn, far from
/// any angle this wrist reaches).
#[test]
fn the_same_path_in_radians_loads() {
    let text: String = paper_path_in_degrees()
        .lines()
        .enumerate()
        .map(|(k, l)| {
            if k == 0 {
                return format!("{l}\n");
            }
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            format!(
                "{},{},{},{}\n",
                v[0],
                v[1].to_radians(),
                v[2].to_radians(),
                v[3].to_radians()
            )
        })
        .collect();
    JointCsv::from_reader(text.as_bytes(), "rad.csv", &Mechanism::default()).unwrap();
}

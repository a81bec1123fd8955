//! `spw simulate` and `spw model-error` end to end, as a user runs them.

use std::path::PathBuf;
use std::process::Command;

fn spw() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_spw"));
    c.env("RUST_BACKTRACE", "0");
    c
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("spw-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn simulate_writes_a_run_that_its_own_scenario_reproduces() {
    let dir = scratch("simulate");
    let file = dir.join("short.toml");
    std::fs::write(
        &file,
        "[sim]\nduration = 0.25\n[sim.sensors]\nangle_noise = 1e-5\nseed = 3\n",
    )
    .unwrap();
    let out = dir.join("run");
    let o = spw()
        .args(["simulate"])
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(
        text.contains("scenario short") && text.contains("task error") && text.contains("wrote"),
        "{text}"
    );
    for f in [
        "scenario.toml",
        "timeseries.csv",
        "summary.json",
        "tracking.png",
        "tracking.svg",
        "tracking_error.png",
        "gain_kp.svg",
        "gain_kd.png",
    ] {
        assert!(out.join(f).is_file(), "missing {f}");
    }
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    assert!(
        header.starts_with("t,q_ref_1,q_1,dq_ref_1,dq_1,tau_1,kp_1,kd_1,q_ref_2"),
        "{header}"
    );
    assert!(
        header.contains("p_ref_x,p_ref_y,p_ref_z,p_x,p_y,p_z,task_error"),
        "{header}"
    );
    assert_eq!(
        csv.lines().count(),
        1 + 251,
        "one row per control step from 0 to 0.25 s at 1 kHz"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for key in [
        "rms_task_error",
        "max_task_error",
        "rms_joint_error",
        "max_joint_error",
        "settling_time",
        "peak_torque",
        "control_energy",
        "run_time_s",
    ] {
        assert!(summary.get(key).is_some(), "summary.json lacks {key}");
    }
    // The resolved scenario reproduces the run byte for byte.
    let again = dir.join("again");
    let o = spw()
        .arg("simulate")
        .arg(out.join("scenario.toml"))
        .arg("--out")
        .arg(&again)
        .arg("--no-figures")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        csv,
        std::fs::read_to_string(again.join("timeseries.csv")).unwrap()
    );
    assert!(!again.join("tracking.png").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_bad_scenario_is_refused_and_leaves_no_output() {
    let dir = scratch("bad");
    let file = dir.join("bad.toml");
    std::fs::write(
        &file,
        "[controller]\nkind = \"computed_torque\"\nkd = [40.0, 40.0]\n",
    )
    .unwrap();
    let out = dir.join("run");
    let o = spw()
        .arg("simulate")
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(!o.status.success());
    let e = String::from_utf8(o.stderr).unwrap();
    assert!(e.contains("bad.toml") && e.contains("controller"), "{e}");
    assert!(!e.contains("panicked"), "{e}");
    assert!(!out.exists());
    assert_eq!(
        std::fs::read_dir(&dir).unwrap().count(),
        1,
        "no staging folder left behind"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn model_error_prints_its_table_and_writes_its_figure() {
    let dir = scratch("model-error");
    let o = spw()
        .args(["model-error", "--step", "0.01", "--out"])
        .arg(dir.join("me"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(
        text.contains("| M |") && text.contains("| c |") && text.contains("| g |"),
        "{text}"
    );
    for f in ["model_error.csv", "model_error.png", "model_error.svg"] {
        assert!(dir.join("me").join(f).is_file(), "missing {f}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn compare_writes_a_table_of_the_four_controllers() {
    let dir = scratch("compare");
    let file = dir.join("short.toml");
    std::fs::write(&file, "[sim]\nduration = 0.2\n").unwrap();
    let out = dir.join("cmp");
    let o = spw()
        .arg("compare")
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .arg("--no-figures")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut reader = csv::Reader::from_path(out.join("compare.csv")).unwrap();
    let width = reader.headers().unwrap().len();
    let rows: Vec<csv::StringRecord> = reader.records().map(Result::unwrap).collect();
    let names: Vec<&str> = rows.iter().map(|r| &r[0]).collect();
    assert_eq!(names, ["pid", "ct_pd", "fuzzy_ct_pd", "ct_pd_full"]);
    assert!(
        rows.iter().all(|r| r.len() == width),
        "every row has every column"
    );
    for sub in names {
        assert!(out.join(sub).join("timeseries.csv").is_file(), "{sub}");
    }
    let md = std::fs::read_to_string(out.join("compare.md")).unwrap();
    assert!(md.contains("e'' + K_D e' + K_P e = 0"), "{md}");
    std::fs::remove_dir_all(&dir).unwrap();
}

//! Defects of output folders (issue 9, items 1 and 8): spw replaced any
//! folder named by `--out` or `[output] dir`, and an interruption left hidden
//! staging folders behind.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::Duration;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("spw-reg-output-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A 0.05 s scenario: quick to run.
fn short_scenario(dir: &Path) -> PathBuf {
    let f = dir.join("short.toml");
    std::fs::write(&f, "[sim]\nduration = 0.05\n").unwrap();
    f
}

fn spw(cwd: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_spw"))
        .current_dir(cwd)
        .args(args)
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Everything in a folder but `keep`, by name: what a run left behind.
fn names(dir: &Path) -> Vec<String> {
    let mut n: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    n.sort();
    n
}

const FOREIGN: &str = "refusing to replace d: it is a folder that spw did not write (it has no .spw-output.json); \
     choose another --out, or pass --force to replace it and everything in it";

#[test]
fn out_deleted_a_folder_spw_did_not_write() {
    let dir = scratch("foreign");
    short_scenario(&dir);
    std::fs::create_dir(dir.join("d")).unwrap();
    std::fs::write(dir.join("d/precious.txt"), "x").unwrap();
    for cmd in [
        &["simulate", "short.toml", "--no-figures", "--out", "d"][..],
        &["compare", "short.toml", "--no-figures", "--out", "d"],
        &["model-error", "short.toml", "--step", "0.1", "--out", "d"],
        &["fuzzy", "plot", "default", "--out", "d"],
    ] {
        let o = spw(&dir, cmd);
        assert!(!o.status.success(), "{cmd:?}");
        assert_eq!(stderr(&o), format!("error: {FOREIGN}\n"), "{cmd:?}");
        assert_eq!(
            std::fs::read_to_string(dir.join("d/precious.txt")).unwrap(),
            "x"
        );
    }
    assert_eq!(names(&dir), ["d", "short.toml"], "no litter");
    // --force replaces it; then spw's own folder is replaced without --force.
    let o = spw(
        &dir,
        &[
            "simulate",
            "short.toml",
            "--no-figures",
            "--out",
            "d",
            "--force",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!dir.join("d/precious.txt").exists());
    assert!(dir.join("d/.spw-output.json").is_file());
    let o = spw(
        &dir,
        &["simulate", "short.toml", "--no-figures", "--out", "d"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn out_dot_emptied_the_current_folder() {
    let dir = scratch("cwd");
    short_scenario(&dir);
    std::fs::create_dir(dir.join("inner")).unwrap();
    let abs = dir.display().to_string();
    for (cwd, out) in [
        (dir.clone(), "."),
        (dir.clone(), abs.as_str()),
        (dir.join("inner"), ".."),
        (dir.join("inner"), "../inner"),
    ] {
        let o = spw(
            &cwd,
            &[
                "simulate",
                &format!("{abs}/short.toml"),
                "--no-figures",
                "--out",
                out,
                "--force",
            ],
        );
        assert!(!o.status.success());
        assert_eq!(
            stderr(&o),
            format!(
                "error: refusing to write the output folder {out}: it is the current folder or one of its parents, \
                 which spw never replaces; choose another --out (a new folder)\n"
            )
        );
    }
    assert_eq!(names(&dir), ["inner", "short.toml"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn out_turned_a_file_into_a_folder() {
    let dir = scratch("file");
    short_scenario(&dir);
    std::fs::write(dir.join("notes.txt"), "mine").unwrap();
    let o = spw(
        &dir,
        &[
            "simulate",
            "short.toml",
            "--no-figures",
            "--out",
            "notes.txt",
        ],
    );
    assert!(!o.status.success());
    assert_eq!(
        stderr(&o),
        "error: refusing to replace notes.txt: it is a file, and spw writes an output folder there; \
         choose another --out, or pass --force to replace the file\n"
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("notes.txt")).unwrap(),
        "mine"
    );
    assert_eq!(names(&dir), ["notes.txt", "short.toml"]);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn output_dir_in_a_scenario_file_deleted_any_folder_it_named() {
    let dir = scratch("output-dir");
    std::fs::create_dir(dir.join("d")).unwrap();
    std::fs::write(dir.join("d/precious.txt"), "x").unwrap();
    std::fs::write(
        dir.join("evil.toml"),
        "[sim]\nduration = 0.05\n[output]\ndir = \"d\"\nfigures = false\n",
    )
    .unwrap();
    let o = spw(&dir, &["simulate", "evil.toml"]);
    assert!(!o.status.success());
    assert_eq!(stderr(&o), format!("error: {FOREIGN}\n"));
    assert!(dir.join("d/precious.txt").is_file());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn sweep_and_tune_deleted_a_folder_spw_did_not_write() {
    let dir = scratch("study");
    std::fs::create_dir(dir.join("d")).unwrap();
    std::fs::write(dir.join("d/precious.txt"), "x").unwrap();
    std::fs::write(
        dir.join("study.toml"),
        "name = \"s\"\ndraws = 2\n[scenario.sim]\nduration = 0.02\n\
         [[controller]]\nlabel = \"PD\"\nkind = \"computed_torque\"\n\
         [[vary]]\npath = \"plant.platform_mass\"\ndistribution = \"uniform\"\nmin = 0.9\nmax = 1.1\nscale = \"relative\"\n\
         [tune]\niterations = 1\n[[tune.parameter]]\npath = \"controller.kp\"\nmin = 100.0\nmax = 500.0\n\
         [[tune.objective]]\nmetric = \"rms_task_error\"\nstatistic = \"mean\"\n",
    )
    .unwrap();
    for cmd in [
        &["sweep", "study.toml", "--no-figures", "--out", "d"][..],
        &["tune", "study.toml", "--no-figures", "--out", "d"],
    ] {
        let o = spw(&dir, cmd);
        assert!(!o.status.success(), "{cmd:?}");
        assert_eq!(stderr(&o), format!("error: {FOREIGN}\n"), "{cmd:?}");
    }
    assert!(dir.join("d/precious.txt").is_file());
    assert_eq!(names(&dir), ["d", "study.toml"], "no partial folder either");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Sends `signal` to a running `spw` after `delay`, then waits for it.
fn interrupt(cwd: &Path, args: &[&str], signal: &str, delay: Duration) -> std::process::ExitStatus {
    let mut child = Command::new(env!("CARGO_BIN_EXE_spw"))
        .current_dir(cwd)
        .args(args)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    std::thread::sleep(delay);
    let _ = Command::new("kill")
        .args([&format!("-{signal}"), &child.id().to_string()])
        .status();
    child.wait().unwrap()
}

/// The files of a completed run folder.
fn complete_run(dir: &Path) -> bool {
    ["scenario.toml", "timeseries.csv", "summary.json"]
        .iter()
        .all(|f| dir.join(f).is_file())
}

#[test]
fn an_interrupted_simulate_or_compare_left_staging_folders_behind() {
    let dir = scratch("kill");
    std::fs::write(dir.join("run.toml"), "[sim]\nduration = 0.5\n").unwrap();
    // A first complete output, which every interruption must leave intact
    // or replace by a complete one.
    let o = spw(&dir, &["simulate", "run.toml", "--out", "sim"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = spw(
        &dir,
        &["compare", "run.toml", "--no-figures", "--out", "cmp"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    // Moments spread over the run and the writing of its files (seeded by
    // the process id: different each time the suite runs).
    let mut x = std::process::id() as u64 | 1;
    for trial in 0..9 {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        let delay = Duration::from_millis(20 + x % 700);
        let signal = ["INT", "TERM", "KILL"][trial % 3];
        let cmd: &[&str] = if trial % 2 == 0 {
            &["simulate", "run.toml", "--out", "sim"]
        } else {
            &["compare", "run.toml", "--no-figures", "--out", "cmp"]
        };
        let status = interrupt(&dir, cmd, signal, delay);
        if signal != "KILL" && !status.success() {
            assert_eq!(status.code(), Some(130), "{signal} after {delay:?}");
        }
        // The next start in that folder sweeps what a SIGKILL left.
        let o = spw(
            &dir,
            &["simulate", "run.toml", "--no-figures", "--out", "probe"],
        );
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(complete_run(&dir.join("sim")), "{signal} after {delay:?}");
        for out in ["sim", "cmp"] {
            assert!(dir.join(out).join(".spw-output.json").is_file(), "{out}");
        }
        assert!(dir.join("cmp/compare.md").is_file());
        for sub in ["pid", "ct_pd", "fuzzy_ct_pd", "ct_pd_full"] {
            assert!(
                complete_run(&dir.join("cmp").join(sub)),
                "{signal} after {delay:?}: {sub}"
            );
        }
        assert_eq!(
            names(&dir),
            ["cmp", "probe", "run.toml", "sim"],
            "{signal} after {delay:?}: litter"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

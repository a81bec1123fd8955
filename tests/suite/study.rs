//! Studies: a study without variation is exactly `Scenario::run`; draws
//! depend on the seed and the run index only (not on threads or on which
//! runs are run); shards merge into exactly the whole study; an interrupted
//! study resumes into exactly the uninterrupted output; failures and
//! saturation are counted; tuning evaluates the objective it states; bad
//! study files are errors that name what is wrong.
//!
//! Runs are short (0.2 s of the paper's experiment at RK4 1e-3 s) so that
//! the file runs in seconds.

use std::fs;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use spw::report::plot::percentile;
use spw::scenario::Scenario;
use spw::study::run::{execute, in_pool, partial_dir, record, run_all};
use spw::study::{Status, Study, Subset, SweepOptions, merge, sweep, tune};

/// A fresh, empty folder for one test.
fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("spw-study-{}-{name}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

/// Short runs of the paper's experiment under computed-torque PD (whatever the
/// default controller is): the prefix of every study here.
const SHORT: &str = r#"
[scenario.controller]
kind = "computed_torque"

[scenario.sim]
duration = 0.2
initial_offset = [0.01, -0.01, 0.005]

[scenario.sim.integrator]
kind = "rk4"
step = 0.001
"#;

fn study(text: &str) -> Study {
    Study::from_toml_str(text, Path::new("."), Some("test")).unwrap()
}

fn study_error(text: &str) -> String {
    match Study::from_toml_str(text, Path::new("."), Some("test")) {
        Ok(_) => panic!("accepted a bad study:\n{text}"),
        Err(e) => format!("{e:#}"),
    }
}

/// A Monte Carlo study of two controllers under mass, payload, offset and noise draws.
fn monte_carlo(draws: usize) -> String {
    format!(
        r#"
name = "mc"
seed = 11
draws = {draws}
{SHORT}
[scenario.sim.sensors]
angle_noise = 1e-4

[[controller]]
label = "PD"
kind = "computed_torque"

[[controller]]
label = "stiff PD"
kind = "computed_torque"
kp = 900
kd = 60

[[vary]]
path = "plant.platform_mass"
distribution = "uniform"
min = 0.8
max = 1.2
scale = "relative"

[[vary]]
path = "plant.payload_mass"
distribution = "uniform"
min = 0.0
max = 0.5
scale = "relative"
relative_to = "mechanism.platform_mass"

[[vary]]
path = "sim.initial_offset"
distribution = "normal"
mean = 1.0
std = 0.3
lower = 0.5
upper = 1.5
scale = "relative"

[[vary]]
path = "plant.friction.viscous"
distribution = "lognormal"
median = 1e-3
sigma = 0.5
elements = "same"
"#
    )
}

/// Every file of an output folder but `timing.csv` (wall-clock times), by name.
fn output_files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files: Vec<(String, Vec<u8>)> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap())
        .filter(|e| e.file_type().unwrap().is_file())
        .map(|e| {
            (
                e.file_name().to_string_lossy().into_owned(),
                fs::read(e.path()).unwrap(),
            )
        })
        // The manifest names the command that wrote the folder (sweep, or sweep merge).
        .filter(|(n, _)| n != "timing.csv" && n != ".spw-output.json")
        .collect();
    files.sort();
    files
}

fn assert_same_output(a: &Path, b: &Path) {
    let (fa, fb) = (output_files(a), output_files(b));
    let names = |f: &[(String, Vec<u8>)]| f.iter().map(|(n, _)| n.clone()).collect::<Vec<_>>();
    assert_eq!(
        names(&fa),
        names(&fb),
        "{} and {} hold different files",
        a.display(),
        b.display()
    );
    for ((name, x), (_, y)) in fa.iter().zip(&fb) {
        assert!(
            x == y,
            "{name} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
}

fn no_figures<'a>() -> SweepOptions<'a> {
    SweepOptions {
        figures: false,
        threads: Some(2),
        ..SweepOptions::default()
    }
}

#[test]
fn a_study_without_variation_is_exactly_the_scenario_run() {
    let dir = temp_dir("nominal");
    fs::write(
        dir.join("base.toml"),
        "name = \"short\"\n[sim]\nduration = 0.2\n[sim.integrator]\nkind = \"rk4\"\nstep = 0.001\n\
         [sim.sensors]\nangle_noise = 2e-4\nseed = 5\n",
    )
    .unwrap();
    fs::write(dir.join("study.toml"), "base = \"base.toml\"\n").unwrap();
    let scenario = Scenario::from_file(&dir.join("base.toml")).unwrap();
    let direct = scenario.run(&mut |_| {}).unwrap();
    let s = Study::from_file(&dir.join("study.toml")).unwrap();
    assert_eq!(s.run_count(), 1);
    assert_eq!(s.name, "study");
    let (p, out) = execute(&s, 0).unwrap();
    // The noise seed is the scenario's own: a study without draws changes nothing.
    assert_eq!(p.scenario.sim.sensors.seed, 5);
    let mut m = out.metrics.clone();
    m.run_time_s = direct.metrics.run_time_s;
    assert_eq!(m, direct.metrics);
    assert_eq!(out.result.rows, direct.result.rows);
    assert_eq!(out.controller, direct.controller);

    // Through the output folder: the row holds the same numbers, to the bit.
    let res = sweep(&s, &dir.join("out"), &no_figures()).unwrap();
    assert_eq!(res.records.len(), 1);
    let mut r = res.records[0].clone();
    r.metrics.run_time_s = direct.metrics.run_time_s;
    assert_eq!(r.metrics, direct.metrics);
    let csv = fs::read_to_string(dir.join("out/runs.csv")).unwrap();
    let row = csv.lines().nth(1).unwrap();
    assert!(
        row.contains(&format!(",{:?},", direct.metrics.rms_task_error)),
        "{row}"
    );
    assert_eq!(
        fs::read_to_string(dir.join("out/scenario.toml")).unwrap(),
        scenario.to_toml_string().unwrap()
    );

    // A [[controller]] that only restates the base's controller changes nothing either.
    let restated = format!(
        "base = \"base.toml\"\n[[controller]]\nlabel = \"same\"\nkind = \"{}\"\n",
        scenario.controller.kind()
    );
    let s = Study::from_toml_str(&restated, &dir, None).unwrap();
    let (_, out) = execute(&s, 0).unwrap();
    assert_eq!(out.result.rows, direct.result.rows);
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_controller_of_another_kind_replaces_the_base_one_and_of_the_same_kind_amends_it() {
    let s = study(&format!(
        "{SHORT}\n[[controller]]\nlabel = \"PID\"\nkind = \"pid\"\n\n[[controller]]\nlabel = \"soft\"\nkp = 100\n"
    ));
    let pid = &s.controllers[0].table;
    assert_eq!(pid["kind"].as_str(), Some("pid"));
    let pid_keys: Vec<&String> = pid.keys().collect();
    let fresh = Scenario::from_toml_str("[controller]\nkind = \"pid\"\n", Path::new(".")).unwrap();
    let fresh = fresh.resolved_table().unwrap()["controller"]
        .as_table()
        .unwrap()
        .clone();
    assert_eq!(pid_keys, fresh.keys().collect::<Vec<_>>());
    // The same kind: only the given key changes.
    let soft = &s.controllers[1].table;
    assert_eq!(soft["kind"].as_str(), Some("computed_torque"));
    assert_eq!(soft["kp"].as_array().unwrap()[0].as_float(), Some(100.0));
    assert_eq!(soft["kd"].as_array().unwrap()[0].as_float(), Some(40.0));
    assert_eq!(s.controllers[1].name, "CT-PD");
}

#[test]
fn draws_depend_on_the_seed_and_the_run_index_only() {
    let s = study(&monte_carlo(5));
    assert_eq!(s.run_count(), 10);
    let all: Vec<usize> = (0..s.run_count()).collect();
    let one = in_pool(Some(1), || run_all(&s, &all, &|_, _, _| Ok(())))
        .unwrap()
        .unwrap();
    let two = in_pool(Some(2), || run_all(&s, &all, &|_, _, _| Ok(())))
        .unwrap()
        .unwrap();
    let untimed = |mut v: Vec<spw::study::RunRecord>| {
        for r in &mut v {
            r.metrics.run_time_s = 0.0;
        }
        v
    };
    let (one, two) = (untimed(one), untimed(two));
    assert_eq!(one, two);
    // Runs 7 and 3 alone, in that order, are the same runs.
    for k in [7, 3] {
        let (p, out) = execute(&s, k).unwrap();
        let mut r = record(&p, &out);
        r.metrics.run_time_s = 0.0;
        assert_eq!(r, one[k]);
    }
    // Both controllers of a draw meet the same plant (common random numbers),
    // and the draws differ from each other.
    for d in 0..5 {
        assert_eq!(one[2 * d].varied, one[2 * d + 1].varied);
        assert_eq!(one[2 * d].seed, one[2 * d + 1].seed);
    }
    assert_ne!(one[0].varied, one[2].varied);
    // The draws respect their distributions: masses within +-20 %, payloads
    // within 0..50 % of the platform mass, offsets within their bounds, one
    // viscous coefficient for the three joints.
    for r in &one {
        let v = &r.varied;
        assert!((0.04..0.06).contains(&v[0]), "{v:?}");
        assert!((0.0..0.025).contains(&v[1]), "{v:?}");
        let base = [0.01, -0.01, 0.005];
        for i in 0..3 {
            let f = v[2 + i] / base[i];
            assert!((0.5..=1.5).contains(&f), "{v:?}");
        }
        assert!(v[5] > 0.0 && v[5] == v[6] && v[6] == v[7], "{v:?}");
    }
    // A different seed, different draws.
    let other = study(&monte_carlo(5).replace("seed = 11", "seed = 12"));
    assert_ne!(execute(&other, 0).unwrap().0.varied, one[0].varied);
    // The noise seed follows the draw: each draw's sensors differ.
    let (p0, _) = execute(&s, 0).unwrap();
    let (p1, _) = execute(&s, 2).unwrap();
    assert_ne!(p0.scenario.sim.sensors.seed, p1.scenario.sim.sensors.seed);
}

#[test]
fn merged_shards_are_exactly_the_whole_study() {
    let dir = temp_dir("shards");
    let s = study(&format!(
        "{}\n[[grid]]\npath = \"controller.kd\"\nvalues = [30, 50]\n",
        monte_carlo(3)
    ));
    assert_eq!(s.run_count(), 12);
    let opts = |subset| SweepOptions {
        subset,
        threads: Some(2),
        ..SweepOptions::default()
    };
    let whole = sweep(&s, &dir.join("whole"), &opts(Subset::All)).unwrap();
    assert_eq!(whole.records.len(), 12);
    assert!(!whole.written.figures.is_empty());
    let mut parts = Vec::new();
    for k in [3, 1, 2] {
        let p = dir.join(format!("part{k}"));
        let r = sweep(&s, &p, &opts(Subset::Shard { index: k, count: 3 })).unwrap();
        assert_eq!(r.records.len(), 4);
        assert!(r.records.iter().all(|x| x.run % 3 == k - 1));
        parts.push(p);
    }
    let merged = merge(&parts, &dir.join("merged"), true).unwrap();
    assert_eq!(merged.records.len(), 12);
    assert_same_output(&dir.join("whole"), &dir.join("merged"));
    // The timing rows are there too, one per run, in run order.
    let timing = fs::read_to_string(dir.join("merged/timing.csv")).unwrap();
    let runs: Vec<usize> = timing
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(runs, (0..12).collect::<Vec<_>>());

    // Overlapping or incomplete parts, or parts of different studies, do not merge.
    let e = merge(
        &[parts[0].clone(), parts[0].clone()],
        &dir.join("bad"),
        false,
    )
    .err()
    .unwrap();
    assert!(format!("{e:#}").contains("overlap"), "{e:#}");
    let e = merge(&parts[..2], &dir.join("bad"), false).err().unwrap();
    assert!(format!("{e:#}").contains("missing"), "{e:#}");
    let other = study(&monte_carlo(3).replace("seed = 11", "seed = 3"));
    sweep(&other, &dir.join("other"), &no_figures()).unwrap();
    let e = merge(
        &[parts[0].clone(), dir.join("other")],
        &dir.join("bad"),
        false,
    )
    .err()
    .unwrap();
    assert!(format!("{e:#}").contains("different studies"), "{e:#}");
    assert!(!dir.join("bad").exists());
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn an_interrupted_study_resumes_into_the_uninterrupted_output() {
    let dir = temp_dir("resume");
    let s = study(&monte_carlo(4));
    let whole = dir.join("whole");
    sweep(&s, &whole, &no_figures()).unwrap();

    let target = dir.join("resumed");
    let finished = AtomicUsize::new(0);
    let stop_after_three = |_: &spw::study::PlannedRun, _: &spw::scenario::RunOutput, _: &Path| {
        if finished.fetch_add(1, Ordering::SeqCst) + 1 >= 3 {
            return Err(spw::Error::InvalidInput("interrupted".into()));
        }
        Ok(())
    };
    let e = sweep(
        &s,
        &target,
        &SweepOptions {
            on_run: Some(&stop_after_three),
            ..no_figures()
        },
    )
    .err()
    .unwrap();
    assert!(format!("{e:#}").contains("interrupted"));
    assert!(!target.exists(), "no output before the study is complete");
    let partial = partial_dir(&target).unwrap();
    let journal = partial.join("journal.csv");
    let lines = fs::read_to_string(&journal).unwrap().lines().count();
    assert!(lines >= 4, "header and at least three runs: {lines} lines");
    // An interruption in the middle of a write leaves a line cut short.
    let mut f = fs::OpenOptions::new().append(true).open(&journal).unwrap();
    std::io::Write::write_all(&mut f, b"7,3,0,stiff PD,12345,0.05").unwrap();
    drop(f);

    // Another study, or another selection, does not take over the partial output.
    let other = study(&monte_carlo(4).replace("seed = 11", "seed = 2"));
    let e = sweep(&other, &target, &no_figures()).err().unwrap();
    assert!(format!("{e:#}").contains("another study"), "{e:#}");
    let e = sweep(
        &s,
        &target,
        &SweepOptions {
            subset: Subset::Shard { index: 1, count: 2 },
            ..no_figures()
        },
    )
    .err()
    .unwrap();
    assert!(format!("{e:#}").contains("another selection"), "{e:#}");

    let r = sweep(&s, &target, &no_figures()).unwrap();
    assert!(
        r.resumed >= 3 && r.resumed + r.ran == 8,
        "{} + {}",
        r.resumed,
        r.ran
    );
    assert!(!partial.exists());
    assert_same_output(&whole, &target);
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn failures_and_saturation_are_counted_with_their_reasons() {
    let s = study(&format!(
        r#"{SHORT}
[[grid]]
path = "sim.max_joint_rate"
values = [1000.0, 0.05]

[[grid]]
path = "sim.torque_limit"
values = [2.0, 0.02]
"#
    ));
    let all: Vec<usize> = (0..s.run_count()).collect();
    let records = run_all(&s, &all, &|_, _, _| Ok(())).unwrap();
    let m = spw::study::Manifest::of(&s).unwrap();
    let sum = spw::study::Summary::of(&m, &records);
    assert_eq!(sum.cases.len(), 4);
    // Grid point g = i * 2 + j with i the max_joint_rate index, j the torque limit's.
    let case = |i: usize, j: usize| &sum.cases[i * 2 + j];
    assert_eq!(case(0, 0).failures.total(), 0);
    assert_eq!(case(0, 0).saturated, 0);
    assert_eq!(case(0, 1).failures.total(), 0);
    assert_eq!(case(0, 1).saturated, 1);
    for j in 0..2 {
        let c = case(1, j);
        assert_eq!(c.failures.diverged, 1, "{c:?}");
        assert_eq!(c.completed, 0);
        assert!(
            c.reasons[0]
                .message
                .contains("passed sim.max_joint_rate = 0.05 rad/s"),
            "{:?}",
            c.reasons
        );
        assert!(c.metrics["rms_task_error"].p50.is_none());
    }
    assert_eq!(
        records[2].status,
        Status::Stopped(spw::sim::Failure::Diverged)
    );
    let md = spw::study::summary::markdown(&m, &sum);
    assert!(
        md.contains("| max_joint_rate = 0.05, torque_limit = 2.0 | 1 | 0 | 1 |"),
        "{md}"
    );
}

#[test]
fn a_two_parameter_grid_gets_heat_maps_of_each_controller() {
    let dir = temp_dir("grid");
    let s = study(&format!(
        r#"name = "gains"
draws = 2
{SHORT}
[[vary]]
path = "plant.platform_mass"
distribution = "uniform"
min = 0.9
max = 1.1
scale = "relative"

[[grid]]
path = "controller.kp"
values = [800.0, 200.0, 400.0]

[[grid]]
path = "controller.kd"
min = 20.0
max = 80.0
count = 2
spacing = "log"

[report]
metrics = ["rms_task_error"]
"#
    ));
    assert_eq!(s.grid_size(), 6);
    let r = sweep(
        &s,
        &dir.join("out"),
        &SweepOptions {
            threads: Some(2),
            ..SweepOptions::default()
        },
    )
    .unwrap();
    let stem = format!(
        "heatmap_rms_task_error_{}",
        spw::study::figures::slug(&s.controllers[0].label)
    );
    assert!(r.written.figures.contains(&stem), "{:?}", r.written.figures);
    for ext in ["png", "svg"] {
        assert!(dir.join(format!("out/{stem}.{ext}")).exists());
        assert!(dir.join(format!("out/dist_rms_task_error.{ext}")).exists());
    }
    // The grid's log range, and the runs at kp = 200, kd = 80.
    let kd: Vec<f64> = s.grid[1]
        .values
        .iter()
        .map(|v| v.as_float().unwrap())
        .collect();
    assert!(
        kd.len() == 2 && (kd[0] - 20.0).abs() < 1e-12 && (kd[1] - 80.0).abs() < 1e-12,
        "{kd:?}"
    );
    let at: Vec<&spw::study::RunRecord> = r.records.iter().filter(|x| x.grid_point == 3).collect();
    assert_eq!(at.len(), 2);
    let (p, _) = execute(&s, at[0].run).unwrap();
    let ctl = p.scenario.resolved_table().unwrap()["controller"].clone();
    assert_eq!(
        ctl.get("kp").unwrap().as_array().unwrap()[0].as_float(),
        Some(200.0)
    );
    assert!(
        (ctl.get("kd").unwrap().as_array().unwrap()[0]
            .as_float()
            .unwrap()
            - 80.0)
            .abs()
            < 1e-12
    );
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn tuning_minimises_the_objective_it_states() {
    let text = format!(
        r#"name = "tune"
draws = 3
{SHORT}
[[vary]]
path = "plant.platform_mass"
distribution = "uniform"
min = 0.8
max = 1.2
scale = "relative"

[tune]
iterations = 6

[[tune.parameter]]
path = "controller.kp"
min = 100.0
max = 3000.0
log = true
start = 300.0

[[tune.parameter]]
path = "controller.kd"
min = 10.0
max = 120.0

[[tune.objective]]
metric = "rms_task_error"
statistic = "p95"
weight = 1000.0

[[tune.objective]]
metric = "control_energy"
statistic = "mean"
weight = 0.5
"#
    );
    let s = study(&text);
    let r = tune(&s, None, Some(2), None).unwrap();
    let first = &r.evaluations[0];
    // The first evaluation is the start (kd = the scenario's).
    assert!(
        (first.values[0] - 300.0).abs() < 1e-9 && (first.values[1] - 40.0).abs() < 1e-9,
        "{:?}",
        first.values
    );
    // Its objective is the stated formula over the study's draws, as a sweep runs them.
    let swept = study(&format!(
        "{}\n[[grid]]\npath = \"controller.kp\"\nvalues = [300.0]\n",
        text.split("[tune]").next().unwrap()
    ));
    let all: Vec<usize> = (0..swept.run_count()).collect();
    let records = run_all(&swept, &all, &|_, _, _| Ok(())).unwrap();
    let mut rms: Vec<f64> = records.iter().map(|x| x.metrics.rms_task_error).collect();
    rms.sort_by(f64::total_cmp);
    let energy: f64 = records
        .iter()
        .map(|x| x.metrics.control_energy)
        .sum::<f64>()
        / 3.0;
    let expected = 1000.0 * percentile(&rms, 95.0) + 0.5 * energy;
    assert!(
        (first.objective - expected).abs() <= 1e-12 * expected,
        "{} vs {expected}",
        first.objective
    );
    // The search improved on the start within bounds, and reports its best.
    let best = &r.evaluations[r.best];
    assert!(best.objective < first.objective);
    // tune.json names the best by the index it was printed with.
    let json = serde_json::to_value(&r).unwrap();
    assert_eq!(
        json["best_evaluation"].as_u64().unwrap() as usize,
        best.index
    );
    assert!(json.get("best").is_none());
    assert!(
        r.evaluations
            .iter()
            .all(|e| (100.0..=3000.0).contains(&e.values[0])
                && (10.0..=120.0).contains(&e.values[1]))
    );
    assert_eq!(*r.best_so_far().last().unwrap(), best.objective);
    // The snippet is a scenario with the best gains.
    let snippet = r.snippet(&s).unwrap();
    let tuned = Scenario::from_toml_str(&snippet, Path::new(".")).unwrap();
    let t = tuned.resolved_table().unwrap();
    let kp = t["controller"]["kp"].as_array().unwrap()[0]
        .as_float()
        .unwrap();
    assert_eq!(kp, best.values[0]);
    assert!(r.history_csv().lines().count() == r.evaluations.len() + 1);
    // Particle swarm, seeded by the study: the same search twice.
    let pso = study(&text.replace(
        "iterations = 6",
        "iterations = 2\nmethod = \"particle_swarm\"\nparticles = 3",
    ));
    let a = tune(&pso, None, Some(2), None).unwrap();
    let b = tune(&pso, None, Some(1), None).unwrap();
    assert_eq!(a.evaluations, b.evaluations);
    assert_eq!(a.evaluations.len(), 9);
}

#[test]
fn bad_study_files_are_errors_that_name_the_problem() {
    let cases: &[(&str, &str)] = &[
        (
            "draws = 2\n[[vary]]\npath = \"plant.friction.viscos\"\ndistribution = \"uniform\"\nmin = 0\nmax = 1\n",
            "unknown parameter `plant.friction.viscos`",
        ),
        (
            "draws = 2\n[[vary]]\npath = \"plant.platform_mas\"\ndistribution = \"uniform\"\nmin = 0\nmax = 1\n",
            "platform_mass",
        ),
        (
            "draws = 2\n[[vary]]\npath = \"plant.platform_mass\"\ndistribution = \"normal\"\nmean = 1\nstd = 0.1\nlower = 1.2\nupper = 1.1\nscale = \"relative\"\n",
            "lower < upper",
        ),
        (
            "draws = 2\n[[vary]]\npath = \"plant.platform_mass\"\ndistribution = \"uniform\"\nmin = 1.2\nmax = 0.8\n",
            "min < max",
        ),
        (
            "draws = 2\n[[vary]]\npath = \"plant.platform_mass\"\ndistribution = \"normal\"\nmean = 1\nstd = 0.01\nlower = 2\nscale = \"relative\"\n",
            "lower bound 2",
        ),
        (
            "draws = 2\n[[vary]]\npath = \"plant.platform_mass\"\ndistribution = \"gamma\"\n",
            "unknown distribution \"gamma\"",
        ),
        (
            "draws = 2\n[[vary]]\npath = \"plant.platform_mass\"\ndistribution = \"lognormal\"\nsigma = 0.1\n",
            "`mu` or `median`",
        ),
        (
            "draws = 2\n[[vary]]\npath = \"plant.payload_mass\"\ndistribution = \"uniform\"\nmin = 0\nmax = 0.5\nscale = \"relative\"\n",
            "which is zero",
        ),
        (
            "[[vary]]\npath = \"plant.platform_mass\"\ndistribution = \"uniform\"\nmin = 0\nmax = 1\n",
            "needs `draws = N`",
        ),
        (
            "[[grid]]\npath = \"controller.kp\"\nvalues = []\n",
            "[[grid]] 1 (`controller.kp`): the grid is empty",
        ),
        (
            "[[grid]]\npath = \"controller.kq\"\nvalues = [1.0]\n",
            "unknown parameter `controller.kq`",
        ),
        (
            "[[grid]]\npath = \"controller.kp\"\nvalues = [1.0, 1.0]\n",
            "listed twice",
        ),
        (
            "[[grid]]\npath = \"controller.kp\"\nvalues = [-5.0]\n",
            "value -5.0 does not make a valid scenario",
        ),
        (
            "[[grid]]\npath = \"controller.kind\"\nvalues = [\"pid\"]\n",
            "[[controller]]",
        ),
        (
            "[[controller]]\nkind = \"pid\"\n[[controller]]\nkind = \"pid\"\nkp = 10\n",
            "both labelled `pid`",
        ),
        ("[[controller]]\nkind = \"bang_bang\"\n", "[[controller]] 1"),
        ("draws = 0\n", "draws = 0"),
        ("sed = 3\n", "unknown field `sed`"),
        ("[report]\nmetrics = [\"rms\"]\n", "unknown metric \"rms\""),
        ("[scenario.plant]\nplatform_mass = -1.0\n", "[scenario]"),
        (
            "[tune]\n[[tune.objective]]\nmetric = \"rms_task_error\"\nstatistic = \"p95\"\n",
            "nothing to tune",
        ),
        (
            "[tune]\n[[tune.parameter]]\npath = \"controller.kp\"\nmin = 500\nmax = 900\n[[tune.objective]]\nmetric = \"rms_task_error\"\nstatistic = \"p95\"\n",
            "outside [min, max]",
        ),
        (
            "[tune]\n[[tune.parameter]]\npath = \"controller.kp\"\nmin = 100\nmax = 900\n[[tune.objective]]\nmetric = \"rms_task_error\"\nstatistic = \"q95\"\n",
            "statistic \"q95\"",
        ),
    ];
    for (text, expected) in cases {
        // On computed-torque PD, whatever the default controller is.
        let text = &format!("{text}\n[scenario.controller]\nkind = \"computed_torque\"\n");
        let e = study_error(text);
        assert!(
            e.contains(expected),
            "expected {expected:?} in the error for\n{text}\ngot: {e}"
        );
    }
    // A file names itself.
    let dir = temp_dir("bad");
    fs::write(
        dir.join("broken.toml"),
        "[[grid]]\npath = \"sim.nope\"\nvalues = [1]\n",
    )
    .unwrap();
    let e = format!(
        "{:#}",
        Study::from_file(&dir.join("broken.toml")).err().unwrap()
    );
    assert!(e.contains("broken.toml") && e.contains("`sim.nope`"), "{e}");
    fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn run_lists_and_shards_select_the_right_runs() {
    assert_eq!(
        Subset::parse_runs("17, 3,5-7,5").unwrap(),
        Subset::Runs(vec![3, 5, 6, 7, 17])
    );
    assert!(Subset::parse_runs("4-2").is_err());
    assert!(Subset::parse_runs("x").is_err());
    assert!(Subset::Runs(vec![3, 40]).indices(40).is_err());
    assert_eq!(
        Subset::parse_shard("2/3").unwrap().indices(8).unwrap(),
        vec![1, 4, 7]
    );
    for bad in ["0/3", "4/3", "3", "a/b"] {
        assert!(Subset::parse_shard(bad).is_err(), "{bad}");
    }
    // The shards of a study partition it.
    let mut all: Vec<usize> = (1..=4)
        .flat_map(|k| Subset::Shard { index: k, count: 4 }.indices(10).unwrap())
        .collect();
    all.sort_unstable();
    assert_eq!(all, (0..10).collect::<Vec<_>>());
}

#[test]
fn the_command_line_runs_a_study_and_keeps_the_logs_of_listed_runs() {
    let dir = temp_dir("cli");
    let file = dir.join("mini.toml");
    fs::write(&file, monte_carlo(2)).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_spw"))
        .args([
            "sweep",
            file.to_str().unwrap(),
            "--runs",
            "1,2",
            "--no-figures",
            "--out",
        ])
        .arg(dir.join("out"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("2 of 4 runs"), "{stdout}");
    for k in [1, 2] {
        assert!(dir.join(format!("out/run-{k}/timeseries.csv")).exists());
    }
    assert_eq!(
        fs::read_to_string(dir.join("out/runs.csv"))
            .unwrap()
            .lines()
            .count(),
        3
    );
    // A bad file: an error naming it and the parameter, no output.
    fs::write(&file, "draws = 2\n[[vary]]\npath = \"plant.mass\"\ndistribution = \"uniform\"\nmin = 0\nmax = 1\n").unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_spw"))
        .args(["sweep", file.to_str().unwrap(), "--out"])
        .arg(dir.join("bad"))
        .output()
        .unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("mini.toml") && stderr.contains("`plant.mass`"),
        "{stderr}"
    );
    assert!(!dir.join("bad").exists());
    fs::remove_dir_all(&dir).unwrap();
}

/// Whether this build knows the fuzzy controller (the paper's; merged separately).
fn fuzzy_known() -> bool {
    Scenario::from_toml_str(
        "[controller]\nkind = \"fuzzy_computed_torque\"\n",
        Path::new("."),
    )
    .is_ok()
}

#[test]
fn the_shipped_studies_are_valid() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("studies");
    let mut n = 0;
    for entry in fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        n += 1;
        let text = fs::read_to_string(&path).unwrap();
        match Study::from_file(&path) {
            Ok(s) => assert!(s.run_count() >= 1),
            // A study of the fuzzy controller waits for it.
            Err(e) if !fuzzy_known() && text.contains("fuzzy_computed_torque") => {
                let e = format!("{e:#}");
                assert!(
                    e.contains("fuzzy_computed_torque"),
                    "{}: {e}",
                    path.display()
                );
            }
            Err(e) => panic!("{}: {e:#}", path.display()),
        }
    }
    assert!(n >= 2, "the studies folder has {n} studies");
}

/// `spw bench integrators` on a short run: RK4 is fourth order against the
/// reference (halving the step divides the error by about 16), the errors
/// sit above the reference's own uncertainty, the work counters are those
/// of the settings, and the figure and the table are written.
#[test]
fn the_work_precision_study_orders_rk4_and_writes_its_figure() {
    use spw::sim::IntegratorConfig;
    use spw::study::bench::{Method, default_methods, work_precision};
    let scenario = Scenario::from_toml_str("[sim]\nduration = 0.5\n", Path::new(".")).unwrap();
    let methods: Vec<Method> = default_methods(1e-3)
        .into_iter()
        .filter(|m| {
            matches!(m.config, IntegratorConfig::Rk4 { step } if step >= 4.9e-4)
                || matches!(m.config, IntegratorConfig::DormandPrince { rtol, .. } if rtol == 1e-8)
        })
        .collect();
    assert_eq!(methods.len(), 3);
    let mut seen = Vec::new();
    let study = work_precision(&scenario, &methods, 1, &mut |l| seen.push(l.to_string())).unwrap();
    assert_eq!(
        seen.len(),
        5,
        "reference, its check, three settings: {seen:?}"
    );
    assert_eq!(study.rows, 501);
    let (one, two) = (&study.points[0], &study.points[1]);
    assert_eq!((one.steps, one.evaluations), (500, 2000));
    assert_eq!((two.steps, two.evaluations), (1000, 4000));
    let ratio = one.max_error / two.max_error;
    assert!(
        (8.0..32.0).contains(&ratio),
        "RK4 error ratio {ratio} for half the step"
    );
    let (end, worst) = study.reference_uncertainty;
    assert!(end <= worst && worst < 1e-13, "{end:e}, {worst:e}");
    assert!(two.max_error > 10.0 * worst);
    assert!(
        study
            .points
            .iter()
            .all(|p| p.wall_time > 0.0 && p.final_error <= p.max_error)
    );
    let dir = temp_dir("work-precision");
    study.write(&dir).unwrap();
    for f in [
        "work_precision.png",
        "work_precision.svg",
        "work_precision.md",
    ] {
        assert!(fs::metadata(dir.join(f)).unwrap().len() > 100, "{f}");
    }
    let table = fs::read_to_string(dir.join("work_precision.md")).unwrap();
    assert!(
        table.contains("| RK4, step 0.001 s (1 per period) |"),
        "{table}"
    );
    fs::remove_dir_all(&dir).unwrap();
    let e = work_precision(&scenario, &methods, 101, &mut |_| {}).unwrap_err();
    assert!(e.to_string().contains("repeats"), "{e}");
}

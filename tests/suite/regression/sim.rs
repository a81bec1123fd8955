//! Defects of the closed loop: sizes a user controls that aborted or hung
//! the process, a run longer than its reference that skipped the pre-run
//! check, and a diverging loop reported as an overflow.

use std::path::Path;

use spw::scenario::Scenario;
use spw::sim::{Failure, Outcome};

fn scenario(toml: &str) -> spw::Result<Scenario> {
    Scenario::from_toml_str(toml, Path::new("."))
}

/// The error of a scenario that parses but cannot start.
fn run_error(toml: &str) -> String {
    match scenario(toml).unwrap().run(&mut |_| {}) {
        Ok(_) => panic!("the run started"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn huge_sim_duration_aborted_the_process_allocating_the_log() {
    // 1e9 s at 1 kHz asked for 288 PB of log and died with SIGABRT.
    let e = scenario("[sim]\nduration = 1e9\n")
        .err()
        .unwrap()
        .to_string();
    assert_eq!(
        e,
        "invalid value for `sim.duration x sim.control_rate`: 1e9 s x 1000 Hz = 1e12 control steps \
         (at most 1e6: the log keeps one row per step; shorten the run or lower the control rate)"
    );
}

#[test]
fn huge_control_rate_aborted_the_process_allocating_the_log() {
    // Without `sim.duration` the trajectory's 5 s count.
    assert_eq!(
        run_error("[sim]\ncontrol_rate = 1e12\n"),
        "invalid value for `sim.duration x sim.control_rate`: 5 s x 1e12 Hz = 5e12 control steps \
         (at most 1e6: the log keeps one row per step; shorten the run or lower the control rate)"
    );
}

#[test]
fn huge_control_rate_in_a_sweep_killed_the_whole_study() {
    // A grid value past the bound is refused when the study is read, with
    // the run it belongs to, before any run starts or anything is allocated.
    let dir = std::env::temp_dir().join(format!("spw-regression-sim-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("study.toml");
    std::fs::write(
        &file,
        "[[grid]]\npath = \"sim.control_rate\"\nvalues = [1000, 1e12]\n",
    )
    .unwrap();
    let Err(e) = spw::study::Study::from_file(&file) else {
        panic!("the study is accepted");
    };
    std::fs::remove_dir_all(&dir).unwrap();
    assert_eq!(
        format!("{e:#}"),
        format!(
            "study {}: [[grid]] 1 (`sim.control_rate`): value 1000000000000.0 does not make a \
             valid scenario: invalid value for `sim.duration x sim.control_rate`: 5 s x 1e12 Hz = \
             5e12 control steps (at most 1e6: the log keeps one row per step; shorten the run or \
             lower the control rate)",
            file.display()
        )
    );
}

#[test]
fn tiny_integrator_step_hung_the_run_silently() {
    // ceil(period / step) saturated to usize::MAX steps per control period.
    let e = scenario("[sim.integrator]\nstep = 1e-300\n")
        .err()
        .unwrap()
        .to_string();
    assert_eq!(
        e,
        "invalid value for `sim.integrator.step`: 1e-300 s (gives 1e297 integrator steps in one \
         control period, 1 / sim.control_rate = 0.001 s; at most 1e4: use a step of at least 1e-7 s)"
    );
    let e = scenario(
        "[sim.integrator]\nkind = \"dormand_prince\"\nrtol = 1e-8\natol = 1e-8\nmax_step = 1e-9\n\
         min_step = 1e-10\n",
    )
    .err()
    .unwrap()
    .to_string();
    assert_eq!(
        e,
        "invalid value for `sim.integrator.max_step`: 1e-9 s (gives 1e6 integrator steps in one \
         control period, 1 / sim.control_rate = 0.001 s; at most 1e4: use a step of at least 1e-7 s)"
    );
}

#[test]
fn sim_duration_longer_than_the_trajectory_skipped_the_pre_run_check() {
    // The reference was extrapolated past its 5 s end and the run died at 6.8 s.
    assert_eq!(
        run_error("[sim]\nduration = 20\n"),
        "invalid value for `sim.duration`: 20 s (is longer than the reference, which ends at 5 s; \
         lengthen the trajectory (`trajectory.duration`) or shorten `sim.duration` (without it a \
         run lasts as long as its trajectory))"
    );
}

#[test]
fn diverging_loop_reported_overflowing_velocity_products_past_max_joint_rate() {
    // RK4 at 0.1 ms, the default when this was pinned: past a few hundred
    // rad/s a 1 ms step no longer resolves the runaway, and where it passes
    // the bound moves with the step.
    let out = scenario(
        "[controller]\nkind = \"computed_torque\"\nkp = [1e6, 1e6, 1e6]\n[sim]\nduration = 1.0\n\
         [sim.integrator]\nstep = 1e-4\n",
    )
    .unwrap()
    .run(&mut |_| {})
    .unwrap();
    let Outcome::Stopped {
        t,
        failure,
        message,
    } = &out.result.outcome
    else {
        panic!("the loop did not diverge");
    };
    assert_eq!(*failure, Failure::Diverged);
    // The saturated loop is chaotic: where within its last period it passes
    // the bound (and how fast it then turns) moves with the last bit of the
    // plant's arithmetic, so the message is checked by its parts.
    let (head, tail) = message.split_once(" rad/s passed ").expect(message);
    assert!(head.starts_with("diverged at t = 0.72"), "{message}");
    assert!(head.contains(" s: a joint rate of "), "{message}");
    assert_eq!(
        tail,
        "sim.max_joint_rate = 1000 rad/s; the torque saturated on 722 of 722 control steps: the \
         gain is too high for the control rate (lower the controller's gains or raise \
         sim.control_rate)"
    );
    // Stopped within the integrator step that passed the bound, inside the last period.
    let last = out.result.rows.last().unwrap().t;
    assert!(*t > last && *t < last + 1e-3, "t = {t}, last row {last}");
    assert_eq!(out.result.saturated_steps, 722);

    // Without a torque limit nothing saturates, and the message says so.
    let out = scenario(
        "[controller]\nkind = \"computed_torque\"\nkp = [1e6, 1e6, 1e6]\n[sim]\nduration = 1.0\n\
         torque_limit = [inf, inf, inf]\n",
    )
    .unwrap()
    .run(&mut |_| {})
    .unwrap();
    let Outcome::Stopped { message, .. } = &out.result.outcome else {
        panic!("the loop did not diverge");
    };
    assert!(
        message.ends_with("rad/s; the torque never saturated"),
        "{message}"
    );
}

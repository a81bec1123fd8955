//! The closed loop and its parts: the default experiment end to end (5 s of
//! the paper's path on the full plant, the fuzzy computed-torque PD at 1 kHz,
//! RK4 at 1 ms: 5,000 plant steps, no files written), the same at the former
//! default RK4 step of 0.1 ms, one control period of the plant alone,
//! `timeseries.csv` of the default run, and the default experiment as
//! `spw simulate --no-figures` runs it (the loop on one thread, the reference
//! and `timeseries.csv` on another, the files written).

use std::hint::black_box;

use nalgebra::Vector3;
use spw::scenario::Scenario;
use spw::sim::{Integrator, state_from};

fn main() {
    divan::main();
}

#[divan::bench(sample_count = 20, sample_size = 1)]
fn default_experiment(b: divan::Bencher) {
    let scenario = Scenario::default();
    b.bench(|| scenario.run(&mut |_| {}).unwrap().metrics.rms_task_error);
}

/// The same with the plant at RK4 1e-4 s (10 steps per period), the default
/// before the work-precision study (docs/simulation.md).
#[divan::bench(sample_count = 20, sample_size = 1)]
fn default_experiment_rk4_0_1ms(b: divan::Bencher) {
    let scenario =
        Scenario::from_toml_str("[sim.integrator]\nstep = 1e-4\n", std::path::Path::new("."))
            .unwrap();
    b.bench(|| scenario.run(&mut |_| {}).unwrap().metrics.rms_task_error);
}

/// One control period of the plant alone: `Plant::advance` holding a torque
/// for 1 ms with the default integrator (one RK4 step, four evaluations of
/// the full model), from the experiment's start.
#[divan::bench]
fn plant_control_period(b: divan::Bencher) {
    let setup = Scenario::default().setup().unwrap();
    let r0 = setup.trajectory.joint_point(0.0).unwrap();
    let x = state_from(&r0.q, &r0.qd);
    let tau = Vector3::new(0.06, 0.05, 0.05);
    let mut integrator = Integrator::new(setup.settings.integrator).unwrap();
    b.bench_local(|| {
        setup
            .plant
            .advance(&mut integrator, 0.0, black_box(&x), black_box(&tau), 1e-3)
            .unwrap()
    });
}

/// `timeseries.csv` of the default experiment (5,001 rows), into memory.
#[divan::bench(sample_count = 20, sample_size = 1)]
fn timeseries_csv_default(b: divan::Bencher) {
    let result = Scenario::default().run(&mut |_| {}).unwrap().result;
    b.bench(|| spw::report::run::timeseries_csv(&result).len());
}

/// The default experiment as `spw simulate --no-figures` runs it
/// (`report::run::run_to_folder`: the reference and `timeseries.csv` on a
/// second thread while the loop runs, every file written and committed).
#[divan::bench(sample_count = 20, sample_size = 1)]
fn default_experiment_to_folder(b: divan::Bencher) {
    let scenario = Scenario::default();
    let target = std::env::temp_dir().join(format!("spw-bench-sim-{}", std::process::id()));
    b.bench(|| {
        let (dir, out) =
            spw::report::run::run_to_folder(&scenario, &target, false, &mut |_| {}).unwrap();
        dir.commit().unwrap();
        out.metrics.rms_task_error
    });
    let _ = std::fs::remove_dir_all(&target);
}

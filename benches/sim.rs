//! The default experiment end to end: 5 s of the paper's path on the full
//! plant, the fuzzy computed-torque PD at 1 kHz, RK4 at 1e-4 s (50,000 plant
//! steps), no files written.

use spw::scenario::Scenario;

fn main() {
    divan::main();
}

#[divan::bench(sample_count = 20, sample_size = 1)]
fn default_experiment(b: divan::Bencher) {
    let scenario = Scenario::default();
    b.bench(|| scenario.run(&mut |_| {}).unwrap().metrics.rms_task_error);
}

/// The same with the plant at RK4 1e-3 s, the setting of the study benchmark.
#[divan::bench(sample_count = 20, sample_size = 1)]
fn default_experiment_rk4_1ms(b: divan::Bencher) {
    let scenario =
        Scenario::from_toml_str("[sim.integrator]\nstep = 1e-3\n", std::path::Path::new("."))
            .unwrap();
    b.bench(|| scenario.run(&mut |_| {}).unwrap().metrics.rms_task_error);
}

/// `timeseries.csv` of the default experiment (5,001 rows), into memory.
#[divan::bench(sample_count = 20, sample_size = 1)]
fn timeseries_csv_default(b: divan::Bencher) {
    let result = Scenario::default().run(&mut |_| {}).unwrap().result;
    b.bench(|| spw::report::run::timeseries_csv(&result).len());
}

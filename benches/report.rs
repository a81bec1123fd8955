//! `report.html` of the default experiment (the paper's run, 5,001 logged
//! samples, fuzzy computed-torque PD): what writing the page adds to
//! `spw simulate`. Target: at most 100 ms (docs/report.md).

use spw::scenario::Scenario;

fn main() {
    divan::main();
}

/// The page built in memory: mechanism frames by forward kinematics, the
/// traces, the rule viewer's 500 samples and the control surfaces, the
/// HTML around them.
#[divan::bench(sample_count = 10, sample_size = 1)]
fn report_html_default(b: divan::Bencher) {
    let scenario = Scenario::default();
    let out = scenario.run(&mut |_| {}).unwrap();
    b.bench(|| {
        spw::report::html::simulate_page(&scenario, &out)
            .unwrap()
            .len()
    });
}

/// The same, written to a file (a temporary file, then renamed), as
/// `spw simulate` does.
#[divan::bench(sample_count = 10, sample_size = 1)]
fn report_html_default_written(b: divan::Bencher) {
    let scenario = Scenario::default();
    let out = scenario.run(&mut |_| {}).unwrap();
    let dir = std::env::temp_dir().join(format!("spw-bench-report-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("report.html");
    b.bench(|| {
        let page = spw::report::html::simulate_page(&scenario, &out).unwrap();
        spw::report::html::write_page(&path, &page).unwrap();
    });
    std::fs::remove_dir_all(&dir).unwrap();
}

/// What `spw simulate` adds: the page built and written into the run's
/// staging folder as its other files are (the folder is renamed into place
/// whole when every file is written, so the page is not fsync'd on its own).
#[divan::bench(sample_count = 10, sample_size = 1)]
fn report_html_default_staged(b: divan::Bencher) {
    let scenario = Scenario::default();
    let out = scenario.run(&mut |_| {}).unwrap();
    let dir = std::env::temp_dir().join(format!("spw-bench-staged-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("report.html");
    b.bench(|| {
        let page = spw::report::html::simulate_page(&scenario, &out).unwrap();
        std::fs::write(&path, page.as_bytes()).unwrap();
    });
    std::fs::remove_dir_all(&dir).unwrap();
}

//! The closed loop allocates nothing per step: a counting global allocator
//! sees the same number of allocations in a run of 0.1 s and one of 2 s.

use crate::counting_allocator::allocations;

use spw::scenario::Scenario;
use spw::sim::simulate;

/// Allocations made by `simulate` alone (the setup is built beforehand).
fn allocations_of_a_run(extra: &str) -> (usize, usize) {
    let scenario = Scenario::from_toml_str(extra, std::path::Path::new(".")).unwrap();
    let mut setup = scenario.setup().unwrap();
    let before = allocations();
    let result = simulate(
        &setup.plant,
        setup.controller.as_mut(),
        setup.trajectory.as_ref(),
        &setup.settings,
        &mut |_| {},
    )
    .unwrap();
    (allocations() - before, result.rows.len())
}

#[test]
fn the_control_loop_allocates_nothing_per_step() {
    for integrator in [
        "kind = \"rk4\"\nstep = 1e-4",
        "kind = \"dormand_prince\"\nrtol = 1e-8\natol = 1e-8\nmax_step = 1e-3\nmin_step = 1e-10",
    ] {
        let short = allocations_of_a_run(&format!(
            "[sim]\nduration = 0.1\n[sim.integrator]\n{integrator}\n"
        ));
        let long = allocations_of_a_run(&format!(
            "[sim]\nduration = 2.0\n[sim.integrator]\n{integrator}\n"
        ));
        assert_eq!((short.1, long.1), (101, 2001));
        assert_eq!(
            short.0, long.0,
            "allocations grow with the run length: {short:?} vs {long:?}"
        );
        assert!(
            short.0 <= 2,
            "{} allocations for a whole run (the log is one)",
            short.0
        );
    }
}

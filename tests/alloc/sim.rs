//! The closed loop allocates nothing per step: a counting global allocator
//! sees the same number of allocations in a run of 0.1 s and one of 2 s, and
//! none at all in the `Simulation::step` calls of a whole run, or in
//! `Plant::advance`.

use crate::counting_allocator::allocations;

use spw::scenario::Scenario;
use spw::sim::{Integrator, Simulation, Step, simulate, state_from};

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

#[test]
fn stepping_the_loop_by_hand_allocates_nothing() {
    for (hold, integrator) in [
        ("zero_order", "kind = \"rk4\"\nstep = 1e-4"),
        (
            "zero_order",
            "kind = \"dormand_prince\"\nrtol = 1e-8\natol = 1e-8\nmax_step = 1e-3\nmin_step = 1e-10",
        ),
        ("continuous", "kind = \"rk4\"\nstep = 1e-4"),
    ] {
        let scenario = Scenario::from_toml_str(
            &format!(
                "[controller]\nkind = \"computed_torque\"\n[sim]\nduration = 0.5\nhold = \"{hold}\"\n\
                 [sim.integrator]\n{integrator}\n"
            ),
            std::path::Path::new("."),
        )
        .unwrap();
        let mut setup = scenario.setup().unwrap();
        let mut sim = Simulation::new(
            &setup.plant,
            setup.controller.as_mut(),
            setup.trajectory.as_ref(),
            &setup.settings,
        )
        .unwrap();
        let mut rows = 0;
        let before = allocations();
        while let Step::Row(row) = sim.step() {
            rows += 1;
            std::hint::black_box(row);
        }
        let during = allocations() - before;
        assert_eq!(rows, 501);
        assert_eq!(
            during, 0,
            "{hold}, {integrator}: {during} allocations in 501 steps"
        );
    }
}

#[test]
fn stepping_the_plant_alone_allocates_nothing() {
    let scenario = Scenario::default();
    let setup = scenario.setup().unwrap();
    let mut integ = Integrator::new(setup.settings.integrator).unwrap();
    let r0 = setup.trajectory.joint_point(0.0).unwrap();
    let mut x = state_from(&r0.q, &r0.qd);
    let tau = nalgebra::Vector3::new(0.01, -0.02, 0.005);
    let before = allocations();
    for k in 0..200 {
        x = setup
            .plant
            .advance(&mut integ, k as f64 * 1e-3, &x, &tau, 1e-3)
            .unwrap();
    }
    assert_eq!(allocations() - before, 0);
    assert!(x.iter().all(|v| v.is_finite()));
}

//! Closed-loop checks with analytic answers: the ideal computed torque makes
//! the error obey `e'' + K_D e' + K_P e = 0` (eq. 28), on the full plant and
//! on a lumped one; a constant disturbance leaves the steady error of eq. 33.
//! And the three levels of the simulator agree exactly: `simulate` is the
//! loop over `Simulation::step`, byte for byte, and `Plant::advance` with the
//! logged torques reproduces a closed-loop run's plant states.

use std::sync::Arc;

use nalgebra::Vector3;
use spw::Mechanism;
use spw::control::ComputedTorque;
use spw::control::error_dynamics::pd_error_response;
use spw::dynamics::{Dynamics, FullModel, LumpedModel};
use spw::kinematics::KNEE_OUT;
use spw::report::run::{summary_json, timeseries_csv};
use spw::scenario::Scenario;
use spw::sim::{
    Disturbance, Friction, Hold, Integrator, IntegratorConfig, LogRow, Metrics, Outcome, Plant,
    SimSettings, Simulation, Step, simulate, state_from,
};
use spw::trajectory::{PaperTrajectory, Quintic, TaskSpace};

fn paper_reference() -> TaskSpace<PaperTrajectory> {
    TaskSpace {
        mechanism: Mechanism::default(),
        path: PaperTrajectory { duration: 2.0 },
        mode: KNEE_OUT,
    }
}

fn plant(disturbance: Disturbance) -> Plant {
    Plant::new(
        FullModel::new(Mechanism::default()),
        Friction::default(),
        disturbance,
    )
    .unwrap()
}

fn ideal_controller(kp: Vector3<f64>, kd: Vector3<f64>) -> ComputedTorque {
    let estimate: Arc<dyn Dynamics> = Arc::new(FullModel::new(Mechanism::default()));
    ComputedTorque::new(estimate, kp, kd).unwrap()
}

/// Largest deviation of the logged joint error from the analytic solution.
fn deviation_from_analytic(hold: Hold, control_rate: f64) -> f64 {
    // Three different closed loops: under-, critically and over-damped.
    let kp = Vector3::new(900.0, 400.0, 250.0);
    let kd = Vector3::new(30.0, 40.0, 50.0);
    let offset = [0.03, -0.02, 0.025];
    let settings = SimSettings {
        control_rate,
        hold,
        integrator: IntegratorConfig::Rk4 { step: 5e-5 },
        torque_limit: [f64::INFINITY; 3],
        initial_offset: offset,
        ..Default::default()
    };
    let mut ctl = ideal_controller(kp, kd);
    let result = simulate(
        &plant(Disturbance::default()),
        &mut ctl,
        &paper_reference(),
        &settings,
        &mut |_| {},
    )
    .unwrap();
    assert_eq!(result.outcome, spw::sim::Outcome::Completed);
    let mut worst = 0.0f64;
    for row in &result.rows {
        for i in 0..3 {
            let e = row.q_ref[i] - row.q[i];
            let exact = pd_error_response(kp[i], kd[i], -offset[i], 0.0, row.t);
            worst = worst.max((e - exact).abs());
        }
    }
    worst
}

#[test]
fn ideal_computed_torque_error_follows_the_analytic_solution() {
    // Evaluated as a continuous-time law, the only error left is the integrator's.
    let worst = deviation_from_analytic(Hold::Continuous, 1000.0);
    assert!(worst < 1e-9, "continuous: largest deviation {worst:e} rad");
}

#[test]
fn zero_order_hold_departs_from_the_analytic_solution_in_proportion_to_the_period() {
    let slow = deviation_from_analytic(Hold::ZeroOrder, 1000.0);
    let fast = deviation_from_analytic(Hold::ZeroOrder, 10000.0);
    // The hold delays the command by half a period on average: first order in T_c.
    let ratio = slow / fast;
    assert!(slow > 1e-6, "the 1 kHz hold must show: {slow:e}");
    assert!(
        (ratio - 10.0).abs() < 2.0,
        "deviation ratio {ratio} for a 10x faster rate"
    );
}

#[test]
fn constant_disturbance_leaves_the_steady_error_of_eq_33() {
    // Hold a pose; a constant torque disturbance tau_d acts like the bounded
    // acceleration epsilon = M^{-1} tau_d of eq. 30, so the error settles at
    // e = -K_P^{-1} M(q)^{-1} tau_d (eq. 33, with the sign that e = q_d - q gives).
    let mech = Mechanism::default();
    let p = Vector3::new(0.01, -0.005, 0.09);
    let reference = TaskSpace {
        mechanism: mech.clone(),
        path: Quintic::new(p, p, 1.0, 2.0).unwrap(),
        mode: KNEE_OUT,
    };
    let tau_d = [0.004, -0.003, 0.002];
    let disturbance = Disturbance {
        constant: tau_d,
        ..Default::default()
    };
    let settings = SimSettings {
        hold: Hold::Continuous,
        integrator: IntegratorConfig::Rk4 { step: 1e-4 },
        torque_limit: [f64::INFINITY; 3],
        ..Default::default()
    };
    for kp in [400.0, 1600.0] {
        let kpv = Vector3::repeat(kp);
        let mut ctl = ideal_controller(kpv, Vector3::repeat(2.0 * kp.sqrt()));
        let result = simulate(
            &plant(disturbance),
            &mut ctl,
            &reference,
            &settings,
            &mut |_| {},
        )
        .unwrap();
        let last = result.rows.last().unwrap();
        let m = FullModel::new(mech.clone()).mass_matrix(&last.q).unwrap();
        let eps = m.cholesky().unwrap().solve(&Vector3::from(tau_d));
        let expected = -eps / kp;
        let e = last.q_ref - last.q;
        assert!(
            (e - expected).norm() < 1e-6 * expected.norm(),
            "K_P = {kp}: steady error {e:?}, expected {expected:?}"
        );
    }
}

#[test]
fn lumped_plant_under_its_own_computed_torque_follows_the_error_equation() {
    // The lumped model as the plant and as the controller's estimate: the
    // ideal computed torque again, so eq. 28 holds on this model too.
    let kp = Vector3::new(900.0, 400.0, 250.0);
    let kd = Vector3::new(30.0, 40.0, 50.0);
    let offset = [0.03, -0.02, 0.025];
    let mech = Mechanism::default();
    let plant = Plant::new(
        LumpedModel::new(mech.clone()).unwrap(),
        Friction::default(),
        Disturbance::default(),
    )
    .unwrap();
    let estimate: Arc<dyn Dynamics> = Arc::new(LumpedModel::new(mech).unwrap());
    let mut ctl = ComputedTorque::new(estimate, kp, kd).unwrap();
    let settings = SimSettings {
        hold: Hold::Continuous,
        integrator: IntegratorConfig::Rk4 { step: 5e-5 },
        torque_limit: [f64::INFINITY; 3],
        initial_offset: offset,
        ..Default::default()
    };
    let result = simulate(&plant, &mut ctl, &paper_reference(), &settings, &mut |_| {}).unwrap();
    assert_eq!(result.outcome, Outcome::Completed);
    assert_eq!(result.rows.len(), 2001);
    let mut worst = 0.0f64;
    for row in &result.rows {
        for i in 0..3 {
            let e = row.q_ref[i] - row.q[i];
            let exact = pd_error_response(kp[i], kd[i], -offset[i], 0.0, row.t);
            worst = worst.max((e - exact).abs());
        }
    }
    // The integrator's error alone (RK4 at 5e-5 s), against an initial error of 3e-2 rad.
    assert!(worst < 1e-9, "largest deviation {worst:e} rad");
}

/// The default experiment's log and summary as `simulate` writes them.
fn files_of(result: &spw::sim::SimResult, setup: &spw::scenario::Setup) -> (String, String) {
    let metrics = Metrics::from_result(result, setup.settings.settling_band, 0.0);
    let summary = summary_json("paper", setup.controller.name(), result, &metrics);
    (timeseries_csv(result), summary.to_string())
}

#[test]
fn stepping_the_default_experiment_by_hand_gives_the_log_of_simulate_byte_for_byte() {
    let scenario = Scenario::default();
    let mut setup = scenario.setup().unwrap();
    let reference = simulate(
        &setup.plant,
        setup.controller.as_mut(),
        setup.trajectory.as_ref(),
        &setup.settings,
        &mut |_| {},
    )
    .unwrap();
    let expected = files_of(&reference, &setup);

    let mut setup = scenario.setup().unwrap();
    let mut sim = Simulation::new(
        &setup.plant,
        setup.controller.as_mut(),
        setup.trajectory.as_ref(),
        &setup.settings,
    )
    .unwrap();
    assert_eq!(sim.control_steps(), 5001);
    assert_eq!((sim.time(), sim.torque(), sim.gains()), (0.0, None, None));
    let mut rows = Vec::new();
    loop {
        let t = sim.time();
        match sim.step() {
            Step::Row(row) => {
                assert_eq!(row.t, t);
                assert_eq!(sim.torque(), Some(row.tau));
                assert_eq!(sim.gains(), row.gains);
                assert!(
                    row.gains.is_some(),
                    "the fuzzy controller reports its gains"
                );
                rows.push(row);
            }
            Step::Done(outcome) => {
                assert_eq!(outcome, Outcome::Completed);
                break;
            }
        }
    }
    assert!(sim.is_done());
    assert_eq!(
        sim.step(),
        Step::Done(Outcome::Completed),
        "done stays done"
    );
    let (q, qd) = spw::sim::split_state(sim.state());
    assert_eq!((q, qd), (rows[5000].q, rows[5000].qd));
    let result = sim.into_result(rows);
    let got = files_of(&result, &setup);
    assert!(got.0 == expected.0, "timeseries.csv differs");
    assert_eq!(got.1, expected.1, "summary.json differs");
    assert_eq!(expected.0.lines().count(), 5002);
}

/// A closed-loop run's plant states, reproduced by stepping the plant alone
/// with the torques the run logged.
fn plant_alone_reproduces(integrator: &str) {
    let scenario = Scenario::from_toml_str(
        &format!("[sim]\nduration = 1.0\n[sim.integrator]\n{integrator}\n"),
        std::path::Path::new("."),
    )
    .unwrap();
    let mut setup = scenario.setup().unwrap();
    let run = simulate(
        &setup.plant,
        setup.controller.as_mut(),
        setup.trajectory.as_ref(),
        &setup.settings,
        &mut |_| {},
    )
    .unwrap();
    assert_eq!(run.outcome, Outcome::Completed);
    let rows: &[LogRow] = &run.rows;
    assert_eq!(rows.len(), 1001);
    let dt = run.control_period;
    let mut integ = Integrator::new(setup.settings.integrator).unwrap();
    let mut x = state_from(&rows[0].q, &rows[0].qd);
    for (k, pair) in rows.windows(2).enumerate() {
        let t = k as f64 * dt;
        assert_eq!(t, pair[0].t);
        x = setup
            .plant
            .advance(&mut integ, t, &x, &pair[0].tau, dt)
            .unwrap();
        assert_eq!(
            state_from(&pair[1].q, &pair[1].qd),
            x,
            "{integrator}: the plant departs from the closed loop at t = {} s",
            pair[1].t
        );
    }
    assert_eq!(integ.steps, run.integrator_steps);
    assert_eq!(integ.rejected, run.integrator_rejected);
}

#[test]
fn the_plant_alone_with_the_logged_torques_reproduces_the_closed_loop_states() {
    plant_alone_reproduces("kind = \"rk4\"\nstep = 1e-4");
    plant_alone_reproduces(
        "kind = \"dormand_prince\"\nrtol = 1e-8\natol = 1e-8\nmax_step = 1e-3\nmin_step = 1e-10",
    );
}

#[test]
fn plant_advance_refuses_bad_input_and_never_returns_nan() {
    let plant = plant(Disturbance::default());
    let mut integ = Integrator::new(IntegratorConfig::Rk4 { step: 1e-4 }).unwrap();
    let x0 = state_from(&Vector3::new(0.1, 0.2, 0.3), &Vector3::zeros());
    let tau = Vector3::zeros();
    let e = plant.advance(&mut integ, 0.0, &x0, &tau, 0.0).unwrap_err();
    assert!(e.to_string().contains("`dt`"), "{e}");
    let e = plant
        .advance(
            &mut integ,
            0.0,
            &x0,
            &Vector3::new(f64::NAN, 0.0, 0.0),
            1e-3,
        )
        .unwrap_err();
    assert_eq!(e.to_string(), "non-finite number in `tau`");
    let e = plant.advance(&mut integ, 0.0, &x0, &tau, 10.0).unwrap_err();
    assert_eq!(
        e.to_string(),
        "invalid value for `sim.integrator.step`: 1e-4 s (gives 1e5 integrator steps in the hold \
         dt = 10 s; at most 1e4: use a step of at least 0.001 s)"
    );
    // A state the kinematics refuses (all three knees straight, a serial
    // singularity) is a kinematic error, not a NaN.
    let far = state_from(
        &Vector3::repeat(std::f64::consts::FRAC_PI_2),
        &Vector3::zeros(),
    );
    let e = plant.advance(&mut integ, 0.0, &far, &tau, 1e-3);
    assert!(
        matches!(
            e,
            Err(spw::Error::Singular { .. } | spw::Error::Unreachable { .. })
        ),
        "{e:?}"
    );
    // A huge torque makes the state overflow: an error, never a NaN state.
    let e = plant.advance(&mut integ, 0.0, &x0, &Vector3::repeat(1e300), 1e-3);
    assert!(e.is_err(), "{e:?}");
}

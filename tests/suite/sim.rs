//! Closed-loop checks with analytic answers: the ideal computed torque makes
//! the error obey `e'' + K_D e' + K_P e = 0` (eq. 28); a constant disturbance
//! leaves the steady error of eq. 33.

use std::sync::Arc;

use nalgebra::Vector3;
use spw::Mechanism;
use spw::control::ComputedTorque;
use spw::control::error_dynamics::pd_error_response;
use spw::dynamics::{Dynamics, FullModel};
use spw::kinematics::KNEE_OUT;
use spw::sim::{Disturbance, Friction, Hold, IntegratorConfig, Plant, SimSettings, simulate};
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

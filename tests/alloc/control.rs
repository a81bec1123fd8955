//! Control steps allocate nothing: a counting global allocator watches every
//! controller over a stretch of the paper's path, after one warm-up step.

use crate::counting_allocator::allocations;
use std::sync::Arc;

use nalgebra::Vector3;
use spw::Mechanism;
use spw::control::{
    ComputedTorque, ControlInput, Controller, FuzzyComputedTorque, FuzzyGains, Pid, PidGains,
};
use spw::dynamics::{Dynamics, FullModel, LumpedModel};
use spw::fuzzy::{CompiledSystem, Resolution, default_self_tuning};
use spw::kinematics::KNEE_OUT;
use spw::trajectory::{PaperTrajectory, TaskTrajectory, task_to_joint};

/// Inputs along the paper's path with a tracking error that varies.
fn inputs() -> Vec<ControlInput> {
    let mech = Mechanism::default();
    let path = PaperTrajectory::default();
    (0..500)
        .map(|n| {
            let t = n as f64 * 0.01;
            let r = task_to_joint(&mech, &path.task_point(t), KNEE_OUT).unwrap();
            let s = (7.0 * t).sin();
            ControlInput {
                t,
                reference: r,
                q: r.q - Vector3::new(0.01 * s, -0.02 * s, 0.015),
                qd: r.qd - Vector3::new(0.2 * s, 0.1, -0.3 * s),
            }
        })
        .collect()
}

/// Steps `controller` over every input and returns the allocations made by the steps.
fn count_steps(controller: &mut dyn Controller, inputs: &[ControlInput]) -> usize {
    controller.step(&inputs[0], 1e-3).unwrap();
    let before = allocations();
    let mut checksum = 0.0;
    for inp in inputs {
        checksum += controller.step(inp, 1e-3).unwrap().tau.sum();
    }
    let made = allocations() - before;
    assert!(checksum.is_finite());
    made
}

fn lumped() -> Arc<dyn Dynamics> {
    Arc::new(LumpedModel::new(Mechanism::default()).unwrap())
}

#[test]
fn the_counter_sees_allocations() {
    let before = allocations();
    let v = std::hint::black_box(vec![1.0f64; 16]);
    assert!(allocations() > before, "{v:?}");
}

#[test]
fn pid_step_allocates_nothing() {
    let inputs = inputs();
    let mut pid = Pid::new(PidGains {
        torque_limit: Some(Vector3::repeat(0.05)),
        ..PidGains::default()
    })
    .unwrap();
    assert_eq!(count_steps(&mut pid, &inputs), 0);
    let mut pid_g = Pid::new(PidGains::default())
        .unwrap()
        .with_gravity_feedforward(lumped());
    assert_eq!(count_steps(&mut pid_g, &inputs), 0);
}

#[test]
fn computed_torque_step_allocates_nothing() {
    let inputs = inputs();
    let mut ct = ComputedTorque::with_default_gains(lumped());
    assert_eq!(count_steps(&mut ct, &inputs), 0);
    let mut ct_full =
        ComputedTorque::with_default_gains(Arc::new(FullModel::new(Mechanism::default())));
    assert_eq!(count_steps(&mut ct_full, &inputs), 0);
}

#[test]
fn fuzzy_computed_torque_step_allocates_nothing() {
    let inputs = inputs();
    let mut fz = FuzzyComputedTorque::with_defaults(lumped()).unwrap();
    assert_eq!(count_steps(&mut fz, &inputs), 0);
    // The exact defuzzification too, on the full model.
    let exact = CompiledSystem::new(&default_self_tuning(), Resolution::Exact).unwrap();
    let mut fz_exact = FuzzyComputedTorque::new(
        Arc::new(FullModel::new(Mechanism::default())),
        Arc::new(exact),
        FuzzyGains::default(),
    )
    .unwrap();
    assert_eq!(count_steps(&mut fz_exact, &inputs), 0);
}

#[test]
fn adaptive_computed_torque_step_allocates_nothing() {
    use spw::control::{AdaptiveComputedTorque, AdaptiveGains, RegressorState};
    use spw::dynamics::regressor::LumpedParameters;
    let inputs = inputs();
    let mech = Mechanism::default();
    let mut gains = AdaptiveGains::defaults_for(&LumpedParameters::of_mechanism(&mech));
    // Every branch of the law: leakage and a dead zone that some steps pass.
    gains.sigma = 0.1;
    gains.dead_zone = 0.05;
    for regressor in [RegressorState::Measured, RegressorState::Desired] {
        gains.regressor = regressor;
        let mut ad = AdaptiveComputedTorque::new(mech.clone(), gains).unwrap();
        assert_eq!(count_steps(&mut ad, &inputs), 0, "{regressor:?}");
        // The estimate travels with the command, by value.
        assert!(ad.step(&inputs[1], 1e-3).unwrap().estimate.is_some());
    }
}

#[test]
fn computed_torque_steps_with_integral_action_allocate_nothing() {
    use spw::control::IntegralAction;
    let inputs = inputs();
    let action = IntegralAction {
        ki: Vector3::repeat(2000.0),
        // Low enough that some steps freeze the integral.
        torque_limit: Some(Vector3::repeat(0.07)),
    };
    let mut ct = ComputedTorque::with_default_gains(lumped())
        .with_integral(action)
        .unwrap();
    assert_eq!(count_steps(&mut ct, &inputs), 0);
    let mut fz = FuzzyComputedTorque::with_defaults(lumped())
        .unwrap()
        .with_integral(action)
        .unwrap();
    assert_eq!(count_steps(&mut fz, &inputs), 0);
}

//! One control step of each controller at a state near the paper's path.

use std::sync::Arc;

use divan::black_box;
use nalgebra::Vector3;
use spw::Mechanism;
use spw::control::{
    ComputedTorque, ControlInput, Controller, FuzzyComputedTorque, FuzzyGains, Pid, PidGains,
};
use spw::dynamics::{Dynamics, FullModel, LumpedModel};
use spw::fuzzy::{CompiledSystem, Resolution, default_self_tuning};
use spw::kinematics::KNEE_OUT;
use spw::trajectory::{PaperTrajectory, TaskTrajectory, task_to_joint};

fn main() {
    divan::main();
}

fn input() -> ControlInput {
    let mech = Mechanism::default();
    let reference =
        task_to_joint(&mech, &PaperTrajectory::default().task_point(2.3), KNEE_OUT).unwrap();
    ControlInput {
        t: 2.3,
        reference,
        q: reference.q - Vector3::new(0.004, -0.006, 0.002),
        qd: reference.qd - Vector3::new(0.05, 0.03, -0.04),
    }
}

fn lumped() -> Arc<dyn Dynamics> {
    Arc::new(LumpedModel::new(Mechanism::default()).unwrap())
}

fn full() -> Arc<dyn Dynamics> {
    Arc::new(FullModel::new(Mechanism::default()))
}

fn run(b: divan::Bencher, mut controller: impl Controller) {
    let inp = input();
    b.bench_local(|| controller.step(black_box(&inp), black_box(1e-3)).unwrap());
}

/// Model-free PID.
#[divan::bench]
fn pid(b: divan::Bencher) {
    run(b, Pid::new(PidGains::default()).unwrap());
}

/// PID with the lumped estimate's gravity feed-forward.
#[divan::bench]
fn pid_gravity_lumped(b: divan::Bencher) {
    run(
        b,
        Pid::new(PidGains::default())
            .unwrap()
            .with_gravity_feedforward(lumped()),
    );
}

/// Computed-torque PD on the paper's lumped estimate.
#[divan::bench]
fn computed_torque_lumped(b: divan::Bencher) {
    run(b, ComputedTorque::with_default_gains(lumped()));
}

/// Computed-torque PD on the full model (the ideal case).
#[divan::bench]
fn computed_torque_full(b: divan::Bencher) {
    run(b, ComputedTorque::with_default_gains(full()));
}

/// Fuzzy self-tuning computed torque on the lumped estimate, MATLAB's
/// 101-sample defuzzification: the paper's controller (target <= 3 us).
#[divan::bench]
fn fuzzy_ct_lumped(b: divan::Bencher) {
    run(b, FuzzyComputedTorque::with_defaults(lumped()).unwrap());
}

/// The same with exact (continuous) defuzzification.
#[divan::bench]
fn fuzzy_ct_lumped_exact(b: divan::Bencher) {
    let system = CompiledSystem::new(&default_self_tuning(), Resolution::Exact).unwrap();
    run(
        b,
        FuzzyComputedTorque::new(lumped(), Arc::new(system), FuzzyGains::default()).unwrap(),
    );
}

/// Fuzzy self-tuning computed torque on the full model.
#[divan::bench]
fn fuzzy_ct_full(b: divan::Bencher) {
    run(b, FuzzyComputedTorque::with_defaults(full()).unwrap());
}

/// The gain tuning alone (three fuzzy evaluations, 101 samples), without the dynamics.
#[divan::bench]
fn fuzzy_tuning_only(b: divan::Bencher) {
    let mut fz = FuzzyComputedTorque::with_defaults(lumped()).unwrap();
    let inp = input();
    let (e, de) = (inp.position_error(), inp.velocity_error());
    b.bench_local(|| fz.tuned_gains(black_box(&e), black_box(&de)).unwrap());
}

/// Adaptive computed torque (Slotine-Li) on the lumped model as `Y theta`,
/// with the default adaptation gains (target <= 1 us).
#[divan::bench]
fn adaptive_ct(b: divan::Bencher) {
    adaptive(b, spw::control::RegressorState::Measured);
}

/// The same with the adaptation's regressor at the reference (one more
/// regressor evaluation).
#[divan::bench]
fn adaptive_ct_desired(b: divan::Bencher) {
    adaptive(b, spw::control::RegressorState::Desired);
}

fn adaptive(b: divan::Bencher, regressor: spw::control::RegressorState) {
    use spw::control::{AdaptiveComputedTorque, AdaptiveGains};
    use spw::dynamics::regressor::LumpedParameters;
    let mech = Mechanism::default();
    let mut gains = AdaptiveGains::defaults_for(&LumpedParameters::of_mechanism(&mech));
    gains.regressor = regressor;
    run(b, AdaptiveComputedTorque::new(mech, gains).unwrap());
}

//! Dynamics evaluations from a state `(q, qd)`, kinematics included.

use divan::black_box;
use nalgebra::Vector3;
use spw::Mechanism;
use spw::dynamics::{Dynamics, FullModel, LumpedModel};
use spw::kinematics::{KNEE_OUT, inverse_kinematics};

fn main() {
    divan::main();
}

fn state() -> (Vector3<f64>, Vector3<f64>) {
    let mech = Mechanism::default();
    let q = inverse_kinematics(&mech, &Vector3::new(0.02, 0.03, 0.09), KNEE_OUT).unwrap();
    (q, Vector3::new(0.7, -1.1, 0.4))
}

/// `M`, `c` and `g` of the full model together.
#[divan::bench]
fn full_terms(b: divan::Bencher) {
    let model = FullModel::new(Mechanism::default());
    let (q, qd) = state();
    b.bench(|| model.evaluate(black_box(&q), black_box(&qd)).unwrap().1);
}

/// Forward dynamics of the full model: terms plus a Cholesky solve.
#[divan::bench]
fn full_forward_dynamics(b: divan::Bencher) {
    let model = FullModel::new(Mechanism::default());
    let (q, qd) = state();
    let tau = Vector3::new(0.05, 0.04, 0.06);
    b.bench(|| {
        model
            .forward_dynamics(black_box(&q), black_box(&qd), black_box(&tau))
            .unwrap()
    });
}

/// `M`, `c` and `g` of the paper's lumped model together.
#[divan::bench]
fn lumped_terms(b: divan::Bencher) {
    let model = LumpedModel::new(Mechanism::default()).unwrap();
    let (q, qd) = state();
    b.bench(|| model.evaluate(black_box(&q), black_box(&qd)).unwrap().1);
}

/// The body-by-body sums the regrouped `terms` replaced (the test suite's
/// reference), with the kinematics: the "before" of `full_terms`.
#[divan::bench]
fn full_terms_reference(b: divan::Bencher) {
    let model = FullModel::new(Mechanism::default());
    let (q, qd) = state();
    b.bench(|| {
        let k = spw::kinematics::KinematicsData::compute(
            model.mechanism(),
            black_box(&q),
            black_box(&qd),
        )
        .unwrap();
        model.terms_reference(&k)
    });
}

/// `terms` alone, from a computed `KinematicsData`.
#[divan::bench]
fn full_terms_from_kinematics(b: divan::Bencher) {
    let model = FullModel::new(Mechanism::default());
    let (q, qd) = state();
    let k = spw::kinematics::KinematicsData::compute(model.mechanism(), &q, &qd).unwrap();
    b.bench(|| model.terms(black_box(&k)));
}

/// `terms_reference` alone, from a computed `KinematicsData`.
#[divan::bench]
fn full_terms_reference_from_kinematics(b: divan::Bencher) {
    let model = FullModel::new(Mechanism::default());
    let (q, qd) = state();
    let k = spw::kinematics::KinematicsData::compute(model.mechanism(), &q, &qd).unwrap();
    b.bench(|| model.terms_reference(black_box(&k)));
}

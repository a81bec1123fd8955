//! The lumped model as linear in its parameters (`src/dynamics/regressor.rs`):
//! `Y theta` equals the energy-consistent lumped model's inverse dynamics and
//! `M qr_dd + C qr_d + g` to 1e-12 at random states; the `C` it implies has
//! `C qd = c` and `dM/dt - 2 C` skew symmetric (finite differences); with the
//! paper's lumping of the driven links (`I_s = m_s L^2 / 4`) and a payload
//! merged into the platform body, `Y theta` equals the full model.

use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;
use spw::dynamics::regressor::{
    LumpedParameters, inverse_dynamics_regressor, mass_regressor, mass_times, slotine_li_regressor,
};
use spw::dynamics::{Dynamics, FullModel, LumpedModel, LumpedVariant};
use spw::kinematics::{KNEE_OUT, KinematicsData, inverse_kinematics, singularity_measures};
use spw::{Mechanism, MechanismConfig};

/// A well-conditioned state around the paper's path, with rates and two
/// more joint vectors.
fn state() -> impl Strategy<Value = (Vector3<f64>, Vector3<f64>, Vector3<f64>, Vector3<f64>)> {
    (
        0.0..6.3f64,
        prop::array::uniform3(-0.02..0.02f64),
        prop::array::uniform3(-3.0..3.0f64),
        prop::array::uniform3(-3.0..3.0f64),
        prop::array::uniform3(-30.0..30.0f64),
    )
        .prop_filter_map(
            "outside the well-conditioned workspace",
            |(t, d, w, r, a)| {
                let mech = Mechanism::default();
                let p = Vector3::new(0.05 * t.sin() + d[0], 0.05 * t.sin() + d[1], 0.09 + d[2]);
                let q = inverse_kinematics(&mech, &p, KNEE_OUT).ok()?;
                let cond = singularity_measures(&mech, &q).ok()?.cond_j;
                (cond < 50.0).then_some((q, Vector3::from(w), Vector3::from(r), Vector3::from(a)))
            },
        )
}

fn consistent(mech: &Mechanism) -> LumpedModel {
    LumpedModel::with_variant(mech.clone(), LumpedVariant::Consistent).unwrap()
}

fn close(a: &Vector3<f64>, b: &Vector3<f64>, scale: f64, tol: f64) -> bool {
    (a - b).amax() <= tol * scale.max(b.amax())
}

/// A mechanism whose driven links carry the paper's lumping exactly, with a payload.
fn lumped_like_with_payload() -> Mechanism {
    let d = Mechanism::default();
    let p = d.params();
    MechanismConfig {
        driven_link_inertia: Some(p.driven_mass * d.link_length().powi(2) / 4.0),
        payload_mass: Some(0.03),
        payload_offset: Some([0.004, -0.003, 0.012]),
        payload_inertia: Some([
            [2e-6, 1e-7, -2e-7],
            [1e-7, 3e-6, 3e-7],
            [-2e-7, 3e-7, 1.5e-6],
        ]),
        ..Default::default()
    }
    .build()
    .unwrap()
}

/// `C(q, qd) x` of the consistent lumped model, by polarisation of its `c`.
fn christoffel_times(
    model: &LumpedModel,
    q: &Vector3<f64>,
    qd: &Vector3<f64>,
    x: &Vector3<f64>,
) -> Vector3<f64> {
    let c = |v: Vector3<f64>| model.evaluate(q, &v).unwrap().1.velocity_product;
    (c(qd + x) - c(qd - x)) / 4.0
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn regressor_times_theta_is_the_lumped_inverse_dynamics((q, qd, _r, qdd) in state()) {
        let mech = Mechanism::default();
        let theta = LumpedParameters::of_mechanism(&mech).to_vector();
        let g = mech.params().gravity;
        let k = KinematicsData::compute(&mech, &q, &qd).unwrap();
        let y = inverse_dynamics_regressor(&k, &qdd, g);
        let want = consistent(&mech).inverse_dynamics(&q, &qd, &qdd).unwrap();
        let got = y * theta;
        prop_assert!(close(&got, &want, 1e-3, 1e-12), "{got} vs {want}");
        // The inertial part alone is M qdd.
        let m = consistent(&mech).mass_matrix(&q).unwrap();
        prop_assert!(close(&(mass_regressor(&k, &qdd) * theta), &(m * qdd), 1e-3, 1e-12));
    }

    #[test]
    fn slotine_li_regressor_is_m_qr_dd_plus_c_qr_d_plus_g((q, qd, qr_d, qr_dd) in state()) {
        let mech = Mechanism::default();
        let model = consistent(&mech);
        let theta = LumpedParameters::of_mechanism(&mech).to_vector();
        let k = KinematicsData::compute(&mech, &q, &qd).unwrap();
        let y = slotine_li_regressor(&mech, &k, &qr_d, &qr_dd).unwrap();
        let (_, terms) = model.evaluate(&q, &qd).unwrap();
        let want = terms.mass_matrix * qr_dd + christoffel_times(&model, &q, &qd, &qr_d) + terms.gravity;
        prop_assert!(close(&(y * theta), &want, 1e-3, 1e-12), "{} vs {want}", y * theta);
        // With qr = qd it is the inverse dynamics: C(qd) qd = c(qd).
        let y = slotine_li_regressor(&mech, &k, &qd, &qr_dd).unwrap();
        let want = model.inverse_dynamics(&q, &qd, &qr_dd).unwrap();
        prop_assert!(close(&(y * theta), &want, 1e-3, 1e-12));
    }

    #[test]
    fn payload_merged_into_the_platform_body_is_the_full_model((q, qd, _r, qdd) in state()) {
        let mech = lumped_like_with_payload();
        let theta = LumpedParameters::of_mechanism(&mech)
            .with_payload(mech.payload().unwrap())
            .to_vector();
        let k = KinematicsData::compute(&mech, &q, &qd).unwrap();
        let got = inverse_dynamics_regressor(&k, &qdd, mech.params().gravity) * theta;
        let want = FullModel::new(mech.clone()).inverse_dynamics(&q, &qd, &qdd).unwrap();
        prop_assert!(close(&got, &want, 1e-3, 1e-12), "{got} vs {want}");
        // M(q) a without the regressor (what the controller's K_s s uses),
        // with a first moment and products of inertia in theta.
        let direct = mass_times(&k, &theta, &qdd);
        let via_y = mass_regressor(&k, &qdd) * theta;
        prop_assert!(close(&direct, &via_y, 1e-3, 1e-12), "{direct} vs {via_y}");
    }
}

#[test]
fn the_christoffel_matrix_makes_dm_dt_minus_2c_skew_symmetric() {
    // dM/dt by central differences along qd; C column by column from the
    // Slotine-Li regressor (qr_d = e_j, qr_dd = 0, gravity removed).
    let mech = lumped_like_with_payload();
    let theta = LumpedParameters::of_mechanism(&mech)
        .with_payload(mech.payload().unwrap())
        .to_vector();
    let full = FullModel::new(mech.clone());
    for (t, w) in [
        (0.3, [1.0, -2.0, 0.5]),
        (2.0, [-0.7, 0.4, 2.5]),
        (4.4, [2.0, 1.0, -1.5]),
    ] {
        let p = Vector3::new(0.05 * f64::sin(t), 0.05 * f64::sin(t), 0.09 + 0.01 * t);
        let q = inverse_kinematics(&mech, &p, KNEE_OUT).unwrap();
        let qd = Vector3::from(w);
        let h = 1e-6;
        let m_dot = (full.mass_matrix(&(q + h * qd)).unwrap()
            - full.mass_matrix(&(q - h * qd)).unwrap())
            / (2.0 * h);
        let k = KinematicsData::compute(&mech, &q, &qd).unwrap();
        let gravity = full.evaluate(&q, &qd).unwrap().1.gravity;
        let mut c = Matrix3::zeros();
        for j in 0..3 {
            let e = Vector3::ith(j, 1.0);
            let col =
                slotine_li_regressor(&mech, &k, &e, &Vector3::zeros()).unwrap() * theta - gravity;
            c.set_column(j, &col);
        }
        let n = m_dot - 2.0 * c;
        let sym = (n + n.transpose()).amax();
        assert!(
            sym <= 1e-7 * m_dot.amax().max(c.amax()),
            "N + N^T = {sym:e}\n{n}"
        );
        // And C qd is the full model's velocity product.
        let cqd = c * qd;
        let want = full.evaluate(&q, &qd).unwrap().1.velocity_product;
        assert!(close(&cqd, &want, 1e-4, 1e-11), "{cqd} vs {want}");
    }
}

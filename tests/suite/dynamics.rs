//! Physics checks of both dynamics models: energy balance, symmetry and
//! positive definiteness, the power identity, gravity as the gradient of the
//! potential, an independent body-by-body kinetic energy, and the exact
//! equivalence of the full model with the paper's lumping.

use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;
use spw::dynamics::{Dynamics, FullModel, LumpedModel, LumpedVariant};
use spw::kinematics::{
    KNEE_OUT, forward_kinematics, inverse_kinematics, platform_rotation, spherical_joints,
};
use spw::{Mechanism, MechanismConfig};

fn payload_mech() -> Mechanism {
    MechanismConfig {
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

/// A configuration well inside the workspace: the paper's path plus an offset.
fn config(t: f64, dx: f64, dy: f64, dz: f64) -> Vector3<f64> {
    let p = Vector3::new(0.05 * t.sin() + dx, 0.05 * t.sin() + dy, 0.09 + dz);
    inverse_kinematics(&Mechanism::default(), &p, KNEE_OUT).unwrap()
}

/// A state well inside the workspace: around the paper's path, kept where
/// the inverse kinematics reaches it and `J` is well conditioned.
fn state() -> impl Strategy<Value = (Vector3<f64>, Vector3<f64>)> {
    (
        0.0..6.3f64,
        -0.02..0.02f64,
        -0.02..0.02f64,
        -0.01..0.03f64,
        prop::array::uniform3(-3.0..3.0f64),
    )
        .prop_filter_map(
            "outside the well-conditioned workspace",
            |(t, dx, dy, dz, w)| {
                let mech = Mechanism::default();
                let p = Vector3::new(0.05 * t.sin() + dx, 0.05 * t.sin() + dy, 0.09 + dz);
                let q = inverse_kinematics(&mech, &p, KNEE_OUT).ok()?;
                let cond = spw::kinematics::singularity_measures(&mech, &q)
                    .ok()?
                    .cond_j;
                (cond < 50.0).then_some((q, Vector3::from(w)))
            },
        )
}

fn models() -> Vec<(&'static str, Box<dyn Dynamics>)> {
    vec![
        ("full", Box::new(FullModel::new(Mechanism::default()))),
        ("full+payload", Box::new(FullModel::new(payload_mech()))),
        (
            "lumped",
            Box::new(LumpedModel::new(Mechanism::default()).unwrap()),
        ),
        (
            "lumped consistent",
            Box::new(
                LumpedModel::with_variant(Mechanism::default(), LumpedVariant::Consistent).unwrap(),
            ),
        ),
    ]
}

/// Integrates `(q, qd, work)` with classical RK4 under the torque law `tau(t, q, qd)`.
fn integrate(
    model: &dyn Dynamics,
    q0: Vector3<f64>,
    qd0: Vector3<f64>,
    tau: impl Fn(f64) -> Vector3<f64>,
    h: f64,
    steps: usize,
) -> (Vector3<f64>, Vector3<f64>, f64) {
    type S = (Vector3<f64>, Vector3<f64>, f64);
    let f = |t: f64, s: &S| -> S {
        let u = tau(t);
        let qdd = model.forward_dynamics(&s.0, &s.1, &u).unwrap();
        (s.1, qdd, u.dot(&s.1))
    };
    let add = |s: &S, k: &S, a: f64| (s.0 + k.0 * a, s.1 + k.1 * a, s.2 + k.2 * a);
    let mut s: S = (q0, qd0, 0.0);
    for n in 0..steps {
        let t = n as f64 * h;
        let k1 = f(t, &s);
        let k2 = f(t + h / 2.0, &add(&s, &k1, h / 2.0));
        let k3 = f(t + h / 2.0, &add(&s, &k2, h / 2.0));
        let k4 = f(t + h, &add(&s, &k3, h));
        s = (
            s.0 + (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0) * (h / 6.0),
            s.1 + (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1) * (h / 6.0),
            s.2 + (k1.2 + 2.0 * k2.2 + 2.0 * k3.2 + k4.2) * (h / 6.0),
        );
    }
    s
}

fn total_energy(model: &dyn Dynamics, q: &Vector3<f64>, qd: &Vector3<f64>) -> f64 {
    let e = model.energy(q, qd).unwrap();
    e.kinetic + e.potential
}

#[test]
fn full_model_energy_changes_by_exactly_the_work_done() {
    for mech in [Mechanism::default(), payload_mech()] {
        let model = FullModel::new(mech);
        let q0 = config(0.3, 0.0, 0.0, 0.01);
        let qd0 = Vector3::new(0.4, -0.3, 0.2);
        // Holds the wrist against gravity roughly and adds a varied torque.
        let g0 = model.evaluate(&q0, &Vector3::zeros()).unwrap().1.gravity;
        let tau = |t: f64| {
            g0 + Vector3::new(
                0.002 * (3.0 * t).sin(),
                0.0015 * (5.0 * t + 1.0).cos(),
                -0.001 * (2.0 * t).sin(),
            )
        };
        let e0 = total_energy(&model, &q0, &qd0);
        let (q, qd, work) = integrate(&model, q0, qd0, tau, 1e-4, 3000);
        let e1 = total_energy(&model, &q, &qd);
        let scale = work.abs().max((e1 - e0).abs());
        assert!(scale > 1e-3, "the test must move energy: work {work}");
        let rel = ((e1 - e0) - work).abs() / scale;
        assert!(
            rel < 1e-9,
            "energy change {} vs work {work}: relative {rel:e}",
            e1 - e0
        );
    }
}

#[test]
fn full_model_conserves_energy_without_torque() {
    let model = FullModel::new(payload_mech());
    let q0 = config(1.0, 0.005, -0.004, 0.0);
    let qd0 = Vector3::new(1.5, -1.0, 0.7);
    let e0 = total_energy(&model, &q0, &qd0);
    // 0.1 s of free fall with spin, far enough to change T and V by a lot.
    let (q, qd, work) = integrate(&model, q0, qd0, |_| Vector3::zeros(), 2e-5, 5000);
    assert_eq!(work, 0.0);
    let e1 = total_energy(&model, &q, &qd);
    let ke0 = model.energy(&q0, &qd0).unwrap().kinetic;
    let ke1 = model.energy(&q, &qd).unwrap().kinetic;
    assert!(
        (ke1 - ke0).abs() > 1e-3 * ke0,
        "the motion must exchange energy"
    );
    assert!(
        (e1 - e0).abs() < 1e-10 * e0.abs(),
        "T + V drifted from {e0} to {e1}"
    );
}

#[test]
fn paper_lumped_velocity_product_does_not_conserve_energy_but_the_consistent_one_does() {
    let q0 = config(0.7, 0.0, 0.0, 0.0);
    let qd0 = Vector3::new(2.0, -1.5, 1.0);
    let drift = |model: &dyn Dynamics| {
        let e0 = total_energy(model, &q0, &qd0);
        let (q, qd, _) = integrate(model, q0, qd0, |_| Vector3::zeros(), 2e-5, 2500);
        (total_energy(model, &q, &qd) - e0).abs() / e0
    };
    let paper = drift(&LumpedModel::new(Mechanism::default()).unwrap());
    let consistent =
        drift(&LumpedModel::with_variant(Mechanism::default(), LumpedVariant::Consistent).unwrap());
    assert!(consistent < 1e-10, "consistent lumped drift {consistent:e}");
    assert!(
        paper > 1e3 * consistent.max(1e-14),
        "paper's lumped drift {paper:e}"
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn mass_matrix_is_symmetric_positive_definite((q, _qd) in state()) {
        for (name, m) in models() {
            let mm = m.mass_matrix(&q).unwrap();
            let asym = (mm - mm.transpose()).abs().max() / mm.abs().max();
            prop_assert!(asym < 1e-14, "{name}: asymmetry {asym:e}");
            let eig = mm.symmetric_eigenvalues();
            prop_assert!(eig.min() > 0.0, "{name}: eigenvalues {eig:?}");
        }
    }

    /// `qd . (dM/dt qd) = 2 qd . c`: the power identity, with `dM/dt` by finite
    /// differences along `qd`. (The paper's lumped `c` fails it by design.)
    #[test]
    fn power_identity_holds((q, qd) in state()) {
        for (name, m) in models().into_iter().filter(|(n, _)| *n != "lumped") {
            let h = 1e-6;
            let dm = (m.mass_matrix(&(q + h * qd)).unwrap() - m.mass_matrix(&(q - h * qd)).unwrap()) / (2.0 * h);
            let c = m.evaluate(&q, &qd).unwrap().1.velocity_product;
            let lhs = qd.dot(&(dm * qd));
            let rhs = 2.0 * qd.dot(&c);
            let scale = qd.abs().dot(&(dm.abs() * qd.abs())).max(1e-12);
            prop_assert!((lhs - rhs).abs() < 1e-7 * scale, "{name}: {lhs} vs {rhs}");
        }
    }

    #[test]
    fn gravity_is_the_gradient_of_the_potential((q, _qd) in state()) {
        for (name, m) in models() {
            let g = m.evaluate(&q, &Vector3::zeros()).unwrap().1.gravity;
            for j in 0..3 {
                let h = 1e-6;
                let mut e = Vector3::zeros();
                e[j] = h;
                let vp = m.energy(&(q + e), &Vector3::zeros()).unwrap().potential;
                let vm = m.energy(&(q - e), &Vector3::zeros()).unwrap().potential;
                let fd = (vp - vm) / (2.0 * h);
                prop_assert!((fd - g[j]).abs() < 1e-8 * g.abs().max(), "{name}: dV/dq{j} {fd} vs g {}", g[j]);
            }
        }
    }

    #[test]
    fn forward_and_inverse_dynamics_are_inverses((q, qd) in state(), a in prop::array::uniform3(-50.0..50.0f64)) {
        for (name, m) in models() {
            let qdd = Vector3::from(a);
            let tau = m.inverse_dynamics(&q, &qd, &qdd).unwrap();
            let back = m.forward_dynamics(&q, &qd, &tau).unwrap();
            prop_assert!((back - qdd).norm() < 1e-10 * qdd.norm().max(1.0), "{name}: {back} vs {qdd}");
        }
    }

    /// The kinetic energy summed body by body from finite-difference body
    /// velocities equals `qd^T M qd / 2`: an independent check of `M`.
    #[test]
    fn kinetic_energy_body_by_body_matches_the_mass_matrix((q, qd) in state()) {
        let mech = payload_mech();
        let model = FullModel::new(mech.clone());
        let ke_m = model.energy(&q, &qd).unwrap().kinetic;
        prop_assert!((ke_by_bodies(&mech, &q, &qd) - ke_m).abs() < 1e-8 * ke_m, "{} vs {ke_m}", ke_by_bodies(&mech, &q, &qd));
    }
}

/// Positions of every body at `q`: (master centres, driven centres, driven
/// axes, platform centre, platform rotation, payload centre).
struct Bodies {
    master_centres: [Vector3<f64>; 3],
    driven_centres: [Vector3<f64>; 3],
    driven_axes: [Vector3<f64>; 3],
    platform: Vector3<f64>,
    rotation: Matrix3<f64>,
    payload: Vector3<f64>,
}

fn bodies(mech: &Mechanism, q: &Vector3<f64>) -> Bodies {
    let pose = forward_kinematics(mech, q).unwrap();
    let s = spherical_joints(mech, q);
    let legs = mech.legs();
    let d: [Vector3<f64>; 3] = std::array::from_fn(|i| {
        pose.position + pose.rotation * (mech.params().platform_radius * legs[i].radial)
    });
    Bodies {
        master_centres: std::array::from_fn(|i| 0.5 * (legs[i].base_joint + s[i])),
        driven_centres: std::array::from_fn(|i| 0.5 * (s[i] + d[i])),
        driven_axes: std::array::from_fn(|i| (d[i] - s[i]) / mech.params().driven_length),
        platform: pose.position,
        rotation: platform_rotation(&pose.position),
        payload: pose.position + pose.rotation * mech.payload().unwrap().offset,
    }
}

fn ke_by_bodies(mech: &Mechanism, q: &Vector3<f64>, qd: &Vector3<f64>) -> f64 {
    let h = 1e-6;
    let (bp, bm) = (bodies(mech, &(q + h * qd)), bodies(mech, &(q - h * qd)));
    let b0 = bodies(mech, q);
    let rate = |a: &Vector3<f64>, b: &Vector3<f64>| (a - b) / (2.0 * h);
    let p = mech.params();
    let mut ke = 0.0;
    for i in 0..3 {
        // Rotor and master link: the link turns about -t_i at alpha_i'.
        ke += 0.5 * p.motor_inertia * qd[i] * qd[i];
        ke +=
            0.5 * p.master_mass * rate(&bp.master_centres[i], &bm.master_centres[i]).norm_squared();
        ke += 0.5 * mech.master_link_inertia() * qd[i] * qd[i];
        ke +=
            0.5 * p.driven_mass * rate(&bp.driven_centres[i], &bm.driven_centres[i]).norm_squared();
        // Slender rod: |omega_perp| = |d e1/dt|.
        ke += 0.5
            * mech.driven_link_inertia()
            * rate(&bp.driven_axes[i], &bm.driven_axes[i]).norm_squared();
    }
    let omega_skew = (bp.rotation - bm.rotation) / (2.0 * h) * b0.rotation.transpose();
    let omega = Vector3::new(omega_skew[(2, 1)], omega_skew[(0, 2)], omega_skew[(1, 0)]);
    let r = p.platform_radius;
    let ring = b0.rotation
        * Matrix3::from_diagonal(&Vector3::new(0.5, 0.5, 1.0))
        * (p.platform_mass * r * r)
        * b0.rotation.transpose();
    ke += 0.5 * p.platform_mass * rate(&bp.platform, &bm.platform).norm_squared();
    ke += 0.5 * omega.dot(&(ring * omega));
    let load = mech.payload().unwrap();
    let i_load = b0.rotation * load.inertia * b0.rotation.transpose();
    ke += 0.5 * load.mass * rate(&bp.payload, &bm.payload).norm_squared();
    ke += 0.5 * omega.dot(&(i_load * omega));
    ke
}

/// With the driven link's mass as two halves at its ends (`I_t = m_s L_B^2 / 4`)
/// the full model's `M` and `g` are the lumped ones, and the two `c` differ by
/// exactly the platform's rotational terms that eq. 14 leaves out, which the
/// consistent lumped variant adds back.
#[test]
fn the_papers_lumping_is_exact_for_a_driven_link_of_two_halves() {
    let l = 0.1;
    let ms = 0.015;
    let mech = MechanismConfig {
        driven_link_inertia: Some(ms * l * l / 4.0),
        ..Default::default()
    }
    .build()
    .unwrap();
    let full = FullModel::new(mech.clone());
    let paper = LumpedModel::new(mech.clone()).unwrap();
    let consistent = LumpedModel::with_variant(mech, LumpedVariant::Consistent).unwrap();
    let mut largest_rotational_term = 0.0f64;
    for k in 0..50 {
        let t = 0.13 * k as f64;
        let q = config(
            t,
            0.01 * (2.0 * t).cos(),
            -0.01 * t.sin(),
            0.02 * (0.5 * t).sin(),
        );
        let qd = Vector3::new(
            (3.0 * t).sin(),
            2.0 * (t + 1.0).cos(),
            -1.5 * (0.7 * t).sin(),
        );
        let (kin, f) = full.evaluate(&q, &qd).unwrap();
        let p = paper.terms(&kin);
        let c = consistent.terms(&kin);
        let mscale = f.mass_matrix.abs().max();
        assert!((f.mass_matrix - p.mass_matrix).abs().max() < 1e-12 * mscale);
        assert!((f.gravity - p.gravity).abs().max() < 1e-12 * f.gravity.abs().max());
        let cscale = f.velocity_product.abs().max();
        assert!((f.velocity_product - c.velocity_product).abs().max() < 1e-12 * cscale);
        // The difference is J_w^T (J_m dJ_w/dt qd + omega x J_m omega).
        let j0 = {
            let r = 0.02;
            let mm = 0.05;
            let a = mm * r * r / 2.0 + 3.0 * ms * r * r / 4.0;
            Matrix3::from_diagonal(&Vector3::new(a, a, 2.0 * a))
        };
        let jm = kin.rotation * j0 * kin.rotation.transpose();
        let rot = kin.omega_jacobian.transpose()
            * (jm * kin.omega_jacobian_dot_qd + kin.omega.cross(&(jm * kin.omega)));
        assert!((f.velocity_product - p.velocity_product - rot).abs().max() < 1e-12 * cscale);
        largest_rotational_term = largest_rotational_term.max(rot.abs().max() / cscale);
    }
    assert!(
        largest_rotational_term > 1e-3,
        "the rotational terms must matter: {largest_rotational_term}"
    );
}

#[test]
fn bad_states_are_errors_not_nans() {
    let full = FullModel::new(Mechanism::default());
    let q = config(0.0, 0.0, 0.0, 0.0);
    let e = full
        .evaluate(&Vector3::new(f64::NAN, 0.0, 0.0), &Vector3::zeros())
        .unwrap_err();
    assert!(
        e.to_string().contains("non-finite") && e.to_string().contains("`q`"),
        "{e}"
    );
    let e = full
        .evaluate(&q, &Vector3::new(0.0, f64::INFINITY, 0.0))
        .unwrap_err();
    assert!(e.to_string().contains("`qd`"), "{e}");
    let e = full
        .forward_dynamics(&q, &Vector3::zeros(), &Vector3::new(f64::NAN, 0.0, 0.0))
        .unwrap_err();
    assert!(e.to_string().contains("`tau`"), "{e}");
    let e = full
        .inverse_dynamics(&q, &Vector3::zeros(), &Vector3::new(0.0, 0.0, f64::NAN))
        .unwrap_err();
    assert!(e.to_string().contains("`qdd`"), "{e}");
    // All three links folded straight down: the spherical joints are collinear
    // with nothing to hold the platform, outside the workspace.
    let down = Vector3::repeat(-std::f64::consts::FRAC_PI_2);
    let e = full.evaluate(&down, &Vector3::zeros()).unwrap_err();
    assert!(
        e.to_string().contains("degenerate") || e.to_string().contains("singular"),
        "{e}"
    );
    let e = MechanismConfig {
        payload_mass: Some(-0.2),
        ..Default::default()
    }
    .build()
    .unwrap_err();
    assert!(e.to_string().contains("payload_mass"), "{e}");
    let e = LumpedModel::new(payload_mech()).unwrap_err();
    assert!(e.to_string().contains("payload"), "{e}");
}

#[test]
fn a_singular_configuration_is_refused_with_its_measure() {
    // At the edge of a leg's reach the two roots of a cos + b sin = c merge,
    // which is where B_ii = p . dS_i/dalpha_i vanishes: bisect along a ray
    // from the home pose to the last point leg 3 reaches.
    let mech = Mechanism::default();
    let home = Vector3::new(0.0, 0.0, 0.09);
    let dir = Vector3::new(-1.0, 0.0, 0.3).normalize();
    let reach3 = |s: f64| {
        spw::kinematics::leg_angle(&mech, 2, &(home + s * dir), spw::kinematics::KneeMode::Out)
    };
    let (mut lo, mut hi) = (0.0, 0.2);
    assert!(reach3(hi).is_err());
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if reach3(mid).is_ok() {
            lo = mid
        } else {
            hi = mid
        }
    }
    let p = home + lo * dir;
    let q = inverse_kinematics(&mech, &p, KNEE_OUT).unwrap();
    let e = FullModel::new(mech)
        .evaluate(&q, &Vector3::zeros())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("B_33") && e.contains("serial singularity"),
        "{e}"
    );
}

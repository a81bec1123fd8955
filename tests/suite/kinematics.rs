//! Verification of the exact kinematics (docs/model.md sections 1-3 and the paper's section IV).
//!
//! Every derivative the library returns is checked against finite differences of
//! the positions and rotations it returns, and every position against the
//! geometry of docs/model.md rebuilt here from its formulas (not from the library's
//! internals). Workspace samples are wide: joint angles drawn in
//! `[-0.2, 1.4]^3` rad (platform centres from about 20 mm below the base to
//! 200 mm above it, tilts beyond 60 degrees), kept where `cond J < 50`, and
//! platform centres drawn within 5 mm of the paper's whole trajectory.
//!
//! Finite differences use the fourth-order central stencils with step `h`; their
//! error is about `h^4 |f^(5)| + eps |f| / h^k` (`k` the order of the
//! derivative). Each step below is the one that minimises that error, and each
//! tolerance is 30 to 300 times the largest error seen over 20,000 samples.

use std::f64::consts::PI;

use nalgebra::{Matrix3, SMatrix, Vector3};
use proptest::prelude::*;
use spw::kinematics::{
    KNEE_OUT, KinematicsData, KneeMode, SingularityLimits, WorkingMode, forward_kinematics,
    inverse_kinematics, leg_angle, platform_rotation, singularity_measures, spherical_joints,
    wrap_angle,
};
use spw::trajectory::{PaperTrajectory, TaskTrajectory, task_to_joint};
use spw::{Error, Mechanism, MechanismConfig, MechanismParams};

/// The paper's geometry (the paper's section IV): `R = r = 0.02 m`, `L_A = L_B = 0.1 m`.
const RADIUS: f64 = 0.02;
const LENGTH: f64 = 0.1;

fn mech() -> Mechanism {
    Mechanism::default()
}

// ---------------------------------------------------------------- the geometry of docs/model.md, rebuilt

/// `u_i = Rz(beta_i) x` with `beta_i = (6 - 2i) pi / 3`, legs numbered from 1.
fn radial(leg: usize) -> Vector3<f64> {
    let beta = (6.0 - 2.0 * leg as f64) * PI / 3.0;
    Vector3::new(beta.cos(), beta.sin(), 0.0)
}

fn tangential(leg: usize) -> Vector3<f64> {
    Vector3::z().cross(&radial(leg))
}

/// `B_i = R u_i`.
fn base_joint(leg: usize) -> Vector3<f64> {
    RADIUS * radial(leg)
}

/// `S_i = B_i + L_A (cos alpha u_i + sin alpha z)`.
fn knee(leg: usize, alpha: f64) -> Vector3<f64> {
    base_joint(leg) + LENGTH * (alpha.cos() * radial(leg) + alpha.sin() * Vector3::z())
}

/// `dS_i/dalpha_i`.
fn knee_tangent(leg: usize, alpha: f64) -> Vector3<f64> {
    LENGTH * (-alpha.sin() * radial(leg) + alpha.cos() * Vector3::z())
}

/// The mirror through the plane that bisects `O_B O_D` (docs/model.md section 1).
fn mirror(p: &Vector3<f64>, x: &Vector3<f64>) -> Vector3<f64> {
    let n = p.normalize();
    x - 2.0 * (n.dot(x) - 0.5 * p.norm()) * n
}

/// The vector of a skew-symmetric matrix (its skew part, to be exact).
fn vee(m: &Matrix3<f64>) -> Vector3<f64> {
    0.5 * Vector3::new(
        m[(2, 1)] - m[(1, 2)],
        m[(0, 2)] - m[(2, 0)],
        m[(1, 0)] - m[(0, 1)],
    )
}

fn skew(w: &Vector3<f64>) -> Matrix3<f64> {
    w.cross_matrix()
}

// ---------------------------------------------------------------- finite differences

/// `f'(0)` by the fourth-order central stencil.
fn d1<const R: usize, const C: usize>(
    f: impl Fn(f64) -> SMatrix<f64, R, C>,
    h: f64,
) -> SMatrix<f64, R, C> {
    (f(-2.0 * h) - f(-h) * 8.0 + f(h) * 8.0 - f(2.0 * h)) / (12.0 * h)
}

/// `f''(0)` by the fourth-order central stencil.
fn d2<const R: usize, const C: usize>(
    f: impl Fn(f64) -> SMatrix<f64, R, C>,
    h: f64,
) -> SMatrix<f64, R, C> {
    (-f(-2.0 * h) + f(-h) * 16.0 - f(0.0) * 30.0 + f(h) * 16.0 - f(2.0 * h)) / (12.0 * h * h)
}

/// Largest entry of `a - b` relative to the largest entry of `b`.
fn rel_err<const R: usize, const C: usize>(a: &SMatrix<f64, R, C>, b: &SMatrix<f64, R, C>) -> f64 {
    (a - b).amax() / b.amax()
}

// ---------------------------------------------------------------- samples

prop_compose! {
    /// Joint angles in the box `[-0.2, 1.4]^3` rad.
    fn joint_box()(a1 in -0.2f64..1.4, a2 in -0.2f64..1.4, a3 in -0.2f64..1.4) -> Vector3<f64> {
        Vector3::new(a1, a2, a3)
    }
}

prop_compose! {
    /// Joint rates in `[-2, 2]^3` rad/s.
    fn joint_rates()(a in -2.0f64..2.0, b in -2.0f64..2.0, c in -2.0f64..2.0) -> Vector3<f64> {
        Vector3::new(a, b, c)
    }
}

prop_compose! {
    /// Joint accelerations in `[-5, 5]^3` rad/s^2.
    fn joint_accelerations()(a in -5.0f64..5.0, b in -5.0f64..5.0, c in -5.0f64..5.0) -> Vector3<f64> {
        Vector3::new(a, b, c)
    }
}

prop_compose! {
    /// A platform centre within 5 mm (per axis) of the paper's trajectory.
    fn near_paper_path()(t in 0.0f64..=5.0, dx in -5e-3f64..5e-3, dy in -5e-3f64..5e-3, dz in -5e-3f64..5e-3)
        -> Vector3<f64> {
        PaperTrajectory::default().task_point(t).p + Vector3::new(dx, dy, dz)
    }
}

/// Knee out on every leg (`B_ii > 0` with a margin) and `cond J < 50`.
fn well_conditioned_knee_out(q: &Vector3<f64>) -> bool {
    singularity_measures(&mech(), q)
        .map(|s| s.cond_j < 50.0 && s.b_normalized.min() > 0.05)
        .unwrap_or(false)
}

/// `cond J < 50` in whatever working mode the legs are.
fn well_conditioned(q: &Vector3<f64>) -> bool {
    singularity_measures(&mech(), q)
        .map(|s| s.cond_j < 50.0 && s.b_normalized.abs().min() > 0.05)
        .unwrap_or(false)
}

/// The working mode of each leg, from the sign of `B_ii`.
fn modes_of(q: &Vector3<f64>) -> WorkingMode {
    let b = singularity_measures(&mech(), q).unwrap().b;
    std::array::from_fn(|i| {
        if b[i] > 0.0 {
            KneeMode::Out
        } else {
            KneeMode::In
        }
    })
}

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: 1000,
        max_global_rejects: 4000,
        ..ProptestConfig::default()
    }
}

// ---------------------------------------------------------------- position

proptest! {
    #![proptest_config(config())]

    /// `fk(ik(p)) = p` to 1e-12 m, knee out and knee in, and `ik(fk(q)) = q`.
    #[test]
    fn ik_and_fk_invert_each_other(q in joint_box()) {
        prop_assume!(well_conditioned(&q));
        let m = mech();
        let p = forward_kinematics(&m, &q).unwrap().position;
        let q_back = inverse_kinematics(&m, &p, modes_of(&q)).unwrap();
        prop_assert!((q_back - q).amax() < 1e-12, "q = {q}, ik(fk(q)) = {q_back}");
        for mode in [KNEE_OUT, [KneeMode::In; 3]] {
            let qm = inverse_kinematics(&m, &p, mode).unwrap();
            let p_back = forward_kinematics(&m, &qm).unwrap().position;
            prop_assert!((p_back - p).amax() < 1e-12, "{mode:?}: p = {p}, fk(ik(p)) = {p_back}");
        }
    }

    /// The same near the paper's trajectory, where the prototype works.
    #[test]
    fn ik_and_fk_invert_each_other_near_the_paper_path(p in near_paper_path()) {
        let m = mech();
        let q = inverse_kinematics(&m, &p, KNEE_OUT).unwrap();
        let p_back = forward_kinematics(&m, &q).unwrap().position;
        prop_assert!((p_back - p).amax() < 1e-12, "p = {p}, fk(ik(p)) = {p_back}");
        let q_back = inverse_kinematics(&m, &p_back, KNEE_OUT).unwrap();
        prop_assert!((q_back - q).amax() < 1e-12);
    }

    /// Both branches satisfy the mirror condition `2 p . S_i = |p|^2`; knee out has
    /// `p . dS_i/dalpha_i > 0` and knee in `< 0`; angles lie in `(-pi, pi]`.
    #[test]
    fn branches_satisfy_the_mirror_condition(q in joint_box()) {
        prop_assume!(well_conditioned_knee_out(&q));
        let m = mech();
        let p = forward_kinematics(&m, &q).unwrap().position;
        for (mode, sign) in [(KneeMode::Out, 1.0), (KneeMode::In, -1.0)] {
            let qm = inverse_kinematics(&m, &p, [mode; 3]).unwrap();
            for i in 0..3 {
                let alpha = qm[i];
                prop_assert!(alpha > -PI && alpha <= PI, "angle {alpha} outside (-pi, pi]");
                prop_assert_eq!(leg_angle(&m, i, &p, mode).unwrap(), alpha);
                let s = knee(i + 1, alpha);
                let residual = 2.0 * p.dot(&s) - p.norm_squared();
                prop_assert!(residual.abs() < 1e-15, "{mode:?} leg {}: 2 p.S - |p|^2 = {residual:e}", i + 1);
                let b = p.dot(&knee_tangent(i + 1, alpha));
                // well_conditioned_knee_out keeps |B_ii| / (|p| l) above 0.05
                prop_assert!(sign * b > 0.05 * p.norm() * LENGTH, "{mode:?} leg {}: B_ii = {b:e}", i + 1);
            }
        }
    }

    /// `R_D` is a proper rotation; `D_i = p + R_D r u_i` is the mirror image of
    /// `B_i`, its axis `R_D t_i` the mirror image of `t_i`; the links keep their lengths.
    #[test]
    fn the_platform_is_the_mirror_image_of_the_base(q in joint_box()) {
        prop_assume!(well_conditioned(&q));
        let m = mech();
        let pose = forward_kinematics(&m, &q).unwrap();
        let (p, r) = (pose.position, pose.rotation);
        prop_assert!((r.transpose() * r - Matrix3::identity()).amax() < 1e-14);
        prop_assert!((r.determinant() - 1.0).abs() < 1e-14);
        prop_assert_eq!(r, platform_rotation(&p));
        let s = spherical_joints(&m, &q);
        for i in 0..3 {
            let leg = i + 1;
            prop_assert!((s[i] - knee(leg, q[i])).amax() < 1e-17);
            let d = p + r * (RADIUS * radial(leg));
            prop_assert!((d - mirror(&p, &base_joint(leg))).amax() < 1e-16, "leg {leg}: D = {d}");
            let axis = r * tangential(leg);
            let mirrored_axis = mirror(&p, &tangential(leg)) - mirror(&p, &Vector3::zeros());
            prop_assert!((axis - mirrored_axis).amax() < 1e-15);
            prop_assert!(((d - s[i]).norm() - LENGTH).abs() < 1e-16, "|D_{leg} - S_{leg}| = {}", (d - s[i]).norm());
            prop_assert!(((s[i] - base_joint(leg)).norm() - LENGTH).abs() < 1e-16);
        }
    }

    /// `wrap_angle` lands in `(-pi, pi]` and moves by whole turns only.
    #[test]
    fn angles_wrap_into_the_half_open_interval(a in -50.0f64..50.0) {
        let w = wrap_angle(a);
        prop_assert!(w > -PI && w <= PI);
        let turns = (a - w) / (2.0 * PI);
        prop_assert!((turns - turns.round()).abs() < 1e-13);
    }
}

#[test]
fn wrap_angle_edges() {
    assert_eq!(wrap_angle(PI), PI);
    assert_eq!(wrap_angle(-PI), PI);
    assert_eq!(wrap_angle(0.0), 0.0);
    assert!((wrap_angle(3.0 * PI) - PI).abs() < 1e-15);
    assert!((wrap_angle(-3.0 * PI) - PI).abs() < 1e-15);
    assert!((wrap_angle(2.0 * PI)).abs() < 1e-15);
}

/// On the z axis every leg has the same angle and the platform is parallel to
/// the base: `sin alpha = z / (2 l)` with the knee-out branch the smaller angle.
#[test]
fn on_the_axis_the_platform_is_level() {
    let m = mech();
    for z in [0.03, 0.08019, 0.1, 0.15, 0.19] {
        let p = Vector3::new(0.0, 0.0, z);
        let out = inverse_kinematics(&m, &p, KNEE_OUT).unwrap();
        let inn = inverse_kinematics(&m, &p, [KneeMode::In; 3]).unwrap();
        let a = (z / (2.0 * LENGTH)).asin();
        for i in 0..3 {
            assert!((out[i] - a).abs() < 1e-14, "{out}");
            assert!((inn[i] - (PI - a)).abs() < 1e-14, "{inn}");
        }
        let pose = forward_kinematics(&m, &out).unwrap();
        assert!((pose.position - p).amax() < 1e-16);
        assert!((pose.rotation - Matrix3::identity()).amax() < 1e-15);
    }
}

// ---------------------------------------------------------------- velocity and acceleration

proptest! {
    #![proptest_config(config())]

    /// `J` against central differences of `fk`, to 1e-9 relative (step 5e-4 rad;
    /// errors seen up to 3e-12).
    #[test]
    fn jacobian_matches_finite_differences(q in joint_box()) {
        prop_assume!(well_conditioned(&q));
        let m = mech();
        let k = KinematicsData::compute(&m, &q, &Vector3::zeros()).unwrap();
        let fk = |q: Vector3<f64>| forward_kinematics(&m, &q).unwrap().position;
        let fd = Matrix3::from_columns(&std::array::from_fn::<_, 3, _>(|j| {
            d1(|s| fk(q + s * Vector3::ith(j, 1.0)), 5e-4)
        }));
        prop_assert!(rel_err(&k.jacobian, &fd) < 1e-9, "J = {}, fd = {fd}, err {:e}", k.jacobian, rel_err(&k.jacobian, &fd));
        prop_assert!((k.p - fk(q)).amax() == 0.0);
        // A dp = B dq/dt holds for the returned matrices (eq. 22).
        let b = Matrix3::from_diagonal(&k.b);
        prop_assert!((k.a * k.jacobian - b).amax() < 1e-15 * k.a.amax() * k.jacobian.amax() * 10.0);
    }

    /// `dJ/dt dq/dt` against differences of `J(q + s qd) qd` along `s` (1e-9
    /// relative, step 2e-4; errors seen up to 3e-11), and `ddp = J qdd + dJ/dt qd`
    /// against the second difference of `p(q(t))` along `q(t) = q0 + qd t + qdd t^2 / 2`
    /// (1e-7 relative, step 1e-3 s; errors seen up to 1.1e-9).
    #[test]
    fn jacobian_dot_matches_finite_differences(q in joint_box(), qd in joint_rates(), qdd in joint_accelerations()) {
        prop_assume!(well_conditioned(&q));
        let m = mech();
        let k = KinematicsData::compute(&m, &q, &qd).unwrap();
        prop_assert_eq!(k.p_dot, k.jacobian * qd);
        let jac = |q: Vector3<f64>| KinematicsData::compute(&m, &q, &Vector3::zeros()).unwrap().jacobian;
        let fd = d1(|s| jac(q + s * qd) * qd, 2e-4);
        let scale = k.jacobian.amax() * qd.amax() * qd.amax();
        prop_assert!((k.jacobian_dot_qd - fd).amax() < 1e-9 * scale,
            "dJ qd = {}, fd = {fd}", k.jacobian_dot_qd);

        let path = |t: f64| q + qd * t + qdd * (0.5 * t * t);
        let fk = |q: Vector3<f64>| forward_kinematics(&m, &q).unwrap().position;
        let ddp = d2(|t| fk(path(t)), 1e-3);
        let acc = k.platform_acceleration(&qdd);
        let scale = scale + k.jacobian.amax() * qdd.amax();
        prop_assert!((acc - ddp).amax() < 1e-7 * scale, "J qdd + dJ qd = {acc}, fd = {ddp}");
        let dp = d1(|t| fk(path(t)), 2e-4);
        prop_assert!((k.p_dot - dp).amax() < 1e-9 * k.jacobian.amax() * qd.amax());
    }

    /// `omega = J_w qd` is the vector of `dR_D/dt R_D^T`, and
    /// `J_w qdd + dJ_w/dt qd` is the vector of `d2R_D/dt2 R_D^T - [omega]x^2`,
    /// both by differences of `platform_rotation` along `q(t)` (no library
    /// angular velocity used); `d omega/dt` also against differences of the
    /// library's own `omega(t)`. Steps 2e-4 s for first differences (tolerance
    /// 1e-9 relative, errors seen up to 3e-11), 1e-3 s for second (1e-7, seen 1.3e-9).
    #[test]
    fn angular_velocity_matches_the_rotation(q in joint_box(), qd in joint_rates(), qdd in joint_accelerations()) {
        prop_assume!(well_conditioned(&q));
        let m = mech();
        let k = KinematicsData::compute(&m, &q, &qd).unwrap();
        prop_assert_eq!(k.omega, k.omega_jacobian * qd);
        prop_assert_eq!(k.rotation, platform_rotation(&k.p));
        prop_assert!((k.n - k.p / k.p.norm()).amax() < 1e-16 && (k.p_norm - k.p.norm()).abs() < 1e-17);
        let path = |t: f64| q + qd * t + qdd * (0.5 * t * t);
        let rot = |t: f64| forward_kinematics(&m, &path(t)).unwrap().rotation;
        let r0 = rot(0.0);
        let w_skew = d1(rot, 2e-4) * r0.transpose();
        let w_fd = vee(&w_skew);
        let wscale = k.omega_jacobian.amax() * qd.amax();
        // dR R^T is skew-symmetric for a rotation.
        prop_assert!((w_skew + w_skew.transpose()).amax() < 1e-9 * wscale);
        prop_assert!((k.omega - w_fd).amax() < 1e-9 * wscale, "omega = {}, fd = {w_fd}", k.omega);
        // The platform does not spin about the mirror normal (omega = 2 n x dn/dt).
        prop_assert!(k.omega.dot(&k.n).abs() < 1e-15 * wscale);

        let alpha = k.angular_acceleration(&qdd);
        let ascale = k.omega_jacobian.amax() * (qd.amax().powi(2) + qdd.amax());
        let dd_skew = d2(rot, 1e-3) * r0.transpose() - skew(&k.omega) * skew(&k.omega);
        prop_assert!((alpha - vee(&dd_skew)).amax() < 1e-7 * ascale,
            "J_w qdd + dJ_w qd = {alpha}, fd = {}", vee(&dd_skew));
        let omega_at = |t: f64| {
            let qdot = qd + qdd * t;
            KinematicsData::compute(&m, &path(t), &qdot).unwrap().omega
        };
        let alpha_fd = d1(omega_at, 2e-4);
        prop_assert!((alpha - alpha_fd).amax() < 1e-9 * ascale, "J_w qdd + dJ_w qd = {alpha}, fd = {alpha_fd}");
    }

    /// `KinematicsData` agrees with the position kinematics it is built on.
    #[test]
    fn kinematics_data_is_consistent(q in joint_box(), qd in joint_rates()) {
        prop_assume!(well_conditioned(&q));
        let m = mech();
        let k = KinematicsData::compute(&m, &q, &qd).unwrap();
        prop_assert_eq!(k.q, q);
        prop_assert_eq!(k.qd, qd);
        let pose = forward_kinematics(&m, &q).unwrap();
        prop_assert_eq!(k.p, pose.position);
        prop_assert!((k.rotation - pose.rotation).amax() < 1e-16);
        for i in 0..3 {
            prop_assert!((k.knees[i] - knee(i + 1, q[i])).amax() < 1e-17);
            prop_assert!((k.knee_tangents[i] - knee_tangent(i + 1, q[i])).amax() < 1e-17);
            prop_assert!(((k.a.row(i).transpose() - (k.p - k.knees[i])).amax()) < 1e-17);
            prop_assert!((k.b[i] - k.p.dot(&k.knee_tangents[i])).abs() < 1e-18);
        }
    }

    /// The singularity measures agree with their definitions; `cond J` with the
    /// ratio of the extreme singular values of `J` from an SVD, to 1e-12 relative
    /// or 16 eps cond J, whichever is larger: the smallest singular value is known
    /// only to about eps times the largest, so near a singularity both routes to
    /// `cond J` carry a relative error of order eps cond J (seen: 4.2e-11 at
    /// cond J = 6.0e4, about 3 eps cond J).
    #[test]
    fn singularity_measures_match_their_definitions(q in joint_box()) {
        let m = mech();
        let Ok(k) = KinematicsData::compute(&m, &q, &Vector3::zeros()) else {
            return Err(TestCaseError::reject("near a singularity"));
        };
        let s = singularity_measures(&m, &q).unwrap();
        let det = k.a.determinant();
        prop_assert!((s.det_a - det).abs() < 1e-14 * det.abs());
        let rows = k.a.row(0).norm() * k.a.row(1).norm() * k.a.row(2).norm();
        prop_assert!((s.det_a_normalized - det / rows).abs() < 1e-14);
        prop_assert!(s.det_a_normalized.abs() <= 1.0);
        prop_assert_eq!(s.b, k.b);
        let bn = k.b / (k.p.norm() * LENGTH);
        prop_assert!((s.b_normalized - bn).amax() < 1e-15);
        let sv = k.jacobian.singular_values();
        let cond = sv.max() / sv.min();
        let tolerance = 1e-12_f64.max(16.0 * f64::EPSILON * cond);
        prop_assert!(
            (s.cond_j - cond).abs() < tolerance * cond,
            "cond J = {}, from the SVD {cond}",
            s.cond_j
        );
        prop_assert!(s.cond_j >= 1.0 - 1e-14);
    }
}

/// Where two singular values of `J` coincide (every leg at the same angle, the
/// platform centre on the axis: `J` is symmetric under the 120 degree turn), the
/// condition number is still exact.
#[test]
fn condition_number_is_exact_at_repeated_singular_values() {
    let m = mech();
    for k in 0..=300 {
        let alpha = -0.3 + 1.8 * k as f64 / 300.0;
        let q = Vector3::repeat(alpha);
        let Ok(data) = KinematicsData::compute(&m, &q, &Vector3::zeros()) else {
            continue;
        };
        let sv = data.jacobian.singular_values();
        let cond = sv.max() / sv.min();
        let s = singularity_measures(&m, &q).unwrap();
        assert!(
            (s.cond_j - cond).abs() < 1e-12 * cond,
            "alpha = {alpha}: cond J = {}, from the SVD {cond}",
            s.cond_j
        );
    }
}

/// The case CI's proptest found (stop 9): `cond J = 6.0e4`, where the two
/// routes to `cond J` differ by 4.2e-11 relative. Both are right to their
/// conditioning: the bound is 16 eps cond J, and a far tighter one would fail.
#[test]
fn condition_number_near_a_singularity_agrees_to_its_conditioning() {
    let m = mech();
    let q = Vector3::new(
        -0.07833504563186075,
        0.07389261830050846,
        0.004504561393817503,
    );
    let data = KinematicsData::compute(&m, &q, &Vector3::zeros()).unwrap();
    let sv = data.jacobian.singular_values();
    let cond = sv.max() / sv.min();
    let s = singularity_measures(&m, &q).unwrap();
    assert!((5.0e4..7.0e4).contains(&s.cond_j), "cond J = {}", s.cond_j);
    let relative = (s.cond_j - cond).abs() / cond;
    assert!(
        relative < 16.0 * f64::EPSILON * cond,
        "relative difference {relative:e}"
    );
}

// ---------------------------------------------------------------- the paper's trajectory

/// Reachable all along (5001 points), `cond J <= 2.4`, `alpha` spanning about
/// 0 to 83 degrees (the paper's section IV).
#[test]
fn the_paper_trajectory_is_reachable_and_well_conditioned() {
    let m = mech();
    let traj = PaperTrajectory::default();
    assert_eq!(traj.duration(), 5.0);
    let (mut lo, mut hi, mut worst) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64);
    for k in 0..=5000 {
        let t = traj.duration() * k as f64 / 5000.0;
        let p = traj.task_point(t).p;
        let q = inverse_kinematics(&m, &p, KNEE_OUT).unwrap_or_else(|e| panic!("t = {t}: {e}"));
        let s = singularity_measures(&m, &q).unwrap();
        assert!(s.b_normalized.min() > 0.4, "t = {t}: {s:?}");
        assert!(s.det_a_normalized.abs() > 0.7, "t = {t}: {s:?}");
        worst = worst.max(s.cond_j);
        lo = lo.min(q.min());
        hi = hi.max(q.max());
    }
    assert!(worst <= 2.4, "max cond J = {worst}");
    assert!(worst > 2.2, "max cond J = {worst}");
    let (lo, hi) = (lo.to_degrees(), hi.to_degrees());
    assert!(
        lo.abs() < 1.0 && (hi - 83.0).abs() < 1.0,
        "alpha spans {lo} to {hi} deg"
    );
}

/// The path's analytic derivatives are those of its position.
#[test]
fn the_paper_trajectory_derivatives_are_consistent() {
    let traj = PaperTrajectory::default();
    for k in 0..=50 {
        let t = 0.01 + 4.98 * k as f64 / 50.0;
        let tp = traj.task_point(t);
        let v = d1(|s| traj.task_point(t + s).p, 1e-3);
        let a = d1(|s| traj.task_point(t + s).v, 1e-3);
        assert!(
            (tp.v - v).amax() < 1e-12 && (tp.a - a).amax() < 1e-12,
            "t = {t}"
        );
    }
    let p0 = traj.task_point(0.0).p;
    assert_eq!(p0, Vector3::new(0.0, 0.0, 0.08019));
    let p5 = traj.task_point(5.0).p;
    assert!((p5 - Vector3::new(0.05 * 5f64.sin(), 0.05 * 5f64.sin(), 0.13019)).amax() < 1e-16);
}

/// `task_to_joint`: `qd` and `qdd` against differences of `ik` along the path,
/// and the defining equations `J qd = v`, `J qdd + dJ qd = a` (steps 1e-3 s;
/// errors seen 1e-12 rad/s and 2e-9 rad/s^2).
#[test]
fn task_to_joint_matches_differences_of_ik() {
    let m = mech();
    let traj = PaperTrajectory::default();
    let ik = |t: f64| inverse_kinematics(&m, &traj.task_point(t).p, KNEE_OUT).unwrap();
    for k in 0..=200 {
        // Inside [0, 5] so that the stencil stays on the path; the path is
        // analytic, so it extends past its ends for the t = 0 and t = 5 points.
        let t = 5.0 * k as f64 / 200.0;
        let tp = traj.task_point(t);
        let jp = task_to_joint(&m, &tp, KNEE_OUT).unwrap();
        assert_eq!(jp.q, ik(t));
        let qd = d1(|s| ik(t + s), 1e-3);
        let qdd = d2(|s| ik(t + s), 1e-3);
        assert!(
            (jp.qd - qd).amax() < 1e-10,
            "t = {t}: qd = {}, fd = {qd}",
            jp.qd
        );
        assert!(
            (jp.qdd - qdd).amax() < 1e-7,
            "t = {t}: qdd = {}, fd = {qdd}",
            jp.qdd
        );
        let kd = KinematicsData::compute(&m, &jp.q, &jp.qd).unwrap();
        assert!((kd.p_dot - tp.v).amax() < 1e-16);
        assert!((kd.platform_acceleration(&jp.qdd) - tp.a).amax() < 1e-16);
    }
}

// ---------------------------------------------------------------- bad input

fn build_err(cfg: MechanismConfig) -> String {
    cfg.build().unwrap_err().to_string()
}

/// Every numeric key: non-finite numbers, and the sign each must have.
#[test]
fn every_invalid_mechanism_key_is_named() {
    type Setter = fn(&mut MechanismConfig, f64);
    let positive: [(&str, Setter); 7] = [
        ("base_radius", |c, v| c.base_radius = Some(v)),
        ("platform_radius", |c, v| c.platform_radius = Some(v)),
        ("master_length", |c, v| c.master_length = Some(v)),
        ("driven_length", |c, v| c.driven_length = Some(v)),
        ("master_mass", |c, v| c.master_mass = Some(v)),
        ("driven_mass", |c, v| c.driven_mass = Some(v)),
        ("platform_mass", |c, v| c.platform_mass = Some(v)),
    ];
    let non_negative: [(&str, Setter); 6] = [
        ("motor_inertia", |c, v| c.motor_inertia = Some(v)),
        ("gravity", |c, v| c.gravity = Some(v)),
        ("master_link_inertia", |c, v| {
            c.master_link_inertia = Some(v)
        }),
        ("driven_link_inertia", |c, v| {
            c.driven_link_inertia = Some(v)
        }),
        ("payload_mass", |c, v| c.payload_mass = Some(v)),
        ("payload_offset", |c, v| {
            c.payload_offset = Some([0.0, v, 0.0])
        }),
    ];
    let with = |set: Setter, v: f64| {
        let mut c = MechanismConfig::default();
        set(&mut c, v);
        c
    };
    for (key, set) in positive.iter().chain(non_negative.iter()) {
        for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let e = build_err(with(*set, v));
            assert!(
                e.contains(&format!("`{key}`")) && e.contains("finite"),
                "{key} = {v}: {e}"
            );
        }
    }
    for (key, set) in &positive {
        for v in [0.0, -0.01] {
            let e = build_err(with(*set, v));
            assert!(
                e.contains(&format!("`{key}`")) && e.contains("must be positive"),
                "{key} = {v}: {e}"
            );
        }
    }
    for (key, set) in &non_negative[..5] {
        let e = build_err(with(*set, -1e-3));
        assert!(
            e.contains(&format!("`{key}`"))
                && e.contains("-0.001")
                && e.contains("not be negative"),
            "{key}: {e}"
        );
        // zero is allowed for these
        with(*set, 0.0).build().unwrap();
    }
    let e = build_err(MechanismConfig {
        payload_inertia: Some([[1e-5, 0.0, 0.0], [0.0, f64::NAN, 0.0], [0.0, 0.0, 1e-5]]),
        ..Default::default()
    });
    assert!(
        e.contains("`payload_inertia`") && e.contains("finite"),
        "{e}"
    );
    let e = build_err(MechanismConfig {
        payload_inertia: Some([[1e-5, 2e-6, 0.0], [0.0, 1e-5, 0.0], [0.0, 0.0, 1e-5]]),
        ..Default::default()
    });
    assert!(
        e.contains("`payload_inertia`") && e.contains("symmetric"),
        "{e}"
    );
    let e = build_err(MechanismConfig {
        payload_inertia: Some([[1e-5, 0.0, 0.0], [0.0, 1e-5, 0.0], [0.0, 0.0, -1e-6]]),
        ..Default::default()
    });
    assert!(
        e.contains("`payload_inertia`") && e.contains("semi-definite"),
        "{e}"
    );
    // a complete, valid payload is accepted
    MechanismConfig {
        payload_mass: Some(0.1),
        payload_offset: Some([0.0, 0.0, 0.01]),
        payload_inertia: Some([[1e-5, 0.0, 0.0], [0.0, 1e-5, 0.0], [0.0, 0.0, 2e-5]]),
        ..Default::default()
    }
    .build()
    .unwrap();
}

#[test]
fn geometries_other_than_the_spheroid_are_unsupported() {
    let e = MechanismConfig {
        platform_radius: Some(0.025),
        ..Default::default()
    }
    .build()
    .unwrap_err();
    assert!(matches!(e, Error::Unsupported(_)), "{e:?}");
    let e = e.to_string();
    assert!(
        e.contains("R = r") && e.contains("0.025") && e.contains("0.02"),
        "{e}"
    );
    let e = build_err(MechanismConfig {
        master_length: Some(0.11),
        ..Default::default()
    });
    assert!(
        e.contains("L_A = L_B") && e.contains("0.11") && e.contains("0.1"),
        "{e}"
    );
    // Both changed together is another spheroid wrist, and valid.
    let m = MechanismConfig {
        base_radius: Some(0.03),
        platform_radius: Some(0.03),
        master_length: Some(0.12),
        driven_length: Some(0.12),
        ..Default::default()
    }
    .build()
    .unwrap();
    assert_eq!((m.radius(), m.link_length()), (0.03, 0.12));
    assert!(Mechanism::new(MechanismParams::default()).is_ok());
}

#[test]
fn unknown_mechanism_keys_are_named_in_toml_and_json() {
    let e = toml::from_str::<MechanismConfig>("base_radius = 0.02\nlink_length = 0.1")
        .unwrap_err()
        .to_string();
    assert!(e.contains("link_length"), "{e}");
    let e = serde_json::from_str::<MechanismConfig>(r#"{"base_radius": 0.02, "radius": 0.1}"#)
        .unwrap_err()
        .to_string();
    assert!(e.contains("`radius`"), "{e}");
    // TOML can spell non-finite numbers: they reach the validation and are named.
    let cfg: MechanismConfig = toml::from_str("gravity = nan").unwrap();
    let e = build_err(cfg);
    assert!(e.contains("`gravity`") && e.contains("finite"), "{e}");
    let cfg: MechanismConfig = toml::from_str("platform_mass = -inf").unwrap();
    let e = build_err(cfg);
    assert!(e.contains("`platform_mass`") && e.contains("finite"), "{e}");
}

/// The far side of leg `leg`'s reach along the ray `s d`: `|c| = hypot(a, b)`
/// with `c > 0` (docs/model.md sections 2-3) gives `s = 2 R (d.u) + 2 l hypot(d.u, d_z)`.
fn edge_of_reach(leg: usize, d: &Vector3<f64>) -> f64 {
    let du = d.dot(&radial(leg));
    2.0 * RADIUS * du + 2.0 * LENGTH * du.hypot(d.z)
}

/// The reach function `|c| - hypot(a, b)` of leg `leg` (positive outside its reach).
fn reach_excess(leg: usize, p: &Vector3<f64>) -> f64 {
    let pu = p.dot(&radial(leg));
    let c = p.norm_squared() - 2.0 * RADIUS * pu;
    c.abs() - 2.0 * LENGTH * pu.hypot(p.z)
}

/// A point beyond one leg's reach names that leg, and the distance it reports
/// is the distance to the edge of the reach (to first order).
#[test]
fn unreachable_points_name_the_leg_and_the_distance() {
    let m = mech();
    let e = inverse_kinematics(&m, &Vector3::new(0.0, 0.0, 0.25), KNEE_OUT).unwrap_err();
    let Error::Unreachable { leg, distance, .. } = e else {
        panic!("{e:?}")
    };
    assert_eq!(leg, 1);
    assert!(distance > 0.01 && distance <= 0.05, "{distance}");
    let msg = e.to_string();
    assert!(
        msg.contains("leg 1")
            && msg.contains("[0.000000, 0.000000, 0.250000] m")
            && msg.contains(&format!("{:.4} mm", distance * 1e3)),
        "{msg}"
    );
    for leg in 1..=3 {
        // Lean away from the leg: it runs out of reach first.
        let d = (Vector3::z() - 0.4 * radial(leg)).normalize();
        let s = edge_of_reach(leg, &d);
        for other in (1..=3).filter(|&o| o != leg) {
            assert!(edge_of_reach(other, &d) > s + 0.01);
        }
        let edge = s * d;
        assert!(reach_excess(leg, &edge).abs() < 1e-16);
        let grad = d1(
            |h| Vector3::repeat(reach_excess(leg, &(edge + h * d))),
            1e-6,
        )
        .x;
        assert!(grad > 0.0);
        let normal = Vector3::from_fn(|k, _| {
            d1(
                |h| Vector3::repeat(reach_excess(leg, &(edge + h * Vector3::ith(k, 1.0)))),
                1e-6,
            )
            .x
        })
        .normalize();
        for delta in [1e-6, 1e-4, 1e-3] {
            let p = edge + delta * normal;
            let e = inverse_kinematics(&m, &p, KNEE_OUT).unwrap_err();
            let Error::Unreachable {
                leg: named,
                distance,
                ..
            } = &e
            else {
                panic!("{e:?}")
            };
            assert_eq!(*named, leg);
            assert!(
                (distance - delta).abs() < 20.0 * delta * delta / LENGTH,
                "leg {leg}, {delta} m beyond the edge: reported {distance}"
            );
            assert!(e.to_string().contains(&format!("leg {leg} cannot reach")));
            // the other legs reach it
            for other in (0..3).filter(|&o| o != leg - 1) {
                leg_angle(&m, other, &p, KneeMode::Out).unwrap();
            }
        }
    }
}

/// Points so far away that `|p|^2` overflows still get a finite distance and a
/// readable message (found by this test: the distance was NaN, the point was
/// printed with 300 digits, and `p = (-MAX, -MAX, 0)` gave leg 1 the angle NaN).
#[test]
fn far_points_get_a_finite_distance() {
    let m = mech();
    let far = [
        Vector3::new(1.0, -1.0, 1.0),
        Vector3::new(1e10, -1e10, 1e10),
        Vector3::new(1e160, -1e160, 1e160),
        Vector3::new(1e300, -1e300, 1e300),
        Vector3::new(f64::MAX / 2.0, -f64::MAX / 2.0, f64::MAX / 2.0),
        Vector3::new(-f64::MAX, -f64::MAX, 0.0),
    ];
    for p in far {
        for leg in 0..3 {
            let e = leg_angle(&m, leg, &p, KneeMode::Out).unwrap_err();
            let Error::Unreachable {
                leg: named,
                distance,
                ..
            } = &e
            else {
                panic!("{e:?}")
            };
            assert_eq!(*named, leg + 1);
            // no leg reaches beyond |p| = 2 (R + l)
            let bound = p.amax() - 2.0 * (RADIUS + LENGTH);
            assert!(
                distance.is_finite() && *distance >= bound,
                "{p}: {distance}"
            );
            let msg = e.to_string();
            assert!(!msg.contains("NaN") && !msg.contains("inf"), "{msg}");
            assert!(msg.len() < 150, "{msg}");
        }
    }
    let e = inverse_kinematics(&m, &Vector3::new(1e10, 0.0, 0.0), KNEE_OUT).unwrap_err();
    assert!(
        e.to_string().ends_with("[1.000000e10, 0.000000e0, 0.000000e0] m: leg 1 cannot reach it, out of reach by about 1.0000e10 m"),
        "{e}"
    );
}

/// At the edge of a leg's reach (`B_ii = 0`) the kinematics refuses the
/// configuration and names the leg's measure; `singularity_measures` reports it.
#[test]
fn serial_singularity_names_the_leg() {
    let m = mech();
    // Every leg stretched along z: p = (0, 0, 2 l), B_ii = 0 for all: leg 1 is named first.
    let q = Vector3::repeat(PI / 2.0);
    let e = KinematicsData::compute(&m, &q, &Vector3::zeros()).unwrap_err();
    assert!(
        matches!(
            e,
            Error::Singular {
                measure: "B_11 / (|p| l)",
                ..
            }
        ),
        "{e:?}"
    );
    let msg = e.to_string();
    assert!(
        msg.contains("B_11 / (|p| l)") && msg.contains("serial singularity"),
        "{msg}"
    );
    for leg in 1..=3 {
        let d = (Vector3::z() - 0.4 * radial(leg)).normalize();
        let s = edge_of_reach(leg, &d);
        // Just inside the edge (rounding may put the exact edge a hair outside).
        let q = (0..60)
            .find_map(|k| {
                inverse_kinematics(&m, &(s * (1.0 - 1e-16 * 2f64.powi(k)) * d), KNEE_OUT).ok()
            })
            .expect("a point just inside the reach");
        let sm = singularity_measures(&m, &q).unwrap();
        assert!(sm.b_normalized[leg - 1].abs() < 1e-6, "{sm:?}");
        for other in (0..3).filter(|&o| o != leg - 1) {
            assert!(sm.b_normalized[other] > 0.1, "{sm:?}");
        }
        assert!(sm.cond_j > 1e5, "{sm:?}");
        let e = KinematicsData::compute(&m, &q, &Vector3::zeros()).unwrap_err();
        let Error::Singular {
            measure,
            value,
            limit,
            ..
        } = e
        else {
            panic!("{e:?}")
        };
        assert_eq!(measure, format!("B_{leg}{leg} / (|p| l)"));
        assert!(value.abs() < limit && limit == 1e-6);
        // Looser limits accept it; the knee-in image of B is refused the same way.
        KinematicsData::compute_with_limits(
            &m,
            &q,
            &Vector3::zeros(),
            &SingularityLimits {
                min_det_a: 1e-6,
                min_b: 0.0,
            },
        )
        .unwrap();
    }
}

/// Near the base (all legs nearly flat, `p` near 0) `det A` vanishes: the
/// parallel singularity, named by its measure.
#[test]
fn parallel_singularity_names_det_a() {
    let m = mech();
    for q in [
        Vector3::repeat(1e-7),
        Vector3::new(1e-7, 2e-7, 1.5e-7),
        Vector3::new(-1e-7, -1.2e-7, -0.8e-7),
    ] {
        let sm = singularity_measures(&m, &q).unwrap();
        assert!(sm.det_a_normalized.abs() < 1e-6, "{q}: {sm:?}");
        assert!(sm.cond_j > 1e5, "{q}: {sm:?}");
        let e = KinematicsData::compute(&m, &q, &Vector3::zeros()).unwrap_err();
        assert!(
            matches!(
                e,
                Error::Singular {
                    measure: "det A / (|a1| |a2| |a3|)",
                    ..
                }
            ),
            "{e:?}"
        );
        assert!(e.to_string().contains("parallel singularity"), "{e}");
    }
    // A limit can be set stricter than the default.
    let q = Vector3::new(0.3, 0.5, 0.4);
    let sm = singularity_measures(&m, &q).unwrap();
    let strict = SingularityLimits {
        min_det_a: sm.det_a_normalized.abs() * 1.01,
        min_b: 0.0,
    };
    let e = KinematicsData::compute_with_limits(&m, &q, &Vector3::zeros(), &strict).unwrap_err();
    assert!(matches!(e, Error::Singular { .. }), "{e:?}");
}

/// The forward kinematics has no solution when the spherical joints are
/// collinear or when the mirror plane passes through the base centre.
#[test]
fn forward_kinematics_degenerate_cases() {
    let m = mech();
    // Every master link flat: the knees span the plane z = 0, which holds O_B.
    for q in [Vector3::zeros(), Vector3::repeat(PI)] {
        let e = forward_kinematics(&m, &q).unwrap_err().to_string();
        assert!(e.contains("degenerate") && e.contains("p = 0"), "{e}");
    }
    // cos alpha = -R / l puts a knee on the z axis: all three there are collinear.
    let a = (-RADIUS / LENGTH).acos();
    for q in [
        Vector3::repeat(a),
        Vector3::new(a, a, -a),
        Vector3::new(-a, a, -a),
    ] {
        let e = forward_kinematics(&m, &q).unwrap_err().to_string();
        assert!(e.contains("degenerate") && e.contains("collinear"), "{e}");
        let e = KinematicsData::compute(&m, &q, &Vector3::zeros())
            .unwrap_err()
            .to_string();
        assert!(e.contains("collinear"), "{e}");
        let e = singularity_measures(&m, &q).unwrap_err().to_string();
        assert!(e.contains("collinear"), "{e}");
    }
    let e = inverse_kinematics(&m, &Vector3::zeros(), KNEE_OUT)
        .unwrap_err()
        .to_string();
    assert!(e.contains("base centre"), "{e}");
}

#[test]
fn non_finite_inputs_are_named() {
    let m = mech();
    let good_q = Vector3::new(0.3, 0.4, 0.5);
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let p = Vector3::new(0.0, bad, 0.1);
        assert_eq!(
            inverse_kinematics(&m, &p, KNEE_OUT).unwrap_err(),
            Error::NonFinite("p".into())
        );
        let q = Vector3::new(0.3, 0.4, bad);
        assert_eq!(
            forward_kinematics(&m, &q).unwrap_err(),
            Error::NonFinite("q".into())
        );
        assert_eq!(
            KinematicsData::compute(&m, &q, &Vector3::zeros()).unwrap_err(),
            Error::NonFinite("q".into())
        );
        assert_eq!(
            singularity_measures(&m, &q).unwrap_err(),
            Error::NonFinite("q".into())
        );
        let qd = Vector3::new(bad, 0.0, 0.0);
        assert_eq!(
            KinematicsData::compute(&m, &good_q, &qd).unwrap_err(),
            Error::NonFinite("qd".into())
        );
        assert!(
            Error::NonFinite("qd".into())
                .to_string()
                .contains("non-finite number in `qd`")
        );
    }
}

/// Joint rates so large that the velocity products overflow are an error, not
/// a result holding infinities (found by this test).
#[test]
fn overflowing_joint_rates_are_refused() {
    let m = mech();
    let q = Vector3::new(0.3, 0.4, 0.5);
    for w in [1e160, 1e300] {
        let e = KinematicsData::compute(&m, &q, &Vector3::new(w, -w, w)).unwrap_err();
        assert!(matches!(e, Error::Numerical(_)), "{e:?}");
        let msg = e.to_string();
        assert!(msg.contains("qd") && msg.contains("overflow"), "{msg}");
    }
    let k = KinematicsData::compute(&m, &q, &Vector3::new(1e100, -1e100, 1e100)).unwrap();
    assert!(k.jacobian_dot_qd.iter().all(|v| v.is_finite()));
}

/// Bad points along the way of `task_to_joint` are reported, not turned into numbers.
#[test]
fn task_to_joint_refuses_unreachable_points() {
    let m = mech();
    let mut tp = PaperTrajectory::default().task_point(1.0);
    tp.p.z = 0.25;
    let e = task_to_joint(&m, &tp, KNEE_OUT).unwrap_err();
    assert!(matches!(e, Error::Unreachable { .. }), "{e:?}");
    let mut tp = PaperTrajectory::default().task_point(1.0);
    tp.v.x = f64::NAN;
    assert!(task_to_joint(&m, &tp, KNEE_OUT).is_err());
}

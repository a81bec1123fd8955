//! Checks of the reference trajectories: analytic derivatives against central
//! finite differences, exact boundary conditions and geometry, the spline's
//! exactness and accuracy, the CSV loader's errors, the joint-space image of a
//! task path, the pre-run check, the scenario configuration.
//! (That evaluation allocates nothing is in the `alloc` test binary.)

use std::f64::consts::TAU;
use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use spw::Mechanism;
use spw::kinematics::{
    KNEE_OUT, KneeMode, forward_kinematics, inverse_kinematics, singularity_measures,
};
use spw::trajectory::{
    Circle, CubicSpline3, JointCsv, JointTrajectory, PaperConfig, PaperTrajectory, Quintic,
    TaskPoint, TaskSpace, TaskTrajectory, TrajectoryConfig, WorkingModeConfig, check_trajectory,
    quintic_scaling,
};

// ---------------------------------------------------------------------------
// Helpers

/// Central finite differences of a task path's `p` and `v` at the instants
/// `ts`, against its analytic `v` and `a`. Errors are relative to the largest
/// `|v|` (resp. `|a|`) over the instants, so that points where a derivative
/// passes through zero are held to the same absolute standard.
fn check_task_derivatives(name: &str, traj: &dyn TaskTrajectory, ts: &[f64], h: f64, tol: f64) {
    let pts: Vec<TaskPoint> = ts.iter().map(|&t| traj.task_point(t)).collect();
    let v_scale = pts.iter().map(|p| p.v.norm()).fold(0.0, f64::max);
    let a_scale = pts.iter().map(|p| p.a.norm()).fold(0.0, f64::max);
    assert!(v_scale > 0.0 && a_scale > 0.0, "{name}: a path at rest");
    for (&t, pt) in ts.iter().zip(&pts) {
        let (fwd, back) = (traj.task_point(t + h), traj.task_point(t - h));
        let v_fd = (fwd.p - back.p) / (2.0 * h);
        let a_fd = (fwd.v - back.v) / (2.0 * h);
        let ev = (v_fd - pt.v).norm() / v_scale;
        let ea = (a_fd - pt.a).norm() / a_scale;
        assert!(ev < tol, "{name}: v at t = {t}: relative error {ev:e}");
        assert!(ea < tol, "{name}: a at t = {t}: relative error {ea:e}");
    }
}

/// Central finite differences of `q` and `qd` of a joint reference.
fn check_joint_derivatives(name: &str, traj: &dyn JointTrajectory, ts: &[f64], h: f64, tol: f64) {
    let pts: Vec<_> = ts.iter().map(|&t| traj.joint_point(t).unwrap()).collect();
    let qd_scale = pts.iter().map(|p| p.qd.amax()).fold(0.0, f64::max);
    let qdd_scale = pts.iter().map(|p| p.qdd.amax()).fold(0.0, f64::max);
    assert!(qd_scale > 0.0 && qdd_scale > 0.0, "{name}: at rest");
    for (&t, pt) in ts.iter().zip(&pts) {
        let fwd = traj.joint_point(t + h).unwrap();
        let back = traj.joint_point(t - h).unwrap();
        let qd_fd = (fwd.q - back.q) / (2.0 * h);
        let qdd_fd = (fwd.qd - back.qd) / (2.0 * h);
        let e1 = (qd_fd - pt.qd).amax() / qd_scale;
        let e2 = (qdd_fd - pt.qdd).amax() / qdd_scale;
        assert!(e1 < tol, "{name}: qd at t = {t}: relative error {e1:e}");
        assert!(e2 < tol, "{name}: qdd at t = {t}: relative error {e2:e}");
    }
}

fn grid(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..=n).map(|k| a + (b - a) * k as f64 / n as f64).collect()
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("spw-trajectory-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn csv_text(times: &[f64], q: impl Fn(f64) -> Vector3<f64>) -> String {
    let mut s = String::from("t,q1,q2,q3\n");
    for &t in times {
        let v = q(t);
        // `{}` prints the shortest text that parses back to the same f64.
        s.push_str(&format!("{t},{},{},{}\n", v.x, v.y, v.z));
    }
    s
}

fn csv_error(text: &str) -> String {
    JointCsv::from_reader(text.as_bytes(), "bad.csv", &Mechanism::default())
        .expect_err("the file should be rejected")
        .to_string()
}

fn quintic() -> Quintic {
    Quintic::new(
        Vector3::new(0.01, -0.02, 0.09),
        Vector3::new(-0.03, 0.02, 0.12),
        1.5,
        0.5,
    )
    .unwrap()
}

fn tilted_circle() -> Circle {
    Circle::new(
        Vector3::new(0.005, -0.004, 0.1),
        0.02,
        Vector3::new(1.0, 2.0, 3.0),
        -2.5,
        0.7,
        4.0,
        0.6,
    )
    .unwrap()
}

// ---------------------------------------------------------------------------
// Task-space paths

#[test]
fn quintic_scaling_boundary_values_are_exact() {
    assert_eq!(quintic_scaling(0.0), (0.0, 0.0, 0.0));
    assert_eq!(quintic_scaling(1.0), (1.0, 0.0, 0.0));
    assert_eq!(quintic_scaling(0.5).0, 0.5);
    // Clamped outside [0, 1].
    assert_eq!(quintic_scaling(-0.5), (0.0, 0.0, 0.0));
    assert_eq!(quintic_scaling(2.0), (1.0, 0.0, 0.0));
}

#[test]
fn quintic_boundary_conditions_are_exact() {
    let q = quintic();
    let rest = |p| TaskPoint {
        p,
        v: Vector3::zeros(),
        a: Vector3::zeros(),
    };
    assert_eq!(q.duration(), 2.0);
    assert_eq!(q.task_point(0.0), rest(q.start()));
    assert_eq!(q.task_point(-1.0), rest(q.start()));
    assert_eq!(q.task_point(1.5), rest(q.end()));
    assert_eq!(q.task_point(2.0), rest(q.end()));
    assert_eq!(q.task_point(7.0), rest(q.end()));
    // Midway: half-way along the line at the peak speed 15/8 |delta| / T.
    let mid = q.task_point(0.75);
    let delta = q.end() - q.start();
    assert!((mid.p - 0.5 * (q.start() + q.end())).norm() < 1e-17);
    assert!((mid.v - delta * (1.875 / 1.5)).norm() < 1e-16);
    assert!(mid.a.norm() < 1e-16);
}

#[test]
fn quintic_derivatives_match_finite_differences() {
    let q = quintic();
    check_task_derivatives("quintic", &q, &grid(0.01, 1.49, 97), 1e-5, 1e-8);
}

#[test]
fn quintic_rejects_bad_values_by_key() {
    let p = Vector3::new(0.0, 0.0, 0.1);
    let e = Quintic::new(p, p, 0.0, 0.0).unwrap_err().to_string();
    assert!(e.contains("`move_time`"), "{e}");
    let e = Quintic::new(p, p, 1.0, -1.0).unwrap_err().to_string();
    assert!(e.contains("`hold`"), "{e}");
    let e = Quintic::new(Vector3::new(f64::NAN, 0.0, 0.1), p, 1.0, 0.0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("`start`"), "{e}");
}

#[test]
fn paper_derivatives_match_finite_differences() {
    check_task_derivatives(
        "paper",
        &PaperTrajectory::default(),
        &grid(0.0, 5.0, 101),
        1e-5,
        1e-8,
    );
}

#[test]
fn circle_derivatives_match_finite_differences() {
    let flat = Circle::new(
        Vector3::new(0.0, 0.0, 0.1),
        0.03,
        Vector3::z(),
        1.3,
        0.2,
        5.0,
        0.0,
    )
    .unwrap();
    check_task_derivatives("circle", &flat, &grid(-0.5, 5.5, 120), 1e-5, 1e-8);
    // The ramps: across their junctions too (the jerk is continuous there).
    let c = tilted_circle();
    check_task_derivatives("tilted circle", &c, &grid(0.003, 3.997, 200), 1e-5, 1e-8);
    let down = Circle::new(
        Vector3::new(0.0, 0.0, 0.1),
        0.01,
        -Vector3::z(),
        3.0,
        0.0,
        2.0,
        1.0,
    )
    .unwrap();
    check_task_derivatives("n = -z", &down, &grid(0.01, 1.99, 100), 1e-5, 1e-8);
}

#[test]
fn circle_radius_and_plane_are_exact() {
    for c in [
        tilted_circle(),
        Circle::new(
            Vector3::new(0.0, 0.0, 0.1),
            0.03,
            Vector3::z(),
            1.3,
            0.2,
            5.0,
            0.0,
        )
        .unwrap(),
        Circle::new(
            Vector3::new(0.01, 0.0, 0.1),
            0.01,
            Vector3::new(1e-9, 0.0, -1.0),
            3.0,
            0.0,
            2.0,
            0.5,
        )
        .unwrap(),
    ] {
        let (e1, e2) = c.plane_axes();
        let n = c.normal();
        assert!((n.norm() - 1.0).abs() <= 2.0 * f64::EPSILON);
        assert!((e1.norm() - 1.0).abs() <= 2.0 * f64::EPSILON);
        assert!((e2.norm() - 1.0).abs() <= 2.0 * f64::EPSILON);
        assert!(e1.dot(&n).abs() <= 2.0 * f64::EPSILON);
        assert!(e2.dot(&n).abs() <= 2.0 * f64::EPSILON);
        assert!(e1.dot(&e2).abs() <= 2.0 * f64::EPSILON);
        assert!((e1.cross(&e2) - n).norm() <= 2.0 * f64::EPSILON);
        // Rounding of p = c + r u and of p - c: a few ulps of |c| + r.
        let tol = 8.0 * f64::EPSILON * (c.centre().norm() + c.radius());
        for t in grid(-1.0, 6.0, 500) {
            let pt = c.task_point(t);
            let d = pt.p - c.centre();
            assert!((d.norm() - c.radius()).abs() <= tol, "radius at t = {t}");
            assert!(d.dot(&n).abs() <= tol, "plane at t = {t}");
            // Velocity tangent and in the plane.
            assert!(pt.v.dot(&n).abs() <= 1e-15 * (1.0 + pt.v.norm()));
            assert!(pt.v.dot(&d).abs() <= 1e-15 * (1.0 + pt.v.norm()) * c.radius());
        }
    }
}

#[test]
fn circle_phase_zero_of_a_horizontal_circle_is_plus_x() {
    let c = Circle::new(
        Vector3::new(0.0, 0.01, 0.1),
        0.02,
        Vector3::z(),
        1.0,
        0.0,
        1.0,
        0.0,
    )
    .unwrap();
    assert_eq!(c.task_point(0.0).p, Vector3::new(0.02, 0.01, 0.1));
    // Counter-clockwise about z: +y velocity at phase 0.
    assert_eq!(c.task_point(0.0).v, Vector3::new(0.0, 0.02, 0.0));
    let (e1, e2) = c.plane_axes();
    assert_eq!((e1, e2), (Vector3::x(), Vector3::y()));
}

#[test]
fn circle_ramp_starts_and_stops_at_rest_after_whole_turns() {
    let c = Circle::new(
        Vector3::new(0.0, 0.0, 0.1),
        0.02,
        Vector3::z(),
        TAU / 1.5,
        0.3,
        Circle::duration_for_turns(2.0, TAU / 1.5, 0.4),
        0.4,
    )
    .unwrap();
    assert!((c.turns() - 2.0).abs() < 1e-14);
    for t in [0.0, c.duration()] {
        let pt = c.task_point(t);
        assert_eq!(pt.v, Vector3::zeros(), "v at t = {t}");
        assert_eq!(pt.a, Vector3::zeros(), "a at t = {t}");
    }
    // The phase law: continuous values at the junctions, full rate between.
    let (th0, w0, _) = c.phase_law(0.4);
    assert!((th0 - (0.3 + c.rate() * 0.2)).abs() < 1e-15);
    assert_eq!(w0, c.rate());
    let (th_end, _, _) = c.phase_law(c.duration());
    assert!((th_end - (0.3 + 2.0 * TAU)).abs() < 1e-13);
    assert!((c.task_point(c.duration()).p - c.task_point(0.0).p).norm() < 1e-16);
}

#[test]
fn circle_rejects_bad_values_by_key() {
    let c = Vector3::new(0.0, 0.0, 0.1);
    let z = Vector3::z();
    let cases = [
        (Circle::new(c, 0.0, z, 1.0, 0.0, 1.0, 0.0), "`radius`"),
        (
            Circle::new(c, 0.01, Vector3::zeros(), 1.0, 0.0, 1.0, 0.0),
            "`normal`",
        ),
        (Circle::new(c, 0.01, z, 0.0, 0.0, 1.0, 0.0), "`rate`"),
        (Circle::new(c, 0.01, z, 1.0, f64::NAN, 1.0, 0.0), "`phase`"),
        (Circle::new(c, 0.01, z, 1.0, 0.0, -1.0, 0.0), "`duration`"),
        (Circle::new(c, 0.01, z, 1.0, 0.0, 1.0, 0.6), "`ramp`"),
        (
            Circle::new(c * f64::INFINITY, 0.01, z, 1.0, 0.0, 1.0, 0.0),
            "`centre`",
        ),
    ];
    for (result, key) in cases {
        let e = result.unwrap_err().to_string();
        assert!(e.contains(key), "{key}: {e}");
    }
}

// ---------------------------------------------------------------------------
// The joint-space image of a task path

#[test]
fn task_space_paper_joint_derivatives_match_finite_differences() {
    let traj = TaskSpace::new(Mechanism::default(), PaperTrajectory::default(), KNEE_OUT);
    check_joint_derivatives(
        "paper in joint space",
        &traj,
        &grid(0.0, 5.0, 101),
        1e-5,
        1e-8,
    );
    // The joint point maps back to the path through the forward kinematics.
    for t in grid(0.0, 5.0, 20) {
        let q = traj.joint_point(t).unwrap().q;
        let p = forward_kinematics(&Mechanism::default(), &q)
            .unwrap()
            .position;
        assert!((p - traj.task_position(t).unwrap()).norm() < 1e-15);
    }
}

#[test]
fn task_space_circle_joint_derivatives_match_finite_differences() {
    let traj = TaskSpace::new(Mechanism::default(), tilted_circle(), KNEE_OUT);
    check_joint_derivatives(
        "circle in joint space",
        &traj,
        &grid(0.01, 3.99, 80),
        1e-5,
        1e-8,
    );
}

// ---------------------------------------------------------------------------
// The spline and the CSV reference

fn uneven_times(n: usize) -> Vec<f64> {
    // From exactly 0, spacing between 0.064 and 0.136 s.
    (0..n)
        .map(|k| 0.1 * k as f64 + 0.03 * (1.3 * k as f64).sin())
        .collect()
}

fn wavy(t: f64) -> Vector3<f64> {
    Vector3::new(
        0.4 + 0.3 * (1.7 * t).sin(),
        0.5 - 0.2 * (2.3 * t).cos(),
        0.6 + 0.1 * t * t,
    )
}

#[test]
fn spline_reproduces_the_knots_exactly() {
    let times = uneven_times(40);
    let q: Vec<_> = times.iter().map(|&t| wavy(t)).collect();
    let traj = JointCsv::from_samples(&times, &q, &Mechanism::default()).unwrap();
    for (t, qk) in times.iter().zip(&q) {
        assert_eq!(traj.joint_point(*t).unwrap().q, *qk, "knot t = {t}");
    }
    // And through a file, whose decimal text parses back to the same numbers.
    let text = csv_text(&times, wavy);
    let from_file =
        JointCsv::from_reader(text.as_bytes(), "wavy.csv", &Mechanism::default()).unwrap();
    for (t, qk) in times.iter().zip(&q) {
        assert_eq!(
            from_file.joint_point(*t).unwrap().q,
            *qk,
            "file knot t = {t}"
        );
    }
}

#[test]
fn spline_is_exact_for_cubics() {
    // Not-a-knot reproduces any cubic (a natural spline would not).
    let cubic = |t: f64| {
        Vector3::new(
            0.2 - 0.5 * t + 0.3 * t * t - 0.07 * t.powi(3),
            1.0 + 0.1 * t.powi(3),
            -0.4 + 2.0 * t,
        )
    };
    let d1 = |t: f64| Vector3::new(-0.5 + 0.6 * t - 0.21 * t * t, 0.3 * t * t, 2.0);
    let d2 = |t: f64| Vector3::new(0.6 - 0.42 * t, 0.6 * t, 0.0);
    for n in [4, 5, 9, 30] {
        let times = uneven_times(n);
        let q: Vec<_> = times.iter().map(|&t| cubic(t)).collect();
        let s = CubicSpline3::not_a_knot(&times, &q).unwrap();
        for t in grid(0.0, *times.last().unwrap(), 173) {
            let (y, yd, ydd) = s.evaluate(t);
            assert!((y - cubic(t)).amax() < 1e-14, "n = {n}, t = {t}");
            assert!((yd - d1(t)).amax() < 1e-13, "n = {n}, t = {t}");
            assert!((ydd - d2(t)).amax() < 1e-12, "n = {n}, t = {t}");
        }
    }
}

#[test]
fn csv_derivatives_match_finite_differences() {
    let times = uneven_times(30);
    let q: Vec<_> = times.iter().map(|&t| wavy(t)).collect();
    let traj = JointCsv::from_samples(&times, &q, &Mechanism::default()).unwrap();
    // Away from the knots, where the third derivative jumps.
    let h = 1e-5;
    let ts: Vec<f64> = times
        .windows(2)
        .flat_map(|w| [0.25, 0.5, 0.8].map(|f| w[0] + f * (w[1] - w[0])))
        .collect();
    check_joint_derivatives("csv", &traj, &ts, h, 1e-8);
    // qdd is continuous across the knots: both sides agree.
    let s = traj.spline();
    for &t in &times[1..times.len() - 1] {
        let (_, yd_l, ydd_l) = s.evaluate(t - 1e-12);
        let (_, yd_r, ydd_r) = s.evaluate(t);
        assert!((yd_l - yd_r).amax() < 1e-10, "qd jump at t = {t}");
        assert!((ydd_l - ydd_r).amax() < 1e-9, "qdd jump at t = {t}");
    }
}

#[test]
fn csv_of_a_smooth_function_is_interpolated_within_the_spline_error() {
    // q = (0.5 sin t, 0.3 cos 2t, 0.2 sin(t/2) + 0.1) sampled every h = 0.05 s on [0, 5],
    // M4 = max |d4q/dt4| = 0.3 * 16 = 4.8. Away from the ends (three intervals in)
    // the error bounds of a complete cubic spline hold (Hall and Meyer 1976):
    // |e| <= 5/384 h^4 M4 = 3.9e-7 rad, |e'| <= 1/24 h^3 M4 = 2.5e-5 rad/s,
    // |e''| <= 3/8 h^2 M4 = 4.5e-3 rad/s^2. In the end intervals the not-a-knot
    // conditions cost a small factor: there 1e-6 rad, 1.5e-4 rad/s, 1e-2 rad/s^2.
    let f = |t: f64| {
        Vector3::new(
            0.5 * t.sin(),
            0.3 * (2.0 * t).cos(),
            0.2 * (0.5 * t).sin() + 0.1,
        )
    };
    let fd = |t: f64| Vector3::new(0.5 * t.cos(), -0.6 * (2.0 * t).sin(), 0.1 * (0.5 * t).cos());
    let fdd = |t: f64| {
        Vector3::new(
            -0.5 * t.sin(),
            -1.2 * (2.0 * t).cos(),
            -0.05 * (0.5 * t).sin(),
        )
    };
    let h = 0.05;
    let times: Vec<f64> = (0..=100).map(|k| k as f64 * h).collect();
    let dir = temp_dir("sine");
    let path = dir.join("sine.csv");
    std::fs::write(&path, csv_text(&times, f)).unwrap();
    let traj = JointCsv::load(&path, &Mechanism::default()).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    assert_eq!(traj.duration(), 5.0);
    let m4 = 4.8;
    let interior = [
        5.0 / 384.0 * h.powi(4) * m4,
        h.powi(3) / 24.0 * m4,
        3.0 / 8.0 * h * h * m4,
    ];
    let ends = [1e-6, 1.5e-4, 1e-2];
    for t in grid(0.0, 5.0, 4001) {
        let jp = traj.joint_point(t).unwrap();
        let e = [
            (jp.q - f(t)).amax(),
            (jp.qd - fd(t)).amax(),
            (jp.qdd - fdd(t)).amax(),
        ];
        let bound = if (3.0 * h..=5.0 - 3.0 * h).contains(&t) {
            interior
        } else {
            ends
        };
        for k in 0..3 {
            assert!(
                e[k] <= bound[k],
                "derivative {k} at t = {t}: error {:e} > {:e}",
                e[k],
                bound[k]
            );
        }
    }
}

#[test]
fn csv_holds_its_ends_and_maps_to_the_platform_by_forward_kinematics() {
    let times = uneven_times(12);
    let q: Vec<_> = times.iter().map(|&t| wavy(t)).collect();
    let mech = Mechanism::default();
    let traj = JointCsv::from_samples(&times, &q, &mech).unwrap();
    let end = *times.last().unwrap();
    assert_eq!(traj.duration(), end);
    for (t, qk) in [(-1.0, q[0]), (end + 0.1, q[q.len() - 1])] {
        let jp = traj.joint_point(t).unwrap();
        assert_eq!(jp.q, qk);
        assert_eq!(jp.qd, Vector3::zeros());
        assert_eq!(jp.qdd, Vector3::zeros());
    }
    let t = 0.37;
    let p = forward_kinematics(&mech, &traj.joint_point(t).unwrap().q)
        .unwrap()
        .position;
    assert_eq!(traj.task_position(t).unwrap(), p);
    assert!(traj.joint_point(f64::NAN).is_err());
}

#[test]
fn bad_csv_files_are_rejected_with_line_and_reason() {
    let good_rows = "0,0.1,0.2,0.3\n0.1,0.1,0.2,0.3\n0.2,0.1,0.2,0.3\n0.3,0.1,0.2,0.3\n";
    let cases: Vec<(String, Vec<&str>)> = vec![
        (String::new(), vec!["bad.csv", "empty"]),
        (
            format!("t,q1,q2\n{}", "0,0,0\n0.1,0,0\n0.2,0,0\n0.3,0,0\n"),
            vec!["line 1", "missing column `q3`"],
        ),
        (
            format!("t,q1,q2,q3,tau1\n{good_rows}"),
            vec!["line 1", "unknown column `tau1`"],
        ),
        (
            format!("t,q1,q1,q3\n{good_rows}"),
            vec!["line 1", "`q1` appears twice"],
        ),
        (
            "t,q1,q2,q3\n0,0,0,0\n0.1,0,abc,0\n0.2,0,0,0\n0.3,0,0,0\n".into(),
            vec!["bad.csv: line 3", "`q2` = `abc` is not a number"],
        ),
        (
            "t,q1,q2,q3\n0,0,0,0\n0.1,0,0,0\n0.2,0,0,NaN\n0.3,0,0,0\n".into(),
            vec!["line 4", "`q3` = `NaN` is not finite"],
        ),
        (
            "t,q1,q2,q3\n0,0,0,0\n0.1,inf,0,0\n0.2,0,0,0\n0.3,0,0,0\n".into(),
            vec!["line 3", "`q1` = `inf` is not finite"],
        ),
        (
            "t,q1,q2,q3\n0,0,0,0\n0.1,0,0,0\n0.1,0,0,0\n0.3,0,0,0\n".into(),
            vec!["line 4", "t = 0.1 s does not follow t = 0.1 s"],
        ),
        (
            "t,q1,q2,q3\n0,0,0,0\n0.2,0,0,0\n0.1,0,0,0\n0.3,0,0,0\n".into(),
            vec!["line 4", "does not follow t = 0.2 s"],
        ),
        (
            "t,q1,q2,q3\n0.5,0,0,0\n1,0,0,0\n2,0,0,0\n3,0,0,0\n".into(),
            vec!["line 2", "first time must be 0"],
        ),
        (
            "t,q1,q2,q3\n0,0,0,0\n0.1,0,0,0\n0.2,0,0,0\n".into(),
            vec!["too few rows", "3 sample(s)", "at least 4"],
        ),
        (
            "t,q1,q2,q3\n0,0,0,0\n0.1,0,0\n0.2,0,0,0\n0.3,0,0,0\n".into(),
            vec!["line 3", "3 field(s), expected 4"],
        ),
        (
            "t,q1,q2,q3\n0,0,0,0\n0.1,0,0,0\n0.2,0,0,,\n0.3,0,0,0\n".into(),
            vec!["line 4", "5 field(s), expected 4"],
        ),
        (
            "t,q1,q2,q3\n0,0,0,0\n0.1,0,,0\n0.2,0,0,0\n0.3,0,0,0\n".into(),
            vec!["line 3", "`q2` = `` is not a number"],
        ),
        (
            "# made by hand\nt,q1,q2,q3\n# first sample\n0,0,0,0\n0.1,0,0,0\n0.2,0,x,0\n0.3,0,0,0\n"
                .into(),
            vec!["line 6", "`q2` = `x` is not a number"],
        ),
    ];
    for (text, expected) in &cases {
        let e = csv_error(text);
        for part in expected {
            assert!(e.contains(part), "expected `{part}` in `{e}` for\n{text}");
        }
    }
    let missing = JointCsv::load(
        Path::new("/nonexistent/spw/traj.csv"),
        &Mechanism::default(),
    )
    .unwrap_err()
    .to_string();
    assert!(missing.contains("/nonexistent/spw/traj.csv"), "{missing}");
}

#[test]
fn csv_accepts_spaces_comments_and_any_column_order() {
    let text = "# angles in rad\n q2 , t , q3 , q1 \n0.2, 0, 0.3, 0.1\n0.2,0.1,0.3,0.1\n\n0.2,0.25,0.3,0.1\n0.25,0.5,0.3,0.1\n";
    let traj = JointCsv::from_reader(text.as_bytes(), "ok.csv", &Mechanism::default()).unwrap();
    assert_eq!(traj.times(), &[0.0, 0.1, 0.25, 0.5]);
    assert_eq!(
        traj.joint_point(0.5).unwrap().q,
        Vector3::new(0.1, 0.25, 0.3)
    );
}

// ---------------------------------------------------------------------------
// The pre-run check

#[test]
fn check_passes_the_paper_trajectory() {
    let mech = Mechanism::default();
    let traj = TaskSpace::new(mech.clone(), PaperTrajectory::default(), KNEE_OUT);
    let c = check_trajectory(&mech, &traj, 0.01, 100.0).unwrap();
    assert_eq!(c.samples, 501);
    assert!(c.max_cond_j >= 1.0 && c.max_cond_j <= 2.4, "{c}");
    assert!(c.min_det_a > 0.1 && c.min_b > 0.1, "{c}");
    // alpha spans about 0 to 83 degrees (the paper's section IV).
    assert!(
        c.q_min.min() > (-5.0f64).to_radians() && c.q_min.min() < 5f64.to_radians(),
        "{c}"
    );
    assert!(
        c.q_max.max() > 80f64.to_radians() && c.q_max.max() < 86f64.to_radians(),
        "{c}"
    );
    // The summary agrees with a direct evaluation at the worst instant.
    let q = traj.joint_point(c.max_cond_j_time).unwrap().q;
    assert_eq!(
        singularity_measures(&mech, &q).unwrap().cond_j,
        c.max_cond_j
    );
    assert!(c.max_abs_qd.amax() > 0.0 && c.max_abs_qdd.amax() > 0.0);
}

#[test]
fn check_names_the_time_and_leg_where_a_path_leaves_the_workspace() {
    let mech = Mechanism::default();
    // Straight up past the top of the workspace (z = 2 l on the axis).
    let far = Quintic::new(
        Vector3::new(0.0, 0.0, 0.09),
        Vector3::new(0.0, 0.0, 0.25),
        2.0,
        0.0,
    )
    .unwrap();
    let traj = TaskSpace::new(mech.clone(), far, KNEE_OUT);
    let e = check_trajectory(&mech, &traj, 0.01, 1e12)
        .unwrap_err()
        .to_string();
    assert!(e.contains("unreachable point") && e.contains("leg "), "{e}");
    assert!(e.contains("out of reach by about"), "{e}");
    // The time printed is the first sample where the inverse kinematics fails.
    let t = failure_time(&e);
    assert!(traj.joint_point(t).is_err());
    assert!(traj.joint_point(t - 0.01).is_ok());
}

/// The largest `d` such that every leg reaches `base + d dir` (bisection).
fn reach_along(mech: &Mechanism, base: Vector3<f64>, dir: Vector3<f64>) -> f64 {
    let (mut lo, mut hi) = (0.0, 1.0);
    for _ in 0..100 {
        let m = 0.5 * (lo + hi);
        if inverse_kinematics(mech, &(base + m * dir), KNEE_OUT).is_ok() {
            lo = m;
        } else {
            hi = m;
        }
    }
    lo
}

/// The instant named by a check error.
fn failure_time(e: &str) -> f64 {
    assert!(e.starts_with("at t = "), "{e}");
    e["at t = ".len()..e.find(" s:").unwrap()].parse().unwrap()
}

#[test]
fn check_names_the_time_and_measure_near_a_singularity() {
    let mech = Mechanism::default();
    let base = Vector3::new(0.0, 0.0, 0.09);
    // Along +y to 1 um inside the reach of leg 3 (serial singularity, B_33 -> 0),
    // and along -x, where det A changes sign just inside the reach (parallel singularity).
    for (dir, what) in [(Vector3::y(), "serial"), (-Vector3::x(), "parallel")] {
        let d = reach_along(&mech, base, dir) - 1e-6;
        let path = Quintic::new(base, base + d * dir, 2.0, 0.0).unwrap();
        let traj = TaskSpace::new(mech.clone(), path, KNEE_OUT);
        let e = check_trajectory(&mech, &traj, 0.005, 100.0)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("cond J = ") && e.contains("exceeds 100"),
            "{what}: {e}"
        );
        let t = failure_time(&e);
        let cond = |t: f64| {
            singularity_measures(&mech, &traj.joint_point(t).unwrap().q)
                .unwrap()
                .cond_j
        };
        assert!(cond(t) > 100.0 && cond(t - 0.005) <= 100.0, "{what}: {e}");
        let shown: f64 = e[e.find("cond J = ").unwrap() + 9..e.find(" exceeds").unwrap()]
            .parse()
            .unwrap();
        assert!((shown - cond(t)).abs() <= 0.05, "{what}: {e}");
    }
    // Straight up the axis all B_ii vanish together and J shrinks without
    // losing rank: cond J stays small up to full stretch (z -> 2 l).
    let up = Quintic::new(base, Vector3::new(0.0, 0.0, 0.1999), 2.0, 0.0).unwrap();
    let traj = TaskSpace::new(mech.clone(), up, KNEE_OUT);
    let c = check_trajectory(&mech, &traj, 0.005, 100.0).unwrap();
    assert!(
        c.max_cond_j < 10.0 && c.min_b < 0.05 && c.min_b_time == 2.0,
        "{c}"
    );
}

#[test]
fn check_rejects_a_bad_step_or_limit() {
    let mech = Mechanism::default();
    let traj = TaskSpace::new(mech.clone(), PaperTrajectory::default(), KNEE_OUT);
    let e = check_trajectory(&mech, &traj, 0.0, 100.0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("`step`"), "{e}");
    let e = check_trajectory(&mech, &traj, 0.1, f64::NAN)
        .unwrap_err()
        .to_string();
    assert!(e.contains("`max_cond`"), "{e}");
}

// ---------------------------------------------------------------------------
// Configuration

#[derive(serde::Deserialize, serde::Serialize)]
struct Scenario {
    trajectory: TrajectoryConfig,
}

fn parse(text: &str) -> Result<TrajectoryConfig, String> {
    toml::from_str::<Scenario>(text)
        .map(|s| s.trajectory)
        .map_err(|e| e.to_string())
}

#[test]
fn config_default_is_the_paper_over_5_s_knee_out() {
    let d = TrajectoryConfig::default();
    assert_eq!(
        d,
        TrajectoryConfig::Paper(PaperConfig {
            duration: 5.0,
            working_mode: WorkingModeConfig::All(KneeMode::Out)
        })
    );
    assert_eq!(parse("[trajectory]\nkind = \"paper\"").unwrap(), d);
    assert_eq!(d.working_mode(), Some(KNEE_OUT));
}

#[test]
fn config_builds_each_kind() {
    let mech = Mechanism::default();
    let base = Path::new(".");
    let paper = parse("[trajectory]\nkind = \"paper\"\nduration = 4").unwrap();
    let traj = paper.build(&mech, base).unwrap();
    assert_eq!(traj.duration(), 4.0);
    let direct = TaskSpace::new(mech.clone(), PaperTrajectory { duration: 4.0 }, KNEE_OUT);
    assert_eq!(
        traj.joint_point(1.2).unwrap(),
        direct.joint_point(1.2).unwrap()
    );

    let move_cfg = parse(
        "[trajectory]\nkind = \"quintic\"\nstart = [0.01, -0.02, 0.09]\nend = [-0.03, 0.02, 0.12]\nmove_time = 1.5\nhold = 0.5",
    )
    .unwrap();
    let traj = move_cfg.build(&mech, base).unwrap();
    assert_eq!(traj.duration(), 2.0);
    assert_eq!(
        traj.task_position(0.7).unwrap(),
        quintic().task_point(0.7).p
    );

    let circle = parse(
        "[trajectory]\nkind = \"circle\"\ncentre = [0.005, -0.004, 0.1]\nradius = 0.02\nnormal = [1, 2, 3]\nrate = -2.5\nphase = 0.7\nduration = 4.0\nramp = 0.6\nworking_mode = \"out\"",
    )
    .unwrap();
    let traj = circle.build(&mech, base).unwrap();
    assert_eq!(
        traj.task_position(1.1).unwrap(),
        tilted_circle().task_point(1.1).p
    );

    // Period and turns: 2 turns of 1.5 s plus the ramp.
    let circle = parse(
        "[trajectory]\nkind = \"circle\"\ncentre = [0, 0, 0.1]\nradius = 0.02\nperiod = 1.5\nturns = 2\nramp = 0.25",
    )
    .unwrap();
    let traj = circle.build(&mech, base).unwrap();
    assert_eq!(traj.duration(), 3.25);
}

#[test]
fn config_csv_path_is_relative_to_the_scenario_folder() {
    let dir = temp_dir("config-csv");
    let times = uneven_times(10);
    std::fs::write(dir.join("joints.csv"), csv_text(&times, wavy)).unwrap();
    let cfg = parse("[trajectory]\nkind = \"csv\"\npath = \"joints.csv\"").unwrap();
    assert_eq!(cfg.working_mode(), None);
    let mech = Mechanism::default();
    let traj = cfg.build(&mech, &dir).unwrap();
    assert_eq!(traj.duration(), *times.last().unwrap());
    assert_eq!(traj.joint_point(times[3]).unwrap().q, wavy(times[3]));
    // Elsewhere the relative path does not resolve, and the error names the file.
    let e = cfg
        .build(&mech, Path::new("/nonexistent"))
        .err()
        .unwrap()
        .to_string();
    assert!(e.contains("/nonexistent/joints.csv"), "{e}");
    // Made absolute, it builds from anywhere.
    let abs = cfg.with_base_dir(&dir).unwrap();
    assert!(abs.build(&mech, Path::new("/nonexistent")).is_ok());
    // A bad file reports its line through the configuration.
    std::fs::write(dir.join("bad.csv"), "t,q1,q2,q3\n0,0,0,0\n0.1,0,0,zero\n").unwrap();
    let bad = parse("[trajectory]\nkind = \"csv\"\npath = \"bad.csv\"").unwrap();
    let e = bad.build(&mech, &dir).err().unwrap().to_string();
    assert!(
        e.contains("bad.csv: line 3") && e.contains("`q3` = `zero`"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn config_writes_back_every_field() {
    let texts = [
        "[trajectory]\nkind = \"paper\"",
        "[trajectory]\nkind = \"quintic\"\nstart = [0.0, 0.0, 0.09]\nend = [0.01, 0.0, 0.1]\nmove_time = 1",
        "[trajectory]\nkind = \"circle\"\ncentre = [0, 0, 0.1]\nradius = 0.02\nperiod = 1.5\nturns = 2",
        "[trajectory]\nkind = \"csv\"\npath = \"a/b.csv\"",
        "[trajectory]\nkind = \"paper\"\nworking_mode = [\"out\", \"in\", \"out\"]",
    ];
    let expected_keys: [&[&str]; 5] = [
        &["kind", "duration", "working_mode"],
        &["kind", "start", "end", "move_time", "hold", "working_mode"],
        &[
            "kind",
            "centre",
            "radius",
            "normal",
            "period",
            "phase",
            "turns",
            "ramp",
            "working_mode",
        ],
        &["kind", "path"],
        &["kind", "duration", "working_mode"],
    ];
    for (text, keys) in texts.iter().zip(expected_keys) {
        let cfg = parse(text).unwrap();
        let written = toml::to_string(&Scenario {
            trajectory: cfg.clone(),
        })
        .unwrap();
        let table: toml::Table = toml::from_str(&written).unwrap();
        let t = table["trajectory"].as_table().unwrap();
        let mut got: Vec<&str> = t.keys().map(|k| k.as_str()).collect();
        let mut want = keys.to_vec();
        got.sort();
        want.sort();
        assert_eq!(got, want, "{written}");
        assert_eq!(parse(&written).unwrap(), cfg, "{written}");
    }
    let per_leg = parse(texts[4]).unwrap();
    assert_eq!(
        per_leg.working_mode(),
        Some([KneeMode::Out, KneeMode::In, KneeMode::Out])
    );
}

#[test]
fn config_rejects_unknown_keys_and_bad_values_by_name() {
    let mech = Mechanism::default();
    let base = Path::new(".");
    let parse_errors = [
        (
            "[trajectory]\nkind = \"paper\"\nduraton = 5",
            "unknown field `duraton`",
        ),
        (
            "[trajectory]\nkind = \"spiral\"",
            "unknown variant `spiral`",
        ),
        ("[trajectory]\nduration = 5", "missing field `kind`"),
        (
            "[trajectory]\nkind = \"quintic\"\nstart = [0, 0, 0.1]\nmove_time = 1",
            "missing field `end`",
        ),
        (
            "[trajectory]\nkind = \"paper\"\nworking_mode = \"sideways\"",
            "invalid working mode `sideways`",
        ),
        (
            "[trajectory]\nkind = \"paper\"\nworking_mode = [\"out\", \"in\"]",
            "working_mode has 2 entries",
        ),
        (
            "[trajectory]\nkind = \"paper\"\nworking_mode = [\"out\", \"in\", \"in\", \"out\"]",
            "more than 3 entries",
        ),
        (
            "[trajectory]\nkind = \"csv\"\npath = \"a.csv\"\nworking_mode = \"out\"",
            "unknown field `working_mode`",
        ),
    ];
    for (text, expected) in parse_errors {
        let e = parse(text).unwrap_err();
        assert!(e.contains(expected), "expected `{expected}` in `{e}`");
    }
    let circle = "[trajectory]\nkind = \"circle\"\ncentre = [0, 0, 0.1]\n";
    let value_errors = [
        ("[trajectory]\nkind = \"paper\"\nduration = -1".to_string(), "`trajectory.duration`"),
        ("[trajectory]\nkind = \"paper\"\nduration = nan".to_string(), "`trajectory.duration`"),
        (format!("{circle}radius = 0\nrate = 1\nduration = 1"), "`trajectory.radius`"),
        (
            format!("{circle}radius = 0.01\nnormal = [0, 0, 0]\nrate = 1\nduration = 1"),
            "`trajectory.normal`",
        ),
        (format!("{circle}radius = 0.01\nperiod = 0\nduration = 1"), "`trajectory.period`"),
        (format!("{circle}radius = 0.01\nrate = 1\nturns = -2"), "`trajectory.turns`"),
        (format!("{circle}radius = 0.01\nrate = 1\nduration = 1\nramp = 0.7"), "`trajectory.ramp`"),
        (
            format!("{circle}radius = 0.01\nrate = 1\nperiod = 2\nduration = 1"),
            "either `trajectory.rate` or `trajectory.period`, not both",
        ),
        (
            format!("{circle}radius = 0.01\nrate = 1"),
            "missing `trajectory.turns` or `trajectory.duration`",
        ),
        (
            "[trajectory]\nkind = \"quintic\"\nstart = [0, 0, inf]\nend = [0, 0, 0.1]\nmove_time = 1"
                .to_string(),
            "`trajectory.start`",
        ),
        (
            "[trajectory]\nkind = \"quintic\"\nstart = [0, 0, 0.1]\nend = [0, 0, 0.1]\nmove_time = 0"
                .to_string(),
            "`trajectory.move_time`",
        ),
        ("[trajectory]\nkind = \"csv\"\npath = \"\"".to_string(), "`trajectory.path`"),
    ];
    for (text, expected) in value_errors {
        let cfg = parse(&text).unwrap();
        let e = cfg.validate().unwrap_err().to_string();
        assert!(e.contains(expected), "expected `{expected}` in `{e}`");
        let e = cfg.build(&mech, base).err().unwrap().to_string();
        assert!(e.contains(expected), "expected `{expected}` in `{e}`");
    }
}

#[test]
fn check_finds_a_singularity_crossed_between_two_samples() {
    // This path crosses det A = 0 within a few milliseconds near t = 1.16 s:
    // at a 10 ms step no sample lands close to it, but det A changes sign.
    let mech = Mechanism::default();
    let far = Quintic::new(
        Vector3::new(0.0, 0.0, 0.09),
        Vector3::new(0.15, 0.0, 0.09),
        2.0,
        0.0,
    )
    .unwrap();
    let traj = TaskSpace::new(mech.clone(), far, KNEE_OUT);
    let e = check_trajectory(&mech, &traj, 0.01, 1e12)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("between t = 1.160 s and t = 1.170 s") && e.contains("det A changes sign"),
        "{e}"
    );
    // Sampled finely, the same crossing shows as a condition number over the limit.
    let e = check_trajectory(&mech, &traj, 0.001, 100.0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("cond J") && e.contains("exceeds 100"), "{e}");
}

// ---------------------------------------------------------------------------
// The joint image's single kinematics evaluation, and the prefetched reference

/// `task_to_joint` as it was: the kinematics computed twice, at `(q, 0)` for
/// `J` and at `(q, qd)` for `dJ/dt qd`.
fn task_to_joint_twice(
    mech: &Mechanism,
    point: &TaskPoint,
) -> spw::Result<spw::trajectory::JointPoint> {
    use spw::kinematics::KinematicsData;
    let q = inverse_kinematics(mech, &point.p, KNEE_OUT)?;
    let k0 = KinematicsData::compute(mech, &q, &Vector3::zeros())?;
    let lu = k0.jacobian.lu();
    let qd = lu.solve(&point.v).unwrap();
    let k = KinematicsData::compute(mech, &q, &qd)?;
    let qdd = lu.solve(&(point.a - k.jacobian_dot_qd)).unwrap();
    Ok(spw::trajectory::JointPoint { q, qd, qdd })
}

#[test]
fn the_joint_image_is_bit_for_bit_that_of_two_kinematics_evaluations() {
    use rand::{Rng, SeedableRng};
    use spw::trajectory::task_to_joint;
    let mech = Mechanism::default();
    let path = PaperTrajectory::default();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(16);
    let mut compared = 0;
    for _ in 0..20_000 {
        let base = path.task_point(rng.random_range(0.0..5.0));
        let jitter = Vector3::from_fn(|_, _| rng.random_range(-0.01..0.01));
        // Rates and accelerations from gentle to far beyond any run's.
        let scale = 10f64.powi(rng.random_range(-3..4));
        let point = TaskPoint {
            p: base.p + jitter,
            v: Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0)) * scale,
            a: Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0)) * scale * scale,
        };
        let (new, old) = (
            task_to_joint(&mech, &point, KNEE_OUT),
            task_to_joint_twice(&mech, &point),
        );
        match (&new, &old) {
            (Ok(a), Ok(b)) => {
                let bits = |p: &spw::trajectory::JointPoint| {
                    [p.q, p.qd, p.qdd].map(|v| v.map(f64::to_bits))
                };
                assert_eq!(bits(a), bits(b), "at {point:?}");
                compared += 1;
            }
            (Err(a), Err(b)) => assert_eq!(a.to_string(), b.to_string()),
            _ => panic!("at {point:?}: {new:?} against {old:?}"),
        }
    }
    assert!(compared > 15_000, "only {compared} reachable points");
    // Rates whose products overflow: the same error.
    let mut point = path.task_point(1.0);
    point.v = Vector3::new(1e160, -1e160, 1e160);
    let (a, b) = (
        task_to_joint(&mech, &point, KNEE_OUT).unwrap_err(),
        task_to_joint_twice(&mech, &point).unwrap_err(),
    );
    assert!(a.to_string().contains("velocity products overflow"), "{a}");
    assert_eq!(a.to_string(), b.to_string());
}

#[test]
fn a_prefetched_reference_gives_the_values_of_its_reference() {
    use spw::trajectory::Prefetched;
    let mech = Mechanism::default();
    let inner = TaskSpace::new(mech, PaperTrajectory::default(), KNEE_OUT);
    let period = 1e-3;
    let pre = Prefetched::new(&inner, period, 5001);
    // Before the table is filled, and after: the same values, everywhere.
    let times: Vec<f64> = (0..5001)
        .map(|k| k as f64 * period)
        .chain([0.0005, 1.2345, 4.9999, -0.0, 5.0 + 1e-12])
        .collect();
    let values = |r: &dyn JointTrajectory| -> Vec<_> {
        times
            .iter()
            .map(|&t| (r.joint_point(t).unwrap(), r.task_position(t).unwrap()))
            .collect()
    };
    let direct = values(&inner);
    assert_eq!(values(&pre), direct);
    assert_eq!(pre.fill(), 5001);
    assert_eq!(values(&pre), direct);
    assert_eq!(pre.duration(), inner.duration());
    // Stopped, it fills nothing more.
    let stopped = Prefetched::new(&inner, period, 5001);
    stopped.stop();
    assert_eq!(stopped.fill(), 0);
    // It stops at the first instant where its reference fails, and the
    // reader then gets the reference's own error.
    let far = Prefetched::new(
        TaskSpace::new(
            Mechanism::default(),
            Quintic::new(
                Vector3::new(0.0, 0.0, 0.08),
                Vector3::new(0.0, 0.0, 0.5),
                1.0,
                0.0,
            )
            .unwrap(),
            KNEE_OUT,
        ),
        0.01,
        101,
    );
    let filled = far.fill();
    assert!(filled > 0 && filled < 101, "{filled}");
    let t = filled as f64 * 0.01;
    assert_eq!(
        far.joint_point(t).unwrap_err().to_string(),
        far.inner().joint_point(t).unwrap_err().to_string()
    );
}

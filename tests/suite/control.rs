//! Checks of the three controllers: the PID against hand-computed steps,
//! computed torque against the closed loop it must produce (eq. 25-27), the
//! fuzzy self-tuning gains against an independent evaluation of the default
//! system, and the configuration's parsing and validation.

use std::path::Path;
use std::sync::Arc;

use nalgebra::Vector3;
use spw::Mechanism;
use spw::control::config::{ComputedTorqueConfig, FuzzyComputedTorqueConfig, PidConfig};
use spw::control::{
    ComputedTorque, ControlInput, Controller, ControllerConfig, FuzzyComputedTorque, FuzzyGains,
    Pid, PidGains,
};
use spw::dynamics::{Dynamics, FullModel, LumpedModel};
use spw::error::Error;
use spw::fuzzy::{CompiledSystem, Resolution, default_self_tuning, write_fis};
use spw::kinematics::KNEE_OUT;
use spw::trajectory::{JointPoint, PaperTrajectory, TaskTrajectory, task_to_joint};

fn v(x: f64, y: f64, z: f64) -> Vector3<f64> {
    Vector3::new(x, y, z)
}

/// An input with reference `(q_d, qd_d, 0)` and measured `(q, qd)`.
fn input(
    qd_ref: Vector3<f64>,
    q: Vector3<f64>,
    rate_ref: Vector3<f64>,
    rate: Vector3<f64>,
) -> ControlInput {
    ControlInput {
        t: 0.0,
        reference: JointPoint {
            q: qd_ref,
            qd: rate_ref,
            qdd: Vector3::zeros(),
        },
        q,
        qd: rate,
    }
}

/// An input whose error is `e` in position and `de` in rate, about a neutral pose.
fn error_input(e: Vector3<f64>, de: Vector3<f64>) -> ControlInput {
    let q = v(0.3, 0.5, 0.4);
    let qd = v(0.1, -0.2, 0.05);
    input(q + e, q, qd + de, qd)
}

fn gains(kp: Vector3<f64>, ki: Vector3<f64>, kd: Vector3<f64>) -> PidGains {
    PidGains {
        kp,
        ki,
        kd,
        integral_limit: Vector3::repeat(f64::INFINITY),
        torque_limit: None,
    }
}

fn assert_vec_eq(a: &Vector3<f64>, b: &Vector3<f64>, tol: f64, what: &str) {
    let err = (a - b).amax();
    assert!(
        err <= tol,
        "{what}: {a:?} vs {b:?} (max difference {err:e}, tolerance {tol:e})"
    );
}

// ---------------------------------------------------------------- PID

#[test]
fn pid_proportional_term() {
    let mut pid = Pid::new(gains(v(2.0, 3.0, 4.0), Vector3::zeros(), Vector3::zeros())).unwrap();
    let out = pid
        .step(&error_input(v(0.1, -0.2, 0.3), v(5.0, 5.0, 5.0)), 1e-3)
        .unwrap();
    assert_vec_eq(&out.tau, &v(0.2, -0.6, 1.2), 1e-15, "K_p e");
    assert_eq!(out.gains.unwrap().kp, v(2.0, 3.0, 4.0));
    assert_eq!(out.gains.unwrap().kd, Vector3::zeros());
}

#[test]
fn pid_derivative_term_uses_the_rate_error() {
    let mut pid = Pid::new(gains(Vector3::zeros(), Vector3::zeros(), v(0.5, 0.25, 2.0))).unwrap();
    let out = pid
        .step(&error_input(v(0.1, 0.1, 0.1), v(0.4, -0.8, 0.1)), 1e-3)
        .unwrap();
    assert_vec_eq(&out.tau, &v(0.2, -0.2, 0.2), 1e-15, "K_d de");
}

#[test]
fn pid_integral_accumulates_by_the_rectangle_rule() {
    let ki = v(10.0, 20.0, 30.0);
    let mut pid = Pid::new(gains(Vector3::zeros(), ki, Vector3::zeros())).unwrap();
    // I_k = I_{k-1} + e_k dt_k, with the current sample included.
    let steps = [
        (v(0.1, -0.2, 0.0), 1e-3),
        (v(0.3, 0.1, -0.4), 2e-3),
        (v(-0.2, 0.0, 0.5), 5e-4),
    ];
    let mut expected = Vector3::zeros();
    for (e, dt) in steps {
        expected += e * dt;
        let out = pid.step(&error_input(e, Vector3::zeros()), dt).unwrap();
        assert_vec_eq(&pid.integral(), &expected, 1e-18, "integral");
        assert_vec_eq(&out.tau, &ki.component_mul(&expected), 1e-15, "K_i I");
    }
    // By hand: I = [0.1e-3 + 0.6e-3 - 0.1e-3, -0.2e-3 + 0.2e-3, -0.8e-3 + 0.25e-3].
    assert_vec_eq(
        &pid.integral(),
        &v(6e-4, 0.0, -5.5e-4),
        1e-18,
        "integral by hand",
    );
    pid.reset();
    assert_eq!(pid.integral(), Vector3::zeros());
}

#[test]
fn pid_all_terms_together() {
    let mut pid = Pid::new(gains(
        v(5.0, 5.0, 5.0),
        v(20.0, 20.0, 20.0),
        v(0.2, 0.2, 0.2),
    ))
    .unwrap();
    let e = v(0.01, -0.02, 0.03);
    let de = v(0.1, 0.0, -0.1);
    pid.step(&error_input(e, de), 1e-3).unwrap();
    let out = pid.step(&error_input(e, de), 1e-3).unwrap();
    // 5 e + 20 (2 e 1e-3) + 0.2 de
    let expected = e * 5.0 + e * 0.04 + de * 0.2;
    assert_vec_eq(&out.tau, &expected, 1e-15, "PID");
}

#[test]
fn pid_integral_clamp_prevents_windup() {
    let mut g = gains(Vector3::zeros(), Vector3::repeat(10.0), Vector3::zeros());
    g.integral_limit = Vector3::repeat(0.005);
    let mut pid = Pid::new(g).unwrap();
    for _ in 0..10 {
        pid.step(&error_input(Vector3::repeat(1.0), Vector3::zeros()), 1e-3)
            .unwrap();
    }
    // Ten steps of 1e-3 would give 0.01; the clamp holds 0.005.
    assert_vec_eq(
        &pid.integral(),
        &Vector3::repeat(0.005),
        1e-18,
        "clamped integral",
    );
    // Unwinding starts at once: 0.005 - 1e-3, where an unclamped one would be at 0.009.
    let out = pid
        .step(&error_input(Vector3::repeat(-1.0), Vector3::zeros()), 1e-3)
        .unwrap();
    assert_vec_eq(&pid.integral(), &Vector3::repeat(0.004), 1e-17, "unwinding");
    assert_vec_eq(
        &out.tau,
        &Vector3::repeat(0.04),
        1e-15,
        "K_i I after unwinding",
    );
}

#[test]
fn pid_freezes_the_integrator_when_the_command_saturates() {
    let mut g = gains(
        Vector3::repeat(1.0),
        Vector3::repeat(10.0),
        Vector3::zeros(),
    );
    g.torque_limit = Some(Vector3::repeat(0.5));
    let mut pid = Pid::new(g).unwrap();
    // e = 1 asks for 1 N m > 0.5 in the direction of e: no integration.
    let e_big = v(1.0, 0.1, -1.0);
    let out = pid
        .step(&error_input(e_big, Vector3::zeros()), 1e-3)
        .unwrap();
    assert_vec_eq(
        &pid.integral(),
        &v(0.0, 1e-4, 0.0),
        1e-18,
        "frozen joints 1 and 3",
    );
    assert_vec_eq(&out.tau, &v(1.0, 0.1 + 10.0 * 1e-4, -1.0), 1e-15, "command");
    // Saturated while the error pulls back (e tau < 0): the integrator unwinds.
    // A rate error holds the command down while the integral grows past the limit.
    let mut g = gains(
        Vector3::repeat(1.0),
        Vector3::repeat(1000.0),
        Vector3::repeat(1.0),
    );
    g.torque_limit = Some(Vector3::repeat(0.55));
    let mut pid = Pid::new(g).unwrap();
    for _ in 0..10 {
        // 0.1 + 1000 I - 1 stays in [-0.8, 0.1].
        pid.step(
            &error_input(Vector3::repeat(0.1), Vector3::repeat(-1.0)),
            1e-3,
        )
        .unwrap();
    }
    assert_vec_eq(&pid.integral(), &Vector3::repeat(1e-3), 1e-17, "integral");
    let out = pid
        .step(&error_input(Vector3::repeat(-0.01), Vector3::zeros()), 1e-3)
        .unwrap();
    // -0.01 + 1000 (1e-3 - 1e-5) = 0.98 > 0.55, but e < 0 < tau: integrated.
    assert_vec_eq(
        &pid.integral(),
        &Vector3::repeat(9.9e-4),
        1e-17,
        "unwinding",
    );
    assert_vec_eq(&out.tau, &Vector3::repeat(0.98), 1e-13, "command");
}

#[test]
fn pid_gravity_feedforward_adds_the_estimates_gravity() {
    let model: Arc<dyn Dynamics> = Arc::new(LumpedModel::new(Mechanism::default()).unwrap());
    let mut plain = Pid::new(PidGains::default()).unwrap();
    let mut with_g = Pid::new(PidGains::default())
        .unwrap()
        .with_gravity_feedforward(model.clone());
    assert!(!plain.has_gravity_feedforward());
    let (q, qd) = path_state(1.3);
    let inp = input(q + v(0.01, -0.01, 0.02), q, qd, qd + v(0.1, 0.0, -0.1));
    let a = plain.step(&inp, 1e-3).unwrap().tau;
    let b = with_g.step(&inp, 1e-3).unwrap().tau;
    let g = model.evaluate(&q, &qd).unwrap().1.gravity;
    assert!(g.amax() > 0.01, "gravity torques are significant: {g:?}");
    assert_vec_eq(&(b - a), &g, 1e-15, "feed-forward");
}

#[test]
fn pid_default_is_model_free() {
    let pid = Pid::new(PidGains::default()).unwrap();
    assert!(!pid.has_gravity_feedforward());
    assert_eq!(pid.name(), "PID");
}

#[test]
fn controllers_reject_bad_steps() {
    let mut pid = Pid::new(PidGains::default()).unwrap();
    let good = error_input(Vector3::zeros(), Vector3::zeros());
    for dt in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
        let err = pid.step(&good, dt).unwrap_err();
        assert!(
            matches!(&err, Error::InvalidParameter { key, .. } if key == "dt"),
            "{err}"
        );
    }
    let mut bad = good;
    bad.q.y = f64::NAN;
    assert_eq!(
        pid.step(&bad, 1e-3).unwrap_err(),
        Error::NonFinite("measured q".into())
    );
    let mut bad = good;
    bad.reference.qdd.x = f64::INFINITY;
    assert_eq!(
        pid.step(&bad, 1e-3).unwrap_err(),
        Error::NonFinite("reference.qdd".into())
    );
    // Nothing was integrated by the refused steps.
    assert_eq!(pid.integral(), Vector3::zeros());
}

#[test]
fn pid_rejects_invalid_gains() {
    let g = PidGains {
        kd: v(0.2, -0.1, 0.2),
        ..PidGains::default()
    };
    let msg = Pid::new(g).err().unwrap().to_string();
    assert!(
        msg.contains("`kd`") && msg.contains("-0.1") && msg.contains("joint 2"),
        "{msg}"
    );
    let g = PidGains {
        ki: v(f64::NAN, 1.0, 1.0),
        ..PidGains::default()
    };
    let msg = Pid::new(g).err().unwrap().to_string();
    assert!(
        msg.contains("`ki`") && msg.contains("NaN") && msg.contains("finite"),
        "{msg}"
    );
    let g = PidGains {
        integral_limit: Vector3::zeros(),
        ..PidGains::default()
    };
    assert!(Pid::new(g).is_err());
    let g = PidGains {
        torque_limit: Some(v(1.0, 0.0, 1.0)),
        ..PidGains::default()
    };
    assert!(Pid::new(g).is_err());
}

// ---------------------------------------------------------------- computed torque

/// The reference of the paper's path at `t` (the paper's section IV).
fn path_point(t: f64) -> JointPoint {
    let mech = Mechanism::default();
    task_to_joint(&mech, &PaperTrajectory::default().task_point(t), KNEE_OUT).unwrap()
}

fn path_state(t: f64) -> (Vector3<f64>, Vector3<f64>) {
    let p = path_point(t);
    (p.q, p.qd)
}

/// Measured states near the paper's path: the reference plus errors of a few
/// degrees and tenths of rad/s.
fn tracking_inputs() -> Vec<ControlInput> {
    let offsets = [
        (v(0.0, 0.0, 0.0), v(0.0, 0.0, 0.0)),
        (v(0.02, -0.01, 0.03), v(0.3, -0.2, 0.1)),
        (v(-0.05, 0.04, -0.02), v(-0.5, 0.4, 0.6)),
        (v(0.001, 0.002, -0.003), v(1.5, -1.0, 0.8)),
    ];
    let mut out = Vec::new();
    for (n, t) in [0.0, 0.7, 1.9, 2.6, 3.3, 4.1, 5.0].into_iter().enumerate() {
        let r = path_point(t);
        let (dq, dqd) = offsets[n % offsets.len()];
        out.push(ControlInput {
            t,
            reference: r,
            q: r.q - dq,
            qd: r.qd - dqd,
        });
    }
    out
}

#[test]
fn computed_torque_with_the_full_model_linearises_exactly() {
    let full = Arc::new(FullModel::new(Mechanism::default()));
    let kp = v(400.0, 300.0, 500.0);
    let kd = v(40.0, 35.0, 45.0);
    let mut ct = ComputedTorque::new(full.clone(), kp, kd).unwrap();
    for inp in tracking_inputs() {
        let out = ct.step(&inp, 1e-3).unwrap();
        assert_eq!((out.gains.unwrap().kp, out.gains.unwrap().kd), (kp, kd));
        let qdd = full.forward_dynamics(&inp.q, &inp.qd, &out.tau).unwrap();
        // eq. 26-27: qdd = u = qdd_d + K_D de + K_P e.
        let u = inp.reference.qdd
            + kd.component_mul(&(inp.reference.qd - inp.qd))
            + kp.component_mul(&(inp.reference.q - inp.q));
        let rel = (qdd - u).norm() / u.norm().max(1e-300);
        assert!(
            rel <= 1e-10,
            "t = {}: qdd {qdd:?} vs u {u:?}, relative {rel:e}",
            inp.t
        );
    }
}

#[test]
fn computed_torque_with_the_lumped_estimate_leaves_the_model_error() {
    let mech = Mechanism::default();
    let full = FullModel::new(mech.clone());
    let lumped = Arc::new(LumpedModel::new(mech).unwrap());
    let mut ct = ComputedTorque::with_default_gains(lumped.clone());
    let mut largest: f64 = 0.0;
    for inp in tracking_inputs() {
        let out = ct.step(&inp, 1e-3).unwrap();
        let qdd = full.forward_dynamics(&inp.q, &inp.qd, &out.tau).unwrap();
        let u = inp.reference.qdd
            + 40.0 * (inp.reference.qd - inp.qd)
            + 400.0 * (inp.reference.q - inp.q);
        // eq. 25: qdd = M^-1 M^ u + M^-1 P, P = (c^ - c) + (g^ - g).
        let (_, plant) = full.evaluate(&inp.q, &inp.qd).unwrap();
        let (_, est) = lumped.evaluate(&inp.q, &inp.qd).unwrap();
        let p = est.velocity_product - plant.velocity_product + est.gravity - plant.gravity;
        let eq25 = plant.solve_mass(&(est.mass_matrix * u + p)).unwrap();
        let rel = (qdd - eq25).norm() / eq25.norm();
        assert!(rel <= 1e-10, "t = {}: eq. 25 relative {rel:e}", inp.t);
        largest = largest.max((qdd - u).norm());
    }
    // The lumped estimate misses part of the driven links' inertia: a model
    // error of order 1e-2 rad/s^2 (2e-5 N m on a 7e-4 kg m^2 joint).
    assert!(largest > 1e-3, "the model error should show: {largest:e}");
}

#[test]
fn computed_torque_returns_the_estimates_refusal() {
    let mech = Mechanism::default();
    let lumped = Arc::new(LumpedModel::new(mech).unwrap());
    let mut ct = ComputedTorque::with_default_gains(lumped.clone());
    // All three master links horizontal: the forward kinematics puts the
    // platform centre on the base centre, a degenerate configuration.
    let q = Vector3::zeros();
    let expected = lumped.evaluate(&q, &Vector3::zeros()).unwrap_err();
    let inp = input(q, q, Vector3::zeros(), Vector3::zeros());
    assert_eq!(ct.step(&inp, 1e-3).unwrap_err(), expected);
}

#[test]
fn computed_torque_rejects_non_positive_gains() {
    let full: Arc<dyn Dynamics> = Arc::new(FullModel::new(Mechanism::default()));
    let msg = ComputedTorque::new(full.clone(), v(400.0, 0.0, 400.0), Vector3::repeat(40.0))
        .err()
        .unwrap()
        .to_string();
    assert!(
        msg.contains("`kp`") && msg.contains("joint 2") && msg.contains("greater than 0"),
        "{msg}"
    );
    assert!(
        ComputedTorque::new(full, Vector3::repeat(400.0), v(40.0, 40.0, f64::INFINITY)).is_err()
    );
}

// ---------------------------------------------------------------- configuration

fn parse(toml_text: &str) -> Result<ControllerConfig, String> {
    #[derive(serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct File {
        controller: ControllerConfig,
    }
    toml::from_str::<File>(toml_text)
        .map(|f| f.controller)
        .map_err(|e| e.to_string())
}

fn lumped_arc() -> Arc<dyn Dynamics> {
    Arc::new(LumpedModel::new(Mechanism::default()).unwrap())
}

#[test]
fn config_defaults_and_scalar_or_array_gains() {
    let c = parse("[controller]\nkind = \"computed_torque\"\n").unwrap();
    assert_eq!(
        c,
        ControllerConfig::ComputedTorque(ComputedTorqueConfig::default())
    );
    assert!(c.uses_estimate());
    let c =
        parse("[controller]\nkind = \"computed_torque\"\nkp = 100\nkd = [10, 12.5, 14]\n").unwrap();
    let ControllerConfig::ComputedTorque(ct) = &c else {
        panic!("{c:?}")
    };
    assert_eq!(ct.kp.0, [100.0; 3]);
    assert_eq!(ct.kd.0, [10.0, 12.5, 14.0]);
    let c = parse("[controller]\nkind = \"pid\"\n").unwrap();
    assert_eq!(c, ControllerConfig::Pid(PidConfig::default()));
    assert!(!c.uses_estimate());
    let c = parse("[controller]\nkind = \"pid\"\ngravity_feedforward = true\n").unwrap();
    assert!(c.uses_estimate());
}

#[test]
fn config_round_trips_with_every_field_explicit() {
    for c in [
        ControllerConfig::Pid(PidConfig::default()),
        ControllerConfig::ComputedTorque(ComputedTorqueConfig::default()),
    ] {
        let text = toml::to_string(&c).unwrap();
        let back: ControllerConfig = toml::from_str(&text).unwrap();
        assert_eq!(back, c, "{text}");
        let json = serde_json::to_value(&c).unwrap();
        assert_eq!(json["kind"], c.kind());
        assert!(json.get("kp").unwrap().is_array(), "{json}");
    }
    let text = toml::to_string(&ControllerConfig::Pid(PidConfig::default())).unwrap();
    for key in [
        "kind",
        "gravity_feedforward",
        "kp",
        "ki",
        "kd",
        "integral_limit",
    ] {
        assert!(
            text.contains(&format!("{key} = ")),
            "{key} missing from\n{text}"
        );
    }
}

#[test]
fn config_rejects_unknown_keys_and_bad_shapes() {
    let err = parse("[controller]\nkind = \"computed_torque\"\nkq = 3\n").unwrap_err();
    assert!(err.contains("kq"), "{err}");
    let err = parse("[controller]\nkind = \"pid\"\nk_e = 3\n").unwrap_err();
    assert!(err.contains("k_e"), "{err}");
    let err = parse("[controller]\nkind = \"lqr\"\n").unwrap_err();
    assert!(err.contains("lqr"), "{err}");
    let err = parse("[controller]\nkind = \"pid\"\nkp = [1, 2]\n").unwrap_err();
    assert!(err.contains("3 numbers"), "{err}");
    let err = parse("[controller]\nkind = \"pid\"\nkp = [1, 2, 3, 4]\n").unwrap_err();
    assert!(err.contains("3 numbers"), "{err}");
    let err = parse("[controller]\nkind = \"pid\"\nkp = \"high\"\n").unwrap_err();
    assert!(err.contains("3 numbers"), "{err}");
    // The model is the caller's (a scenario's [estimate]), not a controller key.
    let err = parse("[controller]\nkind = \"computed_torque\"\nestimate = \"full\"\n").unwrap_err();
    assert!(err.contains("estimate"), "{err}");
}

#[test]
fn config_validation_names_key_and_value() {
    let cases = [
        (
            "kind = \"computed_torque\"\nkp = -400",
            "controller.kp",
            "-400",
        ),
        (
            "kind = \"computed_torque\"\nkd = [40, 0, 40]",
            "controller.kd",
            "[40, 0, 40]",
        ),
        (
            "kind = \"computed_torque\"\nkp = nan",
            "controller.kp",
            "NaN",
        ),
        (
            "kind = \"pid\"\nki = [1, -2, 3]",
            "controller.ki",
            "[1, -2, 3]",
        ),
        ("kind = \"pid\"\nkp = inf", "controller.kp", "inf"),
        (
            "kind = \"pid\"\nintegral_limit = 0",
            "controller.integral_limit",
            "[0, 0, 0]",
        ),
    ];
    for (body, key, value) in cases {
        let c = parse(&format!("[controller]\n{body}\n")).unwrap();
        for err in [
            c.validate().unwrap_err(),
            c.build(lumped_arc(), Path::new(".")).err().unwrap(),
        ] {
            let Error::InvalidParameter {
                key: k, value: v, ..
            } = &err
            else {
                panic!("{err}")
            };
            assert_eq!(k, key, "{err}");
            assert!(v.contains(value), "{err}");
        }
    }
}

#[test]
fn config_builds_the_named_controller() {
    let dir = Path::new(".");
    let inp = error_input(v(0.01, 0.0, -0.01), Vector3::zeros());
    let mut pid = ControllerConfig::Pid(PidConfig::default())
        .build(lumped_arc(), dir)
        .unwrap();
    assert_eq!(pid.name(), "PID");
    let mut direct = Pid::new(PidGains::default()).unwrap();
    assert_eq!(
        pid.step(&inp, 1e-3).unwrap(),
        direct.step(&inp, 1e-3).unwrap()
    );
    let c = parse("[controller]\nkind = \"pid\"\ngravity_feedforward = true\n").unwrap();
    assert_eq!(c.build(lumped_arc(), dir).unwrap().name(), "PID+g");
    let (q, qd) = path_state(2.0);
    let inp = input(q + v(0.003, -0.001, 0.0), q, qd, qd + v(0.0, 0.02, -0.05));
    let mut ct = ControllerConfig::ComputedTorque(ComputedTorqueConfig::default())
        .build(lumped_arc(), dir)
        .unwrap();
    let mut direct = ComputedTorque::with_default_gains(lumped_arc());
    assert_eq!(
        ct.step(&inp, 1e-3).unwrap(),
        direct.step(&inp, 1e-3).unwrap()
    );
    // The default is the paper's controller.
    let mut fuzzy = ControllerConfig::default()
        .build(lumped_arc(), dir)
        .unwrap();
    assert_eq!(fuzzy.name(), "fuzzy CT-PD");
    let mut direct = FuzzyComputedTorque::with_defaults(lumped_arc()).unwrap();
    assert_eq!(
        fuzzy.step(&inp, 1e-3).unwrap(),
        direct.step(&inp, 1e-3).unwrap()
    );
}

// ---------------------------------------------------------------- fuzzy computed torque

/// An independent evaluation of the default self-tuning system, written from
/// docs/control.md and MATLAB's definitions (zmf, trimf, smf; min AND and
/// implication, max aggregation, centroid over `linspace(lo, hi, 101)`),
/// sharing no code with `spw::fuzzy`.
mod reference_fis {
    fn zmf(x: f64, a: f64, b: f64) -> f64 {
        let m = (a + b) / 2.0;
        if x <= a {
            1.0
        } else if x <= m {
            1.0 - 2.0 * ((x - a) / (b - a)).powi(2)
        } else if x <= b {
            2.0 * ((x - b) / (b - a)).powi(2)
        } else {
            0.0
        }
    }

    fn smf(x: f64, a: f64, b: f64) -> f64 {
        1.0 - zmf(x, a, b)
    }

    fn trimf(x: f64, a: f64, b: f64, c: f64) -> f64 {
        let left = if b > a { (x - a) / (b - a) } else { 1.0 };
        let right = if c > b { (c - x) / (c - b) } else { 1.0 };
        left.min(right).max(0.0)
    }

    /// Term `k` (0 = NB ... 6 = PB) of docs/control.md, its break points
    /// on `[-3, 3]` divided by `d` (10 for dKp's `[-0.3, 0.3]`).
    pub fn term(k: usize, x: f64, d: f64) -> f64 {
        let p = |v: f64| v / d;
        match k {
            0 => zmf(x, p(-3.0), p(-1.0)),
            1 => trimf(x, p(-3.0), p(-2.0), p(0.0)),
            2 => trimf(x, p(-3.0), p(-1.0), p(1.0)),
            3 => trimf(x, p(-2.0), p(0.0), p(2.0)),
            4 => trimf(x, p(-1.0), p(1.0), p(3.0)),
            5 => trimf(x, p(0.0), p(2.0), p(3.0)),
            _ => smf(x, p(1.0), p(3.0)),
        }
    }

    const NAMES: [&str; 7] = ["NB", "NM", "NS", "ZO", "PS", "PM", "PB"];
    const DKP: &str = "PB PB PM PM PS ZO ZO  PB PB PM PS PS ZO NS  PM PM PM PS ZO NS NS
        PM PM PS ZO NS NM NM  PS PS ZO NS NS NM NM  PS ZO NS NM NM NM NB  ZO ZO NM NM NM NB NB";
    const DKD: &str = "PS NS NB NB NB NM PS  PS NS NB NM NM NS ZO  ZO NS NM NM NS NS ZO
        ZO NS NS NS NS NS ZO  ZO ZO ZO ZO ZO ZO ZO  PB NS PS PS PS PS PB  PB PM PM PM PS PS PB";

    fn table(text: &str) -> Vec<usize> {
        text.split_whitespace()
            .map(|w| NAMES.iter().position(|n| *n == w).unwrap())
            .collect()
    }

    /// `(dKp, dKd)` at `(E, EC)`.
    pub fn eval(e: f64, ec: f64) -> (f64, f64) {
        let (dkp, dkd) = (table(DKP), table(DKD));
        assert_eq!((dkp.len(), dkd.len()), (49, 49));
        let mut out = [0.0; 2];
        for (o, (rules, d)) in [(&dkp, 10.0), (&dkd, 1.0)].into_iter().enumerate() {
            let (lo, hi) = (-3.0 / d, 3.0 / d);
            let (mut num, mut den) = (0.0, 0.0);
            for i in 0..101 {
                let x = if i == 100 {
                    hi
                } else {
                    lo + (i as f64 * (hi - lo)) / 100.0
                };
                let mut mu: f64 = 0.0;
                for (r, &out_term) in rules.iter().enumerate() {
                    let w = term(r / 7, e, 1.0).min(term(r % 7, ec, 1.0));
                    mu = mu.max(w.min(term(out_term, x, d)));
                }
                num += x * mu;
                den += mu;
            }
            out[o] = num / den;
        }
        (out[0], out[1])
    }
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs())
}

#[test]
fn fuzzy_gains_at_zero_error_are_the_default_systems_value() {
    let mut fz = FuzzyComputedTorque::with_defaults(lumped_arc()).unwrap();
    let (dkp, dkd) = reference_fis::eval(0.0, 0.0);
    // By hand: at E = EC = 0 only NS, ZO, PS fire (0.5, 1, 0.5); dKd's rules
    // there are NM, NS, ZO with NS at full strength, so dKd(0, 0) is negative,
    // and dKp's are PM, PS, ZO, NS with ZO at full strength.
    assert!(dkd < -0.5 && dkd > -1.5, "dKd(0, 0) = {dkd}");
    assert!(dkp.abs() < 0.1, "dKp(0, 0) = {dkp}");
    let (q, qd) = path_state(1.0);
    let out = fz.step(&input(q, q, qd, qd), 1e-3).unwrap();
    for i in 0..3 {
        assert!(
            close(out.gains.unwrap().kp[i], 400.0 + 200.0 * dkp, 1e-12),
            "K_P {} vs {}",
            out.gains.unwrap().kp[i],
            400.0 + 200.0 * dkp
        );
        assert!(
            close(out.gains.unwrap().kd[i], 40.0 + 5.0 * dkd, 1e-12),
            "K_D {} vs {}",
            out.gains.unwrap().kd[i],
            40.0 + 5.0 * dkd
        );
    }
}

#[test]
fn fuzzy_gains_follow_the_default_system_per_joint() {
    let mut fz = FuzzyComputedTorque::with_defaults(lumped_arc()).unwrap();
    // Errors spread over the universe, a different one on each joint.
    let samples = [
        (v(0.001, -0.004, 0.013), v(-0.05, 0.11, 0.02)),
        (v(-0.017, 0.008, 0.0), v(0.18, -0.007, -0.15)),
        (v(0.0195, -0.0123, 0.006), v(0.0, 0.033, -0.19)),
    ];
    for (e, de) in samples {
        let (kp, kd) = fz.tuned_gains(&e, &de).unwrap();
        for i in 0..3 {
            let (dkp, dkd) = reference_fis::eval(150.0 * e[i], 15.0 * de[i]);
            assert!(
                close(kp[i], 400.0 + 200.0 * dkp, 1e-12),
                "joint {i}: {} vs {}",
                kp[i],
                400.0 + 200.0 * dkp
            );
            assert!(
                close(kd[i], 40.0 + 5.0 * dkd, 1e-12),
                "joint {i}: {} vs {}",
                kd[i],
                40.0 + 5.0 * dkd
            );
        }
    }
}

#[test]
fn fuzzy_inputs_are_clamped_to_the_universe() {
    let mut fz = FuzzyComputedTorque::with_defaults(lumped_arc()).unwrap();
    let system = CompiledSystem::new(&default_self_tuning(), Resolution::default()).unwrap();
    for (se, sec) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
        // At the edge: E = +-3, EC = +-3 exactly.
        let edge = system.eval(&[3.0 * se, 3.0 * sec]).unwrap();
        let huge = fz
            .tuned_gains(&Vector3::repeat(5.0 * se), &Vector3::repeat(-1e6 * -sec))
            .unwrap();
        assert_eq!(huge.0, Vector3::repeat(400.0 + 200.0 * edge[0]));
        assert_eq!(huge.1, Vector3::repeat(40.0 + 5.0 * edge[1]));
        // Just past the edge: the same.
        let past = fz
            .tuned_gains(
                &Vector3::repeat(0.0201 * se),
                &Vector3::repeat(0.2001 * sec),
            )
            .unwrap();
        assert_eq!(past, huge);
    }
}

#[test]
fn fuzzy_gains_stay_positive() {
    // Defaults: K_P in [340, 460], K_D in [25, 55] everywhere.
    let mut fz = FuzzyComputedTorque::with_defaults(lumped_arc()).unwrap();
    for a in -12..=12 {
        for b in -12..=12 {
            let e = Vector3::repeat(a as f64 * 0.002);
            let de = Vector3::repeat(b as f64 * 0.02);
            let (kp, kd) = fz.tuned_gains(&e, &de).unwrap();
            assert!(
                kp.x >= 340.0 && kp.x <= 460.0,
                "K_P {kp:?} at e {e:?}, de {de:?}"
            );
            assert!(
                kd.x >= 25.0 && kd.x <= 55.0,
                "K_D {kd:?} at e {e:?}, de {de:?}"
            );
        }
    }
    // Scalings that would drive the gains negative meet the floor instead.
    let gains = FuzzyGains {
        g_p: Vector3::repeat(5000.0),
        g_d: Vector3::repeat(100.0),
        ..FuzzyGains::default()
    };
    let system =
        Arc::new(CompiledSystem::new(&default_self_tuning(), Resolution::default()).unwrap());
    let mut fz = FuzzyComputedTorque::new(lumped_arc(), system.clone(), gains).unwrap();
    // E = 0, EC = 3 (ZO row, PB column): dKp is NM, dKd is ZO; E = PB, EC = PB:
    // dKp NB. Somewhere the raw gain is negative:
    let mut floored = 0;
    for a in -6..=6 {
        for b in -6..=6 {
            let e = Vector3::repeat(a as f64 * 0.02 / 6.0);
            let de = Vector3::repeat(b as f64 * 0.2 / 6.0);
            let (kp, kd) = fz.tuned_gains(&e, &de).unwrap();
            let raw = system.eval(&[150.0 * e.x, 15.0 * de.x]).unwrap();
            let raw_kp = 400.0 + 5000.0 * raw[0];
            let raw_kd = 40.0 + 100.0 * raw[1];
            assert!(kp.x > 0.0 && kd.x > 0.0);
            assert_eq!(kp.x, raw_kp.max(0.4));
            assert_eq!(kd.x, raw_kd.max(0.04));
            floored += usize::from(raw_kp < 0.4) + usize::from(raw_kd < 0.04);
        }
    }
    assert!(floored > 0, "the floor should have been reached");
}

#[test]
fn fuzzy_ct_is_computed_torque_with_the_tuned_gains() {
    let mut fz = FuzzyComputedTorque::with_defaults(lumped_arc()).unwrap();
    for inp in tracking_inputs() {
        let out = fz.step(&inp, 1e-3).unwrap();
        let (kp, kd) = fz
            .tuned_gains(&inp.position_error(), &inp.velocity_error())
            .unwrap();
        assert_eq!((out.gains.unwrap().kp, out.gains.unwrap().kd), (kp, kd));
        let mut ct = ComputedTorque::new(lumped_arc(), kp, kd).unwrap();
        assert_eq!(out.tau, ct.step(&inp, 1e-3).unwrap().tau);
    }
    // With no tuning (g_p = g_d = 0) it is the computed-torque controller.
    let gains = FuzzyGains {
        g_p: Vector3::zeros(),
        g_d: Vector3::zeros(),
        ..FuzzyGains::default()
    };
    let system =
        Arc::new(CompiledSystem::new(&default_self_tuning(), Resolution::default()).unwrap());
    let mut fz = FuzzyComputedTorque::new(lumped_arc(), system, gains).unwrap();
    let mut ct = ComputedTorque::with_default_gains(lumped_arc());
    for inp in tracking_inputs() {
        assert_eq!(fz.step(&inp, 1e-3).unwrap(), ct.step(&inp, 1e-3).unwrap());
    }
}

#[test]
fn fuzzy_ct_with_the_full_model_linearises_with_the_tuned_gains() {
    let full = Arc::new(FullModel::new(Mechanism::default()));
    let mut fz = FuzzyComputedTorque::with_defaults(full.clone()).unwrap();
    for inp in tracking_inputs() {
        let out = fz.step(&inp, 1e-3).unwrap();
        let qdd = full.forward_dynamics(&inp.q, &inp.qd, &out.tau).unwrap();
        let u = inp.reference.qdd
            + out.gains.unwrap().kd.component_mul(&inp.velocity_error())
            + out.gains.unwrap().kp.component_mul(&inp.position_error());
        let rel = (qdd - u).norm() / u.norm();
        assert!(rel <= 1e-10, "t = {}: relative {rel:e}", inp.t);
    }
}

#[test]
fn fuzzy_ct_returns_the_estimates_refusal() {
    let lumped = lumped_arc();
    let mut fz = FuzzyComputedTorque::with_defaults(lumped.clone()).unwrap();
    let q = Vector3::zeros();
    let expected = lumped.evaluate(&q, &Vector3::zeros()).unwrap_err();
    assert_eq!(fz.step(&input(q, q, q, q), 1e-3).unwrap_err(), expected);
}

#[test]
fn fuzzy_rejects_bad_scalings() {
    let system =
        Arc::new(CompiledSystem::new(&default_self_tuning(), Resolution::default()).unwrap());
    let cases: [(FuzzyGains, &str); 4] = [
        (
            FuzzyGains {
                k_e: v(150.0, 0.0, 150.0),
                ..FuzzyGains::default()
            },
            "`k_e`",
        ),
        (
            FuzzyGains {
                k_ec: v(-15.0, 15.0, 15.0),
                ..FuzzyGains::default()
            },
            "`k_ec`",
        ),
        (
            FuzzyGains {
                g_p: v(200.0, 200.0, -1.0),
                ..FuzzyGains::default()
            },
            "`g_p`",
        ),
        (
            FuzzyGains {
                gain_floor: 0.0,
                ..FuzzyGains::default()
            },
            "`gain_floor`",
        ),
    ];
    for (gains, key) in cases {
        let msg = FuzzyComputedTorque::new(lumped_arc(), system.clone(), gains)
            .err()
            .unwrap()
            .to_string();
        assert!(msg.contains(key), "{msg}");
    }
}

/// A scratch directory for this test process.
fn scratch_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("spw-control-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn config_fuzzy_defaults_and_fis_files() {
    let c = parse("[controller]\nkind = \"fuzzy_computed_torque\"\n").unwrap();
    assert_eq!(
        c,
        ControllerConfig::FuzzyComputedTorque(FuzzyComputedTorqueConfig::default())
    );
    assert_eq!(c, ControllerConfig::default());
    let ControllerConfig::FuzzyComputedTorque(f) = &c else {
        panic!()
    };
    assert_eq!(f.gains(), FuzzyGains::default());
    assert_eq!(f.k_e.0, [150.0; 3]);
    assert_eq!(f.k_ec.0, [15.0; 3]);
    assert_eq!(f.samples, 101);
    let text = toml::to_string(&c).unwrap();
    assert_eq!(toml::from_str::<ControllerConfig>(&text).unwrap(), c);
    for key in [
        "kp",
        "kd",
        "k_e",
        "k_ec",
        "g_p",
        "g_d",
        "gain_floor",
        "samples",
    ] {
        assert!(
            text.contains(&format!("{key} = ")),
            "{key} missing from\n{text}"
        );
    }

    let dir = scratch_dir("fis");
    // The default system written out and read back gives the same controller.
    std::fs::write(dir.join("tuner.fis"), write_fis(&default_self_tuning())).unwrap();
    let from_file =
        parse("[controller]\nkind = \"fuzzy_computed_torque\"\nfis = \"tuner.fis\"\n").unwrap();
    let (q, qd) = path_state(3.0);
    let inp = input(q + v(0.004, -0.007, 0.001), q, qd + v(0.03, 0.0, -0.08), qd);
    let a = from_file
        .build(lumped_arc(), &dir)
        .unwrap()
        .step(&inp, 1e-3)
        .unwrap();
    let b = c
        .build(lumped_arc(), &dir)
        .unwrap()
        .step(&inp, 1e-3)
        .unwrap();
    assert_eq!(a, b);
    // Exact defuzzification differs from MATLAB's 101 samples, slightly.
    let exact = parse("[controller]\nkind = \"fuzzy_computed_torque\"\nsamples = 0\n").unwrap();
    let e = exact
        .build(lumped_arc(), &dir)
        .unwrap()
        .step(&inp, 1e-3)
        .unwrap();
    assert!(
        (e.gains.unwrap().kp - b.gains.unwrap().kp).amax() > 0.0
            && (e.gains.unwrap().kp - b.gains.unwrap().kp).amax() < 5.0,
        "{:?} vs {:?}",
        e.gains.unwrap().kp,
        b.gains.unwrap().kp
    );

    // A system with one output, a missing file, a bad sample count.
    let mut one_output = default_self_tuning();
    one_output.outputs.pop();
    for r in &mut one_output.rules {
        r.consequent.pop();
    }
    std::fs::write(dir.join("one.fis"), write_fis(&one_output)).unwrap();
    let c = parse("[controller]\nkind = \"fuzzy_computed_torque\"\nfis = \"one.fis\"\n").unwrap();
    let err = c.build(lumped_arc(), &dir).err().unwrap();
    let msg = err.to_string();
    assert!(
        matches!(&err, Error::InvalidParameter { key, value, .. } if key == "controller.fis" && value == "one.fis"),
        "{msg}"
    );
    assert!(msg.contains("2 input(s) and 1 output(s)"), "{msg}");
    let c =
        parse("[controller]\nkind = \"fuzzy_computed_torque\"\nfis = \"absent.fis\"\n").unwrap();
    let msg = c.build(lumped_arc(), &dir).err().unwrap().to_string();
    assert!(
        msg.contains("controller.fis") && msg.contains("absent.fis"),
        "{msg}"
    );
    let c = parse("[controller]\nkind = \"fuzzy_computed_torque\"\nsamples = 1\n").unwrap();
    let msg = c.validate().unwrap_err().to_string();
    assert!(msg.contains("controller.samples"), "{msg}");
    let c = parse("[controller]\nkind = \"fuzzy_computed_torque\"\nk_e = 0\n").unwrap();
    let msg = c.validate().unwrap_err().to_string();
    assert!(
        msg.contains("controller.k_e") && msg.contains("[0, 0, 0]"),
        "{msg}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

// ---------------------------------------------------------------- integral action

/// The closed loop held at `q0` with an exact estimate (the plant's own full
/// model), a constant disturbance torque `d` and the command clipped at
/// `limit`: RK4 at 1e-4 s, zero-order hold at 1 kHz, from `q0 + offset`.
/// Returns the error `q0 - q` per step and the controller.
fn hold_loop<C: Controller>(
    c: C,
    d: Vector3<f64>,
    offset: Vector3<f64>,
    limit: f64,
    seconds: f64,
) -> (Vec<Vector3<f64>>, C) {
    hold_loop_probed(c, d, offset, limit, seconds, &mut |_| {})
}

/// [`hold_loop`], calling `probe` with the controller after every step.
fn hold_loop_probed<C: Controller>(
    mut c: C,
    d: Vector3<f64>,
    offset: Vector3<f64>,
    limit: f64,
    seconds: f64,
    probe: &mut dyn FnMut(&C),
) -> (Vec<Vector3<f64>>, C) {
    let plant = FullModel::new(Mechanism::default());
    let q0 = task_to_joint(
        &Mechanism::default(),
        &PaperTrajectory::default().task_point(1.0),
        KNEE_OUT,
    )
    .unwrap()
    .q;
    let reference = JointPoint {
        q: q0,
        qd: Vector3::zeros(),
        qdd: Vector3::zeros(),
    };
    let (mut q, mut qd) = (q0 + offset, Vector3::zeros());
    let f = |q: &Vector3<f64>, qd: &Vector3<f64>, tau: &Vector3<f64>| {
        plant.forward_dynamics(q, qd, &(tau + d)).unwrap()
    };
    let mut errors = Vec::new();
    let h = 1e-4;
    for k in 0..(seconds * 1000.0).round() as usize {
        let input = ControlInput {
            t: k as f64 * 1e-3,
            reference,
            q,
            qd,
        };
        let tau = c
            .step(&input, 1e-3)
            .unwrap()
            .tau
            .map(|u| u.clamp(-limit, limit));
        probe(&c);
        for _ in 0..10 {
            let (a1, v1) = (f(&q, &qd, &tau), qd);
            let (a2, v2) = (
                f(&(q + h / 2.0 * v1), &(qd + h / 2.0 * a1), &tau),
                qd + h / 2.0 * a1,
            );
            let (a3, v3) = (
                f(&(q + h / 2.0 * v2), &(qd + h / 2.0 * a2), &tau),
                qd + h / 2.0 * a2,
            );
            let (a4, v4) = (f(&(q + h * v3), &(qd + h * a3), &tau), qd + h * a3);
            q += h / 6.0 * (v1 + 2.0 * v2 + 2.0 * v3 + v4);
            qd += h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
        }
        errors.push(q0 - q);
    }
    (errors, c)
}

fn exact() -> Arc<dyn Dynamics> {
    Arc::new(FullModel::new(Mechanism::default()))
}

#[test]
fn integral_action_removes_the_steady_error_of_a_constant_disturbance_that_pd_keeps() {
    use spw::control::IntegralAction;
    let d = v(0.01, -0.008, 0.005);
    let plant = FullModel::new(Mechanism::default());
    // PD: at rest, 0 = M (K_P e) + d, so e = -M(q)^-1 d / K_P exactly.
    let (e_pd, _) = hold_loop(
        ComputedTorque::with_default_gains(exact()),
        d,
        v(0.01, 0.0, -0.01),
        10.0,
        8.0,
    );
    let e = *e_pd.last().unwrap();
    let q_end = task_to_joint(
        &Mechanism::default(),
        &PaperTrajectory::default().task_point(1.0),
        KNEE_OUT,
    )
    .unwrap()
    .q - e;
    let m = plant.mass_matrix(&q_end).unwrap();
    let expected = -(m.try_inverse().unwrap() * d) / 400.0;
    assert!(
        (e - expected).norm() < 1e-9 * expected.norm(),
        "PD steady error {e} vs {expected}"
    );
    assert!(
        expected.norm() > 1e-3,
        "the disturbance is felt: {expected}"
    );
    // With K_I = 2000 1/s^3 (< K_P K_D = 16000): no steady error, and the
    // integral holds the disturbance, K_I z = -M^-1 d.
    let ki = Vector3::repeat(2000.0);
    let ct = ComputedTorque::with_default_gains(exact())
        .with_integral(IntegralAction {
            ki,
            torque_limit: None,
        })
        .unwrap();
    assert!(!ct.is_stateless());
    let (e_pid, ct) = hold_loop(ct, d, v(0.01, 0.0, -0.01), 10.0, 8.0);
    let e = *e_pid.last().unwrap();
    assert!(e.norm() < 1e-10, "steady error with integral action {e}");
    // At rest at q0: 0 = M(q0) K_I z + d.
    let m0 = plant.mass_matrix(&(q_end + e_pd.last().unwrap())).unwrap();
    let held = -(m0.try_inverse().unwrap() * d);
    let z = ki.component_mul(&ct.integral());
    assert!(
        (z - held).norm() < 1e-6 * held.norm(),
        "K_I z = {z} vs -M^-1 d = {held}"
    );
    // The same in the fuzzy self-tuning PD.
    let fz = FuzzyComputedTorque::with_defaults(exact())
        .unwrap()
        .with_integral(IntegralAction {
            ki,
            torque_limit: None,
        })
        .unwrap();
    let (e_fz, _) = hold_loop(fz, d, v(0.01, 0.0, -0.01), 10.0, 8.0);
    assert!(
        e_fz.last().unwrap().norm() < 1e-10,
        "fuzzy: {}",
        e_fz.last().unwrap()
    );
}

#[test]
fn an_integral_gain_at_or_beyond_kp_kd_is_refused_by_the_routh_hurwitz_bound() {
    // s^3 + K_D s^2 + K_P s + K_I: Hurwitz only for K_I < K_P K_D (16000).
    let e = parse("[controller]\nkind = \"computed_torque\"\nki = [2000, 16000, 2000]\n")
        .unwrap()
        .validate()
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`controller.ki`") && e.contains("joint 2") && e.contains("K_P K_D = 16000"),
        "{e}"
    );
    let ok =
        parse("[controller]\nkind = \"computed_torque\"\nki = 15999\ntorque_limit = 2\n").unwrap();
    ok.validate().unwrap();
    let built = ok.build(lumped_arc(), Path::new(".")).unwrap();
    assert!(!built.is_stateless());
    let e = parse("[controller]\nkind = \"fuzzy_computed_torque\"\nkp = 100\nki = 4000\n")
        .unwrap()
        .validate()
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`controller.ki`") && e.contains("K_P K_D = 4000"),
        "{e}"
    );
    let e = parse("[controller]\nkind = \"computed_torque\"\nki = 100\ntorque_limit = 0\n")
        .unwrap()
        .validate()
        .unwrap_err()
        .to_string();
    assert!(e.contains("`controller.torque_limit`"), "{e}");
    // Without `ki` the resolved config writes neither key: eq. 34 as before.
    let text =
        toml::to_string(&parse("[controller]\nkind = \"computed_torque\"\n").unwrap()).unwrap();
    assert!(
        !text.contains("ki =") && !text.contains("torque_limit"),
        "{text}"
    );
}

#[test]
fn conditional_integration_at_the_torque_limit_prevents_windup() {
    use spw::control::IntegralAction;
    let ki = Vector3::repeat(4000.0);
    // One step at a large error: the command passes 0.05 N m in the
    // direction of the error on every joint, so with the limit the integral
    // holds, and without it it grows by e dt.
    let mut inputs = input(
        v(0.0, 0.0, 0.0),
        v(0.0, 0.0, 0.0),
        v(0.0, 0.0, 0.0),
        v(0.0, 0.0, 0.0),
    );
    let r = task_to_joint(
        &Mechanism::default(),
        &PaperTrajectory::default().task_point(1.0),
        KNEE_OUT,
    )
    .unwrap();
    inputs.reference = r;
    inputs.q = r.q - v(0.2, 0.2, 0.2);
    inputs.qd = r.qd;
    let step = |torque_limit: Option<Vector3<f64>>| {
        let mut ct = ComputedTorque::with_default_gains(exact())
            .with_integral(IntegralAction { ki, torque_limit })
            .unwrap();
        let tau = ct.step(&inputs, 1e-3).unwrap().tau;
        (tau, ct.integral())
    };
    let (tau_free, z_free) = step(None);
    assert!(tau_free.iter().all(|&t| t > 0.05), "{tau_free}");
    assert!(
        (z_free - v(0.2, 0.2, 0.2) * 1e-3).norm() < 1e-15,
        "{z_free}"
    );
    let (tau_held, z_held) = step(Some(Vector3::repeat(0.05)));
    assert_eq!(z_held, Vector3::zeros());
    // The command is the law's with the held integral (here none).
    let tau_pd = ComputedTorque::with_default_gains(exact())
        .step(&inputs, 1e-3)
        .unwrap()
        .tau;
    assert!((tau_held - tau_pd).norm() < 1e-15, "{tau_held} vs {tau_pd}");

    // In the loop: a large initial error against a limit just above what
    // gravity needs, so that the command saturates for a while; the loop
    // settles either way.
    let limit = 0.085;
    let run = |torque_limit: Option<Vector3<f64>>| {
        let ct = ComputedTorque::with_default_gains(exact())
            .with_integral(IntegralAction { ki, torque_limit })
            .unwrap();
        let offset = v(0.3, -0.3, 0.3);
        let mut z_peak: f64 = 0.0;
        let (errors, ct) = hold_loop_probed(ct, Vector3::zeros(), offset, limit, 4.0, &mut |c| {
            z_peak = z_peak.max(c.integral().amax())
        });
        // How far each joint goes past the set point, the worst joint.
        let overshoot = (0..3)
            .map(|i| {
                errors
                    .iter()
                    .map(|e| (e[i] * offset[i].signum()).max(0.0))
                    .fold(0.0, f64::max)
            })
            .fold(0.0, f64::max);
        (
            overshoot,
            z_peak,
            errors.last().unwrap().norm(),
            ct.integral(),
        )
    };
    let (over_windup, z_windup, _, _) = run(None);
    let (over_held, z_held, last, z) = run(Some(Vector3::repeat(limit)));
    assert!(last < 1e-6, "settles: {last}");
    assert!(
        z.norm() < 1e-6,
        "no disturbance, so the integral returns to 0: {z}"
    );
    let msg = format!(
        "overshoot {over_held} rad with anti-windup, {over_windup} rad without; \
         peak |z| {z_held} and {z_windup} rad s"
    );
    // The saturation here is short (the integral peaks after it, while the
    // joints approach), so the gain is modest: the held integral peaks
    // lower and the overshoot is no larger.
    assert!(z_held < z_windup && over_held < over_windup, "{msg}");
}

#[test]
fn the_symmetric_rule_table_gives_the_same_gains_for_mirrored_errors_and_keeps_the_classic_half() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("fis/self_tuning_pd_symmetric.fis");
    let sym =
        CompiledSystem::new(&spw::fuzzy::load_fis(&path).unwrap(), Resolution::default()).unwrap();
    let classic = CompiledSystem::new(&default_self_tuning(), Resolution::default()).unwrap();
    let (mut ws_s, mut ws_c) = (sym.workspace(), classic.workspace());
    let eval = |c: &CompiledSystem, ws: &mut spw::fuzzy::Workspace, e: f64, ec: f64| {
        let mut out = [0.0; 2];
        c.evaluate(&[e, ec], &mut out, ws).unwrap();
        out
    };
    for i in 0..=24 {
        for j in 0..=24 {
            let (e, ec) = (-3.0 + 0.25 * i as f64, -3.0 + 0.25 * j as f64);
            let a = eval(&sym, &mut ws_s, e, ec);
            let b = eval(&sym, &mut ws_s, -e, -ec);
            assert!(
                (a[0] - b[0]).abs() < 1e-12 && (a[1] - b[1]).abs() < 1e-12,
                "({e}, {ec}): {a:?} vs {b:?}"
            );
            if e <= -2.0 {
                // Where only the rows NB, NM, NS fire, the classic table's.
                let c = eval(&classic, &mut ws_c, e, ec);
                assert!(
                    (a[0] - c[0]).abs() < 1e-12 && (a[1] - c[1]).abs() < 1e-12,
                    "({e}, {ec})"
                );
            }
        }
    }
    // The classic table is not symmetric: a steady error of one sign lowers K_P.
    let (p, n) = (
        eval(&classic, &mut ws_c, 2.5, 0.0),
        eval(&classic, &mut ws_c, -2.5, 0.0),
    );
    assert!(p[0] < 0.0 && n[0] > 0.0, "{p:?} {n:?}");
    let s = eval(&sym, &mut ws_s, 2.5, 0.0);
    assert!((s[0] - n[0]).abs() < 1e-12 && s[0] > 0.0);
    // It builds as the fuzzy controller's system.
    let c = parse("[controller]\nkind = \"fuzzy_computed_torque\"\nfis = \"fis/self_tuning_pd_symmetric.fis\"\n").unwrap();
    c.build(lumped_arc(), Path::new(env!("CARGO_MANIFEST_DIR")))
        .unwrap();
}

#[test]
fn without_its_own_torque_limit_the_integral_stops_at_the_scenarios_actuator_limit() {
    // The paper's run from a large initial joint offset against actuators
    // limited to 0.07 N m (the run from rest needs up to about 0.08 N m): the command
    // saturates for a while. An integral term without a `torque_limit` key
    // holds its integral at sim.torque_limit, exactly as with the key set to
    // it; with a limit far above the actuators' it winds up and overshoots.
    let run = |limit_key: &str| {
        let text = format!(
            "[controller]\nkind = \"computed_torque\"\nki = 4000\n{limit_key}\n\
             [sim]\ntorque_limit = [0.07, 0.07, 0.07]\ninitial_offset = [0.15, -0.15, 0.15]\nduration = 3.0\n"
        );
        let scenario = spw::scenario::Scenario::from_toml_str(&text, Path::new(".")).unwrap();
        scenario.run(&mut |_| {}).unwrap().result
    };
    let followed = run("");
    let explicit = run("torque_limit = 0.07");
    let free = run("torque_limit = 1e6");
    assert_eq!(followed.outcome, spw::sim::Outcome::Completed);
    assert!(
        followed.saturated_steps > 500,
        "{}",
        followed.saturated_steps
    );
    assert_eq!(followed.rows.len(), explicit.rows.len());
    for (a, b) in followed.rows.iter().zip(&explicit.rows) {
        assert_eq!((a.tau, a.q), (b.tau, b.q), "t = {}", a.t);
    }
    // How far each joint goes past its reference against the sign of its
    // initial error, the worst joint.
    let overshoot = |r: &spw::sim::SimResult| {
        let e0 = r.rows[0].q_ref - r.rows[0].q;
        (0..3)
            .map(|i| {
                r.rows
                    .iter()
                    .map(|row| (-(row.q_ref[i] - row.q[i]) * e0[i].signum()).max(0.0))
                    .fold(0.0, f64::max)
            })
            .fold(0.0, f64::max)
    };
    let (held, wound) = (overshoot(&followed), overshoot(&free));
    let (last_held, last_free) = (
        followed.rows.last().unwrap().task_error,
        free.rows.last().unwrap().task_error,
    );
    // Held: out of saturation after about 1.2 s, settled to 8 um at 3 s;
    // wound up: 0.09 m off at 3 s, still swinging (run at sim level
    // 0.07 N m: 1,222 and 1,559 saturated steps).
    assert!(last_held < 2e-5, "held: {last_held:e} m at 3 s");
    assert!(
        free.outcome != spw::sim::Outcome::Completed
            || (last_free > 1e3 * last_held && wound > held),
        "wound up: {:?}, {last_free:e} m at 3 s, overshoot {wound} rad vs {held} rad held",
        free.outcome
    );
}

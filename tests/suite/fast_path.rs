//! The fast evaluations against the slower formulas they replace, at random
//! states: `FullModel::terms` (the sums regrouped) against
//! `FullModel::terms_reference` (body by body), to 1e-13 relative (normwise:
//! `|new - old| <= 1e-13 |old|` for `M`, `c`, `g`, and for the forward
//! dynamics relative to the size of the terms it sums).
//! The reference formulas are the model's definition (docs/model.md section
//! 4), checked by physics in `dynamics.rs`.

use nalgebra::{Matrix3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use spw::dynamics::{Dynamics, FullModel};
use spw::kinematics::{KNEE_OUT, KinematicsData, Motion, inverse_kinematics, singularity_measures};
use spw::{Mechanism, MechanismConfig};

const TOL: f64 = 1e-13;

fn mechanisms() -> Vec<(&'static str, Mechanism)> {
    let default = Mechanism::default();
    let p = default.params().clone();
    let l = default.link_length();
    let config = |c: MechanismConfig| c.build().unwrap();
    vec![
        ("default", default),
        (
            "driven link without inertia",
            config(MechanismConfig {
                driven_link_inertia: Some(0.0),
                ..Default::default()
            }),
        ),
        (
            "driven link as two halves (delta = 0)",
            config(MechanismConfig {
                driven_link_inertia: Some(p.driven_mass * l * l / 4.0),
                ..Default::default()
            }),
        ),
        (
            "heavy links, light platform, payload",
            config(MechanismConfig {
                master_mass: Some(0.2),
                driven_mass: Some(0.3),
                platform_mass: Some(0.01),
                payload_mass: Some(0.03),
                payload_offset: Some([0.004, -0.003, 0.012]),
                payload_inertia: Some([
                    [2e-6, 1e-7, -2e-7],
                    [1e-7, 3e-6, 3e-7],
                    [-2e-7, 3e-7, 1.5e-6],
                ]),
                ..Default::default()
            }),
        ),
    ]
}

/// Random states across the workspace (cond J up to 1e3), rates up to 20 rad/s.
fn states(mech: &Mechanism, count: usize, seed: u64) -> Vec<(Vector3<f64>, Vector3<f64>)> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::with_capacity(count);
    while out.len() < count {
        let p = Vector3::new(
            rng.random_range(-0.12..0.12),
            rng.random_range(-0.12..0.12),
            rng.random_range(0.0..0.2),
        );
        let Ok(q) = inverse_kinematics(mech, &p, KNEE_OUT) else {
            continue;
        };
        let Ok(s) = singularity_measures(mech, &q) else {
            continue;
        };
        if s.cond_j > 1e3 {
            continue;
        }
        let qd = Vector3::from_fn(|_, _| rng.random_range(-20.0..20.0));
        out.push((q, qd));
    }
    out
}

fn rel_m(new: &Matrix3<f64>, old: &Matrix3<f64>) -> f64 {
    (new - old).norm() / old.norm()
}

fn rel_v(new: &Vector3<f64>, old: &Vector3<f64>) -> f64 {
    (new - old).norm() / old.norm()
}

#[test]
fn regrouped_full_model_terms_equal_the_body_by_body_sums() {
    for (name, mech) in mechanisms() {
        let model = FullModel::new(mech.clone());
        let mut worst = [0.0f64; 4];
        for (q, qd) in states(&mech, 2000, 16) {
            let k = KinematicsData::compute(&mech, &q, &qd).unwrap();
            let new = model.terms(&k);
            let old = model.terms_reference(&k);
            let tau = Vector3::new(0.05, -0.04, 0.06);
            let qdd_new = new.forward_dynamics(&tau).unwrap();
            let qdd_old = old.forward_dynamics(&tau).unwrap();
            let errs = [
                rel_m(&new.mass_matrix, &old.mass_matrix),
                rel_v(&new.velocity_product, &old.velocity_product),
                rel_v(&new.gravity, &old.gravity),
                // Relative to the size of the terms M^{-1} tau, M^{-1} c, M^{-1} g
                // whose sum qdd is: where they cancel, qdd itself carries no more digits.
                (qdd_new - qdd_old).norm()
                    / (old.mass_matrix.try_inverse().unwrap().norm()
                        * (tau.norm() + old.velocity_product.norm() + old.gravity.norm())),
            ];
            for (w, e) in worst.iter_mut().zip(errs) {
                *w = w.max(e);
            }
            assert!(
                errs.iter().all(|e| *e <= TOL),
                "{name}: q = {q:?}, qd = {qd:?}: relative differences (M, c, g, qdd) = {errs:?}"
            );
        }
        // Not suspiciously equal either: the sums are regrouped, so the last bits differ.
        assert!(worst[0] > 0.0, "{name}: worst {worst:?}");
        eprintln!("{name}: worst relative differences (M, c, g, qdd) = {worst:?}");
    }
}

#[test]
fn motion_equals_the_kinematics_data_it_abridges() {
    let mech = Mechanism::default();
    for (q, qd) in states(&mech, 2000, 17) {
        let k = KinematicsData::compute(&mech, &q, &qd).unwrap();
        let m = Motion::compute(&mech, &q, &qd).unwrap();
        let full = Motion::from(&k);
        let errs = [
            rel_v(&m.p, &full.p),
            rel_m(&m.jacobian, &full.jacobian),
            rel_v(&m.jacobian_dot_qd, &full.jacobian_dot_qd),
            rel_v(&m.omega, &full.omega),
            // dJ_w/dt qd = (2/|p|) (n x dJ qd - (n . dp) omega) is a difference:
            // relative to the size of its two terms.
            (m.omega_jacobian_dot_qd - full.omega_jacobian_dot_qd).norm() * k.p_norm
                / (2.0 * (k.jacobian_dot_qd.norm() + k.n.dot(&k.p_dot).abs() * k.omega.norm())),
        ];
        assert!(
            errs.iter().all(|e| *e <= TOL),
            "q = {q:?}, qd = {qd:?}: relative differences (p, J, dJ qd, omega, dJ_w qd) = {errs:?}"
        );
        assert!(rel_v(&m.n, &full.n) <= TOL);
        assert_eq!((m.knees, m.knee_tangents), (full.knees, full.knee_tangents));
    }
}

/// The fused stage (`Motion`, regrouped terms, `L D L^T` solve) against the
/// chain it replaces (`KinematicsData`, body-by-body terms, nalgebra's Cholesky).
#[test]
fn fused_acceleration_equals_the_reference_chain() {
    for (name, mech) in mechanisms() {
        let model = FullModel::new(mech.clone());
        let mut rng = ChaCha8Rng::seed_from_u64(18);
        for (q, qd) in states(&mech, 2000, 19) {
            let tau = Vector3::from_fn(|_, _| rng.random_range(-0.5..0.5));
            let k = KinematicsData::compute(&mech, &q, &qd).unwrap();
            let old = model.terms_reference(&k);
            let qdd_old = old.forward_dynamics(&tau).unwrap();
            let qdd_new = model.acceleration(&q, &qd, &tau).unwrap();
            let scale = old.mass_matrix.try_inverse().unwrap().norm()
                * (tau.norm() + old.velocity_product.norm() + old.gravity.norm());
            let e = (qdd_new - qdd_old).norm() / scale;
            assert!(e <= TOL, "{name}: q = {q:?}, qd = {qd:?}: {e:e}");
            assert_eq!(model.forward_dynamics(&q, &qd, &tau).unwrap(), qdd_new);
        }
    }
}

/// What the kinematics refuses, the fused stage refuses with the same error.
#[test]
fn fused_acceleration_fails_as_the_reference_chain_does() {
    let mech = Mechanism::default();
    let model = FullModel::new(mech.clone());
    let tau = Vector3::zeros();
    let cases = [
        (Vector3::new(f64::NAN, 0.0, 0.0), Vector3::zeros()),
        (
            Vector3::new(0.3, 0.4, 0.5),
            Vector3::new(0.0, f64::INFINITY, 0.0),
        ),
        (
            Vector3::new(1.2, 1.2, 1.2),
            Vector3::new(1e200, 1e200, -1e200),
        ),
        (
            Vector3::new(std::f64::consts::FRAC_PI_2, 0.0, 0.0),
            Vector3::zeros(),
        ),
        (Vector3::new(-1.5, -1.5, -1.5), Vector3::zeros()),
    ];
    for (q, qd) in cases {
        let old = KinematicsData::compute(&mech, &q, &qd).map(|k| model.terms_reference(&k));
        let new = model.acceleration(&q, &qd, &tau);
        match (old, new) {
            (Err(a), Err(b)) => assert_eq!(a.to_string(), b.to_string(), "q = {q:?}"),
            (Ok(t), Ok(_)) => {
                t.forward_dynamics(&tau).unwrap();
            }
            (a, b) => panic!("q = {q:?}: reference {a:?}, fused {b:?}"),
        }
    }
}

/// Across the whole joint space (a grid of 29^3 configurations, each at a
/// moderate rate, a fast one and rates far beyond overflow), the fused stage accepts
/// exactly the states the reference chain accepts and refuses the others with
/// the same message: its checks are made on the same numbers by the same
/// formulas. (Rates within a factor of about 10 of overflowing `|dp|^2`,
/// near 1e153 rad/s, can be decided differently: `Motion` and
/// `KinematicsData` reach `dJ_w/dt qd` by different roundings.)
/// The grid reaches the refusals for overflow, for a parallel singularity and
/// for degenerate forward kinematics (not the serial singularities, thin sets
/// it misses), so the test can fail; where both accept, the accelerations
/// agree to the rounding of the conditioning and of the 2/|p| of the
/// platform's maps.
#[test]
fn fused_acceleration_decides_as_the_reference_chain_across_joint_space() {
    let mech = Mechanism::default();
    let model = FullModel::new(mech.clone());
    let tau = Vector3::new(0.01, -0.02, 0.03);
    let mut seen = std::collections::BTreeMap::<String, usize>::new();
    let mut worst = 0.0f64;
    let steps = 29;
    let angle = |k: usize| -3.1 + 6.2 * k as f64 / (steps - 1) as f64;
    let mut configurations = Vec::new();
    for i in 0..steps {
        for j in 0..steps {
            for k in 0..steps {
                configurations.push(Vector3::new(angle(i), angle(j), angle(k)));
            }
        }
    }
    for q in configurations {
        for qd in [
            Vector3::new(0.7, -1.1, 0.4),
            Vector3::new(40.0, -25.0, 60.0),
            Vector3::new(1e200, 1e200, -1e200),
        ] {
            let kin = KinematicsData::compute(&mech, &q, &qd);
            let old = kin.as_ref().map(|k| model.terms_reference(k));
            let new = model.acceleration(&q, &qd, &tau);
            let kind = match (&old, &new) {
                (Err(a), Err(b)) => {
                    assert_eq!(a.to_string(), b.to_string(), "q = {q:?}, qd = {qd:?}");
                    match a {
                        spw::Error::Singular { measure, .. } => measure.to_string(),
                        spw::Error::Numerical(m) if m.contains("overflow") => "overflow".into(),
                        e => format!("{e:?}").chars().take(12).collect(),
                    }
                }
                (Ok(t), Ok(qdd)) => {
                    let qdd_old = t.forward_dynamics(&tau).unwrap();
                    let scale = t.mass_matrix.try_inverse().unwrap().norm()
                        * (tau.norm() + t.velocity_product.norm() + t.gravity.norm());
                    let e = (qdd - qdd_old).norm() / scale;
                    // As at the random states where cond J <= 1e3 and |p|
                    // is near l; beyond, rounding grows with the
                    // conditioning and with the platform maps' 2/|p|
                    // (eps cond J l/|p|: up to 9e-16 of it seen on
                    // main's formulas and on these, up to 1.3e-10 in
                    // all near p = 0).
                    let cond = singularity_measures(&mech, &q).unwrap().cond_j;
                    let reach = mech.link_length() / kin.as_ref().unwrap().p_norm;
                    let tol = TOL.max(4e-15 * cond * reach);
                    worst = worst.max(e / tol);
                    assert!(
                        e <= tol,
                        "q = {q:?}, qd = {qd:?}: {e:e}, cond J {cond:e}, l/|p| {reach:e}"
                    );
                    "accepted".into()
                }
                (a, b) => panic!("q = {q:?}, qd = {qd:?}: reference {a:?}, fused {b:?}"),
            };
            *seen.entry(kind).or_default() += 1;
        }
    }
    eprintln!("outcomes over the grid: {seen:?}; worst error / tolerance {worst:.3}");
    for kind in [
        "accepted",
        "overflow",
        "det A / (|a1| |a2| |a3|)",
        "Degenerate(\"",
    ] {
        assert!(seen.contains_key(kind), "no {kind} on the grid: {seen:?}");
    }
}

/// Non-finite input: the same kind and name as the reference chain, `tau`
/// checked before the state.
#[test]
fn forward_dynamics_refuses_non_finite_input_by_name() {
    let mech = Mechanism::default();
    let model = FullModel::new(mech.clone());
    let q = inverse_kinematics(&mech, &Vector3::new(0.02, 0.03, 0.09), KNEE_OUT).unwrap();
    let qd = Vector3::new(0.7, -1.1, 0.4);
    let bad = |v: Vector3<f64>, k: usize, x: f64| {
        let mut v = v;
        v[k] = x;
        v
    };
    for k in 0..3 {
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let tau = Vector3::new(0.05, 0.04, 0.06);
            let name = |r: spw::Result<Vector3<f64>>| match r {
                Err(spw::Error::NonFinite(name)) => name,
                other => panic!("{other:?}"),
            };
            assert_eq!(
                name(model.forward_dynamics(&q, &qd, &bad(tau, k, x))),
                "tau"
            );
            assert_eq!(name(model.forward_dynamics(&bad(q, k, x), &qd, &tau)), "q");
            assert_eq!(name(model.forward_dynamics(&q, &bad(qd, k, x), &tau)), "qd");
            // Both bad: qd is checked first, as KinematicsData::compute does.
            assert_eq!(
                name(model.forward_dynamics(&bad(q, k, x), &bad(qd, k, x), &tau)),
                "qd"
            );
        }
    }
}

/// On a processor with AVX, `acceleration` runs a build of the stage with
/// AVX's instructions; the operations are the same, so the bits are too.
#[test]
fn the_avx_build_of_the_stage_gives_the_portable_bits() {
    for (name, mech) in mechanisms() {
        let model = FullModel::new(mech.clone());
        let mut rng = ChaCha8Rng::seed_from_u64(20);
        for (q, qd) in states(&mech, 2000, 21) {
            let tau = Vector3::from_fn(|_, _| rng.random_range(-0.5..0.5));
            let a = model.acceleration(&q, &qd, &tau).unwrap();
            let b = model.acceleration_portable(&q, &qd, &tau).unwrap();
            assert_eq!(a, b, "{name}: q = {q:?}, qd = {qd:?}");
        }
    }
}

/// `timeseries.csv` of the default run, byte for byte what the `write!`
/// formatting it replaced gives (Rust's `{}`, shortest round trip).
#[test]
fn timeseries_csv_is_byte_for_byte_the_display_formatting() {
    use std::fmt::Write as _;
    let result = spw::scenario::Scenario::default()
        .run(&mut |_| {})
        .unwrap()
        .result;
    let mut old = spw::report::run::timeseries_header();
    old.push('\n');
    for r in &result.rows {
        let _ = write!(old, "{}", r.t);
        for i in 0..3 {
            let _ = write!(
                old,
                ",{},{},{},{},{}",
                r.q_ref[i], r.q[i], r.qd_ref[i], r.qd[i], r.tau[i]
            );
            match &r.gains {
                Some(g) => {
                    let _ = write!(old, ",{},{}", g.kp[i], g.kd[i]);
                }
                None => old.push_str(",,"),
            }
        }
        let _ = write!(
            old,
            ",{},{},{},{},{},{},{}",
            r.p_ref.x, r.p_ref.y, r.p_ref.z, r.p.x, r.p.y, r.p.z, r.task_error
        );
        for i in 0..3 {
            let _ = write!(old, ",{},{}", r.q_measured[i], r.qd_measured[i]);
        }
        let _ = writeln!(old, ",{}", r.saturated as u8);
    }
    assert_eq!(result.rows.len(), 5001);
    let new = spw::report::run::timeseries_csv(&result);
    assert!(new == old, "the CSV bytes differ");
}

/// The scenarios of the overlapped-run tests: the default experiment, a run
/// that diverges and stops early, an adaptive controller (the estimate's
/// columns), a PID (no gain columns), noisy sensors (a seeded stream) and a
/// continuous hold (the reference at every integrator stage).
fn overlapped_cases() -> Vec<(&'static str, spw::scenario::Scenario)> {
    let parse = |text: &str| {
        spw::scenario::Scenario::from_toml_str(text, std::path::Path::new(".")).unwrap()
    };
    let adaptive = include_str!("../../scenarios/adaptive-payload.toml");
    vec![
        ("default", spw::scenario::Scenario::default()),
        (
            "diverging",
            parse(
                "[controller]\nkind = \"computed_torque\"\nkp = 1e9\nkd = 1e5\n[sim]\nduration = 1.0\n",
            ),
        ),
        (
            "adaptive",
            parse(&format!("{adaptive}\n[sim]\nduration = 0.7\n")),
        ),
        (
            "pid",
            parse("[controller]\nkind = \"pid\"\n[sim]\nduration = 0.4\n"),
        ),
        (
            "noisy",
            parse("[sim]\nduration = 0.5\n[sim.sensors]\nangle_noise = 1e-5\nseed = 3\n"),
        ),
        (
            "continuous",
            parse(
                "[controller]\nkind = \"computed_torque\"\n[sim]\nduration = 0.3\nhold = \"continuous\"\n",
            ),
        ),
    ]
}

/// `spw simulate`'s path (`report::run::run_to_folder`: the loop on one
/// thread, the reference computed ahead and `timeseries.csv` formatted and
/// written on another) against `Scenario::run` and `write_run_files`: the
/// same rows, outcome and metrics, and the same files byte for byte
/// (`summary.json` but its wall-clock `run_time_s`).
#[test]
fn the_overlapped_run_writes_the_files_of_the_plain_one() {
    use spw::report::run::{run_to_folder, write_run_files};
    let root = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("overlapped-run");
    let _ = std::fs::remove_dir_all(&root);
    std::fs::create_dir_all(&root).unwrap();
    let without_time = |dir: &std::path::Path| {
        let text = std::fs::read_to_string(dir.join("summary.json")).unwrap();
        text.lines()
            .filter(|l| !l.contains("run_time_s"))
            .collect::<Vec<_>>()
            .join("\n")
    };
    for (name, scenario) in overlapped_cases() {
        let plain = scenario.run(&mut |_| {}).unwrap();
        let plain_dir = root.join(format!("{name}-plain"));
        std::fs::create_dir_all(&plain_dir).unwrap();
        write_run_files(&plain_dir, &scenario, &plain, false).unwrap();
        let mut calls = Vec::new();
        let (dir, out) =
            run_to_folder(&scenario, &root.join(name), false, &mut |f| calls.push(f)).unwrap();
        let written = dir.commit().unwrap();
        assert_eq!(out.result.rows, plain.result.rows, "{name}");
        assert_eq!(out.result.outcome, plain.result.outcome, "{name}");
        assert_eq!(out.result.integrator_steps, plain.result.integrator_steps);
        assert_eq!(out.controller, plain.controller);
        let mut m = out.metrics.clone();
        m.run_time_s = plain.metrics.run_time_s;
        assert_eq!(m, plain.metrics, "{name}");
        for file in ["timeseries.csv", "scenario.toml"] {
            let (a, b) = (
                std::fs::read(written.join(file)).unwrap(),
                std::fs::read(plain_dir.join(file)).unwrap(),
            );
            assert!(a == b, "{name}: {file} differs");
        }
        assert_eq!(without_time(&written), without_time(&plain_dir), "{name}");
        // The progress of `Scenario::run`: rising, ending at 1.
        let mut plain_calls = Vec::new();
        scenario.run(&mut |f| plain_calls.push(f)).unwrap();
        assert_eq!(calls, plain_calls, "{name}");
        if name == "diverging" {
            assert!(matches!(
                out.result.outcome,
                spw::sim::Outcome::Stopped { .. }
            ));
        }
    }
}

/// The streamed `timeseries.csv` in the cases the run itself does not reach:
/// no row at all, chunks of any size, and an estimate that appears after the
/// first row (the header decided by the first row is wrong, and the file is
/// written again from the whole log).
#[test]
fn the_streamed_timeseries_is_the_whole_one_in_every_case() {
    use spw::report::run::{TimeseriesWriter, timeseries_csv};
    use spw::scenario::RowSink as _;
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("streamed-timeseries");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let adaptive = overlapped_cases().remove(2).1;
    let full = adaptive.run(&mut |_| {}).unwrap().result;
    let mut late = full.clone();
    late.rows.iter_mut().take(5).for_each(|r| r.estimate = None);
    let mut none = full.clone();
    none.rows.truncate(0);
    let mut without = full.clone();
    without.rows.iter_mut().for_each(|r| r.estimate = None);
    for (name, result) in [
        ("full", &full),
        ("late", &late),
        ("none", &none),
        ("without", &without),
    ] {
        for chunk in [1, 3, 128, 100_000] {
            let path = dir.join(format!("{name}-{chunk}.csv"));
            let mut w = TimeseriesWriter::create(&path).unwrap();
            for rows in result.rows.chunks(chunk) {
                w.rows(rows);
            }
            w.finish(result).unwrap();
            let bytes = std::fs::read(&path).unwrap();
            assert!(
                bytes == timeseries_csv(result).into_bytes(),
                "{name}, chunks of {chunk}"
            );
        }
    }
    assert!(
        timeseries_csv(&late)
            .lines()
            .next()
            .unwrap()
            .contains("theta_")
    );
}

/// `timeseries.csv` as the `write!` formatting gives it (Rust's `{}`), the
/// estimate's columns included: what `timeseries_csv` is held to.
fn timeseries_csv_by_display(result: &spw::sim::SimResult) -> String {
    use std::fmt::Write as _;
    let estimates = result.rows.iter().any(|r| r.estimate.is_some());
    let mut text = spw::report::run::timeseries_header();
    if estimates {
        spw::report::run::estimate_columns().for_each(|c| text.push_str(&format!(",{c}")));
    }
    text.push('\n');
    for r in &result.rows {
        let _ = write!(text, "{}", r.t);
        for i in 0..3 {
            let _ = write!(
                text,
                ",{},{},{},{},{}",
                r.q_ref[i], r.q[i], r.qd_ref[i], r.qd[i], r.tau[i]
            );
            match &r.gains {
                Some(g) => {
                    let _ = write!(text, ",{},{}", g.kp[i], g.kd[i]);
                }
                None => text.push_str(",,"),
            }
        }
        let _ = write!(
            text,
            ",{},{},{},{},{},{},{}",
            r.p_ref.x, r.p_ref.y, r.p_ref.z, r.p.x, r.p.y, r.p.z, r.task_error
        );
        for i in 0..3 {
            let _ = write!(text, ",{},{}", r.q_measured[i], r.qd_measured[i]);
        }
        let _ = write!(text, ",{}", r.saturated as u8);
        match (&r.estimate, estimates) {
            (Some(theta), _) => theta.iter().for_each(|v| {
                let _ = write!(text, ",{v}");
            }),
            (None, true) => {
                (0..spw::dynamics::regressor::N_PARAMETERS).for_each(|_| text.push(','))
            }
            (None, false) => {}
        }
        text.push('\n');
    }
    text
}

/// `timeseries.csv` where the measurements are not the state (the text of a
/// measurement equal to the state is copied from the state's columns, else
/// formatted), without gains and with an estimate: byte for byte `{}`.
#[test]
fn timeseries_csv_of_measured_states_is_the_display_formatting() {
    let parse = |text: &str| {
        spw::scenario::Scenario::from_toml_str(text, std::path::Path::new(".")).unwrap()
    };
    let adaptive = include_str!("../../scenarios/adaptive-payload.toml");
    for (name, scenario) in [
        // Noisy angles, true rates: half the measured columns copied.
        (
            "angle noise",
            parse("[sim]\nduration = 0.5\n[sim.sensors]\nangle_noise = 1e-5\nseed = 7\n"),
        ),
        // Quantized angles, differenced rates: none copied.
        (
            "encoder",
            parse(
                "[sim]\nduration = 0.5\n[sim.sensors]\nencoder_counts = 4096\nvelocity = \"difference\"\n",
            ),
        ),
        (
            "pid",
            parse("[controller]\nkind = \"pid\"\n[sim]\nduration = 0.4\n"),
        ),
        (
            "adaptive",
            parse(&format!("{adaptive}\n[sim]\nduration = 0.3\n")),
        ),
    ] {
        let result = scenario.run(&mut |_| {}).unwrap().result;
        assert!(result.rows.len() > 300, "{name}");
        let copied = result
            .rows
            .iter()
            .filter(|r| r.q_measured[0].to_bits() == r.q[0].to_bits())
            .count();
        let expected_copied = match name {
            "angle noise" | "encoder" => 0..=5,
            _ => result.rows.len()..=result.rows.len(),
        };
        assert!(expected_copied.contains(&copied), "{name}: {copied}");
        let csv = spw::report::run::timeseries_csv(&result);
        assert!(
            csv == timeseries_csv_by_display(&result),
            "{name}: the CSV bytes differ"
        );
    }
}

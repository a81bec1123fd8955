//! Adaptive computed torque (`src/control/adaptive.rs`): along a run of the
//! continuous-time law on a plant that is exactly `Y theta` for a constant
//! true `theta`, Slotine and Li's Lyapunov function never increases and its
//! decrease equals the integral of `s^T K_s s`; the tracking error and the
//! payload's mass converge under the closed loop of the simulator; the
//! settings are checked with messages that name the key.

use nalgebra::Vector3;
use spw::control::{AdaptiveComputedTorque, AdaptiveGains, Controller};
use spw::dynamics::regressor::{LumpedParameters, ParameterVector, slotine_li_regressor};
use spw::dynamics::{Dynamics, FullModel};
use spw::kinematics::{KNEE_OUT, KinematicsData};
use spw::sim::{Disturbance, Friction, Plant, SimSettings, simulate};
use spw::trajectory::{Circle, JointTrajectory, PaperTrajectory, TaskSpace};
use spw::{Mechanism, MechanismConfig};

/// The estimate's mechanism: the defaults with the driven links lumped as the
/// paper lumps them, so that the full model of the same machine is exactly
/// the lumped model written as `Y theta`.
fn lumped_like() -> MechanismConfig {
    let d = Mechanism::default();
    MechanismConfig {
        driven_link_inertia: Some(d.params().driven_mass * d.link_length().powi(2) / 4.0),
        ..Default::default()
    }
}

/// The true machine: the same with a payload of 30 g off centre.
fn with_payload(offset: [f64; 3]) -> Mechanism {
    MechanismConfig {
        payload_mass: Some(0.03),
        payload_offset: Some(offset),
        payload_inertia: Some([
            [2e-6, 1e-7, -2e-7],
            [1e-7, 3e-6, 3e-7],
            [-2e-7, 3e-7, 1.5e-6],
        ]),
        ..lumped_like()
    }
    .build()
    .unwrap()
}

fn true_theta(mech: &Mechanism) -> ParameterVector {
    LumpedParameters::of_mechanism(mech)
        .with_payload(mech.payload().unwrap())
        .to_vector()
}

#[test]
fn the_lyapunov_function_never_increases_and_falls_by_the_dissipated_power() {
    let estimate = lumped_like().build().unwrap();
    let truth = with_payload([0.004, -0.003, 0.012]);
    let plant = FullModel::new(truth.clone());
    let theta_true = true_theta(&truth);
    let mut gains = AdaptiveGains::defaults_for(&LumpedParameters::of_mechanism(&estimate));
    // Every parameter adapts (the Lyapunov function holds all their errors).
    for j in 0..gains.gamma.len() {
        if gains.gamma[j] == 0.0 {
            gains.gamma[j] = 2e-5;
        }
    }
    let law = AdaptiveComputedTorque::new(estimate.clone(), gains).unwrap();
    let reference = TaskSpace::new(estimate.clone(), PaperTrajectory::default(), KNEE_OUT);
    let gamma = gains.gamma;

    // Joint state, estimate: x = (q, qd, theta^), from an initial offset.
    let start = reference.joint_point(0.0).unwrap();
    let mut q = start.q + Vector3::new(0.02, -0.015, 0.01);
    let mut qd = start.qd;
    let mut theta = *law.nominal();
    type Rate = (Vector3<f64>, Vector3<f64>, ParameterVector, f64);
    // d/dt of the state, and s^T K_s s (the dissipation).
    let rate = |t: f64, q: &Vector3<f64>, qd: &Vector3<f64>, th: &ParameterVector| -> Rate {
        let r = reference.joint_point(t).unwrap();
        let k = KinematicsData::compute(&estimate, q, qd).unwrap();
        let out = law.law(&k, &r, th).unwrap();
        let qr_d = r.qd + law.lambda().component_mul(&(r.q - q));
        let qr_dd = r.qdd + law.lambda().component_mul(&(r.qd - qd));
        let y = slotine_li_regressor(&estimate, &k, &qr_d, &qr_dd).unwrap();
        let damping = out.s.dot(&(out.tau - y * th));
        let qdd = plant.forward_dynamics(q, qd, &out.tau).unwrap();
        (*qd, qdd, out.theta_rate, damping)
    };
    let lyapunov = |t: f64, q: &Vector3<f64>, qd: &Vector3<f64>, th: &ParameterVector| {
        let r = reference.joint_point(t).unwrap();
        let s = (r.qd - qd) + law.lambda().component_mul(&(r.q - q));
        let m = plant.mass_matrix(q).unwrap();
        let err = theta_true - th;
        0.5 * s.dot(&(m * s)) + 0.5 * err.component_div(&gamma).dot(&err)
    };

    let h = 1e-4;
    let v0 = lyapunov(0.0, &q, &qd, &theta);
    let mut v = v0;
    let mut dissipated = 0.0;
    for step in 0..20_000 {
        let t = step as f64 * h;
        let k1 = rate(t, &q, &qd, &theta);
        let k2 = rate(
            t + h / 2.0,
            &(q + h / 2.0 * k1.0),
            &(qd + h / 2.0 * k1.1),
            &(theta + h / 2.0 * k1.2),
        );
        let k3 = rate(
            t + h / 2.0,
            &(q + h / 2.0 * k2.0),
            &(qd + h / 2.0 * k2.1),
            &(theta + h / 2.0 * k2.2),
        );
        let k4 = rate(
            t + h,
            &(q + h * k3.0),
            &(qd + h * k3.1),
            &(theta + h * k3.2),
        );
        q += h / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0);
        qd += h / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1);
        theta += h / 6.0 * (k1.2 + 2.0 * k2.2 + 2.0 * k3.2 + k4.2);
        dissipated += h / 6.0 * (k1.3 + 2.0 * k2.3 + 2.0 * k3.3 + k4.3);
        let next = lyapunov(t + h, &q, &qd, &theta);
        assert!(
            next <= v * (1.0 + 1e-12),
            "V rose from {v:e} to {next:e} at t = {}",
            t + h
        );
        v = next;
    }
    assert!(v < 0.5 * v0, "V fell only from {v0:e} to {v:e}");
    // V(T) - V(0) = -int s^T K_s s dt, to the integration's accuracy.
    let balance = (v0 - v - dissipated).abs();
    assert!(
        balance <= 1e-6 * v0,
        "V0 - V = {:e}, dissipated {dissipated:e}",
        v0 - v
    );
}

#[test]
fn under_a_persistently_exciting_circle_the_error_vanishes_and_the_payload_mass_is_learnt() {
    let estimate = lumped_like().build().unwrap();
    let truth = with_payload([0.0, 0.0, 0.012]);
    let theta_true = true_theta(&truth);
    let plant = Plant::new(
        FullModel::new(truth.clone()),
        Friction::default(),
        Disturbance::default(),
    )
    .unwrap();
    let circle = Circle::new(
        Vector3::new(0.005, -0.004, 0.1),
        0.02,
        Vector3::new(1.0, 2.0, 3.0),
        2.5,
        0.7,
        12.0,
        0.6,
    )
    .unwrap();
    let reference = TaskSpace::new(estimate.clone(), circle, KNEE_OUT);
    let mut gains = AdaptiveGains::defaults_for(&LumpedParameters::of_mechanism(&estimate));
    // The legs are as nominal here; the platform body's parameters adapt.
    gains.gamma *= 10.0;
    // Slotine and Li's law exactly (no filter in the update): its bound at
    // 1 ms is omega^2 < K / dt = 2e4 1/s^2, these gains reach about 1e4.
    gains.filter = 0.0;
    gains.gamma[0] = 0.0;
    gains.gamma[1] = 0.0;
    let mut adaptive = AdaptiveComputedTorque::new(estimate.clone(), gains).unwrap();
    let result = simulate(
        &plant,
        &mut adaptive,
        &reference,
        &SimSettings::default(),
        &mut |_| {},
    )
    .unwrap();
    assert_eq!(result.outcome, spw::sim::Outcome::Completed);
    let late = result.rows.iter().filter(|r| r.t > 10.0);
    let worst = late.map(|r| r.task_error).fold(0.0, f64::max);
    assert!(
        worst < 2e-5,
        "task error over the last 2 s up to {worst:e} m"
    );
    let m = adaptive.theta()[2];
    assert!(
        (m - theta_true[2]).abs() < 1e-3 * theta_true[2],
        "mass {m} vs {}",
        theta_true[2]
    );

    // The same run under computed-torque PD with the nominal estimate keeps a
    // steady error from the payload it does not know about.
    let mut pd = spw::control::ComputedTorque::with_default_gains(std::sync::Arc::new(
        spw::dynamics::LumpedModel::with_variant(
            estimate.clone(),
            spw::dynamics::LumpedVariant::Consistent,
        )
        .unwrap(),
    ));
    let result_pd = simulate(
        &plant,
        &mut pd,
        &reference,
        &SimSettings::default(),
        &mut |_| {},
    )
    .unwrap();
    let worst_pd = result_pd
        .rows
        .iter()
        .filter(|r| r.t > 10.0)
        .map(|r| r.task_error)
        .fold(0.0, f64::max);
    assert!(
        worst_pd > 50.0 * worst,
        "PD {worst_pd:e} vs adaptive {worst:e}"
    );
}

#[test]
fn adaptive_gains_with_complex_roots_are_refused_by_name() {
    let estimate = lumped_like().build().unwrap();
    let mut gains = AdaptiveGains::defaults_for(&LumpedParameters::of_mechanism(&estimate));
    gains.kd = Vector3::new(40.0, 36.0, 40.0);
    let e = AdaptiveComputedTorque::new(estimate.clone(), gains)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`kd`") && e.contains("joint 2") && e.contains("K_D >= 40"),
        "{e}"
    );
    gains.kd = Vector3::repeat(40.0);
    gains.gamma[2] = -1.0;
    let e = AdaptiveComputedTorque::new(estimate.clone(), gains)
        .unwrap_err()
        .to_string();
    assert!(e.contains("gamma.platform_mass"), "{e}");
    gains.gamma[2] = 1.0;
    gains.theta_max[2] = 0.01;
    let e = AdaptiveComputedTorque::new(estimate, gains)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("theta_max.platform_mass") && e.contains("hold the nominal"),
        "{e}"
    );
}

#[test]
fn lambda_and_k_reproduce_the_pd_error_equation() {
    let estimate = lumped_like().build().unwrap();
    let mut gains = AdaptiveGains::defaults_for(&LumpedParameters::of_mechanism(&estimate));
    gains.kp = Vector3::new(400.0, 300.0, 100.0);
    gains.kd = Vector3::new(40.0, 50.0, 100.0);
    let (lambda, k) = gains.factor().unwrap();
    for i in 0..3 {
        assert!((lambda[i] + k[i] - gains.kd[i]).abs() < 1e-12 * gains.kd[i]);
        assert!((lambda[i] * k[i] - gains.kp[i]).abs() < 1e-12 * gains.kp[i]);
        assert!(lambda[i] <= k[i]);
    }
    let mut c = AdaptiveComputedTorque::new(estimate, gains).unwrap();
    c.reset();
    assert_eq!(c.theta(), c.nominal());
    assert_eq!(c.name(), "adaptive CT");
}

/// The paper's machine carrying 25 g off centre, followed along a tilted
/// circle for `duration` s under adaptive computed torque (legs known, the
/// platform body adapting), with `sensors` and `regressor` as given.
fn payload_scenario(duration: f64, sensors: &str, regressor: &str) -> spw::scenario::Scenario {
    let text = format!(
        r#"
name = "adaptive-payload"
[plant]
payload_mass = 0.025
payload_offset = [0.004, -0.003, 0.01]
[trajectory]
kind = "circle"
centre = [0.005, -0.004, 0.1]
radius = 0.02
normal = [1.0, 2.0, 3.0]
rate = 2.5
phase = 0.7
duration = {duration}
ramp = 0.6
[controller]
kind = "adaptive_computed_torque"
regressor = "{regressor}"
gamma = {{ joint_inertia = 0, master_moment = 0 }}
[sim.integrator]
kind = "rk4"
step = 0.001
[sim.sensors]
{sensors}
"#
    );
    spw::scenario::Scenario::from_toml_str(&text, std::path::Path::new(".")).unwrap()
}

const REAL_SENSORS: &str =
    "encoder_counts = 4096\nangle_noise = 1e-4\nvelocity = \"difference\"\nseed = 3";

#[test]
fn with_quantized_noisy_angles_and_differenced_rates_theta_stays_bounded_and_near_the_truth_for_60_s()
 {
    let scenario = payload_scenario(60.0, REAL_SENSORS, "desired");
    let truth = spw::report::run::plant_parameters(&scenario).unwrap();
    let nominal =
        LumpedParameters::of_mechanism(&scenario.estimate_mechanism().unwrap()).to_vector();
    let gains = match &scenario.controller {
        spw::control::ControllerConfig::AdaptiveComputedTorque(c) => {
            c.gains(&scenario.estimate_mechanism().unwrap())
        }
        _ => unreachable!(),
    };
    let out = scenario.run(&mut |_| {}).unwrap();
    assert_eq!(out.result.outcome, spw::sim::Outcome::Completed);
    assert_eq!(out.result.rows.len(), 60_001);
    assert_eq!(out.result.saturated_steps, 0);
    let mut worst_mass: f64 = 0.0;
    for r in &out.result.rows {
        let th = r
            .estimate
            .expect("an adaptive controller logs its estimate");
        for j in 0..th.len() {
            assert!(th[j].is_finite(), "t = {}: theta[{j}] = {}", r.t, th[j]);
            // Bounded away from the box: the projection never acts.
            let span = gains.theta_max[j] - gains.theta_min[j];
            if gains.gamma[j] > 0.0 {
                assert!(
                    th[j] > gains.theta_min[j] + 1e-3 * span
                        && th[j] < gains.theta_max[j] - 1e-3 * span,
                    "t = {}: theta[{j}] = {} at its bound [{}, {}]",
                    r.t,
                    th[j],
                    gains.theta_min[j],
                    gains.theta_max[j]
                );
            } else {
                assert_eq!(th[j], nominal[j]);
            }
        }
        if r.t >= 5.0 {
            worst_mass = worst_mass.max((th[2] - truth[2]).abs() / truth[2]);
        }
    }
    // The mass is learnt to 1 % from 5 s on and held for the rest of the
    // minute, through quantization noise of about 1 rad/s in the rates.
    assert!(
        worst_mass < 0.01,
        "mass off by up to {:.3} %",
        worst_mass * 100.0
    );
    let late: Vec<f64> = out
        .result
        .rows
        .iter()
        .filter(|r| r.t >= 50.0)
        .map(|r| r.task_error)
        .collect();
    let rms = (late.iter().map(|e| e * e).sum::<f64>() / late.len() as f64).sqrt();
    assert!(rms < 5e-5, "RMS task error over the last 10 s {rms:e} m");
}

#[test]
fn with_differenced_rates_unfiltered_slotine_li_is_biased_and_the_filtered_update_and_desired_regressor_are_not()
 {
    // Slotine-Li's Y(q, qd, qr_d, qr_dd)^T s multiplies the rate noise in
    // qr_dd = qdd_d + Lambda de by the same noise in s: a bias that drives
    // the mass estimate away. The default update sees Y and s through a
    // 10 ms low-pass, which leaves a differenced rate's noise a fraction
    // (dt / tau)^2 ~ 1 % of its power; the desired regressor carries none.
    let mass_error = |regressor: &str, filter: Option<f64>| {
        let mut scenario = payload_scenario(10.0, REAL_SENSORS, regressor);
        if let (spw::control::ControllerConfig::AdaptiveComputedTorque(c), Some(f)) =
            (&mut scenario.controller, filter)
        {
            c.filter = f;
        }
        let truth = spw::report::run::plant_parameters(&scenario).unwrap();
        let out = scenario.run(&mut |_| {}).unwrap();
        let last = out.result.rows.last().unwrap().estimate.unwrap();
        (last[2] - truth[2]).abs() / truth[2]
    };
    let unfiltered = mass_error("measured", Some(0.0));
    let filtered = mass_error("measured", None);
    let desired = mass_error("desired", Some(0.0));
    let msg = format!("unfiltered {unfiltered}, filtered {filtered}, desired {desired}");
    assert!(filtered < 0.005 && desired < 0.01, "{msg}");
    assert!(unfiltered > 10.0 * filtered, "{msg}");
}

#[test]
fn timeseries_has_theta_columns_for_the_adaptive_controller_only_and_its_figure_marks_the_plant() {
    use spw::report::run::timeseries_csv;
    let scenario = payload_scenario(2.0, "", "measured");
    let out = scenario.run(&mut |_| {}).unwrap();
    let csv = timeseries_csv(&out.result);
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let base = spw::report::run::timeseries_header().split(',').count();
    assert_eq!(header.len(), base + 12);
    assert_eq!(header[base], "theta_joint_inertia");
    assert_eq!(header[base + 2], "theta_platform_mass");
    assert_eq!(header[base + 11], "theta_inertia_yz");
    // Row k holds the estimate the torque of step k used, at full precision.
    let row: Vec<&str> = csv.lines().nth(1001).unwrap().split(',').collect();
    let logged = out.result.rows[1000].estimate.unwrap();
    assert_eq!(row.len(), header.len());
    for j in 0..12 {
        assert_eq!(row[base + j].parse::<f64>().unwrap(), logged[j]);
    }
    // The first row is the nominal estimate.
    let nominal =
        LumpedParameters::of_mechanism(&scenario.estimate_mechanism().unwrap()).to_vector();
    assert_eq!(out.result.rows[0].estimate.unwrap(), nominal);
    // Read back as a run's log.
    let back = spw::report::html::parse_timeseries(&csv).unwrap();
    assert_eq!(back[1000].estimate, Some(logged));

    // Another controller on the same scenario: no such columns.
    let mut pd = scenario.clone();
    pd.controller = spw::control::ControllerConfig::ComputedTorque(Default::default());
    let csv_pd = timeseries_csv(&pd.run(&mut |_| {}).unwrap().result);
    assert_eq!(csv_pd.lines().next().unwrap().split(',').count(), base);
    assert!(!csv_pd.contains("theta_"));

    // The estimate figure, with the plant's mass: 50 + 1.5 x 15 + 25 g.
    let dir = std::env::temp_dir().join(format!("spw-adaptive-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let truth = spw::report::run::plant_parameters(&scenario).unwrap();
    assert!((truth[2] - 0.0975).abs() < 1e-15);
    let stem = spw::report::figures::write_estimate_figure(
        &dir,
        &out.result.rows,
        "adaptive CT",
        Some(&truth),
        None,
    )
    .unwrap();
    assert_eq!(stem, Some("estimate"));
    let svg = std::fs::read_to_string(dir.join("estimate.svg")).unwrap();
    for label in [
        "Parameter estimate, adaptive CT",
        "platform body mass",
        "plant: 97.50 g",
        "mass [g]",
        "time t [s]",
    ] {
        assert!(svg.contains(label), "no `{label}` in the SVG");
    }
    assert!(std::fs::metadata(dir.join("estimate.png")).unwrap().len() > 10_000);
    assert!(
        spw::report::figures::write_estimate_figure(
            &dir,
            &pd.run(&mut |_| {}).unwrap().result.rows,
            "PD",
            None,
            None
        )
        .unwrap()
        .is_none()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_regressor_key_takes_measured_or_desired() {
    use spw::control::{ControllerConfig, RegressorState};
    let parse = |text: &str| -> Result<ControllerConfig, String> {
        #[derive(serde::Deserialize)]
        struct File {
            controller: ControllerConfig,
        }
        toml::from_str::<File>(text)
            .map(|f| f.controller)
            .map_err(|e| e.to_string())
    };
    let c = parse("[controller]\nkind = \"adaptive_computed_torque\"\nregressor = \"desired\"\n")
        .unwrap();
    let ControllerConfig::AdaptiveComputedTorque(a) = &c else {
        panic!("{c:?}")
    };
    assert_eq!(a.regressor, RegressorState::Desired);
    assert_eq!(
        a.gains(&Mechanism::default()).regressor,
        RegressorState::Desired
    );
    let d = parse("[controller]\nkind = \"adaptive_computed_torque\"\n").unwrap();
    let ControllerConfig::AdaptiveComputedTorque(a) = &d else {
        panic!("{d:?}")
    };
    assert_eq!(a.regressor, RegressorState::Measured);
    let e = parse("[controller]\nkind = \"adaptive_computed_torque\"\nregressor = \"actual\"\n")
        .unwrap_err();
    assert!(
        e.contains("actual") && e.contains("measured") && e.contains("desired"),
        "{e}"
    );
}

/// The estimate's mechanism and the adaptation gains of `scenario`'s
/// `[controller]` table.
fn gains_of(scenario: &spw::scenario::Scenario) -> (spw::mechanism::Mechanism, AdaptiveGains) {
    let mech = scenario.estimate_mechanism().unwrap();
    match &scenario.controller {
        spw::control::ControllerConfig::AdaptiveComputedTorque(c) => {
            let g = c.gains(&mech);
            (mech, g)
        }
        _ => unreachable!(),
    }
}

/// The reference of `setup` every 10 ms.
fn samples(setup: &spw::scenario::Setup) -> Vec<(f64, spw::trajectory::JointPoint)> {
    let n = (setup.trajectory.duration() / 0.01) as usize;
    (0..=n)
        .map(|i| {
            let t = i as f64 * 0.01;
            (t, setup.trajectory.joint_point(t).unwrap())
        })
        .collect()
}

#[test]
fn the_sampled_update_bound_is_real_below_it_the_payload_is_learnt_above_it_the_estimate_chatters()
{
    // On the payload circle with ideal sensors, the default gains' fastest
    // mode is omega^2 ~ 1e3 1/s^2; with the 10 ms filter the bound at 1 ms
    // is ~2.2e3. Scale the gains to 0.8 and 1.25 times the bound.
    let scenario = payload_scenario(12.0, "", "measured");
    let truth = spw::report::run::plant_parameters(&scenario).unwrap();
    let setup = scenario.setup().unwrap();
    let (mech, gains) = gains_of(&scenario);
    let pts = samples(&setup);
    let law = AdaptiveComputedTorque::new(mech.clone(), gains).unwrap();
    let b = law.adaptation_bound(pts.iter().copied(), 1e-3).unwrap();
    assert!(
        b.omega2 > 500.0 && b.omega2 < 0.5 * b.limit,
        "default gains: omega^2 {} vs bound {}",
        b.omega2,
        b.limit
    );
    // The filter's bound: K / tau + K^2 = 2000 + 400 for tau >> dt; the
    // sampled one is a little lower.
    assert!(b.limit > 1800.0 && b.limit < 2400.0, "bound {}", b.limit);
    let run = |factor: f64| {
        let mut g = gains;
        g.gamma *= factor * b.limit / b.omega2;
        let mut c = AdaptiveComputedTorque::new(mech.clone(), g).unwrap();
        let check = c.check_adaptation_bound(pts.iter().copied(), 1e-3);
        assert_eq!(check.is_ok(), factor < 1.0, "factor {factor}: {check:?}");
        let result = simulate(
            &setup.plant,
            &mut c,
            setup.trajectory.as_ref(),
            &setup.settings,
            &mut |_| {},
        )
        .unwrap();
        let late: Vec<_> = result.rows.iter().filter(|r| r.t > 8.0).collect();
        let worst = late.iter().map(|r| r.task_error).fold(0.0, f64::max);
        let mass: Vec<f64> = late.iter().map(|r| r.estimate.unwrap()[2]).collect();
        let swing = mass.iter().cloned().fold(f64::MIN, f64::max)
            - mass.iter().cloned().fold(f64::MAX, f64::min);
        println!(
            "factor {factor}: outcome {:?}, worst late task error {worst:e} m, mass swing {swing:e} kg (truth {})",
            result.outcome, truth[2]
        );
        (result.outcome, worst, swing)
    };
    let (o_lo, worst_lo, swing_lo) = run(0.8);
    let (o_hi, worst_hi, swing_hi) = run(2.0);
    // Below the bound the payload's mass is learnt and held (to 0.2 % from
    // 8 s on) and the circle tracked to 60 um; at twice it the estimate
    // swings by more than the whole true mass (the box stops it from
    // diverging) and the error is a hundred times larger. The bound comes
    // from the worst sample of the reference (omega^2 is lower elsewhere),
    // so the real edge lies above it: between 1.25 and 2 times here.
    assert_eq!(o_lo, spw::sim::Outcome::Completed);
    assert!(
        worst_lo < 6e-5 && swing_lo < 2e-3 * truth[2],
        "{worst_lo:e} m, {swing_lo:e} kg"
    );
    assert!(
        o_hi != spw::sim::Outcome::Completed
            || (swing_hi > truth[2] && worst_hi > 100.0 * worst_lo),
        "above the bound: {o_hi:?}, {worst_hi:e} m, {swing_hi:e} kg"
    );

    // A scenario refuses such gains before the run, naming the key.
    let mut big = payload_scenario(12.0, "", "measured");
    if let spw::control::ControllerConfig::AdaptiveComputedTorque(c) = &mut big.controller {
        c.gamma.platform_mass = Some(5.0);
    }
    let e = big
        .setup()
        .err()
        .expect("gains beyond the bound are refused")
        .to_string();
    assert!(
        e.contains("controller.gamma.platform_mass") && e.contains("stability bound"),
        "{e}"
    );
}

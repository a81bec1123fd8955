//! Scenario files: defaults, validation by name, round trips, reproducibility
//! and the accuracy of the integrators on the default experiment.

use std::path::Path;

use spw::report::run::timeseries_csv;
use spw::scenario::Scenario;
use spw::sim::{Failure, Outcome};

fn parse(text: &str) -> spw::Result<Scenario> {
    Scenario::from_toml_str(text, Path::new("."))
}

fn err(text: &str) -> String {
    parse(text).unwrap_err().to_string()
}

#[test]
fn a_file_with_only_one_mechanism_key_is_a_scenario() {
    let s = parse("[mechanism]\nplatform_mass = 0.15\n").unwrap();
    assert_eq!(s.plant_mechanism().unwrap().params().platform_mass, 0.15);
    assert_eq!(s.estimate_mechanism().unwrap().params().platform_mass, 0.15);
    let d = Scenario::default();
    assert_eq!(s.controller, d.controller);
    assert_eq!(s.sim, d.sim);
    assert_eq!(s.name, "paper");
}

#[test]
fn plant_and_estimate_overrides_stay_in_their_place() {
    let s = parse(
        "[plant]\nplatform_mass = 0.06\npayload_mass = 0.01\n[estimate]\nmaster_mass = 0.025\nmodel = \"full\"\n",
    )
    .unwrap();
    let plant = s.plant_mechanism().unwrap();
    let est = s.estimate_mechanism().unwrap();
    assert_eq!(plant.params().platform_mass, 0.06);
    assert_eq!(plant.payload().unwrap().mass, 0.01);
    assert_eq!(plant.params().master_mass, 0.02);
    assert_eq!(est.params().platform_mass, 0.05);
    assert_eq!(est.params().master_mass, 0.025);
    assert!(est.payload().is_none());
}

#[test]
fn bad_scenarios_are_rejected_by_name() {
    let cases = [
        ("[sim]\ncontrl_rate = 100.0\n", "contrl_rate"),
        ("[simulation]\n", "simulation"),
        ("[mechanism]\nmass = 1.0\n", "mass"),
        ("[plant]\nplatfrom_mass = 0.1\n", "platfrom_mass"),
        (
            "[plant.friction]\nviscous = [0.1, -0.1, 0.0]\n",
            "plant.friction.viscous",
        ),
        ("[sim]\ncontrol_rate = -5.0\n", "sim.control_rate"),
        ("[sim.integrator]\nstep = 0.0\n", "sim.integrator.step"),
        (
            "[sim]\ntorque_limit = [1.0, 0.0, 1.0]\n",
            "sim.torque_limit",
        ),
        ("[sim.sensors]\nangle_noise = -1e-3\n", "angle_noise"),
        ("[estimate]\nmodel = \"exact\"\n", "estimate.model"),
        ("[estimate]\npayload_mass = 0.1\n", "payload"),
        ("[mechanism]\nplatform_radius = 0.03\n", "R = r"),
        ("[controller]\nkind = \"lqr\"\n", "lqr"),
        (
            "[trajectory]\nkind = \"circle\"\ncentre = [0.0, 0.0, 0.09]\nradius = -0.01\nperiod = 2.0\nturns = 1.0\n",
            "trajectory.radius",
        ),
        (
            "[controller]\nkind = \"computed_torque\"\nkp = [400.0, -1.0, 400.0]\n",
            "controller.kp",
        ),
        ("name = \"../up\"\n", "name"),
        ("[sim]\nhold = \"first_order\"\n", "first_order"),
    ];
    for (text, needle) in cases {
        let e = err(text);
        assert!(e.contains(needle), "{text:?}: {e}");
    }
    assert!(err("[sim\n").contains("TOML"));
}

#[test]
fn the_resolved_scenario_reads_back_to_itself() {
    let s = parse("name = \"rt\"\n[plant]\npayload_mass = 0.01\npayload_offset = [0.0, 0.001, 0.01]\n[sim]\nduration = 0.3\n")
        .unwrap();
    let text = s.to_toml_string().unwrap();
    let back = parse(&text).unwrap();
    assert_eq!(back.to_toml_string().unwrap(), text);
    let (a, b) = (s.run(&mut |_| {}).unwrap(), back.run(&mut |_| {}).unwrap());
    assert_eq!(timeseries_csv(&a.result), timeseries_csv(&b.result));
}

#[test]
fn the_same_seed_gives_byte_identical_runs() {
    let noisy = |seed: u64| {
        parse(&format!(
            "[sim]\nduration = 0.3\n[sim.sensors]\nencoder_counts = 4096\nangle_noise = 1e-4\nvelocity = \"difference\"\nseed = {seed}\n"
        ))
        .unwrap()
        .run(&mut |_| {})
        .unwrap()
    };
    let a = timeseries_csv(&noisy(7).result);
    assert_eq!(a, timeseries_csv(&noisy(7).result));
    assert_ne!(a, timeseries_csv(&noisy(8).result));
}

fn max_joint_difference(a: &spw::scenario::RunOutput, b: &spw::scenario::RunOutput) -> f64 {
    assert_eq!(a.result.rows.len(), b.result.rows.len());
    a.result
        .rows
        .iter()
        .zip(&b.result.rows)
        .map(|(x, y)| (x.q - y.q).amax())
        .fold(0.0, f64::max)
}

#[test]
fn rk4_at_two_steps_agrees_on_the_default_experiment() {
    let run = |step: f64| {
        parse(&format!(
            "[sim.integrator]\nkind = \"rk4\"\nstep = {step}\n"
        ))
        .unwrap()
        .run(&mut |_| {})
        .unwrap()
    };
    let d = max_joint_difference(&run(1e-4), &run(0.5e-4));
    assert!(d < 1e-9, "RK4 1e-4 s vs 0.5e-4 s: {d:e} rad");
}

/// The default integrator (RK4, one 1 ms step per control period) against
/// the work-precision study's reference (Dormand-Prince 5(4) at 1e-14 with
/// steps of at most 0.1 ms) over the whole paper experiment: issue 16 asks
/// for 1e-9 rad at the end; it is 1.6e-12 at the end and 8.3e-12 at worst.
#[test]
fn the_default_integrator_is_within_1e_10_rad_of_a_far_tighter_reference() {
    let default = Scenario::default();
    assert_eq!(
        default.sim.integrator,
        spw::sim::IntegratorConfig::Rk4 { step: 1e-3 }
    );
    let mut tight = default.clone();
    tight.sim.integrator = spw::study::bench::reference(1e-3);
    let (a, b) = (
        default.run(&mut |_| {}).unwrap(),
        tight.run(&mut |_| {}).unwrap(),
    );
    assert_eq!(a.result.outcome, spw::sim::Outcome::Completed);
    assert_eq!(a.result.integrator_steps, 5000);
    let last = (a.result.rows.last().unwrap().q - b.result.rows.last().unwrap().q).amax();
    let worst = max_joint_difference(&a, &b);
    assert!(
        last < 1e-10 && worst < 1e-10,
        "final {last:e} rad, worst {worst:e} rad"
    );
    // Not the same computation: the reference takes ten times the steps.
    assert!(worst > 1e-13, "suspiciously equal: {worst:e}");
    assert!(b.result.integrator_steps >= 50_000);
}

const FRICTION: &str = "[sim]\nduration = 1.0\n[plant.friction]\n\
    viscous = [0.001, 0.001, 0.001]\ncoulomb = [0.005, 0.005, 0.005]\n";

/// Without friction nothing is stiff: the default gets no warning.
#[test]
fn the_default_scenario_has_no_warnings() {
    assert_eq!(
        Scenario::default().warnings().unwrap(),
        Vec::<String>::new()
    );
    assert_eq!(Scenario::default().rk4_friction_step_limit().unwrap(), None);
}

/// Coulomb friction of 5 mN m smoothed over 1e-3 rad/s damps the wrist at
/// about 1.3e4 1/s near zero rate, 13 times what RK4 at 1 ms can follow:
/// the warning names the keys, the rate and a step that divides the period.
#[test]
fn rk4_outside_its_stability_region_for_the_friction_is_warned_of() {
    let s = parse(FRICTION).unwrap();
    let limit = s.rk4_friction_step_limit().unwrap().unwrap();
    assert!((2.0e-4..2.4e-4).contains(&limit), "limit {limit:e} s");
    let w = s.warnings().unwrap();
    assert_eq!(w.len(), 1, "{w:?}");
    for part in [
        "sim.integrator.step = 0.001 s",
        "plant.friction",
        "sim.integrator.step <= 2.00e-4 s",
        "dormand_prince",
    ] {
        assert!(w[0].contains(part), "{part:?} not in {:?}", w[0]);
    }
    // Within the limit, or with error control, no warning.
    let mut fine = s.clone();
    fine.set("sim.integrator.step", toml::Value::Float(2e-4))
        .unwrap();
    assert!(fine.warnings().unwrap().is_empty());
    let mut dp = s.clone();
    dp.sim.integrator = spw::study::bench::reference(1e-3);
    assert!(dp.warnings().unwrap().is_empty());
}

/// The warning's bound is real: over 1 s of the paper's path with that
/// friction, RK4 at 1 ms (13 times the limit) is more than 1e-5 rad off a
/// Dormand-Prince reference at 1e-14, and RK4 at the step the warning
/// proposes is within 1e-8 rad of it.
#[test]
fn rk4_at_the_warned_step_limit_resolves_the_friction() {
    let coarse = parse(FRICTION).unwrap();
    let mut reference = coarse.clone();
    reference.sim.integrator = spw::study::bench::reference(1e-3);
    let mut fine = coarse.clone();
    fine.set("sim.integrator.step", toml::Value::Float(2e-4))
        .unwrap();
    let run = |s: &Scenario| s.run(&mut |_| {}).unwrap();
    let (c, f, r) = (run(&coarse), run(&fine), run(&reference));
    let (dc, df) = (max_joint_difference(&c, &r), max_joint_difference(&f, &r));
    assert!(dc > 1e-5, "RK4 at 1 ms: {dc:e} rad");
    assert!(df < 1e-8, "RK4 at 0.2 ms: {df:e} rad");
}

/// `damping_rate` is the largest root of `det(D - lambda M) = 0`: at it
/// `lambda M - D` is singular and positive semi-definite.
#[test]
fn the_friction_damping_rate_is_the_largest_generalised_eigenvalue() {
    use nalgebra::{Matrix3, Vector3};
    use spw::dynamics::{Dynamics, FullModel};
    let s = parse(FRICTION).unwrap();
    let model = FullModel::new(s.plant_mechanism().unwrap());
    let friction = s.plant.friction;
    for q in [
        Vector3::new(0.3, 0.3, 0.3),
        Vector3::new(0.0, 0.5, 1.0),
        Vector3::new(0.8, 0.2, 0.5),
    ] {
        let m = model.mass_matrix(&q).unwrap();
        let lambda = friction.damping_rate(&m).unwrap();
        let d = Matrix3::from_diagonal(&friction.max_slope());
        let pencil = lambda * m - d;
        let e = pencil.symmetric_eigenvalues();
        assert!(e.min().abs() < 1e-12 * d.amax(), "q = {q}: {e}");
        assert!(
            e.max() > 0.0 && e.iter().all(|v| *v > -1e-12 * d.amax()),
            "{e}"
        );
    }
    assert_eq!(
        spw::sim::Friction::default()
            .damping_rate(&Matrix3::identity())
            .unwrap(),
        0.0
    );
}

#[test]
fn the_adaptive_integrator_meets_its_tolerance_on_the_default_experiment() {
    let reference = parse("[sim]\nduration = 1.0\n[sim.integrator]\nkind = \"rk4\"\nstep = 2e-5\n")
        .unwrap()
        .run(&mut |_| {})
        .unwrap();
    for tol in [1e-7, 1e-9] {
        let adaptive = parse(&format!(
            "[sim]\nduration = 1.0\n[sim.integrator]\nkind = \"dormand_prince\"\nrtol = {tol}\natol = {tol}\nmax_step = 1e-3\nmin_step = 1e-10\n"
        ))
        .unwrap()
        .run(&mut |_| {})
        .unwrap();
        let d = max_joint_difference(&reference, &adaptive);
        assert!(d < 10.0 * tol, "tolerance {tol:e}: deviation {d:e} rad");
        assert!(adaptive.result.integrator_steps > 0);
    }
}

#[test]
fn a_run_that_fails_stops_with_its_reason_and_keeps_its_log() {
    // Actuators far too weak to hold the wrist against gravity: it folds down
    // and leaves the workspace (or reaches a singularity) before the end.
    let out = parse("[sim]\ntorque_limit = [0.001, 0.001, 0.001]\n")
        .unwrap()
        .run(&mut |_| {})
        .unwrap();
    match &out.result.outcome {
        Outcome::Stopped {
            t,
            failure,
            message,
        } => {
            assert!(*t > 0.0 && *t < 5.0);
            assert!(
                matches!(
                    failure,
                    Failure::LeftWorkspace
                        | Failure::Singular
                        | Failure::Diverged
                        | Failure::Controller
                ),
                "{failure:?}"
            );
            assert!(message.contains("t = "), "{message}");
            assert!(!out.result.rows.is_empty());
            assert!(!out.metrics.completed);
        }
        Outcome::Completed => panic!("a wrist with 1 mN m actuators cannot follow the path"),
    }
    assert!(out.result.saturated_steps > 0);
}

#[test]
fn a_reference_that_nears_a_singularity_is_refused_before_the_run() {
    let s = parse(
        "[trajectory]\nkind = \"quintic\"\nstart = [0.0, 0.0, 0.09]\nend = [0.15, 0.0, 0.09]\nmove_time = 2.0\nhold = 0.5\n",
    )
    .unwrap();
    let mut called = false;
    let e = s
        .run(&mut |_| called = true)
        .err()
        .expect("the pre-run check refuses it")
        .to_string();
    assert!(e.contains("pre-run check") && e.contains("t = "), "{e}");
    assert!(
        e.contains("det A changes sign") || e.contains("cond J"),
        "{e}"
    );
    assert!(!called, "no step may run");
    let loose = parse(
        "[sim]\nmax_reference_cond = 1e6\n[trajectory]\nkind = \"quintic\"\nstart = [0.0, 0.0, 0.09]\nend = [0.15, 0.0, 0.09]\nmove_time = 2.0\nhold = 0.5\n",
    )
    .unwrap();
    let e = loose.run(&mut |_| {}).err().expect("refused").to_string();
    // A singularity crossed between two samples is found by the sign change
    // of its measure, whatever the condition-number limit.
    assert!(
        e.contains("pre-run check") && e.contains("det A changes sign"),
        "{e}"
    );
    assert!(err("[sim]\nmax_reference_cond = 0.5\n").contains("sim.max_reference_cond"));
}

/// Every leaf of a resolved table, as `(dotted path, value)`.
fn leaves(t: &toml::Table, prefix: &str, out: &mut Vec<(String, toml::Value)>) {
    for (k, v) in t {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(inner) => leaves(inner, &path, out),
            _ => out.push((path, v.clone())),
        }
    }
}

/// A different value of the same type (numbers scaled by 1.1, booleans flipped).
fn nudged(v: &toml::Value) -> toml::Value {
    use toml::Value::*;
    match v {
        Float(x) if *x != 0.0 => Float(x * 1.1),
        Float(_) => Float(1e-3),
        Integer(i) => Integer(i + 1),
        Boolean(b) => Boolean(!b),
        Array(a) => Array(a.iter().map(nudged).collect()),
        other => other.clone(),
    }
}

#[test]
fn a_typed_key_set_equals_the_scenario_written_edited_and_read_back() {
    // Scenario::set edits the typed sections; the reference writes the
    // resolved TOML, edits the key there and parses it again. For every key
    // of the default experiment and of a computed-torque, a circle and a
    // PID variant, both give the same scenario or both refuse the value.
    let bases = [
        Scenario::default(),
        parse("[controller]\nkind = \"computed_torque\"\n").unwrap(),
        parse(
            "[controller]\nkind = \"pid\"\n[trajectory]\nkind = \"circle\"\n\
             centre = [0.0, 0.0, 0.09]\nradius = 0.01\nperiod = 2.0\nturns = 1.0\n",
        )
        .unwrap(),
    ];
    let mut checked = 0;
    for base in &bases {
        let resolved = base.resolved_table().unwrap();
        let mut keys = Vec::new();
        leaves(&resolved, "", &mut keys);
        for (path, value) in keys {
            if path.ends_with("kind") || path == "name" {
                continue;
            }
            let new = nudged(&value);
            let mut edited = resolved.clone();
            spw::scenario::set_path(&mut edited, &path, new.clone()).unwrap();
            let reference = Scenario::from_table(&edited, Path::new("."));
            let mut typed = base.clone();
            let result = typed.set(&path, new.clone());
            match (reference, result) {
                (Ok(r), Ok(())) => {
                    assert_eq!(
                        typed.to_toml_string().unwrap(),
                        r.to_toml_string().unwrap(),
                        "{path} = {new}"
                    );
                    checked += 1;
                }
                (Err(_), Err(_)) => assert_eq!(
                    typed.to_toml_string().unwrap(),
                    base.to_toml_string().unwrap(),
                    "{path}: changed after an error"
                ),
                (r, t) => panic!("{path} = {new}: reference {:?}, typed {t:?}", r.err()),
            }
        }
    }
    assert!(checked > 60, "only {checked} keys checked");
}

#[test]
fn a_typed_set_names_the_key_and_changes_nothing_when_refused() {
    let mut s = Scenario::default();
    let before = s.to_toml_string().unwrap();
    let e = s
        .set("sim.control_rate", (-5.0).into())
        .unwrap_err()
        .to_string();
    assert!(e.contains("sim.control_rate"), "{e}");
    let e = s.set("controller.kpp", 1.0.into()).unwrap_err().to_string();
    assert!(
        e.starts_with("controller.kpp: unknown key (the keys here are kp, kd"),
        "{e}"
    );
    let e = s.set("controller.kp0", 1.0.into()).unwrap_err().to_string();
    assert!(e.contains("`kp0` is now `kp`"), "{e}");
    let e = s
        .set("sim.control_rate", "fast".into())
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "sim.control_rate: expected a number of control steps per second, got the string \"fast\""
    );
    let e = s
        .set("mechanis.base_radius", 0.02.into())
        .unwrap_err()
        .to_string();
    assert!(e.starts_with("unknown section `mechanis`"), "{e}");
    let e = s.set("sim", 1.into()).unwrap_err().to_string();
    assert!(e.contains("is not a key path"), "{e}");
    assert_eq!(s.to_toml_string().unwrap(), before);
    // A new kind starts from that kind's defaults.
    s.set("controller.kind", "pid".into()).unwrap();
    assert_eq!(s.controller.kind(), "pid");
    assert!(s.set("controller.kind", "pdd".into()).is_err());
}

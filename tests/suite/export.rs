//! `spw::export`: the FMU units through the library (the same state machine
//! the C functions of `spw-fmu` wrap; tests/cosim runs them under FMPy) and
//! the MJCF model's structure.

use std::sync::Arc;

use spw::export::fmu::{Package, Part, Snapshot, Unit, variables::plant_vr};
use spw::export::mjcf::Mjcf;
use spw::scenario::Scenario;

fn plant_unit() -> Unit {
    let (package, _) = Package::new(&Scenario::default(), Part::Plant).unwrap();
    let dir = std::env::temp_dir();
    let description = Arc::new(package.description(&dir).unwrap());
    Unit::new(description, &package, &dir)
}

#[test]
fn the_description_and_its_guid_are_reproducible() {
    let (package, _) = Package::new(&Scenario::default(), Part::Plant).unwrap();
    let dir = std::env::temp_dir();
    let a = package.description(&dir).unwrap();
    let b = package.description(&dir).unwrap();
    assert_eq!(a.guid, b.guid);
    assert_eq!(a.xml, b.xml);
    assert!(a.xml.contains(&a.guid));
    // A changed start value is another model: another GUID.
    let mut other = package.clone();
    other.initial.q[0] += 1e-3;
    assert_ne!(other.description(&dir).unwrap().guid, a.guid);
}

#[test]
fn a_plant_step_is_the_library_s_plant_advance() {
    let scenario = Scenario::default();
    let plant = scenario.setup().unwrap().plant;
    let mut unit = plant_unit();
    unit.enter_initialization().unwrap();
    unit.exit_initialization().unwrap();
    let tau = [0.05, 0.02, -0.03];
    for (i, t) in tau.iter().enumerate() {
        unit.set_real((plant_vr::TAU + i) as u32, *t).unwrap();
    }
    let mut x = spw::sim::State::zeros();
    for i in 0..6 {
        x[i] = unit.get_real((plant_vr::Q + i) as u32).unwrap();
    }
    unit.do_step(0.0, 1e-3).unwrap();
    let mut integ = spw::sim::Integrator::new(scenario.sim.integrator).unwrap();
    let expect = plant
        .advance(&mut integ, 0.0, &x, &nalgebra::Vector3::from(tau), 1e-3)
        .unwrap();
    for i in 0..6 {
        assert_eq!(unit.get_real((plant_vr::Q + i) as u32).unwrap(), expect[i]);
    }
}

#[test]
fn a_serialised_state_reads_back_and_garbage_is_refused() {
    let mut unit = plant_unit();
    unit.enter_initialization().unwrap();
    unit.exit_initialization().unwrap();
    unit.do_step(0.0, 1e-3).unwrap();
    let snap = unit.snapshot();
    let bytes = snap.to_bytes();
    assert_eq!(Snapshot::from_bytes(&bytes).unwrap(), snap);
    for bad in [
        &bytes[..bytes.len() - 1],
        &bytes[1..],
        b"SPWFMU01\x07".as_slice(),
        b"".as_slice(),
    ] {
        let e = Snapshot::from_bytes(bad).unwrap_err().to_string();
        assert!(e.contains("FMU state"), "{e}");
    }
}

#[test]
fn the_mjcf_has_ten_bodies_three_connects_and_three_motors() {
    let m = Mjcf::from_scenario(&Scenario::default()).unwrap();
    assert_eq!(m.bodies, 10);
    assert_eq!(m.xml.matches("<body ").count(), 10);
    assert_eq!(m.xml.matches("<connect ").count(), 3);
    assert_eq!(m.xml.matches("<motor ").count(), 3);
    assert_eq!(m.xml.matches(r#"type="hinge""#).count(), 6);
    assert!(m.xml.contains(r#"<site name="platform_centre""#));
}

/// The controller FMU builds its law as `Scenario::setup` does: adaptation
/// gains set as parameters beyond the sampled update's stability bound on
/// the scenario's reference are refused when the FMU leaves initialization,
/// naming the key (`spw export` already refuses them in the scenario).
#[test]
fn a_controller_fmu_refuses_adaptation_gains_beyond_the_bound_by_name() {
    let scenario = Scenario::from_toml_str(
        "[controller]\nkind = \"adaptive_computed_torque\"\n[controller.gamma]\nplatform_mass = 1.0\n",
        std::path::Path::new("."),
    )
    .unwrap();
    let (package, _) = Package::new(&scenario, Part::Controller).unwrap();
    let dir = std::env::temp_dir();
    let description = Arc::new(package.description(&dir).unwrap());
    let vr = description
        .variables
        .iter()
        .position(|v| v.name == "controller.gamma.platform_mass")
        .expect("the gain is a parameter") as u32;
    let mut fine = Unit::new(description.clone(), &package, &dir);
    fine.enter_initialization().unwrap();
    fine.exit_initialization().unwrap();
    let mut big = Unit::new(description, &package, &dir);
    big.enter_initialization().unwrap();
    big.set_real(vr, 5.0).unwrap();
    let e = big.exit_initialization().unwrap_err().to_string();
    assert!(
        e.contains("controller.gamma.platform_mass") && e.contains("stability bound"),
        "{e}"
    );
}

//! Defects of scenario files and their runs.

use std::path::Path;

use spw::scenario::Scenario;

fn parse(text: &str) -> spw::Result<Scenario> {
    Scenario::from_toml_str(text, Path::new("."))
}

#[test]
fn a_payload_written_in_the_mechanism_table_survives_the_resolved_scenario() {
    let s = parse("[mechanism]\npayload_mass = 0.01\n[sim]\nduration = 0.1\n").unwrap();
    assert_eq!(s.plant_mechanism().unwrap().payload().unwrap().mass, 0.01);
    let back = parse(&s.to_toml_string().unwrap()).unwrap();
    assert_eq!(
        back.plant_mechanism().unwrap().payload().unwrap().mass,
        0.01
    );
    assert!(back.estimate_mechanism().unwrap().payload().is_none());
}

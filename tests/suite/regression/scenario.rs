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

/// A scenario file's error, as `spw simulate` prints it.
fn file_error(body: &str) -> String {
    let dir = std::env::temp_dir().join(format!(
        "spw-reg-scenario-{}-{}",
        std::process::id(),
        body.len()
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("scenario.toml");
    std::fs::write(&file, format!("name = \"x\"\n\n{body}\n")).unwrap();
    let e = Scenario::from_file(&file).unwrap_err().to_string();
    std::fs::remove_dir_all(&dir).unwrap();
    e.replacen(&file.display().to_string(), "scenario.toml", 1)
}

#[test]
fn a_wrong_type_named_the_section_but_not_the_key_or_the_line() {
    let cases = [
        (
            "[sim]\ncontrol_rate = \"fast\"",
            "scenario.toml line 4: sim.control_rate: expected a number of control steps per second, got the string \"fast\"",
        ),
        (
            "[sim]\ntorque_limit = [2.0, 2.0]",
            "scenario.toml line 4: sim.torque_limit: expected an array of 3 torque limits in N m, one per joint, got an array of 2 value(s) [2.0, 2.0]",
        ),
        (
            "[sim.sensors]\nencoder_counts = -1",
            "scenario.toml line 4: sim.sensors.encoder_counts: expected a whole number of encoder counts per revolution, at least 0, got the integer -1",
        ),
        (
            "[sim.sensors]\nencoder_counts = 1.5",
            "scenario.toml line 4: sim.sensors.encoder_counts: expected a whole number of encoder counts per revolution, at least 0, got the number 1.5",
        ),
        (
            "[sim]\ninitial_offset = \"zero\"",
            "scenario.toml line 4: sim.initial_offset: expected an array of 3 joint offsets in rad, one per joint, got the string \"zero\"",
        ),
        (
            "[sim]\nsettling_band = 1e-4\n\ngravity = true",
            "scenario.toml line 6: sim.gravity: unknown key (the keys here are duration, control_rate, integrator, \
             torque_limit, initial_offset, sensors, settling_band, max_joint_rate, hold, max_reference_cond)",
        ),
        (
            "[controller]\nkind = \"fuzzy_computed_torque\"\nkp = [400.0, 400.0]",
            "scenario.toml line 5: controller.kp: expected a gain: a number, or an array of 3 numbers (one per joint), \
             got an array of 2 value(s) [400.0, 400.0]",
        ),
    ];
    for (body, expected) in cases {
        assert_eq!(file_error(body), expected, "{body}");
    }
}

#[test]
fn a_long_bad_value_was_echoed_in_full() {
    let long = "x".repeat(10_000);
    let e = file_error(&format!("[sim]\ncontrol_rate = \"{long}\""));
    assert_eq!(
        e,
        "scenario.toml line 4: sim.control_rate: expected a number of control steps per second, \
         got the string \"xxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxxx... (10013 characters in all)"
    );
}

#[test]
fn the_fuzzy_gains_were_kp0_and_kd0_so_switching_kind_failed() {
    assert_eq!(
        file_error("[controller]\nkind = \"computed_torque\"\nkd0 = 40"),
        "scenario.toml: invalid value for `controller.kd0`: 40 (`kd0` is now `kd`: the base gains are `kp` and `kd` \
         in every controller; write kd = 40)"
    );
    // One name: the same table works under either kind.
    for kind in ["computed_torque", "fuzzy_computed_torque"] {
        let s = parse(&format!(
            "[controller]\nkind = \"{kind}\"\nkp = 300\nkd = [30, 30, 35]\n"
        ))
        .unwrap();
        assert_eq!(s.controller.kind(), kind);
    }
}

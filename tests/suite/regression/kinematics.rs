//! The kinematic commands (issue 9, item 10).

use std::process::Command;

/// `spw fk 90 90 90` puts every master link along z: `B_ii = 0`, a serial
/// singularity, and the command said nothing of it.
#[test]
fn fk_at_a_serial_singularity_printed_no_warning() {
    let o = Command::new(env!("CARGO_BIN_EXE_spw"))
        .args(["fk", "90", "90", "90"])
        .output()
        .unwrap();
    assert!(o.status.success());
    assert_eq!(
        String::from_utf8_lossy(&o.stderr),
        "warning: serial singularity: B_ii / (|p| l) = [0.0000, 0.0000, 0.0000], within 0.01 \
         of 0 for leg(s) 1, 2, 3: there the knee-out and knee-in branches meet (the working \
         mode is undefined) and the leg's joint rate does not move the platform to first order\n"
    );
    let o = Command::new(env!("CARGO_BIN_EXE_spw"))
        .args(["fk", "90", "90", "90", "--json"])
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(
        v["warnings"][0]
            .as_str()
            .unwrap()
            .starts_with("serial singularity"),
        "{v}"
    );
    // far from it, no warning
    let o = Command::new(env!("CARGO_BIN_EXE_spw"))
        .args(["fk", "30", "40", "50"])
        .output()
        .unwrap();
    assert!(o.stderr.is_empty());
}

//! Defects of study files.

use std::path::Path;

use spw::study::spec::Study;

/// A grid range's `count` near 2^32 (a one-digit mutation of a shipped
/// study, found by the fuzz test) made the parser ask for 128 GB of values
/// before the study's size was checked: an abort, not an error.
#[test]
fn a_grid_count_near_two_to_the_32_aborted_the_parser_with_a_128_gb_allocation() {
    let text = "draws = 1\n[[controller]]\nlabel = \"PD\"\nkind = \"computed_torque\"\n\
                [[grid]]\npath = \"controller.kp\"\nmin = 250.0\nmax = 64000.0\ncount = 4294967296\n";
    let e = format!(
        "{:#}",
        Study::from_toml_str(text, Path::new("."), Some("grid")).unwrap_err()
    );
    assert!(
        e.contains("count = 4294967296") && e.contains("at most 1000000 values"),
        "{e}"
    );
}

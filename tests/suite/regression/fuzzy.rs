//! Defects of the fuzzy engine (`src/fuzzy`).

use spw::fuzzy::{CompiledSystem, Resolution, read_fis};

fn example(name: &str) -> spw::fuzzy::FuzzySystem {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fis")
        .join(name);
    read_fis(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn exact_mom_took_the_plateau_of_a_clipped_set_beside_a_curved_one_for_points() {
    // fis/mom3.fis (issue 14): the height is reached on [7 + 2h, 10] with
    // h = (5 - x)/3; a gbellmf term in the same cells made exact mode treat
    // the whole stretch as smooth and report 9 for every x in [3.5, 3.7].
    let c = CompiledSystem::new(&example("mom3.fis"), Resolution::Exact).unwrap();
    for x in [3.5, 3.55, 3.6, 3.65] {
        let h = (5.0 - x) / 3.0;
        let y = c.eval(&[x]).unwrap()[0];
        assert!((y - (17.0 + 2.0 * h) / 2.0).abs() < 1e-12, "x = {x}: {y}");
    }
    // At 3.7 'half' (level 0.8 (x - 2)/3 = 0.453) is above 'open' (0.433):
    // its plateau [2 + 2l, 8 - 2l] has mean 5.
    let y = c.eval(&[3.7]).unwrap()[0];
    assert!((y - 5.0).abs() < 1e-12, "{y}");
}

#[test]
fn exact_centroid_missed_a_kink_between_near_equal_gbellmf_clip_levels() {
    // MATLAB's mam21.fis (fuzzylite's examples/mamdani/matlab/mam21.fis):
    // clip levels 0.0837, 0.0837, 0.0858 make a narrow bump where one clipped
    // bell rises over another's plateau near a cell end; the adaptive
    // quadrature of the pointwise maximum stepped over it (2.6227233,
    // 2.5675947). The values are those of an adaptive quadrature and a
    // 4e6-point midpoint sum, which agree to 1e-11 (issue 14).
    let c = CompiledSystem::new(&example("mam21.fis"), Resolution::Exact).unwrap();
    let y = c.eval(&[0.8064516129032258, 4.032258064516129]).unwrap()[0];
    assert!((y - 2.62271896154).abs() < 2e-11, "{y}");
    let y = c.eval(&[0.78, 4.03225806451613]).unwrap()[0];
    assert!((y - 2.5675571200).abs() < 1e-10, "{y}");
}

#[test]
fn a_file_starting_with_a_comment_was_refused() {
    // fuzzylite writes '#Code automatically generated with fuzzylite 6.0.'
    // first: "line 1: expected the [System] section header".
    let text = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fis/juggler.fis"),
    )
    .unwrap();
    assert!(text.starts_with("#Code automatically generated with fuzzylite"));
    assert_eq!(read_fis(&text).unwrap().name, "juggler");
}

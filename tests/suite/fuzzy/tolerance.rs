//! The reader accepts what MATLAB's own readers accept (readfis.m, the
//! evaluator fis.c, and fuzzylite's FisImporter, which writes many of the
//! `.fis` files in circulation): text before `[System]`, `%` and `#` comment
//! lines and trailing comments, blank lines, trailing spaces, CRLF, a
//! missing `Version` or `NumRules`, names with spaces, readfis.m's default
//! methods, and an empty range on a Sugeno output (MATLAB's juggler.fis).

use spw::fuzzy::{
    AggMethod, AndMethod, CompiledSystem, DefuzzMethod, FisKind, ImpMethod, OrMethod, Resolution,
    read_fis, read_fis_with_warnings, write_fis,
};

use super::support;

fn example(name: &str) -> String {
    std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("fis")
            .join(name),
    )
    .unwrap()
}

/// The tipper file as a careless editor or another tool might leave it.
fn decorated(plain: &str) -> String {
    let mut out = String::from(
        "#Code automatically generated with fuzzylite 6.0.\r\nThis line is not part of any section; readfis skips it.\r\n\r\n",
    );
    for (i, line) in plain.lines().enumerate() {
        if line.starts_with("Version") || line.starts_with("NumRules") {
            continue;
        }
        out.push_str(line);
        match i % 4 {
            0 => out.push_str("   \r\n"),
            1 => out.push_str(" % a trailing comment\r\n\r\n"),
            2 => out.push_str("\t# another\r\n% a comment line\r\n"),
            _ => out.push_str("\r\n   \r\n# a fuzzylite comment line\r\n"),
        }
    }
    out
}

#[test]
fn comments_crlf_blank_lines_and_missing_counts_change_nothing() {
    let plain = example("tipper.fis");
    let text = decorated(&plain);
    assert!(text.starts_with('#') && text.contains("\r\n") && !text.contains("NumRules"));
    let a = read_fis(&plain).unwrap();
    let b = read_fis(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert_eq!(a, b);
    for res in [Resolution::Sampled(101), Resolution::Exact] {
        let (ca, cb) = (
            CompiledSystem::new(&a, res).unwrap(),
            CompiledSystem::new(&b, res).unwrap(),
        );
        for x in [[2.0, 1.0], [4.0, 5.0], [7.0, 8.0], [9.5, 0.5]] {
            assert_eq!(ca.eval(&x).unwrap(), cb.eval(&x).unwrap());
        }
    }
}

#[test]
fn every_fuzzylite_example_here_loads() {
    // juggler.fis as fuzzylite 6.0 exports it: a '#' first line, Version=6.0,
    // rule indices written 1.000, and an empty Sugeno output range.
    let (s, warnings) = read_fis_with_warnings(&example("juggler.fis")).unwrap();
    assert_eq!((s.name.as_str(), s.rules.len()), ("juggler", 9));
    assert_eq!(warnings.len(), 1);
    assert_eq!(warnings[0].line, 34);
    assert!(
        warnings[0].message.contains("Range of [Output1] is empty"),
        "{}",
        warnings[0]
    );
    let c = CompiledSystem::new(&s, Resolution::default()).unwrap();
    for x in [[0.0, 1.571], [-3.0, 0.5], [2.5, 2.9]] {
        let y = c.eval(&x).unwrap();
        let r = support::evalfis(&s, &x, 101);
        assert!((y[0] - r[0]).abs() < 1e-12, "{x:?}: {y:?} vs {r:?}");
    }
    let s = read_fis(&example("mam21.fis")).unwrap();
    assert_eq!((s.rules.len(), s.outputs[0].terms.len()), (4, 4));
}

#[test]
fn names_with_spaces_and_percent_signs_in_quotes() {
    let text = example("tipper.fis")
        .replace("Name='service'", "Name = 'service quality'")
        .replace("'poor'", "'very poor'")
        .replace("'cheap'", "'50% off'");
    let s = read_fis(&text).unwrap();
    assert_eq!(s.inputs[0].name, "service quality");
    assert_eq!(s.inputs[0].terms[0].name, "very poor");
    assert_eq!(s.outputs[0].terms[0].name, "50% off");
    assert_eq!(read_fis(&write_fis(&s)).unwrap(), s);
}

#[test]
fn missing_methods_take_the_defaults_of_readfis() {
    let keep = |l: &&str| !l.contains("Method") && !l.starts_with("Type");
    let tipper = example("tipper.fis");
    let text: Vec<&str> = tipper.lines().filter(keep).collect();
    let s = read_fis(&text.join("\n")).unwrap();
    assert_eq!(s.kind, FisKind::Mamdani);
    assert_eq!(
        (
            s.and_method,
            s.or_method,
            s.imp_method,
            s.agg_method,
            s.defuzz_method
        ),
        (
            AndMethod::Min,
            OrMethod::Max,
            ImpMethod::Min,
            AggMethod::Max,
            DefuzzMethod::Centroid
        )
    );
    let juggler = example("juggler.fis");
    let text: Vec<&str> = juggler
        .lines()
        .filter(|l| !l.starts_with("DefuzzMethod"))
        .collect();
    assert_eq!(
        read_fis(&text.join("\n")).unwrap().defuzz_method,
        DefuzzMethod::Wtaver
    );
}

#[test]
fn an_empty_range_is_refused_where_it_matters() {
    let tipper = example("tipper.fis");
    for (old, at) in [("Range=[0 10]", "[Input1]"), ("Range=[0 30]", "[Output1]")] {
        let text = tipper.replacen(old, "Range=[0 0]", 1);
        let e = read_fis(&text).unwrap_err().to_string();
        assert!(
            e.contains(&format!("Range of {at} must be [min max] with min < max")),
            "{e}"
        );
    }
    let juggler = example("juggler.fis").replace("Range=[-4.000 4.000]", "Range=[1 1]");
    let e = read_fis(&juggler).unwrap_err().to_string();
    assert!(e.contains("Range of [Input1] must be"), "{e}");
}

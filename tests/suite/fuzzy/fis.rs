//! MATLAB .fis files: writing then reading gives the same system, and every
//! kind of bad file is refused with its line number and what is wrong.

use spw::fuzzy::{
    AggMethod, AndMethod, CompiledSystem, Connection, DefuzzMethod, FisKind, FuzzySystem,
    ImpMethod, MembershipFunction, OrMethod, Resolution, Rule, Term, Variable, default_self_tuning,
    load_fis, read_fis, save_fis, write_fis,
};

fn shipped() -> String {
    std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fis/self_tuning_pd.fis"),
    )
    .unwrap()
}

/// The shipped file with line `n` (1-based) replaced.
fn with_line(n: usize, text: &str) -> String {
    let mut lines: Vec<String> = shipped().lines().map(String::from).collect();
    lines[n - 1] = text.to_string();
    lines.join("\n")
}

/// Reads `text`, expecting a failure on `line` whose message contains every `parts`.
fn refused(text: &str, line: usize, parts: &[&str]) {
    let e = read_fis(text).expect_err("the file should be refused");
    assert_eq!(e.line, line, "wrong line in: {e}");
    let msg = e.to_string();
    assert!(msg.starts_with(&format!("line {line}: ")), "{msg}");
    for p in parts {
        assert!(msg.contains(p), "'{msg}' lacks '{p}'");
    }
}

fn mf(kind: &str, p: &[f64]) -> MembershipFunction {
    MembershipFunction::from_matlab(kind, p).unwrap()
}

/// A system using what the default one does not: every shape, NOT, don't
/// care, OR, weights, awkward numbers.
fn varied() -> FuzzySystem {
    let shapes = [
        ("t", "trimf", vec![-1.0, 0.0, 1.0]),
        ("tr", "trapmf", vec![-2.0, -1.5, 0.5, 1.0]),
        ("g", "gaussmf", vec![0.3, 1e-7]),
        ("g2", "gauss2mf", vec![0.2, -0.1, 0.4, 0.3]),
        ("b", "gbellmf", vec![0.5, 2.5, 0.1]),
        ("s", "sigmf", vec![-12.0, 0.2]),
        ("d", "dsigmf", vec![8.0, -0.5, 8.0, 0.5]),
        ("p", "psigmf", vec![6.0, -0.6, -6.0, 0.6]),
        ("z", "zmf", vec![-1.0, 0.1 + 0.2]),
        ("sm", "smf", vec![1.0 / 3.0, 1.0]),
        ("pi", "pimf", vec![-1.0, -0.5, 0.25, 1e20]),
    ];
    let terms: Vec<Term> = shapes
        .iter()
        .map(|(n, k, p)| Term::new(*n, mf(k, p)))
        .collect();
    FuzzySystem {
        name: "varied".into(),
        kind: FisKind::Mamdani,
        and_method: AndMethod::Prod,
        or_method: OrMethod::Probor,
        imp_method: ImpMethod::Prod,
        agg_method: AggMethod::Probor,
        defuzz_method: DefuzzMethod::Bisector,
        inputs: vec![
            Variable::new("in one", [-1.5, 1.5], terms.clone()),
            Variable::new("in2", [-2.0, 2.0], terms.clone()),
        ],
        outputs: vec![Variable::new("out", [-1.0, 1.25e-3 * 800.0], terms)],
        rules: vec![
            Rule {
                antecedent: vec![1, -3],
                consequent: vec![2],
                weight: 1.0,
                connection: Connection::And,
            },
            Rule {
                antecedent: vec![0, 11],
                consequent: vec![-5],
                weight: 0.25,
                connection: Connection::Or,
            },
            Rule {
                antecedent: vec![-7, 0],
                consequent: vec![0],
                weight: 1.0 / 3.0,
                connection: Connection::And,
            },
        ],
    }
}

fn sugeno() -> FuzzySystem {
    let v = |n: &str| {
        Variable::new(
            n,
            [0.0, 1.0],
            vec![
                Term::new("lo", mf("zmf", &[0.0, 1.0])),
                Term::new("hi", mf("smf", &[0.0, 1.0])),
            ],
        )
    };
    FuzzySystem {
        name: "sug".into(),
        kind: FisKind::Sugeno,
        and_method: AndMethod::Min,
        or_method: OrMethod::Max,
        imp_method: ImpMethod::Prod,
        agg_method: AggMethod::Sum,
        defuzz_method: DefuzzMethod::Wtsum,
        inputs: vec![v("x"), v("y")],
        outputs: vec![Variable::new(
            "z",
            [-5.0, 5.0],
            vec![
                Term::new("c", mf("constant", &[-0.7])),
                Term::new("l", mf("linear", &[0.5, -1.25, 3.0])),
            ],
        )],
        rules: vec![
            Rule {
                antecedent: vec![1, 2],
                consequent: vec![1],
                weight: 1.0,
                connection: Connection::And,
            },
            Rule {
                antecedent: vec![-2, 0],
                consequent: vec![2],
                weight: 0.5,
                connection: Connection::Or,
            },
        ],
    }
}

#[test]
fn write_then_read_gives_the_same_system() {
    for sys in [default_self_tuning(), varied(), sugeno()] {
        let text = write_fis(&sys);
        let back = read_fis(&text).unwrap_or_else(|e| panic!("{}: {e}\n{text}", sys.name));
        assert_eq!(back, sys, "{text}");
        // And what it computes is the same.
        let a = CompiledSystem::new(&sys, Resolution::Sampled(101)).unwrap();
        let b = CompiledSystem::new(&back, Resolution::Sampled(101)).unwrap();
        let x = vec![0.3; sys.inputs.len()];
        assert_eq!(a.eval(&x).unwrap(), b.eval(&x).unwrap());
    }
}

#[test]
fn the_shipped_file_is_what_write_fis_writes() {
    assert_eq!(shipped(), write_fis(&default_self_tuning()));
}

#[test]
fn save_and_load_through_a_file() {
    let dir = std::env::temp_dir().join(format!("spw_fis_{}", std::process::id()));
    let path = dir.join("varied.fis");
    save_fis(&path, &varied()).unwrap();
    assert_eq!(load_fis(&path).unwrap(), varied());
    let _ = std::fs::remove_dir_all(&dir);
    let e = load_fis(std::path::Path::new("/no/such/file.fis"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("/no/such/file.fis"), "{e}");
}

#[test]
fn reads_what_matlab_and_others_write() {
    // Comments, CRLF line ends, blank lines, "1.000"-style indices and commas
    // between parameters.
    let text = "% written by hand\r\n[System]\r\nName='m'\r\nType='mamdani'\r\nVersion=2.0\r\n\
        NumInputs=1\r\nNumOutputs=1\r\nNumRules=1\r\nAndMethod='min'\r\nOrMethod='max'\r\n\
        ImpMethod='min'\r\nAggMethod='max'\r\nDefuzzMethod='centroid'\r\n\r\n[Input1]\r\n\
        Name='x'\r\nRange=[0 1]\r\nNumMFs=1\r\nMF1='a':'trimf',[0, 0.5, 1]\r\n\r\n[Output1]\r\n\
        Name='y'\r\nRange=[0 1]\r\nNumMFs=1\r\nMF1='b':'trimf',[0 0.5 1]\r\n\r\n[Rules]\r\n\
        1.000 , 1.000 (1.000) : 1\r\n";
    let s = read_fis(text).unwrap();
    assert_eq!(s.inputs[0].terms[0].mf.params(), vec![0.0, 0.5, 1.0]);
    assert_eq!(s.rules[0].antecedent, vec![1]);
}

// Line numbers in the shipped file: 1 [System], 5 NumInputs, 6 NumOutputs,
// 7 NumRules, 8 AndMethod, 12 DefuzzMethod, 14 [Input1], 16 Range, 17 NumMFs,
// 18..24 MF1..MF7, 26 [Input2], 38 [Output1], 50 [Output2], 62 [Rules], 63.. rules.

#[test]
fn unknown_membership_function_type() {
    refused(
        &with_line(20, "MF3='NS':'foomf',[-3 -1 1]"),
        20,
        &[
            "MF3 'NS' of [Input1]",
            "unknown membership function type 'foomf'",
        ],
    );
}

#[test]
fn wrong_parameter_count() {
    refused(
        &with_line(19, "MF2='NM':'trimf',[-3 -2]"),
        19,
        &[
            "MF2 'NM' of [Input1]",
            "trimf needs 3 parameters [a b c], got 2",
        ],
    );
    refused(
        &with_line(44, "MF3='NS':'zmf',[1 2 3]"),
        44,
        &["MF3 'NS' of [Output1]", "zmf needs 2 parameters"],
    );
}

#[test]
fn illegal_parameters() {
    refused(&with_line(20, "MF3='NS':'trimf',[1 -1 -3]"), 20, &["a > b"]);
    refused(
        &with_line(20, "MF3='NS':'trimf',[-3 x 1]"),
        20,
        &["'x' is not a finite number"],
    );
}

#[test]
fn a_rule_naming_a_missing_membership_function() {
    refused(
        &with_line(63, "1 9, 7 5 (1) : 1"),
        63,
        &["rule 1", "input 2 names MF 9", "input 2 'EC' has 7 MFs"],
    );
    refused(
        &with_line(70, "2 1, 7 -8 (1) : 1"),
        70,
        &["rule 8", "output 2 names MF -8"],
    );
}

#[test]
fn counts_that_do_not_match() {
    refused(
        &with_line(5, "NumInputs=3"),
        5,
        &["NumInputs=3 but there is no [Input3] section"],
    );
    refused(
        &with_line(6, "NumOutputs=1"),
        50,
        &["[Output2] but NumOutputs=1"],
    );
    refused(
        &with_line(17, "NumMFs=8"),
        17,
        &["[Input1] declares NumMFs=8 but has 7 MF lines"],
    );
    // A huge declared count is an error, not an attempt to make room for it.
    refused(
        &with_line(17, "NumMFs=999999999"),
        17,
        &["NumMFs=999999999 but has 7 MF lines"],
    );
    refused(
        &with_line(5, "NumInputs=999999999"),
        5,
        &["no [Input3] section"],
    );
    // A gap in the MF numbering: MF3 twice, no MF2... the duplicate is caught first.
    refused(
        &with_line(19, "MF3='NM':'trimf',[-3 -2 0]"),
        20,
        &["MF3 appears twice in [Input1] (first at line 19)"],
    );
    // MF9 in place of MF2: outside NumMFs.
    refused(
        &with_line(19, "MF9='NM':'trimf',[-3 -2 0]"),
        19,
        &["MF9 but [Input1] declares NumMFs=7"],
    );
    refused(
        &with_line(17, "NumMFs=6"),
        24,
        &["MF7 but [Input1] declares NumMFs=6"],
    );
    refused(
        &with_line(7, "NumRules=50"),
        7,
        &["NumRules=50 but [Rules] (line 62) has 49 rule lines"],
    );
    refused(
        &with_line(63, "1, 7 5 (1) : 1"),
        63,
        &["rule 1 has 1 antecedent indices, but NumInputs=2"],
    );
    refused(
        &with_line(63, "1 1, 7 (1) : 1"),
        63,
        &["rule 1 has 1 consequent indices, but NumOutputs=2"],
    );
}

#[test]
fn malformed_lines() {
    refused(&with_line(63, "1 1 7 5 1 1"), 63, &["rule 1: expected"]);
    refused(
        &with_line(63, "1 1, 7 5 (1) : 3"),
        63,
        &["connection must be 1 (AND) or 2 (OR)"],
    );
    refused(
        &with_line(63, "1 1, 7 5 (1.5) : 1"),
        63,
        &["weight 1.5 is not in [0, 1]"],
    );
    refused(
        &with_line(63, "1.5 1, 7 5 (1) : 1"),
        63,
        &["'1.5' is not an integer MF index"],
    );
    refused(&with_line(63, "0 0, 7 5 (1) : 1"), 63, &["no premise part"]);
    refused(
        &with_line(18, "MF1='NB':zmf,[-3 -1]"),
        18,
        &["MF1 must look like MF1='name':'type',[parameters]"],
    );
    refused(
        &with_line(16, "Range=[-1e308 1e308]"),
        16,
        &["finite width"],
    );
    refused(&with_line(16, "Range=[0]"), 16, &["must be [min max]"]);
    refused(
        &with_line(16, "Range=[3 -3]"),
        16,
        &["Range of [Input1] must be [min max] with min < max"],
    );
    refused(
        &with_line(16, "Rangee=[-3 3]"),
        16,
        &["unknown key 'Rangee' in [Input1]"],
    );
    refused(
        &with_line(15, "% no name"),
        14,
        &["[Input1] has no Name= line"],
    );
    refused(
        &with_line(2, "Name=self_tuning_pd"),
        2,
        &["Name must be a quoted string"],
    );
    refused(
        &with_line(4, "Speed=2"),
        4,
        &["unknown key 'Speed' in [System]"],
    );
    refused(
        &with_line(13, "oops"),
        13,
        &["expected key=value in [System], got 'oops'"],
    );
    refused(
        &with_line(26, "[Input1]"),
        26,
        &["section [Input1] appears twice (first at line 14)"],
    );
    refused(
        &with_line(26, "[Inputs]"),
        26,
        &["unknown section [Inputs]"],
    );
    refused(
        &with_line(26, "[Input2"),
        26,
        &["a section header must look like [Name]"],
    );
}

#[test]
fn unsupported_methods_and_types() {
    refused(
        &with_line(8, "AndMethod='mymin'"),
        8,
        &["AndMethod 'mymin' is not supported (known: min, prod)"],
    );
    refused(
        &with_line(11, "AggMethod='max2'"),
        11,
        &["known: max, sum, probor"],
    );
    refused(
        &with_line(3, "Type='mamdanitype2'"),
        3,
        &["Type 'mamdanitype2' is not supported"],
    );
    refused(
        &with_line(12, "DefuzzMethod='wtaver'"),
        12,
        &["'wtaver' does not apply to a mamdani system"],
    );
    refused(
        &with_line(18, "MF1='NB':'linear',[1 2 3]"),
        18,
        &["linear is a Sugeno output function"],
    );
}

#[test]
fn sugeno_specific_errors() {
    let text = write_fis(&sugeno());
    let lines: Vec<&str> = text.lines().collect();
    let find = |s: &str| lines.iter().position(|l| l.starts_with(s)).unwrap() + 1;
    let replace = |n: usize, new: &str| {
        let mut v: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
        v[n - 1] = new.into();
        v.join("\n")
    };
    let l = find("MF2='l':'linear'");
    refused(
        &replace(l, "MF2='l':'linear',[1 2]"),
        l,
        &["linear needs NumInputs + 1 = 3 parameters"],
    );
    refused(
        &replace(l, "MF2='l':'trimf',[0 1 2]"),
        l,
        &["a Sugeno output takes constant or linear, not trimf"],
    );
    let r = find("[Rules]") + 1;
    refused(
        &replace(r, "1 2, -1 (1) : 1"),
        r,
        &["NOT consequent", "Sugeno"],
    );
    let d = find("DefuzzMethod");
    refused(
        &replace(d, "DefuzzMethod='centroid'"),
        d,
        &["'centroid' does not apply to a sugeno system"],
    );
}

#[test]
fn errors_without_a_line() {
    let e = read_fis("").unwrap_err();
    assert_eq!((e.line, e.message.as_str()), (0, "no [System] section"));
    // Text before [System] is skipped (readfis.m), so this file has none.
    let e = read_fis("Name='x'\n").unwrap_err();
    assert_eq!((e.line, e.message.as_str()), (0, "no [System] section"));
}

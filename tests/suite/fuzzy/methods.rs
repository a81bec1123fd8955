//! Every operator and method on small systems worked out by hand: AND min /
//! prod, OR max / probor, rule weights, NOT, don't care, implication min /
//! prod, aggregation max / sum / probor, the five Mamdani defuzzifications
//! (sampled as MATLAB and exact), Sugeno wtaver / wtsum with constant and
//! linear outputs, and MATLAB's fallbacks (no rule fires, zero area,
//! inputs outside their range).

use super::support as reference;
use spw::fuzzy::{
    AggMethod, AndMethod, CompiledSystem, Connection, DefuzzMethod, FisKind, FuzzySystem,
    ImpMethod, MembershipFunction, OrMethod, Resolution, Rule, Term, Variable,
};

fn term(name: &str, kind: &str, p: &[f64]) -> Term {
    Term::new(name, MembershipFunction::from_matlab(kind, p).unwrap())
}

fn rule(ante: &[i32], cons: &[i32], weight: f64, connection: Connection) -> Rule {
    Rule {
        antecedent: ante.to_vec(),
        consequent: cons.to_vec(),
        weight,
        connection,
    }
}

fn close(got: f64, want: f64, what: &str) {
    assert!((got - want).abs() < 1e-12, "{what}: {got}, expected {want}");
}

/// Two inputs a, b on [0, 1] with terms lo = trimf[-1 0 1] (1 - x on [0, 1])
/// and hi = trimf[0 1 2] (x); output z with constants 10, 20, 30 and the
/// linear z = 2a + 3b + 1. Rules:
///   R1: a is lo AND b is hi      -> 10, weight 1
///   R2: a is hi OR b is lo       -> 20, weight 0.5
///   R3: a is NOT hi (b: don't care) -> 30, weight 1
///   R4: a is hi AND b is hi      -> 2a + 3b + 1, weight 1
fn sugeno(and: AndMethod, or: OrMethod, defuzz: DefuzzMethod) -> FuzzySystem {
    let var = |n: &str| {
        Variable::new(
            n,
            [0.0, 1.0],
            vec![
                term("lo", "trimf", &[-1.0, 0.0, 1.0]),
                term("hi", "trimf", &[0.0, 1.0, 2.0]),
            ],
        )
    };
    FuzzySystem {
        name: "sugeno_test".into(),
        kind: FisKind::Sugeno,
        and_method: and,
        or_method: or,
        imp_method: ImpMethod::Prod,
        agg_method: AggMethod::Sum,
        defuzz_method: defuzz,
        inputs: vec![var("a"), var("b")],
        outputs: vec![Variable::new(
            "z",
            [0.0, 40.0],
            vec![
                term("c10", "constant", &[10.0]),
                term("c20", "constant", &[20.0]),
                term("c30", "constant", &[30.0]),
                term("lin", "linear", &[2.0, 3.0, 1.0]),
            ],
        )],
        rules: vec![
            rule(&[1, 2], &[1], 1.0, Connection::And),
            rule(&[2, 1], &[2], 0.5, Connection::Or),
            rule(&[-2, 0], &[3], 1.0, Connection::And),
            rule(&[2, 2], &[4], 1.0, Connection::And),
        ],
    }
}

fn eval(sys: &FuzzySystem, res: Resolution, x: &[f64]) -> Vec<f64> {
    CompiledSystem::new(sys, res).unwrap().eval(x).unwrap()
}

#[test]
fn sugeno_min_max_wtaver_wtsum() {
    // a = 0.25, b = 0.6: a lo 0.75, hi 0.25; b lo 0.4, hi 0.6.
    // R1 min(.75,.6) = .6; R2 max(.25,.4) * .5 = .2; R3 1 - .25 = .75;
    // R4 min(.25,.6) = .25 with z = .5 + 1.8 + 1 = 3.3.
    // sum w = 1.8, sum w z = 6 + 4 + 22.5 + .825 = 33.325.
    let x = [0.25, 0.6];
    let y = eval(
        &sugeno(AndMethod::Min, OrMethod::Max, DefuzzMethod::Wtaver),
        Resolution::default(),
        &x,
    );
    close(y[0], 33.325 / 1.8, "wtaver");
    let y = eval(
        &sugeno(AndMethod::Min, OrMethod::Max, DefuzzMethod::Wtsum),
        Resolution::default(),
        &x,
    );
    close(y[0], 33.325, "wtsum");
}

#[test]
fn sugeno_prod_probor() {
    // R1 .75 * .6 = .45; R2 (.25 + .4 - .1) * .5 = .275; R3 .75; R4 .25 * .6 = .15.
    // sum w = 1.625, sum w z = 4.5 + 5.5 + 22.5 + .495 = 32.995.
    let x = [0.25, 0.6];
    let sys = sugeno(AndMethod::Prod, OrMethod::Probor, DefuzzMethod::Wtaver);
    close(
        eval(&sys, Resolution::default(), &x)[0],
        32.995 / 1.625,
        "wtaver",
    );
    // Sugeno systems do not depend on the sample count.
    close(
        eval(&sys, Resolution::Exact, &x)[0],
        32.995 / 1.625,
        "wtaver exact",
    );
}

#[test]
fn inputs_outside_their_range_are_not_clipped() {
    // a = 1.5 (range [0, 1]): hi = trimf[0 1 2] gives 0.5 there, not 1, and
    // the linear output sees 1.5. R1 0; R2 max(.5, .4) * .5 = .25; R3 .5;
    // R4 min(.5, .6) = .5 with z = 3 + 1.8 + 1 = 5.8.
    // sum w = 1.25, sum w z = 5 + 15 + 2.9 = 22.9.
    let sys = sugeno(AndMethod::Min, OrMethod::Max, DefuzzMethod::Wtaver);
    close(
        eval(&sys, Resolution::default(), &[1.5, 0.6])[0],
        22.9 / 1.25,
        "a = 1.5",
    );
    // Clipping would have given (10 + 2.88) / 1.1.
    assert!((eval(&sys, Resolution::default(), &[1.0, 0.6])[0] - 12.88 / 1.1).abs() < 1e-12);
}

#[test]
fn no_rule_firing_gives_the_middle_of_the_range() {
    // Weight 0 silences the only rule that would fire (R3, NOT hi at a = 5).
    let mut sys = sugeno(AndMethod::Min, OrMethod::Max, DefuzzMethod::Wtaver);
    sys.rules[2].weight = 0.0;
    close(
        eval(&sys, Resolution::default(), &[5.0, 5.0])[0],
        20.0,
        "Sugeno, no rule",
    );
    // With it, only R3 fires: the output is its constant.
    sys.rules[2].weight = 1.0;
    close(
        eval(&sys, Resolution::default(), &[5.0, 5.0])[0],
        30.0,
        "only R3",
    );
}

/// One input x on [0, 10] with A = trimf[0 2 4], B = trimf[2 4 6]; one output
/// y on `range` with the given terms; rules A -> `cons[0]`, B -> `cons[1]`.
fn mamdani(range: [f64; 2], terms: Vec<Term>, cons: [i32; 2]) -> FuzzySystem {
    FuzzySystem {
        name: "mamdani_test".into(),
        kind: FisKind::Mamdani,
        and_method: AndMethod::Min,
        or_method: OrMethod::Max,
        imp_method: ImpMethod::Min,
        agg_method: AggMethod::Max,
        defuzz_method: DefuzzMethod::Centroid,
        inputs: vec![Variable::new(
            "x",
            [0.0, 10.0],
            vec![
                term("A", "trimf", &[0.0, 2.0, 4.0]),
                term("B", "trimf", &[2.0, 4.0, 6.0]),
            ],
        )],
        outputs: vec![Variable::new("y", range, terms)],
        rules: vec![
            rule(&[1], &[cons[0]], 1.0, Connection::And),
            rule(&[2], &[cons[1]], 1.0, Connection::And),
        ],
    }
}

fn two_plateaus() -> FuzzySystem {
    mamdani(
        [0.0, 10.0],
        vec![
            term("P", "trapmf", &[1.0, 2.0, 3.0, 4.0]),
            term("Q", "trapmf", &[5.0, 6.0, 8.0, 9.0]),
        ],
        [1, 2],
    )
}

fn with(mut s: FuzzySystem, method: DefuzzMethod) -> FuzzySystem {
    s.defuzz_method = method;
    s
}

#[test]
fn mamdani_min_max_every_defuzzification_exact() {
    // x = 2.5: A = .75, B = .25. P clipped at .75 rises on [1, 1.75], is flat to
    // 3.25 and falls to 4 (area 1.6875, centre 2.5); Q clipped at .25: flat on
    // [5.25, 8.75] (area .9375, centre 7). Centroid (1.6875 * 2.5 + .9375 * 7) /
    // 2.625 = 115/28. Bisector: half the area, 1.3125, is reached in P's
    // plateau: .28125 by 1.75, then .75 per unit: 1.75 + 1.03125 / .75 = 3.125.
    // The height .75 is reached on [1.75, 3.25]: mom 2.5, som 1.75, lom 3.25.
    let x = [2.5];
    for (m, want) in [
        (DefuzzMethod::Centroid, 115.0 / 28.0),
        (DefuzzMethod::Bisector, 3.125),
        (DefuzzMethod::Mom, 2.5),
        (DefuzzMethod::Som, 1.75),
        (DefuzzMethod::Lom, 3.25),
    ] {
        close(
            eval(&with(two_plateaus(), m), Resolution::Exact, &x)[0],
            want,
            &format!("{m:?}"),
        );
    }
}

#[test]
fn mamdani_min_max_every_defuzzification_sampled() {
    // N = 101, samples y = 0, 0.1, ..., 10. P's samples: .1 ... .7 up to 1.7
    // (2.8 in all), .75 from 1.8 to 3.2 (15 samples, 11.25), .7 ... .1 after
    // (2.8): 16.85 about 2.5. Q's: .1, .2, then .25 from 5.3 to 8.7 (35, 8.75),
    // .2, .1: 9.35 about 7. Centroid (16.85 * 2.5 + 9.35 * 7) / 26.2.
    // Bisector: half is 13.1; the running sum passes it at 3.1 (12.55 at 3.0).
    // The maximum .75 is at 1.8 ... 3.2: mom 2.5, som 1.8, lom 3.2.
    let x = [2.5];
    for (m, want) in [
        (DefuzzMethod::Centroid, (16.85 * 2.5 + 9.35 * 7.0) / 26.2),
        (DefuzzMethod::Bisector, 3.1),
        (DefuzzMethod::Mom, 2.5),
        (DefuzzMethod::Som, 1.8),
        (DefuzzMethod::Lom, 3.2),
    ] {
        let sys = with(two_plateaus(), m);
        let y = eval(&sys, Resolution::Sampled(101), &x)[0];
        close(y, want, &format!("{m:?}"));
        close(
            y,
            reference::evalfis(&sys, &x, 101)[0],
            &format!("{m:?} vs MATLAB's definition"),
        );
    }
}

#[test]
fn prod_implication() {
    // P scaled by .75 (area 2 * .75, centre 2.5), Q by .25 (area 3 * .25,
    // centre 7): centroid (3.75 + 5.25) / 2.25 = 4. The height .75 is P's
    // plateau [2, 3]: mom 2.5, som 2, lom 3.
    let mut s = two_plateaus();
    s.imp_method = ImpMethod::Prod;
    close(eval(&s, Resolution::Exact, &[2.5])[0], 4.0, "centroid");
    close(
        eval(
            &with(s.clone(), DefuzzMethod::Mom),
            Resolution::Exact,
            &[2.5],
        )[0],
        2.5,
        "mom",
    );
    close(
        eval(
            &with(s.clone(), DefuzzMethod::Som),
            Resolution::Exact,
            &[2.5],
        )[0],
        2.0,
        "som",
    );
    close(
        eval(&with(s, DefuzzMethod::Lom), Resolution::Exact, &[2.5])[0],
        3.0,
        "lom",
    );
}

#[test]
fn sum_and_probor_aggregation() {
    // Both rules name the ramp R = trimf[0 0 10], t = 1 - y/10, at .75 and .25.
    let ramp = || {
        mamdani(
            [0.0, 10.0],
            vec![term("R", "trimf", &[0.0, 0.0, 10.0])],
            [1, 1],
        )
    };
    let x = [2.5];
    // prod + sum: .75 t + .25 t = t, the ramp's centroid 10/3.
    let mut s = ramp();
    s.imp_method = ImpMethod::Prod;
    s.agg_method = AggMethod::Sum;
    close(eval(&s, Resolution::Exact, &x)[0], 10.0 / 3.0, "prod/sum");
    // prod + probor: t - .1875 t^2. Area 10 (1/2 - .0625) = 4.375, moment
    // 100 (1/2 - .0625 - 1/3 + .046875) = 15.1041..: centroid 145/42.
    s.agg_method = AggMethod::Probor;
    close(
        eval(&s, Resolution::Exact, &x)[0],
        145.0 / 42.0,
        "prod/probor",
    );
    // min + sum: min(.75, t) + min(.25, t) is 1 up to y = 2.5, t + .25 up to
    // 7.5, then 2t: area 55/8, moment 625/24, centroid 125/33.
    let mut s = ramp();
    s.agg_method = AggMethod::Sum;
    close(eval(&s, Resolution::Exact, &x)[0], 125.0 / 33.0, "min/sum");
    // The sampled versions follow MATLAB's definition.
    for agg in [AggMethod::Sum, AggMethod::Probor] {
        for imp in [ImpMethod::Min, ImpMethod::Prod] {
            let mut s = ramp();
            s.agg_method = agg;
            s.imp_method = imp;
            let y = eval(&s, Resolution::Sampled(101), &x)[0];
            close(
                y,
                reference::evalfis(&s, &x, 101)[0],
                &format!("{agg:?}/{imp:?} sampled"),
            );
        }
    }
}

#[test]
fn som_and_lom_compare_magnitudes() {
    // Output on [-10, 10]: P = trapmf[-6 -5 -2 -1], Q = trapmf[2 3 4 5], both
    // named by A (x = 2.5: .75). Clipped plateaus [-5.25, -1.75] and [2.75, 4.25].
    // MATLAB's som/lom compare |y| (defuzz.m, fis.c): som -1.75, lom -5.25
    // (by position they would be -5.25 and 4.25). mom: (3.5 * -3.5 + 1.5 * 3.5) / 5 = -1.4.
    let sys = mamdani(
        [-10.0, 10.0],
        vec![
            term("P", "trapmf", &[-6.0, -5.0, -2.0, -1.0]),
            term("Q", "trapmf", &[2.0, 3.0, 4.0, 5.0]),
        ],
        [1, 1],
    );
    let mut sys = sys;
    sys.rules[1] = rule(&[1], &[2], 1.0, Connection::And);
    for (m, exact, sampled) in [
        (DefuzzMethod::Som, -1.75, -1.8),
        (DefuzzMethod::Lom, -5.25, -5.2),
        (DefuzzMethod::Mom, -1.4, -1.4),
    ] {
        let s = with(sys.clone(), m);
        close(
            eval(&s, Resolution::Exact, &[2.5])[0],
            exact,
            &format!("{m:?} exact"),
        );
        // N = 201: samples every 0.1; the plateaus hold -5.2 ... -1.8 and 2.8 ... 4.2.
        close(
            eval(&s, Resolution::Sampled(201), &[2.5])[0],
            sampled,
            &format!("{m:?} sampled"),
        );
    }
}

#[test]
fn not_in_a_consequent() {
    // A -> NOT P: min(.75, 1 - P). It is .75 up to 1.25, 2 - y to 2, 0 on
    // [2, 3], y - 3 to 3.75, then .75 to 10: area 6.1875, moment 34.21875,
    // centroid 365/66.
    let mut s = two_plateaus();
    s.rules[0].consequent = vec![-1];
    s.rules[1].consequent = vec![0];
    close(
        eval(&s, Resolution::Exact, &[2.5])[0],
        365.0 / 66.0,
        "NOT P",
    );
    close(
        eval(&s, Resolution::Sampled(101), &[2.5])[0],
        reference::evalfis(&s, &[2.5], 101)[0],
        "NOT P sampled",
    );
}

#[test]
fn zero_area_and_no_rule_give_the_middle_of_the_range() {
    // A term narrower than the sample spacing: N = 101 sees no area and MATLAB
    // returns the middle, 5; the exact set is a triangle centred at 3.02; with
    // N = 1001 the sample 3.02 falls on its peak.
    let s = mamdani(
        [0.0, 10.0],
        vec![term("N", "trimf", &[3.01, 3.02, 3.03])],
        [1, 1],
    );
    close(
        eval(&s, Resolution::Sampled(101), &[2.5])[0],
        5.0,
        "N = 101",
    );
    close(eval(&s, Resolution::Exact, &[2.5])[0], 3.02, "exact");
    close(
        eval(&s, Resolution::Sampled(1001), &[2.5])[0],
        3.02,
        "N = 1001",
    );
    // x = 8: neither A nor B fires.
    for res in [Resolution::Sampled(101), Resolution::Exact] {
        close(eval(&two_plateaus(), res, &[8.0])[0], 5.0, "no rule");
    }
}

#[test]
fn smooth_shapes_in_the_exact_mode() {
    // Gaussian and bell-shaped outputs go through the adaptive path; compare
    // with the independent quadrature reference.
    let mut s = mamdani(
        [0.0, 10.0],
        vec![
            term("G", "gaussmf", &[1.2, 3.0]),
            term("B", "gbellmf", &[1.5, 2.0, 7.0]),
        ],
        [1, 2],
    );
    for (imp, agg) in [
        (ImpMethod::Min, AggMethod::Max),
        (ImpMethod::Prod, AggMethod::Sum),
        (ImpMethod::Min, AggMethod::Probor),
    ] {
        s.imp_method = imp;
        s.agg_method = agg;
        for x in [2.5, 3.3, 1.0] {
            let y = eval(&s, Resolution::Exact, &[x])[0];
            let (rc, _) = reference::exact_centroid_bisector(&s, &[x], 0).unwrap();
            assert!((y - rc).abs() < 1e-9, "{imp:?}/{agg:?} at {x}: {y} vs {rc}");
        }
    }
}

#[test]
fn sample_counts() {
    // MATLAB's NumSamplePoints must exceed 1; 0 is this crate's exact mode.
    assert_eq!(Resolution::from_samples(0).unwrap(), Resolution::Exact);
    assert_eq!(
        Resolution::from_samples(101).unwrap(),
        Resolution::Sampled(101)
    );
    assert!(Resolution::from_samples(1).is_err());
    assert!(Resolution::from_samples(spw::fuzzy::MAX_SAMPLES + 1).is_err());
    for n in [0, 1] {
        let e = CompiledSystem::new(&two_plateaus(), Resolution::Sampled(n)).unwrap_err();
        assert!(e.to_string().contains("at least 2"), "{e}");
    }
    // A workspace belongs to its system.
    let a = CompiledSystem::new(&two_plateaus(), Resolution::Sampled(101)).unwrap();
    let b = CompiledSystem::new(
        &sugeno(AndMethod::Min, OrMethod::Max, DefuzzMethod::Wtaver),
        Resolution::Sampled(101),
    )
    .unwrap();
    let mut ws = b.workspace();
    let mut out = [0.0];
    assert!(a.evaluate(&[2.5], &mut out, &mut ws).is_err());
    // Wrong lengths and non-finite inputs are errors, not panics.
    let mut ws = a.workspace();
    assert!(a.evaluate(&[2.5, 1.0], &mut out, &mut ws).is_err());
    assert!(a.evaluate(&[2.5], &mut [0.0, 0.0], &mut ws).is_err());
    assert!(
        a.evaluate(&[f64::NAN], &mut out, &mut ws)
            .unwrap_err()
            .to_string()
            .contains("fuzzy input 1")
    );
}

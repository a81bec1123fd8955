//! Conformance: for every membership-function shape on the output, every
//! implication, aggregation and defuzzification method (Mamdani), and
//! constant and linear outputs with both Sugeno methods, a small system of
//! two inputs evaluated on a grid of inputs (in range and beyond it) must
//! give what the plain re-implementation of MATLAB's formulas in `support`
//! gives: sampled (101 points, MATLAB's default) to 1e-12, exact (centroid
//! and bisector) to 1e-9 of the output range.

use spw::fuzzy::{
    AggMethod, AndMethod, CompiledSystem, Connection, DefuzzMethod, FisKind, FuzzySystem,
    ImpMethod, MembershipFunction, OrMethod, Resolution, Rule, Term, Variable,
};

use super::{continuous, support};

fn mf(kind: &str, p: &[f64]) -> MembershipFunction {
    MembershipFunction::from_matlab(kind, p).unwrap()
}

/// Three terms of one shape spread over [0, 10], overlapping.
fn output_terms(kind: &str) -> Vec<Term> {
    let p: [Vec<f64>; 3] = match kind {
        "trimf" => [
            vec![-1.0, 1.5, 4.5],
            vec![2.0, 5.0, 8.0],
            vec![5.5, 8.5, 11.0],
        ],
        "trapmf" => [
            vec![-1.0, 0.0, 2.0, 4.5],
            vec![2.0, 4.0, 6.0, 8.0],
            vec![5.5, 8.0, 10.0, 11.0],
        ],
        "gaussmf" => [vec![1.2, 1.0], vec![1.5, 5.0], vec![1.0, 9.0]],
        "gauss2mf" => [
            vec![0.8, 1.0, 1.2, 2.0],
            vec![1.0, 4.5, 0.7, 5.5],
            vec![0.9, 9.0, 0.5, 8.0],
        ],
        "gbellmf" => [
            vec![1.5, 2.0, 1.0],
            vec![2.0, 3.0, 5.0],
            vec![1.2, 1.5, 9.0],
        ],
        "sigmf" => [vec![-2.0, 2.5], vec![1.5, 5.0], vec![4.0, 8.0]],
        "dsigmf" => [
            vec![3.0, 0.5, 3.0, 3.0],
            vec![2.0, 3.5, 5.0, 6.5],
            vec![6.0, 7.0, 1.5, 9.5],
        ],
        "psigmf" => [
            vec![3.0, 0.5, -3.0, 3.0],
            vec![2.0, 3.5, -5.0, 6.5],
            vec![6.0, 7.0, -1.5, 9.5],
        ],
        "zmf" => [vec![0.5, 3.5], vec![3.0, 7.0], vec![6.0, 9.5]],
        "smf" => [vec![0.5, 3.5], vec![3.0, 7.0], vec![6.0, 9.5]],
        _ => [
            vec![-1.0, 1.0, 2.0, 4.0],
            vec![2.0, 6.0, 4.0, 8.0],
            vec![6.0, 8.0, 9.0, 11.0],
        ],
    };
    p.iter()
        .enumerate()
        .map(|(k, p)| Term::new(format!("{kind}{}", k + 1), mf(kind, p)))
        .collect()
}

fn inputs() -> Vec<Variable> {
    let terms = || {
        vec![
            Term::new("low", mf("trapmf", &[-1.0, 0.0, 2.0, 6.0])),
            Term::new("mid", mf("gaussmf", &[1.8, 5.0])),
            Term::new("high", mf("trimf", &[4.0, 10.0, 10.0])),
        ]
    };
    vec![
        Variable::new("a", [0.0, 10.0], terms()),
        Variable::new("b", [0.0, 10.0], terms()),
    ]
}

fn rules() -> Vec<Rule> {
    let r = |a: i32, b: i32, out: i32, weight: f64, connection| Rule {
        antecedent: vec![a, b],
        consequent: vec![out],
        weight,
        connection,
    };
    vec![
        r(1, 1, 1, 1.0, Connection::And),
        r(2, 0, 2, 1.0, Connection::And),
        r(3, -1, 3, 0.8, Connection::And),
        r(1, 3, 2, 0.6, Connection::Or),
        r(0, 2, -3, 0.3, Connection::And),
    ]
}

/// 6 x 6 points over [-1, 11]^2: in range and beyond it on both sides.
fn grid() -> Vec<[f64; 2]> {
    let axis: Vec<f64> = (0..6)
        .map(|i| -1.0 + 12.0 * i as f64 / 5.0 + 0.013 * i as f64)
        .collect();
    axis.iter()
        .flat_map(|&a| axis.iter().map(move |&b| [a, b]))
        .collect()
}

fn mamdani(kind: &str, imp: ImpMethod, agg: AggMethod, defuzz: DefuzzMethod) -> FuzzySystem {
    FuzzySystem {
        name: format!(
            "{kind}_{}_{}_{}",
            imp.matlab_name(),
            agg.matlab_name(),
            defuzz.matlab_name()
        ),
        kind: FisKind::Mamdani,
        and_method: AndMethod::Min,
        or_method: OrMethod::Max,
        imp_method: imp,
        agg_method: agg,
        defuzz_method: defuzz,
        inputs: inputs(),
        outputs: vec![Variable::new("y", [0.0, 10.0], output_terms(kind))],
        rules: rules(),
    }
}

fn holds(sys: &FuzzySystem, exact: bool) {
    let sampled = CompiledSystem::new(sys, Resolution::Sampled(101)).unwrap();
    let exact_c = CompiledSystem::new(sys, Resolution::Exact).unwrap();
    for x in grid() {
        let y = sampled.eval(&x).unwrap()[0];
        let r = support::evalfis(sys, &x, 101)[0];
        assert!(
            (y - r).abs() <= 1e-12,
            "{} sampled at {x:?}: {y} vs {r}",
            sys.name
        );
        // Exact mode is held here for the area methods, against the
        // independent continuous reference (continuous.rs). Not for mom, som
        // and lom: these hand-made terms have sides of equal slope whose sum
        // is a plateau by formula, which the reference (a stretch is flat
        // when every rule output on it is) does not see; the random systems
        // of property.rs hold those methods.
        if exact
            && matches!(
                sys.defuzz_method,
                DefuzzMethod::Centroid | DefuzzMethod::Bisector
            )
        {
            let y = exact_c.eval(&x).unwrap()[0];
            let r = continuous::exact(sys, &x);
            assert!(
                (y - r).abs() <= 1e-9 * 10.0,
                "{} exact at {x:?}: {y} vs {r}",
                sys.name
            );
        }
    }
}

const SHAPES: [&str; 11] = [
    "trimf", "trapmf", "gaussmf", "gauss2mf", "gbellmf", "sigmf", "dsigmf", "psigmf", "zmf", "smf",
    "pimf",
];
const MAMDANI: [DefuzzMethod; 5] = [
    DefuzzMethod::Centroid,
    DefuzzMethod::Bisector,
    DefuzzMethod::Mom,
    DefuzzMethod::Som,
    DefuzzMethod::Lom,
];

fn every_method_with(kinds: &[&str]) {
    for kind in kinds {
        for imp in [ImpMethod::Min, ImpMethod::Prod] {
            for agg in [AggMethod::Max, AggMethod::Sum, AggMethod::Probor] {
                for defuzz in MAMDANI {
                    holds(&mamdani(kind, imp, agg, defuzz), true);
                }
            }
        }
    }
}

#[test]
fn piecewise_polynomial_output_shapes_with_every_method() {
    every_method_with(&["trimf", "trapmf", "zmf", "smf", "pimf"]);
}

#[test]
fn smooth_output_shapes_with_every_method() {
    every_method_with(&[
        "gaussmf", "gauss2mf", "gbellmf", "sigmf", "dsigmf", "psigmf",
    ]);
}

#[test]
fn the_shape_list_is_complete() {
    assert_eq!(SHAPES.to_vec(), spw::fuzzy::SHAPE_NAMES.to_vec());
}

#[test]
fn sugeno_constant_and_linear_with_both_methods_and_operators() {
    for defuzz in [DefuzzMethod::Wtaver, DefuzzMethod::Wtsum] {
        for (and, or) in [
            (AndMethod::Min, OrMethod::Max),
            (AndMethod::Prod, OrMethod::Probor),
        ] {
            let sys = FuzzySystem {
                name: format!("sugeno_{}_{}", defuzz.matlab_name(), and.matlab_name()),
                kind: FisKind::Sugeno,
                and_method: and,
                or_method: or,
                imp_method: ImpMethod::Prod,
                agg_method: AggMethod::Sum,
                defuzz_method: defuzz,
                inputs: inputs(),
                outputs: vec![Variable::new(
                    "y",
                    [0.0, 10.0],
                    vec![
                        Term::new("c", MembershipFunction::Constant(2.5)),
                        Term::new("l", MembershipFunction::Linear(vec![0.5, -0.25, 1.0])),
                        Term::new("z", MembershipFunction::Constant(-1.0)),
                    ],
                )],
                rules: rules()
                    .into_iter()
                    .map(|mut r| {
                        r.consequent[0] = r.consequent[0].abs();
                        r
                    })
                    .collect(),
            };
            holds(&sys, false);
        }
    }
}

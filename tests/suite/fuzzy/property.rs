//! Exact mode (`samples = 0`) on random Mamdani systems. The systems use
//! every membership-function shape, every AND, OR, implication, aggregation
//! and defuzzification method, NOT terms, weights, near-equal clip levels
//! (two rules firing at levels 1e-12 to 1e-3 apart), plateaus (trapmf,
//! gauss2mf, zmf, smf, pimf, clipped tops) and touching supports.
//!
//! Every method is held against `continuous`, a reference that shares no
//! code with the engine (MATLAB's formulas written again, the aggregate
//! folded pointwise, its non-smooth points found from the term parameters
//! and by a sign scan, adaptive Simpson): the centroid within 1e-10 of the
//! range; the bisector within 1e-10 of the range, or, where the aggregate
//! is nearly zero at it (the point is then fixed only through its area),
//! with the area to its left equal to half the total to 1e-12 of it; mom,
//! som and lom within 1e-10 of the range of the maximum set located from
//! the terms' parameters (plateaus where every rule output is constant by
//! its formula, analytic and located peaks; docs/fuzzy.md, "Exact").
//! 300 systems each by default; `SPW_FUZZY_COUNT=10000` runs more, and
//! `SPW_FUZZY_DUMP=DIR` writes each failing system as a .fis file. The
//! summary line of each test gives the largest error and the mean and
//! slowest exact evaluation (exact mode must have bounded work).

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use spw::fuzzy::{
    AggMethod, AndMethod, CompiledSystem, Connection, DefuzzMethod, FisKind, FuzzySystem,
    ImpMethod, MembershipFunction, OrMethod, Resolution, Rule, Term, Variable, write_fis,
};

use super::continuous;

fn shape(rng: &mut ChaCha8Rng, lo: f64, hi: f64, neighbour: Option<f64>) -> MembershipFunction {
    let w = hi - lo;
    let pos = |rng: &mut ChaCha8Rng| lo - 0.15 * w + 1.3 * w * rng.random::<f64>();
    let width = |rng: &mut ChaCha8Rng| w * (0.03 + 0.4 * rng.random::<f64>());
    let sorted = |rng: &mut ChaCha8Rng, n: usize| {
        let mut v: Vec<f64> = (0..n).map(|_| pos(rng)).collect();
        v.sort_by(f64::total_cmp);
        v
    };
    let kind = rng.random_range(0..11);
    let (name, p): (&str, Vec<f64>) = match kind {
        0 => {
            let mut v = sorted(rng, 3);
            if let Some(c) = neighbour {
                // Touching supports: this triangle starts where the last one ended.
                v = vec![c, c + width(rng), c + 2.0 * width(rng)];
                v.sort_by(f64::total_cmp);
            }
            if rng.random_bool(0.1) {
                v[1] = v[0]; // a vertical side
            }
            ("trimf", v)
        }
        1 => {
            let mut v = sorted(rng, 4);
            if rng.random_bool(0.15) {
                v.swap(1, 2); // b > c: a triangle lower than 1
            }
            ("trapmf", v)
        }
        2 => ("gaussmf", vec![width(rng), pos(rng)]),
        3 => {
            let (c1, c2) = (pos(rng), pos(rng));
            ("gauss2mf", vec![width(rng), c1, width(rng), c2])
        }
        4 => (
            "gbellmf",
            vec![width(rng), 0.5 + 3.5 * rng.random::<f64>(), pos(rng)],
        ),
        5 => {
            let a = (2.0 + 30.0 * rng.random::<f64>()) / w;
            (
                "sigmf",
                vec![if rng.random_bool(0.5) { a } else { -a }, pos(rng)],
            )
        }
        6 => {
            let v = sorted(rng, 2);
            let (a1, a2) = (
                (2.0 + 30.0 * rng.random::<f64>()) / w,
                (2.0 + 30.0 * rng.random::<f64>()) / w,
            );
            ("dsigmf", vec![a1, v[0], a2, v[1]])
        }
        7 => {
            let v = sorted(rng, 2);
            let (a1, a2) = (
                (2.0 + 30.0 * rng.random::<f64>()) / w,
                (2.0 + 30.0 * rng.random::<f64>()) / w,
            );
            ("psigmf", vec![a1, v[0], -a2, v[1]])
        }
        8 => ("zmf", sorted(rng, 2)),
        9 => {
            let mut v = sorted(rng, 2);
            if rng.random_bool(0.1) {
                v.reverse(); // a >= b: a step
            }
            ("smf", v)
        }
        _ => {
            let mut v = sorted(rng, 4);
            if rng.random_bool(0.3) {
                v.swap(1, 2); // overlapping shoulders
            }
            ("pimf", v)
        }
    };
    MembershipFunction::from_matlab(name, &p).unwrap()
}

fn variable(rng: &mut ChaCha8Rng, name: &str, n: usize, input: bool) -> Variable {
    let lo = -10.0 + 10.0 * rng.random::<f64>();
    let hi = lo + 1.0 + 20.0 * rng.random::<f64>();
    let mut terms = Vec::new();
    let mut last_end = None;
    for k in 0..n {
        let touching = if rng.random_bool(0.2) { last_end } else { None };
        let mf = if input {
            // Inputs: shapes whose degree is easy to vary; plateaus of 1 included.
            match rng.random_range(0..3) {
                0 => shape(rng, lo, hi, None),
                1 => {
                    let mut v: Vec<f64> = (0..4)
                        .map(|_| lo + (hi - lo) * rng.random::<f64>())
                        .collect();
                    v.sort_by(f64::total_cmp);
                    MembershipFunction::from_matlab("trapmf", &v).unwrap()
                }
                _ => MembershipFunction::from_matlab(
                    "gaussmf",
                    &[
                        0.1 * (hi - lo) + 0.3 * (hi - lo) * rng.random::<f64>(),
                        lo + (hi - lo) * rng.random::<f64>(),
                    ],
                )
                .unwrap(),
            }
        } else {
            shape(rng, lo, hi, touching)
        };
        if let MembershipFunction::Shape(s) = &mf {
            last_end = s.params().last().copied();
        }
        terms.push(Term::new(format!("t{}", k + 1), mf));
    }
    Variable::new(name, [lo, hi], terms)
}

/// A random Mamdani system with `defuzz`, and an input vector for it.
fn system(rng: &mut ChaCha8Rng, defuzz: DefuzzMethod) -> (FuzzySystem, Vec<f64>) {
    let ni = rng.random_range(1..=2);
    let inputs: Vec<Variable> = (0..ni)
        .map(|i| {
            let n = rng.random_range(2..=3);
            variable(rng, &format!("in{}", i + 1), n, true)
        })
        .collect();
    let n_out = rng.random_range(2..=5);
    let outputs = vec![variable(rng, "out", n_out, false)];
    let nr = rng.random_range(2..=6);
    let mut rules: Vec<Rule> = Vec::new();
    for r in 0..nr {
        let near_equal = r > 0 && rng.random_bool(0.3);
        let rule = if near_equal {
            // The same premise as an earlier rule, another consequent, and a
            // weight a hair lower: two clip levels nearly equal.
            let base = rules[rng.random_range(0..rules.len())].clone();
            let eps = [0.0, 1e-12, 1e-9, 1e-6, 1e-3][rng.random_range(0..5)];
            Rule {
                consequent: vec![rng.random_range(1..=outputs[0].terms.len() as i32)],
                weight: base.weight * (1.0 - eps),
                ..base
            }
        } else {
            let mut antecedent: Vec<i32> = inputs
                .iter()
                .map(|v| {
                    let n = v.terms.len() as i32;
                    match rng.random_range(0..10) {
                        0 => 0,
                        1 => -rng.random_range(1..=n),
                        _ => rng.random_range(1..=n),
                    }
                })
                .collect();
            if antecedent.iter().all(|&k| k == 0) {
                antecedent[0] = 1;
            }
            let n = outputs[0].terms.len() as i32;
            let k = rng.random_range(1..=n);
            Rule {
                antecedent,
                consequent: vec![if rng.random_bool(0.1) { -k } else { k }],
                weight: if rng.random_bool(0.6) {
                    1.0
                } else {
                    0.2 + 0.8 * rng.random::<f64>()
                },
                connection: if rng.random_bool(0.7) {
                    Connection::And
                } else {
                    Connection::Or
                },
            }
        };
        rules.push(rule);
    }
    let x: Vec<f64> = inputs
        .iter()
        .map(|v| v.range[0] + (v.range[1] - v.range[0]) * rng.random::<f64>())
        .collect();
    let sys = FuzzySystem {
        name: "random".into(),
        kind: FisKind::Mamdani,
        and_method: if rng.random_bool(0.5) {
            AndMethod::Min
        } else {
            AndMethod::Prod
        },
        or_method: if rng.random_bool(0.5) {
            OrMethod::Max
        } else {
            OrMethod::Probor
        },
        imp_method: if rng.random_bool(0.6) {
            ImpMethod::Min
        } else {
            ImpMethod::Prod
        },
        agg_method: [
            AggMethod::Max,
            AggMethod::Max,
            AggMethod::Sum,
            AggMethod::Probor,
        ][rng.random_range(0..4)],
        defuzz_method: defuzz,
        inputs,
        outputs,
        rules,
    };
    (sys, x)
}

/// The continuous reference for centroid and bisector: the value and the
/// error allowed, as a fraction of the output range.
fn reference(sys: &FuzzySystem, x: &[f64], y: f64) -> (f64, f64) {
    let w = continuous::firing(sys, x);
    let [lo, hi] = sys.outputs[0].range;
    if w.iter().sum::<f64>() == 0.0 {
        return ((lo + hi) / 2.0, 0.0);
    }
    let agg = continuous::Aggregate::new(sys, 0, &w);
    let Some(m) = continuous::moments(&agg) else {
        return ((lo + hi) / 2.0, 0.0);
    };
    match sys.defuzz_method {
        DefuzzMethod::Centroid => (m.centroid, CENTROID_TOL),
        DefuzzMethod::Bisector => {
            // Where the aggregate is (nearly) zero at the bisector, the point is
            // fixed only through its area: accept an engine value whose area to
            // the left is half the total to 1e-12 of it.
            let err = (continuous::area_to(&agg, y) - m.area / 2.0).abs() / m.area;
            if err <= 1e-12 {
                (y, 0.0)
            } else {
                (m.bisector, BISECTOR_TOL)
            }
        }
        method => {
            let set = agg.max_set();
            if set.flat_to_rounding {
                return (f64::NAN, f64::INFINITY);
            }
            let r = continuous::of_max_set(&set, method.matlab_name()).unwrap_or((lo + hi) / 2.0);
            (
                r,
                if set.numeric {
                    NUMERIC_MAX_TOL
                } else {
                    MAX_TOL
                },
            )
        }
    }
}

/// Centroid and bisector: exact mode within these fractions of the range of
/// the independent reference (`continuous`).
const CENTROID_TOL: f64 = 1e-10;
const BISECTOR_TOL: f64 = 1e-10;
/// mom, som and lom: the maximum set's ends are level crossings and
/// crossings of two rule outputs, located by both to rounding.
const MAX_TOL: f64 = 1e-10;
/// mom, som and lom where the maximum is a smooth sum's or probor's, found
/// numerically by both (33-point scan, golden section and a central
/// difference in the engine; 64-point scan and five- and three-point
/// slopes here): each places it to about 1e-9 of the range (largest
/// difference seen 1.2e-9; mpmath sided with the engine where checked).
const NUMERIC_MAX_TOL: f64 = 1e-8;

/// `count` random systems from `seed`, cycling over `methods`.
fn check(seed: u64, count: usize, methods: &[DefuzzMethod]) {
    let count = std::env::var("SPW_FUZZY_COUNT")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(count);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut worst = (0.0, String::new());
    let mut failures = 0;
    let mut flat = 0;
    // Timing: exact mode must have bounded work, so the slowest evaluation
    // is reported beside the mean (wall clock, on a shared machine).
    let (mut engine_total, mut reference_total, mut slowest) = (0.0, 0.0, (0.0, 0));
    // SPW_FUZZY_ONLY=N checks system N alone (and prints it and its maximum set).
    let only: Option<usize> = std::env::var("SPW_FUZZY_ONLY")
        .ok()
        .and_then(|v| v.parse().ok());
    for n in 0..count {
        let (sys, x) = system(&mut rng, methods[n % methods.len()]);
        if let Some(only) = only {
            if only != n {
                continue;
            }
            eprintln!("system {n} at {x:?}\n{}", write_fis(&sys));
            let w = continuous::firing(&sys, &x);
            let agg = continuous::Aggregate::new(&sys, 0, &w);
            eprintln!("firing {w:?}\nreference {:?}", agg.max_set());
        }
        let c = CompiledSystem::new(&sys, Resolution::Exact).unwrap();
        let t0 = std::time::Instant::now();
        let y = c.eval(&x).unwrap()[0];
        let te = t0.elapsed().as_secs_f64();
        engine_total += te;
        if te > slowest.0 {
            slowest = (te, n);
        }
        let t1 = std::time::Instant::now();
        let (r, tol) = std::panic::catch_unwind(|| reference(&sys, &x, y))
            .unwrap_or_else(|_| panic!("system {n} at {x:?}:\n{}", write_fis(&sys)));
        reference_total += t1.elapsed().as_secs_f64();
        if tol == f64::INFINITY {
            // The maximum set is fixed by rounding (continuous::MaxSet::flat_to_rounding):
            // counted, not compared.
            flat += 1;
            continue;
        }
        let w = sys.outputs[0].range[1] - sys.outputs[0].range[0];
        let err = (y - r).abs() / w;
        if err.is_nan() || err > tol {
            failures += 1;
            if let Ok(dir) = std::env::var("SPW_FUZZY_DUMP") {
                let _ = std::fs::create_dir_all(&dir);
                let _ = std::fs::write(
                    format!("{dir}/s{seed}_{n}.fis"),
                    format!(
                        "% at {x:?}: exact {y}, reference {r}, err {err:e}\n{}",
                        write_fis(&sys)
                    ),
                );
            }
            eprintln!("FAIL seed {seed} system {n} err {err:.3e} exact {y} ref {r}");
        }
        if err.is_nan() || err > worst.0 {
            worst = (
                err,
                format!(
                    "system {n} at {x:?}: exact {y}, reference {r}\n{}",
                    write_fis(&sys)
                ),
            );
        }
    }
    eprintln!(
        "seed {seed}: {failures} of {count} failed ({flat} not compared: flat to rounding); \
         largest error {:.3e}; exact evaluation {:.1} us mean, slowest {:.1} us (system {}); \
         reference {:.1} ms mean",
        worst.0,
        1e6 * engine_total / count as f64,
        1e6 * slowest.0,
        slowest.1,
        1e3 * reference_total / count as f64,
    );
    assert!(
        failures == 0,
        "{failures} of {count} systems off by more than the tolerance; the largest error, {:.3e}, in {}",
        worst.0,
        worst.1
    );
}

#[test]
fn exact_centroid_on_random_systems() {
    check(1, 300, &[DefuzzMethod::Centroid]);
}

#[test]
fn exact_bisector_on_random_systems() {
    check(2, 300, &[DefuzzMethod::Bisector]);
}

#[test]
fn exact_mom_on_random_systems() {
    check(3, 300, &[DefuzzMethod::Mom]);
}

#[test]
fn exact_som_and_lom_on_random_systems() {
    check(4, 300, &[DefuzzMethod::Som, DefuzzMethod::Lom]);
}

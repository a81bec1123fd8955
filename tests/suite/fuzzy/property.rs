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
//! its formula, analytic and located peaks; docs/fuzzy.md, "Exact"), 1e-9
//! where a smooth sum's maximum is located by the sign of its derivative.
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

thread_local! {
    /// Why a system was counted and not compared, while [`reference`] gives
    /// an infinite tolerance (per thread: the tests run in parallel).
    static REASON: std::cell::Cell<&'static str> = const { std::cell::Cell::new("") };
}

/// The continuous reference: the value and the error allowed, as a fraction
/// of the output range; an infinite tolerance where rounding decides the
/// answer (the reason in [`REASON`]).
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
            let span = lo.max(hi) - lo.min(hi);
            if set.flat_to_rounding {
                REASON.set(set.rounding_reason);
                return (f64::NAN, f64::INFINITY);
            }
            if method == DefuzzMethod::Mom && set.mom_rounding > MAX_TOL * span {
                REASON.set("short plateaus whose ends' rounding moves mom");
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
/// numerically by both (a 33-point scan, golden section and bisection on
/// the sign of the derivative in the engine; a 64-point scan and bisection
/// on the sign of the derivative here, `continuous::mf_slope`, written
/// again from the formulas): the 1e-9 of the range (largest
/// difference seen at 10,000 systems 2.3e-10). Before both used the
/// derivative, differences of values placed maxima to only about 1e-8.
const NUMERIC_MAX_TOL: f64 = 1e-9;

/// Writes a failing system to `SPW_FUZZY_DUMP/s{seed}_{n}.fis` when set.
fn dump(seed: u64, n: usize, x: &[f64], y: f64, r: f64, err: f64, sys: &FuzzySystem) {
    if let Ok(dir) = std::env::var("SPW_FUZZY_DUMP") {
        let _ = std::fs::create_dir_all(&dir);
        let _ = std::fs::write(
            format!("{dir}/s{seed}_{n}.fis"),
            format!(
                "% at {x:?}: exact {y}, reference {r}, err {err:e}\n{}",
                write_fis(sys)
            ),
        );
    }
}

/// `count` random systems from `seed`, cycling over `methods`.
fn check(seed: u64, count: usize, methods: &[DefuzzMethod]) {
    let count = std::env::var("SPW_FUZZY_COUNT")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(count);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut worst = (0.0, String::new());
    let mut worst_at = 0;
    let mut failures = 0;
    let mut flat = 0;
    // Timing: exact mode must have bounded work, so the slowest evaluation
    // is reported beside the mean (wall clock, on a shared machine).
    let (mut engine_total, mut reference_total, mut slowest) = (0.0, 0.0, (0.0, 0));
    // SPW_FUZZY_ONLY=N checks system N alone (and prints it and its maximum set).
    let only: Option<usize> = std::env::var("SPW_FUZZY_ONLY")
        .ok()
        .and_then(|v| v.parse().ok());
    // SPW_FUZZY_PROGRESS=1 prints each system's index and the time its
    // engine and reference evaluations took (run with --nocapture), so that a
    // slow system can be found while the run is going.
    let progress = std::env::var_os("SPW_FUZZY_PROGRESS").is_some();
    let start = std::time::Instant::now();
    let mut reference_failures = 0;
    let mut reasons: std::collections::BTreeMap<&str, usize> = Default::default();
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
        // A reference that fails (its quadrature budget spent,
        // continuous::SIMPSON_BUDGET) is a failure of this test, reported
        // with the system's seed and index and written out; the run goes on
        // so that one run finds them all.
        let outcome = std::panic::catch_unwind(|| reference(&sys, &x, y));
        let tr = t1.elapsed().as_secs_f64();
        reference_total += tr;
        if progress {
            eprintln!(
                "seed {seed} system {n}: engine {:.1} us, reference {:.1} ms, {:.0} s in",
                1e6 * te,
                1e3 * tr,
                start.elapsed().as_secs_f64()
            );
        }
        let Ok((r, tol)) = outcome else {
            reference_failures += 1;
            failures += 1;
            dump(seed, n, &x, y, f64::NAN, f64::NAN, &sys);
            eprintln!(
                "FAIL seed {seed} system {n}: the reference failed at {x:?}\n{}",
                write_fis(&sys)
            );
            continue;
        };
        if tol == f64::INFINITY {
            // The maximum set is fixed by rounding (continuous::MaxSet::flat_to_rounding,
            // mom_rounding): counted by reason, not compared.
            flat += 1;
            *reasons.entry(REASON.get()).or_default() += 1;
            continue;
        }
        let w = sys.outputs[0].range[1] - sys.outputs[0].range[0];
        let err = (y - r).abs() / w;
        if err.is_nan() || err > tol {
            failures += 1;
            dump(seed, n, &x, y, r, err, &sys);
            eprintln!("FAIL seed {seed} system {n} err {err:.3e} exact {y} ref {r}");
        }
        if err.is_nan() || err > worst.0 {
            worst_at = n;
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
        "seed {seed}: {failures} of {count} failed ({reference_failures} of them in the reference; \
         {flat} not compared, decided by rounding: {reasons:?}); \
         largest error {:.3e} (system {worst_at}); \
         exact evaluation {:.1} us mean, slowest {:.1} us (system {}); \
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

/// One system the 10,000-system runs turned up, read from `cases/`: exact
/// mode against the reference, with the tolerance of its method.
/// Exact mode's value, which it returns.
fn regression(fis: &str, x: &[f64]) -> f64 {
    let sys = spw::fuzzy::read_fis(fis).unwrap();
    let y = CompiledSystem::new(&sys, Resolution::Exact)
        .unwrap()
        .eval(x)
        .unwrap()[0];
    let (r, tol) = reference(&sys, x, y);
    let w = sys.outputs[0].range[1] - sys.outputs[0].range[0];
    let err = (y - r).abs() / w;
    assert!(err <= tol, "exact {y}, reference {r}: {err:e} > {tol:e}");
    y
}

/// A NOT zmf summed with a clipped pimf, both rules firing at 1.6e-4 (seed
/// 2, system 3576): the reference's rounding floor was `eps` times the
/// level, below the rounding of `1 - zmf` (`eps` whatever the level), and
/// its Simpson rule spent its whole budget (before the budget: hung for
/// hours) instead of accepting the stretch.
#[test]
fn reference_floor_of_a_not_term_below_its_level() {
    regression(
        include_str!("cases/not_zmf_below_its_level_bisector.fis"),
        &[2.4484348271105825, -7.767754216922421],
    );
}

/// The same floor with a dsigmf (the difference of two sigmoids near 1)
/// under min implication at levels below 1 (seed 1, system 624, centroid).
#[test]
fn reference_floor_of_a_dsigmf_below_its_level() {
    regression(
        include_str!("cases/dsigmf_below_its_level_centroid.fis"),
        &[11.84200331585472],
    );
}

/// Every system in `cases/` (and, with `SPW_FUZZY_RECHECK=DIR`, the
/// systems a run wrote out there, `SPW_FUZZY_DUMP`) against the reference
/// at the input on its first line: `SPW_FUZZY_RECHECK=DIR cargo test
/// --release --test suite recheck -- --nocapture` prints each one's error
/// and tolerance, or why it is not compared, and fails if any is over.
#[test]
fn recheck_cases() {
    let dir = std::env::var("SPW_FUZZY_RECHECK").unwrap_or_else(|_| {
        concat!(env!("CARGO_MANIFEST_DIR"), "/tests/suite/fuzzy/cases").to_string()
    });
    let mut names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "fis"))
        .collect();
    names.sort();
    let mut over = 0;
    for path in names {
        let text = std::fs::read_to_string(&path).unwrap();
        let first = text.lines().next().unwrap();
        let x: Vec<f64> = first[first.find('[').unwrap() + 1..first.find(']').unwrap()]
            .split(',')
            .map(|v| v.trim().parse().unwrap())
            .collect();
        let sys = spw::fuzzy::read_fis(&text).unwrap();
        let y = CompiledSystem::new(&sys, Resolution::Exact)
            .unwrap()
            .eval(&x)
            .unwrap()[0];
        let w = sys.outputs[0].range[1] - sys.outputs[0].range[0];
        match std::panic::catch_unwind(|| reference(&sys, &x, y)) {
            Ok((r, tol)) => {
                let err = (y - r).abs() / w;
                let verdict = if tol == f64::INFINITY {
                    REASON.get()
                } else if err <= tol {
                    "ok"
                } else {
                    over += 1;
                    if std::env::var_os("SPW_FUZZY_VERBOSE").is_some() {
                        let w = continuous::firing(&sys, &x);
                        let agg = continuous::Aggregate::new(&sys, 0, &w);
                        eprintln!("firing {w:?}\nreference {:?}", agg.max_set());
                    }
                    "OVER"
                };
                eprintln!(
                    "{}: {verdict} err {err:.3e} exact {y} ref {r}",
                    path.display()
                );
            }
            Err(_) => {
                over += 1;
                eprintln!("{}: REFERENCE FAILED", path.display());
            }
        }
    }
    assert_eq!(over, 0, "{over} systems over their tolerance");
}

/// mom where the maximum is the peak of a dsigmf at a cell bound and the
/// stretch beside it is short (0.0096): the maximiser's golden section,
/// comparing values equal to rounding, stopped 3e-8 inside, and that point
/// counted beside the bound (a guard 1e-6 of the stretch long missed it):
/// 1.3e-9 of the range off. Points closer than 1e-7 of the range are now
/// one maximum, placed exactly where the two are equal to rounding.
#[test]
fn exact_mom_counted_a_second_point_beside_a_short_stretch_end() {
    regression(
        include_str!("cases/mom_second_point_beside_a_short_stretch_end.fis"),
        &[7.757407694398403, -4.675205065853405],
    );
}

/// mom where another term's tail moves the maximum of a probor 1.3e-6 off
/// a gaussmf's centre (a cell bound): the centre reaches the height within
/// `TIE H`, and the guard that dropped a maximum near a reaching end kept
/// the centre instead of the maximum (8e-8 of the range).
#[test]
fn exact_mom_took_a_gaussmf_centre_for_the_maximum_beside_it() {
    regression(
        include_str!("cases/mom_maximum_a_hair_from_a_gaussmf_centre.fis"),
        &[-3.377045081648286],
    );
}

/// The reference: the supremum of a sum at the step of an smf with
/// `a >= b` under NOT is the step (approached, not reached); its stencils
/// read the aggregate at the step itself and placed a maximum 3.8e-6
/// inside (2.7e-7 of the range).
#[test]
fn reference_supremum_at_a_step_under_not() {
    regression(
        include_str!("cases/mom_supremum_at_a_step_under_not.fis"),
        &[-2.242202779433062, -4.645533225983645],
    );
}

/// The reference: beside a gbellmf's cusp (b < 1) its five-point stencil
/// placed the maximum 1.3e-7 off; mpmath puts it at -0.592040555288361,
/// exact mode at -0.5920405553100101.
#[test]
fn reference_maximum_beside_a_gbellmf_cusp() {
    let fis = include_str!("cases/som_maximum_beside_a_gbellmf_cusp.fis");
    let y = regression(fis, &[-0.48763659586448904]);
    assert!((y - -0.592_040_555_288_361).abs() < 1e-10, "{y}");
}

/// mom of a probor whose maximum lies 1.6e-3 beside the flat top of a
/// gbellmf (b = 2.1, where the third derivative is 1,500 times the second):
/// exact mode placed it by the sign of a central difference (h = 6.6e-6),
/// whose truncation moved it 1e-8 (3.8e-9 of the range); by the sign of the
/// derivative now. mpmath (50 digits, the root of the aggregate's
/// derivative) puts it at -5.61570255885080339.
#[test]
fn exact_mom_placed_a_maximum_beside_a_gbellmf_flat_top_by_a_central_difference() {
    let fis = include_str!("cases/mom_maximum_beside_a_gbellmf_flat_top.fis");
    let x = [-3.859705299672833, -4.865544173803469];
    let y = regression(fis, &x);
    assert!((y - -5.615_702_558_850_804).abs() < 1e-13, "{y}");
}

/// lom of a probor whose maximum lies 3.2e-5 beside a stretch end where a
/// trimf starts at a gbellmf's centre: the slope at the end itself is 0 by
/// both formulas, so a bracket that reached the end did not see the slope
/// change sign, and the central difference placed the maximum 3.5e-9 off
/// (2.3e-10 of the range). mpmath: 0.79159906286573956.
#[test]
fn exact_lom_left_a_maximum_beside_a_flat_stretch_end_to_a_central_difference() {
    let fis = include_str!("cases/lom_maximum_beside_a_stretch_end_where_the_slope_is_zero.fis");
    let x = [1.8351801002279782, 5.585672032317212];
    let y = regression(fis, &x);
    assert!((y - 0.791_599_062_865_739_6).abs() < 1e-13, "{y}");
}

/// mom of a sum rising into the step of an smf with `a >= b` (the NOT of
/// it weighs more than it): the supremum is approached from the left of
/// the step at `(a + b) / 2` and not reached, so mom is the step. The
/// maximiser's golden section stopped 6e-10 short of it (2.9e-11 of the
/// range); a stretch still rising into its end now has its maximum there.
#[test]
fn exact_mom_stopped_short_of_a_supremum_at_a_step() {
    let fis = include_str!("cases/mom_supremum_at_a_step_smf_in_a_sum.fis");
    let x = [-4.347991988093608];
    let y = regression(fis, &x);
    assert_eq!(y, (13.08437396472681 + 6.856961059024494) / 2.0);
}

/// lom where a pimf's zmf foot crosses its clip level of 1.7e-18: the
/// plateau ends at `b - (b - a) sqrt(level / 2)`, 7.757493968016591033
/// (mpmath). Solved after shifting the piece to the cell's start, the level
/// was lost against the piece's value there and the crossing fell on the
/// vertex `b`, 4e-10 away (2.6e-11 of the range); pieces in vertex form
/// are solved about the vertex now.
#[test]
fn exact_lom_lost_a_level_of_1e_18_against_a_zmf_piece() {
    let fis = include_str!("cases/lom_zmf_foot_clipped_at_a_level_of_1e-18.fis");
    let x = [3.6373702431121675];
    let y = regression(fis, &x);
    assert!((y - 7.757_493_968_016_591).abs() < 4e-15, "{y}");
}

/// A gaussmf clipped at `1 - 2^-53`, one unit below its peak: where its
/// plateau (1.5e-8 wide) ends is decided by the rounding of `exp` near 1,
/// and the reference counts the system without comparing it; the plateau
/// is symmetric about the centre, so mom is the centre, which exact mode
/// gives.
#[test]
fn a_plateau_placed_by_rounding_is_counted_not_compared() {
    let fis = include_str!("cases/mom_gaussmf_clipped_one_unit_below_its_peak.fis");
    let x = [1.5890845187230855, 3.6356309766846477];
    let sys = spw::fuzzy::read_fis(fis).unwrap();
    let y = CompiledSystem::new(&sys, Resolution::Exact)
        .unwrap()
        .eval(&x)
        .unwrap()[0];
    let (_, tol) = reference(&sys, &x, y);
    assert_eq!(tol, f64::INFINITY);
    assert_eq!(REASON.get(), "a plateau end placed by rounding");
    assert!((y - -3.605944217464918).abs() < 1e-12, "{y}");
}

/// The reference's slopes (`continuous::mf_slope`, written by hand from
/// the formulas) against central differences of the formulas themselves,
/// for every shape at random points away from kinks: the reference places
/// smooth maxima of mom, som and lom by the sign of these slopes.
#[test]
fn reference_slopes_are_the_formulas_derivatives() {
    let mut rng = ChaCha8Rng::seed_from_u64(77);
    let (lo, hi) = (-2.0, 3.0);
    let h = 1e-6 * (hi - lo);
    let mut compared = [0usize; 11];
    for _ in 0..20_000 {
        let mf = shape(&mut rng, lo, hi, None);
        let (name, p) = (mf.type_name(), mf.params());
        let x = lo + (hi - lo) * rng.random::<f64>();
        let f = |t: f64| continuous::mf(name, &p, t);
        // Beside a kink the one-sided differences part by far more than
        // the curvature (at most about 50 here) moves them over h.
        let (l, r) = ((f(x) - f(x - h)) / h, (f(x + h) - f(x)) / h);
        if (l - r).abs() > 1e-3 * (1.0 + l.abs().max(r.abs())) {
            continue;
        }
        let c = (f(x + h) - f(x - h)) / (2.0 * h);
        let d = continuous::mf_slope(name, &p, x);
        assert!(
            (c - d).abs() <= 1e-6 * (1.0 + d.abs()),
            "{name} {p:?} at {x}: slope {d}, central difference {c}"
        );
        let names = [
            "trimf", "trapmf", "gaussmf", "gauss2mf", "gbellmf", "sigmf", "dsigmf", "psigmf",
            "zmf", "smf", "pimf",
        ];
        compared[names.iter().position(|n| *n == name).unwrap()] += 1;
    }
    assert!(compared.iter().all(|&n| n > 500), "{compared:?}");
}

/// The aggregate's slope (`continuous::Aggregate::slope`: the fold of
/// `Aggregate::at` differentiated, sum and probor under min and product
/// implication) against central differences of the aggregate on random
/// systems, at points where it is smooth.
#[test]
fn reference_aggregate_slope_is_its_derivative() {
    let mut rng = ChaCha8Rng::seed_from_u64(78);
    let mut compared = 0;
    for n in 0..3000 {
        let (sys, x) = system(&mut rng, DefuzzMethod::Mom);
        let w = continuous::firing(&sys, &x);
        let agg = continuous::Aggregate::new(&sys, 0, &w);
        let (lo, hi) = (agg.lo, agg.hi);
        let h = 1e-6 * (hi - lo);
        for _ in 0..4 {
            let y = lo + 2.0 * h + (hi - lo - 4.0 * h) * rng.random::<f64>();
            let f = |t: f64| agg.at(t);
            let (l, r) = ((f(y) - f(y - h)) / h, (f(y + h) - f(y)) / h);
            if (l - r).abs() > 1e-3 * (1.0 + l.abs().max(r.abs())) {
                continue;
            }
            let c = (f(y + h) - f(y - h)) / (2.0 * h);
            let d = agg.slope(y);
            assert!(
                (c - d).abs() <= 1e-5 * (1.0 + d.abs()),
                "system {n} at {x:?}, y = {y}: slope {d}, central difference {c}\n{}",
                write_fis(&sys)
            );
            compared += 1;
        }
    }
    assert!(compared > 8000, "{compared}");
}

//! Fuzzy evaluation allocates nothing: a counting global allocator watches
//! thousands of evaluations (sampled and exact, Mamdani with polynomial and
//! smooth shapes, every aggregation, Sugeno) after the workspace is made.

use crate::counting_allocator::allocations_during as allocations;

use spw::fuzzy::{
    AggMethod, CompiledSystem, DefuzzMethod, FuzzySystem, ImpMethod, Resolution,
    default_self_tuning, read_fis,
};

const TIPPER: &str = "[System]\nName='tipper'\nType='mamdani'\nNumInputs=2\nNumOutputs=1\n\
NumRules=3\nAndMethod='min'\nOrMethod='max'\nImpMethod='min'\nAggMethod='max'\n\
DefuzzMethod='centroid'\n[Input1]\nName='service'\nRange=[0 10]\nNumMFs=3\n\
MF1='poor':'gaussmf',[1.5 0]\nMF2='good':'gaussmf',[1.5 5]\nMF3='excellent':'gaussmf',[1.5 10]\n\
[Input2]\nName='food'\nRange=[0 10]\nNumMFs=2\nMF1='rancid':'trapmf',[0 0 1 3]\n\
MF2='delicious':'trapmf',[7 9 10 10]\n[Output1]\nName='tip'\nRange=[0 30]\nNumMFs=3\n\
MF1='cheap':'gaussmf',[2 5]\nMF2='average':'gbellmf',[3 2 15]\nMF3='generous':'trimf',[20 25 30]\n\
[Rules]\n1 1, 1 (1) : 2\n2 0, 2 (1) : 1\n3 2, -3 (0.5) : 2\n";

const SUGENO: &str = "[System]\nName='s'\nType='sugeno'\nNumInputs=2\nNumOutputs=1\nNumRules=2\n\
AndMethod='prod'\nOrMethod='probor'\nImpMethod='prod'\nAggMethod='sum'\nDefuzzMethod='wtaver'\n\
[Input1]\nName='a'\nRange=[0 1]\nNumMFs=1\nMF1='hi':'smf',[0 1]\n[Input2]\nName='b'\nRange=[0 1]\n\
NumMFs=1\nMF1='hi':'sigmf',[5 0.5]\n[Output1]\nName='z'\nRange=[0 10]\nNumMFs=2\n\
MF1='c':'constant',[3]\nMF2='l':'linear',[1 2 0.5]\n[Rules]\n1 1, 1 (1) : 1\n-1 0, 2 (1) : 2\n";

fn example(name: &str) -> FuzzySystem {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fis")
        .join(name);
    read_fis(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn systems() -> Vec<(String, FuzzySystem)> {
    let mut v = vec![
        ("default".to_string(), default_self_tuning()),
        ("tipper".to_string(), read_fis(TIPPER).unwrap()),
        ("sugeno".to_string(), read_fis(SUGENO).unwrap()),
        // Smooth clipped sets crossing each other: the mixed envelope of exact mode.
        ("mam21".to_string(), example("mam21.fis")),
        ("mom3".to_string(), example("mom3.fis")),
    ];
    for (imp, agg, defuzz) in [
        (ImpMethod::Prod, AggMethod::Sum, DefuzzMethod::Bisector),
        (ImpMethod::Min, AggMethod::Probor, DefuzzMethod::Mom),
        (ImpMethod::Min, AggMethod::Max, DefuzzMethod::Som),
        (ImpMethod::Prod, AggMethod::Max, DefuzzMethod::Lom),
    ] {
        for (name, base) in [
            ("default", default_self_tuning()),
            ("tipper", read_fis(TIPPER).unwrap()),
        ] {
            let mut s = base;
            s.imp_method = imp;
            s.agg_method = agg;
            s.defuzz_method = defuzz;
            v.push((format!("{name} {imp:?}/{agg:?}/{defuzz:?}"), s));
        }
    }
    v
}

#[test]
fn evaluation_allocates_nothing() {
    for (name, sys) in systems() {
        for res in [
            Resolution::Sampled(101),
            Resolution::Sampled(7),
            Resolution::Exact,
        ] {
            let compiled = CompiledSystem::new(&sys, res).unwrap();
            let mut ws = compiled.workspace();
            let n_in = compiled.num_inputs();
            let [lo, hi] = sys.inputs[0].range;
            let mut out = vec![0.0; compiled.num_outputs()];
            let mut x = vec![0.0; n_in];
            let mut state = 0.5_f64;
            let count = allocations(|| {
                for _ in 0..300 {
                    for xi in x.iter_mut() {
                        state = (state * 9301.0 + 0.4929).fract();
                        *xi = lo - 0.1 * (hi - lo) + 1.2 * (hi - lo) * state;
                    }
                    compiled.evaluate(&x, &mut out, &mut ws).unwrap();
                    assert!(out.iter().all(|y| y.is_finite()));
                }
            });
            assert_eq!(
                count, 0,
                "{name} {res:?}: {count} allocations in 300 evaluations"
            );
        }
    }
}

#[test]
fn out_of_range_warnings_allocate_nothing() {
    let compiled = CompiledSystem::new(&default_self_tuning(), Resolution::Exact).unwrap();
    let x = [4.0, -5.0];
    let mut n = 0;
    let count = allocations(|| {
        for _ in 0..100 {
            n += compiled.out_of_range(&x).count();
        }
    });
    assert_eq!((count, n), (0, 200));
}

#[test]
fn the_counter_counts() {
    // The instrument itself: a Vec does allocate.
    let n = allocations(|| {
        let v: Vec<u8> = Vec::with_capacity(16);
        std::hint::black_box(v);
    });
    assert_eq!(n, 1);
}

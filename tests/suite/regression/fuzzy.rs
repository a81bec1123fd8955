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

/// Exact mode of `fis` at `x` against the independent continuous
/// reference (tests/suite/fuzzy/continuous.rs), as a fraction of the range.
fn exact_error(fis: &str, x: &[f64]) -> f64 {
    use crate::fuzzy::continuous;
    let sys = read_fis(fis).unwrap();
    let y = CompiledSystem::new(&sys, Resolution::Exact)
        .unwrap()
        .eval(x)
        .unwrap()[0];
    let agg = continuous::Aggregate::new(&sys, 0, &continuous::firing(&sys, x));
    let m = continuous::moments(&agg).unwrap();
    let r = match sys.defuzz_method {
        spw::fuzzy::DefuzzMethod::Bisector => m.bisector,
        _ => m.centroid,
    };
    (y - r).abs() / (agg.hi - agg.lo)
}

#[test]
fn exact_lost_a_crossing_met_exactly_at_a_bisection_midpoint() {
    // A clipped decreasing sigmoid and a psigmf cross once on a stretch where
    // both fall; the bisection that isolates crossings evaluated their
    // difference as exactly 0 at a midpoint, so neither half saw a sign
    // change, no crossing was kept and the psigmf was taken as the upper
    // envelope over the whole stretch: -2.7059512 instead of -2.7054789
    // (2e-4 of the range; a random system of the property test, shrunk).
    let err = exact_error(
        FIS_MIDPOINT_CROSSING,
        &[-0.8107508805958301, 0.7376219299058526],
    );
    assert!(err < 1e-12, "{err:e}");
}

const FIS_MIDPOINT_CROSSING: &str = r"[System]
Name='random'
Type='mamdani'
Version=2.0
NumInputs=2
NumOutputs=1
NumRules=2
AndMethod='prod'
OrMethod='max'
ImpMethod='min'
AggMethod='max'
DefuzzMethod='centroid'

[Input1]
Name='in1'
Range=[-3.9871987172445174 9.66482412559748]
NumMFs=2
MF1='t1':'gaussmf',[2.6429070027885264 6.371451906160496]
MF2='t2':'smf',[-4.881974347554342 0.276501852545862]

[Input2]
Name='in2'
Range=[-5.809001947732555 4.482515946322951]
NumMFs=2
MF1='t1':'smf',[-4.12412506285637 4.53774316032555]
MF2='t2':'trimf',[-4.072138090531556 3.3333678894091117 3.9159012851278137]

[Output1]
Name='out'
Range=[-3.867073447476301 -1.5263304426892015]
NumMFs=5
MF1='t1':'sigmf',[-3.1127476670187733 -1.5808953814067]
MF2='t2':'psigmf',[5.574917161655982 -1.9921567572370948 -11.96759498936601 -1.5810531115236657]
MF3='t3':'psigmf',[9.360315554715068 -3.7018390690570127 -10.53696295126001 -2.0050716609126416]
MF4='t4':'trimf',[-3.9441770648327843 -2.7173500889394813 -1.348712216613968]
MF5='t5':'smf',[-3.310844058965233 -4.031035412936726]

[Rules]
1 2, 1 (1) : 2
-1 1, 2 (1) : 2";

#[test]
fn exact_prod_implication_integrated_an_unlocated_kink() {
    // Product implication with max aggregation and a smooth term: the
    // pointwise maximum was handed to the adaptive quadrature without its
    // crossings, which stepped over the kink (4e-7 of the range).
    let err = exact_error(FIS_PROD_KINK, &[-4.545117529837683]);
    assert!(err < 1e-12, "{err:e}");
}

const FIS_PROD_KINK: &str = r"[System]
Name='random'
Type='mamdani'
Version=2.0
NumInputs=1
NumOutputs=1
NumRules=6
AndMethod='min'
OrMethod='probor'
ImpMethod='prod'
AggMethod='max'
DefuzzMethod='bisector'

[Input1]
Name='in1'
Range=[-5.815711071407231 -0.8084484664594633]
NumMFs=3
MF1='t1':'trapmf',[-4.83527250529974 -2.2003393955869073 -2.1580589127534804 -1.0553257954985522]
MF2='t2':'zmf',[-2.5846096562189365 -2.269718488488701]
MF3='t3':'smf',[-6.338899903282624 -0.6843867241688839]

[Output1]
Name='out'
Range=[-5.642265854169612 -3.8671005474945597]
NumMFs=2
MF1='t1':'sigmf',[11.609033789787356 -4.624958489379739]
MF2='t2':'trapmf',[-4.981697934414818 -4.201808199806655 -4.178678846262126 -3.9433850179635517]

[Rules]
1, 1 (1) : 1
1, 2 (1) : 1
1, 2 (1) : 1
2, 2 (1) : 1
3, 2 (1) : 2
1, 2 (1) : 1";

#[test]
fn exact_quadrature_accepted_a_poor_estimate_of_a_barely_firing_set() {
    // Both rules fire at about 5e-16: the quadrature's absolute tolerance
    // (1e-14 per unit length) accepted the first Gauss-Kronrod estimate of
    // a set that small, and the bisector moved by 5e-6 of the range. The
    // tolerance is now relative to the set's height.
    let err = exact_error(FIS_BARELY_FIRING, &[-4.685147819146618, -8.203111867378365]);
    assert!(err < 1e-10, "{err:e}");
}

const FIS_BARELY_FIRING: &str = r"[System]
Name='random'
Type='mamdani'
Version=2.0
NumInputs=2
NumOutputs=1
NumRules=2
AndMethod='min'
OrMethod='probor'
ImpMethod='prod'
AggMethod='max'
DefuzzMethod='bisector'

[Input1]
Name='in1'
Range=[-5.150942244533606 -2.015383313584047]
NumMFs=3
MF1='t1':'trapmf',[-4.067359514763954 -4.0273658791431 -3.020862045487164 -2.605835671005904]
MF2='t2':'gaussmf',[0.45099667892021267 -4.762516351073606]
MF3='t3':'trapmf',[-5.0200204956710675 -3.66884704669629 -3.3850110996501783 -3.3214894940463093]

[Input2]
Name='in2'
Range=[-8.753087431278125 -4.567795139520612]
NumMFs=3
MF1='t1':'gaussmf',[0.2170266668475829 -6.379368709576905]
MF2='t2':'gaussmf',[1.0325015485006994 -6.76300493734199]
MF3='t3':'gaussmf',[0.7495124154845292 -5.511643935019537]

[Output1]
Name='out'
Range=[-8.721595377312264 0.920454945315571]
NumMFs=2
MF1='t1':'trapmf',[-8.897644068526713 0.6771712230454217 -8.329537279340816 2.0633741086531803]
MF2='t2':'gbellmf',[1.236619935547923 2.193348705054035 -7.718714815759863]

[Rules]
0 1, 2 (0.38610465684185835) : 1
3 1, 2 (1) : 1";

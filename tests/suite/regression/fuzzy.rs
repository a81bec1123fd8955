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

/// A random system of the issue-14 property tests, as the test wrote it.
fn random_system(fis: &str) -> (spw::fuzzy::FuzzySystem, CompiledSystem) {
    let sys = read_fis(fis).unwrap();
    let c = CompiledSystem::new(&sys, Resolution::Exact).unwrap();
    (sys, c)
}

const TINY_LEVEL: &str = r"[System]
Name='random'
Type='mamdani'
NumInputs=2
NumOutputs=1
NumRules=2
AndMethod='min'
OrMethod='probor'
ImpMethod='min'
AggMethod='max'
DefuzzMethod='mom'
[Input1]
Name='in1'
Range=[-5.623930498285045 6.603522001322498]
NumMFs=2
MF1='t1':'gauss2mf',[4.065473760402489 2.354008062698372 1.2987484838292134 -5.716212591451715]
MF2='t2':'trapmf',[-2.887052153259573 -0.6634067262714582 0.1452981378685818 3.758968599336045]
[Input2]
Name='in2'
Range=[-6.33103492194082 12.716383146221307]
NumMFs=2
MF1='t1':'psigmf',[0.573060363866059 -9.11443617915253 -1.4436505361494576 -7.321871915311841]
MF2='t2':'smf',[-4.607255230608092 8.956434062218415]
[Output1]
Name='out'
Range=[-9.946971467824975 9.617598793245792]
NumMFs=5
MF1='t1':'gauss2mf',[0.7709285307120481 -10.10234101134859 7.533941150073366 -1.9849146931578154]
MF2='t2':'gauss2mf',[5.369667162246178 -5.989397933981826 6.383479255287102 7.370306812168424]
MF3='t3':'zmf',[-11.212295395826379 2.0838772978181765]
MF4='t4':'trapmf',[-10.393551687485015 -7.421419652566267 1.3552957100599237 1.537022929929126]
MF5='t5':'gaussmf',[1.0495586352174002 -9.332294191690814]
[Rules]
1 1, 3 (0.43665908052743757) : 1
0 1, 4 (0.7892096157915371) : 2";

#[test]
fn exact_mom_took_an_unclipped_side_rounded_above_a_tiny_level_for_the_height() {
    // Two rules fire at 3e-11 and 6e-11 (random system 263 of seed 3). The
    // cut where the steep falling side of trapmf t4 [.. 1.355 1.537] meets
    // its level 5.9e-11 was the nearest double to the root, at which the
    // side evaluated 3e-5 (relative) above the level: that unclipped point
    // took the height, the plateau fell below it, and mom gave the point
    // 1.53702 instead of the plateau's middle -4.205. The plateau is
    // [lo, d - w (d - c)] (the rising side meets the level below lo).
    let (sys, c) = random_system(TINY_LEVEL);
    let x = [-3.4725406489955275, 8.832972264418157];
    let w = c.firing_strengths(&x).unwrap()[1];
    let [lo, _] = sys.outputs[0].range;
    let (cc, d) = (1.3552957100599237, 1.53702292991846);
    let mom = (lo + d - w * (d - cc)) / 2.0;
    let y = c.eval(&x).unwrap()[0];
    assert!((y - mom).abs() < 1e-10, "mom {y}, expected {mom}");
    // lom: the plateau end of largest magnitude, lo.
    let mut lom = sys.clone();
    lom.defuzz_method = spw::fuzzy::DefuzzMethod::Lom;
    let y = CompiledSystem::new(&lom, Resolution::Exact)
        .unwrap()
        .eval(&x)
        .unwrap()[0];
    assert_eq!(y, lo);
}

const PEAK_AT_CELL_END: &str = r"[System]
Name='random'
Type='mamdani'
NumInputs=1
NumOutputs=1
NumRules=4
AndMethod='prod'
OrMethod='max'
ImpMethod='min'
AggMethod='sum'
DefuzzMethod='som'
[Input1]
Name='in1'
Range=[-1.5225653681945808 1.4161230925980584]
NumMFs=3
MF1='t1':'trapmf',[-0.6417030379518022 -0.6039130517969337 -0.5727408940684308 1.051509064456459]
MF2='t2':'gaussmf',[0.7369724745584205 -1.255387974097447]
MF3='t3':'gaussmf',[0.8569045627774114 0.8546337449375434]
[Output1]
Name='out'
Range=[-5.730621713733628 -4.62389334587526]
NumMFs=4
MF1='t1':'gauss2mf',[0.15464750531830654 -4.694096442194296 0.09681771730584626 -5.778985991928015]
MF2='t2':'pimf',[-5.700505631251991 -5.239806706883752 -4.818465341200678 -4.714887617176629]
MF3='t3':'smf',[-5.800012614762471 -5.883496072582272]
MF4='t4':'trapmf',[-5.757121327473218 -5.356068509181341 -4.87219129846425 -4.500851879866162]
[Rules]
2, 1 (0.7823523619316948) : 1
2, 1 (0.54340917970822) : 1
2, 1 (0.7815700095697631) : 1
1, 1 (0.28189082562902823) : 1";

#[test]
fn exact_som_counted_a_peak_at_a_stretch_end_twice() {
    // Random system 60 of seed 4: three rules on one gauss2mf whose centres
    // cross (c1 > c2), summed; the aggregate peaks at the gauss2mf's peak
    // (c1 s2^2 + c2 s1^2) / (s1^2 + s2^2), a cell bound. The maximiser of the
    // stretch left of it returned a point 2.6e-9 inside, which was kept as
    // a second maximum: som gave it instead of the peak.
    let (_, c) = random_system(PEAK_AT_CELL_END);
    let (s1, c1, s2, c2): (f64, f64, f64, f64) = (
        0.15464750531830654,
        -4.694096442194296,
        0.09681771730584626,
        -5.778985991928015,
    );
    let (s1, s2) = (s1 * s1, s2 * s2);
    let peak = (c1 * s2 + c2 * s1) / (s1 + s2); // -5.4735025650148146 (mpmath)
    let y = c.eval(&[-1.0165138998640777]).unwrap()[0];
    assert!((y - peak).abs() < 1e-13, "som {y}, peak {peak}");
}

const MAX_NEAR_STRETCH_END: &str = r"[System]
Name='random'
Type='mamdani'
NumInputs=2
NumOutputs=1
NumRules=6
AndMethod='min'
OrMethod='probor'
ImpMethod='min'
AggMethod='sum'
DefuzzMethod='mom'
[Input1]
Name='in1'
Range=[-9.45918743076806 0.6807768581856077]
NumMFs=3
MF1='t1':'trapmf',[-8.439652352519198 -8.31848308729073 -4.583182100873175 -0.8093826408177325]
MF2='t2':'gaussmf',[3.6621561409921246 -10.809140306304107]
MF3='t3':'gaussmf',[1.5292439500147479 -3.824707000069341]
[Input2]
Name='in2'
Range=[-3.9299518106587286 -0.32906286600085766]
NumMFs=3
MF1='t1':'trapmf',[-3.9252986495642235 -3.229011464543059 -2.58554022298525 -1.7142008304654852]
MF2='t2':'gaussmf',[1.1943199555952397 -3.2776338537488474]
MF3='t3':'zmf',[-0.5885038803878131 0.05477874603975952]
[Output1]
Name='out'
Range=[-7.3826581796510515 12.449700892267103]
NumMFs=2
MF1='t1':'pimf',[-8.166251822420568 -4.7534966262969025 -2.7399833783732195 -1.0625249242870254]
MF2='t2':'gaussmf',[4.078855060271761 12.343988779338481]
[Rules]
1 0, 2 (0.3716953641865999) : 1
3 -3, 2 (1) : 1
2 -2, 1 (1) : 1
1 1, 1 (1) : 2
1 3, 2 (0.47620141712304787) : 1
3 -2, 2 (1) : 1";

#[test]
fn exact_mom_left_a_maximum_near_a_stretch_end_at_its_golden_section_estimate() {
    // Random system 29 of seed 3: on the falling shoulder of a pimf (flat at
    // its top end c) plus rising Gaussians, summed, the maximum lies 0.002
    // right of c. The slope refinement of the maximiser was skipped when
    // its bracket (1e-3 of the scale) reached past the stretch end, leaving
    // the golden-section estimate, 3.5e-9 off. The value is the zero of the
    // derivative of zmf(x, [c d]) + 3 gaussmf(x, [4.0789 12.344]) (mpmath,
    // 40 digits).
    let (_, c) = random_system(MAX_NEAR_STRETCH_END);
    let y = c.eval(&[-7.343562601384946, -1.5887295160819623]).unwrap()[0];
    assert!((y - -2.737_928_069_743_134_3).abs() < 1e-11, "mom {y}");
}

#[test]
fn exact_dsigmf_prod_sum_centroid_is_the_limit_of_dense_sampling() {
    // Not a defect (issue 14 asked to settle it): random system 14 of seed
    // 1 gives -0.3594338 exact against -0.3594364 at 10^6 samples. The
    // aggregate is far from 0 at both range ends, which MATLAB's sum
    // weights as whole samples: the sampled centroid is off by C / N
    // (C = -2.557 here, a jump would give the same order). Its Richardson
    // limit from 10^6 and 10^7 samples equals exact mode to 1e-10, and the
    // independent reference to 1e-12.
    let sys = read_fis(DSIGMF_PROD_SUM).unwrap();
    let x = [-5.6186314862222755, -3.1417397313987054];
    let exact = CompiledSystem::new(&sys, Resolution::Exact)
        .unwrap()
        .eval(&x)
        .unwrap()[0];
    let sampled = |n| {
        CompiledSystem::new(&sys, Resolution::Sampled(n))
            .unwrap()
            .eval(&x)
            .unwrap()[0]
    };
    let (s6, s7) = (sampled(1_000_001), sampled(10_000_000));
    let limit = s7 + (s7 - s6) / 9.0;
    let w = sys.outputs[0].range[1] - sys.outputs[0].range[0];
    assert!((s6 - exact).abs() / w > 1e-7, "the sampling error is there");
    assert!((limit - exact).abs() / w < 1e-10, "{limit} vs {exact}");
    let r = crate::fuzzy::continuous::exact(&sys, &x);
    assert!((r - exact).abs() / w < 1e-12, "{r} vs {exact}");
}

const DSIGMF_PROD_SUM: &str = r"[System]
Name='random'
Type='mamdani'
Version=2.0
NumInputs=2
NumOutputs=1
NumRules=4
AndMethod='prod'
OrMethod='max'
ImpMethod='prod'
AggMethod='sum'
DefuzzMethod='centroid'

[Input1]
Name='in1'
Range=[-7.79872149410336 -5.00198780483758]
NumMFs=2
MF1='t1':'trapmf',[-7.499294632414176 -6.924425546761779 -6.61618843471243 -5.073268857357029]
MF2='t2':'gaussmf',[0.39371141295528567 -5.407478265719929]

[Input2]
Name='in2'
Range=[-6.620182235316255 0.5434535276371477]
NumMFs=2
MF1='t1':'gaussmf',[2.5562844831202725 -6.13540861786607]
MF2='t2':'trapmf',[-3.9763246172639 -0.2530647762610885 -2.9361992294778387 0.7190839406910134]

[Output1]
Name='out'
Range=[-4.122756417584914 9.239226894628125]
NumMFs=4
MF1='t1':'gbellmf',[2.823195689982058 3.821550258513779 -1.9864591584392448]
MF2='t2':'dsigmf',[1.2208175838288495 -4.291294900550912 1.149388196590559 2.281677944130122]
MF3='t3':'smf',[-2.3420074013138494 0.5328397506093934]
MF4='t4':'trapmf',[-5.499158941154556 -2.6512823995002863 2.4325872486652944 6.507852772720616]

[Rules]
2 1, 1 (1) : 1
2 1, 2 (0.24612790215024766) : 1
2 1, 4 (1) : 1
0 1, 2 (0.31993954422040577) : 1";

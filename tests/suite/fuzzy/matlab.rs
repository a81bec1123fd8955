//! MATLAB's own published results: the `tipper.fis` example of the Fuzzy
//! Logic Toolbox and the outputs its documentation prints for it.

use spw::fuzzy::{CompiledSystem, DefuzzMethod, Resolution, Shape, defuzz_sampled, read_fis};

/// `tipper.fis` as shipped with the Fuzzy Logic Toolbox.
const TIPPER: &str = "[System]
Name='tipper'
Type='mamdani'
Version=2.0
NumInputs=2
NumOutputs=1
NumRules=3
AndMethod='min'
OrMethod='max'
ImpMethod='min'
AggMethod='max'
DefuzzMethod='centroid'

[Input1]
Name='service'
Range=[0 10]
NumMFs=3
MF1='poor':'gaussmf',[1.5 0]
MF2='good':'gaussmf',[1.5 5]
MF3='excellent':'gaussmf',[1.5 10]

[Input2]
Name='food'
Range=[0 10]
NumMFs=2
MF1='rancid':'trapmf',[0 0 1 3]
MF2='delicious':'trapmf',[7 9 10 10]

[Output1]
Name='tip'
Range=[0 30]
NumMFs=3
MF1='cheap':'trimf',[0 5 10]
MF2='average':'trimf',[10 15 20]
MF3='generous':'trimf',[20 25 30]

[Rules]
1 1, 1 (1) : 2
2 0, 2 (1) : 1
3 2, 3 (1) : 2
";

#[test]
fn tipper_matches_the_values_matlab_documents() {
    // https://www.mathworks.com/help/fuzzy/mamfis.evalfis.html prints
    // evalfis(fis,[2 1]) = 7.0169 and, for [2 1; 4 5; 7 8], 7.0169 14.4585 20.3414;
    // the older evalfis page printed evalfis([1 2], fis) = 5.5586. All with the
    // default 101 sample points, to the 4 decimals shown.
    let fis = CompiledSystem::new(&read_fis(TIPPER).unwrap(), Resolution::Sampled(101)).unwrap();
    for (input, expected) in [
        ([2.0, 1.0], 7.0169),
        ([4.0, 5.0], 14.4585),
        ([7.0, 8.0], 20.3414),
        ([1.0, 2.0], 5.5586),
    ] {
        let y = fis.eval(&input).unwrap()[0];
        assert!(
            (y - expected).abs() < 5e-5,
            "tipper{input:?} = {y}, MATLAB {expected}"
        );
    }
}

#[test]
fn defuzz_matches_the_value_matlab_documents() {
    // https://www.mathworks.com/help/fuzzy/defuzz.html:
    // x = -10:0.1:10; mf = trapmf(x,[-10 -8 -4 7]); defuzz(x,mf,"centroid") = -3.2857.
    let x: Vec<f64> = (0..=200).map(|k| -10.0 + 0.1 * k as f64).collect();
    let t = Shape::from_matlab("trapmf", &[-10.0, -8.0, -4.0, 7.0]).unwrap();
    let mf: Vec<f64> = x.iter().map(|&v| t.eval(v)).collect();
    let y = defuzz_sampled(&x, &mf, DefuzzMethod::Centroid).unwrap();
    assert!((y - -3.2857).abs() < 5e-5, "{y}");
}

#[test]
fn the_shipped_tipper_file_is_the_one_tested_here() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fis/tipper.fis");
    assert_eq!(std::fs::read_to_string(path).unwrap(), TIPPER);
}

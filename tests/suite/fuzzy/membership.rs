//! Every membership function against values worked out by hand from
//! MATLAB's definitions (https://www.mathworks.com/help/fuzzy/<name>.html and
//! the toolbox sources where the pages are silent), including the break
//! points, the degenerate (equal) parameters and what MATLAB rejects.

use spw::fuzzy::{MembershipFunction, Shape};

fn mf(name: &str, p: &[f64]) -> Shape {
    Shape::from_matlab(name, p).unwrap_or_else(|e| panic!("{name} {p:?}: {e}"))
}

fn check(name: &str, p: &[f64], cases: &[(f64, f64)]) {
    let s = mf(name, p);
    for &(x, want) in cases {
        let got = s.eval(x);
        assert!(
            (got - want).abs() <= 1e-15,
            "{name} {p:?} at {x}: {got}, expected {want}"
        );
    }
}

#[test]
fn trimf() {
    // (x-a)/(b-a) rising, (c-x)/(c-b) falling, 0 outside [a, c].
    check(
        "trimf",
        &[1.0, 3.0, 5.0],
        &[
            (0.0, 0.0),
            (1.0, 0.0),
            (2.0, 0.5),
            (3.0, 1.0),
            (4.5, 0.25),
            (5.0, 0.0),
            (6.0, 0.0),
        ],
    );
    // a = b: a vertical left side, 1 at x = a (trimf.m sets x == b last).
    check(
        "trimf",
        &[2.0, 2.0, 4.0],
        &[(1.999, 0.0), (2.0, 1.0), (3.0, 0.5), (4.0, 0.0)],
    );
    // b = c: a vertical right side.
    check(
        "trimf",
        &[2.0, 4.0, 4.0],
        &[(3.0, 0.5), (4.0, 1.0), (4.000_001, 0.0)],
    );
    // a = b = c: a single point of membership 1.
    check(
        "trimf",
        &[3.0, 3.0, 3.0],
        &[(2.9, 0.0), (3.0, 1.0), (3.1, 0.0)],
    );
}

#[test]
fn trapmf() {
    check(
        "trapmf",
        &[1.0, 2.0, 4.0, 6.0],
        &[
            (0.0, 0.0),
            (1.5, 0.5),
            (2.0, 1.0),
            (3.0, 1.0),
            (4.0, 1.0),
            (5.0, 0.5),
            (6.0, 0.0),
        ],
    );
    // b > c: min of the two sides, a triangle below 1 (trapmf.m).
    // y1 = x/4, y2 = (6-x)/4: they meet at x = 3 with 0.75.
    check(
        "trapmf",
        &[0.0, 4.0, 2.0, 6.0],
        &[(2.0, 0.5), (3.0, 0.75), (4.0, 0.5)],
    );
    // Vertical sides: a = b, c = d.
    check(
        "trapmf",
        &[2.0, 2.0, 3.0, 3.0],
        &[(1.9, 0.0), (2.0, 1.0), (3.0, 1.0), (3.1, 0.0)],
    );
}

#[test]
fn gaussmf_and_gauss2mf() {
    // exp(-(x-c)^2/(2 sigma^2)), sigma = 2, c = 5.
    check(
        "gaussmf",
        &[2.0, 5.0],
        &[(5.0, 1.0), (7.0, (-0.5f64).exp()), (1.0, (-2.0f64).exp())],
    );
    // Plateau of 1 on [c1, c2] = [2, 6]; left flank sigma 1, right flank sigma 3.
    check(
        "gauss2mf",
        &[1.0, 2.0, 3.0, 6.0],
        &[
            (2.0, 1.0),
            (4.0, 1.0),
            (6.0, 1.0),
            (1.0, (-0.5f64).exp()),
            (9.0, (-0.5f64).exp()),
        ],
    );
    // c1 > c2: both flanks act between them, the top stays below 1.
    // At 3: exp(-(3-4)^2/2) * exp(-(3-2)^2/2) = exp(-1).
    check("gauss2mf", &[1.0, 4.0, 1.0, 2.0], &[(3.0, (-1.0f64).exp())]);
}

#[test]
fn gbellmf() {
    // 1/(1 + |(x-c)/a|^(2b)) with a = 2, b = 4, c = 6.
    check(
        "gbellmf",
        &[2.0, 4.0, 6.0],
        &[(6.0, 1.0), (8.0, 0.5), (10.0, 1.0 / 257.0), (4.0, 0.5)],
    );
    // b = 0: the constant 1/2 (gbellmf.m returns 0.5 at x = c too).
    check("gbellmf", &[2.0, 0.0, 6.0], &[(6.0, 0.5), (9.0, 0.5)]);
}

#[test]
fn sigmoids() {
    let s = |a: f64, c: f64, x: f64| 1.0 / (1.0 + (-a * (x - c)).exp());
    check(
        "sigmf",
        &[2.0, 4.0],
        &[(4.0, 0.5), (5.0, 1.0 / (1.0 + (-2.0f64).exp()))],
    );
    check("sigmf", &[-2.0, 4.0], &[(5.0, 1.0 / (1.0 + 2.0f64.exp()))]);
    // dsigmf: the difference of the two; MATLAB's dsigmf.m takes its absolute value.
    let d = s(5.0, 2.0, 4.5) - s(5.0, 7.0, 4.5);
    check("dsigmf", &[5.0, 2.0, 5.0, 7.0], &[(4.5, d)]);
    check("dsigmf", &[5.0, 7.0, 5.0, 2.0], &[(4.5, d)]);
    // psigmf: the product.
    check(
        "psigmf",
        &[2.0, 3.0, -5.0, 8.0],
        &[(5.0, s(2.0, 3.0, 5.0) * s(-5.0, 8.0, 5.0))],
    );
}

#[test]
fn zmf_smf_pimf() {
    // zmf [3 7]: 1 - 2((x-3)/4)^2 up to the midpoint 5, then 2((x-7)/4)^2.
    check(
        "zmf",
        &[3.0, 7.0],
        &[
            (2.0, 1.0),
            (3.0, 1.0),
            (4.0, 0.875),
            (5.0, 0.5),
            (6.0, 0.125),
            (7.0, 0.0),
            (8.0, 0.0),
        ],
    );
    check(
        "smf",
        &[3.0, 7.0],
        &[
            (2.0, 0.0),
            (3.0, 0.0),
            (4.0, 0.125),
            (5.0, 0.5),
            (6.0, 0.875),
            (7.0, 1.0),
            (8.0, 1.0),
        ],
    );
    // a >= b: a step at (a+b)/2 (zmf.m: x <= mid is 1; smf.m: x >= mid is 1).
    check("zmf", &[7.0, 3.0], &[(4.9, 1.0), (5.0, 1.0), (5.1, 0.0)]);
    check("smf", &[7.0, 3.0], &[(4.9, 0.0), (5.0, 1.0), (5.1, 1.0)]);
    check("zmf", &[5.0, 5.0], &[(5.0, 1.0), (5.000_001, 0.0)]);
    // pimf [1 4 5 10] = smf(x,[1 4]) * zmf(x,[5 10]).
    check(
        "pimf",
        &[1.0, 4.0, 5.0, 10.0],
        &[(1.0, 0.0), (2.5, 0.5), (4.5, 1.0), (7.5, 0.5), (10.0, 0.0)],
    );
    // Overlapping shoulders (b > c): still the product.
    let p = mf("pimf", &[0.0, 4.0, 2.0, 6.0]);
    let want = mf("smf", &[0.0, 4.0]).eval(3.0) * mf("zmf", &[2.0, 6.0]).eval(3.0);
    assert_eq!(p.eval(3.0), want);
    assert!((want - 0.875 * 0.875).abs() < 1e-15);
}

#[test]
fn sugeno_output_functions() {
    assert_eq!(
        MembershipFunction::from_matlab("constant", &[2.5]).unwrap(),
        MembershipFunction::Constant(2.5)
    );
    // [c1 c2 c0]: the constant term last.
    assert_eq!(
        MembershipFunction::from_matlab("linear", &[1.0, -2.0, 3.0]).unwrap(),
        MembershipFunction::Linear(vec![1.0, -2.0, 3.0])
    );
}

#[test]
fn matlab_rejects_what_spw_rejects() {
    let err = |name: &str, p: &[f64]| MembershipFunction::from_matlab(name, p).unwrap_err();
    assert!(err("trimf", &[3.0, 2.0, 1.0]).contains("a > b"));
    assert!(err("trimf", &[1.0, 3.0, 2.0]).contains("b > c"));
    assert!(err("trapmf", &[2.0, 1.0, 3.0, 4.0]).contains("a > b"));
    assert!(err("trapmf", &[1.0, 2.0, 4.0, 3.0]).contains("c > d"));
    assert!(err("gaussmf", &[0.0, 1.0]).contains("sigma must be non-zero"));
    assert!(err("gauss2mf", &[1.0, 0.0, 0.0, 1.0]).contains("non-zero"));
    assert!(err("gbellmf", &[0.0, 2.0, 1.0]).contains("a must be non-zero"));
    assert!(err("trimf", &[1.0, 2.0]).contains("trimf needs 3 parameters [a b c], got 2"));
    assert!(err("pimf", &[1.0, 2.0, 3.0]).contains("pimf needs 4 parameters"));
    assert!(err("constant", &[1.0, 2.0]).contains("constant needs 1 parameter"));
    assert!(err("zmf", &[1.0, f64::NAN]).contains("not a finite number"));
    assert!(err("foomf", &[1.0]).contains("unknown membership function type 'foomf'"));
    // Type names are MATLAB's, in any case.
    assert!(MembershipFunction::from_matlab("TriMF", &[0.0, 1.0, 2.0]).is_ok());
}

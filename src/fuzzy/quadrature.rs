//! Adaptive Gauss-Kronrod (7, 15) quadrature of `f` and `x f` together, for
//! the smooth (transcendental) pieces of a Mamdani output set, and a
//! one-dimensional maximiser for them. Allocation-free: the recursion lives
//! on the call stack.

// The constants are quoted at QUADPACK's published precision, so they can be
// checked digit by digit; the compiler rounds them to the nearest double.
#![allow(clippy::excessive_precision)]

/// Kronrod nodes on [-1, 1] (the non-negative half; QUADPACK `qk15`).
const XGK: [f64; 8] = [
    0.991_455_371_120_812_639_206_854_697_526_329,
    0.949_107_912_342_758_524_526_189_684_047_851,
    0.864_864_423_359_769_072_789_712_788_640_926,
    0.741_531_185_599_394_439_863_864_773_280_788,
    0.586_087_235_467_691_130_294_144_845_693_013,
    0.405_845_151_377_397_166_906_606_412_076_961,
    0.207_784_955_007_898_467_600_689_403_773_245,
    0.0,
];
const WGK: [f64; 8] = [
    0.022_935_322_010_529_224_963_732_008_058_970,
    0.063_092_092_629_978_553_290_700_663_189_204,
    0.104_790_010_322_250_183_839_876_322_541_518,
    0.140_653_259_715_525_918_745_189_590_510_238,
    0.169_004_726_639_267_902_826_583_426_598_550,
    0.190_350_578_064_785_409_913_256_402_421_014,
    0.204_432_940_075_298_892_414_161_999_234_649,
    0.209_482_141_084_727_828_012_999_174_891_714,
];
/// Weights of the embedded 7-point Gauss rule, at `XGK[1], XGK[3], XGK[5], 0`.
const WG: [f64; 4] = [
    0.129_484_966_168_869_693_270_611_432_679_082,
    0.279_705_391_489_276_667_901_467_771_423_780,
    0.381_830_050_505_118_944_950_369_775_488_975,
    0.417_959_183_673_469_387_755_102_040_816_327,
];

/// Target error per unit length and unit height of `f`, on both integrals.
const TOLERANCE: f64 = 1e-14;
/// Deepest bisection (an interval of 2^-45 of the piece: far below any kink's influence).
const MAX_DEPTH: u32 = 45;

/// `(K15, G7)` estimates of `(integral f, integral x f)` over `[a, b]`, and
/// the largest `|f|` at the nodes.
fn gk15(f: &dyn Fn(f64) -> f64, a: f64, b: f64) -> ([f64; 2], [f64; 2], f64) {
    let c = 0.5 * (a + b);
    let h = 0.5 * (b - a);
    let fc = f(c);
    let mut k = [WGK[7] * fc, WGK[7] * fc * c];
    let mut g = [WG[3] * fc, WG[3] * fc * c];
    let mut big = fc.abs();
    for j in 0..7 {
        let x1 = c - h * XGK[j];
        let x2 = c + h * XGK[j];
        let (f1, f2) = (f(x1), f(x2));
        big = big.max(f1.abs()).max(f2.abs());
        k[0] += WGK[j] * (f1 + f2);
        k[1] += WGK[j] * (f1 * x1 + f2 * x2);
        if j % 2 == 1 {
            let w = WG[j / 2];
            g[0] += w * (f1 + f2);
            g[1] += w * (f1 * x1 + f2 * x2);
        }
    }
    ([k[0] * h, k[1] * h], [g[0] * h, g[1] * h], big)
}

/// `(integral of f, integral of x f)` over `[a, b]`, adaptively to about
/// 1e-14 per unit length.
pub(crate) fn moments(f: &dyn Fn(f64) -> f64, a: f64, b: f64) -> (f64, f64) {
    if b <= a {
        return (0.0, 0.0);
    }
    let r = adapt(f, a, b, MAX_DEPTH);
    (r[0], r[1])
}

fn adapt(f: &dyn Fn(f64) -> f64, a: f64, b: f64, depth: u32) -> [f64; 2] {
    let (k, g, big) = gk15(f, a, b);
    // Relative to the size of f: a set that fires at 1e-16 is integrated as
    // accurately as one that fires at 1 (an absolute tolerance accepted its
    // first, poor estimate, issue 14).
    let len = (b - a) * big;
    let scale = 1.0 + a.abs().max(b.abs());
    let m = 0.5 * (a + b);
    let within = |tol: f64| {
        (k[0] - g[0]).abs() <= TOLERANCE * tol && (k[1] - g[1]).abs() <= TOLERANCE * tol * scale
    };
    // A curve whose rounding is larger than its values (a dsigmf that is the
    // small difference of two sigmoids near 1) never meets the relative
    // tolerance: eight levels down, the absolute one (1e-14 per unit
    // length) is enough, which bounds the work at 256 pieces.
    if depth == 0 || m <= a || m >= b || within(len) || (depth + 8 <= MAX_DEPTH && within(b - a)) {
        return k;
    }
    let l = adapt(f, a, m, depth - 1);
    let r = adapt(f, m, b, depth - 1);
    [l[0] + r[0], l[1] + r[1]]
}

/// The largest value of a piecewise-smooth `f` on `[a, b]` and its position:
/// a 33-point scan refined by golden-section search around the best point,
/// then by bisection on the sign of `slope`, the derivative of `f`.
pub(crate) fn maximise(
    f: &dyn Fn(f64) -> f64,
    slope: &dyn Fn(f64) -> f64,
    a: f64,
    b: f64,
) -> (f64, f64) {
    const K: usize = 32;
    let at = |i: usize| {
        if i == K {
            b
        } else {
            a + (b - a) * (i as f64) / (K as f64)
        }
    };
    let mut best = (f(a), a);
    let mut best_i = 0;
    for i in 1..=K {
        let x = at(i);
        let y = f(x);
        if y > best.0 {
            best = (y, x);
            best_i = i;
        }
    }
    let (mut lo, mut hi) = (at(best_i.saturating_sub(1)), at((best_i + 1).min(K)));
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let mut x1 = hi - r * (hi - lo);
    let mut x2 = lo + r * (hi - lo);
    let (mut f1, mut f2) = (f(x1), f(x2));
    for _ in 0..200 {
        if hi - lo <= 1e-15 * (1.0 + lo.abs().max(hi.abs())) {
            break;
        }
        if f1 < f2 {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + r * (hi - lo);
            f2 = f(x2);
        } else {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - r * (hi - lo);
            f1 = f(x1);
        }
    }
    for (y, x) in [(f1, x1), (f2, x2)] {
        if y > best.0 {
            best = (y, x);
        }
    }
    // Still rising into an end (falling from one), the function has its
    // largest value on the stretch there: the end, with the value from
    // inside. At a jump at the end (a step smf in a sum) the end's own value
    // is the other side's, and the supremum is approached, not reached
    // (exact mode's definition, docs/fuzzy.md); golden section stopped
    // 6e-10 short of such a step (2.9e-11 of the range).
    let (ai, bi) = (a.next_up(), b.next_down());
    if ai < bi {
        for (inside, end, rising) in [(bi, b, true), (ai, a, false)] {
            let y = f(inside);
            let d = slope(inside);
            // Relative: a set firing at 1e-17 has all its values within
            // any absolute tolerance of each other.
            let reaches = y >= best.0 - 16.0 * f64::EPSILON * best.0.abs();
            if (if rising { d > 0.0 } else { d < 0.0 }) && reaches {
                return (y.max(best.0), end);
            }
        }
    }
    // Comparing values places a smooth maximum only to about sqrt(eps) of
    // the scale; the sign of the derivative places it to the rounding of the
    // derivative. The sign of a central difference, which did this before,
    // places it to about eps / h, and its truncation error (h^2 / 6 times
    // the third derivative over the second) put a maximum beside a
    // gbellmf's flat top (b = 2.1, where that ratio is 1,500) 1e-8 off
    // (3.8e-9 of the range; 10,000-system runs, checked with mpmath).
    // The bracket's ends stay inside the stretch: at its ends a term's
    // formula changes (a trimf's foot, a gbellmf's centre), and the slope
    // there is the other side's or 0 (a maximum 3.2e-5 beside such an end
    // was left to the central difference below, 2.3e-10 of the range off).
    let h = 1e-6 * (1.0 + best.1.abs());
    let (l, r) = ((best.1 - 1e3 * h).max(ai), (best.1 + 1e3 * h).min(bi));
    if let Some(found) = refine(f, slope, l, r, best) {
        return found;
    }
    // Where the derivative does not change sign across the bracket (a
    // maximum at a cusp, or flat to rounding): the sign of a central
    // difference, its bracket cut to the stretch: a maximum near one of its ends (a
    // falling quadratic starting flat beside a rising curve, issue 14) was
    // left at the golden-section estimate, 1e-8 of the scale off.
    // Nearer an end than the step, a quarter of that distance: the
    // difference must stay inside the stretch, and a maximum 1.3e-6 from
    // one (a gaussmf's centre and another term's tail) was otherwise left
    // at its golden-section estimate.
    let room = (best.1 - a).min(b - best.1);
    let h = (1e-6 * (1.0 + best.1.abs())).min(0.25 * room);
    let slope = |x: f64| f(x + h) - f(x - h);
    let (l, r) = ((best.1 - 1e3 * h).max(a + h), (best.1 + 1e3 * h).min(b - h));
    refine(f, &slope, l, r, best).unwrap_or(best)
}

/// Bisection on the sign of `slope` over `[l, r]` where it falls from
/// positive at `l` to negative at `r`, and the point found with its value
/// if that is not below `best`'s (to 1e-15); `None` if the slope does not
/// bracket a maximum there.
fn refine(
    f: &dyn Fn(f64) -> f64,
    slope: &dyn Fn(f64) -> f64,
    mut l: f64,
    mut r: f64,
    best: (f64, f64),
) -> Option<(f64, f64)> {
    if !(l < r && slope(l) > 0.0 && slope(r) < 0.0) {
        return None;
    }
    for _ in 0..100 {
        let m = 0.5 * (l + r);
        if m == l || m == r {
            break;
        }
        if slope(m) > 0.0 {
            l = m;
        } else {
            r = m;
        }
    }
    let m = 0.5 * (l + r);
    let y = f(m);
    (y >= best.0 - 1e-15).then_some((y.max(best.0), m))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kronrod_is_exact_to_degree_22_and_gauss_to_13() {
        for k in 0..=22 {
            let f = move |x: f64| x.powi(k);
            let (kr, ga, _) = gk15(&f, -1.0, 1.0);
            let exact = if k % 2 == 0 {
                2.0 / (k as f64 + 1.0)
            } else {
                0.0
            };
            assert!((kr[0] - exact).abs() < 1e-14, "K15 degree {k}");
            if k <= 13 {
                assert!((ga[0] - exact).abs() < 1e-14, "G7 degree {k}");
            }
        }
    }

    #[test]
    fn adaptive_integrates_a_kink() {
        // |x - 0.3| on [-1, 1]: area 0.65^2/2 + 1.3^2/2... computed exactly.
        let f = |x: f64| (x - 0.3).abs();
        let (a, m) = moments(&f, -1.0, 1.0);
        let exact_a = (1.3f64.powi(2) + 0.7f64.powi(2)) / 2.0;
        // integral of x |x - 0.3| = [x^3/3 - 0.15 x^2] pieces
        let g = |x: f64| x.powi(3) / 3.0 - 0.15 * x * x;
        let exact_m = -(g(0.3) - g(-1.0)) + (g(1.0) - g(0.3));
        assert!((a - exact_a).abs() < 1e-13, "{a} vs {exact_a}");
        assert!((m - exact_m).abs() < 1e-13, "{m} vs {exact_m}");
        let e = |x: f64| (-x * x).exp();
        let (ae, _) = moments(&e, -8.0, 8.0);
        assert!((ae - std::f64::consts::PI.sqrt()).abs() < 1e-13);
    }

    #[test]
    fn maximiser_finds_a_peak() {
        let f = |x: f64| (-(x - 0.123_456).powi(2) * 40.0).exp();
        let d = |x: f64| -80.0 * (x - 0.123_456) * f(x);
        let (v, x) = maximise(&f, &d, -2.0, 3.0);
        assert!((x - 0.123_456).abs() < 1e-15 && (v - 1.0).abs() < 1e-13);
    }
}

//! An independent reference for the exact (continuous) defuzzification,
//! sharing no code with `src/fuzzy` beyond the system's definition: the
//! membership functions are written again here from MATLAB's `.m` files, the
//! aggregate is folded pointwise over every rule (as `fis.c` does), and the
//! integrals are taken by adaptive Simpson quadrature with Richardson
//! extrapolation (the engine uses closed forms and Gauss-Kronrod).
//!
//! The aggregate is smooth except at points this module finds on its own:
//! the kinks and jumps of every output term (from its parameters), and, by a
//! sign scan over 4,096 equal cells refined by bisection, where a term
//! crosses its clip level (min implication) and where two rule outputs cross
//! (max aggregation). The range is cut at all of them; between two cuts the
//! adaptive Simpson rule converges at its design rate. A crossing pair the
//! scan misses (two crossings within one cell, 1/4096 of the range) leaves
//! a bump of area below `curvature * cell^3 / 6`, which the adaptive rule
//! still resolves (it only converges more slowly there).
#![allow(dead_code)]

use spw::fuzzy::{Connection, FuzzySystem};

fn sig(a: f64, c: f64, x: f64) -> f64 {
    1.0 / (1.0 + (-a * (x - c)).exp())
}

fn smf(a: f64, b: f64, x: f64) -> f64 {
    // smf.m: a >= b is a step at (a + b) / 2.
    if a >= b {
        return if x >= (a + b) / 2.0 { 1.0 } else { 0.0 };
    }
    let m = (a + b) / 2.0;
    if x <= a {
        0.0
    } else if x <= m {
        2.0 * ((x - a) / (b - a)).powi(2)
    } else if x <= b {
        1.0 - 2.0 * ((x - b) / (b - a)).powi(2)
    } else {
        1.0
    }
}

fn zmf(a: f64, b: f64, x: f64) -> f64 {
    if a >= b {
        return if x <= (a + b) / 2.0 { 1.0 } else { 0.0 };
    }
    let m = (a + b) / 2.0;
    if x <= a {
        1.0
    } else if x <= m {
        1.0 - 2.0 * ((x - a) / (b - a)).powi(2)
    } else if x <= b {
        2.0 * ((x - b) / (b - a)).powi(2)
    } else {
        0.0
    }
}

/// MATLAB's membership function `name` with parameters `p` at `x`.
pub fn mf(name: &str, p: &[f64], x: f64) -> f64 {
    match name {
        "trimf" => {
            let (a, b, c) = (p[0], p[1], p[2]);
            // trimf.m assigns the centre last: 1 at x == b whatever a and c.
            if x == b {
                1.0
            } else if x > a && x < b {
                (x - a) / (b - a)
            } else if x > b && x < c {
                (c - x) / (c - b)
            } else {
                0.0
            }
        }
        "trapmf" => {
            let (a, b, c, d) = (p[0], p[1], p[2], p[3]);
            let y1 = if x >= b {
                1.0
            } else if x >= a {
                (x - a) / (b - a)
            } else {
                0.0
            };
            let y2 = if x <= c {
                1.0
            } else if x <= d {
                (d - x) / (d - c)
            } else {
                0.0
            };
            y1.min(y2)
        }
        "gaussmf" => (-(x - p[1]).powi(2) / (2.0 * p[0] * p[0])).exp(),
        "gauss2mf" => {
            let y1 = if x <= p[1] {
                (-(x - p[1]).powi(2) / (2.0 * p[0] * p[0])).exp()
            } else {
                1.0
            };
            let y2 = if x >= p[3] {
                (-(x - p[3]).powi(2) / (2.0 * p[2] * p[2])).exp()
            } else {
                1.0
            };
            y1 * y2
        }
        "gbellmf" => {
            let t = ((x - p[2]) / p[0]).abs();
            1.0 / (1.0 + t.powf(2.0 * p[1]))
        }
        "sigmf" => sig(p[0], p[1], x),
        "dsigmf" => (sig(p[0], p[1], x) - sig(p[2], p[3], x)).abs(),
        "psigmf" => sig(p[0], p[1], x) * sig(p[2], p[3], x),
        "zmf" => zmf(p[0], p[1], x),
        "smf" => smf(p[0], p[1], x),
        "pimf" => smf(p[0], p[1], x) * zmf(p[2], p[3], x),
        _ => panic!("not a shape: {name}"),
    }
}

/// The slope of MATLAB's membership function `name` at `x` where it is
/// smooth, differentiated by hand from the formulas of [`mf`] (0 at a
/// gbellmf's centre, where it is a cusp for `b < 1/2`: never inside a
/// stretch, whose ends hold every centre).
pub fn mf_slope(name: &str, p: &[f64], x: f64) -> f64 {
    let gauss = |s: f64, c: f64| {
        let y = (-(x - c).powi(2) / (2.0 * s * s)).exp();
        (y, -y * (x - c) / (s * s))
    };
    let sig_d = |a: f64, c: f64| {
        let s = sig(a, c, x);
        (s, a * s * (1.0 - s))
    };
    match name {
        "trimf" => {
            let (a, b, c) = (p[0], p[1], p[2]);
            if x > a && x < b {
                1.0 / (b - a)
            } else if x > b && x < c {
                -1.0 / (c - b)
            } else {
                0.0
            }
        }
        "trapmf" => {
            let (a, b, c, d) = (p[0], p[1], p[2], p[3]);
            let (y1, d1) = if x >= b {
                (1.0, 0.0)
            } else if x >= a {
                ((x - a) / (b - a), 1.0 / (b - a))
            } else {
                (0.0, 0.0)
            };
            let (y2, d2) = if x <= c {
                (1.0, 0.0)
            } else if x <= d {
                ((d - x) / (d - c), -1.0 / (d - c))
            } else {
                (0.0, 0.0)
            };
            if y1 <= y2 { d1 } else { d2 }
        }
        "gaussmf" => gauss(p[0], p[1]).1,
        "gauss2mf" => {
            let (y1, d1) = if x <= p[1] {
                gauss(p[0], p[1])
            } else {
                (1.0, 0.0)
            };
            let (y2, d2) = if x >= p[3] {
                gauss(p[2], p[3])
            } else {
                (1.0, 0.0)
            };
            d1 * y2 + y1 * d2
        }
        "gbellmf" => {
            let (a, b, c) = (p[0], p[1], p[2]);
            let t = ((x - c) / a).abs();
            if t == 0.0 {
                return 0.0;
            }
            let y = 1.0 / (1.0 + t.powf(2.0 * b));
            // t = |x - c| / |a|, so dt/dx = sign(x - c) / |a|.
            -y * y * 2.0 * b * t.powf(2.0 * b - 1.0) * (x - c).signum() / a.abs()
        }
        "sigmf" => sig_d(p[0], p[1]).1,
        "dsigmf" => {
            let ((s1, d1), (s2, d2)) = (sig_d(p[0], p[1]), sig_d(p[2], p[3]));
            (s1 - s2).signum() * (d1 - d2)
        }
        "psigmf" => {
            let ((s1, d1), (s2, d2)) = (sig_d(p[0], p[1]), sig_d(p[2], p[3]));
            d1 * s2 + s1 * d2
        }
        "smf" if p[0] < p[1] => smf_slope(p[0], p[1], x),
        "zmf" if p[0] < p[1] => -smf_slope(p[0], p[1], x),
        "smf" | "zmf" => 0.0,
        "pimf" => {
            // A shoulder with a >= b is a step: flat on either side.
            let ds = if p[0] < p[1] {
                smf_slope(p[0], p[1], x)
            } else {
                0.0
            };
            let dz = if p[2] < p[3] {
                -smf_slope(p[2], p[3], x)
            } else {
                0.0
            };
            ds * zmf(p[2], p[3], x) + smf(p[0], p[1], x) * dz
        }
        _ => panic!("not a shape: {name}"),
    }
}

/// Where term `name` with parameters `p` is not smooth (kinks, jumps and
/// changes of formula), derived from the formulas above.
fn kinks(name: &str, p: &[f64]) -> Vec<f64> {
    let mut v = p.to_vec();
    match name {
        "trapmf" if p[1] > p[2] && p[0] < p[1] && p[2] < p[3] => {
            // The two sides meet below 1: (x - a)/(b - a) = (d - x)/(d - c).
            let (a, b, c, d) = (p[0], p[1], p[2], p[3]);
            v.push((a * (d - c) + d * (b - a)) / ((d - c) + (b - a)));
        }
        "zmf" | "smf" => v.push((p[0] + p[1]) / 2.0),
        "pimf" => v.extend([(p[0] + p[1]) / 2.0, (p[2] + p[3]) / 2.0]),
        "dsigmf" if p[0] != p[2] => {
            // |s1 - s2| has its kink where the sigmoids' arguments agree.
            v.push((p[0] * p[1] - p[2] * p[3]) / (p[0] - p[2]));
        }
        "gaussmf" | "gbellmf" | "sigmf" | "psigmf" => v.clear(),
        _ => {}
    }
    v
}

/// The firing strength of every rule (weights applied), folded as fis.c does.
pub fn firing(sys: &FuzzySystem, x: &[f64]) -> Vec<f64> {
    let term = |j: usize, k: usize, v: f64| {
        let t = &sys.inputs[j].terms[k];
        mf(t.mf.type_name(), &t.mf.params(), v)
    };
    sys.rules
        .iter()
        .map(|r| {
            let and = r.connection == Connection::And;
            let mut acc: Option<f64> = None;
            for (j, &k) in r.antecedent.iter().enumerate() {
                let v = match k {
                    0 if and => 1.0,
                    0 => 0.0,
                    k if k > 0 => term(j, k as usize - 1, x[j]),
                    k => 1.0 - term(j, (-k) as usize - 1, x[j]),
                };
                acc = Some(match acc {
                    None => v,
                    Some(a) if and => match sys.and_method.matlab_name() {
                        "min" => a.min(v),
                        _ => a * v,
                    },
                    Some(a) => match sys.or_method.matlab_name() {
                        "max" => a.max(v),
                        _ => a + v - a * v,
                    },
                });
            }
            r.weight * acc.unwrap()
        })
        .collect()
}

/// One rule's contribution to an output: its consequent term (negated or
/// not) at its firing strength.
#[derive(Clone)]
struct RuleOut {
    name: &'static str,
    params: Vec<f64>,
    negated: bool,
    w: f64,
}

impl RuleOut {
    fn membership(&self, y: f64) -> f64 {
        let m = mf(self.name, &self.params, y);
        if self.negated { 1.0 - m } else { m }
    }
}

/// The aggregated output set of one output at fixed firing strengths.
pub struct Aggregate {
    rules: Vec<RuleOut>,
    min_imp: bool,
    agg: &'static str,
    pub lo: f64,
    pub hi: f64,
    /// [`Aggregate::height`], once.
    scale: f64,
}

impl Aggregate {
    pub fn new(sys: &FuzzySystem, o: usize, w: &[f64]) -> Self {
        let terms = &sys.outputs[o].terms;
        let rules = sys
            .rules
            .iter()
            .zip(w)
            .filter(|(r, _)| r.consequent[o] != 0)
            .map(|(r, &w)| {
                let k = r.consequent[o];
                let t = &terms[k.unsigned_abs() as usize - 1];
                RuleOut {
                    name: t.mf.type_name(),
                    params: t.mf.params(),
                    negated: k < 0,
                    w,
                }
            })
            .collect();
        let [lo, hi] = sys.outputs[o].range;
        let mut agg = Aggregate {
            rules,
            min_imp: sys.imp_method.matlab_name() == "min",
            agg: sys.agg_method.matlab_name(),
            lo,
            hi,
            scale: 0.0,
        };
        agg.scale = agg.height();
        agg
    }

    fn rule_value(&self, r: &RuleOut, y: f64) -> f64 {
        let m = r.membership(y);
        if self.min_imp { r.w.min(m) } else { r.w * m }
    }

    /// The aggregate at `y`: every rule's implied set folded in rule order
    /// (a rule with a don't-care consequent contributes 0, neutral for all
    /// three aggregation methods).
    pub fn at(&self, y: f64) -> f64 {
        let mut acc = 0.0;
        for r in &self.rules {
            let v = self.rule_value(r, y);
            acc = match self.agg {
                "max" => {
                    if v > acc {
                        v
                    } else {
                        acc
                    }
                }
                "sum" => acc + v,
                _ => acc + v - acc * v,
            };
        }
        acc
    }

    /// The aggregate's slope at `y` inside a stretch on which it is smooth
    /// (every rule output clipped throughout or not at all): [`Aggregate::at`]
    /// differentiated term by term.
    pub fn slope(&self, y: f64) -> f64 {
        let (mut acc, mut dacc) = (0.0, 0.0);
        for r in &self.rules {
            let m = r.membership(y);
            let dm = mf_slope(r.name, &r.params, y);
            let dm = if r.negated { -dm } else { dm };
            let (v, dv) = if self.min_imp {
                if m < r.w { (m, dm) } else { (r.w, 0.0) }
            } else {
                (r.w * m, r.w * dm)
            };
            (acc, dacc) = match self.agg {
                "max" => {
                    if v > acc {
                        (v, dv)
                    } else {
                        (acc, dacc)
                    }
                }
                "sum" => (acc + v, dacc + dv),
                _ => (acc + v - acc * v, dacc * (1.0 - v) + dv * (1.0 - acc)),
            };
        }
        dacc
    }

    /// The points of `(lo, hi)` where the aggregate may not be smooth.
    /// The largest value of the aggregate on 4,097 equally spaced points:
    /// the scale of the quadrature tolerances, so that a set firing at
    /// 1e-16 is integrated as accurately, relatively, as one firing at 1.
    pub fn height(&self) -> f64 {
        const N: usize = 4096;
        (0..=N)
            .map(|i| self.at(self.lo + (self.hi - self.lo) * i as f64 / N as f64))
            .fold(0.0, f64::max)
    }

    /// The quadrature tolerance on a stretch of length `len`: `rel` per unit
    /// length and unit height, but not below the rounding of the formulas.
    /// A dsigmf is the difference of two sigmoids near 1 and a NOT term is
    /// `1 - mu`: their rounding is `eps` absolute, not relative to the
    /// (possibly tiny) result, and a tolerance below it is never met (the
    /// adaptive rule then halved every stretch 40 times: a dsigmf min/sum
    /// system of issue 14 ran for minutes). Under min implication that
    /// rounding is `eps` whatever the level: where the term is below its
    /// level it is the term itself (`1 - m` with `m` near 1 carries the
    /// rounding of `m`, about `eps`), not `eps` times the level. Taking it
    /// as `eps * w` left a floor below the rounding whenever the rule fired
    /// at `w < 1`, and the 10,000-system runs hung there (a NOT zmf summed
    /// with a clipped pimf, both firing at 1.6e-4: regression test
    /// `reference_floor_of_a_not_term_below_its_level`).
    fn tol(&self, len: f64, rel: f64) -> f64 {
        let h = self.scale.max(f64::MIN_POSITIVE);
        let absolute: f64 = self
            .rules
            .iter()
            .filter(|r| r.w > 0.0 && (r.negated || r.name == "dsigmf"))
            .map(|r| if self.min_imp { 1.0 } else { r.w })
            .sum();
        len * (rel * h).max(4.0 * f64::EPSILON * absolute)
    }

    pub fn cuts(&self) -> Vec<f64> {
        let (lo, hi) = (self.lo, self.hi);
        let mut cuts = vec![lo, hi];
        for r in &self.rules {
            cuts.extend(kinks(r.name, &r.params));
        }
        const N: usize = 4096;
        let grid: Vec<f64> = (0..=N)
            .map(|i| lo + (hi - lo) * i as f64 / N as f64)
            .collect();
        let scan = |d: &dyn Fn(f64) -> f64, cuts: &mut Vec<f64>| {
            let mut d0 = d(grid[0]);
            for i in 1..=N {
                let d1 = d(grid[i]);
                if d1 == 0.0 {
                    cuts.push(grid[i]);
                } else if d0 != 0.0 && (d0 < 0.0) != (d1 < 0.0) {
                    let (mut a, mut b) = (grid[i - 1], grid[i]);
                    for _ in 0..200 {
                        let m = 0.5 * (a + b);
                        if m <= a || m >= b {
                            break;
                        }
                        let dm = d(m);
                        if dm == 0.0 {
                            a = m;
                            b = m;
                            break;
                        }
                        if (dm < 0.0) == (d0 < 0.0) {
                            a = m;
                        } else {
                            b = m;
                        }
                    }
                    cuts.extend([a, b]);
                }
                d0 = d1;
            }
        };
        if self.min_imp {
            for r in &self.rules {
                scan(&|y| r.membership(y) - r.w, &mut cuts);
            }
        }
        if self.agg == "max" {
            for (i, r) in self.rules.iter().enumerate() {
                for s in &self.rules[i + 1..] {
                    scan(
                        &|y| self.rule_value(r, y) - self.rule_value(s, y),
                        &mut cuts,
                    );
                }
            }
        }
        cuts.retain(|c| *c >= lo && *c <= hi);
        cuts.sort_by(f64::total_cmp);
        cuts.dedup();
        cuts
    }
}

/// The most evaluations of the integrand one [`simpson`] call may make.
/// Depth 40 alone bounds the work only by 2^40: a stretch whose tolerance
/// is never met (rounding above it) would run for hours. Past this budget
/// the reference panics, naming the stretch and the tolerance; the property
/// test reports the system's seed and index and writes it out.
pub const SIMPSON_BUDGET: u64 = 1 << 22;

/// `(integral of f, integral of y f)` over `[a, b]` by adaptive Simpson with
/// Richardson extrapolation, to `tol` (absolute, on each).
pub fn simpson(f: &dyn Fn(f64) -> f64, a: f64, b: f64, tol: f64) -> (f64, f64) {
    fn rule(fa: f64, fm: f64, fb: f64, a: f64, b: f64) -> [f64; 2] {
        let m = 0.5 * (a + b);
        let h = (b - a) / 6.0;
        [
            h * (fa + 4.0 * fm + fb),
            h * (a * fa + 4.0 * m * fm + b * fb),
        ]
    }
    #[allow(clippy::too_many_arguments)]
    fn rec(
        f: &dyn Fn(f64) -> f64,
        a: f64,
        b: f64,
        fa: f64,
        fm: f64,
        fb: f64,
        whole: [f64; 2],
        tol: f64,
        depth: u32,
        budget: &mut u64,
    ) -> [f64; 2] {
        let m = 0.5 * (a + b);
        let (l, r) = (0.5 * (a + m), 0.5 * (m + b));
        if depth == 0 || l <= a || r >= b {
            return whole;
        }
        if *budget < 2 {
            panic!(
                "continuous::simpson: more than {SIMPSON_BUDGET} evaluations \
                 (at [{a:e}, {b:e}], tolerance {tol:e}, depth left {depth})"
            );
        }
        *budget -= 2;
        let (fl, fr) = (f(l), f(r));
        let left = rule(fa, fl, fm, a, m);
        let right = rule(fm, fr, fb, m, b);
        let d0 = left[0] + right[0] - whole[0];
        let d1 = left[1] + right[1] - whole[1];
        let scale = 1.0 + a.abs().max(b.abs());
        // Rounding of the sums themselves: below it no estimate improves.
        let noise = 64.0 * f64::EPSILON * (left[0].abs() + right[0].abs());
        if !(d0.is_finite() && d1.is_finite())
            || (d0.abs() <= 15.0 * tol && d1.abs() <= 15.0 * tol * scale)
            || (d0.abs() <= noise && d1.abs() <= noise * scale)
        {
            return [
                left[0] + right[0] + d0 / 15.0,
                left[1] + right[1] + d1 / 15.0,
            ];
        }
        let x = rec(f, a, m, fa, fl, fm, left, tol / 2.0, depth - 1, budget);
        let y = rec(f, m, b, fm, fr, fb, right, tol / 2.0, depth - 1, budget);
        [x[0] + y[0], x[1] + y[1]]
    }
    if b <= a {
        return (0.0, 0.0);
    }
    let m = 0.5 * (a + b);
    let (fa, fm, fb) = (f(a), f(m), f(b));
    let mut budget = SIMPSON_BUDGET;
    let r = rec(
        f,
        a,
        b,
        fa,
        fm,
        fb,
        rule(fa, fm, fb, a, b),
        tol,
        40,
        &mut budget,
    );
    (r[0], r[1])
}

/// The pieces between consecutive cuts with their area and first moment.
pub fn pieces(agg: &Aggregate) -> Vec<(f64, f64, f64, f64)> {
    let cuts = agg.cuts();
    let f = |y: f64| agg.at(y);
    // 1e-15 per unit length and height: far below the tolerances checked.
    cuts.windows(2)
        .filter(|c| c[1] > c[0])
        .map(|c| {
            let tol = agg.tol(c[1] - c[0], 1e-15);
            let (a0, a1) = simpson(&f, c[0], c[1], tol);
            (c[0], c[1], a0, a1)
        })
        .collect()
}

/// The continuous centroid, bisector and total area of one output (`None`
/// for zero area), and `F(x) = integral lo..x`, so that a tolerance on the
/// bisector can be stated in area.
pub struct Moments {
    pub area: f64,
    pub centroid: f64,
    pub bisector: f64,
}

pub fn moments(agg: &Aggregate) -> Option<Moments> {
    let p = pieces(agg);
    let area: f64 = p.iter().map(|q| q.2).sum();
    let first: f64 = p.iter().map(|q| q.3).sum();
    if area <= 0.0 {
        return None;
    }
    let half = area / 2.0;
    let f = |y: f64| agg.at(y);
    let mut cum = 0.0;
    let mut bisector = agg.hi;
    for &(a, b, ia, _) in &p {
        if cum + ia >= half {
            let need = half - cum;
            let (mut l, mut r) = (a, b);
            if need <= 0.0 {
                r = a;
            }
            while need > 0.0 && l < r {
                let m = 0.5 * (l + r);
                if m <= l || m >= r {
                    break;
                }
                if simpson(&f, a, m, agg.tol(m - a, 1e-16)).0 >= need {
                    r = m;
                } else {
                    l = m;
                }
            }
            bisector = r;
            break;
        }
        cum += ia;
    }
    Some(Moments {
        area,
        centroid: first / area,
        bisector,
    })
}

/// `integral of the aggregate over [lo, x]`.
pub fn area_to(agg: &Aggregate, x: f64) -> f64 {
    let f = |y: f64| agg.at(y);
    let mut s = 0.0;
    for c in agg.cuts().windows(2) {
        let (a, b) = (c[0], c[1].min(x));
        if b > a {
            s += simpson(&f, a, b, agg.tol(b - a, 1e-16)).0;
        }
        if c[1] >= x {
            break;
        }
    }
    s
}

// ---------------------------------------------------------------------------
// The set where the aggregate reaches its height, located from the terms'
// parameters (mom, som, lom). A value-based search cannot tell a curve that
// is flat to rounding (a gbellmf with b = 4 reads exactly 1.0 over 0.02 a
// around its centre) from a plateau; here a stretch is a plateau only when
// every rule output on it is constant by its formula: a flat part of a term
// (0 or 1 of trimf, trapmf, gauss2mf, zmf, smf, pimf) or a term cut at its
// level by min implication.

/// Roots of `d` on `[lo, hi]` by a scan over `n` equal steps refined by
/// bisection (sign changes only).
fn scan_roots(d: &dyn Fn(f64) -> f64, lo: f64, hi: f64, n: usize, out: &mut Vec<f64>) {
    let mut x0 = lo;
    let mut d0 = d(lo);
    for i in 1..=n {
        let x1 = lo + (hi - lo) * i as f64 / n as f64;
        let d1 = d(x1);
        if d0 != 0.0 && d1 != 0.0 && (d0 < 0.0) != (d1 < 0.0) {
            out.push(bisect_sign(d, x0, x1, d0 < 0.0));
        } else if d1 == 0.0 && d0 != 0.0 {
            out.push(x1); // a zero met exactly (not a flat stretch of zeros)
        }
        x0 = x1;
        d0 = d1;
    }
}

/// The sign change of `d` in `[a, b]` (`neg_at_a`: `d(a) < 0`), to rounding.
fn bisect_sign(d: &dyn Fn(f64) -> f64, mut a: f64, mut b: f64, neg_at_a: bool) -> f64 {
    loop {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            return m;
        }
        let dm = d(m);
        if dm == 0.0 {
            return m;
        }
        if (dm < 0.0) == neg_at_a {
            a = m;
        } else {
            b = m;
        }
    }
}

/// The slope of `smf [a b]` (`a < b`), from its formula.
fn smf_slope(a: f64, b: f64, x: f64) -> f64 {
    let m = (a + b) / 2.0;
    let k = 4.0 / ((b - a) * (b - a));
    if x <= a || x >= b {
        0.0
    } else if x <= m {
        k * (x - a)
    } else {
        k * (b - x)
    }
}

/// Where term `name` (parameters `p`) may change direction or formula
/// inside `(lo, hi)`: between two consecutive points it is monotone. The
/// kinks above, the analytic peaks (gaussmf, gbellmf, gauss2mf with
/// `c1 > c2`), and the zeros of the derivative, from its formula, where
/// they have no closed form (dsigmf, psigmf, pimf with overlapping
/// shoulders), by a 20,000-step scan of the range.
fn turning(name: &str, p: &[f64], lo: f64, hi: f64) -> Vec<f64> {
    let mut v = kinks(name, p);
    let scan = 20_000;
    match name {
        "gaussmf" => v.push(p[1]),
        "gbellmf" => v.push(p[2]),
        "gauss2mf" if p[1] > p[3] => {
            // d/dx log of the two flanks: -(x - c1)/s1^2 - (x - c2)/s2^2 = 0.
            let (s1, s2) = (p[0] * p[0], p[2] * p[2]);
            v.push((p[1] / s1 + p[3] / s2) / (1.0 / s1 + 1.0 / s2));
        }
        "dsigmf" => {
            // The slope of s1 - s2: a1 s1 (1 - s1) - a2 s2 (1 - s2).
            let d = |x: f64| {
                let (s1, s2) = (sig(p[0], p[1], x), sig(p[2], p[3], x));
                p[0] * s1 * (1.0 - s1) - p[2] * s2 * (1.0 - s2)
            };
            scan_roots(&d, lo, hi, scan, &mut v);
        }
        "psigmf" => {
            // The slope of log(s1 s2): a1 (1 - s1) + a2 (1 - s2).
            let d = |x: f64| p[0] * (1.0 - sig(p[0], p[1], x)) + p[2] * (1.0 - sig(p[2], p[3], x));
            scan_roots(&d, lo, hi, scan, &mut v);
        }
        "pimf" if p[0] < p[1] && p[2] < p[3] => {
            let d = |x: f64| {
                smf(p[0], p[1], x) * -smf_slope(p[2], p[3], x)
                    + smf_slope(p[0], p[1], x) * zmf(p[2], p[3], x)
            };
            scan_roots(&d, lo, hi, scan, &mut v);
        }
        _ => {}
    }
    v.retain(|x| *x > lo && *x < hi);
    v
}

/// The value of term `name` on `[u, v]` where its formula makes it
/// constant there (`None`: it varies). `[u, v]` holds no point of [`turning`].
fn flat_on(name: &str, p: &[f64], u: f64, v: f64) -> Option<f64> {
    let z = |a: f64, b: f64| {
        let m = (a + b) / 2.0;
        if a < b {
            if v <= a {
                Some(1.0)
            } else if u >= b {
                Some(0.0)
            } else {
                None
            }
        } else if v <= m {
            Some(1.0)
        } else if u >= m {
            Some(0.0)
        } else {
            None
        }
    };
    let s = |a: f64, b: f64| z(a, b).map(|y| 1.0 - y);
    match name {
        "trimf" if v <= p[0] || u >= p[2] => Some(0.0),
        "trapmf" if v <= p[0] || u >= p[3] => Some(0.0),
        "trapmf" if p[1] < p[2] && u >= p[1] && v <= p[2] => Some(1.0),
        "gauss2mf" if p[1] < p[3] && u >= p[1] && v <= p[3] => Some(1.0),
        "gbellmf" if p[1] == 0.0 => Some(0.5),
        "sigmf" if p[0] == 0.0 => Some(0.5),
        "zmf" => z(p[0], p[1]),
        "smf" => s(p[0], p[1]),
        "pimf" => match (s(p[0], p[1]), z(p[2], p[3])) {
            (Some(0.0), _) | (_, Some(0.0)) => Some(0.0),
            (Some(a), Some(b)) => Some(a * b),
            _ => None,
        },
        _ => None,
    }
}

/// One rule output on one stretch: constant, or varying (monotone there).
#[derive(Clone, Copy, Debug)]
enum Part {
    Const(f64),
    Varying,
}

/// The set where the aggregate reaches its height `H` (within `TIE H`, as
/// docs/fuzzy.md defines it): its plateaus (stretches of positive length on
/// which the aggregate is constant by its formula) and its isolated points.
#[derive(Debug, Default)]
pub struct MaxSet {
    pub height: f64,
    pub plateaus: Vec<(f64, f64)>,
    pub points: Vec<f64>,
    /// A stretch on which the aggregate varies by its formula reaches the
    /// height at both ends: it is flat to within `TIE H` there (a NOT
    /// gaussmf or a probor saturating towards 1), so which of its points
    /// reach is decided by rounding and by where the stretches end.
    pub flat_to_rounding: bool,
    /// Why the set is decided by rounding (the property test counts the
    /// systems by reason).
    pub rounding_reason: &'static str,
    /// How far rounding of the plateau ends (a few units in the last place
    /// each) can move mom: `sum |e - mom| 4 ulp(e) / length` over the ends
    /// that do not touch another plateau. A short plateau far from another
    /// one makes mom the ratio of two differences of nearby numbers (two
    /// trimf tips clipped at 1 - 1.6e-8, plateaus 1e-7 long and 2.7 apart:
    /// 1.7e-8 of movement, 10,000-system runs).
    pub mom_rounding: f64,
    /// The set has no plateau and some point of it is a maximum located
    /// numerically (inside a smooth sum or probor), to about 1e-9 of the range.
    pub numeric: bool,
}

/// The tie tolerance of the height (docs/fuzzy.md, "Exact").
pub const TIE: f64 = 1e-13;

/// The property test's tolerance for mom, som and lom (a fraction of the
/// range): a plateau end that rounding alone moves by more than this is
/// not compared.
pub const ROUNDING_SPAN: f64 = 1e-10;

impl Aggregate {
    fn part(&self, r: &RuleOut, u: f64, v: f64) -> Part {
        let m = 0.5 * (u + v);
        if r.w == 0.0 {
            return Part::Const(0.0); // a rule that does not fire
        }
        if let Some(y) = flat_on(r.name, &r.params, u, v) {
            let y = if r.negated { 1.0 - y } else { y };
            return Part::Const(if self.min_imp { r.w.min(y) } else { r.w * y });
        }
        // Min implication cuts the term at its level: the stretch ends at
        // every crossing, so one test inside tells the side. Not at a level
        // of 1 or more: a term that is not flat by its formula stays below
        // 1, and reads 1 only by rounding (a NOT gaussmf far from its
        // centre), which is no plateau.
        if self.min_imp && r.w < 1.0 && r.membership(m) >= r.w {
            return Part::Const(r.w);
        }
        Part::Varying
    }

    /// The stretch ends: the range ends, every rule term's turning points
    /// and, for min implication, where each crosses its level (bisection on
    /// each monotone piece).
    fn stretches(&self) -> Vec<f64> {
        let (lo, hi) = (self.lo, self.hi);
        let mut xs = vec![lo, hi];
        for r in &self.rules {
            let mut t = turning(r.name, &r.params, lo, hi);
            t.extend([lo, hi]);
            t.sort_by(f64::total_cmp);
            t.dedup();
            if self.min_imp {
                for w in t.windows(2) {
                    let d = |x: f64| r.membership(x) - r.w;
                    let (du, dv) = (d(w[0]), d(w[1]));
                    if du != 0.0 && dv != 0.0 && (du < 0.0) != (dv < 0.0) {
                        xs.push(bisect_sign(&d, w[0], w[1], du < 0.0));
                    }
                }
            }
            xs.extend(t);
        }
        xs.sort_by(f64::total_cmp);
        xs.dedup();
        xs
    }

    /// The interior maxima of the aggregate on `(u, v)` where it is smooth
    /// (sum or probor of varying outputs): a 64-step scan, each local
    /// maximum refined by bisection on the sign of a central difference.
    fn interior_maxima(&self, u: f64, v: f64, out: &mut Vec<f64>) {
        const N: usize = 64;
        let x = |i: usize| u + (v - u) * i as f64 / N as f64;
        // The stretch's own function, also at its ends: where a term jumps
        // there (a step smf, `a >= b`, under NOT) the aggregate at the end
        // itself is the other side's value, and the stencils below that
        // touched it saw a false fall and placed a maximum 3.8e-6 inside
        // (2.7e-7 of the range, 10,000-system runs).
        let (ui, vi) = if u.next_up() < v.next_down() {
            (u.next_up(), v.next_down())
        } else {
            (0.5 * (u + v), 0.5 * (u + v))
        };
        let f = |t: f64| self.at(t.clamp(ui, vi));
        let y: Vec<f64> = (0..=N).map(|i| f(x(i))).collect();
        // The ends take part: a maximum between an end and the next sample
        // (a falling quadratic starts flat beside a rising curve) has its
        // best sample at the end.
        // A maximum inside counts only if it rises above both ends: a curve
        // flat to rounding at an end (a gbellmf's top) otherwise yields a
        // spurious second point there.
        let ends = y[0].max(y[N]);
        let mut found = Vec::new();
        for i in 0..=N {
            let left = if i == 0 { f64::NEG_INFINITY } else { y[i - 1] };
            let right = if i == N { f64::NEG_INFINITY } else { y[i + 1] };
            if y[i] >= left && y[i] >= right {
                // The sign of the slope from the formulas (mf_slope) places
                // a smooth maximum to rounding of the slope, about eps of
                // the scale; the differences of values below do it only to
                // about eps / h (they placed maxima 8.5e-9 of the range off
                // where the engine was 4.3e-10 off, mpmath). They remain for
                // where the slope does not change sign across the samples'
                // bracket (a maximum at a cusp or flat to rounding).
                let d = |t: f64| self.slope(t.clamp(ui, vi));
                let (l, r) = (x(i.saturating_sub(1)).max(ui), x((i + 1).min(N)).min(vi));
                if l < r && d(l) > 0.0 && d(r) < 0.0 {
                    found.push(bisect_sign(&|t| -d(t), l, r, true));
                    continue;
                }
                // The sign of a five-point slope (error of order h^4, so h
                // can be large enough that rounding does not blur it), then
                // of a central difference where the maximum is too near a
                // stretch end for the wider stencil; both stay inside the
                // stretch, where the aggregate is smooth.
                let h5 = 1e-4 * (v - u);
                let slope5 =
                    |t: f64| 8.0 * (f(t + h5) - f(t - h5)) - (f(t + 2.0 * h5) - f(t - 2.0 * h5));
                let h3 = 1e-6 * (v - u);
                let slope3 = |t: f64| f(t + h3) - f(t - h3);
                let (l, r) = (x(i.saturating_sub(1)), x((i + 1).min(N)));
                let (a5, b5) = (l + 2.0 * h5, r - 2.0 * h5);
                let (a3, b3) = (l + h3, r - h3);
                // Closer still to a stretch end (a gaussmf's centre, where
                // another term's tail moved the maximum 4.5e-6 off it), a
                // difference over 1e-9 of the stretch: the curvature over
                // that step still exceeds the rounding of the values.
                let h1 = 1e-9 * (v - u);
                let slope1 = |t: f64| f(t + h1) - f(t - h1);
                let (a1, b1) = (l + h1, r - h1);
                if a5 < b5 && slope5(a5) > 0.0 && slope5(b5) < 0.0 {
                    // Polished by the central difference: the five-point
                    // stencil's error grows with the fifth derivative, and
                    // beside a gbellmf's cusp (b < 1, its curvature unbounded
                    // at the centre) it placed a maximum 1.3e-7 off (1.9e-8
                    // of the range; the engine was right to 2e-11, mpmath).
                    let x5 = bisect_sign(&|t| -slope5(t), a5, b5, true);
                    let k = 100.0 * h3;
                    let (p, q) = ((x5 - k).max(a3), (x5 + k).min(b3));
                    // Taken only where it is clearly higher: where the
                    // maximum is flat, the central difference's sign is
                    // rounding's and it wandered 5e-7 off.
                    let x3 = if p < q && slope3(p) > 0.0 && slope3(q) < 0.0 {
                        bisect_sign(&|t| -slope3(t), p, q, true)
                    } else {
                        x5
                    };
                    let (y5, y3) = (f(x5), f(x3));
                    found.push(if y3 > y5 + 16.0 * f64::EPSILON * y5.abs() {
                        x3
                    } else {
                        x5
                    });
                } else if a3 < b3 && slope3(a3) > 0.0 && slope3(b3) < 0.0 {
                    found.push(bisect_sign(&|t| -slope3(t), a3, b3, true));
                } else if a1 < b1 && slope1(a1) > 0.0 && slope1(b1) < 0.0 {
                    found.push(bisect_sign(&|t| -slope1(t), a1, b1, true));
                } else {
                    found.push(x(i));
                }
            }
        }
        out.extend(found.into_iter().filter(|&t| f(t) > ends));
    }

    /// The maximum set of the aggregate, from the stretches on which every
    /// rule output is constant or monotone.
    pub fn max_set(&self) -> MaxSet {
        let xs = self.stretches();
        // (u, v, value) of the constant stretches, and candidate points.
        let mut flats: Vec<(f64, f64, f64)> = Vec::new();
        let mut varying: Vec<(f64, f64)> = Vec::new();
        let mut numeric: Vec<f64> = Vec::new();
        let mut cands: Vec<f64> = xs.clone();
        for w in xs.windows(2) {
            let (u, v) = (w[0], w[1]);
            if v <= u {
                continue;
            }
            let parts: Vec<Part> = self.rules.iter().map(|r| self.part(r, u, v)).collect();
            if self.agg == "max" {
                let c = parts
                    .iter()
                    .filter_map(|p| match p {
                        Part::Const(c) => Some(*c),
                        Part::Varying => None,
                    })
                    .fold(f64::NEG_INFINITY, f64::max);
                if c == f64::NEG_INFINITY {
                    varying.push((u, v));
                    continue; // all vary: the maxima are at the stretch ends
                }
                // Where a varying (monotone) output rises above the constant,
                // it is on top: the plateau is what is left.
                let (mut a, mut b) = (u, v);
                for (r, p) in self.rules.iter().zip(&parts) {
                    if let Part::Varying = p {
                        let d = |x: f64| self.rule_value(r, x) - c;
                        let (da, db) = (d(a), d(b));
                        if da > 0.0 && db > 0.0 {
                            a = b; // above it throughout
                        } else if da > 0.0 {
                            a = bisect_sign(&d, a, b, false);
                        } else if db > 0.0 {
                            b = bisect_sign(&d, a, b, true);
                        }
                    }
                    if b <= a {
                        break;
                    }
                }
                if b > a {
                    flats.push((a, b, c));
                }
                if (a, b) != (u, v) {
                    varying.push((u, v));
                }
            } else if parts.iter().all(|p| matches!(p, Part::Const(_))) {
                let mut acc = 0.0;
                for p in &parts {
                    if let Part::Const(y) = p {
                        acc = if self.agg == "sum" {
                            acc + y
                        } else {
                            acc + y - acc * y
                        };
                    }
                }
                flats.push((u, v, acc));
            } else {
                varying.push((u, v));
                self.interior_maxima(u, v, &mut numeric);
            }
        }
        let first_numeric = cands.len();
        cands.extend(&numeric);
        // The value at a point is the larger of the aggregate there and its
        // limits from either side: at a jump (a step smf under NOT) the
        // supremum is approached from one side and not reached, and denser
        // samples converge to the jump (exact mode's definition).
        let usc = |x: f64| {
            self.at(x)
                .max(self.at(x.next_down()))
                .max(self.at(x.next_up()))
        };
        let vals: Vec<f64> = cands.iter().map(|&x| usc(x)).collect();
        let height = flats
            .iter()
            .map(|f| f.2)
            .chain(vals.iter().copied())
            .fold(0.0, f64::max);
        let reach = height - TIE * height;
        let mut set = MaxSet {
            height,
            ..Default::default()
        };
        for (a, b, c) in flats {
            if c >= reach {
                set.plateaus.push((a, b));
            }
        }
        // A located (numerical) maximum so flat that the aggregate 1e-6 of
        // the range away still reaches the height is placed by rounding
        // too (two sigmoids summed at levels 1e-9 apart, issue 14).
        let step = 1e-6 * (self.hi - self.lo);
        set.flat_to_rounding = varying
            .iter()
            .any(|&(u, v)| self.at(u) >= reach && self.at(v) >= reach)
            || cands[first_numeric..].iter().any(|&x| {
                self.at(x) >= reach && (self.at(x - step) >= reach || self.at(x + step) >= reach)
            });
        if set.flat_to_rounding {
            set.rounding_reason = "flat to within TIE H over 1e-6 of the range";
        }
        for (k, (x, y)) in cands.iter().zip(&vals).enumerate() {
            if *y >= reach {
                set.points.push(*x);
                set.numeric |= k >= first_numeric;
            }
        }
        // A point of the set beside which a varying stretch still reaches
        // the height 1e-6 of the range away: the aggregate is flat to within
        // `TIE H` there (a sigmoid saturating towards 1 under probor reaches
        // 1 - 1e-13 over a fifth of the range, issue 14), so which of its
        // points reach is decided by rounding too.
        let in_plateau = |t: f64| set.plateaus.iter().any(|&(a, b)| t >= a && t <= b);
        let beside = set.points.iter().any(|&x| {
            [x - step, x + step].into_iter().any(|t| {
                t >= self.lo
                    && t <= self.hi
                    && !in_plateau(t)
                    && varying.iter().any(|&(u, v)| t > u && t < v)
                    && self.at(t) >= reach
            })
        });
        if beside && !set.flat_to_rounding {
            set.flat_to_rounding = true;
            set.rounding_reason = "a point beside which the aggregate stays within TIE H";
        }
        set.numeric &= set.plateaus.is_empty();
        // A maximum at a stretch end is also found by the search inside the
        // stretch, a hair away; a smooth maximum a hair from a stretch end
        // leaves the end within `TIE H` too: one point, the higher (the
        // first was kept before, which picked the end when the maximum lay
        // to its right). Where the two are equal to rounding (64 eps H) the
        // search cannot tell them apart, and the stretch end, placed from
        // the formulas, is kept (as exact mode does, docs/fuzzy.md).
        let near = 1e-7 * (self.hi - self.lo);
        let mut pts: Vec<(f64, f64, bool)> = Vec::new();
        for (k, (x, y)) in cands.iter().zip(&vals).enumerate() {
            if *y >= reach {
                pts.push((*x, *y, k >= first_numeric));
            }
        }
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut merged: Vec<(f64, f64, bool)> = Vec::new();
        for p in pts {
            match merged.last_mut() {
                Some(last) if p.0 - last.0 <= near => {
                    let tie = (p.1 - last.1).abs() <= 64.0 * f64::EPSILON * height;
                    let better = if tie { last.2 && !p.2 } else { p.1 > last.1 };
                    if better {
                        *last = p;
                    }
                }
                _ => merged.push(p),
            }
        }
        set.points = merged.iter().map(|p| p.0).collect();
        set.numeric = set.plateaus.is_empty() && merged.iter().any(|p| p.2);
        // Plateau ends where the aggregate outside stays within rounding of
        // the height over the test's tolerance: the crossing is placed by
        // the rounding of the term's values, not by its formula (a gaussmf
        // clipped at 1 - 2^-53, one unit below its peak: its plateau is 1e-8
        // wide, and where its ends fall is rounding's choice to 2e-9).
        let span = self.hi - self.lo;
        let delta = ROUNDING_SPAN * span;
        let floor = height - 16.0 * f64::EPSILON * height;
        // Only crossings: at a break of a term's formula (an smf's top, a
        // gauss2mf's centre) the curve meets the plateau tangentially, but
        // the formula places the end.
        let breaks: Vec<f64> = self
            .rules
            .iter()
            .flat_map(|r| turning(r.name, &r.params, self.lo, self.hi))
            .collect();
        let in_plateau = |t: f64| set.plateaus.iter().any(|&(a, b)| t >= a && t <= b);
        let mut exposed = Vec::new();
        for &(a, b) in &set.plateaus {
            for (e, out) in [(a, a - delta), (b, b + delta)] {
                if out >= self.lo && out <= self.hi && !in_plateau(out) {
                    exposed.push(e);
                    if !breaks.contains(&e) && self.at(out) >= floor {
                        set.flat_to_rounding = true;
                        set.rounding_reason = "a plateau end placed by rounding";
                    }
                }
            }
        }
        if !set.plateaus.is_empty() {
            let len: f64 = set.plateaus.iter().map(|(a, b)| b - a).sum();
            let mom = set
                .plateaus
                .iter()
                .map(|(a, b)| 0.5 * (a + b) * (b - a))
                .sum::<f64>()
                / len;
            set.mom_rounding = exposed
                .iter()
                .map(|&e| (e - mom).abs() * 4.0 * (e.abs() * f64::EPSILON).max(f64::MIN_POSITIVE))
                .sum::<f64>()
                / len;
        }
        set
    }
}

/// mom, som or lom of the maximum set (docs/fuzzy.md): where it holds
/// plateaus, their measure-weighted mean and the point of their closure of
/// smallest / largest magnitude, isolated points ignored; otherwise the
/// mean of the points and the one of smallest / largest magnitude; the
/// smaller `x` on a tie in magnitude.
pub fn of_max_set(set: &MaxSet, method: &str) -> Option<f64> {
    let mut cands: Vec<f64> = Vec::new();
    let mean = if !set.plateaus.is_empty() {
        let len: f64 = set.plateaus.iter().map(|(a, b)| b - a).sum();
        for &(a, b) in &set.plateaus {
            cands.extend([a, b]);
            if a < 0.0 && b > 0.0 {
                cands.push(0.0);
            }
        }
        set.plateaus
            .iter()
            .map(|(a, b)| 0.5 * (a + b) * (b - a))
            .sum::<f64>()
            / len
    } else if !set.points.is_empty() {
        cands.extend(&set.points);
        set.points.iter().sum::<f64>() / set.points.len() as f64
    } else {
        return None;
    };
    let better_small = |x: f64, y: f64| x.abs() < y.abs() || (x.abs() == y.abs() && x < y);
    let better_large = |x: f64, y: f64| x.abs() > y.abs() || (x.abs() == y.abs() && x < y);
    let pick = |better: &dyn Fn(f64, f64) -> bool| {
        cands
            .iter()
            .copied()
            .fold(None, |best: Option<f64>, x| match best {
                Some(b) if !better(x, b) => Some(b),
                _ => Some(x),
            })
    };
    match method {
        "mom" => Some(mean),
        "som" => pick(&better_small),
        "lom" => pick(&better_large),
        _ => panic!("not a maximum method: {method}"),
    }
}

/// Exact mode's value for output 0 of `sys` at `x`, by this reference: the
/// middle of the range when no rule fires or the set has zero area.
pub fn exact(sys: &FuzzySystem, x: &[f64]) -> f64 {
    let w = firing(sys, x);
    let [lo, hi] = sys.outputs[0].range;
    let mid = (lo + hi) / 2.0;
    if w.iter().sum::<f64>() == 0.0 {
        return mid;
    }
    let agg = Aggregate::new(sys, 0, &w);
    let Some(m) = moments(&agg) else {
        return mid;
    };
    match sys.defuzz_method.matlab_name() {
        "centroid" => m.centroid,
        "bisector" => m.bisector,
        method => of_max_set(&agg.max_set(), method).unwrap_or(mid),
    }
}

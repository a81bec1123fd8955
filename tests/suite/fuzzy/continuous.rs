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
        Aggregate {
            rules,
            min_imp: sys.imp_method.matlab_name() == "min",
            agg: sys.agg_method.matlab_name(),
            lo,
            hi,
        }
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
    ) -> [f64; 2] {
        let m = 0.5 * (a + b);
        let (l, r) = (0.5 * (a + m), 0.5 * (m + b));
        if depth == 0 || l <= a || r >= b {
            return whole;
        }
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
        let x = rec(f, a, m, fa, fl, fm, left, tol / 2.0, depth - 1);
        let y = rec(f, m, b, fm, fr, fb, right, tol / 2.0, depth - 1);
        [x[0] + y[0], x[1] + y[1]]
    }
    if b <= a {
        return (0.0, 0.0);
    }
    let m = 0.5 * (a + b);
    let (fa, fm, fb) = (f(a), f(m), f(b));
    let r = rec(f, a, b, fa, fm, fb, rule(fa, fm, fb, a, b), tol, 40);
    (r[0], r[1])
}

/// The pieces between consecutive cuts with their area and first moment.
pub fn pieces(agg: &Aggregate) -> Vec<(f64, f64, f64, f64)> {
    let cuts = agg.cuts();
    let f = |y: f64| agg.at(y);
    // 1e-15 per unit length and height: far below the tolerances checked.
    let h = agg.height().max(f64::MIN_POSITIVE);
    cuts.windows(2)
        .filter(|c| c[1] > c[0])
        .map(|c| {
            let tol = 1e-15 * (c[1] - c[0]) * h;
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
    let h = agg.height().max(f64::MIN_POSITIVE);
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
                if simpson(&f, a, m, 1e-16 * (m - a) * h).0 >= need {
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
    let h = agg.height().max(f64::MIN_POSITIVE);
    let mut s = 0.0;
    for c in agg.cuts().windows(2) {
        let (a, b) = (c[0], c[1].min(x));
        if b > a {
            s += simpson(&f, a, b, 1e-16 * (b - a) * h).0;
        }
        if c[1] >= x {
            break;
        }
    }
    s
}

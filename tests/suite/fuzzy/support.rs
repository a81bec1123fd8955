//! An independent, deliberately naive evaluator written straight from
//! MATLAB's definitions (the evaluator `fis.c` of the Fuzzy Logic Toolbox and
//! `defuzz.m`), with no grouping, no precomputed tables and no piecewise
//! analysis, and a reference for the exact continuous defuzzification that
//! integrates the aggregated set adaptively. Shared by the fuzzy tests.
#![allow(dead_code)]

use spw::fuzzy::{Connection, DefuzzMethod, FisKind, FuzzySystem, MembershipFunction};

fn tmin(a: f64, b: f64) -> f64 {
    if a < b { a } else { b }
}

fn tmax(a: f64, b: f64) -> f64 {
    if a > b { a } else { b }
}

fn op(name: &str, a: f64, b: f64) -> f64 {
    match name {
        "min" => tmin(a, b),
        "max" => tmax(a, b),
        "prod" => a * b,
        "probor" => a + b - a * b,
        "sum" => a + b,
        _ => panic!("unknown operator {name}"),
    }
}

fn mu(sys: &FuzzySystem, input: bool, var: usize, term: usize, x: f64) -> f64 {
    let v = if input {
        &sys.inputs[var]
    } else {
        &sys.outputs[var]
    };
    let mf = &v.terms[term].mf;
    assert!(matches!(mf, MembershipFunction::Shape(_)), "not a shape");
    // MATLAB's formulas written again in `continuous`, not the engine's.
    super::continuous::mf(mf.type_name(), &mf.params(), x)
}

/// Firing strength of every rule, weight applied (fis.c `fisComputeFiringStrength`):
/// the fold runs over every input, a don't care counting 1 for AND and 0 for OR.
pub fn firing(sys: &FuzzySystem, x: &[f64]) -> Vec<f64> {
    sys.rules
        .iter()
        .map(|r| {
            let vals: Vec<f64> = r
                .antecedent
                .iter()
                .enumerate()
                .map(|(j, &k)| {
                    if k > 0 {
                        mu(sys, true, j, k as usize - 1, x[j])
                    } else if k == 0 {
                        if r.connection == Connection::And {
                            1.0
                        } else {
                            0.0
                        }
                    } else {
                        1.0 - mu(sys, true, j, (-k) as usize - 1, x[j])
                    }
                })
                .collect();
            let name = match r.connection {
                Connection::And => sys.and_method.matlab_name(),
                Connection::Or => sys.or_method.matlab_name(),
            };
            let mut out = vals[0];
            for &v in &vals[1..] {
                out = op(name, out, v);
            }
            r.weight * out
        })
        .collect()
}

/// The aggregated output set of output `o` at `y` (fis.c `fisFinalOutputMf2`):
/// implication of every rule, folded over all rules in order.
pub fn aggregated(sys: &FuzzySystem, o: usize, w: &[f64], y: f64) -> f64 {
    let imp = sys.imp_method.matlab_name();
    let agg = sys.agg_method.matlab_name();
    let mut out = 0.0;
    for (i, r) in sys.rules.iter().enumerate() {
        let k = r.consequent[o];
        let m = if k > 0 {
            mu(sys, false, o, k as usize - 1, y)
        } else if k < 0 {
            1.0 - mu(sys, false, o, (-k) as usize - 1, y)
        } else {
            0.0
        };
        let v = op(imp, w[i], m);
        out = if i == 0 { v } else { op(agg, out, v) };
    }
    out
}

/// `defuzz(x, mf, type)` as defuzz.m computes it; `None` for zero area.
pub fn matlab_defuzz(x: &[f64], mf: &[f64], method: DefuzzMethod) -> Option<f64> {
    let total: f64 = mf.iter().sum();
    if total == 0.0 {
        return None;
    }
    let max = mf.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let at_max: Vec<f64> = x
        .iter()
        .zip(mf)
        .filter(|(_, m)| **m == max)
        .map(|(x, _)| *x)
        .collect();
    Some(match method {
        DefuzzMethod::Centroid => x.iter().zip(mf).map(|(x, m)| x * m).sum::<f64>() / total,
        DefuzzMethod::Bisector => {
            let mut tmp = 0.0;
            let mut k = 0;
            for (i, m) in mf.iter().enumerate() {
                tmp += m;
                k = i;
                if tmp >= total / 2.0 {
                    break;
                }
            }
            x[k]
        }
        DefuzzMethod::Mom => at_max.iter().sum::<f64>() / at_max.len() as f64,
        // [junk, which] = min(abs(tmp)): the first of the smallest magnitudes.
        DefuzzMethod::Som => {
            let mut best = at_max[0];
            for &v in &at_max {
                if v.abs() < best.abs() {
                    best = v;
                }
            }
            best
        }
        DefuzzMethod::Lom => {
            let mut best = at_max[0];
            for &v in &at_max {
                if v.abs() > best.abs() {
                    best = v;
                }
            }
            best
        }
        _ => panic!("not a Mamdani method"),
    })
}

/// `linspace(lo, hi, n)`.
pub fn linspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| {
            if i == n - 1 {
                hi
            } else {
                lo + (i as f64 * (hi - lo)) / (n - 1) as f64
            }
        })
        .collect()
}

/// MATLAB's evalfis with `NumSamplePoints = n`.
pub fn evalfis(sys: &FuzzySystem, x: &[f64], n: usize) -> Vec<f64> {
    let w = firing(sys, x);
    let total: f64 = w.iter().sum();
    let mid = |o: usize| (sys.outputs[o].range[0] + sys.outputs[o].range[1]) / 2.0;
    if total == 0.0 {
        return (0..sys.outputs.len()).map(mid).collect();
    }
    (0..sys.outputs.len())
        .map(|o| match sys.kind {
            FisKind::Sugeno => {
                let mut twf = 0.0;
                for (i, r) in sys.rules.iter().enumerate() {
                    let k = r.consequent[o];
                    let z = if k == 0 {
                        0.0
                    } else {
                        match &sys.outputs[o].terms[k as usize - 1].mf {
                            MembershipFunction::Constant(c) => *c,
                            MembershipFunction::Linear(p) => {
                                let mut z = 0.0;
                                for (j, xj) in x.iter().enumerate() {
                                    z += xj * p[j];
                                }
                                z + p[x.len()]
                            }
                            _ => panic!(),
                        }
                    };
                    twf += w[i] * z;
                }
                if sys.defuzz_method == DefuzzMethod::Wtsum {
                    twf
                } else {
                    twf / total
                }
            }
            FisKind::Mamdani => {
                let [lo, hi] = sys.outputs[o].range;
                let xs = linspace(lo, hi, n);
                let mf: Vec<f64> = xs.iter().map(|&y| aggregated(sys, o, &w, y)).collect();
                matlab_defuzz(&xs, &mf, sys.defuzz_method).unwrap_or(mid(o))
            }
        })
        .collect()
}

/// The output range cut into cells on each of which `f` is one smooth
/// piece, with `(a, b, integral of f, integral of x f)` per cell, by adaptive
/// subdivision from 8192 equal cells, also cut at the `seeds` (the output
/// membership functions' parameters and midpoints: narrow features of the
/// aggregate, a weak term seen only where its neighbours vanish, sit there). A cell is accepted when the quadratic
/// through `f(a), f(m), f(b)` predicts `f` at the quarter points to 1e-13: a
/// continuous piecewise quadratic with one kink inside can never pass that
/// test (the three agreements would make both sides the same quadratic), and
/// smooth functions pass once the cell is small. Accepted cells are
/// integrated by Boole's rule (exact to degree 5).
pub fn cells(f: &dyn Fn(f64) -> f64, lo: f64, hi: f64, seeds: &[f64]) -> Vec<(f64, f64, f64, f64)> {
    fn boole(f: &[f64; 5], a: f64, b: f64) -> (f64, f64) {
        let h = (b - a) / 4.0;
        let w = [7.0, 32.0, 12.0, 32.0, 7.0];
        let mut s0 = 0.0;
        let mut s1 = 0.0;
        for i in 0..5 {
            let x = a + h * i as f64;
            s0 += w[i] * f[i];
            s1 += w[i] * f[i] * x;
        }
        (s0 * 2.0 * h / 45.0, s1 * 2.0 * h / 45.0)
    }
    fn rec(
        f: &dyn Fn(f64) -> f64,
        a: f64,
        b: f64,
        v: [f64; 3],
        depth: u32,
        out: &mut Vec<(f64, f64, f64, f64)>,
    ) {
        let m = 0.5 * (a + b);
        let (q1, q3) = (0.5 * (a + m), 0.5 * (m + b));
        let (f1, f3) = (f(q1), f(q3));
        // The quadratic through (a, v0), (m, v1), (b, v2) at the quarter points.
        let p1 = 0.375 * v[0] + 0.75 * v[1] - 0.125 * v[2];
        let p3 = -0.125 * v[0] + 0.75 * v[1] + 0.375 * v[2];
        if depth == 0 || ((p1 - f1).abs() <= 1e-13 && (p3 - f3).abs() <= 1e-13) {
            let (i0, i1) = boole(&[v[0], f1, v[1], f3, v[2]], a, b);
            out.push((a, b, i0, i1));
            return;
        }
        rec(f, a, m, [v[0], f1, v[1]], depth - 1, out);
        rec(f, m, b, [v[1], f3, v[2]], depth - 1, out);
    }
    let n = 8192;
    let mut edges: Vec<f64> = (0..=n)
        .map(|i| lo + (hi - lo) * i as f64 / n as f64)
        .collect();
    edges.extend(seeds.iter().copied().filter(|s| *s > lo && *s < hi));
    edges.sort_by(f64::total_cmp);
    edges.dedup();
    let mut out = Vec::new();
    for w in edges.windows(2) {
        let (u, v) = (w[0], w[1]);
        rec(f, u, v, [f(u), f(0.5 * (u + v)), f(v)], 60, &mut out);
    }
    out
}

/// Every parameter of the output's terms and the midpoints of consecutive ones.
pub fn seeds(sys: &FuzzySystem, o: usize) -> Vec<f64> {
    let mut v = Vec::new();
    for t in &sys.outputs[o].terms {
        let p = t.mf.params();
        v.extend_from_slice(&p);
        v.extend(p.windows(2).map(|w| 0.5 * (w[0] + w[1])));
    }
    v
}

/// `(integral of f, integral of x f)` over `[lo, hi]` (see [`cells`]).
pub fn integrate(f: &dyn Fn(f64) -> f64, lo: f64, hi: f64, seeds: &[f64]) -> (f64, f64) {
    cells(f, lo, hi, seeds)
        .iter()
        .fold((0.0, 0.0), |acc, c| (acc.0 + c.2, acc.1 + c.3))
}

/// Continuous centroid and bisector of output `o`, from the pointwise
/// aggregated set (`None`: zero area).
pub fn exact_centroid_bisector(sys: &FuzzySystem, x: &[f64], o: usize) -> Option<(f64, f64)> {
    let w = firing(sys, x);
    let [lo, hi] = sys.outputs[o].range;
    let f = |y: f64| aggregated(sys, o, &w, y);
    let cells = cells(&f, lo, hi, &seeds(sys, o));
    let area: f64 = cells.iter().map(|c| c.2).sum();
    let first: f64 = cells.iter().map(|c| c.3).sum();
    if area <= 0.0 {
        return None;
    }
    // Bisector: the cell where the running area passes half, then bisection
    // inside it (one smooth piece: Boole's rule on [a, x] is exact enough).
    let mut cum = 0.0;
    for &(a, b, ia, _) in &cells {
        if cum + ia >= area / 2.0 {
            let need = area / 2.0 - cum;
            let part = |x: f64| {
                let h = (x - a) / 4.0;
                let v: Vec<f64> = (0..5).map(|i| f(a + h * i as f64)).collect();
                (7.0 * v[0] + 32.0 * v[1] + 12.0 * v[2] + 32.0 * v[3] + 7.0 * v[4]) * 2.0 * h / 45.0
            };
            let (mut l, mut r) = (a, b);
            for _ in 0..80 {
                let m = 0.5 * (l + r);
                if part(m) >= need {
                    r = m;
                } else {
                    l = m;
                }
            }
            return Some((first / area, r));
        }
        cum += ia;
    }
    Some((first / area, hi))
}

/// A leaf of [`partition`]: `[a, b]`, its area and first moment, and `f` at
/// the nine points `a + k (b - a) / 8`.
#[derive(Clone, Copy, Debug)]
pub struct Leaf {
    pub a: f64,
    pub b: f64,
    pub area: f64,
    pub first: f64,
    pub f: [f64; 9],
}

/// Boole's rule (exact to degree 5) on five equally spaced values over `[a, b]`.
fn boole5(v: &[f64], a: f64, b: f64) -> (f64, f64) {
    let h = (b - a) / 4.0;
    let w = [7.0, 32.0, 12.0, 32.0, 7.0];
    let (mut s0, mut s1) = (0.0, 0.0);
    for i in 0..5 {
        let x = a + h * i as f64;
        s0 += w[i] * v[i];
        s1 += w[i] * v[i] * x;
    }
    (s0 * 2.0 * h / 45.0, s1 * 2.0 * h / 45.0)
}

/// The range cut adaptively for the integrals of `f` and `x f`: from 512
/// equal cells (and cuts at the `seeds`), a cell is split until Boole's rule
/// on it and on its two halves agree to 1e-14 per unit length, plus what
/// rounding of the sample positions explains (a kink keeps
/// splitting its cell down to 1e-12 of the scale, where rounding of the
/// sample positions takes over; a smooth stretch stops early). An
/// independent reference: no knowledge of the pieces, only values of `f`.
pub fn partition(f: &dyn Fn(f64) -> f64, lo: f64, hi: f64, seeds: &[f64]) -> Vec<Leaf> {
    fn rec(f: &dyn Fn(f64) -> f64, a: f64, b: f64, v: [f64; 5], depth: u32, out: &mut Vec<Leaf>) {
        let h = (b - a) / 8.0;
        let mut s = [0.0; 9];
        for k in 0..9 {
            s[k] = if k % 2 == 0 {
                v[k / 2]
            } else {
                f(a + h * k as f64)
            };
        }
        let m = 0.5 * (a + b);
        let whole = boole5(&v, a, b);
        let l = boole5(&s[0..5], a, m);
        let r = boole5(&s[4..9], m, b);
        let (area, first) = (l.0 + r.0, l.1 + r.1);
        let len = b - a;
        let scale = 1.0 + a.abs().max(b.abs());
        // The sample positions are rounded to about eps * scale: on a steep
        // stretch that alone moves the rules by eps * scale * (variation).
        let variation: f64 = s.windows(2).map(|p| (p[1] - p[0]).abs()).sum();
        let tol = 1e-14 * len + 16.0 * f64::EPSILON * scale * variation;
        let ok = (area - whole.0).abs() <= tol && (first - whole.1).abs() <= tol * scale;
        // Below 1e-12 of the scale the sample positions themselves are
        // rounded: a kink there costs at most its slope jump times len^2.
        let tiny = len <= 1e-12 * scale;
        if depth == 0 || ok || tiny || m <= a || m >= b {
            out.push(Leaf {
                a,
                b,
                area,
                first,
                f: s,
            });
            assert!(
                out.len() < 4_000_000,
                "the reference partition does not converge"
            );
            return;
        }
        rec(f, a, m, [s[0], s[1], s[2], s[3], s[4]], depth - 1, out);
        rec(f, m, b, [s[4], s[5], s[6], s[7], s[8]], depth - 1, out);
    }
    let n = 512;
    let mut edges: Vec<f64> = (0..=n)
        .map(|i| lo + (hi - lo) * i as f64 / n as f64)
        .collect();
    edges[n] = hi;
    edges.extend(seeds.iter().copied().filter(|s| *s > lo && *s < hi));
    edges.sort_by(f64::total_cmp);
    edges.dedup();
    let mut out = Vec::new();
    for w in edges.windows(2) {
        let (a, b) = (w[0], w[1]);
        let q = (b - a) / 4.0;
        let v = [f(a), f(a + q), f(a + 2.0 * q), f(a + 3.0 * q), f(b)];
        rec(f, a, b, v, 60, &mut out);
    }
    out
}

/// Golden-section search for the largest value of `f` on `[a, b]`.
fn golden_max(f: &dyn Fn(f64) -> f64, mut a: f64, mut b: f64) -> (f64, f64) {
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let mut best = if f(a) >= f(b) { (f(a), a) } else { (f(b), b) };
    let (mut x1, mut x2) = (b - r * (b - a), a + r * (b - a));
    let (mut f1, mut f2) = (f(x1), f(x2));
    for _ in 0..120 {
        if f1 < f2 {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + r * (b - a);
            f2 = f(x2);
        } else {
            b = x2;
            x2 = x1;
            f2 = f1;
            x1 = b - r * (b - a);
            f1 = f(x1);
        }
    }
    for (y, x) in [(f1, x1), (f2, x2)] {
        if y > best.0 {
            best = (y, x);
        }
    }
    // Comparing values places a smooth maximum only to about sqrt(eps);
    // the sign of a central difference places it to about eps / h.
    let h = 1e-6 * (1.0 + best.1.abs());
    let slope = |x: f64| f(x + h) - f(x - h);
    let (mut l, mut r) = (best.1 - 1e3 * h, best.1 + 1e3 * h);
    if l > a && r < b && slope(l) > 0.0 && slope(r) < 0.0 {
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
        if f(m) >= best.0 - 1e-15 {
            best = (f(m).max(best.0), m);
        }
    }
    best
}

/// The boundary between `out_x` (predicate false) and `in_x` (true), by bisection.
fn edge(pred: &dyn Fn(f64) -> bool, mut out_x: f64, mut in_x: f64) -> f64 {
    for _ in 0..200 {
        let m = 0.5 * (out_x + in_x);
        if m == out_x || m == in_x {
            break;
        }
        if pred(m) {
            in_x = m;
        } else {
            out_x = m;
        }
    }
    in_x
}

/// The exact (continuous) defuzzified value of a pointwise function `f` on
/// `[lo, hi]` by `method`, from [`partition`]; `None` for zero area.
///
/// The set of maxima: the height `H` is the largest sample (refined by
/// golden-section search around every high local maximum); the points
/// within 1e-9 H of it form components; a component whose core (within
/// 1e-12 H, the engine's tolerance) is nearly as wide as it is a plateau
/// (a flat top is flat in floating point), otherwise a peak, located by
/// golden-section search. mom is the length-weighted mean of the plateaus,
/// or the mean of the peaks when there is none; som / lom the candidate of
/// smallest / largest magnitude (plateau ends, 0 inside one, peaks).
pub fn exact_defuzz(
    f: &dyn Fn(f64) -> f64,
    lo: f64,
    hi: f64,
    seeds: &[f64],
    method: DefuzzMethod,
) -> Option<f64> {
    let leaves = partition(f, lo, hi, seeds);
    let area: f64 = leaves.iter().map(|c| c.area).sum();
    let first: f64 = leaves.iter().map(|c| c.first).sum();
    if area <= 0.0 {
        return None;
    }
    match method {
        DefuzzMethod::Centroid => return Some(first / area),
        DefuzzMethod::Bisector => {
            let mut cum = 0.0;
            for c in &leaves {
                if cum + c.area >= area / 2.0 {
                    let need = area / 2.0 - cum;
                    if need <= 0.0 {
                        return Some(c.a);
                    }
                    let part = |x: f64| {
                        let q = (x - c.a) / 4.0;
                        let v: Vec<f64> = (0..5).map(|i| f(c.a + q * i as f64)).collect();
                        boole5(&v, c.a, x).0
                    };
                    return Some(edge(&|x| part(x) >= need, c.a, c.b));
                }
                cum += c.area;
            }
            return Some(hi);
        }
        _ => {}
    }
    // Samples in increasing x.
    let mut xs: Vec<(f64, f64)> = Vec::with_capacity(leaves.len() * 8 + 1);
    for c in &leaves {
        let h = (c.b - c.a) / 8.0;
        for k in 0..8 {
            xs.push((c.a + h * k as f64, c.f[k]));
        }
    }
    xs.push((hi, leaves.last().unwrap().f[8]));
    let h0 = xs.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
    let mut top = h0;
    let mut refined = Vec::new();
    for i in 1..xs.len().saturating_sub(1) {
        if xs[i].1 >= xs[i - 1].1 && xs[i].1 >= xs[i + 1].1 && xs[i].1 >= 0.9 * h0 {
            let (v, x) = golden_max(f, xs[i - 1].0, xs[i + 1].0);
            top = top.max(v);
            refined.push((x, v));
        }
    }
    // The refined maxima join the samples, so that a peak between samples
    // forms its own component.
    xs.extend(refined);
    xs.sort_by(|p, q| p.0.total_cmp(&q.0));
    let band = top - 1e-9 * top.max(1.0);
    let core = top - 1e-12 * top.max(1.0);
    let mut plateaus: Vec<(f64, f64)> = Vec::new();
    let mut peaks: Vec<f64> = Vec::new();
    let mut i = 0;
    while i < xs.len() {
        if xs[i].1 < band {
            i += 1;
            continue;
        }
        let start = i;
        while i + 1 < xs.len() && xs[i + 1].1 >= band {
            i += 1;
        }
        let end = i;
        i += 1;
        let left_out = if start > 0 { xs[start - 1].0 } else { lo };
        let right_out = if end + 1 < xs.len() {
            xs[end + 1].0
        } else {
            hi
        };
        let in_band = |x: f64| f(x) >= band;
        let bl = if start > 0 {
            edge(&in_band, left_out, xs[start].0)
        } else {
            lo
        };
        let br = if end + 1 < xs.len() {
            edge(&in_band, right_out, xs[end].0)
        } else {
            hi
        };
        let (peak_v, peak_x) = golden_max(f, bl, br);
        let (best_v, best_x) = (start..=end)
            .map(|k| (xs[k].1, xs[k].0))
            .chain([(peak_v, peak_x)])
            .fold(
                (f64::NEG_INFINITY, 0.0),
                |a, b| if b.0 > a.0 { b } else { a },
            );
        if best_v < core {
            continue; // below the engine's tolerance of the height
        }
        let in_core = |x: f64| f(x) >= core;
        let cl = if in_core(bl) {
            bl
        } else {
            edge(&in_core, bl, best_x)
        };
        let cr = if in_core(br) {
            br
        } else {
            edge(&in_core, br, best_x)
        };
        if br > bl && cr - cl >= 0.9 * (br - bl) {
            plateaus.push((cl, cr));
        } else {
            peaks.push(best_x);
        }
    }
    let mut candidates: Vec<f64> = peaks.clone();
    for &(l, r) in &plateaus {
        candidates.extend([l, r]);
        if l < 0.0 && r > 0.0 {
            candidates.push(0.0);
        }
    }
    let pick = |better: &dyn Fn(f64, f64) -> bool| {
        let mut best = candidates[0];
        for &c in &candidates[1..] {
            if better(c, best) || (c.abs() == best.abs() && c < best) {
                best = c;
            }
        }
        best
    };
    Some(match method {
        DefuzzMethod::Mom if !plateaus.is_empty() => {
            let len: f64 = plateaus.iter().map(|(l, r)| r - l).sum();
            plateaus
                .iter()
                .map(|(l, r)| 0.5 * (l + r) * (r - l))
                .sum::<f64>()
                / len
        }
        DefuzzMethod::Mom => peaks.iter().sum::<f64>() / peaks.len() as f64,
        DefuzzMethod::Som => pick(&|c, b| c.abs() < b.abs()),
        _ => pick(&|c, b| c.abs() > b.abs()),
    })
}

/// The exact evalfis: every output of `sys` at `x` with continuous
/// defuzzification by [`exact_defuzz`] of the naive pointwise aggregate.
pub fn exact_evalfis(sys: &FuzzySystem, x: &[f64]) -> Vec<f64> {
    let w = firing(sys, x);
    let total: f64 = w.iter().sum();
    (0..sys.outputs.len())
        .map(|o| {
            let [lo, hi] = sys.outputs[o].range;
            let mid = (lo + hi) / 2.0;
            if total == 0.0 {
                return mid;
            }
            let f = |y: f64| aggregated(sys, o, &w, y);
            exact_defuzz(&f, lo, hi, &seeds(sys, o), sys.defuzz_method).unwrap_or(mid)
        })
        .collect()
}

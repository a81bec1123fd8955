//! An independent, deliberately naive evaluator written straight from
//! MATLAB's definitions (the evaluator `fis.c` of the Fuzzy Logic Toolbox and
//! `defuzz.m`), with no grouping, no precomputed tables and no piecewise
//! analysis, and the continuous centroid and bisector of the pointwise
//! aggregate by adaptive Boole quadrature (the default system's tests).
//! Exact mom, som and lom, and the random systems, are held against
//! `continuous`.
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

//! Defuzzification of a sampled fuzzy set, as MATLAB's `defuzz(x, mf, type)`
//! (Fuzzy Logic Toolbox `defuzz.m`, and the same rules in its evaluator
//! `fis.c`): the definitions evalfis applies to the `NumSamplePoints` samples
//! of a Mamdani output.

use super::system::DefuzzMethod;

/// MATLAB's `linspace(lo, hi, n)`: `lo + (i (hi - lo)) / (n - 1)`, both ends exact.
pub fn linspace_into(lo: f64, hi: f64, out: &mut [f64]) {
    let n = out.len();
    if n == 0 {
        return;
    }
    if n == 1 {
        out[0] = hi;
        return;
    }
    let n1 = (n - 1) as f64;
    for (i, x) in out.iter_mut().enumerate() {
        *x = lo + (i as f64 * (hi - lo)) / n1;
    }
    out[0] = lo;
    out[n - 1] = hi;
}

/// The crisp value of the sampled set `mu` over the points `x` (ascending), or
/// `None` when the set has zero area (`sum(mu) == 0`), where MATLAB's evalfis
/// returns the middle of the output range instead.
///
/// - centroid: `sum(mu .* x) / sum(mu)`;
/// - bisector: the first `x(k)` at which the running sum of `mu` reaches half of `sum(mu)`;
/// - mom: the mean of the `x` where `mu == max(mu)`;
/// - som / lom: of those `x`, the one of smallest / largest `|x|` (first one on a tie),
///   as `defuzz.m` and `fis.c` compute it (the documentation says "smallest value").
///
/// `Wtaver` and `Wtsum` are not defined on a sampled set and give `None`.
pub fn defuzz_sampled(x: &[f64], mu: &[f64], method: DefuzzMethod) -> Option<f64> {
    let n = x.len().min(mu.len());
    let (x, mu) = (&x[..n], &mu[..n]);
    let mut total = 0.0;
    if method == DefuzzMethod::Centroid {
        // Both sums in one pass, each added in the order of its own loop (the
        // same bits as two passes): the two chains of additions overlap
        // instead of running one after the other.
        let mut sum = 0.0;
        for (&m, &xi) in mu.iter().zip(x) {
            total += m;
            sum += m * xi;
        }
        return (total != 0.0).then(|| sum / total);
    }
    for &m in mu {
        total += m;
    }
    if total == 0.0 || n == 0 {
        return None;
    }
    match method {
        // Returned above.
        DefuzzMethod::Centroid => None,
        DefuzzMethod::Bisector => {
            let half = total / 2.0;
            let mut sub = 0.0;
            for (k, &m) in mu.iter().enumerate() {
                sub += m;
                if sub >= half {
                    return Some(x[k]);
                }
            }
            Some(x[n - 1])
        }
        DefuzzMethod::Mom => {
            let top = mu.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let mut sum = 0.0;
            let mut count = 0usize;
            for (&m, &xi) in mu.iter().zip(x) {
                if m == top {
                    sum += xi;
                    count += 1;
                }
            }
            Some(sum / count as f64)
        }
        DefuzzMethod::Som | DefuzzMethod::Lom => {
            let top = mu.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let smallest = method == DefuzzMethod::Som;
            let mut best: Option<f64> = None;
            for (&m, &xi) in mu.iter().zip(x) {
                if m == top {
                    let better = match best {
                        None => true,
                        Some(b) if smallest => xi.abs() < b.abs(),
                        Some(b) => xi.abs() > b.abs(),
                    };
                    if better {
                        best = Some(xi);
                    }
                }
            }
            best
        }
        DefuzzMethod::Wtaver | DefuzzMethod::Wtsum => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_computed_sampled_defuzzification() {
        let x = [-2.0, -1.0, 0.0, 1.0, 2.0];
        let mu = [0.0, 0.5, 1.0, 1.0, 0.5];
        // centroid: (-0.5 + 0 + 1 + 1) / 3 = 0.5
        assert_eq!(defuzz_sampled(&x, &mu, DefuzzMethod::Centroid), Some(0.5));
        // running sums 0, .5, 1.5 >= 1.5 (half of 3) at x = 0
        assert_eq!(defuzz_sampled(&x, &mu, DefuzzMethod::Bisector), Some(0.0));
        assert_eq!(defuzz_sampled(&x, &mu, DefuzzMethod::Mom), Some(0.5));
        assert_eq!(defuzz_sampled(&x, &mu, DefuzzMethod::Som), Some(0.0));
        assert_eq!(defuzz_sampled(&x, &mu, DefuzzMethod::Lom), Some(1.0));
        // Magnitude, not position: the maximisers -2 and 1 give som 1, lom -2.
        let mu2 = [1.0, 0.0, 0.0, 1.0, 0.0];
        assert_eq!(defuzz_sampled(&x, &mu2, DefuzzMethod::Som), Some(1.0));
        assert_eq!(defuzz_sampled(&x, &mu2, DefuzzMethod::Lom), Some(-2.0));
        // A tie in magnitude keeps the first: -1 before 1.
        let mu3 = [0.0, 1.0, 0.0, 1.0, 0.0];
        assert_eq!(defuzz_sampled(&x, &mu3, DefuzzMethod::Som), Some(-1.0));
        assert_eq!(defuzz_sampled(&x, &mu3, DefuzzMethod::Mom), Some(0.0));
        assert_eq!(defuzz_sampled(&x, &[0.0; 5], DefuzzMethod::Centroid), None);
    }

    #[test]
    fn linspace_matches_matlab() {
        let mut x = [0.0; 101];
        linspace_into(-3.0, 3.0, &mut x);
        assert_eq!(x[0], -3.0);
        assert_eq!(x[100], 3.0);
        assert_eq!(x[50], 0.0);
        assert!((x[1] - (-2.94)).abs() < 1e-15);
    }
}

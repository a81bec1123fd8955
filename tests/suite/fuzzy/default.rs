//! The default self-tuning system (docs/control.md): outputs worked out
//! by hand, the shipped .fis file, MATLAB's sampled numerics to 1e-12 and
//! the exact continuous mode against an adaptive-quadrature reference.

use super::support as reference;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use spw::fuzzy::{
    CompiledSystem, DefuzzMethod, FuzzySystem, Resolution, default_self_tuning, load_fis,
};

fn fis_path() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fis/self_tuning_pd.fis")
}

fn eval(sys: &FuzzySystem, res: Resolution, x: [f64; 2]) -> Vec<f64> {
    CompiledSystem::new(sys, res).unwrap().eval(&x).unwrap()
}

/// At E = EC = 0: E is NS 0.5, ZO 1, PS 0.5 (NS = trimf[-3 -1 1] gives
/// (1 - 0)/2; PS likewise), and the same for EC. The nine rules that fire
/// (min of the two memberships) give, per output term, the largest strength:
///
/// dKp: PM 0.5 (NS,NS), PS 0.5 (NS,ZO | ZO,NS), ZO 1 (ZO,ZO; also NS,PS and
/// PS,NS at 0.5), NS 0.5 (ZO,PS | PS,ZO | PS,PS). On the [-3, 3] scale (dKp
/// is that divided by 10) the clipped sets are NS trimf[-3 -1 1] at 0.5, ZO
/// trimf[-2 0 2] at 1, PS trimf[-1 1 3] at 0.5, PM trimf[0 2 3] at 0.5, and
/// their maximum is, piece by piece:
///   [-3,-2] (x+3)/2: area 1/4, moment -7/12;   [-2,-1] 1/2: area 1/2, moment -3/4;
///   [-1, 0] (x+2)/2: area 3/4, moment -1/3;    [ 0, 1] (2-x)/2: area 3/4, moment 1/3;
///   [ 1,2.5] 1/2: area 3/4, moment 21/16;      [2.5,3] 3-x: area 1/8, moment 1/3.
/// Area 25/8, moment 5/16: centroid 1/10, so dKp = 0.01 exactly.
///
/// dKd: NM 0.5 (NS,NS | NS,ZO), NS 1 (ZO,ZO; also NS,PS, ZO,NS, ZO,PS), ZO 0.5
/// (PS row). Clipped NM trimf[-3 -2 0] at 0.5, NS trimf[-3 -1 1] at 1, ZO
/// trimf[-2 0 2] at 0.5; their maximum:
///   [-3,-2.5] x+3: area 1/8, moment -1/3;       [-2.5,-2] 1/2: area 1/4, moment -9/16;
///   [-2,-1] (x+3)/2: area 3/4, moment -13/12;   [-1, 0] (1-x)/2: area 3/4, moment -5/12;
///   [ 0, 1] 1/2: area 1/2, moment 1/4;          [ 1, 2] (2-x)/2: area 1/4, moment 1/3.
/// Area 21/8, moment -29/16: dKd = -29/42.
#[test]
fn origin_worked_out_by_hand() {
    let y = eval(&default_self_tuning(), Resolution::Exact, [0.0, 0.0]);
    assert!((y[0] - 0.01).abs() < 1e-14, "dKp = {}", y[0]);
    assert!((y[1] - (-29.0 / 42.0)).abs() < 1e-14, "dKd = {}", y[1]);
}

/// At E = 1, EC = -0.5: E is ZO 0.5, PS 1, PM 0.5 (PS = trimf[-1 1 3] peaks at 1,
/// NS = trimf[-3 -1 1] is 0 there); EC is NM 0.25, NS 0.75, ZO 0.75, PS 0.25.
///
/// dKp rows ZO, PS, PM and columns NM..PS give the levels PM 0.25, PS 0.5,
/// ZO 0.75, NS 0.75, NM 0.5. On the [-3, 3] scale the maximum of the clipped
/// NM, NS, ZO, PS, PM is:
///   [-3,-2.5] x+3: 1/8, -1/3;        [-2.5,-2] 1/2: 1/4, -9/16;
///   [-2,-1.5] (x+3)/2: 5/16, -13/24; [-1.5,-0.5] 3/4: 3/4, -3/4;
///   [-0.5,0.5] 3/4: 3/4, 0;          [0.5,1] (2-x)/2: 5/16, 11/48;
///   [1,2] 1/2: 1/2, 3/4;             [2,2.5] (3-x)/2: 3/16, 5/12;
///   [2.5,2.75] 1/4: 1/16, 21/128;    [2.75,3] 3-x: 1/32, 17/192
/// (area, moment). Area 105/32, moment -69/128: centroid -23/140, dKp = -23/1400.
///
/// dKd: NS 0.5, ZO 0.75, PS 0.5: NS trimf[-3 -1 1] and PS trimf[-1 1 3] at the
/// same level are mirror images and ZO is symmetric, so dKd = 0.
#[test]
fn an_off_centre_point_worked_out_by_hand() {
    let y = eval(&default_self_tuning(), Resolution::Exact, [1.0, -0.5]);
    assert!((y[0] - (-23.0 / 1400.0)).abs() < 1e-14, "dKp = {}", y[0]);
    assert!(y[1].abs() < 1e-14, "dKd = {}", y[1]);
}

/// E = EC = 3 (the corner): E and EC are PB 1 only (PM trimf[0 2 3] is 0 at
/// c = 3), so one rule fires: PB,PB -> dKp NB, dKd PB, at strength 1. The
/// output is the centroid of the whole zmf / smf. For smf[1 3] on [-3, 3]
/// (0 below 1): area = int_1^3 smf = 1 (the S-curve is odd about (2, 1/2)),
/// moment = int_1^2 2((x-1)/2)^2 x dx + int_2^3 (1 - 2((x-3)/2)^2) x dx
///        = 7/24 + 51/24 = 29/12, so dKd = 29/12; dKp, the mirror image on
/// [-0.3, 0.3], is -29/120.
#[test]
fn the_corner_fires_one_rule() {
    let y = eval(&default_self_tuning(), Resolution::Exact, [3.0, 3.0]);
    assert!((y[0] - (-29.0 / 120.0)).abs() < 1e-14, "dKp = {}", y[0]);
    assert!((y[1] - 29.0 / 12.0).abs() < 1e-14, "dKd = {}", y[1]);
}

#[test]
fn the_shipped_file_is_the_built_in_system() {
    let file = load_fis(&fis_path()).unwrap();
    let code = default_self_tuning();
    assert_eq!(file, code);
    // And the two evaluate identically, bit for bit, sampled and exact.
    for res in [Resolution::Sampled(101), Resolution::Exact] {
        let a = CompiledSystem::new(&file, res).unwrap();
        let b = CompiledSystem::new(&code, res).unwrap();
        for e in [-3.0, -1.7, -0.2, 0.0, 0.9, 2.5, 3.0] {
            for ec in [-3.0, -2.2, 0.0, 0.4, 1.1, 3.0] {
                assert_eq!(a.eval(&[e, ec]).unwrap(), b.eval(&[e, ec]).unwrap());
            }
        }
    }
}

fn random_points(n: usize, seed: u64, span: f64) -> Vec<[f64; 2]> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| [rng.random_range(-span..span), rng.random_range(-span..span)])
        .collect()
}

#[test]
fn sampled_equals_matlabs_definition() {
    // MATLAB: x = linspace(min, max, N), the aggregated set on x, then defuzz.m.
    // Every method, several N, points inside and outside [-3, 3].
    let mut pts = random_points(60, 1, 3.4);
    pts.extend([
        [0.0, 0.0],
        [1.0, -0.5],
        [3.0, 3.0],
        [-3.0, 1.0],
        [2.0, -2.0],
        [-4.0, 5.0],
    ]);
    for method in [
        DefuzzMethod::Centroid,
        DefuzzMethod::Bisector,
        DefuzzMethod::Mom,
        DefuzzMethod::Som,
        DefuzzMethod::Lom,
    ] {
        let mut sys = default_self_tuning();
        sys.defuzz_method = method;
        for n in [101, 11, 2, 1001] {
            let c = CompiledSystem::new(&sys, Resolution::Sampled(n)).unwrap();
            for p in &pts {
                let ours = c.eval(p).unwrap();
                let matlab = reference::evalfis(&sys, p, n);
                for o in 0..2 {
                    assert!(
                        (ours[o] - matlab[o]).abs() <= 1e-12,
                        "{method:?} N={n} at {p:?}, output {o}: {} vs MATLAB {}",
                        ours[o],
                        matlab[o]
                    );
                }
            }
        }
    }
}

#[test]
fn exact_centroid_and_bisector_match_adaptive_quadrature() {
    let mut sys = default_self_tuning();
    let mut bis = default_self_tuning();
    bis.defuzz_method = DefuzzMethod::Bisector;
    let centroid = CompiledSystem::new(&sys, Resolution::Exact).unwrap();
    let bisector = CompiledSystem::new(&bis, Resolution::Exact).unwrap();
    // Random points, and points where a term barely fires (its plateau shows
    // only in a narrow notch) or the inputs sit on break points.
    let mut pts = vec![
        [0.999_417_073_589_484_1, -0.568_658_544_204_481_6],
        [1.0 - 1e-6, 0.3],
        [-2.0 + 1e-9, 1.5],
        [1.0, 2.0],
        [-1.0, -1.0],
        [2.999_999, -2.999_999],
    ];
    pts.extend(random_points(34, 2, 3.2));
    for (k, p) in pts.iter().enumerate() {
        let c = centroid.eval(p).unwrap();
        let b = bisector.eval(p).unwrap();
        for o in 0..2 {
            let (rc, rb) = reference::exact_centroid_bisector(&sys, p, o).unwrap();
            assert!(
                (c[o] - rc).abs() < 1e-9,
                "centroid at {p:?}, output {o}: {} vs {rc}",
                c[o]
            );
            if k < 12 {
                assert!(
                    (b[o] - rb).abs() < 1e-9,
                    "bisector at {p:?}, output {o}: {} vs {rb}",
                    b[o]
                );
            }
        }
    }
    // Prod implication and sum aggregation take other paths through the engine.
    sys.imp_method = spw::fuzzy::ImpMethod::Prod;
    sys.agg_method = spw::fuzzy::AggMethod::Sum;
    let c = CompiledSystem::new(&sys, Resolution::Exact).unwrap();
    for p in random_points(10, 3, 3.0) {
        for (o, y) in c.eval(&p).unwrap().into_iter().enumerate() {
            let (rc, _) = reference::exact_centroid_bisector(&sys, &p, o).unwrap();
            assert!(
                (y - rc).abs() < 1e-9,
                "prod/sum centroid at {p:?}: {y} vs {rc}"
            );
        }
    }
}

/// The maximising set of the aggregated output, located independently: a
/// dense scan for the stretches at the height, each end refined by bisection.
fn max_set_reference(sys: &FuzzySystem, x: &[f64; 2], o: usize) -> (f64, f64, f64) {
    let w = reference::firing(sys, x);
    let [lo, hi] = sys.outputs[o].range;
    let f = |y: f64| reference::aggregated(sys, o, &w, y);
    let n = 20_001;
    let ys: Vec<f64> = (0..n)
        .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
        .collect();
    let vals: Vec<f64> = ys.iter().map(|&y| f(y)).collect();
    let top = vals.iter().cloned().fold(0.0, f64::max);
    let at_top = |y: f64| f(y) >= top - 1e-12;
    let refine = |mut inside: f64, mut outside: f64| {
        for _ in 0..80 {
            let m = 0.5 * (inside + outside);
            if at_top(m) {
                inside = m;
            } else {
                outside = m;
            }
        }
        inside
    };
    let mut stretches = Vec::new();
    let mut i = 0;
    while i < n {
        if vals[i] >= top - 1e-12 {
            let start = i;
            while i + 1 < n && vals[i + 1] >= top - 1e-12 {
                i += 1;
            }
            let a = if start == 0 {
                lo
            } else {
                refine(ys[start], ys[start - 1])
            };
            let b = if i == n - 1 {
                hi
            } else {
                refine(ys[i], ys[i + 1])
            };
            stretches.push((a, b));
        }
        i += 1;
    }
    let len: f64 = stretches.iter().map(|(a, b)| b - a).sum();
    let mom = stretches
        .iter()
        .map(|(a, b)| 0.5 * (a + b) * (b - a))
        .sum::<f64>()
        / len;
    let ends: Vec<f64> = stretches.iter().flat_map(|(a, b)| [*a, *b]).collect();
    let contains_zero = stretches.iter().any(|(a, b)| *a < 0.0 && *b > 0.0);
    let som = if contains_zero {
        0.0
    } else {
        ends.iter().cloned().fold(f64::NAN, |m, e| {
            if m.is_nan() || e.abs() < m.abs() {
                e
            } else {
                m
            }
        })
    };
    let lom = ends.iter().cloned().fold(f64::NAN, |m, e| {
        if m.is_nan() || e.abs() > m.abs() {
            e
        } else {
            m
        }
    });
    (mom, som, lom)
}

#[test]
fn exact_mom_som_lom_match_the_located_plateaus() {
    // Random inputs put every level below 1, so the height is a clipped
    // plateau of positive length.
    let systems: Vec<(DefuzzMethod, CompiledSystem)> =
        [DefuzzMethod::Mom, DefuzzMethod::Som, DefuzzMethod::Lom]
            .into_iter()
            .map(|m| {
                let mut s = default_self_tuning();
                s.defuzz_method = m;
                (m, CompiledSystem::new(&s, Resolution::Exact).unwrap())
            })
            .collect();
    let sys = default_self_tuning();
    for p in random_points(12, 4, 2.9) {
        for o in 0..2 {
            let (mom, som, lom) = max_set_reference(&sys, &p, o);
            for (m, c) in &systems {
                let y = c.eval(&p).unwrap()[o];
                let r = match m {
                    DefuzzMethod::Mom => mom,
                    DefuzzMethod::Som => som,
                    _ => lom,
                };
                assert!(
                    (y - r).abs() < 1e-9,
                    "{m:?} at {p:?}, output {o}: {y} vs {r}"
                );
            }
        }
    }
}

#[test]
fn sampled_converges_to_exact() {
    // A consistency check between the two modes: the sampled centroid
    // approaches the exact one as the samples get denser (error O(1/N)).
    let sys = default_self_tuning();
    let exact = CompiledSystem::new(&sys, Resolution::Exact).unwrap();
    let dense = CompiledSystem::new(&sys, Resolution::Sampled(200_001)).unwrap();
    for p in random_points(5, 5, 3.0) {
        let a = exact.eval(&p).unwrap();
        let b = dense.eval(&p).unwrap();
        assert!(
            (a[0] - b[0]).abs() < 2e-5 && (a[1] - b[1]).abs() < 2e-4,
            "{a:?} vs {b:?}"
        );
    }
}

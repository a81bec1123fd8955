//! Speed of one fuzzy inference of the default self-tuning system (2 inputs,
//! 2 outputs, 49 rules), as the 10 kHz control loop calls it: target <= 2 us
//! median per evaluation, sampled (MATLAB's 101 points) and exact.

use divan::{Bencher, black_box};
use spw::fuzzy::{CompiledSystem, Resolution, default_self_tuning};

fn main() {
    // `SPW_FUZZY_CALLGRIND=exact:N` (or `sampled:N`): N evaluations over the
    // same points in a plain loop instead of the timed run, for counting
    // instructions under callgrind without divan's calibration, e.g.
    // `SPW_FUZZY_CALLGRIND=exact:4096 valgrind --tool=callgrind
    // --toggle-collect='*count_one*' target/release/deps/fuzzy-*`
    // (docs/fuzzy.md, "Speed").
    if let Ok(v) = std::env::var("SPW_FUZZY_CALLGRIND") {
        let (mode, n) = v
            .split_once(':')
            .expect("SPW_FUZZY_CALLGRIND=exact:N or sampled:N");
        let n = n.parse().expect("a count of evaluations");
        count(
            n,
            if mode == "exact" {
                Resolution::Exact
            } else {
                Resolution::Sampled(101)
            },
        );
        return;
    }
    divan::main();
}

/// `n` evaluations of the default system at `resolution`.
#[inline(never)]
fn count(n: usize, resolution: Resolution) {
    let sys = CompiledSystem::new(&default_self_tuning(), resolution).unwrap();
    let mut ws = sys.workspace();
    let pts = points();
    let mut out = [0.0; 2];
    for i in 0..n {
        count_one(&sys, &pts[i % pts.len()], &mut out, &mut ws);
    }
}

/// One evaluation: the function callgrind's `--toggle-collect` names.
#[inline(never)]
fn count_one(
    sys: &CompiledSystem,
    p: &[f64; 2],
    out: &mut [f64; 2],
    ws: &mut spw::fuzzy::Workspace,
) {
    sys.evaluate(black_box(p), out, ws).unwrap();
    black_box(out);
}

/// Inputs spread over the universe (and a little beyond), cycled so the
/// branch predictor cannot learn one point.
fn points() -> Vec<[f64; 2]> {
    let mut v = Vec::new();
    let mut s = 0.123_456_f64;
    for _ in 0..256 {
        s = (s * 9301.0 + 0.4929).fract();
        let e = -3.3 + 6.6 * s;
        s = (s * 9301.0 + 0.4929).fract();
        let ec = -3.3 + 6.6 * s;
        v.push([e, ec]);
    }
    v
}

fn run(bencher: Bencher, resolution: Resolution) {
    let sys = CompiledSystem::new(&default_self_tuning(), resolution).unwrap();
    let mut ws = sys.workspace();
    let pts = points();
    let mut out = [0.0; 2];
    let mut i = 0;
    bencher.bench_local(|| {
        let p = &pts[i % pts.len()];
        i += 1;
        sys.evaluate(black_box(p), &mut out, &mut ws).unwrap();
        black_box(out)
    });
}

#[divan::bench(sample_count = 2000, sample_size = 16)]
fn default_sampled_101(bencher: Bencher) {
    run(bencher, Resolution::Sampled(101));
}

#[divan::bench(sample_count = 2000, sample_size = 16)]
fn default_exact(bencher: Bencher) {
    run(bencher, Resolution::Exact);
}

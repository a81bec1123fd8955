//! Exact continuous defuzzification of a Mamdani output: the aggregated set
//! `mu(x) = agg_j imp(w_j, m_j(x))` over the whole output range, not its samples.
//!
//! At compile time the output range is cut into cells at every break point of
//! every output membership function, so that inside a cell each function is
//! one piece: a quadratic (trimf, trapmf, zmf, smf, pimf) or a smooth
//! monotone transcendental curve; each cell lists the pieces that are not
//! zero there, with their lowest and highest values. At evaluation, inside a
//! cell, a term that can never rise above another's floor is dropped (with
//! max aggregation this leaves one or two terms in most cells); the rest are
//! cut where they cross their implication level and, with max aggregation,
//! where two of them cross, which leaves segments on which the aggregated
//! set is one quadratic (integrated in closed form) or a smooth function
//! (integrated by adaptive Gauss-Kronrod quadrature of the pointwise
//! aggregate, exact also where a kink was not located in advance).
//! Everything runs in preallocated scratch space.

use super::membership::{Piece, Shape};
use super::poly::Poly;
use super::quadrature;
use super::system::{AggMethod, DefuzzMethod, ImpMethod};

/// A distinct consequent of one output: a term, possibly negated (`1 - mu`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct SlotShape {
    pub shape: Shape,
    pub negated: bool,
}

impl SlotShape {
    #[inline]
    fn membership(&self, x: f64) -> f64 {
        let m = self.shape.eval(x);
        if self.negated { 1.0 - m } else { m }
    }

    /// The derivative of [`SlotShape::membership`] where it is smooth.
    #[inline]
    fn slope(&self, x: f64) -> f64 {
        let d = self.shape.slope(x);
        if self.negated { -d } else { d }
    }
}

/// A slot's piece inside one cell.
#[derive(Clone, Copy, Debug)]
pub(crate) struct CellEntry {
    pub slot: u32,
    /// `None`: smooth, evaluated pointwise.
    pub poly: Option<Poly>,
    /// Lowest and highest value of the membership in the cell.
    pub low: f64,
    pub high: f64,
}

/// The cells of one output range, built once per compiled system.
#[derive(Clone, Debug, Default)]
pub(crate) struct Cells {
    bounds: Vec<f64>,
    start: Vec<usize>,
    entries: Vec<CellEntry>,
    /// Most entries of any cell.
    pub max_entries: usize,
}

impl Cells {
    pub fn new(lo: f64, hi: f64, slots: &[SlotShape]) -> Self {
        let mut bounds = vec![lo, hi];
        for s in slots {
            bounds.extend(
                s.shape
                    .breaks()
                    .as_slice()
                    .iter()
                    .copied()
                    .filter(|&e| e > lo && e < hi),
            );
        }
        bounds.sort_by(f64::total_cmp);
        bounds.dedup();
        let mut cells = Cells {
            bounds,
            start: vec![0],
            entries: Vec::new(),
            max_entries: 0,
        };
        for k in 1..cells.bounds.len() {
            let (u, v) = (cells.bounds[k - 1], cells.bounds[k]);
            let before = cells.entries.len();
            for (i, s) in slots.iter().enumerate() {
                let (poly, low, high) = match s.shape.piece_at(0.5 * (u + v)) {
                    Piece::Poly(p) => {
                        let p = if s.negated { p.complement() } else { p };
                        let (low, high) = p.range_on(u, v);
                        (Some(p), low, high)
                    }
                    // A smooth piece is monotone within a cell: its ends bound it.
                    Piece::Smooth => {
                        let (a, b) = (s.membership(u), s.membership(v));
                        (None, a.min(b), a.max(b))
                    }
                };
                if high > 0.0 {
                    cells.entries.push(CellEntry {
                        slot: i as u32,
                        poly,
                        low,
                        high,
                    });
                }
            }
            cells.max_entries = cells.max_entries.max(cells.entries.len() - before);
            cells.start.push(cells.entries.len());
        }
        cells
    }
}

/// What the defuzzifier needs to know of one output at one evaluation.
pub(crate) struct OutputSets<'a> {
    pub hi: f64,
    pub cells: &'a Cells,
    pub slots: &'a [SlotShape],
    /// Max aggregation: the implication level of every slot (the largest
    /// firing strength of the rules naming it).
    pub levels: &'a [f64],
    /// Sum and probor: the rules of every slot (`slot_rules[slot_start[s]..slot_start[s + 1]]`)
    /// and every rule's firing strength.
    pub slot_start: &'a [usize],
    pub slot_rules: &'a [u32],
    pub firing: &'a [f64],
    pub imp: ImpMethod,
    pub agg: AggMethod,
}

/// One term inside one cell: a slot's piece at an implication level.
#[derive(Clone, Copy, Debug)]
struct CellTerm {
    slot: u32,
    level: f64,
    poly: Option<Poly>,
    /// Bounds of the membership in the cell.
    m_low: f64,
    m_high: f64,
    /// Bounds of the rule output (after implication) in the cell.
    low: f64,
    high: f64,
}

impl CellTerm {
    /// The rule output's polynomial on a stretch where the membership stays
    /// on one side of the level (`clipped`: above it).
    #[inline]
    fn output_poly(&self, p: &Poly, clipped: bool, imp: ImpMethod) -> Poly {
        match imp {
            ImpMethod::Prod => p.scaled(self.level),
            ImpMethod::Min if clipped => Poly::constant(self.level),
            ImpMethod::Min => *p,
        }
    }
}

/// Scratch space of the exact defuzzifier, sized once for a system.
#[derive(Clone, Debug)]
pub(crate) struct ExactScratch {
    terms: Vec<CellTerm>,
    cuts: Vec<f64>,
    polys: Vec<Poly>,
    fns: Vec<Stretch>,
    cross: Vec<f64>,
}

impl ExactScratch {
    /// `max_terms`: the most terms a cell can hold (entries, or for sum and
    /// probor the rules behind them).
    pub fn new(max_terms: usize) -> Self {
        let n = max_terms.max(1);
        ExactScratch {
            terms: Vec::with_capacity(n),
            cuts: Vec::with_capacity(2 * n + 2),
            polys: Vec::with_capacity(n),
            fns: Vec::with_capacity(n),
            cross: Vec::with_capacity(n * n * MAX_PAIR_CROSSINGS / 2 + n * n + 2),
        }
    }
}

/// The crisp value of one Mamdani output, or `None` when its aggregated set
/// has zero area (MATLAB then returns the middle of the range).
pub(crate) fn defuzzify(
    out: &OutputSets,
    method: DefuzzMethod,
    s: &mut ExactScratch,
) -> Option<f64> {
    let mut moments = Moments::default();
    sweep(out, s, &mut moments);
    if moments.area <= 0.0 {
        return None;
    }
    match method {
        DefuzzMethod::Centroid => Some(moments.first / moments.area),
        DefuzzMethod::Bisector => {
            let mut b = Bisector {
                target: moments.area / 2.0,
                cum: 0.0,
                result: None,
            };
            sweep(out, s, &mut b);
            Some(b.result.unwrap_or(out.hi))
        }
        DefuzzMethod::Mom | DefuzzMethod::Som | DefuzzMethod::Lom => {
            let mut top = Top { best: 0.0 };
            sweep(out, s, &mut top);
            let lo = out.cells.bounds[0];
            let mut set = MaxSet::new(top.best, 1e-7 * (out.hi - lo));
            sweep(out, s, &mut set);
            set.finish();
            match method {
                DefuzzMethod::Mom => set.mean(),
                DefuzzMethod::Som => set.smallest,
                _ => set.largest,
            }
        }
        DefuzzMethod::Wtaver | DefuzzMethod::Wtsum => None,
    }
}

/// What the sweep reports: segments of the aggregated set, in increasing order.
trait Visitor {
    fn poly(&mut self, u: f64, v: f64, p: &Poly);
    /// A sum of rule outputs that are polynomials on `[u, v]`: `q` is their
    /// sum as one polynomial (for the integrals), `parts` the outputs.
    fn poly_sum(&mut self, u: f64, v: f64, q: &Poly, _parts: &[Poly]) {
        self.poly(u, v, q);
    }
    /// A segment on which the aggregated set is `f`, smooth, with derivative
    /// `slope` (from the formulas: what places a smooth maximum to rounding).
    fn smooth(&mut self, u: f64, v: f64, f: &dyn Fn(f64) -> f64, slope: &dyn Fn(f64) -> f64);
    /// A smooth segment known to be monotone (one piece of one term): its
    /// extremes are its ends.
    fn smooth_monotone(
        &mut self,
        u: f64,
        v: f64,
        f: &dyn Fn(f64) -> f64,
        slope: &dyn Fn(f64) -> f64,
    ) {
        self.smooth(u, v, f, slope);
    }
}

/// The terms of a cell whose rule outputs are not zero there.
fn gather(out: &OutputSets, cell: &[CellEntry], terms: &mut Vec<CellTerm>) {
    terms.clear();
    let mut push = |e: &CellEntry, w: f64| {
        let (low, high) = match out.imp {
            ImpMethod::Min => (e.low.min(w), e.high.min(w)),
            ImpMethod::Prod => (e.low * w, e.high * w),
        };
        if high > 0.0 {
            terms.push(CellTerm {
                slot: e.slot,
                level: w,
                poly: e.poly,
                m_low: e.low,
                m_high: e.high,
                low,
                high,
            });
        }
    };
    if out.agg == AggMethod::Max {
        for e in cell {
            let w = out.levels[e.slot as usize];
            if w > 0.0 {
                push(e, w);
            }
        }
    } else {
        for e in cell {
            let s = e.slot as usize;
            for &r in &out.slot_rules[out.slot_start[s]..out.slot_start[s + 1]] {
                let w = out.firing[r as usize];
                if w > 0.0 {
                    push(e, w);
                }
            }
        }
    }
}

/// With max aggregation a term whose highest output stays at or below the
/// lowest output of another never shows: keep the others (and one term at
/// the floor, in case all are flat there).
fn prune(terms: &mut Vec<CellTerm>) {
    let mut floor = f64::NEG_INFINITY;
    for t in terms.iter() {
        floor = floor.max(t.low);
    }
    let mut floor_kept = false;
    terms.retain(|t| {
        let keep = t.high > floor || (t.low == floor && !floor_kept);
        floor_kept |= keep && t.low == floor;
        keep
    });
}

/// Walks the output range cell by cell, reporting segments to `visit`.
fn sweep<V: Visitor>(out: &OutputSets, s: &mut ExactScratch, visit: &mut V) {
    let cells = out.cells;
    for k in 1..cells.bounds.len() {
        let (u, v) = (cells.bounds[k - 1], cells.bounds[k]);
        let cell = &cells.entries[cells.start[k - 1]..cells.start[k]];
        gather(out, cell, &mut s.terms);
        if s.terms.is_empty() {
            continue;
        }
        if out.agg == AggMethod::Max {
            prune(&mut s.terms);
        }
        // Where the terms cross their levels (implication min): after these
        // cuts each term is one polynomial, or one smooth piece, per stretch.
        s.cuts.clear();
        s.cuts.push(u);
        if out.imp == ImpMethod::Min {
            for t in s.terms.iter() {
                if t.m_high <= t.level || t.m_low >= t.level {
                    continue; // wholly below or wholly clipped
                }
                match &t.poly {
                    Some(p) => {
                        for &x in p.roots_of_level(t.level, u, v).as_slice() {
                            s.cuts.push(settle_on_level(p, t.level, x, u, v));
                        }
                    }
                    None => {
                        let slot = &out.slots[t.slot as usize];
                        if let Some(x) = level_crossing(slot, t.level, u, v) {
                            s.cuts.push(x);
                        }
                    }
                }
            }
        }
        s.cuts.push(v);
        if s.cuts.len() > 3 {
            s.cuts[1..].sort_unstable_by(f64::total_cmp);
        }
        for c in 1..s.cuts.len() {
            let (a, b) = (s.cuts[c - 1], s.cuts[c]);
            if b <= a {
                continue;
            }
            // On [a, b] every rule output is one function: a clipped term is
            // the constant level (curved or not), the others their piece.
            let m = 0.5 * (a + b);
            s.fns.clear();
            for t in s.terms.iter() {
                let slot = &out.slots[t.slot as usize];
                s.fns.push(match (&t.poly, out.imp) {
                    (Some(p), imp) => Stretch::Poly(t.output_poly(p, p.eval(m) >= t.level, imp)),
                    (None, ImpMethod::Min) if slot.membership(m) >= t.level => {
                        Stretch::Poly(Poly::constant(t.level))
                    }
                    (None, ImpMethod::Min) => Stretch::Smooth {
                        slot: t.slot,
                        scale: 1.0,
                    },
                    (None, ImpMethod::Prod) => Stretch::Smooth {
                        slot: t.slot,
                        scale: t.level,
                    },
                });
            }
            let all_poly = s.fns.iter().all(|f| matches!(f, Stretch::Poly(_)));
            match out.agg {
                AggMethod::Max if all_poly => {
                    s.polys.clear();
                    for f in s.fns.iter() {
                        if let Stretch::Poly(p) = f {
                            s.polys.push(*p);
                        }
                    }
                    envelope(&s.polys, &mut s.cross, a, b, visit);
                }
                AggMethod::Max => mixed_envelope(&s.fns, out.slots, &mut s.cross, a, b, visit),
                AggMethod::Sum if all_poly => {
                    let mut q = Poly::constant(0.0).shifted(a);
                    s.polys.clear();
                    for f in s.fns.iter() {
                        if let Stretch::Poly(p) = f {
                            q = q.plus(p);
                            s.polys.push(*p);
                        }
                    }
                    visit.poly_sum(a, b, &q, &s.polys);
                }
                AggMethod::Probor if all_poly && s.fns.len() == 1 => {
                    if let Stretch::Poly(p) = &s.fns[0] {
                        visit.poly(a, b, p);
                    }
                }
                // Clipped (constant) outputs only: their probor is a constant,
                // a plateau that mom, som and lom must see as one.
                AggMethod::Probor
                    if s.fns
                        .iter()
                        .all(|f| matches!(f, Stretch::Poly(p) if p.is_constant())) =>
                {
                    let mut c = 0.0;
                    for f in s.fns.iter() {
                        if let Stretch::Poly(p) = f {
                            c = AggMethod::Probor.apply(c, p.c0);
                        }
                    }
                    visit.poly(a, b, &Poly::constant(c));
                }
                // One smooth rule output alone (the arms above took the
                // polynomial ones): `0 + y` and `0 + y - 0 y` are `y` exactly,
                // one piece of one term, monotone on the stretch, so its
                // extremes are its ends and not a search's estimate.
                AggMethod::Sum | AggMethod::Probor if s.terms.len() == 1 => {
                    let t = &s.terms[0];
                    let shape = &out.slots[t.slot as usize];
                    let f = |x: f64| out.imp.apply(t.level, shape.membership(x));
                    let slope = |x: f64| imp_slope(out.imp, t.level, shape.membership(x), shape, x);
                    visit.smooth_monotone(a, b, &f, &slope);
                }
                // A sum or probor of smooth functions is smooth on [a, b].
                AggMethod::Sum | AggMethod::Probor => {
                    let terms: &[CellTerm] = &s.terms;
                    let f = |x: f64| {
                        let mut acc = 0.0;
                        for t in terms {
                            let m = out.slots[t.slot as usize].membership(x);
                            acc = out.agg.apply(acc, out.imp.apply(t.level, m));
                        }
                        acc
                    };
                    // The fold above differentiated: sum adds the slopes,
                    // probor's a + y - a y has slope a' (1 - y) + y' (1 - a).
                    let slope = |x: f64| {
                        let (mut acc, mut d) = (0.0, 0.0);
                        for t in terms {
                            let shape = &out.slots[t.slot as usize];
                            let m = shape.membership(x);
                            let y = out.imp.apply(t.level, m);
                            let dy = imp_slope(out.imp, t.level, m, shape, x);
                            d = match out.agg {
                                AggMethod::Probor => d * (1.0 - y) + dy * (1.0 - acc),
                                _ => d + dy,
                            };
                            acc = out.agg.apply(acc, y);
                        }
                        d
                    };
                    visit.smooth(a, b, &f, &slope);
                }
            }
        }
    }
}

/// The slope of a rule output `imp(level, mu(x))` where it is smooth, given
/// `m = mu(x)`: under min implication the stretch is either clipped
/// throughout (slope 0) or not.
#[inline]
fn imp_slope(imp: ImpMethod, level: f64, m: f64, shape: &SlotShape, x: f64) -> f64 {
    match imp {
        ImpMethod::Min if m >= level => 0.0,
        ImpMethod::Min => shape.slope(x),
        ImpMethod::Prod => level * shape.slope(x),
    }
}

/// A rule output on a stretch where it is one function: a polynomial
/// (constants included), or `scale` times a smooth monotone membership.
#[derive(Clone, Copy, Debug)]
enum Stretch {
    Poly(Poly),
    Smooth { slot: u32, scale: f64 },
}

impl Stretch {
    #[inline]
    fn eval(&self, slots: &[SlotShape], x: f64) -> f64 {
        match self {
            Stretch::Poly(p) => p.eval(x),
            Stretch::Smooth { slot, scale } => scale * slots[*slot as usize].membership(x),
        }
    }

    /// The lowest and highest value on `[p, q]`, given the end values.
    #[inline]
    fn bounds(&self, p: f64, q: f64, fp: f64, fq: f64) -> (f64, f64) {
        match self {
            Stretch::Poly(poly) => poly.range_on(p, q),
            // Smooth pieces are monotone within a cell.
            Stretch::Smooth { .. } => (fp.min(fq), fp.max(fq)),
        }
    }

    /// Whether it is monotone on `[p, q]` (a smooth piece always is).
    #[inline]
    fn monotone_on(&self, p: f64, q: f64) -> bool {
        match self {
            Stretch::Poly(poly) => poly.is_monotone_on(p, q),
            Stretch::Smooth { .. } => true,
        }
    }
}

/// The most crossings one pair of functions may report on one stretch.
const MAX_PAIR_CROSSINGS: usize = 8;
/// Function evaluations allowed to separate one pair on one stretch.
const PAIR_BUDGET: u32 = 2000;

/// The upper envelope of rule outputs on `[a, b]` when some are smooth:
/// every crossing of every pair is located (rigorously excluded where their
/// ranges separate, bisected where they cross), so that each piece between
/// crossings is one function, integrated in closed form or by quadrature of
/// a smooth function.
fn mixed_envelope<V: Visitor>(
    fns: &[Stretch],
    slots: &[SlotShape],
    cross: &mut Vec<f64>,
    a: f64,
    b: f64,
    visit: &mut V,
) {
    cross.clear();
    for (i, f) in fns.iter().enumerate() {
        for g in &fns[i + 1..] {
            pair_crossings(f, g, slots, a, b, cross);
        }
    }
    cross.sort_unstable_by(f64::total_cmp);
    let mut x0 = a;
    for i in 0..=cross.len() {
        let x1 = if i < cross.len() { cross[i] } else { b };
        if x1 > x0 {
            let m = 0.5 * (x0 + x1);
            let mut top = &fns[0];
            let mut top_v = top.eval(slots, m);
            for f in &fns[1..] {
                let v = f.eval(slots, m);
                if v > top_v {
                    top = f;
                    top_v = v;
                }
            }
            match top {
                Stretch::Poly(p) => visit.poly(x0, x1, p),
                Stretch::Smooth { slot, scale } => {
                    let shape = &slots[*slot as usize];
                    let scale = *scale;
                    visit.smooth_monotone(x0, x1, &|x| scale * shape.membership(x), &|x| {
                        scale * shape.slope(x)
                    });
                }
            }
            x0 = x1;
        }
    }
}

/// Pushes onto `out` (within its capacity) the points of `(a, b)` where `f`
/// and `g` cross.
fn pair_crossings(
    f: &Stretch,
    g: &Stretch,
    slots: &[SlotShape],
    a: f64,
    b: f64,
    out: &mut Vec<f64>,
) {
    if let (Stretch::Poly(p), Stretch::Poly(q)) = (f, g) {
        for &x in p.crossings(q, a, b).as_slice() {
            if out.len() < out.capacity() {
                out.push(x);
            }
        }
        return;
    }
    let mut pair = Pair {
        f,
        g,
        slots,
        budget: PAIR_BUDGET,
        found: 0,
    };
    let (fa, fb, ga, gb) = (
        f.eval(slots, a),
        f.eval(slots, b),
        g.eval(slots, a),
        g.eval(slots, b),
    );
    pair.isolate(a, b, [fa, fb, ga, gb], 60, out);
}

struct Pair<'a> {
    f: &'a Stretch,
    g: &'a Stretch,
    slots: &'a [SlotShape],
    budget: u32,
    found: usize,
}

impl Pair<'_> {
    fn push(&mut self, x: f64, out: &mut Vec<f64>) {
        if self.found < MAX_PAIR_CROSSINGS && out.len() < out.capacity() {
            out.push(x);
            self.found += 1;
        }
    }

    /// `v = [f(p), f(q), g(p), g(q)]`.
    fn isolate(&mut self, p: f64, q: f64, v: [f64; 4], depth: u32, out: &mut Vec<f64>) {
        let [fp, fq, gp, gq] = v;
        let (flo, fhi) = self.f.bounds(p, q, fp, fq);
        let (glo, ghi) = self.g.bounds(p, q, gp, gq);
        if fhi <= glo || ghi <= flo {
            return; // one stays above the other (touching at most)
        }
        let (dp, dq) = (fp - gp, fq - gq);
        let changes = (dp < 0.0 && dq > 0.0) || (dp > 0.0 && dq < 0.0);
        let m = 0.5 * (p + q);
        if depth == 0 || m <= p || m >= q || self.budget == 0 {
            // Out of budget on a wide interval: a sign change still has a
            // crossing inside, which bisection locates.
            if changes {
                let x = self.bisect(p, q, dp < 0.0);
                self.push(x, out);
            }
            return;
        }
        // Moving in opposite directions (or one flat), f - g is monotone:
        // at most one crossing, found by bisection.
        let f_up = fq >= fp;
        let g_up = gq >= gp;
        if self.f.monotone_on(p, q)
            && self.g.monotone_on(p, q)
            && (f_up != g_up || fp == fq || gp == gq)
        {
            if changes {
                let x = self.bisect(p, q, dp < 0.0);
                self.push(x, out);
            }
            return;
        }
        self.budget -= 1;
        let (fm, gm) = (self.f.eval(self.slots, m), self.g.eval(self.slots, m));
        if fm == gm {
            if dp == 0.0 && dq == 0.0 {
                return; // the same function here
            }
            // They meet exactly at the midpoint: a crossing (or a touch,
            // which costs one harmless cut). Neither half sees it as a sign
            // change, since its difference is zero at their common end.
            self.push(m, out);
        }
        self.isolate(p, m, [fp, fm, gp, gm], depth - 1, out);
        self.isolate(m, q, [fm, fq, gm, gq], depth - 1, out);
    }

    /// The sign change of `f - g` in `(p, q)` (`negative_at_p`: `f < g` at `p`).
    fn bisect(&self, mut p: f64, mut q: f64, negative_at_p: bool) -> f64 {
        for _ in 0..200 {
            let m = 0.5 * (p + q);
            if m <= p || m >= q {
                break;
            }
            let d = self.f.eval(self.slots, m) - self.g.eval(self.slots, m);
            if (d < 0.0) == negative_at_p && d != 0.0 {
                p = m;
            } else {
                q = m;
            }
        }
        0.5 * (p + q)
    }
}

/// The upper envelope of polynomials on `[a, b]`: it changes hands only where
/// two of them cross.
fn envelope<V: Visitor>(polys: &[Poly], cross: &mut Vec<f64>, a: f64, b: f64, visit: &mut V) {
    if polys.len() == 1 {
        visit.poly(a, b, &polys[0]);
        return;
    }
    cross.clear();
    for (n, p) in polys.iter().enumerate() {
        for q in &polys[n + 1..] {
            cross.extend_from_slice(p.crossings(q, a, b).as_slice());
        }
    }
    if cross.is_empty() {
        let m = 0.5 * (a + b);
        visit.poly(a, b, top_at(polys, m));
        return;
    }
    cross.sort_unstable_by(f64::total_cmp);
    let mut x0 = a;
    for i in 0..=cross.len() {
        let x1 = if i < cross.len() { cross[i] } else { b };
        if x1 > x0 {
            visit.poly(x0, x1, top_at(polys, 0.5 * (x0 + x1)));
            x0 = x1;
        }
    }
}

#[inline]
fn top_at(polys: &[Poly], m: f64) -> &Poly {
    let mut best = &polys[0];
    let mut best_v = best.eval(m);
    for p in &polys[1..] {
        let v = p.eval(m);
        if v > best_v {
            best = p;
            best_v = v;
        }
    }
    best
}

/// The cut where the polynomial `p` crosses `level`, moved by a few units
/// in the last place if need be so that `p` is at most `level` there.
/// The nearest double to the root can lie on the wrong side of it: on a
/// steep side of a term cut at a tiny level (a firing strength of 1e-11),
/// `p` at the computed root exceeded the level by 3e-5 of it, so that the
/// unclipped stretch next to the plateau rose above the plateau's level,
/// took the height, and mom, som and lom reported that point instead of
/// the plateau (issue 14). Under min implication a rule output never
/// exceeds its level; at the cut it now does not either.
fn settle_on_level(p: &Poly, level: f64, x: f64, u: f64, v: f64) -> f64 {
    if p.eval(x) <= level {
        return x;
    }
    // The side where p < level (unclipped) is below x if p rises there.
    // Steps of 1, 2, 4... units in the last place until p is at most the
    // level, then bisection back towards x: the root of a flat side (a
    // zmf cut at 1.6e-5, slope 0.007) lies 30 units or more from its
    // computed value, and 16 single steps (as before) gave up there, left
    // the cut 1.4e-12 of the level above it and the point took the height
    // from the plateau (mom half the range off, 10,000-system runs).
    let rising = p.c1 + 2.0 * p.c2 * (x - p.x0) > 0.0;
    let dir = if rising { -1.0 } else { 1.0 };
    let mut bad = x;
    let mut step = f64::EPSILON * x.abs().max(f64::MIN_POSITIVE);
    for _ in 0..64 {
        let c = (x + dir * step).clamp(u, v);
        if p.eval(c) <= level {
            let mut good = c;
            loop {
                let m = 0.5 * (bad + good);
                if m == bad || m == good {
                    return good;
                }
                if p.eval(m) <= level {
                    good = m;
                } else {
                    bad = m;
                }
            }
        }
        if c == u || c == v {
            break;
        }
        bad = c;
        step *= 2.0;
    }
    x
}

/// Where a smooth (monotone) membership crosses `level` inside `(u, v)`, by
/// bisection: the end of the last bracket where the membership is at most
/// `level` (as [`settle_on_level`], so that the unclipped side stays below it).
fn level_crossing(slot: &SlotShape, level: f64, u: f64, v: f64) -> Option<f64> {
    let g = |x: f64| slot.membership(x) - level;
    let (gu, gv) = (g(u), g(v));
    if !((gu < 0.0 && gv > 0.0) || (gu > 0.0 && gv < 0.0)) {
        return None;
    }
    let (mut a, mut b) = (u, v);
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        if (g(m) < 0.0) == (gu < 0.0) {
            a = m;
        } else {
            b = m;
        }
    }
    // g(a) has the sign of g(u); g(b) the other one (or is 0).
    Some(if gu < 0.0 { a } else { b })
}

#[derive(Default)]
struct Moments {
    area: f64,
    first: f64,
}

impl Visitor for Moments {
    #[inline]
    fn poly(&mut self, u: f64, v: f64, p: &Poly) {
        if p.is_constant() {
            // Plateaus are most segments: c (v - u) and c (v^2 - u^2) / 2.
            let a = p.c0 * (v - u);
            self.area += a;
            self.first += a * 0.5 * (u + v);
            return;
        }
        let (a, m) = p.moments(u, v);
        self.area += a;
        self.first += m;
    }
    fn smooth(&mut self, u: f64, v: f64, f: &dyn Fn(f64) -> f64, _slope: &dyn Fn(f64) -> f64) {
        let (a, m) = quadrature::moments(f, u, v);
        self.area += a;
        self.first += m;
    }
}

/// The smallest `x` at which the area to its left reaches half the total.
struct Bisector {
    target: f64,
    cum: f64,
    result: Option<f64>,
}

impl Bisector {
    fn find(&mut self, u: f64, v: f64, area: f64, left_area: &dyn Fn(f64) -> f64) {
        if self.result.is_some() {
            return;
        }
        if self.cum + area < self.target {
            self.cum += area;
            return;
        }
        let need = self.target - self.cum;
        let (mut lo, mut hi) = (u, v);
        for _ in 0..200 {
            let m = 0.5 * (lo + hi);
            if m <= lo || m >= hi {
                break;
            }
            if left_area(m) >= need {
                hi = m;
            } else {
                lo = m;
            }
        }
        self.result = Some(if need <= 0.0 { u } else { hi });
    }
}

impl Visitor for Bisector {
    fn poly(&mut self, u: f64, v: f64, p: &Poly) {
        if self.result.is_some() {
            return;
        }
        let (a, _) = p.moments(u, v);
        self.find(u, v, a, &|x| p.area(u, x));
    }
    fn smooth(&mut self, u: f64, v: f64, f: &dyn Fn(f64) -> f64, _slope: &dyn Fn(f64) -> f64) {
        if self.result.is_some() {
            return;
        }
        let (a, _) = quadrature::moments(f, u, v);
        if self.cum + a < self.target {
            self.cum += a;
            return;
        }
        let need = self.target - self.cum;
        self.result = Some(if need <= 0.0 {
            u
        } else {
            area_point(f, u, v, a, need)
        });
    }
}

/// The `x` in `[u, v]` where the area of `f` (smooth, non-negative) over
/// `[u, x]` is `need` (`0 < need <= area`, the area over `[u, v]`), by
/// Newton's method on the area (its slope is `f`) kept inside a bracket,
/// bisecting where a step leaves it. Each step is one adaptive quadrature:
/// about six of them, where bisection to rounding took 60 to 200 (a smooth
/// bisector segment cost 10 to 30 ms, 10,000-system runs).
fn area_point(f: &dyn Fn(f64) -> f64, u: f64, v: f64, area: f64, need: f64) -> f64 {
    // The area below `lo` is short of `need`; below `hi` it reaches it.
    let (mut lo, mut hi) = (u, v);
    let mut x = u + (v - u) * (need / area).min(1.0);
    for _ in 0..200 {
        if !(x > lo && x < hi) {
            x = 0.5 * (lo + hi);
            if x <= lo || x >= hi {
                break;
            }
        }
        let ax = quadrature::moments(f, u, x).0;
        if ax >= need {
            hi = x;
        } else {
            lo = x;
        }
        let fx = f(x);
        if fx > 0.0 {
            let next = x - (ax - need) / fx;
            if (next - x).abs() <= 4.0 * f64::EPSILON * x.abs().max(f64::MIN_POSITIVE) {
                return next.clamp(lo, hi);
            }
            x = next;
        } else {
            x = f64::NAN; // flat at zero here: bisect
        }
    }
    hi
}

/// Relative tolerance of the height: values within `TIE * height` of it
/// reach it (docs/fuzzy.md, "Exact").
pub(crate) const TIE: f64 = 1e-13;

/// The height of the aggregated set.
struct Top {
    best: f64,
}

/// The sum of `parts` at `x`, each evaluated about its own origin. Where
/// a term is cut at a tiny level (a firing strength of 1e-5 or 1e-9), the
/// summed polynomial, re-expanded about the stretch's start, rounds to
/// `eps` times its coefficients (about 1), which is 1e-7 or more of the
/// height: at the cut it rose above the plateau of the clipped terms, took
/// the height alone, and mom, som and lom reported that point instead of
/// the plateau (half the range off, 10,000-system runs). Each part is at
/// most its level there ([`settle_on_level`]): so is their sum.
#[inline]
fn sum_at(parts: &[Poly], x: f64) -> f64 {
    let mut acc = 0.0;
    for p in parts {
        acc += p.eval(x);
    }
    acc
}

impl Visitor for Top {
    fn poly(&mut self, u: f64, v: f64, p: &Poly) {
        self.best = self.best.max(p.max_on(u, v).0);
    }
    fn poly_sum(&mut self, u: f64, v: f64, q: &Poly, parts: &[Poly]) {
        let (_, at) = q.max_on(u, v);
        for x in [u, at, v] {
            self.best = self.best.max(sum_at(parts, x));
        }
    }
    fn smooth(&mut self, u: f64, v: f64, f: &dyn Fn(f64) -> f64, slope: &dyn Fn(f64) -> f64) {
        self.best = self.best.max(quadrature::maximise(f, slope, u, v).0);
    }
    fn smooth_monotone(
        &mut self,
        u: f64,
        v: f64,
        f: &dyn Fn(f64) -> f64,
        _slope: &dyn Fn(f64) -> f64,
    ) {
        self.best = self.best.max(f(u)).max(f(v));
    }
}

/// The set where the aggregated set reaches its height: plateaus (measured)
/// and isolated points. Where it has plateaus, its isolated points are
/// ignored by every method (they have no measure, and denser samples never
/// see them: the limit of MATLAB's sampled som and lom).
struct MaxSet {
    top: f64,
    tol: f64,
    length: f64,
    centre_sum: f64,
    points: usize,
    point_sum: f64,
    /// Points closer than this are one maximum (see [`MaxSet::point`]).
    merge: f64,
    /// The last point, its value and whether a search located it, not yet
    /// counted: a nearby higher one may replace it.
    pending: Option<(f64, f64, bool)>,
    /// Smallest and largest magnitude on the plateaus, and among the points.
    plateau: Extremes,
    isolated: Extremes,
    smallest: Option<f64>,
    largest: Option<f64>,
}

/// The values of smallest and largest magnitude seen (the leftmost on a tie,
/// as MATLAB's first index).
#[derive(Default)]
struct Extremes {
    smallest: Option<f64>,
    largest: Option<f64>,
}

impl Extremes {
    fn consider(&mut self, x: f64) {
        match self.smallest {
            Some(s) if !(x.abs() < s.abs() || (x.abs() == s.abs() && x < s)) => {}
            _ => self.smallest = Some(x),
        }
        match self.largest {
            Some(l) if !(x.abs() > l.abs() || (x.abs() == l.abs() && x < l)) => {}
            _ => self.largest = Some(x),
        }
    }
}

impl MaxSet {
    fn new(top: f64, merge: f64) -> Self {
        MaxSet {
            top,
            // Values within this of the height count as reaching it: ties
            // within rounding (the same level reached through sums or
            // probors taken in another order), far below the differences
            // of distinct levels.
            tol: TIE * top,
            length: 0.0,
            centre_sum: 0.0,
            points: 0,
            point_sum: 0.0,
            merge,
            pending: None,
            plateau: Extremes::default(),
            isolated: Extremes::default(),
            smallest: None,
            largest: None,
        }
    }

    fn interval(&mut self, u: f64, v: f64) {
        self.length += v - u;
        self.centre_sum += 0.5 * (u + v) * (v - u);
        self.plateau.consider(u);
        self.plateau.consider(v);
        if u < 0.0 && v > 0.0 {
            self.plateau.consider(0.0);
        }
    }

    /// Settles som and lom once the sweep is done.
    fn finish(&mut self) {
        self.count_pending();
        let e = if self.length > 0.0 {
            &self.plateau
        } else {
            &self.isolated
        };
        self.smallest = e.smallest;
        self.largest = e.largest;
    }

    /// A point `x` where the aggregate, `y` there, reaches the height;
    /// `located`: found by a search (quadrature::maximise), not a stretch
    /// end. Points come in increasing order; one closer than `merge` to the
    /// last is the same maximum, placed at the higher of the two. Where a
    /// smooth maximum lies a hair from a stretch end (a gaussmf's centre,
    /// with another term's tail moving it 1.3e-6 off), the end reaches the
    /// height too (within `TIE H`) without being a maximum: counted beside
    /// the located maximum it moved mom by half their distance, and dropped
    /// for it (the rule before) it replaced the maximum by the end (8e-8 of
    /// the range, 10,000-system runs). Where the two are equal to rounding
    /// (64 eps H) the search cannot tell them apart, and the end, placed
    /// exactly, is kept.
    fn point(&mut self, x: f64, y: f64, located: bool) {
        if let Some((p, py, pl)) = self.pending {
            if x - p <= self.merge {
                let tie = (y - py).abs() <= 64.0 * f64::EPSILON * self.top;
                let better = if tie { pl && !located } else { y > py };
                if better {
                    self.pending = Some((x, y, located));
                }
                return;
            }
            self.count_pending();
        }
        self.pending = Some((x, y, located));
    }

    fn count_pending(&mut self) {
        if let Some((x, _, _)) = self.pending.take() {
            self.points += 1;
            self.point_sum += x;
            self.isolated.consider(x);
        }
    }

    fn reaches(&self, y: f64) -> bool {
        y >= self.top - self.tol
    }

    /// A polynomial segment's ends and its maximum between them (`xs`),
    /// in order, where its value (`eval`) reaches the height.
    fn poly_points(&mut self, mut xs: [f64; 3], eval: impl Fn(f64) -> f64) {
        xs.sort_unstable_by(f64::total_cmp);
        for x in xs {
            let y = eval(x);
            if self.reaches(y) {
                self.point(x, y, false);
            }
        }
    }

    fn mean(&self) -> Option<f64> {
        if self.length > 0.0 {
            Some(self.centre_sum / self.length)
        } else if self.points > 0 {
            Some(self.point_sum / self.points as f64)
        } else {
            None
        }
    }
}

impl Visitor for MaxSet {
    fn poly(&mut self, u: f64, v: f64, p: &Poly) {
        if p.is_constant() {
            if self.reaches(p.c0) {
                self.interval(u, v);
            }
            return;
        }
        let (_, at) = p.max_on(u, v);
        self.poly_points([u, at, v], |x| p.eval(x));
    }
    fn poly_sum(&mut self, u: f64, v: f64, q: &Poly, parts: &[Poly]) {
        if q.is_constant() {
            if self.reaches(sum_at(parts, 0.5 * (u + v))) {
                self.interval(u, v);
            }
            return;
        }
        let (_, at) = q.max_on(u, v);
        self.poly_points([u, at, v], |x| sum_at(parts, x));
    }
    fn smooth_monotone(
        &mut self,
        u: f64,
        v: f64,
        f: &dyn Fn(f64) -> f64,
        _slope: &dyn Fn(f64) -> f64,
    ) {
        for x in [u, v] {
            let y = f(x);
            if self.reaches(y) {
                self.point(x, y, false);
            }
        }
    }
    fn smooth(&mut self, u: f64, v: f64, f: &dyn Fn(f64) -> f64, slope: &dyn Fn(f64) -> f64) {
        // A maximum at an end is also found by the search a hair inside,
        // equal to rounding (within 1e-8 of an end where the slope is zero
        // the values differ only by rounding): `point` merges the two into
        // the end; it counted as a second maximum wherever the stretch was
        // short (mom 1.3e-9 of the range off, 10,000-system runs).
        let (y, at) = quadrature::maximise(f, slope, u, v);
        for (y, x, located) in [
            (f(u), u, false),
            (y, at, at > u && at < v),
            (f(v), v, false),
        ] {
            if self.reaches(y) {
                self.point(x, y, located);
            }
        }
    }
}

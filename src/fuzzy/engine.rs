//! The compiled fuzzy inference system: validated once, with the output
//! membership functions sampled in advance, evaluated without allocating.
//!
//! The inference follows MATLAB's `evalfis` (Fuzzy Logic Toolbox evaluator
//! `fis.c` and the documentation of `evalfis`, `evalfisOptions` and
//! `defuzz`):
//!
//! 1. every input membership function is evaluated at the input as given
//!    (no clipping to the range: "rules ... can have unexpected firing
//!    strengths", evalfisOptions);
//! 2. an AND rule folds its antecedents with the AND method, an OR rule with
//!    the OR method; `-k` is `1 - mu_k`, a don't care (0) is left out (it is
//!    the operator's neutral element: 1 for AND, 0 for OR);
//! 3. the firing strength is multiplied by the rule weight;
//! 4. if no rule fires (the firing strengths sum to 0) every output is the
//!    middle of its range;
//! 5. Sugeno: each rule output is its consequent's constant or linear
//!    function of the inputs (0 for a don't care), and the output is
//!    `sum(w z) / sum(w)` (wtaver) or `sum(w z)` (wtsum) over all rules;
//! 6. Mamdani: each rule's consequent set is clipped (min) or scaled (prod) by
//!    its firing strength, the sets aggregate pointwise (max, sum, probor),
//!    and the aggregate is defuzzified, on `NumSamplePoints` samples of the
//!    range like MATLAB or exactly over the continuous range; a set of zero
//!    area gives the middle of the range.

use super::defuzz::{defuzz_sampled, linspace_into};
use super::exact::{self, Cells, ExactScratch, OutputSets, SlotShape};
use super::membership::{MembershipFunction, Shape};
use super::system::{
    AggMethod, AndMethod, Connection, DefuzzMethod, FisKind, FuzzySystem, ImpMethod,
};
use crate::error::{Error, Result};

/// MATLAB's default `NumSamplePoints` (evalfisOptions).
pub const MATLAB_SAMPLES: usize = 101;

/// The most sample points accepted (80 MB of tables per output term): beyond
/// this the exact mode is both faster and more accurate.
pub const MAX_SAMPLES: usize = 10_000_000;

/// How Mamdani outputs are defuzzified.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Resolution {
    /// On `n >= 2` evenly spaced samples of the output range, MATLAB's
    /// `NumSamplePoints` (`linspace(min, max, n)`).
    Sampled(usize),
    /// Exactly, on the continuous output range.
    Exact,
}

impl Default for Resolution {
    fn default() -> Self {
        Resolution::Sampled(MATLAB_SAMPLES)
    }
}

impl Resolution {
    /// From a sample count as `spw eval` takes it: 0 is exact, 1 is an error
    /// (MATLAB requires more than one sample point).
    pub fn from_samples(n: usize) -> Result<Self> {
        match n {
            0 => Ok(Resolution::Exact),
            1 => Err(Error::invalid(
                "samples",
                1,
                "the number of sample points must be at least 2 (or 0 for the exact result)",
            )),
            n if n > MAX_SAMPLES => Err(Error::invalid(
                "samples",
                n,
                format!("at most {MAX_SAMPLES} sample points (0 gives the exact result)"),
            )),
            n => Ok(Resolution::Sampled(n)),
        }
    }
}

/// How the rules' firing strengths are folded. `Uniform` is the common
/// layout (every rule joins the same number of antecedents with the same
/// connective), evaluated as one tight loop over fixed-size chunks; `Mixed`
/// reads each rule's own length and connective. Both fold in the same order,
/// so they give the same bits.
#[derive(Clone, Copy, Debug, PartialEq)]
enum RuleLayout {
    Uniform {
        arity: usize,
        connection: Connection,
    },
    Mixed,
}

/// A distinct (term, negated) consequent of one output.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Slot {
    mf: u32,
    negated: bool,
}

#[derive(Clone, Debug)]
struct OutputPlan {
    hi: f64,
    mid: f64,
    /// Mamdani: the output terms, the distinct consequents and their cells.
    shapes: Vec<Shape>,
    slots: Vec<Slot>,
    slot_shapes: Vec<SlotShape>,
    cells: Cells,
    /// The rules of each slot: `slot_rules[slot_start[s]..slot_start[s + 1]]`.
    slot_start: Vec<usize>,
    slot_rules: Vec<u32>,
    /// Per rule: the slot of its consequent for this output, if any.
    rule_slot: Vec<Option<u32>>,
    /// Sampled resolution: the sample points and, per slot, its membership there.
    x: Vec<f64>,
    tables: Vec<f64>,
    /// Per slot, the samples `start..end` outside which its membership is
    /// zero: a clipped or scaled zero leaves every aggregate unchanged, so
    /// only this stretch is aggregated (`0..0` for a set that is zero at
    /// every sample).
    support: Vec<(usize, usize)>,
    /// Every membership in `tables` is at least 0 (MATLAB's shapes are; a
    /// negative one would make the zeros outside the supports matter to the
    /// maximum and the bisector, so that then the whole range is defuzzified).
    nonnegative: bool,
    /// Sugeno: per term, `[c1 ... cn c0]` (a constant has zero coefficients).
    sugeno: Vec<Vec<f64>>,
}

/// A fuzzy system ready to evaluate. Immutable: one compiled system can
/// serve several controllers, each with its own [`Workspace`].
#[derive(Clone, Debug)]
pub struct CompiledSystem {
    system: FuzzySystem,
    resolution: Resolution,
    in_shapes: Vec<Shape>,
    in_offsets: Vec<usize>,
    /// Per rule, its antecedents (don't cares left out) as indices into the
    /// workspace's memberships: `k` for input term `k`, `n + k` for `NOT k`
    /// (`n` input terms; the complements `1 - mu` are stored after the
    /// memberships when some rule negates).
    antecedents: Vec<u32>,
    rule_offsets: Vec<usize>,
    layout: RuleLayout,
    /// Some rule has a `NOT` antecedent, so the complements are computed.
    negations: bool,
    connection: Vec<Connection>,
    weight: Vec<f64>,
    outputs: Vec<OutputPlan>,
    max_slots: usize,
    max_terms: usize,
    samples: usize,
}

/// Scratch space for evaluating one [`CompiledSystem`]; allocated once by
/// [`CompiledSystem::workspace`], reused by every evaluation.
#[derive(Clone, Debug)]
pub struct Workspace {
    mu: Vec<f64>,
    firing: Vec<f64>,
    level: Vec<f64>,
    agg: Vec<f64>,
    exact: ExactScratch,
    /// The compiled system it was made for (checked on use).
    shape_key: (usize, usize, usize, usize, usize),
}

impl Workspace {
    /// The firing strength of every rule (weights applied) at the inputs of
    /// the last [`CompiledSystem::evaluate`] with this workspace: what
    /// [`CompiledSystem::firing_strengths`] returns, without evaluating again.
    pub fn firing(&self) -> &[f64] {
        &self.firing
    }
}

impl CompiledSystem {
    /// Validates `system` and precomputes everything evaluation needs.
    pub fn new(system: &FuzzySystem, resolution: Resolution) -> Result<Self> {
        system.validate()?;
        if let Resolution::Sampled(n) = resolution {
            if n < 2 {
                return Err(Error::invalid(
                    "samples",
                    n,
                    "the number of sample points must be at least 2",
                ));
            }
            Resolution::from_samples(n)?;
        }
        let mut in_shapes = Vec::new();
        let mut in_offsets = vec![0];
        for v in &system.inputs {
            for t in &v.terms {
                // validate() guarantees shapes on inputs.
                let s = t.mf.shape().ok_or_else(|| {
                    Error::Input(format!("input '{}': {} is not a shape", v.name, t.name))
                })?;
                in_shapes.push(*s);
            }
            in_offsets.push(in_shapes.len());
        }
        let n_terms = in_shapes.len();
        let mut antecedents = Vec::new();
        let mut rule_offsets = vec![0];
        for r in &system.rules {
            for (i, &k) in r.antecedent.iter().enumerate() {
                if k != 0 {
                    let term = in_offsets[i] + k.unsigned_abs() as usize - 1;
                    antecedents.push((if k < 0 { n_terms + term } else { term }) as u32);
                }
            }
            rule_offsets.push(antecedents.len());
        }
        let negations = antecedents.iter().any(|&a| a as usize >= n_terms);
        let arity = rule_offsets.get(1).copied().unwrap_or(0);
        let uniform = arity > 0
            && rule_offsets.windows(2).all(|w| w[1] - w[0] == arity)
            && system
                .rules
                .iter()
                .all(|r| r.connection == system.rules[0].connection);
        let layout = match (uniform, system.rules.first()) {
            (true, Some(r)) => RuleLayout::Uniform {
                arity,
                connection: r.connection,
            },
            _ => RuleLayout::Mixed,
        };
        let samples = match resolution {
            Resolution::Sampled(n) => n,
            Resolution::Exact => 0,
        };
        let mut outputs = Vec::new();
        for (o, v) in system.outputs.iter().enumerate() {
            let [lo, hi] = v.range;
            let mut plan = OutputPlan {
                hi,
                mid: v.mid_range(),
                shapes: Vec::new(),
                slots: Vec::new(),
                slot_shapes: Vec::new(),
                cells: Cells::default(),
                slot_start: vec![0],
                slot_rules: Vec::new(),
                rule_slot: Vec::with_capacity(system.rules.len()),
                x: Vec::new(),
                tables: Vec::new(),
                support: Vec::new(),
                nonnegative: true,
                sugeno: Vec::new(),
            };
            match system.kind {
                FisKind::Mamdani => {
                    for t in &v.terms {
                        let s = *t.mf.shape().ok_or_else(|| {
                            Error::Input(format!("output '{}': {} is not a shape", v.name, t.name))
                        })?;
                        plan.shapes.push(s);
                    }
                    for r in &system.rules {
                        let k = r.consequent[o];
                        if k == 0 {
                            plan.rule_slot.push(None);
                            continue;
                        }
                        let slot = Slot {
                            mf: k.unsigned_abs() - 1,
                            negated: k < 0,
                        };
                        let idx = match plan.slots.iter().position(|s| *s == slot) {
                            Some(i) => i,
                            None => {
                                plan.slots.push(slot);
                                plan.slots.len() - 1
                            }
                        };
                        plan.rule_slot.push(Some(idx as u32));
                    }
                    plan.slot_shapes = plan
                        .slots
                        .iter()
                        .map(|s| SlotShape {
                            shape: plan.shapes[s.mf as usize],
                            negated: s.negated,
                        })
                        .collect();
                    plan.cells = Cells::new(lo, hi, &plan.slot_shapes);
                    for s in 0..plan.slots.len() {
                        for (r, slot) in plan.rule_slot.iter().enumerate() {
                            if *slot == Some(s as u32) {
                                plan.slot_rules.push(r as u32);
                            }
                        }
                        plan.slot_start.push(plan.slot_rules.len());
                    }
                    if samples > 0 {
                        plan.x = vec![0.0; samples];
                        linspace_into(lo, hi, &mut plan.x);
                        // Exactly the tables' size: pushed one by one, the Vec
                        // would double its way there, holding up to 1.5 times
                        // the tables for good and twice them while it grows
                        // (megabytes at 100,000 samples, against the memory
                        // bound of `spw eval`'s cache).
                        plan.tables.reserve_exact(plan.slots.len() * samples);
                        for slot in &plan.slots {
                            let s = plan.shapes[slot.mf as usize];
                            let start = plan.tables.len();
                            for &x in &plan.x {
                                let m = s.eval(x);
                                plan.tables.push(if slot.negated { 1.0 - m } else { m });
                            }
                            let table = &plan.tables[start..];
                            plan.support
                                .push(match table.iter().position(|m| *m != 0.0) {
                                    Some(a) => {
                                        (a, table.iter().rposition(|m| *m != 0.0).unwrap_or(a) + 1)
                                    }
                                    None => (0, 0),
                                });
                        }
                        plan.nonnegative = plan.tables.iter().all(|m| *m >= 0.0);
                    }
                }
                FisKind::Sugeno => {
                    let n = system.inputs.len();
                    for t in &v.terms {
                        plan.sugeno.push(match &t.mf {
                            MembershipFunction::Constant(c) => {
                                let mut p = vec![0.0; n + 1];
                                p[n] = *c;
                                p
                            }
                            MembershipFunction::Linear(p) => p.clone(),
                            MembershipFunction::Shape(_) => {
                                return Err(Error::Input(format!(
                                    "output '{}': a Sugeno output takes constant or linear",
                                    v.name
                                )));
                            }
                        });
                    }
                    for r in &system.rules {
                        let k = r.consequent[o];
                        plan.rule_slot.push((k > 0).then(|| (k - 1) as u32));
                    }
                }
            }
            outputs.push(plan);
        }
        let max_slots = outputs.iter().map(|p| p.slots.len()).max().unwrap_or(0);
        let max_terms = match system.agg_method {
            AggMethod::Max => outputs
                .iter()
                .map(|p| p.cells.max_entries)
                .max()
                .unwrap_or(0),
            _ => system.rules.len(),
        };
        Ok(CompiledSystem {
            system: system.clone(),
            resolution,
            in_shapes,
            in_offsets,
            antecedents,
            rule_offsets,
            layout,
            negations,
            connection: system.rules.iter().map(|r| r.connection).collect(),
            weight: system.rules.iter().map(|r| r.weight).collect(),
            outputs,
            max_slots,
            max_terms,
            samples,
        })
    }

    /// The definition it was compiled from.
    pub fn system(&self) -> &FuzzySystem {
        &self.system
    }

    pub fn resolution(&self) -> Resolution {
        self.resolution
    }

    pub fn num_inputs(&self) -> usize {
        self.system.inputs.len()
    }

    pub fn num_outputs(&self) -> usize {
        self.system.outputs.len()
    }

    /// Scratch space sized for this system.
    pub fn workspace(&self) -> Workspace {
        Workspace {
            mu: vec![0.0; 2 * self.in_shapes.len()],
            firing: vec![0.0; self.weight.len()],
            level: vec![0.0; self.max_slots],
            agg: vec![0.0; self.samples],
            exact: ExactScratch::new(self.max_terms),
            shape_key: self.key(),
        }
    }

    fn key(&self) -> (usize, usize, usize, usize, usize) {
        (
            self.in_shapes.len(),
            self.weight.len(),
            self.samples,
            self.max_slots,
            self.max_terms,
        )
    }

    /// Evaluates the system at `inputs` into `outputs` (one value per output,
    /// in order), allocating nothing.
    pub fn evaluate(&self, inputs: &[f64], outputs: &mut [f64], ws: &mut Workspace) -> Result<()> {
        let n_in = self.num_inputs();
        if inputs.len() != n_in {
            return Err(Error::Input(format!(
                "the fuzzy system '{}' takes {} inputs, got {}",
                self.system.name,
                n_in,
                inputs.len()
            )));
        }
        if outputs.len() != self.num_outputs() {
            return Err(Error::Input(format!(
                "the fuzzy system '{}' has {} outputs, got room for {}",
                self.system.name,
                self.num_outputs(),
                outputs.len()
            )));
        }
        if ws.shape_key != self.key() {
            return Err(Error::Input(
                "this workspace was made for another fuzzy system".into(),
            ));
        }
        if let Some(i) = inputs.iter().position(|x| !x.is_finite()) {
            return Err(Error::NonFinite(format!("fuzzy input {}", i + 1)));
        }
        // 1. Membership of every input term, at the input as given.
        let n_terms = self.in_shapes.len();
        for (i, &x) in inputs.iter().enumerate() {
            for k in self.in_offsets[i]..self.in_offsets[i + 1] {
                ws.mu[k] = self.in_shapes[k].eval(x);
            }
        }
        if self.negations {
            let (mu, not) = ws.mu.split_at_mut(n_terms);
            for (c, &m) in not.iter_mut().zip(mu.iter()) {
                *c = 1.0 - m;
            }
        }
        // 2-3. Firing strengths.
        let total = self.fire(ws);
        // 4. No rule fires: the middle of every range.
        if total == 0.0 {
            for (y, p) in outputs.iter_mut().zip(&self.outputs) {
                *y = p.mid;
            }
            return Ok(());
        }
        match self.system.kind {
            FisKind::Sugeno => self.sugeno(inputs, outputs, ws, total),
            FisKind::Mamdani => {
                for (o, y) in outputs.iter_mut().enumerate() {
                    *y = self.mamdani(o, ws);
                }
            }
        }
        Ok(())
    }

    /// Steps 2-3: every rule's firing strength (weight applied) into
    /// `ws.firing`; returns their sum. Don't cares are left out: they are the
    /// operator's neutral element.
    fn fire(&self, ws: &mut Workspace) -> f64 {
        let and = self.system.and_method;
        let or = self.system.or_method;
        let mu = &ws.mu[..];
        let firing = &mut ws.firing[..];
        match self.layout {
            RuleLayout::Uniform { arity, connection } => match (connection, arity) {
                // The two connectives' methods as separate loops, so that each
                // compiles without a branch on the method.
                (Connection::And, 2) => match and {
                    AndMethod::Min => {
                        fire_pairs(mu, &self.antecedents, &self.weight, firing, |a, b| {
                            if a < b { a } else { b }
                        })
                    }
                    AndMethod::Prod => {
                        fire_pairs(mu, &self.antecedents, &self.weight, firing, |a, b| a * b)
                    }
                },
                (Connection::And, _) => fire_chunks(
                    mu,
                    &self.antecedents,
                    arity,
                    &self.weight,
                    firing,
                    |a, b| and.apply(a, b),
                ),
                (Connection::Or, _) => fire_chunks(
                    mu,
                    &self.antecedents,
                    arity,
                    &self.weight,
                    firing,
                    |a, b| or.apply(a, b),
                ),
            },
            RuleLayout::Mixed => {
                let mut total = 0.0;
                let rules = self.rule_offsets.windows(2).zip(&self.connection);
                for ((span, connection), (&weight, f)) in
                    rules.zip(self.weight.iter().zip(firing.iter_mut()))
                {
                    let ante = &self.antecedents[span[0]..span[1]];
                    let mut acc = mu[ante[0] as usize];
                    match connection {
                        Connection::And => {
                            for &a in &ante[1..] {
                                acc = and.apply(acc, mu[a as usize]);
                            }
                        }
                        Connection::Or => {
                            for &a in &ante[1..] {
                                acc = or.apply(acc, mu[a as usize]);
                            }
                        }
                    }
                    let w = weight * acc;
                    *f = w;
                    total += w;
                }
                total
            }
        }
    }

    /// Evaluates into a new vector (a convenience off the hot path).
    pub fn eval(&self, inputs: &[f64]) -> Result<Vec<f64>> {
        let mut ws = self.workspace();
        let mut out = vec![0.0; self.num_outputs()];
        self.evaluate(inputs, &mut out, &mut ws)?;
        Ok(out)
    }

    fn sugeno(&self, inputs: &[f64], outputs: &mut [f64], ws: &Workspace, total: f64) {
        for (o, y) in outputs.iter_mut().enumerate() {
            let plan = &self.outputs[o];
            let mut sum = 0.0;
            for (r, slot) in plan.rule_slot.iter().enumerate() {
                let z = match slot {
                    None => 0.0,
                    Some(k) => {
                        let p = &plan.sugeno[*k as usize];
                        let n = inputs.len();
                        let mut z = 0.0;
                        for i in 0..n {
                            z += inputs[i] * p[i];
                        }
                        z + p[n]
                    }
                };
                sum += ws.firing[r] * z;
            }
            *y = match self.system.defuzz_method {
                DefuzzMethod::Wtsum => sum,
                _ => sum / total,
            };
        }
    }

    fn mamdani(&self, o: usize, ws: &mut Workspace) -> f64 {
        let plan = &self.outputs[o];
        let imp = self.system.imp_method;
        let agg = self.system.agg_method;
        let method = self.system.defuzz_method;
        // With max aggregation the rules naming the same consequent merge
        // exactly: max_r imp(w_r, mu) = imp(max_r w_r, mu) for min and prod.
        // Each slot's rules are listed in rule order, so the maximum is
        // taken in the same order as a pass over all the rules would.
        if agg == AggMethod::Max {
            let level = &mut ws.level[..plan.slots.len()];
            for (s, l) in level.iter_mut().enumerate() {
                let mut top = 0.0;
                for &r in &plan.slot_rules[plan.slot_start[s]..plan.slot_start[s + 1]] {
                    let w = ws.firing[r as usize];
                    if w > top {
                        top = w;
                    }
                }
                *l = top;
            }
        }
        let result = match self.resolution {
            Resolution::Sampled(n) => {
                // Only the samples where some fired set is non-zero are
                // aggregated and defuzzified. Bit for bit the same result:
                // elsewhere the aggregate is zero, and a zero adds nothing
                // to the sums of the centroid and bisector (which start at
                // +0 and keep their order) and is never the maximum of a
                // non-negative aggregate that does not sum to zero.
                let fired = |s: usize| match agg {
                    AggMethod::Max => ws.level[s] > 0.0,
                    _ => plan.slot_rules[plan.slot_start[s]..plan.slot_start[s + 1]]
                        .iter()
                        .any(|&r| ws.firing[r as usize] > 0.0),
                };
                let (mut lo, mut hi) = (n, 0);
                for s in 0..plan.slots.len() {
                    let (a, b) = plan.support[s];
                    if a < b && fired(s) {
                        lo = lo.min(a);
                        hi = hi.max(b);
                    }
                }
                if lo >= hi {
                    // No fired set is non-zero at any sample.
                    return plan.mid;
                }
                if !plan.nonnegative {
                    (lo, hi) = (0, n);
                }
                let aggv = &mut ws.agg[..n];
                aggv[lo..hi].fill(0.0);
                if agg == AggMethod::Max {
                    for (s, &w) in ws.level[..plan.slots.len()].iter().enumerate() {
                        let (a, b) = plan.support[s];
                        if w > 0.0 && a < b {
                            let table = &plan.tables[s * n + a..s * n + b];
                            let part = &mut aggv[a..b];
                            aggregate_max(part, table, w, imp);
                        }
                    }
                } else {
                    for (r, slot) in plan.rule_slot.iter().enumerate() {
                        let w = ws.firing[r];
                        if let (Some(s), true) = (slot, w > 0.0) {
                            let s = *s as usize;
                            let (a, b) = plan.support[s];
                            let table = &plan.tables[s * n + a..s * n + b];
                            for (v, &m) in aggv[a..b].iter_mut().zip(table) {
                                *v = agg.apply(*v, imp.apply(w, m));
                            }
                        }
                    }
                }
                defuzz_sampled(&plan.x[lo..hi], &aggv[lo..hi], method)
            }
            Resolution::Exact => {
                let sets = OutputSets {
                    hi: plan.hi,
                    cells: &plan.cells,
                    slots: &plan.slot_shapes,
                    levels: &ws.level[..plan.slots.len()],
                    slot_start: &plan.slot_start,
                    slot_rules: &plan.slot_rules,
                    firing: &ws.firing,
                    imp,
                    agg,
                };
                exact::defuzzify(&sets, method, &mut ws.exact)
            }
        };
        result.unwrap_or(plan.mid)
    }

    /// The firing strength of every rule at `inputs` (weights applied), as
    /// MATLAB's `evalfis` returns them; allocates.
    pub fn firing_strengths(&self, inputs: &[f64]) -> Result<Vec<f64>> {
        let mut ws = self.workspace();
        let mut out = vec![0.0; self.num_outputs()];
        self.evaluate(inputs, &mut out, &mut ws)?;
        Ok(ws.firing)
    }
}

/// `a = max(a, imp(w, m))` element-wise (max aggregation): the inner loop
/// of the sampled path, on 256-bit vectors where the processor has AVX.
/// The same comparisons and products in every case (min and max are exact,
/// and each element is computed on its own), so the same bits.
#[inline]
fn aggregate_max(agg: &mut [f64], table: &[f64], w: f64, imp: ImpMethod) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the processor has just been found to support AVX, the only
        // requirement of the `target_feature` function.
        unsafe { aggregate_max_avx(agg, table, w, imp) };
        return;
    }
    aggregate_max_portable(agg, table, w, imp);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn aggregate_max_avx(agg: &mut [f64], table: &[f64], w: f64, imp: ImpMethod) {
    aggregate_max_portable(agg, table, w, imp);
}

#[inline(always)]
fn aggregate_max_portable(agg: &mut [f64], table: &[f64], w: f64, imp: ImpMethod) {
    // One loop per implication, so that each compiles to branch-free
    // vector code.
    match imp {
        ImpMethod::Min => {
            for (a, &m) in agg.iter_mut().zip(table) {
                let v = if w < m { w } else { m };
                *a = if v > *a { v } else { *a };
            }
        }
        ImpMethod::Prod => {
            for (a, &m) in agg.iter_mut().zip(table) {
                let v = w * m;
                *a = if v > *a { v } else { *a };
            }
        }
    }
}

/// The firing strengths of rules of two antecedents each, joined by `op`.
#[inline]
fn fire_pairs(
    mu: &[f64],
    antecedents: &[u32],
    weight: &[f64],
    firing: &mut [f64],
    op: impl Fn(f64, f64) -> f64,
) -> f64 {
    let (pairs, _) = antecedents.as_chunks::<2>();
    let mut total = 0.0;
    for ((&[a, b], &w), f) in pairs.iter().zip(weight).zip(firing.iter_mut()) {
        let v = w * op(mu[a as usize], mu[b as usize]);
        *f = v;
        total += v;
    }
    total
}

/// The firing strengths of rules of `arity` antecedents each, folded by `op`
/// from the first.
#[inline]
fn fire_chunks(
    mu: &[f64],
    antecedents: &[u32],
    arity: usize,
    weight: &[f64],
    firing: &mut [f64],
    op: impl Fn(f64, f64) -> f64,
) -> f64 {
    let mut total = 0.0;
    for ((ante, &w), f) in antecedents
        .chunks_exact(arity)
        .zip(weight)
        .zip(firing.iter_mut())
    {
        let mut acc = mu[ante[0] as usize];
        for &a in &ante[1..] {
            acc = op(acc, mu[a as usize]);
        }
        let v = w * acc;
        *f = v;
        total += v;
    }
    total
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fuzzy::fis::read_fis;
    use crate::fuzzy::self_tuning::default_self_tuning;

    /// What the sampled path computed before it kept to the fired sets'
    /// supports: every rule over every sample, then the whole range.
    fn dense(sys: &CompiledSystem, o: usize, ws: &Workspace) -> f64 {
        let plan = &sys.outputs[o];
        let n = sys.samples;
        let (imp, agg) = (sys.system.imp_method, sys.system.agg_method);
        let mut aggv = vec![0.0; n];
        for (r, slot) in plan.rule_slot.iter().enumerate() {
            let w = ws.firing[r];
            if let (Some(s), true) = (slot, w > 0.0) {
                let table = &plan.tables[*s as usize * n..(*s as usize + 1) * n];
                for (a, &m) in aggv.iter_mut().zip(table) {
                    *a = agg.apply(*a, imp.apply(w, m));
                }
            }
        }
        defuzz_sampled(&plan.x, &aggv, sys.system.defuzz_method).unwrap_or(plan.mid)
    }

    /// MATLAB's fold of the firing strengths, rule by rule as written: each
    /// antecedent's membership (or its complement), the AND or OR method
    /// from the first, times the weight.
    fn firing_as_written(sys: &CompiledSystem, inputs: &[f64]) -> Vec<f64> {
        let system = &sys.system;
        system
            .rules
            .iter()
            .map(|rule| {
                let mut acc: Option<f64> = None;
                for (i, &k) in rule.antecedent.iter().enumerate() {
                    if k == 0 {
                        continue;
                    }
                    let shape = system.inputs[i].terms[k.unsigned_abs() as usize - 1]
                        .mf
                        .shape()
                        .unwrap();
                    let m = shape.eval(inputs[i]);
                    let m = if k < 0 { 1.0 - m } else { m };
                    acc = Some(match (acc, rule.connection) {
                        (None, _) => m,
                        (Some(a), Connection::And) => system.and_method.apply(a, m),
                        (Some(a), Connection::Or) => system.or_method.apply(a, m),
                    });
                }
                rule.weight * acc.unwrap()
            })
            .collect()
    }

    /// The firing strengths of every rule layout (two antecedents each, three,
    /// mixed lengths with don't cares, OR rules, NOT antecedents, both AND
    /// and OR methods) are bit for bit the rule-by-rule fold; fails if the
    /// complements, the chunking or a method is off.
    #[test]
    fn firing_strengths_of_every_layout_are_bit_for_bit_the_rule_by_rule_fold() {
        let terms = "NumMFs=3\nMF1='lo':'trimf',[-1 0 0.6]\nMF2='mid':'gaussmf',[0.2 0.5]\n\
                     MF3='hi':'smf',[0.3 1]\n";
        let system = |inputs: usize, and: &str, or: &str, rules: &str| {
            let mut text = format!(
                "[System]\nName='t'\nType='mamdani'\nNumInputs={inputs}\nNumOutputs=1\n\
                 NumRules={}\nAndMethod='{and}'\nOrMethod='{or}'\nImpMethod='min'\n\
                 AggMethod='max'\nDefuzzMethod='centroid'\n",
                rules.lines().count()
            );
            for i in 1..=inputs {
                text += &format!("[Input{i}]\nName='x{i}'\nRange=[0 1]\n{terms}");
            }
            text += &format!("[Output1]\nName='y'\nRange=[0 1]\n{terms}[Rules]\n{rules}");
            read_fis(&text).unwrap()
        };
        let systems = [
            default_self_tuning(),
            system(
                2,
                "prod",
                "max",
                "1 2, 3 (1) : 1\n3 -1, 2 (0.5) : 1\n2 2, 1 (1) : 1\n",
            ),
            system(2, "min", "probor", "1 2, 3 (1) : 2\n-3 1, 2 (0.7) : 2\n"),
            system(
                3,
                "min",
                "max",
                "1 2 3, 3 (1) : 1\n3 -1 2, 2 (0.5) : 1\n2 2 -2, 1 (1) : 1\n",
            ),
            system(
                3,
                "prod",
                "probor",
                "1 0 3, 3 (1) : 1\n0 -1 0, 2 (0.5) : 2\n2 2 -2, 1 (1) : 2\n",
            ),
        ];
        for system in &systems {
            let compiled = CompiledSystem::new(system, Resolution::default()).unwrap();
            let mut ws = compiled.workspace();
            let n_in = compiled.num_inputs();
            let mut out = vec![0.0; compiled.num_outputs()];
            let [lo, hi] = system.inputs[0].range;
            for k in 0..=300 {
                let inputs: Vec<f64> = (0..n_in)
                    .map(|i| lo + (hi - lo) * ((k * (7 + 5 * i)) % 301) as f64 / 300.0)
                    .collect();
                compiled.evaluate(&inputs, &mut out, &mut ws).unwrap();
                let want = firing_as_written(&compiled, &inputs);
                for (got, want) in ws.firing().iter().zip(&want) {
                    assert_eq!(
                        got.to_bits(),
                        want.to_bits(),
                        "{} at {inputs:?}",
                        system.name
                    );
                }
            }
        }
    }

    /// The vector and the portable inner loops agree bit for bit, at every
    /// length (the vector loop's remainders), for both implications, with
    /// ties, zeros and signed zeros.
    #[test]
    fn vector_and_portable_aggregation_agree_bit_for_bit() {
        let mut s = 0.3127_f64;
        let mut next = || {
            s = (s * 9301.0 + 0.4929).fract();
            match (s * 10.0) as u32 {
                0 => 0.0,
                1 => -0.0,
                2 => 0.5,
                _ => s,
            }
        };
        for len in 0..40 {
            let table: Vec<f64> = (0..len).map(|_| next()).collect();
            let start: Vec<f64> = (0..len).map(|_| next()).collect();
            for imp in [ImpMethod::Min, ImpMethod::Prod] {
                for w in [0.5, 1.0, 0.25, next()] {
                    let (mut a, mut b) = (start.clone(), start.clone());
                    aggregate_max(&mut a, &table, w, imp);
                    aggregate_max_portable(&mut b, &table, w, imp);
                    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    assert_eq!(bits(&a), bits(&b), "len {len}, {imp:?}, w {w}");
                }
            }
        }
    }

    /// Keeping to the supports changes no bit, for every defuzzification,
    /// both implications, max and sum aggregation and a negated consequent
    /// (whose support is the complement of its set's).
    #[test]
    fn sampled_aggregation_over_the_supports_is_bit_for_bit_the_dense_one() {
        let mut systems = vec![default_self_tuning()];
        for (imp, agg, defuzz) in [
            ("prod", "max", "bisector"),
            ("min", "sum", "centroid"),
            ("prod", "probor", "mom"),
            ("min", "max", "som"),
            ("min", "max", "lom"),
        ] {
            let text = format!(
                "[System]\nName='t'\nType='mamdani'\nNumInputs=1\nNumOutputs=1\nNumRules=3\n\
                 AndMethod='min'\nOrMethod='max'\nImpMethod='{imp}'\nAggMethod='{agg}'\n\
                 DefuzzMethod='{defuzz}'\n[Input1]\nName='x'\nRange=[0 10]\nNumMFs=2\n\
                 MF1='lo':'trapmf',[-1 0 2 6]\nMF2='hi':'trimf',[3 7 11]\n[Output1]\nName='y'\n\
                 Range=[0 10]\nNumMFs=3\nMF1='a':'trimf',[1 2 4]\nMF2='b':'gaussmf',[0.3 8]\n\
                 MF3='c':'trapmf',[5 6 7 9]\n[Rules]\n1, 1 (1) : 1\n2, -3 (0.7) : 1\n2, 2 (0.4) : 1\n"
            );
            systems.push(read_fis(&text).unwrap());
        }
        for system in &systems {
            let compiled = CompiledSystem::new(system, Resolution::default()).unwrap();
            let mut ws = compiled.workspace();
            let n_in = compiled.num_inputs();
            let mut out = vec![0.0; compiled.num_outputs()];
            for k in 0..=400 {
                let inputs: Vec<f64> = (0..n_in)
                    .map(|i| {
                        let [lo, hi] = system.inputs[i].range;
                        lo + (hi - lo) * ((k * (7 + 3 * i)) % 401) as f64 / 400.0
                    })
                    .collect();
                compiled.evaluate(&inputs, &mut out, &mut ws).unwrap();
                for (o, y) in out.iter().enumerate() {
                    let want = dense(&compiled, o, &ws);
                    assert_eq!(y.to_bits(), want.to_bits(), "{} at {inputs:?}", system.name);
                }
            }
        }
    }
}

//! What MATLAB's Rule Viewer (`ruleview`) shows for one input vector, as
//! plain data: each rule's antecedent degrees and firing strength, the set
//! each rule implies for each output, the aggregated set and the crisp
//! output; and the out-of-range inputs MATLAB's `evalfis` warns about.
//! Text and figures are drawn from this data elsewhere (the CLI, the report).

use std::fmt;

use serde::Serialize;

use super::defuzz::linspace_into;
use super::engine::{CompiledSystem, Resolution};
use super::membership::MembershipFunction;
use super::system::{FisKind, FuzzySystem};
use crate::error::{Error, Result};

/// An input outside its variable's range. MATLAB's `evalfis` warns ("Input
/// 1 expects a value in range [0 10], but has a value of 11") and evaluates
/// it anyway, as spw does.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct OutOfRange<'a> {
    /// 0-based index of the input.
    pub input: usize,
    pub name: &'a str,
    pub value: f64,
    pub range: [f64; 2],
}

impl fmt::Display for OutOfRange<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "input {} '{}' expects a value in range [{} {}], but has a value of {}; it is evaluated as given",
            self.input + 1,
            self.name,
            self.range[0],
            self.range[1],
            self.value
        )
    }
}

impl CompiledSystem {
    /// The inputs of `inputs` that lie outside their variable's range, in
    /// order (allocation-free; the result of [`CompiledSystem::evaluate`] does
    /// not depend on it). Inputs beyond the system's count are ignored.
    pub fn out_of_range<'a>(
        &'a self,
        inputs: &'a [f64],
    ) -> impl Iterator<Item = OutOfRange<'a>> + 'a {
        self.system()
            .inputs
            .iter()
            .zip(inputs)
            .enumerate()
            .filter(|(_, (v, x))| **x < v.range[0] || **x > v.range[1])
            .map(|(i, (v, &x))| OutOfRange {
                input: i,
                name: &v.name,
                value: x,
                range: v.range,
            })
    }
}

/// Remembers which inputs were already reported, so that a run (a
/// simulation, a batch of evaluations) warns once per input, as MATLAB's
/// evalfis does once per call.
#[derive(Clone, Debug, Default)]
pub struct RangeWarnings {
    warned: Vec<bool>,
}

impl RangeWarnings {
    pub fn new(num_inputs: usize) -> Self {
        RangeWarnings {
            warned: vec![false; num_inputs],
        }
    }

    /// The out-of-range inputs of `inputs` not reported before in this run.
    pub fn check<'a>(
        &'a mut self,
        sys: &'a CompiledSystem,
        inputs: &'a [f64],
    ) -> impl Iterator<Item = OutOfRange<'a>> + 'a {
        if self.warned.len() < sys.num_inputs() {
            self.warned.resize(sys.num_inputs(), false);
        }
        sys.out_of_range(inputs)
            .filter(move |w| !std::mem::replace(&mut self.warned[w.input], true))
    }
}

/// One rule at one input vector.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RuleFiring {
    /// 1-based, as MATLAB numbers rules.
    pub rule: usize,
    /// The rule in words (`IF service is poor OR food is rancid THEN tip is cheap (weight 1)`).
    pub text: String,
    /// Per input: the degree that enters the AND/OR (`1 - mu` for a NOT),
    /// `None` for a don't care.
    pub antecedents: Vec<Option<f64>>,
    pub weight: f64,
    /// The firing strength, weight applied (what `evalfis` returns as its fourth output).
    pub firing: f64,
    /// Per output: the implied set on the output's points `x` (Mamdani), `None`
    /// for a don't-care consequent or a Sugeno system.
    pub implied: Vec<Option<Vec<f64>>>,
    /// Per output (Sugeno): the rule's crisp output `z`, `None` for a don't care.
    pub sugeno_output: Vec<Option<f64>>,
}

/// One output at one input vector.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct OutputView {
    pub name: String,
    pub range: [f64; 2],
    /// Where the sets are given (Mamdani): the output range, evenly sampled.
    pub x: Vec<f64>,
    /// The aggregated set on `x` (Mamdani; empty for Sugeno).
    pub aggregate: Vec<f64>,
    /// The crisp output, as [`CompiledSystem::evaluate`] gives it.
    pub value: f64,
}

/// MATLAB's Rule Viewer for one input vector.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RuleView {
    pub system: String,
    /// `"mamdani"` or `"sugeno"`.
    pub kind: &'static str,
    /// `"exact"` or `"sampled N"`: how `value` was defuzzified.
    pub resolution: String,
    pub defuzzification: &'static str,
    pub input_names: Vec<String>,
    pub inputs: Vec<f64>,
    /// Inputs outside their range (evaluated as given).
    pub out_of_range: Vec<String>,
    /// True when no rule fires: every output is then the middle of its range.
    pub no_rule_fired: bool,
    pub rules: Vec<RuleFiring>,
    pub outputs: Vec<OutputView>,
}

/// The Rule Viewer data of `sys` at `inputs`; Mamdani sets are given on
/// `points` evenly spaced points of each output range (at least 2; the
/// sample count itself when `sys` is sampled and `points` is 0).
pub fn rule_view(sys: &CompiledSystem, inputs: &[f64], points: usize) -> Result<RuleView> {
    let def: &FuzzySystem = sys.system();
    let values = sys.eval(inputs)?;
    let firing = sys.firing_strengths(inputs)?;
    let n = match (points, sys.resolution()) {
        (0, Resolution::Sampled(n)) => n,
        (0, Resolution::Exact) => 201,
        (p, _) => p,
    };
    if n < 2 {
        return Err(Error::invalid("points", n, "a set needs at least 2 points"));
    }
    let mut xs = Vec::new();
    for v in &def.outputs {
        let mut x = vec![0.0; if def.kind == FisKind::Mamdani { n } else { 0 }];
        linspace_into(v.range[0], v.range[1], &mut x);
        xs.push(x);
    }
    let mut rules = Vec::with_capacity(def.rules.len());
    for (r, rule) in def.rules.iter().enumerate() {
        let antecedents: Vec<Option<f64>> = rule
            .antecedent
            .iter()
            .enumerate()
            .map(|(i, &k)| {
                if k == 0 {
                    return None;
                }
                let t = &def.inputs[i].terms[k.unsigned_abs() as usize - 1];
                let mu = t.mf.shape().map_or(0.0, |s| s.eval(inputs[i]));
                Some(if k < 0 { 1.0 - mu } else { mu })
            })
            .collect();
        let w = firing[r];
        let mut implied = Vec::with_capacity(def.outputs.len());
        let mut sugeno_output = Vec::with_capacity(def.outputs.len());
        for (o, v) in def.outputs.iter().enumerate() {
            let k = rule.consequent[o];
            if k == 0 {
                implied.push(None);
                sugeno_output.push(None);
                continue;
            }
            let mf = &v.terms[k.unsigned_abs() as usize - 1].mf;
            match mf {
                MembershipFunction::Shape(s) => {
                    let set = xs[o]
                        .iter()
                        .map(|&y| {
                            let m = s.eval(y);
                            def.imp_method.apply(w, if k < 0 { 1.0 - m } else { m })
                        })
                        .collect();
                    implied.push(Some(set));
                    sugeno_output.push(None);
                }
                MembershipFunction::Constant(c) => {
                    implied.push(None);
                    sugeno_output.push(Some(*c));
                }
                MembershipFunction::Linear(p) => {
                    let ni = inputs.len();
                    let z = inputs.iter().zip(p).map(|(x, c)| x * c).sum::<f64>() + p[ni];
                    implied.push(None);
                    sugeno_output.push(Some(z));
                }
            }
        }
        rules.push(RuleFiring {
            rule: r + 1,
            text: def.rule_text(rule),
            antecedents,
            weight: rule.weight,
            firing: w,
            implied,
            sugeno_output,
        });
    }
    let outputs = def
        .outputs
        .iter()
        .enumerate()
        .map(|(o, v)| {
            // Aggregated in rule order, as fis.c folds them.
            let mut aggregate = vec![0.0; xs[o].len()];
            for r in &rules {
                if let Some(set) = &r.implied[o] {
                    for (a, &m) in aggregate.iter_mut().zip(set) {
                        *a = def.agg_method.apply(*a, m);
                    }
                }
            }
            OutputView {
                name: v.name.clone(),
                range: v.range,
                x: xs[o].clone(),
                aggregate,
                value: values[o],
            }
        })
        .collect();
    Ok(RuleView {
        system: def.name.clone(),
        kind: def.kind.matlab_name(),
        resolution: match sys.resolution() {
            Resolution::Exact => "exact".into(),
            Resolution::Sampled(n) => format!("sampled {n}"),
        },
        defuzzification: def.defuzz_method.matlab_name(),
        input_names: def.inputs.iter().map(|v| v.name.clone()).collect(),
        inputs: inputs.to_vec(),
        out_of_range: sys.out_of_range(inputs).map(|w| w.to_string()).collect(),
        no_rule_fired: firing.iter().sum::<f64>() == 0.0,
        rules,
        outputs,
    })
}

impl fmt::Display for RuleView {
    /// The Rule Viewer as text: one line per rule with its degrees and
    /// firing strength, then every output's crisp value.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let inputs: Vec<String> = self
            .input_names
            .iter()
            .zip(&self.inputs)
            .map(|(n, x)| format!("{n} = {x}"))
            .collect();
        writeln!(
            f,
            "{} system '{}' at {} ({} defuzzification, {})",
            self.kind,
            self.system,
            inputs.join(", "),
            self.defuzzification,
            self.resolution
        )?;
        for w in &self.out_of_range {
            writeln!(f, "warning: {w}")?;
        }
        for r in &self.rules {
            let degrees: Vec<String> = r
                .antecedents
                .iter()
                .map(|d| d.map_or("-".into(), |d| format!("{d:.4}")))
                .collect();
            write!(
                f,
                "rule {:>3}: degrees [{}] firing {:.6}",
                r.rule,
                degrees.join(" "),
                r.firing
            )?;
            for (o, z) in r.sugeno_output.iter().enumerate() {
                if let Some(z) = z {
                    write!(f, " z{} = {z:.6}", o + 1)?;
                }
            }
            writeln!(f, "   {}", r.text)?;
        }
        if self.no_rule_fired {
            writeln!(f, "no rule fired: every output is the middle of its range")?;
        }
        for o in &self.outputs {
            writeln!(f, "{} = {}", o.name, o.value)?;
        }
        Ok(())
    }
}

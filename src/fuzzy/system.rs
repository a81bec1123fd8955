//! The definition of a fuzzy inference system, as a MATLAB `.fis` file holds
//! it: variables with their ranges and terms, the rule list and the methods.
//! [`FuzzySystem::validate`] checks everything MATLAB checks; evaluation is the
//! business of [`super::CompiledSystem`].

use std::fmt::Write as _;

use super::membership::MembershipFunction;
use crate::error::{Error, Result};

/// `Type` of the system.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FisKind {
    /// Fuzzy output sets, aggregated and defuzzified.
    Mamdani,
    /// Crisp rule outputs (constant or linear), averaged or summed by firing strength.
    Sugeno,
}

/// `AndMethod`: the t-norm joining the antecedents of an AND rule.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AndMethod {
    Min,
    Prod,
}

/// `OrMethod`: the s-norm joining the antecedents of an OR rule.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OrMethod {
    Max,
    /// `a + b - a b`.
    Probor,
}

/// `ImpMethod`: how a firing strength shapes its consequent set (Mamdani).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImpMethod {
    /// Clip the set at the firing strength.
    Min,
    /// Scale the set by the firing strength.
    Prod,
}

/// `AggMethod`: how the rule output sets of one output combine (Mamdani).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AggMethod {
    Max,
    Sum,
    Probor,
}

/// `DefuzzMethod`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DefuzzMethod {
    /// Centre of area (Mamdani).
    Centroid,
    /// The point that halves the area (Mamdani).
    Bisector,
    /// Mean of the points where the set is maximal (Mamdani).
    Mom,
    /// Maximising point of smallest magnitude (Mamdani; MATLAB compares `|x|`).
    Som,
    /// Maximising point of largest magnitude (Mamdani; MATLAB compares `|x|`).
    Lom,
    /// Weighted average of the rule outputs (Sugeno).
    Wtaver,
    /// Weighted sum of the rule outputs (Sugeno).
    Wtsum,
}

macro_rules! matlab_names {
    ($t:ty { $($v:ident => $s:literal),* $(,)? }) => {
        impl $t {
            /// The method of this MATLAB name (case-insensitive).
            pub fn from_matlab(name: &str) -> Option<Self> {
                $(if name.eq_ignore_ascii_case($s) { return Some(<$t>::$v); })*
                None
            }
            /// The MATLAB name.
            pub fn matlab_name(self) -> &'static str {
                match self { $(<$t>::$v => $s),* }
            }
            /// Every MATLAB name of this kind, comma separated (for messages).
            pub fn known() -> &'static str {
                concat!($($s, " "),*).trim_ascii_end()
            }
        }
    };
}

matlab_names!(FisKind { Mamdani => "mamdani", Sugeno => "sugeno" });
matlab_names!(AndMethod { Min => "min", Prod => "prod" });
matlab_names!(OrMethod { Max => "max", Probor => "probor" });
matlab_names!(ImpMethod { Min => "min", Prod => "prod" });
matlab_names!(AggMethod { Max => "max", Sum => "sum", Probor => "probor" });
matlab_names!(DefuzzMethod {
    Centroid => "centroid", Bisector => "bisector", Mom => "mom", Som => "som", Lom => "lom",
    Wtaver => "wtaver", Wtsum => "wtsum",
});

impl DefuzzMethod {
    /// Whether the method belongs to Mamdani systems (else to Sugeno ones).
    pub fn is_mamdani(self) -> bool {
        !matches!(self, DefuzzMethod::Wtaver | DefuzzMethod::Wtsum)
    }
}

/// How a rule joins its antecedents (the last column of a MATLAB rule: 1 or 2).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Connection {
    And,
    Or,
}

impl Connection {
    /// MATLAB's code: 1 for AND, 2 for OR.
    pub fn code(self) -> u8 {
        match self {
            Connection::And => 1,
            Connection::Or => 2,
        }
    }
}

/// A linguistic term: a named membership function of a variable.
#[derive(Clone, Debug, PartialEq)]
pub struct Term {
    pub name: String,
    pub mf: MembershipFunction,
}

impl Term {
    pub fn new(name: impl Into<String>, mf: MembershipFunction) -> Self {
        Term {
            name: name.into(),
            mf,
        }
    }
}

/// An input or output variable.
#[derive(Clone, Debug, PartialEq)]
pub struct Variable {
    pub name: String,
    /// `[min, max]`: the universe of discourse. Inputs are not clipped to it
    /// (as MATLAB's `evalfis`); Mamdani outputs are defuzzified over it.
    pub range: [f64; 2],
    pub terms: Vec<Term>,
}

impl Variable {
    pub fn new(name: impl Into<String>, range: [f64; 2], terms: Vec<Term>) -> Self {
        Variable {
            name: name.into(),
            range,
            terms,
        }
    }

    /// The middle of the range: MATLAB's output when no rule fires.
    pub fn mid_range(&self) -> f64 {
        (self.range[0] + self.range[1]) / 2.0
    }
}

/// One rule in MATLAB's numeric form.
#[derive(Clone, Debug, PartialEq)]
pub struct Rule {
    /// One term index per input, 1-based: `k` is "is term k", `-k` is
    /// "is not term k" (`1 - mu`), 0 is "don't care".
    pub antecedent: Vec<i32>,
    /// One term index per output, same convention (0: the rule says nothing of that output).
    pub consequent: Vec<i32>,
    /// Multiplies the firing strength; in `[0, 1]`.
    pub weight: f64,
    pub connection: Connection,
}

/// A complete fuzzy inference system.
#[derive(Clone, Debug, PartialEq)]
pub struct FuzzySystem {
    pub name: String,
    pub kind: FisKind,
    pub and_method: AndMethod,
    pub or_method: OrMethod,
    /// Used by Mamdani systems only (a Sugeno file still names one).
    pub imp_method: ImpMethod,
    /// Used by Mamdani systems only (a Sugeno file still names one).
    pub agg_method: AggMethod,
    pub defuzz_method: DefuzzMethod,
    pub inputs: Vec<Variable>,
    pub outputs: Vec<Variable>,
    pub rules: Vec<Rule>,
}

fn check_name(what: &str, name: &str) -> Result<()> {
    if name.contains('\'') || name.chars().any(char::is_control) {
        return Err(Error::Input(format!(
            "{what} name '{name}' contains a quote or a control character (a .fis file cannot hold it)"
        )));
    }
    Ok(())
}

impl FuzzySystem {
    /// Checks the system as MATLAB does before evaluating it; the error names
    /// the variable, term or rule at fault.
    pub fn validate(&self) -> Result<()> {
        check_name("system", &self.name)?;
        if self.inputs.is_empty() {
            return Err(Error::Input(
                "a fuzzy system needs at least one input".into(),
            ));
        }
        if self.outputs.is_empty() {
            return Err(Error::Input(
                "a fuzzy system needs at least one output".into(),
            ));
        }
        if self.defuzz_method.is_mamdani() != (self.kind == FisKind::Mamdani) {
            return Err(Error::Input(format!(
                "DefuzzMethod '{}' does not apply to a {} system (Mamdani: centroid, bisector, mom, som, lom; Sugeno: wtaver, wtsum)",
                self.defuzz_method.matlab_name(),
                self.kind.matlab_name()
            )));
        }
        for (side, vars) in [("input", &self.inputs), ("output", &self.outputs)] {
            for (i, v) in vars.iter().enumerate() {
                let at = format!("{side} {} '{}'", i + 1, v.name);
                check_name(&at, &v.name)?;
                let [lo, hi] = v.range;
                // A Sugeno output may have an empty range (MATLAB's juggler.fis):
                // its defuzzification does not use it.
                let sugeno_output = side == "output" && self.kind == FisKind::Sugeno;
                let ordered = lo < hi || (sugeno_output && lo == hi);
                if !(lo.is_finite() && hi.is_finite() && ordered && (hi - lo).is_finite()) {
                    return Err(Error::Input(format!(
                        "{at}: Range [{lo} {hi}] must be two finite numbers, the first smaller"
                    )));
                }
                for (k, t) in v.terms.iter().enumerate() {
                    let at = format!("{at}, MF{} '{}'", k + 1, t.name);
                    check_name(&at, &t.name)?;
                    check_mf(self.kind, self.inputs.len(), side, &t.mf)
                        .map_err(|e| Error::Input(format!("{at}: {e}")))?;
                }
            }
        }
        for (r, rule) in self.rules.iter().enumerate() {
            self.check_rule(rule)
                .map_err(|e| Error::Input(format!("rule {}: {e}", r + 1)))?;
        }
        Ok(())
    }

    /// A rule's shape and indices against the variables.
    pub(crate) fn check_rule(&self, rule: &Rule) -> Result<(), String> {
        if rule.antecedent.len() != self.inputs.len() {
            return Err(format!(
                "{} antecedent indices for {} inputs",
                rule.antecedent.len(),
                self.inputs.len()
            ));
        }
        if rule.consequent.len() != self.outputs.len() {
            return Err(format!(
                "{} consequent indices for {} outputs",
                rule.consequent.len(),
                self.outputs.len()
            ));
        }
        for (side, idx, vars) in [
            ("input", &rule.antecedent, &self.inputs),
            ("output", &rule.consequent, &self.outputs),
        ] {
            for (j, (&k, v)) in idx.iter().zip(vars.iter()).enumerate() {
                if k.unsigned_abs() as usize > v.terms.len() {
                    return Err(format!(
                        "{side} {} names MF {k}, but {side} {} '{}' has {} MFs",
                        j + 1,
                        j + 1,
                        v.name,
                        v.terms.len()
                    ));
                }
            }
        }
        if rule.antecedent.iter().all(|&k| k == 0) {
            // MATLAB's evaluator (fis.c) refuses such a rule: "Rule has no premise part".
            return Err("every antecedent is 0 (don't care): the rule has no premise part".into());
        }
        if self.kind == FisKind::Sugeno
            && let Some(j) = rule.consequent.iter().position(|&k| k < 0)
        {
            {
                return Err(format!(
                    "output {} has a NOT consequent, which a Sugeno system does not allow",
                    j + 1
                ));
            }
        }
        if !(rule.weight.is_finite() && (0.0..=1.0).contains(&rule.weight)) {
            return Err(format!("weight {} is not in [0, 1]", rule.weight));
        }
        Ok(())
    }

    /// A rule in words: `IF E is NB AND EC is not PS THEN dKp is PM, dKd is NS (weight 1)`.
    pub fn rule_text(&self, rule: &Rule) -> String {
        let clause = |vars: &[Variable], j: usize, k: i32| -> String {
            let v = &vars[j];
            let term = v
                .terms
                .get(k.unsigned_abs() as usize - 1)
                .map_or("?", |t| t.name.as_str());
            if k < 0 {
                format!("{} is not {}", v.name, term)
            } else {
                format!("{} is {}", v.name, term)
            }
        };
        let joiner = match rule.connection {
            Connection::And => " AND ",
            Connection::Or => " OR ",
        };
        let ifs: Vec<String> = rule
            .antecedent
            .iter()
            .enumerate()
            .filter(|(_, k)| **k != 0)
            .map(|(j, &k)| clause(&self.inputs, j, k))
            .collect();
        let thens: Vec<String> = rule
            .consequent
            .iter()
            .enumerate()
            .filter(|(_, k)| **k != 0)
            .map(|(j, &k)| clause(&self.outputs, j, k))
            .collect();
        let thens = if thens.is_empty() {
            "nothing".to_string()
        } else {
            thens.join(", ")
        };
        format!(
            "IF {} THEN {} (weight {})",
            ifs.join(joiner),
            thens,
            rule.weight
        )
    }

    /// The whole system in words: methods, variables with ranges, terms with
    /// their membership functions and parameters, and the rules.
    pub fn describe(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "{} fuzzy system '{}': {} inputs, {} outputs, {} rules",
            match self.kind {
                FisKind::Mamdani => "Mamdani",
                FisKind::Sugeno => "Sugeno",
            },
            self.name,
            self.inputs.len(),
            self.outputs.len(),
            self.rules.len()
        );
        let _ = write!(
            s,
            "  AND {}, OR {}",
            self.and_method.matlab_name(),
            self.or_method.matlab_name()
        );
        if self.kind == FisKind::Mamdani {
            let _ = write!(
                s,
                ", implication {}, aggregation {}",
                self.imp_method.matlab_name(),
                self.agg_method.matlab_name()
            );
        }
        let _ = writeln!(s, ", defuzzification {}", self.defuzz_method.matlab_name());
        for (side, vars) in [("Input", &self.inputs), ("Output", &self.outputs)] {
            for (i, v) in vars.iter().enumerate() {
                let _ = writeln!(
                    s,
                    "{side} {} '{}' on [{}, {}], {} terms:",
                    i + 1,
                    v.name,
                    v.range[0],
                    v.range[1],
                    v.terms.len()
                );
                for (k, t) in v.terms.iter().enumerate() {
                    let params: Vec<String> =
                        t.mf.params().iter().map(|p| format!("{p}")).collect();
                    let _ = writeln!(
                        s,
                        "  {:>2}. {:<8} {}[{}]",
                        k + 1,
                        t.name,
                        t.mf.type_name(),
                        params.join(" ")
                    );
                }
            }
        }
        let _ = writeln!(s, "Rules:");
        for (r, rule) in self.rules.iter().enumerate() {
            let _ = writeln!(s, "  {:>3}. {}", r + 1, self.rule_text(rule));
        }
        s
    }
}

/// Whether a membership function may stand on this side (`"input"` or
/// `"output"`) of a system of this kind.
pub(crate) fn check_mf(
    kind: FisKind,
    num_inputs: usize,
    side: &str,
    mf: &MembershipFunction,
) -> Result<(), String> {
    let sugeno_output = side == "output" && kind == FisKind::Sugeno;
    match mf {
        MembershipFunction::Shape(s) if !sugeno_output => s.check(),
        MembershipFunction::Shape(s) => Err(format!(
            "a Sugeno output takes constant or linear, not {}",
            s.name()
        )),
        MembershipFunction::Constant(c) if sugeno_output => {
            if c.is_finite() {
                Ok(())
            } else {
                Err("constant parameter is not a finite number".into())
            }
        }
        MembershipFunction::Linear(p) if sugeno_output => {
            let n = num_inputs + 1;
            if p.len() != n {
                Err(format!(
                    "linear needs NumInputs + 1 = {n} parameters [c1 ... c{} c0], got {}",
                    n - 1,
                    p.len()
                ))
            } else if p.iter().any(|v| !v.is_finite()) {
                Err("linear parameters must be finite numbers".into())
            } else {
                Ok(())
            }
        }
        other => Err(format!(
            "{} is a Sugeno output function; {} takes {}",
            other.type_name(),
            if side == "input" {
                "an input"
            } else {
                "a Mamdani output"
            },
            super::membership::SHAPE_NAMES.join(", ")
        )),
    }
}

// The operators, written as MATLAB's evaluator writes them (`fis.c`:
// `x < y ? x : y` and so on), so that ties and zeros come out identically.

impl AndMethod {
    #[inline]
    pub fn apply(self, a: f64, b: f64) -> f64 {
        match self {
            AndMethod::Min => {
                if a < b {
                    a
                } else {
                    b
                }
            }
            AndMethod::Prod => a * b,
        }
    }
}

impl OrMethod {
    #[inline]
    pub fn apply(self, a: f64, b: f64) -> f64 {
        match self {
            OrMethod::Max => {
                if a > b {
                    a
                } else {
                    b
                }
            }
            OrMethod::Probor => a + b - a * b,
        }
    }
}

impl ImpMethod {
    /// The rule's output membership at a point whose consequent membership is
    /// `mu`, for firing strength `w`.
    #[inline]
    pub fn apply(self, w: f64, mu: f64) -> f64 {
        match self {
            ImpMethod::Min => {
                if w < mu {
                    w
                } else {
                    mu
                }
            }
            ImpMethod::Prod => w * mu,
        }
    }
}

impl AggMethod {
    #[inline]
    pub fn apply(self, a: f64, b: f64) -> f64 {
        match self {
            AggMethod::Max => {
                if a > b {
                    a
                } else {
                    b
                }
            }
            AggMethod::Sum => a + b,
            AggMethod::Probor => a + b - a * b,
        }
    }
}

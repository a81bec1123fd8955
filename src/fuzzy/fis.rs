//! MATLAB `.fis` files: the text format of the Fuzzy Logic Toolbox
//! (`readfis` / `writefis`).
//!
//! ```text
//! [System]
//! Name='tipper'
//! Type='mamdani'
//! Version=2.0
//! NumInputs=2
//! NumOutputs=1
//! NumRules=3
//! AndMethod='min'
//! OrMethod='max'
//! ImpMethod='min'
//! AggMethod='max'
//! DefuzzMethod='centroid'
//!
//! [Input1]
//! Name='service'
//! Range=[0 10]
//! NumMFs=3
//! MF1='poor':'gaussmf',[1.5 0]
//! ...
//!
//! [Output1]
//! ...
//!
//! [Rules]
//! 1 1, 1 (1) : 2
//! ```
//!
//! A rule line is the input term indices, a comma, the output term indices,
//! the weight in parentheses, a colon and the connection (1 AND, 2 OR);
//! `-k` is NOT, 0 is don't care. Lines starting with `%` are comments. A bad
//! file is a [`FisError`] naming the line and what is wrong with it.

use std::fmt::Write as _;
use std::path::Path;

use super::membership::MembershipFunction;
use super::system::{
    AggMethod, AndMethod, Connection, DefuzzMethod, FisKind, FuzzySystem, ImpMethod, OrMethod,
    Rule, Term, Variable, check_mf,
};
use crate::error::{Error, Result};

/// What is wrong with a `.fis` text, and on which line (1-based; 0 when the
/// fault is not on one line).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{}", if *.line > 0 { format!("line {}: {}", .line, .message) } else { .message.clone() })]
pub struct FisError {
    pub line: usize,
    pub message: String,
}

fn err<T>(line: usize, message: impl Into<String>) -> Result<T, FisError> {
    Err(FisError {
        line,
        message: message.into(),
    })
}

/// One `key=value` line.
#[derive(Debug)]
struct Entry {
    key: String,
    value: String,
    line: usize,
}

#[derive(Debug)]
struct Section {
    name: String,
    line: usize,
    entries: Vec<Entry>,
    /// The raw lines of `[Rules]`.
    raw: Vec<(String, usize)>,
}

impl Section {
    fn get(&self, key: &str) -> Option<&Entry> {
        self.entries
            .iter()
            .find(|e| e.key.eq_ignore_ascii_case(key))
    }

    fn require(&self, key: &str) -> Result<&Entry, FisError> {
        self.get(key).ok_or_else(|| FisError {
            line: self.line,
            message: format!("[{}] has no {key}= line", self.name),
        })
    }
}

/// A line without its trailing comment: from the first `%` or `#` outside
/// single quotes (fis.c cuts a line at `%`, fuzzylite at `#`; quotes keep
/// names such as `'50% load'` whole).
fn strip_comment(line: &str) -> &str {
    let mut quoted = false;
    for (i, c) in line.char_indices() {
        match c {
            '\'' => quoted = !quoted,
            '%' | '#' if !quoted => return &line[..i],
            _ => {}
        }
    }
    line
}

fn split_sections(text: &str) -> Result<Vec<Section>, FisError> {
    let text = text.replace("\r\n", "\n").replace('\r', "\n");
    let mut sections: Vec<Section> = Vec::new();
    // readfis.m skips every line before the one holding [System].
    let mut seen_system = false;
    for (i, raw) in text.split('\n').enumerate() {
        let line = i + 1;
        let t = strip_comment(raw.trim_start_matches('\u{feff}')).trim();
        if t.is_empty() {
            continue;
        }
        if !seen_system {
            if t.eq_ignore_ascii_case("[System]") {
                seen_system = true;
            } else {
                continue;
            }
        }
        if t.starts_with('[') {
            if !t.ends_with(']') {
                return err(
                    line,
                    format!("a section header must look like [Name], got '{t}'"),
                );
            }
            let name = t[1..t.len() - 1].trim().to_string();
            if let Some(prev) = sections.iter().find(|s| s.name.eq_ignore_ascii_case(&name)) {
                return err(
                    line,
                    format!(
                        "section [{name}] appears twice (first at line {})",
                        prev.line
                    ),
                );
            }
            sections.push(Section {
                name,
                line,
                entries: Vec::new(),
                raw: Vec::new(),
            });
            continue;
        }
        let Some(current) = sections.last_mut() else {
            unreachable!("lines before [System] are skipped");
        };
        if current.name.eq_ignore_ascii_case("Rules") {
            current.raw.push((t.to_string(), line));
            continue;
        }
        let Some((k, v)) = t.split_once('=') else {
            return err(
                line,
                format!("expected key=value in [{}], got '{t}'", current.name),
            );
        };
        let key = k.trim().to_string();
        if let Some(prev) = current.get(&key) {
            return err(
                line,
                format!(
                    "{key} appears twice in [{}] (first at line {})",
                    current.name, prev.line
                ),
            );
        }
        current.entries.push(Entry {
            key,
            value: v.trim().to_string(),
            line,
        });
    }
    Ok(sections)
}

/// `'text'` -> `text`.
fn quoted(e: &Entry) -> Result<String, FisError> {
    let v = e.value.as_str();
    if v.len() >= 2 && v.starts_with('\'') && v.ends_with('\'') {
        let inner = &v[1..v.len() - 1];
        if !inner.contains('\'') {
            return Ok(inner.to_string());
        }
    }
    err(
        e.line,
        format!(
            "{} must be a quoted string like {}='text', got {}",
            e.key, e.key, v
        ),
    )
}

fn count(e: &Entry) -> Result<usize, FisError> {
    match e.value.trim().parse::<f64>() {
        Ok(v) if v >= 0.0 && v.fract() == 0.0 && v < 1e9 => Ok(v as usize),
        _ => err(
            e.line,
            format!(
                "{} must be a non-negative integer, got '{}'",
                e.key, e.value
            ),
        ),
    }
}

fn number(s: &str, line: usize, what: &str) -> Result<f64, FisError> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => err(
            line,
            format!("{what}: '{}' is not a finite number", s.trim()),
        ),
    }
}

/// `[a b c]` (spaces and/or commas between the numbers).
fn vector(s: &str, line: usize, what: &str) -> Result<Vec<f64>, FisError> {
    let t = s.trim();
    if !(t.starts_with('[') && t.ends_with(']')) {
        return err(
            line,
            format!("{what} must be a bracketed list like [0 1], got '{t}'"),
        );
    }
    t[1..t.len() - 1]
        .split(|c: char| c.is_whitespace() || c == ',')
        .filter(|p| !p.is_empty())
        .map(|p| number(p, line, what))
        .collect()
}

/// A method key; when it is missing, `default` (readfis.m's defaults).
fn method<T>(
    sys: &Section,
    key: &str,
    parse: impl Fn(&str) -> Option<T>,
    known: &str,
    default: T,
) -> Result<(T, usize), FisError> {
    let Some(e) = sys.get(key) else {
        return Ok((default, sys.line));
    };
    let name = quoted(e)?;
    match parse(&name) {
        Some(m) => Ok((m, e.line)),
        None => err(
            e.line,
            format!(
                "{key} '{name}' is not supported (known: {}); custom MATLAB functions cannot run here",
                known.replace(' ', ", ")
            ),
        ),
    }
}

/// `MF3='NS':'trimf',[-3 -1 1]` -> `(3, "NS", "trimf", [-3, -1, 1])`.
fn mf_line(e: &Entry) -> Result<(usize, String, String, Vec<f64>), FisError> {
    let index = e.key[2..]
        .parse::<usize>()
        .ok()
        .filter(|k| *k >= 1)
        .ok_or_else(|| FisError {
            line: e.line,
            message: format!(
                "'{}' is not a membership function key (MF1, MF2, ...)",
                e.key
            ),
        })?;
    let bad = || FisError {
        line: e.line,
        message: format!(
            "{} must look like {}='name':'type',[parameters], got {}",
            e.key, e.key, e.value
        ),
    };
    let v = e.value.as_str();
    let rest = v.strip_prefix('\'').ok_or_else(bad)?;
    let (name, rest) = rest.split_once('\'').ok_or_else(bad)?;
    let rest = rest
        .trim_start()
        .strip_prefix(':')
        .ok_or_else(bad)?
        .trim_start();
    let rest = rest.strip_prefix('\'').ok_or_else(bad)?;
    let (kind, rest) = rest.split_once('\'').ok_or_else(bad)?;
    let rest = rest.trim_start().strip_prefix(',').ok_or_else(bad)?;
    let params = vector(rest, e.line, &format!("{} parameters", e.key))?;
    Ok((index, name.to_string(), kind.trim().to_string(), params))
}

fn variable(
    sec: &Section,
    side: &str,
    kind: FisKind,
    num_inputs: usize,
    warnings: &mut Vec<FisWarning>,
) -> Result<Variable, FisError> {
    for e in &sec.entries {
        let k = e.key.to_ascii_lowercase();
        if !(k == "name" || k == "range" || k == "nummfs" || k.starts_with("mf")) {
            return err(
                e.line,
                format!(
                    "unknown key '{}' in [{}] (known: Name, Range, NumMFs, MF1, MF2, ...)",
                    e.key, sec.name
                ),
            );
        }
    }
    let name = quoted(sec.require("Name")?)?;
    let range_e = sec.require("Range")?;
    let range = vector(&range_e.value, range_e.line, "Range")?;
    let sugeno_output = side == "output" && kind == FisKind::Sugeno;
    if range.len() == 2 && range[0] == range[1] && sugeno_output {
        // MATLAB's juggler.fis: a Sugeno output's range is not used by its
        // defuzzification (only when no rule fires: the middle).
        warnings.push(FisWarning {
            line: range_e.line,
            message: format!(
                "Range of [{}] is empty ({}); a Sugeno output does not use it (an output no rule fires is {})",
                sec.name, range_e.value, range[0]
            ),
        });
    } else if range.len() != 2 || range[0] >= range[1] || !(range[1] - range[0]).is_finite() {
        return err(
            range_e.line,
            format!(
                "Range of [{}] must be [min max] with min < max (and a finite width), got {}",
                sec.name, range_e.value
            ),
        );
    }
    let num_e = sec.require("NumMFs")?;
    let num = count(num_e)?;
    let lines = sec
        .entries
        .iter()
        .filter(|e| e.key.to_ascii_lowercase().starts_with("mf"))
        .count();
    if lines < num {
        // Checked before anything is sized by the declared count.
        return err(
            num_e.line,
            format!(
                "[{}] declares NumMFs={num} but has {lines} MF lines",
                sec.name
            ),
        );
    }
    let mut terms: Vec<Option<Term>> = vec![None; num];
    for e in &sec.entries {
        let k = e.key.to_ascii_lowercase();
        if k == "name" || k == "range" || k == "nummfs" {
            continue;
        }
        let (index, term, mf_type, params) = mf_line(e)?;
        if index > num {
            return err(
                e.line,
                format!(
                    "{} but [{}] declares NumMFs={num} (line {})",
                    e.key, sec.name, num_e.line
                ),
            );
        }
        let at = format!("{} '{term}' of [{}]", e.key, sec.name);
        let mf = MembershipFunction::from_matlab(&mf_type, &params).map_err(|m| FisError {
            line: e.line,
            message: format!("{at}: {m}"),
        })?;
        check_mf(kind, num_inputs, side, &mf).map_err(|m| FisError {
            line: e.line,
            message: format!("{at}: {m}"),
        })?;
        if term.contains('\'') || term.chars().any(char::is_control) {
            return err(
                e.line,
                format!("{at}: the name contains a quote or a control character"),
            );
        }
        terms[index - 1] = Some(Term::new(term, mf));
    }
    let found = terms.iter().filter(|t| t.is_some()).count();
    if found != num {
        let missing: Vec<String> = terms
            .iter()
            .enumerate()
            .filter(|(_, t)| t.is_none())
            .map(|(k, _)| format!("MF{}", k + 1))
            .collect();
        return err(
            num_e.line,
            format!(
                "[{}] declares NumMFs={num} but has {found} MF lines (missing {})",
                sec.name,
                missing.join(", ")
            ),
        );
    }
    Ok(Variable::new(
        name,
        [range[0], range[1]],
        terms.into_iter().flatten().collect(),
    ))
}

fn integer_index(s: &str, line: usize, rule: usize) -> Result<i32, FisError> {
    match s.parse::<f64>() {
        Ok(v) if v.fract() == 0.0 && v.abs() < 1e6 => Ok(v as i32),
        _ => err(
            line,
            format!("rule {rule}: '{s}' is not an integer MF index"),
        ),
    }
}

fn rule_line(text: &str, line: usize, n: usize, sys: &FuzzySystem) -> Result<Rule, FisError> {
    let shape = || FisError {
        line,
        message: format!(
            "rule {n}: expected 'in1 ... inN, out1 ... outM (weight) : connection', got '{text}'"
        ),
    };
    let (body, conn) = text.rsplit_once(':').ok_or_else(shape)?;
    let (body, weight) = body.split_once('(').ok_or_else(shape)?;
    let weight = weight.trim().strip_suffix(')').ok_or_else(shape)?;
    let (ante, cons) = body.split_once(',').ok_or_else(shape)?;
    let ante: Vec<i32> = ante
        .split_whitespace()
        .map(|s| integer_index(s, line, n))
        .collect::<Result<_, _>>()?;
    let cons: Vec<i32> = cons
        .split_whitespace()
        .map(|s| integer_index(s, line, n))
        .collect::<Result<_, _>>()?;
    if ante.len() != sys.inputs.len() {
        return err(
            line,
            format!(
                "rule {n} has {} antecedent indices, but NumInputs={}",
                ante.len(),
                sys.inputs.len()
            ),
        );
    }
    if cons.len() != sys.outputs.len() {
        return err(
            line,
            format!(
                "rule {n} has {} consequent indices, but NumOutputs={}",
                cons.len(),
                sys.outputs.len()
            ),
        );
    }
    let weight = number(weight, line, &format!("rule {n} weight"))?;
    let connection = match conn.trim() {
        "1" => Connection::And,
        "2" => Connection::Or,
        other => {
            return err(
                line,
                format!("rule {n}: the connection must be 1 (AND) or 2 (OR), got '{other}'"),
            );
        }
    };
    let rule = Rule {
        antecedent: ante,
        consequent: cons,
        weight,
        connection,
    };
    sys.check_rule(&rule).map_err(|m| FisError {
        line,
        message: format!("rule {n}: {m}"),
    })?;
    Ok(rule)
}

/// Something a `.fis` file holds that MATLAB accepts but that is worth
/// saying (a Sugeno output with an empty range), with its line.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FisWarning {
    pub line: usize,
    pub message: String,
}

impl std::fmt::Display for FisWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "line {}: {}", self.line, self.message)
    }
}

/// Parses the text of a MATLAB `.fis` file (warnings dropped: see
/// [`read_fis_with_warnings`]).
pub fn read_fis(text: &str) -> Result<FuzzySystem, FisError> {
    read_fis_with_warnings(text).map(|(s, _)| s)
}

/// Parses the text of a MATLAB `.fis` file, with what it accepted but
/// warns about.
pub fn read_fis_with_warnings(text: &str) -> Result<(FuzzySystem, Vec<FisWarning>), FisError> {
    let mut warnings = Vec::new();
    let sections = split_sections(text)?;
    let Some(sys) = sections
        .iter()
        .find(|s| s.name.eq_ignore_ascii_case("System"))
    else {
        return err(0, "no [System] section");
    };
    const SYSTEM_KEYS: [&str; 11] = [
        "Name",
        "Type",
        "Version",
        "NumInputs",
        "NumOutputs",
        "NumRules",
        "AndMethod",
        "OrMethod",
        "ImpMethod",
        "AggMethod",
        "DefuzzMethod",
    ];
    for e in &sys.entries {
        if !SYSTEM_KEYS.iter().any(|k| k.eq_ignore_ascii_case(&e.key)) {
            return err(
                e.line,
                format!(
                    "unknown key '{}' in [System] (known: {})",
                    e.key,
                    SYSTEM_KEYS.join(", ")
                ),
            );
        }
    }
    let name = match sys.get("Name") {
        Some(e) => quoted(e)?,
        None => String::new(),
    };
    // Missing methods take readfis.m's defaults (mamdani, min, max, min, max,
    // centroid; a Sugeno system's is wtaver, the only one readfis would not
    // make it fail on).
    let (kind, _) = method(
        sys,
        "Type",
        FisKind::from_matlab,
        FisKind::known(),
        FisKind::Mamdani,
    )?;
    let (and_method, _) = method(
        sys,
        "AndMethod",
        AndMethod::from_matlab,
        AndMethod::known(),
        AndMethod::Min,
    )?;
    let (or_method, _) = method(
        sys,
        "OrMethod",
        OrMethod::from_matlab,
        OrMethod::known(),
        OrMethod::Max,
    )?;
    let (imp_method, _) = method(
        sys,
        "ImpMethod",
        ImpMethod::from_matlab,
        ImpMethod::known(),
        ImpMethod::Min,
    )?;
    let (agg_method, _) = method(
        sys,
        "AggMethod",
        AggMethod::from_matlab,
        AggMethod::known(),
        AggMethod::Max,
    )?;
    let (defuzz_method, defuzz_line) = method(
        sys,
        "DefuzzMethod",
        DefuzzMethod::from_matlab,
        DefuzzMethod::known(),
        match kind {
            FisKind::Mamdani => DefuzzMethod::Centroid,
            FisKind::Sugeno => DefuzzMethod::Wtaver,
        },
    )?;
    if defuzz_method.is_mamdani() != (kind == FisKind::Mamdani) {
        return err(
            defuzz_line,
            format!(
                "DefuzzMethod '{}' does not apply to a {} system (Mamdani: centroid, bisector, mom, som, lom; Sugeno: wtaver, wtsum)",
                defuzz_method.matlab_name(),
                kind.matlab_name()
            ),
        );
    }
    let ni_e = sys.require("NumInputs")?;
    let no_e = sys.require("NumOutputs")?;
    // NumRules is optional (readfis.m reads rules to the end of the file);
    // when given it must match.
    let nr_e = sys.get("NumRules");
    let (ni, no) = (count(ni_e)?, count(no_e)?);
    let nr = nr_e.map(count).transpose()?;
    if ni == 0 || no == 0 {
        return err(
            if ni == 0 { ni_e.line } else { no_e.line },
            "a fuzzy system needs at least one input and one output",
        );
    }
    // Every section must be one we know, within the declared counts.
    for s in &sections {
        let lower = s.name.to_ascii_lowercase();
        let numbered = |prefix: &str| -> Option<usize> {
            lower
                .strip_prefix(prefix)
                .and_then(|d| d.parse::<usize>().ok())
        };
        if lower == "system" || lower == "rules" {
            continue;
        } else if let Some(k) = numbered("input") {
            if k == 0 || k > ni {
                return err(
                    s.line,
                    format!(
                        "section [{}] but NumInputs={ni} (line {})",
                        s.name, ni_e.line
                    ),
                );
            }
        } else if let Some(k) = numbered("output") {
            if k == 0 || k > no {
                return err(
                    s.line,
                    format!(
                        "section [{}] but NumOutputs={no} (line {})",
                        s.name, no_e.line
                    ),
                );
            }
        } else {
            return err(
                s.line,
                format!(
                    "unknown section [{}] (known: System, Input1.., Output1.., Rules)",
                    s.name
                ),
            );
        }
    }
    let find = |prefix: &str, k: usize, decl: &Entry| -> Result<&Section, FisError> {
        let want = format!("{prefix}{k}");
        sections
            .iter()
            .find(|s| s.name.eq_ignore_ascii_case(&want))
            .ok_or_else(|| FisError {
                line: decl.line,
                message: format!(
                    "{}={} but there is no [{want}] section",
                    decl.key, decl.value
                ),
            })
    };
    let mut inputs = Vec::new();
    for k in 1..=ni {
        inputs.push(variable(
            find("Input", k, ni_e)?,
            "input",
            kind,
            ni,
            &mut warnings,
        )?);
    }
    let mut outputs = Vec::new();
    for k in 1..=no {
        outputs.push(variable(
            find("Output", k, no_e)?,
            "output",
            kind,
            ni,
            &mut warnings,
        )?);
    }
    let mut system = FuzzySystem {
        name,
        kind,
        and_method,
        or_method,
        imp_method,
        agg_method,
        defuzz_method,
        inputs,
        outputs,
        rules: Vec::new(),
    };
    let rules_sec = sections
        .iter()
        .find(|s| s.name.eq_ignore_ascii_case("Rules"));
    let raw: &[(String, usize)] = rules_sec.map_or(&[], |s| &s.raw);
    if let (Some(nr), Some(nr_e)) = (nr, nr_e)
        && raw.len() != nr
    {
        return err(
            nr_e.line,
            match rules_sec {
                Some(s) => format!(
                    "NumRules={nr} but [Rules] (line {}) has {} rule lines",
                    s.line,
                    raw.len()
                ),
                None => format!("NumRules={nr} but there is no [Rules] section"),
            },
        );
    }
    for (n, (text, line)) in raw.iter().enumerate() {
        let rule = rule_line(text, *line, n + 1, &system)?;
        system.rules.push(rule);
    }
    system.validate().map_err(|e| FisError {
        line: 0,
        message: e.to_string(),
    })?;
    Ok((system, warnings))
}

/// A number as MATLAB reads it back to the same double: the shortest
/// round-trip decimal, in exponent form only for very large or small values.
fn num(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else if v.abs() >= 1e15 || v.abs() < 1e-5 {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

fn nums(v: &[f64]) -> String {
    v.iter().map(|x| num(*x)).collect::<Vec<_>>().join(" ")
}

/// The text of a `.fis` file for `system`, in `writefis`'s layout; numbers
/// are written so that [`read_fis`] gives back the identical system.
pub fn write_fis(system: &FuzzySystem) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "[System]");
    let _ = writeln!(s, "Name='{}'", system.name);
    let _ = writeln!(s, "Type='{}'", system.kind.matlab_name());
    let _ = writeln!(s, "Version=2.0");
    let _ = writeln!(s, "NumInputs={}", system.inputs.len());
    let _ = writeln!(s, "NumOutputs={}", system.outputs.len());
    let _ = writeln!(s, "NumRules={}", system.rules.len());
    let _ = writeln!(s, "AndMethod='{}'", system.and_method.matlab_name());
    let _ = writeln!(s, "OrMethod='{}'", system.or_method.matlab_name());
    let _ = writeln!(s, "ImpMethod='{}'", system.imp_method.matlab_name());
    let _ = writeln!(s, "AggMethod='{}'", system.agg_method.matlab_name());
    let _ = writeln!(s, "DefuzzMethod='{}'", system.defuzz_method.matlab_name());
    for (side, vars) in [("Input", &system.inputs), ("Output", &system.outputs)] {
        for (i, v) in vars.iter().enumerate() {
            let _ = writeln!(s);
            let _ = writeln!(s, "[{side}{}]", i + 1);
            let _ = writeln!(s, "Name='{}'", v.name);
            let _ = writeln!(s, "Range=[{}]", nums(&v.range));
            let _ = writeln!(s, "NumMFs={}", v.terms.len());
            for (k, t) in v.terms.iter().enumerate() {
                let _ = writeln!(
                    s,
                    "MF{}='{}':'{}',[{}]",
                    k + 1,
                    t.name,
                    t.mf.type_name(),
                    nums(&t.mf.params())
                );
            }
        }
    }
    let _ = writeln!(s);
    let _ = writeln!(s, "[Rules]");
    for r in &system.rules {
        let ints = |v: &[i32]| {
            v.iter()
                .map(|k| k.to_string())
                .collect::<Vec<_>>()
                .join(" ")
        };
        let _ = writeln!(
            s,
            "{}, {} ({}) : {}",
            ints(&r.antecedent),
            ints(&r.consequent),
            num(r.weight),
            r.connection.code()
        );
    }
    s
}

/// Reads and parses a `.fis` file; the error names the file and the line.
pub fn load_fis(path: &Path) -> Result<FuzzySystem> {
    load_fis_with_warnings(path).map(|(s, _)| s)
}

/// [`load_fis`], with the warnings of [`read_fis_with_warnings`].
pub fn load_fis_with_warnings(path: &Path) -> Result<(FuzzySystem, Vec<FisWarning>)> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io("reading", path, e))?;
    read_fis_with_warnings(&text).map_err(|e| Error::Fis {
        path: path.to_path_buf(),
        line: e.line,
        message: e.message,
    })
}

/// Writes `system` as a `.fis` file, whole or not at all.
pub fn save_fis(path: &Path, system: &FuzzySystem) -> Result<()> {
    system.validate()?;
    crate::report::output::atomic_write(path, write_fis(system).as_bytes())
        .map_err(|e| Error::Input(format!("{e:#}")))
}

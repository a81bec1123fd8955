//! `modelDescription.xml` (FMI 2.0, co-simulation) from a unit's variables,
//! and its GUID: a hash of the description itself, so that a unit refuses a
//! description that is not its own.

use std::fmt::Write;

use super::variables::{Causality, EnumType, Part, Type, Value, Variability, Variable};

/// The log categories the units use (names predefined by FMI 2.0).
pub const LOG_CATEGORIES: [(&str, &str); 3] = [
    ("logStatusError", "errors: the message of every fmi2Error"),
    ("logStatusWarning", "warnings"),
    ("logAll", "everything, including what the unit built"),
];

/// SI base-unit exponents (kg, m, s, rad) of each unit the variables use.
const UNITS: [(&str, [i32; 4]); 18] = [
    ("m", [0, 1, 0, 0]),
    ("kg", [1, 0, 0, 0]),
    ("kg.m2", [1, 2, 0, 0]),
    ("m/s2", [0, 1, -2, 0]),
    ("N.m", [1, 2, -2, 0]),
    ("N.m.s/rad", [1, 2, -1, -1]),
    ("N.m/rad", [1, 2, -2, -1]),
    ("N.m/(rad.s)", [1, 2, -3, -1]),
    ("rad", [0, 0, 0, 1]),
    ("rad/s", [0, 0, -1, 1]),
    ("rad/s2", [0, 0, -2, 1]),
    ("rad.s", [0, 0, 1, 1]),
    ("1/rad", [0, 0, 0, -1]),
    ("s/rad", [0, 0, 1, -1]),
    ("s", [0, 0, 1, 0]),
    ("Hz", [0, 0, -1, 0]),
    ("1/s", [0, 0, -1, 0]),
    ("1/s2", [0, 0, -2, 0]),
];

/// A unit's model description: its variables, the XML and the GUID in it.
#[derive(Clone, Debug)]
pub struct ModelDescription {
    pub part: Part,
    pub variables: Vec<Variable>,
    pub guid: String,
    pub xml: String,
}

/// What the description says besides the variables.
#[derive(Clone, Debug)]
pub struct Experiment {
    /// The scenario's name.
    pub scenario: String,
    /// The default experiment: stop time and communication step, s.
    pub stop_time: f64,
    pub step: f64,
}

impl ModelDescription {
    pub fn new(part: Part, variables: Vec<Variable>, experiment: &Experiment) -> Self {
        const PLACEHOLDER: &str = "{GUID}";
        let body = write_xml(part, &variables, experiment, PLACEHOLDER);
        let guid = guid_of(&body);
        let xml = body.replacen(PLACEHOLDER, &guid, 1);
        ModelDescription {
            part,
            variables,
            guid,
            xml,
        }
    }

    /// The variable of a value reference.
    pub fn variable(&self, vr: u32) -> Option<&Variable> {
        self.variables.get(vr as usize)
    }
}

/// A number as `xs:double`: shortest round-trip form, `INF` for infinity.
pub fn xml_number(x: f64) -> String {
    if x == f64::INFINITY {
        "INF".into()
    } else if x == f64::NEG_INFINITY {
        "-INF".into()
    } else if x.is_nan() {
        "NaN".into()
    } else {
        // Display never uses an exponent (1e-300 would print 300 zeros);
        // LowerExp is the shortest round-trip form with one.
        let fixed = format!("{x}");
        let exp = format!("{x:e}");
        if fixed.len() <= exp.len() { fixed } else { exp }
    }
}

/// Escapes text for an XML attribute.
pub fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c if (c as u32) < 0x20 && c != '\t' && c != '\n' => out.push(' '),
            c => out.push(c),
        }
    }
    out
}

/// 128 bits of two FNV-1a hashes (different offsets) as `{8-4-4-4-12}`.
fn guid_of(text: &str) -> String {
    let fnv = |offset: u64| {
        text.bytes().fold(offset, |h, b| {
            (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
        })
    };
    let a = fnv(0xcbf2_9ce4_8422_2325);
    let b = fnv(0x6c62_272e_07bb_0142);
    let hex = format!("{a:016x}{b:016x}");
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &hex[0..8],
        &hex[8..12],
        &hex[12..16],
        &hex[16..20],
        &hex[20..32]
    )
}

fn causality_name(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::Input => "input",
        Causality::Output => "output",
    }
}

fn variability_name(v: Variability) -> &'static str {
    match v {
        Variability::Fixed => "fixed",
        Variability::Discrete => "discrete",
        Variability::Continuous => "continuous",
    }
}

fn write_xml(part: Part, vars: &[Variable], experiment: &Experiment, guid: &str) -> String {
    let id = part.model_identifier();
    let mut x = String::with_capacity(256 * vars.len() + 4096);
    let description = match part {
        Part::Plant => format!(
            "spw's 3-RSR spheroid wrist, the full rigid-body model (virtual prototype) of scenario '{}', \
             integrated over each communication step with the torque held",
            experiment.scenario
        ),
        Part::Controller => format!(
            "spw's joint controller of scenario '{}', sampled once per communication step",
            experiment.scenario
        ),
    };
    let _ = writeln!(x, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        x,
        r#"<fmiModelDescription fmiVersion="2.0" modelName="{id}" guid="{guid}" description="{}" author="spw" version="{}" generationTool="spw {}" variableNamingConvention="structured" numberOfEventIndicators="0">"#,
        xml_escape(&description),
        env!("CARGO_PKG_VERSION"),
        env!("CARGO_PKG_VERSION"),
    );
    let _ = writeln!(
        x,
        r#"  <CoSimulation modelIdentifier="{id}" needsExecutionTool="false" canHandleVariableCommunicationStepSize="{}" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>"#,
        part == Part::Plant
    );
    let used: Vec<&str> = {
        let mut u: Vec<&str> = vars.iter().filter_map(|v| v.unit).collect();
        u.sort_unstable();
        u.dedup();
        u
    };
    if !used.is_empty() {
        let _ = writeln!(x, "  <UnitDefinitions>");
        for name in &used {
            let exps = UNITS
                .iter()
                .find(|(n, _)| n == name)
                .map(|(_, e)| *e)
                .unwrap_or([0; 4]);
            let mut base = String::new();
            for (sym, e) in ["kg", "m", "s", "rad"].iter().zip(exps) {
                if e != 0 {
                    let _ = write!(base, r#" {sym}="{e}""#);
                }
            }
            let _ = writeln!(
                x,
                r#"    <Unit name="{}"><BaseUnit{base}/></Unit>"#,
                xml_escape(name)
            );
        }
        let _ = writeln!(x, "  </UnitDefinitions>");
    }
    let enums: Vec<&EnumType> = {
        let mut e: Vec<&EnumType> = vars
            .iter()
            .filter_map(|v| match v.ty {
                Type::Enumeration(t) => Some(t),
                _ => None,
            })
            .collect();
        e.dedup_by(|a, b| a.name == b.name);
        e
    };
    if !enums.is_empty() {
        let _ = writeln!(x, "  <TypeDefinitions>");
        for e in enums {
            let _ = writeln!(x, r#"    <SimpleType name="{}">"#, e.name);
            let _ = writeln!(x, "      <Enumeration>");
            for (i, (name, description)) in e.items.iter().enumerate() {
                let _ = writeln!(
                    x,
                    r#"        <Item name="{name}" value="{}" description="{}"/>"#,
                    i + 1,
                    xml_escape(description)
                );
            }
            let _ = writeln!(x, "      </Enumeration>");
            let _ = writeln!(x, "    </SimpleType>");
        }
        let _ = writeln!(x, "  </TypeDefinitions>");
    }
    let _ = writeln!(x, "  <LogCategories>");
    for (name, description) in LOG_CATEGORIES {
        let _ = writeln!(
            x,
            r#"    <Category name="{name}" description="{description}"/>"#
        );
    }
    let _ = writeln!(x, "  </LogCategories>");
    let _ = writeln!(
        x,
        r#"  <DefaultExperiment startTime="0" stopTime="{}" stepSize="{}"/>"#,
        xml_number(experiment.stop_time),
        xml_number(experiment.step)
    );
    let _ = writeln!(x, "  <ModelVariables>");
    for (vr, v) in vars.iter().enumerate() {
        let _ = writeln!(x, r#"    <!-- index {} -->"#, vr + 1);
        let _ = writeln!(
            x,
            r#"    <ScalarVariable name="{}" valueReference="{vr}" causality="{}" variability="{}" description="{}">"#,
            xml_escape(&v.name),
            causality_name(v.causality),
            variability_name(v.variability),
            xml_escape(&v.description)
        );
        let start = match &v.start {
            None => String::new(),
            Some(Value::Real(s)) => format!(r#" start="{}""#, xml_number(*s)),
            Some(Value::Integer(n)) => format!(r#" start="{n}""#),
            Some(Value::Boolean(b)) => format!(r#" start="{b}""#),
            Some(Value::String(s)) => format!(r#" start="{}""#, xml_escape(s)),
        };
        let element = match v.ty {
            Type::Real => {
                let unit = v
                    .unit
                    .map(|u| format!(r#" unit="{}""#, xml_escape(u)))
                    .unwrap_or_default();
                format!("<Real{unit}{start}/>")
            }
            Type::Integer => format!("<Integer{start}/>"),
            Type::Boolean => format!("<Boolean{start}/>"),
            Type::String => format!("<String{start}/>"),
            Type::Enumeration(e) => format!(r#"<Enumeration declaredType="{}"{start}/>"#, e.name),
        };
        let _ = writeln!(x, "      {element}");
        let _ = writeln!(x, "    </ScalarVariable>");
    }
    let _ = writeln!(x, "  </ModelVariables>");
    // Outputs: the plant's depend on its state only (no direct feedthrough of
    // the torque), the controller's on every input (it is a static map of
    // the sample plus, for a PID, its integrator).
    let inputs: Vec<String> = vars
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Input)
        .map(|(i, _)| (i + 1).to_string())
        .collect();
    let dependencies = match part {
        Part::Plant => String::new(),
        Part::Controller => inputs.join(" "),
    };
    let _ = writeln!(x, "  <ModelStructure>");
    let _ = writeln!(x, "    <Outputs>");
    for (i, _) in vars
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
    {
        let _ = writeln!(
            x,
            r#"      <Unknown index="{}" dependencies="{dependencies}"/>"#,
            i + 1
        );
    }
    let _ = writeln!(x, "    </Outputs>");
    let _ = writeln!(x, "    <InitialUnknowns>");
    for (i, _) in vars
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output && v.start.is_none())
    {
        let _ = writeln!(x, r#"      <Unknown index="{}"/>"#, i + 1);
    }
    let _ = writeln!(x, "    </InitialUnknowns>");
    let _ = writeln!(x, "  </ModelStructure>");
    let _ = writeln!(x, "</fmiModelDescription>");
    x
}

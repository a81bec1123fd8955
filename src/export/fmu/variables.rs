//! The variables of the two units, built from a scenario: their names, value
//! references, causality, units and start values, and for each parameter the
//! scenario key it sets. The model description and the running unit read the
//! same list, so they cannot disagree.

use serde::{Deserialize, Serialize};
use toml::{Table, Value as Toml};

use crate::error::{Error, Result};
use crate::mechanism::MechanismConfig;
use crate::scenario::Scenario;
use crate::sim::IntegratorConfig;

/// Which unit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Part {
    /// The wrist: the full rigid-body model, its actuators' torque limits, its
    /// friction and disturbance, integrated by the scenario's integrator.
    Plant,
    /// The scenario's controller on its estimate.
    Controller,
}

impl Part {
    /// The FMI `modelIdentifier`: the name of the shared library in the FMU.
    pub fn model_identifier(self) -> &'static str {
        match self {
            Part::Plant => "spw_plant",
            Part::Controller => "spw_controller",
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Part::Plant => "plant",
            Part::Controller => "controller",
        }
    }

    /// `plant` or `controller`.
    pub fn parse(s: &str) -> Result<Part> {
        match s {
            "plant" => Ok(Part::Plant),
            "controller" => Ok(Part::Controller),
            other => Err(Error::invalid(
                "part",
                other,
                "must be \"plant\" or \"controller\"",
            )),
        }
    }
}

/// FMI 2.0 causality of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    Input,
    Output,
}

/// FMI 2.0 variability of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variability {
    /// Set before the end of initialisation, then constant.
    Fixed,
    /// Changes at communication points only (the sampled controller).
    Discrete,
    Continuous,
}

/// An FMI enumeration type: items numbered from 1, with descriptions.
#[derive(Debug, PartialEq, Eq)]
pub struct EnumType {
    pub name: &'static str,
    pub items: &'static [(&'static str, &'static str)],
}

impl EnumType {
    /// The 1-based value of an item.
    pub fn value_of(&self, item: &str) -> Option<i32> {
        self.items
            .iter()
            .position(|(n, _)| *n == item)
            .map(|i| i as i32 + 1)
    }

    /// The item of a 1-based value.
    pub fn item(&self, value: i32) -> Option<&'static str> {
        usize::try_from(value - 1)
            .ok()
            .and_then(|i| self.items.get(i))
            .map(|(n, _)| *n)
    }
}

pub const INTEGRATOR: EnumType = EnumType {
    name: "Integrator",
    items: &[
        (
            "rk4",
            "classical fourth-order Runge-Kutta with the fixed step sim.integrator.step",
        ),
        (
            "dormand_prince",
            "Dormand-Prince 5(4) with error control (rtol, atol, max_step, min_step)",
        ),
    ],
};

pub const ESTIMATE_MODEL: EnumType = EnumType {
    name: "EstimateModel",
    items: &[
        ("lumped", "the paper's lumped model (eq. 1-14, corrected)"),
        ("full", "the full rigid-body model (the ideal estimate)"),
    ],
};

pub const LUMPED_VARIANT: EnumType = EnumType {
    name: "LumpedVariant",
    items: &[
        ("paper", "velocity products as eq. 14 has them"),
        (
            "consistent",
            "with the platform's rotational velocity terms (energy-consistent)",
        ),
    ],
};

/// The base type of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Type {
    Real,
    Integer,
    Boolean,
    String,
    /// Read and written with `fmi2GetInteger` / `fmi2SetInteger`.
    Enumeration(&'static EnumType),
}

/// A value of a variable.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
}

/// What a parameter sets.
#[derive(Clone, Debug, PartialEq)]
pub enum Slot {
    /// An input or output: the unit reads and writes it by value reference.
    Signal,
    /// A scenario key: its dotted path and, in an array, the 0-based indices.
    Key { path: String, index: Vec<usize> },
    /// The plant's initial joint angle of joint `i`, rad.
    InitialAngle(usize),
    /// The plant's initial joint rate of joint `i`, rad/s.
    InitialRate(usize),
}

/// One FMI scalar variable. Its value reference is its index in the list.
#[derive(Clone, Debug, PartialEq)]
pub struct Variable {
    pub name: String,
    pub causality: Causality,
    pub variability: Variability,
    pub ty: Type,
    /// `None` for an output computed at initialisation (`initial="calculated"`).
    pub start: Option<Value>,
    pub unit: Option<&'static str>,
    pub description: String,
    pub slot: Slot,
}

/// The plant's value references: `tau1..3` (inputs), then the outputs.
pub mod plant_vr {
    pub const TAU: usize = 0;
    pub const Q: usize = 3;
    pub const QD: usize = 6;
    pub const P: usize = 9;
    pub const COND_J: usize = 12;
}

/// The controller's value references: the inputs, then the outputs.
pub mod controller_vr {
    pub const Q: usize = 0;
    pub const QD: usize = 3;
    pub const Q_REF: usize = 6;
    pub const QD_REF: usize = 9;
    pub const QDD_REF: usize = 12;
    pub const TAU: usize = 15;
    pub const KP: usize = 18;
    pub const KD: usize = 21;
    /// The number of inputs (they come first).
    pub const INPUTS: usize = 15;
}

/// The values a unit starts from that come from the reference at `t = 0`,
/// computed when the unit is exported (the reference itself is not part of
/// either unit).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Initial {
    /// `q_d(0)`, `qd_d(0)`, `qdd_d(0)`.
    pub q_ref: [f64; 3],
    pub qd_ref: [f64; 3],
    pub qdd_ref: [f64; 3],
    /// The plant's start, `q_d(0) + sim.initial_offset` and `qd_d(0)`.
    pub q: [f64; 3],
    pub qd: [f64; 3],
    /// The run's length, s (the default experiment's stop time).
    pub duration: f64,
}

impl Initial {
    /// From the scenario's reference (the trajectory is built, as for a run).
    pub fn from_scenario(scenario: &Scenario) -> Result<Initial> {
        let setup = scenario.setup()?;
        let r = setup.trajectory.joint_point(0.0)?;
        let offset = nalgebra::Vector3::from(scenario.sim.initial_offset);
        let duration = scenario.sim.duration.unwrap_or(setup.trajectory.duration());
        Ok(Initial {
            q_ref: r.q.into(),
            qd_ref: r.qd.into(),
            qdd_ref: r.qdd.into(),
            q: (r.q + offset).into(),
            qd: r.qd.into(),
            duration,
        })
    }
}

/// Unit and description of a scenario key, by its last name.
fn key_info(part: Part, kind: &str, key: &str) -> (Option<&'static str>, &'static str) {
    let pid = kind == "pid";
    match key {
        "base_radius" => (Some("m"), "R, radius of the base joint circle"),
        "platform_radius" => (Some("m"), "r, radius of the platform joint circle (= R)"),
        "master_length" => (Some("m"), "L_A, master link length"),
        "driven_length" => (Some("m"), "L_B, driven link length (= L_A)"),
        "master_mass" => (Some("kg"), "m_a, master link mass"),
        "driven_mass" => (Some("kg"), "m_s, driven link mass"),
        "platform_mass" => (Some("kg"), "m_m, platform mass"),
        "motor_inertia" => (Some("kg.m2"), "I_m, rotor inertia at each base joint"),
        "gravity" => (Some("m/s2"), "g, along -z"),
        "master_link_inertia" => (
            Some("kg.m2"),
            "master link transverse inertia about its centre",
        ),
        "driven_link_inertia" => (
            Some("kg.m2"),
            "driven link transverse inertia about its centre",
        ),
        "payload_mass" => (Some("kg"), "payload mass (0: none)"),
        "payload_offset" => (Some("m"), "payload centre of mass, platform frame"),
        "payload_inertia" => (
            Some("kg.m2"),
            "payload inertia about its centre, platform axes",
        ),
        "viscous" => (Some("N.m.s/rad"), "viscous friction coefficient"),
        "coulomb" => (Some("N.m"), "Coulomb friction torque"),
        "smoothing_velocity" => (
            Some("rad/s"),
            "velocity over which the Coulomb step is smoothed (tanh)",
        ),
        "constant" => (Some("N.m"), "constant disturbance torque"),
        "amplitude" => (Some("N.m"), "amplitude of the sinusoidal disturbance"),
        "frequency" => (Some("Hz"), "frequency of the sinusoidal disturbance"),
        "phase" => (Some("rad"), "phase of the sinusoidal disturbance"),
        "step" => (Some("s"), "RK4 step (a longer doStep is subdivided)"),
        "rtol" => (None, "Dormand-Prince relative tolerance"),
        "atol" => (None, "Dormand-Prince absolute tolerance"),
        "max_step" => (Some("s"), "Dormand-Prince largest step"),
        "min_step" => (Some("s"), "Dormand-Prince smallest step"),
        "torque_limit" if part == Part::Plant => (
            Some("N.m"),
            "actuator torque limit: the input is clipped to +-limit",
        ),
        "torque_limit" => (
            Some("N.m"),
            "the integrator of a joint whose command exceeds this holds",
        ),
        "control_rate" => (
            Some("Hz"),
            "sampling rate: each doStep is one period 1/control_rate",
        ),
        "kp" if pid => (Some("N.m/rad"), "proportional gain"),
        "kp" => (Some("1/s2"), "proportional gain K_P (eq. 34)"),
        "kd" if pid => (Some("N.m.s/rad"), "derivative gain"),
        "kd" => (Some("1/s"), "derivative gain K_D (eq. 34)"),
        "ki" => (Some("N.m/(rad.s)"), "integral gain"),
        "integral_limit" => (Some("rad.s"), "bound on the error integral"),
        "gravity_feedforward" => (None, "adds the estimate's gravity torque"),
        "kp0" => (Some("1/s2"), "base proportional gain K_P0"),
        "kd0" => (Some("1/s"), "base derivative gain K_D0"),
        "k_e" => (Some("1/rad"), "error scaling into the fuzzy universe"),
        "k_ec" => (Some("s/rad"), "error-rate scaling into the fuzzy universe"),
        "g_p" => (Some("1/s2"), "scaling of dKp"),
        "g_d" => (Some("1/s"), "scaling of dKd"),
        "gain_floor" => (None, "least gain as a fraction of the base gain"),
        "samples" => (
            None,
            "defuzzification samples (101 as MATLAB's evalfis, 0 exact)",
        ),
        "fis" => (
            None,
            "the tuning system: a .fis file in the FMU's resources/ (or an absolute path)",
        ),
        _ => (None, ""),
    }
}

/// Builds variable lists.
struct Builder {
    part: Part,
    kind: String,
    vars: Vec<Variable>,
}

impl Builder {
    fn signal(
        &mut self,
        name: &str,
        causality: Causality,
        variability: Variability,
        start: Option<f64>,
        unit: &'static str,
        description: &str,
    ) {
        self.vars.push(Variable {
            name: name.to_string(),
            causality,
            variability,
            ty: Type::Real,
            start: start.map(Value::Real),
            unit: Some(unit),
            description: description.to_string(),
            slot: Slot::Signal,
        });
    }

    /// Three signals `name1..3` (or `name_1..3`), joint by joint.
    #[allow(clippy::too_many_arguments)]
    fn signals3(
        &mut self,
        name: &str,
        causality: Causality,
        variability: Variability,
        start: Option<[f64; 3]>,
        unit: &'static str,
        description: &str,
    ) {
        for i in 0..3 {
            self.signal(
                &format!("{name}{}", i + 1),
                causality,
                variability,
                start.map(|s| s[i]),
                unit,
                &format!("{description}, joint {}", i + 1),
            );
        }
    }

    fn parameter(&mut self, name: String, ty: Type, start: Value, slot: Slot, key: &str) {
        let (unit, description) = key_info(self.part, &self.kind, key);
        self.vars.push(Variable {
            name,
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            ty,
            start: Some(start),
            unit: if matches!(ty, Type::Real) { unit } else { None },
            description: description.to_string(),
            slot,
        });
    }

    /// One parameter per scalar of a TOML table, named by its dotted path
    /// (`plant.friction.viscous[1]`, `plant.payload_inertia[1,2]`).
    fn flatten(&mut self, prefix: &str, table: &Table) -> Result<()> {
        for (key, value) in table {
            let path = format!("{prefix}.{key}");
            match value {
                Toml::Table(t) => self.flatten(&path, t)?,
                Toml::Array(items) => {
                    for (i, item) in items.iter().enumerate() {
                        match item {
                            Toml::Array(row) => {
                                for (j, v) in row.iter().enumerate() {
                                    let name = format!("{path}[{},{}]", i + 1, j + 1);
                                    self.scalar(name, &path, vec![i, j], key, v)?;
                                }
                            }
                            v => {
                                let name = format!("{path}[{}]", i + 1);
                                self.scalar(name, &path, vec![i], key, v)?;
                            }
                        }
                    }
                }
                v => self.scalar(path.clone(), &path, Vec::new(), key, v)?,
            }
        }
        Ok(())
    }

    fn scalar(
        &mut self,
        name: String,
        path: &str,
        index: Vec<usize>,
        key: &str,
        value: &Toml,
    ) -> Result<()> {
        let slot = Slot::Key {
            path: path.to_string(),
            index,
        };
        let (ty, start) = match value {
            Toml::Float(x) => (Type::Real, Value::Real(*x)),
            Toml::Integer(n) if key == "samples" || key == "encoder_counts" => {
                let n = i32::try_from(*n)
                    .map_err(|_| Error::invalid(path, n, "does not fit an FMI Integer"))?;
                (Type::Integer, Value::Integer(n))
            }
            Toml::Integer(n) => (Type::Real, Value::Real(*n as f64)),
            Toml::Boolean(b) => (Type::Boolean, Value::Boolean(*b)),
            Toml::String(s) => (Type::String, Value::String(s.clone())),
            other => {
                return Err(Error::invalid(
                    path,
                    other,
                    "has no FMI form (expected a number, boolean or string)",
                ));
            }
        };
        self.parameter(name, ty, start, slot, key);
        Ok(())
    }

    fn enumeration(&mut self, path: &str, ty: &'static EnumType, item: &str, key: &str) {
        let value = ty.value_of(item).unwrap_or(1);
        self.parameter(
            path.to_string(),
            Type::Enumeration(ty),
            Value::Integer(value),
            Slot::Key {
                path: path.to_string(),
                index: Vec::new(),
            },
            key,
        );
        let last = self.vars.last_mut().expect("just pushed");
        last.description = format!("{} ({})", ty.name, ty.items[(value - 1) as usize].1);
    }
}

fn table_of<T: Serialize>(what: &str, v: &T) -> Result<Table> {
    match Toml::try_from(v) {
        Ok(Toml::Table(t)) => Ok(t),
        Ok(_) => Err(Error::Input(format!("[{what}] is not a table"))),
        Err(e) => Err(Error::Input(format!("cannot write [{what}]: {e}"))),
    }
}

/// The RK4 step offered by a plant exported with Dormand-Prince, s.
const DEFAULT_RK4_STEP: f64 = 1e-4;

/// Default Dormand-Prince settings for a plant exported with RK4 (so that
/// a master can switch the integrator without guessing them).
const DOPRI_DEFAULTS: [(&str, f64); 4] = [
    ("rtol", 1e-9),
    ("atol", 1e-12),
    ("max_step", 1e-3),
    ("min_step", 1e-12),
];

/// The integrator's keys, every one of them (the unused kind's at defaults).
fn integrator_table(config: &IntegratorConfig) -> Table {
    let mut t = Table::new();
    let step = match *config {
        IntegratorConfig::Rk4 { step } => step,
        IntegratorConfig::DormandPrince { .. } => DEFAULT_RK4_STEP,
    };
    t.insert("step".into(), Toml::Float(step));
    for (k, v) in DOPRI_DEFAULTS {
        t.insert(k.into(), Toml::Float(v));
    }
    if let IntegratorConfig::DormandPrince {
        rtol,
        atol,
        max_step,
        min_step,
    } = *config
    {
        t.insert("rtol".into(), Toml::Float(rtol));
        t.insert("atol".into(), Toml::Float(atol));
        t.insert("max_step".into(), Toml::Float(max_step));
        t.insert("min_step".into(), Toml::Float(min_step));
    }
    t
}

/// The keys of the integrator table a kind uses.
pub(crate) fn integrator_keys(kind: &str) -> &'static [&'static str] {
    match kind {
        "rk4" => &["kind", "step"],
        _ => &["kind", "rtol", "atol", "max_step", "min_step"],
    }
}

/// The variables of a unit, in value-reference order, for a scenario and
/// the reference's start `initial`.
pub fn variables(scenario: &Scenario, part: Part, initial: &Initial) -> Result<Vec<Variable>> {
    use Causality::{Input, Output};
    use Variability::{Continuous, Discrete};
    let mut b = Builder {
        part,
        kind: scenario.controller.kind().to_string(),
        vars: Vec::new(),
    };
    match part {
        Part::Plant => {
            b.signals3(
                "tau",
                Input,
                Continuous,
                Some([0.0; 3]),
                "N.m",
                "actuator torque, held over each step",
            );
            b.signals3("q", Output, Continuous, None, "rad", "joint angle alpha");
            b.signals3("qd", Output, Continuous, None, "rad/s", "joint rate");
            for (axis, name) in ["x", "y", "z"].iter().zip(["px", "py", "pz"]) {
                b.signal(
                    name,
                    Output,
                    Continuous,
                    None,
                    "m",
                    &format!("platform centre, {axis}, base frame"),
                );
            }
            b.vars.push(Variable {
                name: "cond_J".into(),
                causality: Output,
                variability: Continuous,
                ty: Type::Real,
                start: None,
                unit: None,
                description: "condition number of the Jacobian J = A^-1 B (eq. 22)".into(),
                slot: Slot::Signal,
            });
            let mut mech = MechanismConfig::from_params(scenario.plant_mechanism()?.params());
            mech.payload_mass.get_or_insert(0.0);
            mech.payload_offset.get_or_insert([0.0; 3]);
            mech.payload_inertia.get_or_insert([[0.0; 3]; 3]);
            b.flatten("plant", &table_of("plant", &mech)?)?;
            b.flatten(
                "plant.friction",
                &table_of("plant.friction", &scenario.plant.friction)?,
            )?;
            b.flatten(
                "plant.disturbance",
                &table_of("plant.disturbance", &scenario.plant.disturbance)?,
            )?;
            let kind = match scenario.sim.integrator {
                IntegratorConfig::Rk4 { .. } => "rk4",
                IntegratorConfig::DormandPrince { .. } => "dormand_prince",
            };
            b.enumeration("sim.integrator.kind", &INTEGRATOR, kind, "kind");
            b.flatten(
                "sim.integrator",
                &integrator_table(&scenario.sim.integrator),
            )?;
            let mut limit = Table::new();
            limit.insert(
                "torque_limit".into(),
                Toml::try_from(scenario.sim.torque_limit)
                    .map_err(|e| Error::Input(format!("cannot write sim.torque_limit: {e}")))?,
            );
            b.flatten("sim", &limit)?;
            for i in 0..3 {
                b.vars.push(Variable {
                    name: format!("q0_{}", i + 1),
                    causality: Causality::Parameter,
                    variability: Variability::Fixed,
                    ty: Type::Real,
                    start: Some(Value::Real(initial.q[i])),
                    unit: Some("rad"),
                    description: format!(
                        "initial joint angle, joint {} (default: the reference's start plus sim.initial_offset)",
                        i + 1
                    ),
                    slot: Slot::InitialAngle(i),
                });
            }
            for i in 0..3 {
                b.vars.push(Variable {
                    name: format!("qd0_{}", i + 1),
                    causality: Causality::Parameter,
                    variability: Variability::Fixed,
                    ty: Type::Real,
                    start: Some(Value::Real(initial.qd[i])),
                    unit: Some("rad/s"),
                    description: format!(
                        "initial joint rate, joint {} (default: the reference's start)",
                        i + 1
                    ),
                    slot: Slot::InitialRate(i),
                });
            }
        }
        Part::Controller => {
            b.signals3(
                "q",
                Input,
                Discrete,
                Some(initial.q),
                "rad",
                "measured joint angle",
            );
            b.signals3(
                "qd",
                Input,
                Discrete,
                Some(initial.qd),
                "rad/s",
                "measured joint rate",
            );
            b.signals3(
                "q_ref",
                Input,
                Discrete,
                Some(initial.q_ref),
                "rad",
                "desired joint angle",
            );
            b.signals3(
                "qd_ref",
                Input,
                Discrete,
                Some(initial.qd_ref),
                "rad/s",
                "desired joint rate",
            );
            b.signals3(
                "qdd_ref",
                Input,
                Discrete,
                Some(initial.qdd_ref),
                "rad/s2",
                "desired joint acceleration",
            );
            b.signals3(
                "tau",
                Output,
                Discrete,
                None,
                "N.m",
                "commanded torque for the coming period (before any actuator limit)",
            );
            let (kp_unit, kd_unit) = if scenario.controller.kind() == "pid" {
                ("N.m/rad", "N.m.s/rad")
            } else {
                ("1/s2", "1/s")
            };
            b.signals3(
                "kp",
                Output,
                Discrete,
                None,
                kp_unit,
                "proportional gain used",
            );
            b.signals3(
                "kd",
                Output,
                Discrete,
                None,
                kd_unit,
                "derivative gain used",
            );
            let model = match scenario.estimate.model {
                crate::dynamics::ModelKind::Full => "full",
                crate::dynamics::ModelKind::Lumped => "lumped",
            };
            b.enumeration("estimate.model", &ESTIMATE_MODEL, model, "model");
            let variant = match scenario.estimate.variant {
                crate::scenario::LumpedVariantName::Paper => "paper",
                crate::scenario::LumpedVariantName::Consistent => "consistent",
            };
            b.enumeration("estimate.variant", &LUMPED_VARIANT, variant, "variant");
            let mech = MechanismConfig::from_params(scenario.estimate_mechanism()?.params());
            b.flatten("estimate", &table_of("estimate", &mech)?)?;
            let mut controller = table_of("controller", &scenario.controller)?;
            controller.remove("kind");
            b.flatten("controller", &controller)?;
            let mut rate = Table::new();
            rate.insert(
                "control_rate".into(),
                Toml::Float(scenario.sim.control_rate),
            );
            b.flatten("sim", &rate)?;
        }
    }
    check_names(&b.vars)?;
    Ok(b.vars)
}

/// Names must be unique (the FMI standard's rule, checked here so that a
/// new key can never produce an invalid model description).
fn check_names(vars: &[Variable]) -> Result<()> {
    let mut names: Vec<&str> = vars.iter().map(|v| v.name.as_str()).collect();
    names.sort_unstable();
    if let Some(w) = names.windows(2).find(|w| w[0] == w[1]) {
        return Err(Error::Input(format!(
            "internal: two FMU variables are named `{}`",
            w[0]
        )));
    }
    Ok(())
}

/// The scenario table a unit's parameter values describe: each key set to
/// its parameter's value, on top of the sections the unit was built from.
/// Reading it back with [`Scenario::from_table`] validates every value.
pub fn parameter_table(vars: &[Variable], values: &[Value]) -> Result<Table> {
    let mut t = Table::new();
    for (var, value) in vars.iter().zip(values) {
        let Slot::Key { path, index } = &var.slot else {
            continue;
        };
        let toml = match (var.ty, value) {
            (Type::Real, Value::Real(x)) => Toml::Float(*x),
            (Type::Integer, Value::Integer(n)) => Toml::Integer(*n as i64),
            (Type::Boolean, Value::Boolean(b)) => Toml::Boolean(*b),
            (Type::String, Value::String(s)) => Toml::String(s.clone()),
            (Type::Enumeration(e), Value::Integer(n)) => match e.item(*n) {
                Some(item) => Toml::String(item.to_string()),
                None => {
                    return Err(Error::invalid(
                        &var.name,
                        n,
                        format!("is not an item of {} (1 to {})", e.name, e.items.len()),
                    ));
                }
            },
            _ => {
                return Err(Error::Input(format!(
                    "internal: `{}` holds a value of the wrong type",
                    var.name
                )));
            }
        };
        insert_at(&mut t, path, index, toml)?;
    }
    // The integrator table holds only the keys of its kind.
    if let Some(Toml::Table(integ)) = t
        .get_mut("sim")
        .and_then(|s| s.as_table_mut())
        .and_then(|s| s.get_mut("integrator"))
    {
        let kind = integ
            .get("kind")
            .and_then(Toml::as_str)
            .unwrap_or("rk4")
            .to_string();
        let keep = integrator_keys(&kind);
        integ.retain(|k, _| keep.contains(&k));
    }
    Ok(t)
}

fn insert_at(t: &mut Table, path: &str, index: &[usize], value: Toml) -> Result<()> {
    let (parents, last) = match path.rsplit_once('.') {
        Some((p, l)) => (p, l),
        None => ("", path),
    };
    let mut table = t;
    for part in parents.split('.').filter(|p| !p.is_empty()) {
        table = table
            .entry(part.to_string())
            .or_insert_with(|| Toml::Table(Table::new()))
            .as_table_mut()
            .ok_or_else(|| {
                Error::Input(format!("internal: `{part}` of `{path}` is not a table"))
            })?;
    }
    let mut slot = table
        .entry(last.to_string())
        .or_insert_with(|| Toml::Array(Vec::new()));
    if index.is_empty() {
        *slot = value;
        return Ok(());
    }
    for (depth, &i) in index.iter().enumerate() {
        let Toml::Array(items) = slot else {
            return Err(Error::Input(format!("internal: `{path}` is not an array")));
        };
        while items.len() <= i {
            items.push(if depth + 1 < index.len() {
                Toml::Array(Vec::new())
            } else {
                Toml::Float(0.0)
            });
        }
        slot = &mut items[i];
    }
    *slot = value;
    Ok(())
}

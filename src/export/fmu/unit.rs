//! A running unit: the state machine of an FMI 2.0 co-simulation slave
//! over spw's own models. The C functions of the `spw-fmu` crate are thin
//! shells over [`Unit`]; everything that can fail returns an [`Error`]
//! whose message they log before answering `fmi2Error`.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use nalgebra::Vector3;

use super::description::ModelDescription;
use super::variables::{
    Causality, Part, Slot, Type, Value, Variable, controller_vr as cvr, parameter_table,
    plant_vr as pvr,
};
use super::{Package, read_package};
use crate::control::config::ControllerConfig;
use crate::control::{ControlInput, ControlOutput, Controller, Pid};
use crate::dynamics::{Dynamics, FullModel};
use crate::error::{Error, Result};
use crate::kinematics::{KinematicsData, forward_kinematics, singularity_measures};
use crate::scenario::{Scenario, merge_tables};
use crate::sim::{Integrator, Plant, State};
use crate::trajectory::JointPoint;

/// Where a unit is in the FMI 2.0 co-simulation state machine.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// After `fmi2Instantiate` or `fmi2Reset`: parameters may be set.
    Instantiated,
    /// Between `fmi2EnterInitializationMode` and `fmi2ExitInitializationMode`.
    Initialization,
    /// Stepping.
    Stepping,
    /// After `fmi2Terminate`: only reading, reset and freeing.
    Terminated,
}

/// The plant as it runs: the model built from the parameters, the
/// integrator with what it carries between steps, the state and time.
#[derive(Clone)]
struct PlantRun {
    plant: Plant,
    integ: Integrator,
    limit: Vector3<f64>,
    x: State,
    t: f64,
}

/// The controller law. Only the PID keeps state (its integrator), which a
/// snapshot must capture; the others are static maps of the sample.
enum Law {
    Pid(Pid),
    Static(Box<dyn Controller>),
}

struct ControllerRun {
    law: Law,
    /// The sampling period, `1 / sim.control_rate`, s.
    dt: f64,
    t: f64,
    /// Whether the outputs in `values` belong to the current inputs.
    fresh: bool,
}

enum Run {
    Plant(Box<PlantRun>),
    Controller(ControllerRun),
}

/// A copy of everything that changes while a unit runs (`fmi2GetFMUstate`).
#[derive(Clone, Debug, PartialEq)]
pub struct Snapshot {
    part: Part,
    phase: Phase,
    values: Vec<Value>,
    dynamic: Dynamic,
}

#[derive(Clone, Debug, PartialEq)]
enum Dynamic {
    /// Not yet initialised.
    None,
    Plant {
        x: State,
        t: f64,
        next_step: f64,
        counters: [usize; 3],
    },
    Controller {
        integral: Vector3<f64>,
        t: f64,
    },
}

/// One instance of a unit.
pub struct Unit {
    description: Arc<ModelDescription>,
    /// The scenario sections the unit was exported with: what no parameter
    /// sets (the controller's kind, ...) comes from here.
    base: toml::Table,
    resources: PathBuf,
    values: Vec<Value>,
    phase: Phase,
    run: Option<Run>,
}

/// The value of a variable at its start.
fn start_values(vars: &[Variable]) -> Vec<Value> {
    vars.iter()
        .map(|v| match (&v.start, v.ty) {
            (Some(s), _) => s.clone(),
            (None, Type::Real) => Value::Real(0.0),
            (None, Type::Boolean) => Value::Boolean(false),
            (None, Type::String) => Value::String(String::new()),
            (None, _) => Value::Integer(0),
        })
        .collect()
}

fn type_name(t: Type) -> &'static str {
    match t {
        Type::Real => "Real",
        Type::Integer => "Integer",
        Type::Boolean => "Boolean",
        Type::String => "String",
        Type::Enumeration(_) => "Enumeration (set with fmi2SetInteger)",
    }
}

impl Unit {
    /// A unit from its resources folder (the `resources/` of an unpacked
    /// FMU), refusing a GUID that is not the one of its own description.
    pub fn instantiate(resources: &Path, guid: &str) -> Result<Unit> {
        let package = read_package(resources)?;
        let description = package.description(resources)?;
        if description.guid != guid {
            return Err(Error::Input(format!(
                "the GUID {guid} is not this unit's ({}): the modelDescription.xml and {} do not belong together",
                description.guid,
                resources.join(super::PACKAGE_FILE).display()
            )));
        }
        Ok(Unit::new(Arc::new(description), &package, resources))
    }

    /// A unit of a package whose description is already built.
    pub fn new(description: Arc<ModelDescription>, package: &Package, resources: &Path) -> Unit {
        Unit {
            base: package.scenario.clone(),
            values: start_values(&description.variables),
            description,
            resources: resources.to_path_buf(),
            phase: Phase::Instantiated,
            run: None,
        }
    }

    pub fn description(&self) -> &ModelDescription {
        &self.description
    }

    pub fn part(&self) -> Part {
        self.description.part
    }

    pub fn phase(&self) -> Phase {
        self.phase
    }

    fn variable(&self, vr: u32) -> Result<&Variable> {
        self.description.variable(vr).ok_or_else(|| {
            Error::Input(format!(
                "no variable has the value reference {vr} (this unit has {})",
                self.description.variables.len()
            ))
        })
    }

    /// Checks that a variable may be set now, with a value of type `ty`.
    fn check_set(&self, vr: u32, ty: Type) -> Result<()> {
        let var = self.variable(vr)?;
        let compatible = match (var.ty, ty) {
            (Type::Enumeration(_), Type::Integer) => true,
            (a, b) => a == b,
        };
        if !compatible {
            return Err(Error::Input(format!(
                "`{}` is a {}, not a {}",
                var.name,
                type_name(var.ty),
                type_name(ty)
            )));
        }
        match var.causality {
            Causality::Output => Err(Error::Input(format!(
                "`{}` is an output: it cannot be set",
                var.name
            ))),
            Causality::Parameter
                if !matches!(self.phase, Phase::Instantiated | Phase::Initialization) =>
            {
                Err(Error::Input(format!(
                    "`{}` is a fixed parameter: set it before fmi2ExitInitializationMode (or after fmi2Reset)",
                    var.name
                )))
            }
            _ if self.phase == Phase::Terminated => Err(Error::Input(format!(
                "`{}` cannot be set after fmi2Terminate",
                var.name
            ))),
            _ => Ok(()),
        }
    }

    fn store(&mut self, vr: u32, value: Value) {
        let causality = self.description.variables[vr as usize].causality;
        self.values[vr as usize] = value;
        match causality {
            // A parameter changes the model: it is built again when needed.
            Causality::Parameter => self.run = None,
            Causality::Input => {
                if let Some(Run::Controller(c)) = &mut self.run {
                    c.fresh = false;
                }
            }
            Causality::Output => {}
        }
    }

    pub fn set_real(&mut self, vr: u32, x: f64) -> Result<()> {
        self.check_set(vr, Type::Real)?;
        if !x.is_finite() && !self.is_limit(vr) {
            return Err(Error::invalid(
                &self.variable(vr)?.name,
                x,
                "must be a finite number",
            ));
        }
        self.store(vr, Value::Real(x));
        Ok(())
    }

    /// A torque limit may be infinite (no limit).
    fn is_limit(&self, vr: u32) -> bool {
        self.description.variables[vr as usize]
            .name
            .starts_with("sim.torque_limit[")
    }

    pub fn set_integer(&mut self, vr: u32, n: i32) -> Result<()> {
        self.check_set(vr, Type::Integer)?;
        let var = self.variable(vr)?;
        if let Type::Enumeration(e) = var.ty
            && e.item(n).is_none()
        {
            return Err(Error::invalid(
                &var.name,
                n,
                format!("is not an item of {} (1 to {})", e.name, e.items.len()),
            ));
        }
        self.store(vr, Value::Integer(n));
        Ok(())
    }

    pub fn set_boolean(&mut self, vr: u32, b: bool) -> Result<()> {
        self.check_set(vr, Type::Boolean)?;
        self.store(vr, Value::Boolean(b));
        Ok(())
    }

    pub fn set_string(&mut self, vr: u32, s: &str) -> Result<()> {
        self.check_set(vr, Type::String)?;
        self.store(vr, Value::String(s.to_string()));
        Ok(())
    }

    fn check_get(&mut self, vr: u32, ty: Type) -> Result<()> {
        let var = self.variable(vr)?;
        let compatible = match (var.ty, ty) {
            (Type::Enumeration(_), Type::Integer) => true,
            (a, b) => a == b,
        };
        if !compatible {
            return Err(Error::Input(format!(
                "`{}` is a {}, not a {}",
                var.name,
                type_name(var.ty),
                type_name(ty)
            )));
        }
        if var.causality == Causality::Output {
            if self.phase == Phase::Instantiated {
                return Err(Error::Input(format!(
                    "`{}` is an output, computed from fmi2EnterInitializationMode on",
                    var.name
                )));
            }
            self.refresh_outputs()?;
        }
        Ok(())
    }

    pub fn get_real(&mut self, vr: u32) -> Result<f64> {
        self.check_get(vr, Type::Real)?;
        match self.values[vr as usize] {
            Value::Real(x) => Ok(x),
            _ => unreachable!("a Real variable holds a Real"),
        }
    }

    pub fn get_integer(&mut self, vr: u32) -> Result<i32> {
        self.check_get(vr, Type::Integer)?;
        match self.values[vr as usize] {
            Value::Integer(n) => Ok(n),
            _ => unreachable!("an Integer variable holds an Integer"),
        }
    }

    pub fn get_boolean(&mut self, vr: u32) -> Result<bool> {
        self.check_get(vr, Type::Boolean)?;
        match self.values[vr as usize] {
            Value::Boolean(b) => Ok(b),
            _ => unreachable!("a Boolean variable holds a Boolean"),
        }
    }

    pub fn get_string(&mut self, vr: u32) -> Result<&str> {
        self.check_get(vr, Type::String)?;
        match &self.values[vr as usize] {
            Value::String(s) => Ok(s),
            _ => unreachable!("a String variable holds a String"),
        }
    }

    fn real(&self, vr: usize) -> f64 {
        match self.values[vr] {
            Value::Real(x) => x,
            _ => f64::NAN,
        }
    }

    fn real3(&self, vr: usize) -> Vector3<f64> {
        Vector3::new(self.real(vr), self.real(vr + 1), self.real(vr + 2))
    }

    fn set3(&mut self, vr: usize, v: &Vector3<f64>) {
        for i in 0..3 {
            self.values[vr + i] = Value::Real(v[i]);
        }
    }

    pub fn enter_initialization(&mut self) -> Result<()> {
        if self.phase != Phase::Instantiated {
            return Err(Error::Input(format!(
                "fmi2EnterInitializationMode in phase {:?} (expected after fmi2Instantiate or fmi2Reset)",
                self.phase
            )));
        }
        self.phase = Phase::Initialization;
        Ok(())
    }

    /// Builds the model from the parameters (every value validated by spw's
    /// own checks) and computes the outputs; returns a line for the log.
    pub fn exit_initialization(&mut self) -> Result<String> {
        if self.phase != Phase::Initialization {
            return Err(Error::Input(format!(
                "fmi2ExitInitializationMode in phase {:?} (expected after fmi2EnterInitializationMode)",
                self.phase
            )));
        }
        self.refresh_outputs()?;
        self.phase = Phase::Stepping;
        Ok(match &self.run {
            Some(Run::Plant(p)) => format!(
                "plant ready: full model, {:?}, q0 = {:?} rad, qd0 = {:?} rad/s",
                p.integ.config(),
                p.x.fixed_rows::<3>(0).as_slice(),
                p.x.fixed_rows::<3>(3).as_slice()
            ),
            Some(Run::Controller(c)) => format!(
                "controller ready: {}, sampling period {} s",
                match &c.law {
                    Law::Pid(p) => p.name(),
                    Law::Static(s) => s.name(),
                },
                c.dt
            ),
            None => String::new(),
        })
    }

    /// The scenario the parameters describe.
    fn scenario(&self) -> Result<Scenario> {
        let params = parameter_table(&self.description.variables, &self.values)?;
        let mut table = self.base.clone();
        merge_tables(&mut table, &params);
        Scenario::from_table(&table, &self.resources)
    }

    fn build(&self) -> Result<Run> {
        let scenario = self.scenario()?;
        match self.part() {
            Part::Plant => {
                let mech = scenario.plant_mechanism()?;
                let plant = Plant::new(
                    FullModel::new(mech),
                    scenario.plant.friction,
                    scenario.plant.disturbance,
                )?;
                let integ = Integrator::new(scenario.sim.integrator)?;
                let mut x = State::zeros();
                for (vr, v) in self.description.variables.iter().enumerate() {
                    match v.slot {
                        Slot::InitialAngle(i) => x[i] = self.real(vr),
                        Slot::InitialRate(i) => x[3 + i] = self.real(vr),
                        _ => {}
                    }
                }
                Ok(Run::Plant(Box::new(PlantRun {
                    plant,
                    integ,
                    limit: Vector3::from(scenario.sim.torque_limit),
                    x,
                    t: 0.0,
                })))
            }
            Part::Controller => {
                let estimate = scenario.estimate_model()?;
                // Built the library's way first, as `Scenario::setup` builds it:
                // that validates every setting and reads the .fis file, naming
                // the key of a bad value. The scenario's reference (for the
                // adaptation's stability bound) where it can be built from the
                // FMU's resources; the master feeds the reference itself, so
                // one that cannot is left out.
                let reference = scenario
                    .trajectory
                    .build(&scenario.nominal_mechanism()?, &self.resources)
                    .ok();
                let built = scenario.build_controller(
                    estimate.clone(),
                    &self.resources,
                    reference.as_deref(),
                )?;
                let law = match &scenario.controller {
                    ControllerConfig::Pid(c) => {
                        let pid = Pid::new(c.gains())?;
                        Law::Pid(if c.gravity_feedforward {
                            pid.with_gravity_feedforward(estimate)
                        } else {
                            pid
                        })
                    }
                    _ => Law::Static(built),
                };
                Ok(Run::Controller(ControllerRun {
                    law,
                    dt: 1.0 / scenario.sim.control_rate,
                    t: 0.0,
                    fresh: false,
                }))
            }
        }
    }

    /// Builds the model if a parameter changed, and brings the outputs up
    /// to date with the state (plant) or the inputs (controller).
    fn refresh_outputs(&mut self) -> Result<()> {
        if self.run.is_none() {
            let run = self.build()?;
            self.run = Some(run);
            if let Some(Run::Plant(p)) = &self.run {
                let x = p.x;
                let mech = p.plant.model.mechanism().clone();
                let outputs = plant_outputs(&mech, &x)
                    .map_err(|e| Error::Input(format!("the initial state q0, qd0: {e}")))?;
                self.write_plant_outputs(&outputs);
            }
        }
        if let Some(Run::Controller(c)) = &self.run
            && !c.fresh
        {
            let out = self.evaluate_controller(false)?;
            self.write_controller_outputs(&out);
        }
        Ok(())
    }

    fn write_plant_outputs(&mut self, o: &PlantOutputs) {
        self.set3(pvr::Q, &o.q);
        self.set3(pvr::QD, &o.qd);
        self.set3(pvr::P, &o.p);
        self.values[pvr::COND_J] = Value::Real(o.cond_j);
    }

    fn write_controller_outputs(&mut self, o: &ControlOutput) {
        self.set3(cvr::TAU, &o.tau);
        // Every law spw has reports its PD gains; one that did not would
        // leave the gain outputs at their last values (0 at the start).
        if let Some(g) = &o.gains {
            self.set3(cvr::KP, &g.kp);
            self.set3(cvr::KD, &g.kd);
        }
        if let Some(Run::Controller(c)) = &mut self.run {
            c.fresh = true;
        }
    }

    /// The controller's command for the current inputs; `commit` keeps the
    /// law's state change (the PID's integral), else it is undone.
    fn evaluate_controller(&mut self, commit: bool) -> Result<ControlOutput> {
        let input = ControlInput {
            t: match &self.run {
                Some(Run::Controller(c)) => c.t,
                _ => 0.0,
            },
            reference: JointPoint {
                q: self.real3(cvr::Q_REF),
                qd: self.real3(cvr::QD_REF),
                qdd: self.real3(cvr::QDD_REF),
            },
            q: self.real3(cvr::Q),
            qd: self.real3(cvr::QD),
        };
        let Some(Run::Controller(c)) = &mut self.run else {
            return Err(Error::Input("internal: the controller is not built".into()));
        };
        let dt = c.dt;
        let out = match &mut c.law {
            Law::Pid(pid) => {
                let before = pid.integral();
                let out = pid.step(&input, dt);
                if !commit || out.is_err() {
                    pid.set_integral(before);
                }
                out?
            }
            Law::Static(law) => law.step(&input, dt)?,
        };
        if !out.tau.iter().all(|v| v.is_finite()) {
            return Err(Error::Numerical(format!(
                "the controller commanded a non-finite torque at t = {} s",
                input.t
            )));
        }
        Ok(out)
    }

    /// `fmi2DoStep`: the plant integrated over `[t, t + h]` with the input
    /// torque (clipped to the limit) held; the controller sampled once (the
    /// step must be its period). On an error the state stays as it was.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<()> {
        if self.phase != Phase::Stepping {
            return Err(Error::Input(format!(
                "fmi2DoStep in phase {:?} (expected after fmi2ExitInitializationMode)",
                self.phase
            )));
        }
        if !(t.is_finite() && h.is_finite() && h > 0.0) {
            return Err(Error::Input(format!(
                "fmi2DoStep from t = {t} s by h = {h} s: the step must be positive and both finite"
            )));
        }
        match self.part() {
            Part::Plant => {
                let tau = self.real3(pvr::TAU);
                let Some(Run::Plant(p)) = &mut self.run else {
                    return Err(Error::Input("internal: the plant is not built".into()));
                };
                let tau = tau.zip_map(&p.limit, |u, l| u.clamp(-l, l));
                let mut integ = p.integ.clone();
                // The library's plant-stepping call: the torque held, the
                // integrator subdividing the step as `spw simulate` does.
                let x = p.plant.advance(&mut integ, t, &p.x, &tau, h).map_err(|e| {
                    Error::Input(format!("the plant between t = {t} s and {} s: {e}", t + h))
                })?;
                let outputs = plant_outputs(p.plant.model.mechanism(), &x)
                    .map_err(|e| Error::Input(format!("the plant at t = {} s: {e}", t + h)))?;
                p.x = x;
                p.integ = integ;
                p.t = t + h;
                self.write_plant_outputs(&outputs);
                Ok(())
            }
            Part::Controller => {
                let Some(Run::Controller(c)) = &self.run else {
                    return Err(Error::Input("internal: the controller is not built".into()));
                };
                let dt = c.dt;
                if (h - dt).abs() > 1e-9 * dt {
                    return Err(Error::Input(format!(
                        "the controller samples every {dt} s (1 / sim.control_rate): fmi2DoStep by {h} s \
                         is not one period"
                    )));
                }
                if let Some(Run::Controller(c)) = &mut self.run {
                    c.t = t;
                }
                self.evaluate_controller(true)?;
                if let Some(Run::Controller(c)) = &mut self.run {
                    c.t = t + h;
                    // The next outputs are for the next sample's inputs.
                    c.fresh = false;
                }
                Ok(())
            }
        }
    }

    pub fn terminate(&mut self) -> Result<()> {
        self.phase = Phase::Terminated;
        Ok(())
    }

    /// `fmi2Reset`: back to the state after instantiation, start values included.
    pub fn reset(&mut self) {
        self.values = start_values(&self.description.variables);
        self.phase = Phase::Instantiated;
        self.run = None;
    }

    /// `fmi2GetFMUstate`.
    pub fn snapshot(&self) -> Snapshot {
        let dynamic = match &self.run {
            None => Dynamic::None,
            Some(Run::Plant(p)) => Dynamic::Plant {
                x: p.x,
                t: p.t,
                next_step: p.integ.next_step(),
                counters: [p.integ.steps, p.integ.rejected, p.integ.evaluations],
            },
            Some(Run::Controller(c)) => Dynamic::Controller {
                integral: match &c.law {
                    Law::Pid(p) => p.integral(),
                    Law::Static(_) => Vector3::zeros(),
                },
                t: c.t,
            },
        };
        Snapshot {
            part: self.part(),
            phase: self.phase,
            values: self.values.clone(),
            dynamic,
        }
    }

    /// `fmi2SetFMUstate`: everything as it was when the snapshot was taken.
    pub fn restore(&mut self, s: &Snapshot) -> Result<()> {
        if s.part != self.part() || s.values.len() != self.values.len() {
            return Err(Error::Input(format!(
                "the FMU state is of a {} unit with {} variables, not of this {} unit with {}",
                s.part.name(),
                s.values.len(),
                self.part().name(),
                self.values.len()
            )));
        }
        let params_same = self
            .description
            .variables
            .iter()
            .zip(self.values.iter().zip(&s.values))
            .all(|(v, (a, b))| v.causality != Causality::Parameter || a == b);
        self.values = s.values.clone();
        self.phase = s.phase;
        if !params_same || self.run.is_none() {
            self.run = None;
        }
        if matches!(s.dynamic, Dynamic::None) {
            self.run = None;
            return Ok(());
        }
        if self.run.is_none() {
            self.run = Some(self.build()?);
        }
        match (&mut self.run, &s.dynamic) {
            (
                Some(Run::Plant(p)),
                Dynamic::Plant {
                    x,
                    t,
                    next_step,
                    counters,
                },
            ) => {
                p.x = *x;
                p.t = *t;
                p.integ.set_next_step(*next_step);
                [p.integ.steps, p.integ.rejected, p.integ.evaluations] = *counters;
            }
            (Some(Run::Controller(c)), Dynamic::Controller { integral, t }) => {
                c.t = *t;
                if let Law::Pid(p) = &mut c.law {
                    p.set_integral(*integral);
                }
                c.fresh = false;
            }
            _ => {
                return Err(Error::Input(
                    "the FMU state does not match this unit's part".into(),
                ));
            }
        }
        Ok(())
    }
}

/// What the plant reports at a state.
struct PlantOutputs {
    q: Vector3<f64>,
    qd: Vector3<f64>,
    p: Vector3<f64>,
    cond_j: f64,
}

/// The outputs at `x`; an error for a state the model refuses (out of
/// reach, singular), never a NaN.
fn plant_outputs(mech: &crate::Mechanism, x: &State) -> Result<PlantOutputs> {
    let q = x.fixed_rows::<3>(0).into_owned();
    let qd = x.fixed_rows::<3>(3).into_owned();
    crate::error::ensure_finite("the state", x.as_slice())?;
    KinematicsData::compute(mech, &q, &qd)?;
    let pose = forward_kinematics(mech, &q)?;
    let s = singularity_measures(mech, &q)?;
    Ok(PlantOutputs {
        q,
        qd,
        p: pose.position,
        cond_j: s.cond_j,
    })
}

// --- FMU state serialisation (fmi2SerializeFMUstate) ---------------------------

const MAGIC: &[u8; 8] = b"SPWFMU01";

impl Snapshot {
    /// A byte form of the snapshot (little endian, self-describing enough
    /// to be refused by a unit of another part or layout).
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut b = Vec::with_capacity(64 + 16 * self.values.len());
        b.extend_from_slice(MAGIC);
        b.push(match self.part {
            Part::Plant => 0,
            Part::Controller => 1,
        });
        b.push(match self.phase {
            Phase::Instantiated => 0,
            Phase::Initialization => 1,
            Phase::Stepping => 2,
            Phase::Terminated => 3,
        });
        b.extend_from_slice(&(self.values.len() as u32).to_le_bytes());
        for v in &self.values {
            match v {
                Value::Real(x) => {
                    b.push(0);
                    b.extend_from_slice(&x.to_le_bytes());
                }
                Value::Integer(n) => {
                    b.push(1);
                    b.extend_from_slice(&n.to_le_bytes());
                }
                Value::Boolean(x) => {
                    b.push(2);
                    b.push(*x as u8);
                }
                Value::String(s) => {
                    b.push(3);
                    b.extend_from_slice(&(s.len() as u32).to_le_bytes());
                    b.extend_from_slice(s.as_bytes());
                }
            }
        }
        match &self.dynamic {
            Dynamic::None => b.push(0),
            Dynamic::Plant {
                x,
                t,
                next_step,
                counters,
            } => {
                b.push(1);
                for v in x.iter().chain([t, next_step]) {
                    b.extend_from_slice(&v.to_le_bytes());
                }
                for c in counters {
                    b.extend_from_slice(&(*c as u64).to_le_bytes());
                }
            }
            Dynamic::Controller { integral, t } => {
                b.push(2);
                for v in integral.iter().chain([t]) {
                    b.extend_from_slice(&v.to_le_bytes());
                }
            }
        }
        b
    }

    /// Reads what [`Snapshot::to_bytes`] wrote; an error for anything else.
    pub fn from_bytes(bytes: &[u8]) -> Result<Snapshot> {
        let mut r = Reader { b: bytes, at: 0 };
        if r.take(8)? != MAGIC {
            return Err(Error::Input(
                "not a serialised spw FMU state (bad magic)".into(),
            ));
        }
        let part = match r.u8()? {
            0 => Part::Plant,
            1 => Part::Controller,
            n => return Err(r.bad(format!("part {n}"))),
        };
        let phase = match r.u8()? {
            0 => Phase::Instantiated,
            1 => Phase::Initialization,
            2 => Phase::Stepping,
            3 => Phase::Terminated,
            n => return Err(r.bad(format!("phase {n}"))),
        };
        let n = r.u32()? as usize;
        if n > bytes.len() {
            return Err(r.bad(format!("{n} values")));
        }
        let mut values = Vec::with_capacity(n);
        for _ in 0..n {
            values.push(match r.u8()? {
                0 => Value::Real(r.f64()?),
                1 => Value::Integer(i32::from_le_bytes(r.array()?)),
                2 => Value::Boolean(r.u8()? != 0),
                3 => {
                    let len = r.u32()? as usize;
                    let at = r.at;
                    let s = std::str::from_utf8(r.take(len)?).map_err(|_| {
                        Error::Input(format!(
                            "a serialised FMU state that this unit did not write: a string that is not UTF-8 at byte {at}"
                        ))
                    })?;
                    Value::String(s.to_string())
                }
                t => return Err(r.bad(format!("value tag {t}"))),
            });
        }
        let dynamic = match r.u8()? {
            0 => Dynamic::None,
            1 => {
                let mut x = State::zeros();
                for i in 0..6 {
                    x[i] = r.f64()?;
                }
                let t = r.f64()?;
                let next_step = r.f64()?;
                let mut counters = [0usize; 3];
                for c in &mut counters {
                    *c = u64::from_le_bytes(r.array()?) as usize;
                }
                Dynamic::Plant {
                    x,
                    t,
                    next_step,
                    counters,
                }
            }
            2 => {
                let integral = Vector3::new(r.f64()?, r.f64()?, r.f64()?);
                let t = r.f64()?;
                Dynamic::Controller { integral, t }
            }
            t => return Err(r.bad(format!("state tag {t}"))),
        };
        if r.at != bytes.len() {
            return Err(r.bad(format!("{} trailing bytes", bytes.len() - r.at)));
        }
        Ok(Snapshot {
            part,
            phase,
            values,
            dynamic,
        })
    }
}

struct Reader<'a> {
    b: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn bad(&self, what: String) -> Error {
        Error::Input(format!(
            "a serialised FMU state that this unit did not write: {what} at byte {}",
            self.at
        ))
    }
    fn take(&mut self, n: usize) -> Result<&[u8]> {
        if self.b.len() - self.at < n {
            return Err(self.bad("it ends early".into()));
        }
        let s = &self.b[self.at..self.at + n];
        self.at += n;
        Ok(s)
    }
    fn array<const N: usize>(&mut self) -> Result<[u8; N]> {
        Ok(self.take(N)?.try_into().expect("N bytes"))
    }
    fn u8(&mut self) -> Result<u8> {
        Ok(self.take(1)?[0])
    }
    fn u32(&mut self) -> Result<u32> {
        Ok(u32::from_le_bytes(self.array()?))
    }
    fn f64(&mut self) -> Result<f64> {
        Ok(f64::from_le_bytes(self.array()?))
    }
}

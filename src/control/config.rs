//! The serde form of a controller: a `[controller]` table whose `kind` picks
//! the law, every gain a field with a documented default. A deserialised
//! config serialises back with every field explicit, so a run can record the
//! controller it actually used.
//!
//! ```toml
//! [controller]
//! kind = "computed_torque"
//! kp = 400            # one value for all joints ...
//! kd = [40, 40, 45]   # ... or one per joint
//! ```
//!
//! Which model the law uses (lumped or full, on which mechanism) is not a
//! controller key: the caller builds it (a scenario's `[estimate]` section)
//! and hands it to [`ControllerConfig::build`], so one record names it once.

use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use nalgebra::Vector3;
use serde::de::{self, SeqAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use super::fuzzy_ct::check_shape;
use super::{
    AdaptiveComputedTorque, AdaptiveGains, ComputedTorque, Controller, FuzzyComputedTorque,
    FuzzyGains, IntegralAction, Pid, PidGains, RegressorState,
};
use crate::dynamics::Dynamics;
use crate::dynamics::regressor::{LumpedParameters, N_PARAMETERS, ParameterVector};
use crate::error::{Error, Result};
use crate::fuzzy::{CompiledSystem, MATLAB_SAMPLES, Resolution, default_self_tuning, load_fis};
use crate::mechanism::Mechanism;
use crate::trajectory::{JointPoint, JointTrajectory};

/// A per-joint value that TOML and JSON may give as one number (all joints)
/// or an array of three. It serialises as the array.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointValues(pub [f64; 3]);

impl JointValues {
    pub fn splat(x: f64) -> Self {
        JointValues([x; 3])
    }

    pub fn to_vector(self) -> Vector3<f64> {
        Vector3::from(self.0)
    }
}

impl From<Vector3<f64>> for JointValues {
    fn from(v: Vector3<f64>) -> Self {
        JointValues([v.x, v.y, v.z])
    }
}

impl Serialize for JointValues {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        self.0.serialize(s)
    }
}

impl<'de> Deserialize<'de> for JointValues {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = JointValues;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number or an array of 3 numbers (one per joint)")
            }
            fn visit_f64<E: de::Error>(self, x: f64) -> std::result::Result<JointValues, E> {
                Ok(JointValues::splat(x))
            }
            fn visit_i64<E: de::Error>(self, x: i64) -> std::result::Result<JointValues, E> {
                Ok(JointValues::splat(x as f64))
            }
            fn visit_u64<E: de::Error>(self, x: u64) -> std::result::Result<JointValues, E> {
                Ok(JointValues::splat(x as f64))
            }
            fn visit_seq<A: SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> std::result::Result<JointValues, A::Error> {
                let mut out = [0.0; 3];
                for (i, slot) in out.iter_mut().enumerate() {
                    *slot = seq
                        .next_element()?
                        .ok_or_else(|| de::Error::invalid_length(i, &self))?;
                }
                let mut extra = 3;
                while seq.next_element::<de::IgnoredAny>()?.is_some() {
                    extra += 1;
                }
                if extra != 3 {
                    return Err(de::Error::invalid_length(extra, &self));
                }
                Ok(JointValues(out))
            }
        }
        d.deserialize_any(V)
    }
}

/// Which controller, with all its parameters. `kind` is the tag.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
// A config is built once per run and moved rarely: boxing the adaptive
// variant would only complicate every match.
#[allow(clippy::large_enum_variant)]
pub enum ControllerConfig {
    /// The traditional independent-joint PID.
    Pid(PidConfig),
    /// Computed torque with PD, eq. 34.
    ComputedTorque(ComputedTorqueConfig),
    /// Computed torque with the fuzzy self-tuning PD of Fig. 6.
    FuzzyComputedTorque(FuzzyComputedTorqueConfig),
    /// Slotine-Li adaptive computed torque on the lumped model as `Y theta`.
    AdaptiveComputedTorque(Box<AdaptiveComputedTorqueConfig>),
}

/// The paper's controller: fuzzy self-tuning computed torque on the lumped estimate.
impl Default for ControllerConfig {
    fn default() -> Self {
        ControllerConfig::FuzzyComputedTorque(FuzzyComputedTorqueConfig::default())
    }
}

/// `kind = "pid"`. Gains in N m/rad, N m/(rad s), N m s/rad.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PidConfig {
    /// Adds the estimate's gravity torque `g^(q)`. Default false: the
    /// traditional PID is model-free.
    pub gravity_feedforward: bool,
    pub kp: JointValues,
    pub ki: JointValues,
    pub kd: JointValues,
    /// Bound on the integral of the error, rad s.
    pub integral_limit: JointValues,
    /// Freeze the integrator of a joint whose command exceeds this, N m.
    /// Absent: never frozen.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub torque_limit: Option<JointValues>,
}

impl Default for PidConfig {
    fn default() -> Self {
        let g = PidGains::default();
        PidConfig {
            gravity_feedforward: false,
            kp: g.kp.into(),
            ki: g.ki.into(),
            kd: g.kd.into(),
            integral_limit: g.integral_limit.into(),
            torque_limit: g.torque_limit.map(Into::into),
        }
    }
}

impl PidConfig {
    pub fn gains(&self) -> PidGains {
        PidGains {
            kp: self.kp.to_vector(),
            ki: self.ki.to_vector(),
            kd: self.kd.to_vector(),
            integral_limit: self.integral_limit.to_vector(),
            torque_limit: self.torque_limit.map(JointValues::to_vector),
        }
    }
}

/// `kind = "computed_torque"`. Gains in 1/s^2 and 1/s; the optional
/// integral gain `ki` in 1/s^3 with its anti-windup `torque_limit`, N m
/// (src/control/integral.rs).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ComputedTorqueConfig {
    pub kp: JointValues,
    pub kd: JointValues,
    /// `K_I`, 1/s^3. Absent: no integral action (eq. 34 exactly).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ki: Option<JointValues>,
    /// Conditional integration at this torque, N m. Absent: at the
    /// actuators' limit where the controller is built for a loop
    /// ([`BuildContext::torque_limit`], a scenario's `sim.torque_limit`),
    /// else never frozen.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub torque_limit: Option<JointValues>,
}

impl Default for ComputedTorqueConfig {
    fn default() -> Self {
        ComputedTorqueConfig {
            kp: JointValues::splat(ComputedTorque::DEFAULT_KP),
            kd: JointValues::splat(ComputedTorque::DEFAULT_KD),
            ki: None,
            torque_limit: None,
        }
    }
}

/// The integral action of the keys `ki`, `torque_limit`; without a
/// `torque_limit` key, the conditional integration acts at `actuator`, the
/// limit of the actuators the controller drives (a scenario's
/// `sim.torque_limit`, see [`BuildContext`]).
fn integral_action(
    ki: &Option<JointValues>,
    limit: &Option<JointValues>,
    actuator: Option<Vector3<f64>>,
) -> IntegralAction {
    IntegralAction {
        ki: ki.map_or(Vector3::zeros(), JointValues::to_vector),
        // An unlimited actuator (`sim.torque_limit = inf`) never saturates, so
        // its joint never holds: f64::MAX says that within a finite limit.
        torque_limit: limit
            .map(JointValues::to_vector)
            .or(actuator.map(|v| v.map(|x| if x.is_finite() { x } else { f64::MAX }))),
    }
}

/// What a controller may know of the loop it runs in, beyond its own table:
/// a [`crate::scenario::Scenario`] hands its `sim` settings and reference to
/// [`ControllerConfig::build_in`]. Every field is optional; the default
/// knows nothing (what [`ControllerConfig::build`] uses).
#[derive(Clone, Copy, Default)]
pub struct BuildContext<'a> {
    /// The actuators' torque limit, N m (`sim.torque_limit`): the
    /// anti-windup limit of an integral term whose table gives none.
    pub torque_limit: Option<Vector3<f64>>,
    /// The control period, s (`1 / sim.control_rate`).
    pub control_period: Option<f64>,
    /// The reference the controller will follow: with the period, adaptive
    /// computed torque checks its adaptation gains against the sampled
    /// update's stability bound along it.
    pub reference: Option<&'a dyn JointTrajectory>,
}

/// Reference samples for the adaptation bound: about 2,000 over the
/// duration, no closer than one control period.
fn reference_samples<'a>(
    reference: &'a dyn JointTrajectory,
    dt: f64,
) -> impl Iterator<Item = (f64, JointPoint)> + 'a {
    let duration = reference.duration();
    let step = (duration / 2000.0).max(dt);
    let n = (duration / step).floor() as usize;
    (0..=n).filter_map(move |i| {
        let t = (i as f64 * step).min(duration);
        reference.joint_point(t).ok().map(|p| (t, p))
    })
}

/// `kind = "fuzzy_computed_torque"`. Gains in 1/s^2 and 1/s, `k_e` in
/// 1/rad, `k_ec` in s/rad.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FuzzyComputedTorqueConfig {
    /// The base gain `K_P0` that the fuzzy system tunes (the same key, `kp`,
    /// as the other controllers' proportional gain).
    pub kp: JointValues,
    /// The base gain `K_D0` (key `kd`).
    pub kd: JointValues,
    pub k_e: JointValues,
    pub k_ec: JointValues,
    pub g_p: JointValues,
    pub g_d: JointValues,
    /// The least gain as a fraction of the base gain.
    pub gain_floor: f64,
    /// A `.fis` file with 2 inputs and 2 outputs, relative to the
    /// configuration's directory. Absent: the default self-tuning system.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fis: Option<PathBuf>,
    /// Sample points of a Mamdani output's defuzzification: 101 (default) as
    /// MATLAB's `evalfis`, 0 for the exact continuous result.
    pub samples: usize,
    /// `K_I`, 1/s^3. Absent: no integral action.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ki: Option<JointValues>,
    /// Conditional integration at this torque, N m. Absent: at the
    /// actuators' limit where the controller is built for a loop
    /// ([`BuildContext::torque_limit`], a scenario's `sim.torque_limit`),
    /// else never frozen.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub torque_limit: Option<JointValues>,
}

impl Default for FuzzyComputedTorqueConfig {
    fn default() -> Self {
        let g = FuzzyGains::default();
        FuzzyComputedTorqueConfig {
            kp: g.kp0.into(),
            kd: g.kd0.into(),
            k_e: g.k_e.into(),
            k_ec: g.k_ec.into(),
            g_p: g.g_p.into(),
            g_d: g.g_d.into(),
            gain_floor: g.gain_floor,
            fis: None,
            samples: MATLAB_SAMPLES,
            ki: None,
            torque_limit: None,
        }
    }
}

impl FuzzyComputedTorqueConfig {
    pub fn gains(&self) -> FuzzyGains {
        FuzzyGains {
            kp0: self.kp.to_vector(),
            kd0: self.kd.to_vector(),
            k_e: self.k_e.to_vector(),
            k_ec: self.k_ec.to_vector(),
            g_p: self.g_p.to_vector(),
            g_d: self.g_d.to_vector(),
            gain_floor: self.gain_floor,
        }
    }

    /// The tuning system, compiled: the `.fis` file (relative to `base_dir`)
    /// or the default system. An error names `controller.fis` and the file.
    pub fn compile_system(&self, base_dir: &Path) -> Result<CompiledSystem> {
        let resolution = Resolution::from_samples(self.samples).map_err(in_table)?;
        let Some(rel) = &self.fis else {
            return CompiledSystem::new(&default_self_tuning(), resolution);
        };
        let path = base_dir.join(rel);
        let bad = |reason: String| Error::invalid("controller.fis", rel.display(), reason);
        let system = load_fis(&path).map_err(|e| bad(e.to_string()))?;
        let compiled = CompiledSystem::new(&system, resolution)
            .map_err(|e| bad(format!("{}: {e}", path.display())))?;
        check_shape(&compiled).map_err(|e| bad(format!("{}: {e}", path.display())))?;
        Ok(compiled)
    }
}

/// One optional value per lumped parameter (the names of
/// [`PARAMETER_NAMES`](crate::dynamics::regressor::PARAMETER_NAMES)): a TOML table such as `{ platform_mass = 1.0 }`
/// that overrides the defaults of the parameters it names.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ParameterValues {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub joint_inertia: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub master_moment: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub platform_mass: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub first_moment_x: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub first_moment_y: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub first_moment_z: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub inertia_xx: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub inertia_yy: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub inertia_zz: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub inertia_xy: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub inertia_xz: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub inertia_yz: Option<f64>,
}

impl ParameterValues {
    /// The given values in the order of [`PARAMETER_NAMES`](crate::dynamics::regressor::PARAMETER_NAMES).
    fn as_array(&self) -> [Option<f64>; N_PARAMETERS] {
        [
            self.joint_inertia,
            self.master_moment,
            self.platform_mass,
            self.first_moment_x,
            self.first_moment_y,
            self.first_moment_z,
            self.inertia_xx,
            self.inertia_yy,
            self.inertia_zz,
            self.inertia_xy,
            self.inertia_xz,
            self.inertia_yz,
        ]
    }

    /// `base` with the given values in place of its own.
    pub fn apply(&self, base: &ParameterVector) -> ParameterVector {
        let mut out = *base;
        for (slot, v) in out.iter_mut().zip(self.as_array()) {
            if let Some(v) = v {
                *slot = v;
            }
        }
        out
    }
}

/// `kind = "adaptive_computed_torque"`: Slotine-Li adaptive computed torque
/// (docs/control.md). `kp`, `kd` are the PD's gains it reproduces with exact
/// parameters (1/s^2, 1/s; `kd^2 >= 4 kp`); `gamma`, `theta_min`,
/// `theta_max` override the defaults per parameter; `sigma` (1/s) is the
/// leakage to the nominal estimate, `dead_zone` (rad/s) the size of `s`
/// below which nothing adapts; `regressor` is `"measured"` (Slotine-Li) or
/// `"desired"` (Sadegh-Horowitz's desired compensation).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AdaptiveComputedTorqueConfig {
    pub kp: JointValues,
    pub kd: JointValues,
    pub gamma: ParameterValues,
    pub theta_min: ParameterValues,
    pub theta_max: ParameterValues,
    pub sigma: f64,
    pub dead_zone: f64,
    pub regressor: RegressorState,
    /// Time constant of the update's low-pass on `Y` and `s`, s (0: Slotine
    /// and Li's law exactly).
    pub filter: f64,
}

impl Default for AdaptiveComputedTorqueConfig {
    fn default() -> Self {
        AdaptiveComputedTorqueConfig {
            kp: JointValues::splat(ComputedTorque::DEFAULT_KP),
            kd: JointValues::splat(ComputedTorque::DEFAULT_KD),
            gamma: ParameterValues::default(),
            theta_min: ParameterValues::default(),
            theta_max: ParameterValues::default(),
            sigma: 0.0,
            dead_zone: 0.0,
            regressor: RegressorState::Measured,
            filter: AdaptiveGains::DEFAULT_FILTER,
        }
    }
}

impl AdaptiveComputedTorqueConfig {
    /// The gains for an estimate on `mech`: the defaults of
    /// [`AdaptiveGains::defaults_for`] with this table's values.
    pub fn gains(&self, mech: &Mechanism) -> AdaptiveGains {
        let mut g = AdaptiveGains::defaults_for(&LumpedParameters::of_mechanism(mech));
        g.kp = self.kp.to_vector();
        g.kd = self.kd.to_vector();
        g.gamma = self.gamma.apply(&g.gamma);
        g.theta_min = self.theta_min.apply(&g.theta_min);
        g.theta_max = self.theta_max.apply(&g.theta_max);
        g.sigma = self.sigma;
        g.dead_zone = self.dead_zone;
        g.regressor = self.regressor;
        g.filter = self.filter;
        g
    }
}

/// Puts the config's table name in front of a parameter error's key.
fn in_table(e: Error) -> Error {
    match e {
        Error::InvalidParameter { key, value, reason } => Error::InvalidParameter {
            key: format!("controller.{key}"),
            value,
            reason,
        },
        other => other,
    }
}

/// Keys that earlier versions used, with the key that replaced them: the
/// fuzzy controller's base gains were `kp0`, `kd0`; they are `kp`, `kd` as in
/// every other controller, so that switching `kind` keeps the gains.
pub const RENAMED_KEYS: [(&str, &str); 2] = [("kp0", "kp"), ("kd0", "kd")];

/// Refuses a `[controller]` table that uses a renamed key, naming the new one
/// (`prefix` is the table's path, `"controller"` in a scenario).
pub fn check_renamed_keys(table: &toml::Table, prefix: &str) -> Result<()> {
    for (old, new) in RENAMED_KEYS {
        if let Some(v) = table.get(old) {
            return Err(Error::invalid(
                format!("{prefix}.{old}"),
                v,
                format!(
                    "`{old}` is now `{new}`: the base gains are `kp` and `kd` in every controller; write {new} = {v}"
                ),
            ));
        }
    }
    Ok(())
}

impl ControllerConfig {
    /// The `kind` tag.
    pub fn kind(&self) -> &'static str {
        match self {
            ControllerConfig::Pid(_) => "pid",
            ControllerConfig::ComputedTorque(_) => "computed_torque",
            ControllerConfig::FuzzyComputedTorque(_) => "fuzzy_computed_torque",
            ControllerConfig::AdaptiveComputedTorque(_) => "adaptive_computed_torque",
        }
    }

    /// Whether the controller uses the estimate given to [`Self::build`]
    /// (false for a PID without gravity feed-forward, which ignores it).
    pub fn uses_estimate(&self) -> bool {
        match self {
            ControllerConfig::Pid(c) => c.gravity_feedforward,
            ControllerConfig::ComputedTorque(_)
            | ControllerConfig::FuzzyComputedTorque(_)
            | ControllerConfig::AdaptiveComputedTorque(_) => true,
        }
    }

    /// Checks every number (not the `.fis` file, which [`Self::build`]
    /// reads); an error names the key (`controller.kp`, ...) and its value.
    pub fn validate(&self) -> Result<()> {
        match self {
            ControllerConfig::Pid(c) => c.gains().validate(),
            ControllerConfig::ComputedTorque(c) => {
                let (kp, kd) = (c.kp.to_vector(), c.kd.to_vector());
                ComputedTorque::check_gains(&kp, &kd)
                    .and_then(|()| integral_action(&c.ki, &c.torque_limit, None).validate(&kp, &kd))
            }
            ControllerConfig::FuzzyComputedTorque(c) => {
                let g = c.gains();
                g.validate()
                    .and_then(|()| Resolution::from_samples(c.samples).map(|_| ()))
                    .and_then(|()| {
                        integral_action(&c.ki, &c.torque_limit, None).validate(&g.kp0, &g.kd0)
                    })
            }
            ControllerConfig::AdaptiveComputedTorque(c) => {
                // The box is checked against the nominal when the estimate is known.
                c.gains(&Mechanism::default())
                    .factor()
                    .map(|_| ())
                    .and_then(|()| {
                        for (key, v) in [
                            ("sigma", c.sigma),
                            ("dead_zone", c.dead_zone),
                            ("filter", c.filter),
                        ] {
                            if !(v.is_finite() && v >= 0.0) {
                                return Err(Error::invalid(
                                    key,
                                    v,
                                    "must be finite and at least 0",
                                ));
                            }
                        }
                        Ok(())
                    })
            }
        }
        .map_err(in_table)
    }

    /// The controller, its model-based parts on `estimate` (the hats of
    /// eq. 34: the lumped model for the paper's controllers, the full model
    /// for the ideal case of eq. 26), its files relative to `base_dir`,
    /// knowing nothing of the loop it will run in
    /// ([`Self::build_in`] with the default [`BuildContext`]).
    pub fn build(
        &self,
        estimate: Arc<dyn Dynamics>,
        base_dir: &Path,
    ) -> Result<Box<dyn Controller>> {
        self.build_in(estimate, base_dir, &BuildContext::default())
    }

    /// [`Self::build`] for the loop of `context`: an integral term without
    /// its own `torque_limit` stops integrating at the actuators' limit, and
    /// adaptive computed torque refuses adaptation gains beyond the sampled
    /// update's stability bound along the reference
    /// ([`AdaptiveComputedTorque::check_adaptation_bound`]), naming the key.
    pub fn build_in(
        &self,
        estimate: Arc<dyn Dynamics>,
        base_dir: &Path,
        context: &BuildContext,
    ) -> Result<Box<dyn Controller>> {
        self.validate()?;
        let actuator = context.torque_limit;
        Ok(match self {
            ControllerConfig::Pid(c) => {
                let pid = Pid::new(c.gains()).map_err(in_table)?;
                if c.gravity_feedforward {
                    Box::new(pid.with_gravity_feedforward(estimate))
                } else {
                    Box::new(pid)
                }
            }
            ControllerConfig::ComputedTorque(c) => Box::new(
                ComputedTorque::new(estimate, c.kp.to_vector(), c.kd.to_vector())
                    .and_then(|ct| {
                        ct.with_integral(integral_action(&c.ki, &c.torque_limit, actuator))
                    })
                    .map_err(in_table)?,
            ),
            ControllerConfig::FuzzyComputedTorque(c) => {
                let system = Arc::new(c.compile_system(base_dir)?);
                Box::new(
                    FuzzyComputedTorque::new(estimate, system, c.gains())
                        .and_then(|f| {
                            f.with_integral(integral_action(&c.ki, &c.torque_limit, actuator))
                        })
                        .map_err(in_table)?,
                )
            }
            ControllerConfig::AdaptiveComputedTorque(c) => {
                let mech = estimate.mechanism().clone();
                let gains = c.gains(&mech);
                let law = AdaptiveComputedTorque::new(mech, gains).map_err(in_table)?;
                if let (Some(reference), Some(dt)) = (context.reference, context.control_period) {
                    law.check_adaptation_bound(reference_samples(reference, dt), dt)
                        .map_err(in_table)?;
                }
                Box::new(law)
            }
        })
    }
}

//! Computed torque with a fuzzy self-tuning PD outer loop (paper, section
//! III.B, Fig. 6; docs/control.md).

use std::sync::Arc;

use nalgebra::Vector3;

use super::{
    ControlInput, ControlOutput, Controller, IntegralAction, check_per_joint, check_step,
    computed_torque_law, computed_torque_law_integral,
};
use crate::dynamics::Dynamics;
use crate::error::{Error, Result};
use crate::fuzzy::{CompiledSystem, Resolution, Workspace, default_self_tuning};

/// The base gains and scalings of [`FuzzyComputedTorque`], per joint.
/// `docs/control.md` explains the defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FuzzyGains {
    /// `K_P0`, 1/s^2. Default 400.
    pub kp0: Vector3<f64>,
    /// `K_D0`, 1/s. Default 40.
    pub kd0: Vector3<f64>,
    /// `k_e`, 1/rad: `E = k_e e`. Default 3 / 0.02 rad = 150, so that an error
    /// of 0.02 rad reaches the edge of the universe `[-3, 3]`.
    pub k_e: Vector3<f64>,
    /// `k_ec`, s/rad: `EC = k_ec de`. Default 3 / 0.2 rad/s = 15.
    pub k_ec: Vector3<f64>,
    /// `g_p`, 1/s^2 per unit of `dKp`. Default 200: `dKp` in `[-0.3, 0.3]`
    /// moves `K_P` by up to 60.
    pub g_p: Vector3<f64>,
    /// `g_d`, 1/s per unit of `dKd`. Default 5: `dKd` in `[-3, 3]` moves
    /// `K_D` by up to 15.
    pub g_d: Vector3<f64>,
    /// The least gain, as a fraction of the base gain: `K_P >= gain_floor K_P0`,
    /// `K_D >= gain_floor K_D0`, so the gains stay positive definite (eq. 29)
    /// whatever the scalings. Default 1e-3 (never reached with the defaults:
    /// `K_P >= 340`, `K_D >= 25`).
    pub gain_floor: f64,
}

impl Default for FuzzyGains {
    fn default() -> Self {
        FuzzyGains {
            kp0: Vector3::repeat(400.0),
            kd0: Vector3::repeat(40.0),
            k_e: Vector3::repeat(3.0 / 0.02),
            k_ec: Vector3::repeat(3.0 / 0.2),
            g_p: Vector3::repeat(200.0),
            g_d: Vector3::repeat(5.0),
            gain_floor: 1e-3,
        }
    }
}

impl FuzzyGains {
    /// Base gains and input scalings finite and positive, output scalings
    /// finite and non-negative, the floor in `(0, 1]`.
    pub fn validate(&self) -> Result<()> {
        check_per_joint("kp", &self.kp0, 0.0, true, "a gain")?;
        check_per_joint("kd", &self.kd0, 0.0, true, "a gain")?;
        check_per_joint("k_e", &self.k_e, 0.0, true, "an input scaling")?;
        check_per_joint("k_ec", &self.k_ec, 0.0, true, "an input scaling")?;
        check_per_joint("g_p", &self.g_p, 0.0, false, "an output scaling")?;
        check_per_joint("g_d", &self.g_d, 0.0, false, "an output scaling")?;
        let f = self.gain_floor;
        if !(f > 0.0 && f <= 1.0) {
            return Err(Error::invalid(
                "gain_floor",
                f,
                "the least gain is a fraction of the base gain, in (0, 1]",
            ));
        }
        Ok(())
    }
}

/// Fuzzy self-tuning computed torque (Fig. 6). Per joint `i`, at every step:
///
/// - `E_i = k_e e_i`, `EC_i = k_ec de_i`, each clamped to its input's
///   universe (the range of the fuzzy system's input, `[-3, 3]` by default);
/// - the fuzzy system gives `dKp_i`, `dKd_i` (its first and second output);
/// - `K_P,i = max(K_P0,i + g_p,i dKp_i, gain_floor K_P0,i)` and
///   `K_D,i = max(K_D0,i + g_d,i dKd_i, gain_floor K_D0,i)`;
///
/// then the computed-torque law of eq. 34 with those gains. The same
/// compiled system serves all three joints; the reported `kp`, `kd` are the
/// gains used. With [`Self::with_integral`] the outer loop gains `K_I z` as
/// in [`super::ComputedTorque::with_integral`].
pub struct FuzzyComputedTorque {
    estimate: Arc<dyn Dynamics>,
    system: Arc<CompiledSystem>,
    workspace: Workspace,
    gains: FuzzyGains,
    e_range: [f64; 2],
    ec_range: [f64; 2],
    integral: IntegralAction,
    z: Vector3<f64>,
}

impl FuzzyComputedTorque {
    /// The controller on `estimate` with the tuning system `system`, which
    /// must have two inputs (`E`, `EC`) and two outputs (`dKp`, `dKd`).
    pub fn new(
        estimate: Arc<dyn Dynamics>,
        system: Arc<CompiledSystem>,
        gains: FuzzyGains,
    ) -> Result<Self> {
        gains.validate()?;
        check_shape(&system)?;
        let s = system.system();
        Ok(FuzzyComputedTorque {
            e_range: s.inputs[0].range,
            ec_range: s.inputs[1].range,
            workspace: system.workspace(),
            estimate,
            system,
            gains,
            integral: IntegralAction::default(),
            z: Vector3::zeros(),
        })
    }

    /// Adds integral action. `K_I` must be below `K_P0 K_D0` on every joint
    /// (the Routh-Hurwitz bound at the base gains; the tuned gains must keep
    /// `K_P K_D > K_I` too: with the default system and scalings their
    /// product is at least 351 x 27.8 = 9,770 1/s^3, docs/control.md).
    pub fn with_integral(mut self, integral: IntegralAction) -> Result<Self> {
        integral.validate(&self.gains.kp0, &self.gains.kd0)?;
        self.integral = integral;
        Ok(self)
    }

    pub fn integral_action(&self) -> &IntegralAction {
        &self.integral
    }

    /// The default self-tuning system (docs/control.md), defuzzified as
    /// MATLAB's `evalfis` does (101 samples), with the default gains.
    pub fn with_defaults(estimate: Arc<dyn Dynamics>) -> Result<Self> {
        let system = CompiledSystem::new(&default_self_tuning(), Resolution::default())?;
        Self::new(estimate, Arc::new(system), FuzzyGains::default())
    }

    pub fn gains(&self) -> &FuzzyGains {
        &self.gains
    }

    pub fn system(&self) -> &Arc<CompiledSystem> {
        &self.system
    }

    pub fn estimate(&self) -> &Arc<dyn Dynamics> {
        &self.estimate
    }

    /// `K_P` and `K_D` for the errors `e`, `de` (the gains a step with these
    /// errors uses).
    pub fn tuned_gains(
        &mut self,
        e: &Vector3<f64>,
        de: &Vector3<f64>,
    ) -> Result<(Vector3<f64>, Vector3<f64>)> {
        let g = &self.gains;
        let mut kp = Vector3::zeros();
        let mut kd = Vector3::zeros();
        let mut out = [0.0; 2];
        for i in 0..3 {
            let inputs = [
                (g.k_e[i] * e[i]).clamp(self.e_range[0], self.e_range[1]),
                (g.k_ec[i] * de[i]).clamp(self.ec_range[0], self.ec_range[1]),
            ];
            self.system
                .evaluate(&inputs, &mut out, &mut self.workspace)?;
            kp[i] = (g.kp0[i] + g.g_p[i] * out[0]).max(g.gain_floor * g.kp0[i]);
            kd[i] = (g.kd0[i] + g.g_d[i] * out[1]).max(g.gain_floor * g.kd0[i]);
        }
        Ok((kp, kd))
    }
}

/// The tuning system must map `(E, EC)` to `(dKp, dKd)`.
pub(crate) fn check_shape(system: &CompiledSystem) -> Result<()> {
    let (ni, no) = (system.num_inputs(), system.num_outputs());
    if ni != 2 || no != 2 {
        return Err(Error::Input(format!(
            "the fuzzy system '{}' has {ni} input(s) and {no} output(s); the self-tuning PD needs \
             2 inputs (E, EC) and 2 outputs (dKp, dKd)",
            system.system().name
        )));
    }
    Ok(())
}

impl Controller for FuzzyComputedTorque {
    fn name(&self) -> &str {
        "fuzzy CT-PD"
    }

    /// Forgets the integral (the workspace is scratch).
    fn reset(&mut self) {
        self.z = Vector3::zeros();
    }

    fn step(&mut self, input: &ControlInput, dt: f64) -> Result<ControlOutput> {
        check_step(input, dt)?;
        let (_, terms) = self.estimate.evaluate(&input.q, &input.qd)?;
        let (kp, kd) = self.tuned_gains(&input.position_error(), &input.velocity_error())?;
        let tau = if self.integral.is_active() {
            let ki = self.integral.ki;
            let (z, tau) = self
                .integral
                .step(&self.z, &input.position_error(), dt, |z| {
                    computed_torque_law_integral(&terms, input, &kp, &kd, &ki.component_mul(z))
                });
            self.z = z;
            tau
        } else {
            computed_torque_law(&terms, input, &kp, &kd)
        };
        Ok(ControlOutput::with_gains(tau, kp, kd))
    }

    /// Without integral action the law depends on the sample only.
    fn is_stateless(&self) -> bool {
        !self.integral.is_active()
    }
}

//! Adaptive computed torque: Slotine and Li's passivity-based law on the
//! lumped model written as `Y theta` (docs/control.md, "Adaptive computed
//! torque"; J.-J. E. Slotine and W. Li, "On the adaptive control of robot
//! manipulators", Int. J. Robotics Research 6(3), 1987).
//!
//! With the error `e = q_d - q` and `Lambda` a positive diagonal matrix:
//!
//! - reference rates `qr_d = qd_d + Lambda e`, `qr_dd = qdd_d + Lambda de`,
//!   and the sliding variable `s = qr_d - qd = de + Lambda e`;
//! - torque `tau = Y(q, qd, qr_d, qr_dd) theta^ + K_s s`, with
//!   `K_s = K^(1/2) M_0(q) K^(1/2)` (`M_0` the nominal lumped mass matrix);
//! - adaptation `d theta^/dt = Gamma Y^T s`, projected onto the box
//!   `[theta_min, theta_max]`, with an optional dead zone on `|s|` and
//!   sigma-modification (leakage to the nominal) against noise.
//!
//! With the true `theta`, `M ds/dt + C s + K_s s = Y theta~`, and
//! `V = s^T M s / 2 + theta~^T Gamma^-1 theta~ / 2` has
//! `dV/dt = -s^T K_s s <= 0` (`dM/dt - 2 C` is skew symmetric for the
//! Christoffel `C` of [`slotine_li_regressor`]); the projection onto a box
//! with diagonal `Gamma` never increases `V` while the truth lies in the box.
//!
//! `Lambda` and `K` come from the paper's PD gains: with exact parameters and
//! `C = 0`, `s' = -K s` and `s = e' + Lambda e` give
//! `e'' + (Lambda + K) e' + Lambda K e = 0`, the PD's error equation
//! `e'' + K_D e' + K_P e = 0` when `Lambda + K = K_D` and `Lambda K = K_P`: the
//! real roots of `x^2 - K_D x + K_P`. So the default (400, 40) gives
//! `Lambda = K = 20`, and any gain in accuracy over the PD is the
//! adaptation's, not a higher gain's.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::{ControlInput, ControlOutput, Controller, check_per_joint, check_step, fmt_vec3};
use crate::dynamics::regressor::{
    LumpedParameters, N_PARAMETERS, PARAMETER_NAMES, ParameterVector, mass_regressor,
    slotine_li_regressor,
};
use crate::error::{Error, Result};
use crate::kinematics::KinematicsData;
use crate::mechanism::Mechanism;
use crate::trajectory::JointPoint;

/// Where the adaptation law evaluates its regressor (the torque always uses
/// `Y(q, qd, qr_d, qr_dd)` at the measured state).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RegressorState {
    /// `d theta^/dt = Gamma Y(q, qd, qr_d, qr_dd)^T s`: Slotine and Li's law.
    #[default]
    Measured,
    /// `d theta^/dt = Gamma Y_d^T s` with `Y_d = Y(q_d, qd_d, qd_d, qdd_d)`
    /// at the reference: the adaptation of Sadegh and Horowitz's desired
    /// compensation law (DCAL). `Y_d` carries no sensor noise, so the
    /// adaptation integrates zero-mean noise instead of the bias of
    /// `Y(qd)^T s` when `qd` (through `qr_dd = qdd_d + Lambda de` and the
    /// velocity terms) and `s` share the same noise (docs/control.md).
    /// `dV/dt = -s^T K_s s + s^T (Y - Y_d) theta~`: stability is local, the
    /// second term being of the order of the errors times `theta~`.
    Desired,
}

/// The settings of [`AdaptiveComputedTorque`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptiveGains {
    /// `K_P` of the PD it replaces, 1/s^2. Default 400.
    pub kp: Vector3<f64>,
    /// `K_D` of the PD it replaces, 1/s. Default 40. Needs `K_D^2 >= 4 K_P`.
    pub kd: Vector3<f64>,
    /// The diagonal of `Gamma`, one adaptation gain per parameter (units of
    /// the parameter squared per N m rad, per s); 0 keeps a parameter at its
    /// nominal value.
    pub gamma: ParameterVector,
    /// Least value of each parameter (the projection's box).
    pub theta_min: ParameterVector,
    /// Greatest value of each parameter.
    pub theta_max: ParameterVector,
    /// Sigma-modification: leakage of the estimate towards the nominal, 1/s.
    /// Default 0 (the pure law).
    pub sigma: f64,
    /// Dead zone: no adaptation while `|s|` (rad/s) is at most this. Default 0.
    pub dead_zone: f64,
    /// Where the regressor is evaluated. Default [`RegressorState::Measured`].
    pub regressor: RegressorState,
}

impl AdaptiveGains {
    /// The defaults for a machine whose nominal parameters are `nominal`:
    /// the PD's gains, adaptation of the platform body's mass, first moment
    /// and diagonal inertia (what a payload changes) and of the two leg
    /// parameters, bounds from zero (masses and inertias) to about ten times
    /// what a payload of five times the platform could add.
    pub fn defaults_for(nominal: &LumpedParameters) -> Self {
        let n = nominal.to_vector();
        let m = nominal.platform_mass;
        // A payload of up to 5 m at up to 0.05 m: first moment 0.25 m kg m,
        // inertia about O_D up to about 5 m (0.05 m)^2 + its own.
        let h_max = 10.0 * 5.0 * m * 0.05;
        let i_max = 10.0 * (n[8] + 5.0 * m * 0.05 * 0.05);
        let mut gamma = ParameterVector::zeros();
        let mut lo = ParameterVector::zeros();
        let mut hi = ParameterVector::zeros();
        for j in 0..N_PARAMETERS {
            let (g, l, h) = match j {
                0 => (2e-4, 0.0, 10.0 * n[0]),
                1 => (2e-3, 0.0, 10.0 * n[1]),
                2 => (0.5, 0.0, 10.0 * 6.0 * m),
                3..=5 => (2e-3, -h_max, h_max),
                6..=8 => (2e-5, 0.0, i_max),
                _ => (0.0, -i_max, i_max),
            };
            gamma[j] = g;
            lo[j] = l;
            hi[j] = h;
        }
        AdaptiveGains {
            kp: Vector3::repeat(400.0),
            kd: Vector3::repeat(40.0),
            gamma,
            theta_min: lo,
            theta_max: hi,
            sigma: 0.0,
            dead_zone: 0.0,
            regressor: RegressorState::Measured,
        }
    }

    /// `Lambda` and `K` from `K_P`, `K_D` (the real roots of
    /// `x^2 - K_D x + K_P`, `Lambda` the smaller), or an error naming the
    /// joint whose gains have complex roots.
    pub fn factor(&self) -> Result<(Vector3<f64>, Vector3<f64>)> {
        check_per_joint("kp", &self.kp, 0.0, true, "a gain")?;
        check_per_joint("kd", &self.kd, 0.0, true, "a gain")?;
        let mut lambda = Vector3::zeros();
        let mut k = Vector3::zeros();
        for i in 0..3 {
            let (kp, kd) = (self.kp[i], self.kd[i]);
            let disc = kd * kd - 4.0 * kp;
            if disc < 0.0 {
                return Err(Error::invalid(
                    "kd",
                    fmt_vec3(&self.kd),
                    format!(
                        "joint {}: adaptive computed torque factors e'' + K_D e' + K_P e into two \
                         real first-order loops, which needs K_D^2 >= 4 K_P (K_D >= {} for \
                         K_P = {kp}); an underdamped PD has no such factorisation",
                        i + 1,
                        2.0 * kp.sqrt()
                    ),
                ));
            }
            // The smaller root by the stable formula (no cancellation).
            let big = 0.5 * (kd + disc.sqrt());
            lambda[i] = kp / big;
            k[i] = big;
        }
        Ok((lambda, k))
    }

    /// Every setting usable: gains as [`Self::factor`] wants, adaptation
    /// gains finite and non-negative, a box that holds `nominal`, sigma and
    /// the dead zone finite and non-negative.
    pub fn validate(&self, nominal: &ParameterVector) -> Result<()> {
        self.factor()?;
        for j in 0..N_PARAMETERS {
            let name = PARAMETER_NAMES[j].0;
            let g = self.gamma[j];
            if !(g.is_finite() && g >= 0.0) {
                return Err(Error::invalid(
                    format!("gamma.{name}"),
                    g,
                    "an adaptation gain must be finite and at least 0",
                ));
            }
            let (lo, hi, n) = (self.theta_min[j], self.theta_max[j], nominal[j]);
            if !(lo.is_finite() && hi.is_finite() && lo <= n && n <= hi) {
                return Err(Error::invalid(
                    format!("theta_min.{name}, theta_max.{name}"),
                    format!("[{lo}, {hi}]"),
                    format!("the bounds must be finite and hold the nominal value {n}"),
                ));
            }
        }
        for (key, v) in [("sigma", self.sigma), ("dead_zone", self.dead_zone)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::invalid(key, v, "must be finite and at least 0"));
            }
        }
        Ok(())
    }
}

/// What the law computes at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptiveLaw {
    /// The commanded torque, N m.
    pub tau: Vector3<f64>,
    /// `d theta^/dt` before projection (dead zone and leakage included).
    pub theta_rate: ParameterVector,
    /// The sliding variable `s = de + Lambda e`, rad/s.
    pub s: Vector3<f64>,
}

/// Adaptive computed torque (Slotine-Li) on the lumped model of `mech`.
#[derive(Clone, Debug)]
pub struct AdaptiveComputedTorque {
    mech: Mechanism,
    gains: AdaptiveGains,
    lambda: Vector3<f64>,
    k_sqrt: Vector3<f64>,
    nominal: ParameterVector,
    theta: ParameterVector,
}

impl AdaptiveComputedTorque {
    /// The law on the estimate's mechanism `mech` (its payload, if any, is
    /// part of the nominal parameters), starting from the nominal estimate.
    pub fn new(mech: Mechanism, gains: AdaptiveGains) -> Result<Self> {
        let mut nominal = LumpedParameters::of_mechanism(&mech);
        if let Some(load) = mech.payload() {
            nominal = nominal.with_payload(load);
        }
        let nominal = nominal.to_vector();
        gains.validate(&nominal)?;
        let (lambda, k) = gains.factor()?;
        Ok(AdaptiveComputedTorque {
            mech,
            gains,
            lambda,
            k_sqrt: k.map(f64::sqrt),
            nominal,
            theta: nominal,
        })
    }

    /// The current estimate `theta^`.
    pub fn theta(&self) -> &ParameterVector {
        &self.theta
    }

    /// The nominal `theta` (where a reset returns).
    pub fn nominal(&self) -> &ParameterVector {
        &self.nominal
    }

    /// Sets the estimate (clamped into the box), e.g. to start a test from a
    /// known error.
    pub fn set_theta(&mut self, theta: &ParameterVector) {
        self.theta =
            theta.zip_zip_map(&self.gains.theta_min, &self.gains.theta_max, |t, lo, hi| {
                t.clamp(lo, hi)
            });
    }

    pub fn gains(&self) -> &AdaptiveGains {
        &self.gains
    }

    /// `Lambda`, 1/s.
    pub fn lambda(&self) -> Vector3<f64> {
        self.lambda
    }

    /// The continuous-time law at the state of `k` (kinematics at the
    /// measured `q`, `qd`) with the estimate `theta`.
    pub fn law(
        &self,
        k: &KinematicsData,
        reference: &JointPoint,
        theta: &ParameterVector,
    ) -> Result<AdaptiveLaw> {
        let e = reference.q - k.q;
        let de = reference.qd - k.qd;
        let qr_d = reference.qd + self.lambda.component_mul(&e);
        let qr_dd = reference.qdd + self.lambda.component_mul(&de);
        let s = qr_d - k.qd;
        let y = slotine_li_regressor(&self.mech, k, &qr_d, &qr_dd)?;
        // K_s s = K^(1/2) M_0 K^(1/2) s, with M_0 a = Y_M(a) theta_0.
        let a = self.k_sqrt.component_mul(&s);
        let m0_a = mass_regressor(k, &a) * self.nominal;
        let tau = y * theta + self.k_sqrt.component_mul(&m0_a);
        let mut theta_rate = ParameterVector::zeros();
        if s.norm() > self.gains.dead_zone {
            let y_s = match self.gains.regressor {
                RegressorState::Measured => y.transpose() * s,
                RegressorState::Desired => {
                    let kd = KinematicsData::compute(&self.mech, &reference.q, &reference.qd)?;
                    slotine_li_regressor(&self.mech, &kd, &reference.qd, &reference.qdd)?
                        .transpose()
                        * s
                }
            };
            theta_rate += self.gains.gamma.component_mul(&y_s);
        }
        if self.gains.sigma > 0.0 {
            theta_rate -=
                self.gains.sigma * self.gains.gamma.component_mul(&(theta - self.nominal));
        }
        Ok(AdaptiveLaw { tau, theta_rate, s })
    }
}

impl Controller for AdaptiveComputedTorque {
    fn name(&self) -> &str {
        "adaptive CT"
    }

    /// Back to the nominal estimate.
    fn reset(&mut self) {
        self.theta = self.nominal;
    }

    fn step(&mut self, input: &ControlInput, dt: f64) -> Result<ControlOutput> {
        check_step(input, dt)?;
        let k = KinematicsData::compute(&self.mech, &input.q, &input.qd)?;
        let used = self.theta;
        let law = self.law(&k, &input.reference, &used)?;
        // Explicit Euler over the period, then the projection onto the box
        // (the Gamma-metric projection, since Gamma is diagonal).
        let next = used + dt * law.theta_rate;
        self.set_theta(&next);
        // No PD gains: K_P, K_D only set Lambda and K. The estimate logged is
        // the one the torque was computed with.
        Ok(ControlOutput {
            tau: law.tau,
            gains: None,
            estimate: Some(used),
        })
    }
}

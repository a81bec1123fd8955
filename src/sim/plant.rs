//! The plant: the full rigid-body model with the joint friction and the
//! bounded disturbance of a real machine.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use super::integrator::State;
use crate::dynamics::FullModel;
use crate::error::{Error, Result};

/// Joint friction `tau_f = b qd + f_c tanh(qd / v_s)`: viscous plus Coulomb,
/// the Coulomb step smoothed over `v_s` so that the equations stay smooth for
/// the integrator (the smoothing is a modelling choice: at `|qd| = 3 v_s` the
/// Coulomb term is within 0.5 % of its full value).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Friction {
    /// Viscous coefficient per joint, N m s/rad.
    pub viscous: [f64; 3],
    /// Coulomb torque per joint, N m.
    pub coulomb: [f64; 3],
    /// Smoothing velocity of the Coulomb term, rad/s.
    pub smoothing_velocity: f64,
}

impl Default for Friction {
    fn default() -> Self {
        Friction {
            viscous: [0.0; 3],
            coulomb: [0.0; 3],
            smoothing_velocity: 1e-3,
        }
    }
}

impl Friction {
    /// The friction torque opposing the motion at joint rates `qd`.
    #[inline]
    pub fn torque(&self, qd: &Vector3<f64>) -> Vector3<f64> {
        Vector3::from_fn(|i, _| {
            self.viscous[i] * qd[i] + self.coulomb[i] * (qd[i] / self.smoothing_velocity).tanh()
        })
    }

    pub fn validate(&self) -> Result<()> {
        for i in 0..3 {
            let (b, c) = (self.viscous[i], self.coulomb[i]);
            if !b.is_finite() || b < 0.0 {
                return Err(Error::invalid(
                    "plant.friction.viscous",
                    b,
                    "must be finite and not negative",
                ));
            }
            if !c.is_finite() || c < 0.0 {
                return Err(Error::invalid(
                    "plant.friction.coulomb",
                    c,
                    "must be finite and not negative",
                ));
            }
        }
        let v = self.smoothing_velocity;
        if !v.is_finite() || v <= 0.0 {
            return Err(Error::invalid(
                "plant.friction.smoothing_velocity",
                v,
                "must be a positive number",
            ));
        }
        Ok(())
    }
}

/// The bounded disturbance `epsilon(t)` of eq. 30, as a joint torque acting
/// on the plant: `tau_d(t) = constant + amplitude sin(2 pi frequency t + phase)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Disturbance {
    /// Constant part, N m.
    pub constant: [f64; 3],
    /// Amplitude of the sinusoidal part, N m.
    pub amplitude: [f64; 3],
    /// Frequency of the sinusoidal part, Hz.
    pub frequency: f64,
    /// Phase of the sinusoidal part per joint, rad.
    pub phase: [f64; 3],
}

impl Default for Disturbance {
    fn default() -> Self {
        Disturbance {
            constant: [0.0; 3],
            amplitude: [0.0; 3],
            frequency: 1.0,
            phase: [0.0; 3],
        }
    }
}

impl Disturbance {
    #[inline]
    pub fn torque(&self, t: f64) -> Vector3<f64> {
        let w = std::f64::consts::TAU * self.frequency;
        Vector3::from_fn(|i, _| {
            self.constant[i] + self.amplitude[i] * (w * t + self.phase[i]).sin()
        })
    }

    pub fn validate(&self) -> Result<()> {
        let all = self
            .constant
            .iter()
            .chain(&self.amplitude)
            .chain(&self.phase);
        if let Some(v) = all.copied().find(|v| !v.is_finite()) {
            return Err(Error::invalid(
                "plant.disturbance",
                v,
                "must hold finite numbers",
            ));
        }
        if !self.frequency.is_finite() || self.frequency < 0.0 {
            return Err(Error::invalid(
                "plant.disturbance.frequency",
                self.frequency,
                "must be finite and not negative",
            ));
        }
        Ok(())
    }

    pub fn is_zero(&self) -> bool {
        self.constant
            .iter()
            .chain(&self.amplitude)
            .all(|v| *v == 0.0)
    }
}

/// The machine being controlled.
#[derive(Clone, Debug)]
pub struct Plant {
    pub model: FullModel,
    pub friction: Friction,
    pub disturbance: Disturbance,
}

impl Plant {
    pub fn new(model: FullModel, friction: Friction, disturbance: Disturbance) -> Result<Self> {
        friction.validate()?;
        disturbance.validate()?;
        Ok(Plant {
            model,
            friction,
            disturbance,
        })
    }

    /// `dx/dt` for the state `x = [q, qd]` under the applied torque `tau`:
    /// `M qdd = tau + tau_d(t) - tau_f(qd) - c - g`.
    #[inline]
    pub fn derivative(&self, t: f64, x: &State, tau: &Vector3<f64>) -> Result<State> {
        let q = x.fixed_rows::<3>(0).into_owned();
        let qd = x.fixed_rows::<3>(3).into_owned();
        let net = tau + self.disturbance.torque(t) - self.friction.torque(&qd);
        let qdd = self.model.acceleration(&q, &qd, &net)?;
        let mut d = State::zeros();
        d.fixed_rows_mut::<3>(0).copy_from(&qd);
        d.fixed_rows_mut::<3>(3).copy_from(&qdd);
        Ok(d)
    }
}

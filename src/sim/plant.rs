//! The plant: a dynamics model (the full rigid-body model by default) with
//! the joint friction and the bounded disturbance of a real machine, and the
//! call that holds a torque over an interval and integrates it.

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use super::fmt_number;
use super::integrator::{Integrator, IntegratorConfig, State};
use crate::dynamics::{Dynamics, FullModel};
use crate::error::{Error, Result, ensure_finite};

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

    /// The steepest slope of the friction torque against the joint rate, per
    /// joint, N m s/rad: `b + f_c / v_s`, which it has at zero rate (the
    /// derivative of `tanh` is largest there).
    pub fn max_slope(&self) -> Vector3<f64> {
        Vector3::from_fn(|i, _| self.viscous[i] + self.coulomb[i] / self.smoothing_velocity)
    }

    /// How fast friction damps the plant near zero joint rate, 1/s: the
    /// largest eigenvalue of `M^-1 diag(b + f_c / v_s)` at the mass matrix
    /// `M` of a pose. Near a velocity reversal the joint rates obey
    /// `qdd = -M^-1 diag(slope) qd + ...`, a mode that an explicit integrator
    /// resolves only while its step times this rate stays inside its stability
    /// region ([`crate::sim::integrator::RK4_STABILITY_LIMIT`] for RK4). Zero
    /// without friction.
    ///
    /// Computed as the largest eigenvalue of the symmetric
    /// `D^1/2 M^-1 D^1/2`, which has the same eigenvalues.
    pub fn damping_rate(&self, mass_matrix: &Matrix3<f64>) -> Result<f64> {
        if self.is_zero() {
            return Ok(0.0);
        }
        let inverse = mass_matrix
            .cholesky()
            .ok_or_else(|| {
                Error::Degenerate(
                    "the mass matrix is not positive definite: no friction damping rate".into(),
                )
            })?
            .inverse();
        let d = self.max_slope().map(f64::sqrt);
        let s = Matrix3::from_fn(|i, j| d[i] * inverse[(i, j)] * d[j]);
        Ok(s.symmetric_eigenvalues().max())
    }

    /// No friction at all: [`torque`](Self::torque) is zero at every rate.
    pub fn is_zero(&self) -> bool {
        self.viscous.iter().chain(&self.coulomb).all(|v| *v == 0.0)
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

/// Most integrator steps one [`Plant::advance`] or one control period may
/// take: `ceil(dt / step)` above this is refused before any work, so that a
/// tiny step cannot hang a run (docs/simulation.md).
pub const MAX_STEPS_PER_ADVANCE: f64 = 1e4;

/// The machine being controlled: a dynamics model (the full rigid-body model
/// by default, or any [`Dynamics`], such as the paper's lumped estimate) with
/// the joint friction and the disturbance of a real machine.
#[derive(Clone, Debug)]
pub struct Plant<D: Dynamics = FullModel> {
    pub model: D,
    pub friction: Friction,
    pub disturbance: Disturbance,
}

/// The state `x = [q, qd]` from joint angles (rad) and rates (rad/s).
#[inline]
pub fn state_from(q: &Vector3<f64>, qd: &Vector3<f64>) -> State {
    let mut x = State::zeros();
    x.fixed_rows_mut::<3>(0).copy_from(q);
    x.fixed_rows_mut::<3>(3).copy_from(qd);
    x
}

/// The joint angles (rad) and rates (rad/s) of a state `x = [q, qd]`.
#[inline]
pub fn split_state(x: &State) -> (Vector3<f64>, Vector3<f64>) {
    (
        x.fixed_rows::<3>(0).into_owned(),
        x.fixed_rows::<3>(3).into_owned(),
    )
}

impl<D: Dynamics> Plant<D> {
    pub fn new(model: D, friction: Friction, disturbance: Disturbance) -> Result<Self> {
        friction.validate()?;
        disturbance.validate()?;
        Ok(Plant {
            model,
            friction,
            disturbance,
        })
    }

    /// `dx/dt` for the state `x = [q, qd]` under the applied torque `tau`:
    /// `M qdd = tau + tau_d(t) - tau_f(qd) - c - g` (eq. 25 with the
    /// friction and the disturbance of the machine).
    #[inline]
    pub fn derivative(&self, t: f64, x: &State, tau: &Vector3<f64>) -> Result<State> {
        let (q, qd) = split_state(x);
        // Terms that are identically zero (the paper's experiment has
        // neither) are skipped: three `sin` and three `tanh` per stage.
        let mut net = *tau;
        if !self.disturbance.is_zero() {
            net += self.disturbance.torque(t);
        }
        if !self.friction.is_zero() {
            net -= self.friction.torque(&qd);
        }
        // For the full model, its one-stage fast path (FullModel::acceleration).
        let qdd = self.model.forward_dynamics(&q, &qd, &net)?;
        Ok(state_from(&qd, &qdd))
    }

    /// Holds the torque `tau` (N m) for `dt` seconds from the state `x` at
    /// time `t` and returns the state at `t + dt`: the primitive an external
    /// controller steps the plant with (one call per control period, as the
    /// closed loop of [`super::Simulation`] does under the zero-order hold).
    ///
    /// `integrator` is the plant's integrator; it subdivides `dt` into its
    /// own steps (RK4 shortens the last one so that the call lands on
    /// `t + dt`; Dormand-Prince carries its step size over from the previous
    /// call) and counts its work. Calling this with the torques a closed-loop
    /// run logged reproduces that run's states exactly.
    ///
    /// Errors, never a NaN: a non-finite input or a non-positive `dt`
    /// ([`Error::InvalidParameter`]); more than [`MAX_STEPS_PER_ADVANCE`]
    /// integrator steps; a state the kinematics refuses on the way
    /// ([`Error::Singular`], [`Error::Unreachable`]); a state that becomes
    /// non-finite ([`Error::Numerical`]).
    ///
    /// ```
    /// use nalgebra::Vector3;
    /// use spw::Mechanism;
    /// use spw::dynamics::FullModel;
    /// use spw::kinematics::{KNEE_OUT, inverse_kinematics};
    /// use spw::sim::{Disturbance, Friction, Integrator, IntegratorConfig, Plant, state_from};
    ///
    /// let mech = Mechanism::default();
    /// let q = inverse_kinematics(&mech, &Vector3::new(0.0, 0.0, 0.09), KNEE_OUT)?;
    /// let plant = Plant::new(FullModel::new(mech), Friction::default(), Disturbance::default())?;
    /// let mut integrator = Integrator::new(IntegratorConfig::Rk4 { step: 1e-4 })?;
    /// // At rest, with no torque: gravity starts to move the wrist.
    /// let x0 = state_from(&q, &Vector3::zeros());
    /// let x1 = plant.advance(&mut integrator, 0.0, &x0, &Vector3::zeros(), 1e-3)?;
    /// assert_eq!(integrator.steps, 10);
    /// assert!(x1.iter().all(|v| v.is_finite()) && x1 != x0);
    /// # Ok::<(), spw::Error>(())
    /// ```
    pub fn advance(
        &self,
        integrator: &mut Integrator,
        t: f64,
        x: &State,
        tau: &Vector3<f64>,
        dt: f64,
    ) -> Result<State> {
        if !t.is_finite() {
            return Err(Error::invalid("t", t, "the time must be finite"));
        }
        if !(dt.is_finite() && dt > 0.0) {
            return Err(Error::invalid(
                "dt",
                dt,
                "the time to hold the torque must be positive and finite",
            ));
        }
        ensure_finite("state", x.as_slice())?;
        ensure_finite("tau", tau.as_slice())?;
        check_steps_per_period(integrator.config(), dt, "the hold dt")?;
        let mut x1 = *x;
        self.integrate(integrator, t, t + dt, &mut x1, |_, _| Ok(*tau))?;
        if x1.iter().any(|v| !v.is_finite()) {
            return Err(Error::Numerical(format!(
                "the plant state became non-finite between t = {t} s and {} s",
                t + dt
            )));
        }
        Ok(x1)
    }

    /// Integrates `x` from `t0` to `t1` under the torque `torque(t, x)`
    /// (constant for a zero-order hold, the control law itself for a
    /// continuous one). Inputs are not checked: the callers do.
    #[inline]
    pub(crate) fn integrate<F>(
        &self,
        integrator: &mut Integrator,
        t0: f64,
        t1: f64,
        x: &mut State,
        mut torque: F,
    ) -> Result<()>
    where
        F: FnMut(f64, &State) -> Result<Vector3<f64>>,
    {
        let mut f = |s: f64, state: &State| {
            let tau = torque(s, state)?;
            self.derivative(s, state, &tau)
        };
        integrator.advance(&mut f, t0, t1, x)
    }
}

/// Refuses a hold of `dt` seconds that would take the integrator more than
/// [`MAX_STEPS_PER_ADVANCE`] steps (for Dormand-Prince, at its `max_step`);
/// `what` names `dt` for the message. Computed in floating point, so a step
/// of 1e-300 gives a huge number, not a saturated count.
pub(crate) fn check_steps_per_period(config: &IntegratorConfig, dt: f64, what: &str) -> Result<()> {
    let (key, step) = match *config {
        IntegratorConfig::Rk4 { step } => ("sim.integrator.step", step),
        IntegratorConfig::DormandPrince { max_step, .. } => ("sim.integrator.max_step", max_step),
    };
    let n = (dt / step).ceil();
    if n.is_finite() && n <= MAX_STEPS_PER_ADVANCE {
        return Ok(());
    }
    Err(Error::invalid(
        key,
        format!("{} s", fmt_number(step)),
        format!(
            "gives {} integrator steps in {what} = {} s; at most {}: use a step of at least {} s",
            fmt_number(n),
            fmt_number(dt),
            fmt_number(MAX_STEPS_PER_ADVANCE),
            fmt_number(dt / MAX_STEPS_PER_ADVANCE)
        ),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Mechanism;
    use crate::kinematics::{KNEE_OUT, inverse_kinematics};

    /// The derivative that skips zero friction and disturbance is bit for bit
    /// the one that evaluates them, with and without them.
    #[test]
    fn skipping_zero_friction_and_disturbance_changes_no_bit() {
        let mech = Mechanism::default();
        let q = inverse_kinematics(&mech, &Vector3::new(0.01, -0.02, 0.09), KNEE_OUT).unwrap();
        let qd = Vector3::new(0.3, -0.2, 0.1);
        let x = state_from(&q, &qd);
        let tau = Vector3::new(0.06, -0.05, 0.04);
        let t = 0.37;
        let friction = Friction {
            viscous: [0.01, 0.0, 0.02],
            coulomb: [0.0, 0.003, 0.001],
            ..Friction::default()
        };
        let disturbance = Disturbance {
            constant: [0.001, 0.0, 0.0],
            amplitude: [0.0, 0.002, 0.0],
            frequency: 2.0,
            ..Disturbance::default()
        };
        for (f, d) in [
            (Friction::default(), Disturbance::default()),
            (friction, Disturbance::default()),
            (Friction::default(), disturbance),
            (friction, disturbance),
        ] {
            let plant = Plant::new(FullModel::new(mech.clone()), f, d).unwrap();
            let net = tau + d.torque(t) - f.torque(&qd);
            let qdd = plant.model.forward_dynamics(&q, &qd, &net).unwrap();
            let want = state_from(&qd, &qdd);
            let got = plant.derivative(t, &x, &tau).unwrap();
            assert!(
                got.iter()
                    .zip(&want)
                    .all(|(a, b)| a.to_bits() == b.to_bits()),
                "{got} vs {want}"
            );
        }
        assert!(Friction::default().is_zero() && !friction.is_zero());
        assert!(Disturbance::default().is_zero() && !disturbance.is_zero());
    }
}

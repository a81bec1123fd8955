//! Optional integral action for the computed-torque laws (docs/control.md,
//! "Integral action"): the simpler answer to a constant gravity error such
//! as an unmodelled payload.
//!
//! The outer loop of eq. 27 gains a term `K_I z`, `z = int e dt`:
//!
//! `u = qdd_d + K_D de + K_P e + K_I z`.
//!
//! With an exact estimate and a disturbance `d` constant in joint
//! acceleration, `e'' + K_D e' + K_P e + K_I z = -d`; differentiating,
//! `e''' + K_D e'' + K_P e' + K_I e = 0`, whose characteristic polynomial
//! `s^3 + K_D s^2 + K_P s + K_I` is Hurwitz if and only if
//! `0 < K_I < K_P K_D` (Routh-Hurwitz), and then every equilibrium has
//! `e = 0`: no steady error. At `K_I = K_P K_D` it factors as
//! `(s + K_D)(s^2 + K_P)`, a sustained oscillation at `sqrt(K_P)` rad/s;
//! beyond, it diverges. So a `ki` at or beyond `kp kd` is refused.
//!
//! Anti-windup by conditional integration: with a `torque_limit`, a joint
//! whose command exceeds its limit in the direction its error drives it
//! keeps its integral for that step (integrating would only push further
//! into the limit); the command is recomputed with the held integral.

use nalgebra::Vector3;

use super::{check_per_joint, fmt_vec3};
use crate::error::{Error, Result};

/// The integral term's settings, per joint.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct IntegralAction {
    /// `K_I`, 1/s^3 (0: no integral action, the law of eq. 34 exactly).
    pub ki: Vector3<f64>,
    /// The torque limit of the conditional integration, N m (the actuator's,
    /// `sim.torque_limit` in a scenario); `None`: never frozen.
    pub torque_limit: Option<Vector3<f64>>,
}

impl IntegralAction {
    /// Whether there is an integral term at all.
    pub fn is_active(&self) -> bool {
        self.ki != Vector3::zeros()
    }

    /// `K_I` finite and non-negative and below `K_P K_D` on every joint
    /// (the Routh-Hurwitz bound of the exact closed loop, with the least
    /// gains `kp`, `kd` the law can use), the limit positive.
    pub fn validate(&self, kp: &Vector3<f64>, kd: &Vector3<f64>) -> Result<()> {
        check_per_joint("ki", &self.ki, 0.0, false, "a gain")?;
        for i in 0..3 {
            let bound = kp[i] * kd[i];
            if self.ki[i] >= bound {
                return Err(Error::invalid(
                    "ki",
                    fmt_vec3(&self.ki),
                    format!(
                        "joint {}: with integral action the error obeys e''' + K_D e'' + K_P e' + \
                         K_I e = 0, stable only for K_I < K_P K_D = {bound} (at K_I = K_P K_D it \
                         oscillates at sqrt(K_P) rad/s, beyond it diverges)",
                        i + 1
                    ),
                ));
            }
        }
        if let Some(limit) = &self.torque_limit {
            check_per_joint("torque_limit", limit, 0.0, true, "a torque limit")?;
        }
        Ok(())
    }

    /// The integral after a step with error `e` over `dt` (the rectangle rule
    /// with the current sample, as the PID's), and the command `tau(z)` with
    /// it, after the conditional integration: a joint whose command passes
    /// its limit in the direction of its error keeps `z_old`.
    #[inline]
    pub(crate) fn step(
        &self,
        z_old: &Vector3<f64>,
        e: &Vector3<f64>,
        dt: f64,
        tau: impl Fn(&Vector3<f64>) -> Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let mut z = z_old + e * dt;
        let mut command = tau(&z);
        if let Some(limit) = &self.torque_limit {
            let mut held = false;
            for i in 0..3 {
                // K_I z_i enters u_i, and M^ is positive definite: integrating
                // e_i pushes tau_i towards the sign of e_i.
                if command[i].abs() > limit[i] && e[i] * command[i] > 0.0 {
                    z[i] = z_old[i];
                    held = true;
                }
            }
            if held {
                command = tau(&z);
            }
        }
        (z, command)
    }
}

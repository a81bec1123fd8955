use nalgebra::{Matrix3, Vector3};

use super::forward::{mirror_centre, mirror_rotation};
use super::knee_and_tangent_of;
use super::singularity::{SingularityLimits, check_limits};
use crate::error::{Error, Result, ensure_finite};
use crate::mechanism::Mechanism;

/// The position-level quantities at `q` that the velocity maps and the
/// singularity measures share.
pub(super) struct Configuration {
    /// Platform centre `p`.
    pub p: Vector3<f64>,
    /// `|p|`.
    pub p_norm: f64,
    /// `S_i`.
    pub knees: [Vector3<f64>; 3],
    /// `dS_i/dalpha_i`.
    pub knee_tangents: [Vector3<f64>; 3],
    /// `A`, rows `a_i^T = (p - S_i)^T`.
    pub a: Matrix3<f64>,
    /// Diagonal of `B`, `B_ii = p . dS_i/dalpha_i`.
    pub b: Vector3<f64>,
    /// `adj(A)`, columns `a_2 x a_3`, `a_3 x a_1`, `a_1 x a_2`, so that
    /// `A^{-1} = adj(A) / det A`: cheaper than a general inverse, and `det A`
    /// comes with it.
    pub adj_a: Matrix3<f64>,
    /// `det A = a_1 . (a_2 x a_3)`, m^3.
    pub det_a: f64,
}

impl Configuration {
    /// The configuration at joint angles `q` (one sine and cosine per leg).
    #[inline]
    pub(super) fn at(mech: &Mechanism, q: &Vector3<f64>) -> Result<Self> {
        ensure_finite("q", q.as_slice())?;
        Self::of_finite(mech, q)
    }

    /// [`Configuration::at`] for a `q` known to be finite.
    #[inline(always)]
    pub(super) fn of_finite(mech: &Mechanism, q: &Vector3<f64>) -> Result<Self> {
        let l = mech.link_length();
        let legs = mech.legs();
        // The three sines and cosines first, one call after another: a call
        // saves no vector register, so what is live across it is stored and
        // reloaded, and here nothing is yet.
        let trig = [q[0].sin_cos(), q[1].sin_cos(), q[2].sin_cos()];
        let mut knees = [Vector3::zeros(); 3];
        let mut knee_tangents = [Vector3::zeros(); 3];
        for i in 0..3 {
            (knees[i], knee_tangents[i]) = knee_and_tangent_of(&legs[i], l, trig[i]);
        }
        let (p, p_norm) = mirror_centre(mech, q, &knees)?;
        let rows = knees.map(|s| p - s);
        let adj_a = adjugate_of_rows(&rows);
        Ok(Configuration {
            p,
            p_norm,
            knees,
            knee_tangents,
            a: Matrix3::from_rows(&rows.map(|r| r.transpose())),
            b: Vector3::from_fn(|i, _| p.dot(&knee_tangents[i])),
            det_a: rows[0].dot(&adj_a.column(0)),
            adj_a,
        })
    }

    /// `|a_1| |a_2| |a_3|`, the scale of `det A`.
    #[inline(always)]
    pub(super) fn leg_direction_scale(&self) -> f64 {
        (self.a.row(0).norm_squared() * self.a.row(1).norm_squared() * self.a.row(2).norm_squared())
            .sqrt()
    }
}

/// Everything the kinematics knows at a state `(q, qd)`: positions, the velocity
/// maps and the velocity-product (bias) accelerations. The dynamics reads it.
///
/// Computed in closed form by [`KinematicsData::compute`]; the position comes
/// from the forward kinematics, so a state is all that is needed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KinematicsData {
    /// Joint angles `q`, rad.
    pub q: Vector3<f64>,
    /// Joint rates `dq/dt`, rad/s.
    pub qd: Vector3<f64>,
    /// Platform centre `p = O_D`, m.
    pub p: Vector3<f64>,
    /// `R_D`, platform frame to base frame.
    pub rotation: Matrix3<f64>,
    /// Mirror-plane normal `n = p / |p|`.
    pub n: Vector3<f64>,
    /// `|p|`.
    pub p_norm: f64,
    /// Spherical joints `S_i`.
    pub knees: [Vector3<f64>; 3],
    /// `dS_i/dalpha_i`.
    pub knee_tangents: [Vector3<f64>; 3],
    /// `A`, rows `(p - S_i)^T`.
    pub a: Matrix3<f64>,
    /// Diagonal of `B`, `B_ii = p . dS_i/dalpha_i`.
    pub b: Vector3<f64>,
    /// `J = A^{-1} B`, `dp/dt = J dq/dt` (eq. 22, exact for `R = r`).
    pub jacobian: Matrix3<f64>,
    /// `dp/dt`.
    pub p_dot: Vector3<f64>,
    /// `dJ/dt dq/dt`: the platform acceleration when `qdd = 0` (from eq. 12).
    pub jacobian_dot_qd: Vector3<f64>,
    /// `J_w`, `omega = J_w dq/dt`; `J_w = (2 / |p|) [n]x J` from `omega = 2 n x dn/dt`.
    pub omega_jacobian: Matrix3<f64>,
    /// Platform angular velocity `omega`, rad/s.
    pub omega: Vector3<f64>,
    /// `dJ_w/dt dq/dt`: the platform angular acceleration when `qdd = 0`.
    pub omega_jacobian_dot_qd: Vector3<f64>,
}

/// `adj(A)` from the rows `p - S_i` of `A`, as columns of cross products.
#[inline(always)]
fn adjugate_of_rows(rows: &[Vector3<f64>; 3]) -> Matrix3<f64> {
    Matrix3::from_columns(&[
        rows[1].cross(&rows[2]),
        rows[2].cross(&rows[0]),
        rows[0].cross(&rows[1]),
    ])
}

/// `dJ/dt qd` and `dJ_w/dt qd` at the configuration of the platform centre
/// `p` (its norm `p_norm`), the knees and their tangents, and `A^{-1}`, for
/// the joint rates `qd` and the platform's velocities `p_dot`, `omega`
/// they give. Rates far beyond any machine's (their products overflow) are
/// refused rather than handed out as infinities.
#[inline(always)]
fn velocity_products(
    mech: &Mechanism,
    p: &Vector3<f64>,
    p_norm: f64,
    (knees, knee_tangents): (&[Vector3<f64>; 3], &[Vector3<f64>; 3]),
    a_inv: &Matrix3<f64>,
    (qd, p_dot, omega): (&Vector3<f64>, &Vector3<f64>, &Vector3<f64>),
) -> Result<(Vector3<f64>, Vector3<f64>)> {
    let legs = mech.legs();
    // Differentiating (p - S_i) . dp = B_ii dalpha_i once more:
    // (p - S_i) . ddp = B_ii ddalpha_i + h_i, with
    // h_i = 2 dalpha_i dp . dS_i + dalpha_i^2 p . d2S_i - |dp|^2 and d2S_i = -(S_i - B_i).
    let pd2 = p_dot.norm_squared();
    let h = Vector3::from_fn(|i, _| {
        let w = qd[i];
        let d2s = legs[i].base_joint - knees[i];
        2.0 * w * p_dot.dot(&knee_tangents[i]) + w * w * p.dot(&d2s) - pd2
    });
    let jacobian_dot_qd = a_inv * h;
    // d/dt[(2/|p|) n x dp] with qdd = 0: (2/|p|) n x (dJ qd) - (2 d|p|/dt / |p|) omega.
    let n = p / p_norm;
    let p_norm_dot = n.dot(p_dot);
    let omega_jacobian_dot_qd =
        (2.0 / p_norm) * n.cross(&jacobian_dot_qd) - (2.0 * p_norm_dot / p_norm) * omega;
    if !(jacobian_dot_qd.iter().chain(omega_jacobian_dot_qd.iter())).all(|v| v.is_finite()) {
        return Err(Error::Numerical(format!(
            "the joint rates qd = [{:e}, {:e}, {:e}] rad/s are too large: the velocity products overflow",
            qd[0], qd[1], qd[2]
        )));
    }
    Ok((jacobian_dot_qd, omega_jacobian_dot_qd))
}

impl KinematicsData {
    /// The kinematics at `(q, qd)`, checked against the default singularity limits.
    pub fn compute(mech: &Mechanism, q: &Vector3<f64>, qd: &Vector3<f64>) -> Result<Self> {
        Self::compute_with_limits(mech, q, qd, &SingularityLimits::default())
    }

    /// The kinematics at `(q, qd)`; a configuration closer to a singularity than
    /// `limits` allow is an error naming the measure that failed.
    pub fn compute_with_limits(
        mech: &Mechanism,
        q: &Vector3<f64>,
        qd: &Vector3<f64>,
        limits: &SingularityLimits,
    ) -> Result<Self> {
        ensure_finite("qd", qd.as_slice())?;
        let c = Configuration::at(mech, q)?;
        check_limits(mech, &c, limits)?;
        let Configuration {
            p,
            p_norm,
            knees,
            knee_tangents,
            a,
            b,
            adj_a,
            det_a,
        } = c;
        if det_a == 0.0 {
            // Only with a limit of 0 on det A does a singular A get this far.
            return Err(Error::Numerical("A is not invertible (det A = 0)".into()));
        }
        let a_inv = adj_a * (1.0 / det_a);
        // A^{-1} B scales the columns of A^{-1}.
        let jacobian = Matrix3::from_fn(|i, j| a_inv[(i, j)] * b[j]);
        let p_dot = jacobian * qd;
        let n = p / p_norm;
        let omega_jacobian = Matrix3::from_columns(&[
            n.cross(&jacobian.column(0)),
            n.cross(&jacobian.column(1)),
            n.cross(&jacobian.column(2)),
        ]) * (2.0 / p_norm);
        let omega = omega_jacobian * qd;
        let (jacobian_dot_qd, omega_jacobian_dot_qd) = velocity_products(
            mech,
            &p,
            p_norm,
            (&knees, &knee_tangents),
            &a_inv,
            (qd, &p_dot, &omega),
        )?;
        Ok(KinematicsData {
            q: *q,
            qd: *qd,
            p,
            rotation: mirror_rotation(&n),
            n,
            p_norm,
            knees,
            knee_tangents,
            a,
            b,
            jacobian,
            p_dot,
            jacobian_dot_qd,
            omega_jacobian,
            omega,
            omega_jacobian_dot_qd,
        })
    }

    /// `dJ/dt qd` at this configuration for the rates `qd` (those it was
    /// computed at or any others): the value, and the errors, of
    /// `KinematicsData::compute(mech, &self.q, qd)?.jacobian_dot_qd`, bit
    /// for bit (the same operations, the overflow check included), without
    /// the position-level work that `q` alone decides. What the joint image
    /// of a task-space point needs once `qd` is solved from `J`.
    pub fn jacobian_dot_qd_at(&self, mech: &Mechanism, qd: &Vector3<f64>) -> Result<Vector3<f64>> {
        ensure_finite("qd", qd.as_slice())?;
        let rows = self.knees.map(|s| self.p - s);
        let adj_a = adjugate_of_rows(&rows);
        let a_inv = adj_a * (1.0 / rows[0].dot(&adj_a.column(0)));
        let (p_dot, omega) = (self.jacobian * qd, self.omega_jacobian * qd);
        let (jacobian_dot_qd, _) = velocity_products(
            mech,
            &self.p,
            self.p_norm,
            (&self.knees, &self.knee_tangents),
            &a_inv,
            (qd, &p_dot, &omega),
        )?;
        Ok(jacobian_dot_qd)
    }

    /// Platform acceleration for joint accelerations `qdd`: `J qdd + dJ/dt qd` (eq. 12).
    pub fn platform_acceleration(&self, qdd: &Vector3<f64>) -> Vector3<f64> {
        self.jacobian * qdd + self.jacobian_dot_qd
    }

    /// Platform angular acceleration for joint accelerations `qdd`.
    pub fn angular_acceleration(&self, qdd: &Vector3<f64>) -> Vector3<f64> {
        self.omega_jacobian * qdd + self.omega_jacobian_dot_qd
    }
}

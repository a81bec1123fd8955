//! The lean velocity-level kinematics of one integrator stage.

use nalgebra::{Matrix3, Vector3};

use super::differential::{Configuration, KinematicsData};
use super::singularity::{SingularityLimits, check_limits};
use crate::error::{Error, Result, ensure_finite};
use crate::mechanism::Mechanism;

/// The part of [`KinematicsData`] that the dynamics reads at a state
/// `(q, qd)`: what one stage of an integrator needs, nothing more.
///
/// [`Motion::compute`] gives the same values as [`KinematicsData::compute`]
/// (equal to rounding: the test suite holds them to 1e-13 relative) in less
/// time, because it skips what the dynamics does not read (`R_D`, `J_w` as a
/// matrix, `A`, `dp/dt`) and reaches `omega` and `dJ_w/dt qd` from `n x dp/dt`
/// and `n x (dJ/dt qd)` directly, without `J_w`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Motion {
    /// Joint rates `dq/dt`, rad/s.
    pub qd: Vector3<f64>,
    /// Platform centre `p`, m.
    pub p: Vector3<f64>,
    /// `|p|`.
    pub p_norm: f64,
    /// Mirror-plane normal `n = p / |p|`.
    pub n: Vector3<f64>,
    /// Spherical joints `S_i`.
    pub knees: [Vector3<f64>; 3],
    /// `dS_i/dalpha_i`.
    pub knee_tangents: [Vector3<f64>; 3],
    /// `J = A^{-1} B` (eq. 22).
    pub jacobian: Matrix3<f64>,
    /// `dJ/dt dq/dt`.
    pub jacobian_dot_qd: Vector3<f64>,
    /// Platform angular velocity `omega`, rad/s.
    pub omega: Vector3<f64>,
    /// `dJ_w/dt dq/dt`.
    pub omega_jacobian_dot_qd: Vector3<f64>,
}

impl Motion {
    /// The motion at `(q, qd)`, checked against the default singularity limits;
    /// the same errors as [`KinematicsData::compute`].
    ///
    /// Every check is made on the same numbers, by the same formulas, as
    /// [`KinematicsData::compute`] makes it, so the decisions are the same to
    /// the bit; only the message is left to a cold path, which runs the checks
    /// again in their order and says which one failed.
    #[inline(always)]
    pub fn compute(mech: &Mechanism, q: &Vector3<f64>, qd: &Vector3<f64>) -> Result<Self> {
        match Self::unless_refused(mech, q, qd) {
            Some(m) => Ok(m),
            None => Self::compute_checked(mech, q, qd),
        }
    }

    /// The motion, or `None` where [`Motion::compute`] fails (then
    /// [`Motion::compute`] says why). For a caller that takes the two outcomes
    /// apart, so that the motion is not moved from one to a shared place.
    #[inline(always)]
    pub(crate) fn unless_refused(
        mech: &Mechanism,
        q: &Vector3<f64>,
        qd: &Vector3<f64>,
    ) -> Option<Self> {
        if !(all_finite(q) && all_finite(qd)) {
            return None;
        }
        let c = Configuration::of_finite(mech, q).ok()?;
        check_limits(mech, &c, &SingularityLimits::default()).ok()?;
        if c.det_a == 0.0 {
            return None;
        }
        let m = Self::from_configuration(mech, &c, qd);
        overflow_free(&m).then_some(m)
    }

    /// [`Motion::compute`] with each check in turn and its error.
    #[cold]
    #[inline(never)]
    pub(crate) fn compute_checked(
        mech: &Mechanism,
        q: &Vector3<f64>,
        qd: &Vector3<f64>,
    ) -> Result<Self> {
        ensure_finite("qd", qd.as_slice())?;
        let c = Configuration::at(mech, q)?;
        check_limits(mech, &c, &SingularityLimits::default())?;
        if c.det_a == 0.0 {
            return Err(Error::Numerical("A is not invertible (det A = 0)".into()));
        }
        let m = Self::from_configuration(mech, &c, qd);
        if !overflow_free(&m) {
            return Err(overflow_error(qd));
        }
        Ok(m)
    }

    /// The velocity maps of a checked configuration (`det A != 0`).
    #[inline(always)]
    fn from_configuration(mech: &Mechanism, c: &Configuration, qd: &Vector3<f64>) -> Self {
        let inv_det = 1.0 / c.det_a;
        let (p, b, adj) = (&c.p, &c.b, &c.adj_a);
        // J = adj(A) B / det A: B is diagonal, so it scales the columns.
        let col = |j: usize| adj.column(j) * (b[j] * inv_det);
        let jacobian = Matrix3::from_columns(&[col(0), col(1), col(2)]);
        let p_dot = jacobian * qd;
        // The bias of (p - S_i) . ddp = B_ii ddalpha_i + h_i (see KinematicsData::compute).
        let pd2 = p_dot.norm_squared();
        let legs = mech.legs();
        let h = Vector3::from_fn(|i, _| {
            let w = qd[i];
            let d2s = legs[i].base_joint - c.knees[i];
            2.0 * w * p_dot.dot(&c.knee_tangents[i]) + w * w * p.dot(&d2s) - pd2
        });
        let jacobian_dot_qd = adj * (h * inv_det);
        let inv_p = 1.0 / c.p_norm;
        let n = p * inv_p;
        // omega = (2/|p|) n x dp/dt, and its rate at qdd = 0.
        let two_over_p = 2.0 * inv_p;
        let omega = n.cross(&p_dot) * two_over_p;
        let p_norm_dot = n.dot(&p_dot);
        let omega_jacobian_dot_qd =
            n.cross(&jacobian_dot_qd) * two_over_p - omega * (two_over_p * p_norm_dot);
        Motion {
            qd: *qd,
            p: *p,
            p_norm: c.p_norm,
            n,
            knees: c.knees,
            knee_tangents: c.knee_tangents,
            jacobian,
            jacobian_dot_qd,
            omega,
            omega_jacobian_dot_qd,
        }
    }
}

/// The error for rates whose velocity products overflow.
#[cold]
#[inline(never)]
fn overflow_error(qd: &Vector3<f64>) -> Error {
    Error::Numerical(format!(
        "the joint rates qd = [{:e}, {:e}, {:e}] rad/s are too large: the velocity products overflow",
        qd[0], qd[1], qd[2]
    ))
}

/// `true` when the three components are finite: `x - x` is 0 for a finite
/// `x` and NaN for an infinite or NaN one, and a sum holding a NaN is NaN.
/// The decision of `is_finite` on each, in fewer instructions and no branch.
#[inline(always)]
#[allow(
    clippy::eq_op,
    reason = "x - x is the test: 0 when finite, NaN otherwise"
)]
pub(crate) fn all_finite(v: &Vector3<f64>) -> bool {
    (v.x - v.x) + (v.y - v.y) + (v.z - v.z) == 0.0
}

/// Rates far beyond any machine's overflow `|dp|^2` are refused rather than
/// handed out as infinities: `dJ/dt qd` and `dJ_w/dt qd` must be finite.
#[inline(always)]
fn overflow_free(m: &Motion) -> bool {
    all_finite(&m.jacobian_dot_qd) && all_finite(&m.omega_jacobian_dot_qd)
}

impl From<&KinematicsData> for Motion {
    fn from(k: &KinematicsData) -> Self {
        Motion {
            qd: k.qd,
            p: k.p,
            p_norm: k.p_norm,
            n: k.n,
            knees: k.knees,
            knee_tangents: k.knee_tangents,
            jacobian: k.jacobian,
            jacobian_dot_qd: k.jacobian_dot_qd,
            omega: k.omega,
            omega_jacobian_dot_qd: k.omega_jacobian_dot_qd,
        }
    }
}

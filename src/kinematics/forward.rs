use nalgebra::{Matrix3, Vector3};

use super::knee_and_tangent;
use crate::error::{Error, Result, ensure_finite};
use crate::mechanism::Mechanism;

/// A platform pose: centre `p = O_D` and rotation `R_D` (platform frame to base frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    pub position: Vector3<f64>,
    pub rotation: Matrix3<f64>,
}

/// The three spherical joints `S_i(alpha_i)`.
pub fn spherical_joints(mech: &Mechanism, q: &Vector3<f64>) -> [Vector3<f64>; 3] {
    let l = mech.link_length();
    let legs = mech.legs();
    std::array::from_fn(|i| knee_and_tangent(&legs[i], l, q[i]).0)
}

/// `R_D = (I - 2 n n^T) diag(1, 1, -1)` with `n = p / |p|`: the platform is the
/// mirror image of the base through the plane that bisects `O_B O_D`
/// (docs/model.md section 1).
pub fn platform_rotation(p: &Vector3<f64>) -> Matrix3<f64> {
    mirror_rotation(&(p / p.norm()))
}

/// [`platform_rotation`] from the unit mirror normal `n`.
pub(super) fn mirror_rotation(n: &Vector3<f64>) -> Matrix3<f64> {
    let mut r = Matrix3::identity() - 2.0 * n * n.transpose();
    r.column_mut(2).neg_mut();
    r
}

/// Forward kinematics in closed form (docs/model.md sections 2-3): the three mirror
/// conditions `2 p . S_i = |p|^2` give `p = t m` with
/// `m = (S_1 - S_2) x (S_1 - S_3)` and `t = 2 (m . S_1) / |m|^2`.
///
/// Degenerate (an error) when the spherical joints are collinear (`m = 0`) or
/// the solution is the base centre (`p = 0`).
pub fn forward_kinematics(mech: &Mechanism, q: &Vector3<f64>) -> Result<Pose> {
    ensure_finite("q", q.as_slice())?;
    let (p, p_norm) = mirror_centre(mech, q, &spherical_joints(mech, q))?;
    Ok(Pose {
        position: p,
        rotation: mirror_rotation(&(p / p_norm)),
    })
}

/// The platform centre `p` of the mirror family through the spherical joints
/// `s` (those at joint angles `q`, which the error messages name), and `|p|`.
#[inline(always)]
pub(super) fn mirror_centre(
    mech: &Mechanism,
    q: &Vector3<f64>,
    s: &[Vector3<f64>; 3],
) -> Result<(Vector3<f64>, f64)> {
    let m = (s[0] - s[1]).cross(&(s[0] - s[2]));
    let scale = mech.link_length().powi(2).max(mech.radius().powi(2));
    let m2 = m.norm_squared();
    if m2 <= (1e-12 * scale).powi(2) {
        return Err(degenerate(q, "the spherical joints are collinear"));
    }
    let p = (2.0 * m.dot(&s[0]) / m2) * m;
    let p_norm = p.norm();
    if p_norm <= 1e-12 * mech.link_length() {
        return Err(degenerate(
            q,
            "the mirror plane passes through the base centre (p = 0)",
        ));
    }
    Ok((p, p_norm))
}

/// The error of a degenerate forward kinematics at `q`, out of the hot path.
#[cold]
#[inline(never)]
fn degenerate(q: &Vector3<f64>, what: &str) -> Error {
    Error::Degenerate(format!(
        "forward kinematics at q = [{:.6}, {:.6}, {:.6}] rad: {what}",
        q[0], q[1], q[2]
    ))
}

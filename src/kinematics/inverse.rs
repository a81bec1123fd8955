use nalgebra::Vector3;

use super::{KneeMode, WorkingMode, wrap_angle};
use crate::error::{Error, Result, ensure_finite};
use crate::mechanism::Mechanism;

/// Inverse kinematics of one leg: the angle `alpha_i` that puts the platform
/// centre at `p` (docs/model.md sections 2-3).
///
/// The mirror condition `2 p . S_i = |p|^2` becomes
/// `a cos(alpha) + b sin(alpha) = c` with `a = 2 l (p . u_i)`, `b = 2 l p_z`,
/// `c = |p|^2 - 2 R (p . u_i)`; the leg reaches `p` iff `|c| <= hypot(a, b)`.
pub fn leg_angle(mech: &Mechanism, leg: usize, p: &Vector3<f64>, mode: KneeMode) -> Result<f64> {
    let lg = &mech.legs()[leg];
    let l = mech.link_length();
    let radius = mech.radius();
    // 2 p . S_i = |p|^2 gives |p| <= 2 |S_i| <= 2 (R + l): beyond, no leg reaches p.
    let reach = 2.0 * (radius + l);
    if p.amax() > 1e6 * reach {
        // So far out that the squares below could overflow: the bound is the distance.
        return Err(unreachable(p, leg, scaled_norm(p) - reach));
    }
    let pu = p.dot(&lg.radial);
    let a = 2.0 * l * pu;
    let b = 2.0 * l * p.z;
    let c = p.norm_squared() - 2.0 * radius * pu;
    let h = a.hypot(b);
    let excess = c.abs() - h;
    if excess > 0.0 || h == 0.0 {
        // First-order distance to the boundary |c| = h: excess / |grad(|c| - h)|,
        // and never less than the distance to the sphere of radius 2 (R + l).
        let grad_c = (2.0 * p - 2.0 * radius * lg.radial) * c.signum();
        let grad_h = if h > 0.0 {
            (a * 2.0 * l * lg.radial + b * 2.0 * l * Vector3::z()) / h
        } else {
            Vector3::zeros()
        };
        let g = (grad_c - grad_h).norm();
        let first_order = if g > 0.0 {
            excess.max(0.0) / g
        } else {
            f64::INFINITY
        };
        return Err(unreachable(p, leg, first_order.max(p.norm() - reach)));
    }
    let base = b.atan2(a);
    let spread = (c / h).clamp(-1.0, 1.0).acos();
    let alpha = match mode {
        KneeMode::Out => base - spread,
        KneeMode::In => base + spread,
    };
    Ok(wrap_angle(alpha))
}

/// Inverse kinematics: joint angles `q = [alpha_1, alpha_2, alpha_3]` in
/// `(-pi, pi]` for the platform centre `p`, leg by leg in the given working mode.
///
/// An unreachable point is an error that names the first leg that cannot
/// reach it and estimates by how far.
pub fn inverse_kinematics(
    mech: &Mechanism,
    p: &Vector3<f64>,
    mode: WorkingMode,
) -> Result<Vector3<f64>> {
    ensure_finite("p", p.as_slice())?;
    if p.norm() == 0.0 {
        return Err(Error::Degenerate(
            "p = [0, 0, 0] is the base centre: the mirror plane of the spheroid wrist is undefined there"
                .into(),
        ));
    }
    Ok(Vector3::new(
        leg_angle(mech, 0, p, mode[0])?,
        leg_angle(mech, 1, p, mode[1])?,
        leg_angle(mech, 2, p, mode[2])?,
    ))
}

/// `|p|` without intermediate overflow (and at most `f64::MAX`) for any finite `p`.
fn scaled_norm(p: &Vector3<f64>) -> f64 {
    let scale = p.amax();
    if scale == 0.0 {
        0.0
    } else {
        (scale * (p / scale).norm()).min(f64::MAX)
    }
}

/// The error for a point that leg `leg` (from 0) cannot reach, `distance` m beyond it.
fn unreachable(p: &Vector3<f64>, leg: usize, distance: f64) -> Error {
    // Fixed notation where it reads well, scientific for absurd points.
    let point = if p.amax() < 1e4 {
        format!("[{:.6}, {:.6}, {:.6}] m", p.x, p.y, p.z)
    } else {
        format!("[{:.6e}, {:.6e}, {:.6e}] m", p.x, p.y, p.z)
    };
    Error::Unreachable {
        point,
        leg: leg + 1,
        distance,
    }
}

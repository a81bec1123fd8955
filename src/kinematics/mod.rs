//! Exact closed-form kinematics of the spheroid wrist (docs/model.md sections 2-3):
//! inverse and forward position, the velocity and acceleration maps, the
//! platform's rotation and angular velocity, singularity measures and the
//! reachable workspace. Everything here runs on fixed-size nalgebra types and
//! allocates nothing, except the workspace sampler.

mod differential;
mod forward;
mod inverse;
mod motion;
mod singularity;
pub mod workspace;

pub use differential::KinematicsData;
pub use forward::{Pose, forward_kinematics, platform_rotation, spherical_joints};
pub use inverse::{inverse_kinematics, leg_angle};
pub use motion::Motion;
pub(crate) use motion::all_finite;
pub use singularity::{
    SingularityLimits, SingularityMeasures, WARN_SINGULARITY, singularity_measures,
};

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::mechanism::Leg;

/// Working mode of one leg: where the knee (the spherical joint) sits.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum KneeMode {
    /// The prototype's mode: `alpha = atan2(b, a) - acos(c / hypot(a, b))`,
    /// exactly the branch with `p . dS_i/dalpha_i > 0`.
    #[default]
    Out,
    /// The other branch, `alpha = atan2(b, a) + acos(c / hypot(a, b))`.
    In,
}

/// The working mode of all three legs.
pub type WorkingMode = [KneeMode; 3];

/// All legs knee out, the prototype's working mode.
pub const KNEE_OUT: WorkingMode = [KneeMode::Out; 3];

/// `S_i(alpha)` and `dS_i/dalpha_i = l (-sin alpha u_i + cos alpha z)` of one
/// leg (docs/model.md section 1; the tangent is eq. 20 with its signs corrected,
/// erratum 5), from one sine and cosine.
#[inline(always)]
pub(crate) fn knee_and_tangent(leg: &Leg, l: f64, alpha: f64) -> (Vector3<f64>, Vector3<f64>) {
    knee_and_tangent_of(leg, l, alpha.sin_cos())
}

/// [`knee_and_tangent`] from `(sin alpha, cos alpha)`.
#[inline(always)]
pub(crate) fn knee_and_tangent_of(
    leg: &Leg,
    l: f64,
    (s, c): (f64, f64),
) -> (Vector3<f64>, Vector3<f64>) {
    let (ux, uy) = (leg.radial.x, leg.radial.y);
    (
        leg.base_joint + l * Vector3::new(c * ux, c * uy, s),
        l * Vector3::new(-s * ux, -s * uy, c),
    )
}

/// Wraps an angle into `(-pi, pi]`.
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    let mut x = a % TAU;
    if x <= -PI {
        x += TAU;
    } else if x > PI {
        x -= TAU;
    }
    x
}

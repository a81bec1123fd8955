//! The lumped model written as linear in its physical parameters,
//! `tau = Y(q, qd, qr_d, qr_dd) theta` (docs/control.md, "Adaptive computed
//! torque"): what an adaptive controller estimates online.
//!
//! The lumped model (eq. 1-14 with the errata) is a sum of bodies whose
//! energies are linear in a few constants:
//!
//! - each rotor with its master link and half of its driven link, turning
//!   about the fixed base axis: the joint inertia `J_i` of eq. 3 and the
//!   gravity moment `m_i l_c` of eq. 2 and 9;
//! - the platform with the other halves of the driven links and whatever it
//!   carries, one rigid body at `O_D`: its mass `m`, its first moment
//!   `h = m c` and its inertia `I_O` about `O_D`, both in platform axes
//!   (the standard ten inertial parameters of a rigid body). The paper's
//!   lumping has `m = m_j`, `h = 0`, `I_O = J_0` (eq. 6); a payload of mass
//!   `m_p` at `c` with inertia `I_c` about its centre adds `m_p`, `m_p c` and
//!   `I_c + m_p (|c|^2 1 - c c^T)` (the parallel-axis theorem).
//!
//! Slotine and Li's law needs `M qr_dd + C qr_d + g` with a `C` for which
//! `dM/dt - 2 C` is skew symmetric. The velocity products of a Lagrangian
//! system are the quadratic form `c(qd)_i = Gamma_ijk qd_j qd_k` of the
//! Christoffel symbols, which are symmetric in `j, k`; their matrix
//! `C_ij = Gamma_ijk qd_k` therefore gives `C(qd) qr = B(qd, qr)`, the
//! symmetric bilinear form of `c`, which polarisation recovers exactly:
//! `C(qd) qr = (c(qd + qr) - c(qd - qr)) / 4`. So the regressor needs only
//! the kinematics at the two rates `qd +- qr_d`, and it is the
//! energy-consistent lumped model ([`super::LumpedVariant::Consistent`]):
//! the paper's `c` of eq. 14 is not a Lagrangian system's and has no such `C`.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

use crate::error::Result;
use crate::kinematics::KinematicsData;
use crate::mechanism::{Mechanism, Payload};

/// Number of lumped parameters.
pub const N_PARAMETERS: usize = 12;

/// `Y`, 3 x [`N_PARAMETERS`].
pub type Regressor = SMatrix<f64, 3, N_PARAMETERS>;

/// The parameter vector `theta`, in the order of [`PARAMETER_NAMES`].
pub type ParameterVector = SVector<f64, N_PARAMETERS>;

/// Names of the parameters (as they appear in logs and scenario files), with
/// their units.
pub const PARAMETER_NAMES: [(&str, &str); N_PARAMETERS] = [
    ("joint_inertia", "kg m^2"),
    ("master_moment", "kg m"),
    ("platform_mass", "kg"),
    ("first_moment_x", "kg m"),
    ("first_moment_y", "kg m"),
    ("first_moment_z", "kg m"),
    ("inertia_xx", "kg m^2"),
    ("inertia_yy", "kg m^2"),
    ("inertia_zz", "kg m^2"),
    ("inertia_xy", "kg m^2"),
    ("inertia_xz", "kg m^2"),
    ("inertia_yz", "kg m^2"),
];

/// The lumped parameters of one machine: `theta` with its meaning.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LumpedParameters {
    /// `J_i`, eq. 3: rotor, master link and half of the driven link about
    /// the base axis, kg m^2.
    pub joint_inertia: f64,
    /// `m_i l_c`, eq. 2 and 9, kg m.
    pub master_moment: f64,
    /// Mass of the platform body (`m_j` of eq. 14, plus any payload), kg.
    pub platform_mass: f64,
    /// First moment `h = m c` of the platform body about `O_D`, platform axes, kg m.
    pub first_moment: Vector3<f64>,
    /// Inertia of the platform body about `O_D`, platform axes, kg m^2.
    pub inertia: Matrix3<f64>,
}

impl LumpedParameters {
    /// The paper's lumping of `mech` (eq. 2, 3, 6 and 14), any payload of
    /// `mech` left out: what the controller's nominal estimate knows.
    pub fn of_mechanism(mech: &Mechanism) -> Self {
        let p = mech.params();
        let l = mech.link_length();
        let r = mech.radius();
        let (ma, ms, mm) = (p.master_mass, p.driven_mass, p.platform_mass);
        // The same expressions as `LumpedModel::with_variant`.
        let l_c = (ma + ms) / (2.0 * ma + ms) * l;
        let m_i = ma + ms / 2.0;
        let jxx = mm * r * r / 2.0 + 3.0 * ms * r * r / 4.0;
        let jzz = mm * r * r + 3.0 * ms * r * r / 2.0;
        LumpedParameters {
            joint_inertia: p.motor_inertia
                + mech.master_link_inertia()
                + ma * l * l / 4.0
                + ms * l * l / 2.0,
            master_moment: m_i * l_c,
            platform_mass: mm + 1.5 * ms,
            first_moment: Vector3::zeros(),
            inertia: Matrix3::from_diagonal(&Vector3::new(jxx, jxx, jzz)),
        }
    }

    /// The same with `payload` carried by the platform (parallel-axis theorem).
    pub fn with_payload(mut self, payload: &Payload) -> Self {
        let c = payload.offset;
        self.platform_mass += payload.mass;
        self.first_moment += payload.mass * c;
        self.inertia += payload.inertia
            + payload.mass * (Matrix3::identity() * c.norm_squared() - c * c.transpose());
        self
    }

    /// `theta` in the order of [`PARAMETER_NAMES`].
    pub fn to_vector(&self) -> ParameterVector {
        let h = &self.first_moment;
        let i = &self.inertia;
        ParameterVector::from_column_slice(&[
            self.joint_inertia,
            self.master_moment,
            self.platform_mass,
            h.x,
            h.y,
            h.z,
            i[(0, 0)],
            i[(1, 1)],
            i[(2, 2)],
            i[(0, 1)],
            i[(0, 2)],
            i[(1, 2)],
        ])
    }

    /// The parameters of a vector `theta` (the inertia symmetric by construction).
    pub fn from_vector(theta: &ParameterVector) -> Self {
        let t = theta;
        LumpedParameters {
            joint_inertia: t[0],
            master_moment: t[1],
            platform_mass: t[2],
            first_moment: Vector3::new(t[3], t[4], t[5]),
            inertia: Matrix3::new(t[6], t[9], t[10], t[9], t[7], t[11], t[10], t[11], t[8]),
        }
    }
}

/// The platform body's contribution: the columns 2..12 of `Y` for a body
/// whose origin accelerates at `acc` (gravity included by the caller as
/// `acc + g z`), turns at `omega` with angular acceleration `alpha`, seen
/// through the Jacobians of `k`. Newton-Euler about `O_D`:
/// `f = m acc + alpha x w + omega x (omega x w)`,
/// `n = I_w alpha + omega x I_w omega + w x acc`, `tau = J^T f + J_w^T n`,
/// with `w = R h` and `I_w = R I_O R^T`: linear in `m`, `h` and `I_O`.
#[inline]
fn body_columns(
    y: &mut Regressor,
    k: &KinematicsData,
    acc: &Vector3<f64>,
    alpha: &Vector3<f64>,
    omega: &Vector3<f64>,
    scale: f64,
) {
    let jt = k.jacobian.transpose();
    let jwt = k.omega_jacobian.transpose();
    let r = &k.rotation;
    let cols = [
        r.column(0).into_owned(),
        r.column(1).into_owned(),
        r.column(2).into_owned(),
    ];
    let add = |y: &mut Regressor, col: usize, v: Vector3<f64>| {
        let mut c = y.column_mut(col);
        c += scale * v;
    };
    add(y, 2, jt * acc);
    for (j, w) in cols.iter().enumerate() {
        let f = alpha.cross(w) + omega.cross(&omega.cross(w));
        let n = w.cross(acc);
        add(y, 3 + j, jt * f + jwt * n);
    }
    // Inertia about O_D: I_w = sum over the basis E of R E R^T.
    let dots_a = [cols[0].dot(alpha), cols[1].dot(alpha), cols[2].dot(alpha)];
    let dots_w = [cols[0].dot(omega), cols[1].dot(omega), cols[2].dot(omega)];
    for j in 0..3 {
        // E = e_j e_j^T: I_w x = r_j (r_j . x).
        let n = cols[j] * dots_a[j] + omega.cross(&(cols[j] * dots_w[j]));
        add(y, 6 + j, jwt * n);
    }
    for (col, (a, b)) in [(9, (0, 1)), (10, (0, 2)), (11, (1, 2))] {
        // E = e_a e_b^T + e_b e_a^T: I_w x = r_a (r_b . x) + r_b (r_a . x).
        let iw_alpha = cols[a] * dots_a[b] + cols[b] * dots_a[a];
        let iw_omega = cols[a] * dots_w[b] + cols[b] * dots_w[a];
        add(y, col, jwt * (iw_alpha + omega.cross(&iw_omega)));
    }
}

/// The velocity-product part `Y_c(k)` of the regressor at the rates of `k`:
/// `Y_c theta = c(q, qd)` (no acceleration, no gravity).
#[inline]
fn velocity_columns(y: &mut Regressor, k: &KinematicsData, scale: f64) {
    body_columns(
        y,
        k,
        &k.jacobian_dot_qd,
        &k.omega_jacobian_dot_qd,
        &k.omega,
        scale,
    );
}

/// The inertial and gravity part at the configuration of `k`:
/// `Y theta = M(q) qdd + g(q)`.
#[inline]
fn acceleration_and_gravity_columns(
    y: &mut Regressor,
    k: &KinematicsData,
    qdd: &Vector3<f64>,
    gravity: f64,
) {
    for i in 0..3 {
        y[(i, 0)] += qdd[i];
        y[(i, 1)] += gravity * k.q[i].cos();
    }
    let acc = k.jacobian * qdd + Vector3::new(0.0, 0.0, gravity);
    let alpha = k.omega_jacobian * qdd;
    body_columns(y, k, &acc, &alpha, &Vector3::zeros(), 1.0);
}

/// `Y` with `Y theta = M(q) qdd + c(q, qd) + g(q)`, the lumped model's
/// inverse dynamics (energy-consistent velocity products) at the state of `k`.
pub fn inverse_dynamics_regressor(
    k: &KinematicsData,
    qdd: &Vector3<f64>,
    gravity: f64,
) -> Regressor {
    let mut y = Regressor::zeros();
    acceleration_and_gravity_columns(&mut y, k, qdd, gravity);
    velocity_columns(&mut y, k, 1.0);
    y
}

/// `Y_M(a)` with `Y_M(a) theta = M(q) a`, the inertial part alone.
pub fn mass_regressor(k: &KinematicsData, a: &Vector3<f64>) -> Regressor {
    let mut y = Regressor::zeros();
    acceleration_and_gravity_columns(&mut y, k, a, 0.0);
    y
}

/// Slotine and Li's regressor, `Y theta = M(q) qr_dd + C(q, qd) qr_d + g(q)`,
/// with `C` the Christoffel matrix (so `dM/dt - 2 C` is skew symmetric).
/// `k` is the kinematics at `(q, qd)`; the Christoffel term is evaluated by
/// polarisation, which needs the kinematics at `qd + qr_d` and `qd - qr_d`
/// (an error where those rates are not finite).
pub fn slotine_li_regressor(
    mech: &Mechanism,
    k: &KinematicsData,
    qr_d: &Vector3<f64>,
    qr_dd: &Vector3<f64>,
) -> Result<Regressor> {
    let plus = KinematicsData::compute(mech, &k.q, &(k.qd + qr_d))?;
    let minus = KinematicsData::compute(mech, &k.q, &(k.qd - qr_d))?;
    let mut y = Regressor::zeros();
    acceleration_and_gravity_columns(&mut y, k, qr_dd, mech.params().gravity);
    velocity_columns(&mut y, &plus, 0.25);
    velocity_columns(&mut y, &minus, -0.25);
    Ok(y)
}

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
//! `C(qd) qr = (c(qd + qr) - c(qd - qr)) / 4`. The regressor evaluates that
//! bilinear form term by term at the one configuration of the measured
//! state (the kinematics' `dJ/dt qd` and the body's `omega x (omega x w)`
//! polarised), and it is the
//! energy-consistent lumped model ([`super::LumpedVariant::Consistent`]):
//! the paper's `c` of eq. 14 is not a Lagrangian system's and has no such `C`.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

use crate::error::{Error, Result};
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
/// `acc + g z`), with angular acceleration `alpha` and the velocity products
/// of the symmetric bilinear form at the two angular velocities `omega`,
/// `omega_r` (`omega_r = omega` gives the quadratic form of one motion),
/// seen through the Jacobians of `k`. Newton-Euler about `O_D`:
/// `f = m acc + alpha x w + omega x (omega x w)`,
/// `n = I_w alpha + omega x I_w omega + w x acc`, `tau = J^T f + J_w^T n`,
/// with `w = R h` and `I_w = R I_O R^T`: linear in `m`, `h` and `I_O`; the
/// bilinear form puts `(omega x (omega_r x w) + omega_r x (omega x w)) / 2`
/// and `(omega x I_w omega_r + omega_r x I_w omega) / 2` in place of the
/// squares.
#[inline]
fn body_columns(
    y: &mut Regressor,
    k: &KinematicsData,
    acc: &Vector3<f64>,
    alpha: &Vector3<f64>,
    omega: &Vector3<f64>,
    omega_r: &Vector3<f64>,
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
        c += v;
    };
    add(y, 2, jt * acc);
    // omega x (omega_r x w) + omega_r x (omega x w)
    //   = omega_r (omega . w) + omega (omega_r . w) - 2 (omega . omega_r) w.
    let wr = omega.dot(omega_r);
    let dots_a = [cols[0].dot(alpha), cols[1].dot(alpha), cols[2].dot(alpha)];
    let dots_w = [cols[0].dot(omega), cols[1].dot(omega), cols[2].dot(omega)];
    let dots_r = [
        cols[0].dot(omega_r),
        cols[1].dot(omega_r),
        cols[2].dot(omega_r),
    ];
    for (j, w) in cols.iter().enumerate() {
        let f = alpha.cross(w) + 0.5 * (omega_r * dots_w[j] + omega * dots_r[j]) - wr * w;
        let n = w.cross(acc);
        add(y, 3 + j, jt * f + jwt * n);
    }
    // Inertia about O_D: I_w = sum over the basis E of R E R^T.
    for j in 0..3 {
        // E = e_j e_j^T: I_w x = r_j (r_j . x), so
        // (omega x I_w omega_r + omega_r x I_w omega) / 2
        //   = (dots_r[j] omega x r_j + dots_w[j] omega_r x r_j) / 2.
        let v = 0.5 * (omega * dots_r[j] + omega_r * dots_w[j]);
        let n = cols[j] * dots_a[j] + v.cross(&cols[j]);
        add(y, 6 + j, jwt * n);
    }
    for (col, (a, b)) in [(9, (0, 1)), (10, (0, 2)), (11, (1, 2))] {
        // E = e_a e_b^T + e_b e_a^T: I_w x = r_a (r_b . x) + r_b (r_a . x).
        let iw_alpha = cols[a] * dots_a[b] + cols[b] * dots_a[a];
        let iw_omega = cols[a] * dots_w[b] + cols[b] * dots_w[a];
        let iw_omega_r = cols[a] * dots_r[b] + cols[b] * dots_r[a];
        let n = iw_alpha + 0.5 * (omega.cross(&iw_omega_r) + omega_r.cross(&iw_omega));
        add(y, col, jwt * n);
    }
}

/// The velocity products as the symmetric bilinear form of the rates
/// `qd` (of `k`) and `v`: `(dJ/dt qd)` polarised into `B(qd, v)` and the
/// same for `dJ_w/dt qd`, so that `B(qd, qd)` is `k.jacobian_dot_qd` and
/// `k.omega_jacobian_dot_qd` (src/kinematics/differential.rs). From
/// `(p - S_i) . ddp = B_ii ddalpha_i + h_i(qd)`,
/// `h_i = 2 qd_i dp . dS_i + qd_i^2 p . d2S_i - |dp|^2`, whose bilinear form
/// is `qd_i (J v) . dS_i + v_i (J qd) . dS_i + qd_i v_i p . d2S_i
/// - (J qd) . (J v)`, and `A^-1 = J B^-1` (so no inverse is formed again).
/// Returns the translational and angular parts and `J_w v`.
#[inline]
fn velocity_bilinear(
    mech: &Mechanism,
    k: &KinematicsData,
    v: &Vector3<f64>,
) -> Result<(Vector3<f64>, Vector3<f64>, Vector3<f64>)> {
    let legs = mech.legs();
    let pd = &k.p_dot;
    let pv = k.jacobian * v;
    let pp = pd.dot(&pv);
    let h = Vector3::from_fn(|i, _| {
        let (a, b) = (k.qd[i], v[i]);
        let d2s = legs[i].base_joint - k.knees[i];
        let t = &k.knee_tangents[i];
        (a * pv.dot(t) + b * pd.dot(t) + a * b * k.p.dot(&d2s) - pp) / k.b[i]
    });
    let acc = k.jacobian * h;
    let omega_v = k.omega_jacobian * v;
    let two_over_p = 2.0 / k.p_norm;
    // d/dt[(2/|p|) n x dp] polarised: (2/|p|) n x acc
    //   - ((n . dp) omega_v + (n . dp_v) omega) / |p|.
    let alpha = two_over_p * k.n.cross(&acc)
        - (0.5 * two_over_p) * (k.n.dot(pd) * omega_v + k.n.dot(&pv) * k.omega);
    if !(acc.iter().chain(alpha.iter())).all(|x| x.is_finite()) {
        return Err(Error::Numerical(format!(
            "the rates qd = [{:e}, {:e}, {:e}], qr_d = [{:e}, {:e}, {:e}] rad/s are too large: \
             the velocity products overflow",
            k.qd[0], k.qd[1], k.qd[2], v[0], v[1], v[2]
        )));
    }
    Ok((acc, alpha, omega_v))
}

/// The rotor columns and the platform's acceleration and gravity terms at
/// `qdd`, plus the velocity products `(acc_c, alpha_c)` and the angular
/// velocity pair of the bilinear form.
#[inline]
fn fill(
    y: &mut Regressor,
    k: &KinematicsData,
    qdd: &Vector3<f64>,
    gravity: f64,
    velocity: (&Vector3<f64>, &Vector3<f64>, &Vector3<f64>, &Vector3<f64>),
) {
    let (acc_c, alpha_c, omega, omega_r) = velocity;
    for i in 0..3 {
        y[(i, 0)] = qdd[i];
        y[(i, 1)] = gravity * k.q[i].cos();
    }
    let acc = k.jacobian * qdd + acc_c + Vector3::new(0.0, 0.0, gravity);
    let alpha = k.omega_jacobian * qdd + alpha_c;
    body_columns(y, k, &acc, &alpha, omega, omega_r);
}

/// `Y` with `Y theta = M(q) qdd + c(q, qd) + g(q)`, the lumped model's
/// inverse dynamics (energy-consistent velocity products) at the state of `k`.
pub fn inverse_dynamics_regressor(
    k: &KinematicsData,
    qdd: &Vector3<f64>,
    gravity: f64,
) -> Regressor {
    let mut y = Regressor::zeros();
    fill(
        &mut y,
        k,
        qdd,
        gravity,
        (
            &k.jacobian_dot_qd,
            &k.omega_jacobian_dot_qd,
            &k.omega,
            &k.omega,
        ),
    );
    y
}

/// `Y_M(a)` with `Y_M(a) theta = M(q) a`, the inertial part alone.
pub fn mass_regressor(k: &KinematicsData, a: &Vector3<f64>) -> Regressor {
    let mut y = Regressor::zeros();
    let z = Vector3::zeros();
    fill(&mut y, k, a, 0.0, (&z, &z, &z, &z));
    y
}

/// `M(q) a` for the parameters `theta` without forming `Y_M(a)`: the rotors'
/// `J_i a_i` and the platform body's Newton-Euler terms at rest,
/// `J^T (m acc + alpha x w) + J_w^T (I_w alpha + w x acc)` with
/// `acc = J a`, `alpha = J_w a`, `w = R h`, `I_w = R I_O R^T`.
pub fn mass_times(k: &KinematicsData, theta: &ParameterVector, a: &Vector3<f64>) -> Vector3<f64> {
    let p = LumpedParameters::from_vector(theta);
    let acc = k.jacobian * a;
    let alpha = k.omega_jacobian * a;
    let w = k.rotation * p.first_moment;
    let iw_alpha = k.rotation * (p.inertia * (k.rotation.transpose() * alpha));
    let f = p.platform_mass * acc + alpha.cross(&w);
    let n = iw_alpha + w.cross(&acc);
    p.joint_inertia * a + k.jacobian.transpose() * f + k.omega_jacobian.transpose() * n
}

/// Slotine and Li's regressor, `Y theta = M(q) qr_dd + C(q, qd) qr_d + g(q)`,
/// with `C` the Christoffel matrix (so `dM/dt - 2 C` is skew symmetric).
/// `k` is the kinematics at `(q, qd)`. The velocity products `c(q, qd)` are
/// a quadratic form of the rates whose coefficients (the Christoffel
/// symbols) are symmetric, so `C(q, qd) qr_d` is its symmetric bilinear
/// form `B(qd, qr_d)` (polarisation: `(c(qd + qr_d) - c(qd - qr_d)) / 4`),
/// evaluated here directly at the configuration of `k` (no second
/// kinematics). An error where the rates overflow.
pub fn slotine_li_regressor(
    mech: &Mechanism,
    k: &KinematicsData,
    qr_d: &Vector3<f64>,
    qr_dd: &Vector3<f64>,
) -> Result<Regressor> {
    let (acc_c, alpha_c, omega_r) = velocity_bilinear(mech, k, qr_d)?;
    let mut y = Regressor::zeros();
    fill(
        &mut y,
        k,
        qr_dd,
        mech.params().gravity,
        (&acc_c, &alpha_c, &k.omega, &omega_r),
    );
    Ok(y)
}

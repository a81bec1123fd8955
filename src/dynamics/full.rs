use nalgebra::{Matrix3, Vector3};

use super::body::Accumulator;
use super::{Dynamics, DynamicsTerms};
use crate::error::{Error, Result, ensure_finite};
use crate::kinematics::{KinematicsData, Motion};
use crate::mechanism::Mechanism;

/// The full rigid-body model (docs/model.md section 4), the virtual prototype:
/// three rotors, three master links, three driven links (slender rods with
/// their own transverse inertias), the platform (a ring) and an optional
/// payload, on the exact kinematics. Derivation in `docs/model.md`.
///
/// [`Dynamics::terms`] evaluates the sums of the bodies in a regrouped form
/// (see [`FullModel::motion_terms`]) that takes half the instructions of the
/// body-by-body sums; [`FullModel::terms_reference`] keeps those sums, and the
/// test suite holds the two equal to 1e-13.
#[derive(Clone, Debug)]
pub struct FullModel {
    mech: Mechanism,
    /// Rotor plus master link about the base joint axis: `I_m + I_a + m_a (L_A/2)^2`.
    master_axis_inertia: f64,
    /// Platform ring inertia in its own frame.
    platform_inertia: Matrix3<f64>,
    /// The constants of the regrouped sums.
    grouped: Grouped,
}

/// Constants of the regrouped sums of [`FullModel::terms`]. With
/// `sigma = m_s / 4 + I_t / L_B^2` and `delta = m_s / 4 - I_t / L_B^2`, a
/// driven link whose ends move as `J_S qd` and `J_D qd` adds
/// `sigma (J_S^T J_S + J_D^T J_D) + delta (J_S^T J_D + J_D^T J_S)` to `M`
/// (and the same pattern with the bias accelerations to `c`).
#[derive(Clone, Copy, Debug)]
struct Grouped {
    /// `I_m + I_a + m_a (L_A/2)^2 + sigma L_B^2`: the diagonal of `M` from
    /// each leg's fixed-axis bodies and the knee end of its driven link.
    axis: f64,
    /// `delta`, the weight of the products between the two ends of a driven link.
    delta: f64,
    /// `m_m + 3 sigma`: the platform plus the three platform ends of the driven links.
    mass: f64,
    /// Inertia of that rigid group about `O_D`, transverse to and about the
    /// platform axis: `m_m r^2 / 2 + 3 sigma r^2 / 2` and `m_m r^2 + 3 sigma r^2`.
    transverse: f64,
    axial: f64,
    /// `(m_a + m_s) g / 2` and `(m_m + 3 m_s / 2) g`, the gravity weights.
    knee_weight: f64,
    platform_weight: f64,
}

impl FullModel {
    pub fn new(mech: Mechanism) -> Self {
        let p = mech.params();
        let l = mech.link_length();
        let r = mech.radius();
        let master_axis_inertia =
            p.motor_inertia + mech.master_link_inertia() + p.master_mass * l * l / 4.0;
        let ring = p.platform_mass * r * r;
        let platform_inertia = Matrix3::from_diagonal(&Vector3::new(ring / 2.0, ring / 2.0, ring));
        let beta = mech.driven_link_inertia() / (l * l);
        let alpha = p.driven_mass / 4.0;
        let sigma = alpha + beta;
        let grouped = Grouped {
            axis: master_axis_inertia + sigma * l * l,
            delta: alpha - beta,
            mass: p.platform_mass + 3.0 * sigma,
            transverse: platform_inertia[(0, 0)] + 1.5 * sigma * r * r,
            axial: platform_inertia[(2, 2)] + 3.0 * sigma * r * r,
            knee_weight: (p.master_mass + p.driven_mass) * p.gravity / 2.0,
            platform_weight: (p.platform_mass + 1.5 * p.driven_mass) * p.gravity,
        };
        FullModel {
            platform_inertia,
            master_axis_inertia,
            grouped,
            mech,
        }
    }

    /// `M`, `c` and `g` body by body, as the model is defined (docs/model.md
    /// section 4): each body's velocity Jacobian built and squared. Slower than
    /// [`Dynamics::terms`], which regroups the same sums; kept as the reference
    /// the test suite holds it against.
    #[doc(hidden)]
    pub fn terms_reference(&self, k: &KinematicsData) -> DynamicsTerms {
        let p = self.mech.params();
        let l = self.mech.link_length();
        let r = self.mech.radius();
        let legs = self.mech.legs();
        let mut acc = Accumulator::new(p.gravity);

        // Rotors and master links turn about fixed axes; the master link's
        // centre at L_A/2 carries its weight m_a g (L_A/2) cos(alpha_i).
        for i in 0..3 {
            acc.joint_inertia(i, self.master_axis_inertia);
            acc.terms.gravity[i] += p.master_mass * p.gravity * 0.5 * l * k.q[i].cos();
        }

        // Driven links: the centre (S_i + D_i)/2 and the axis rate
        // d e1/dt = (dD_i - dS_i)/L_B. A slender rod's rotational energy is
        // I_t |d e1/dt|^2 / 2, its spin about its own axis carrying none.
        let i_driven = self.mech.driven_link_inertia();
        for (i, leg) in legs.iter().enumerate() {
            let w = k.qd[i];
            let mut j_s = Matrix3::zeros();
            j_s.set_column(i, &k.knee_tangents[i]);
            let a_s = -(k.knees[i] - leg.base_joint) * (w * w);
            let offset = r * (k.rotation * leg.radial);
            let (j_d, a_d) = platform_point(k, &offset);
            acc.point_mass(p.driven_mass, &(0.5 * (j_s + j_d)), &(0.5 * (a_s + a_d)));
            if i_driven > 0.0 {
                let inv_l = 1.0 / l;
                let j_e = (j_d - j_s) * inv_l;
                let a_e = (a_d - a_s) * inv_l;
                let jt = j_e.tr_mul(&j_e);
                acc.terms.mass_matrix += i_driven * jt;
                acc.terms.velocity_product += i_driven * j_e.tr_mul(&a_e);
            }
        }

        // Platform: a ring of mass m_m centred at O_D.
        acc.point_mass(p.platform_mass, &k.jacobian, &k.jacobian_dot_qd);
        let i_world = k.rotation * self.platform_inertia * k.rotation.transpose();
        acc.rotation(
            &i_world,
            &k.omega_jacobian,
            &k.omega,
            &k.omega_jacobian_dot_qd,
        );
        self.add_payload(k, &mut acc);
        acc.terms
    }

    /// The payload, a rigid body fixed to the platform, body by body.
    #[inline]
    fn add_payload(&self, k: &KinematicsData, acc: &mut Accumulator) {
        if let Some(load) = self.mech.payload() {
            let offset = k.rotation * load.offset;
            let (j_c, a_c) = platform_point(k, &offset);
            acc.point_mass(load.mass, &j_c, &a_c);
            let i_world = k.rotation * load.inertia * k.rotation.transpose();
            acc.rotation(
                &i_world,
                &k.omega_jacobian,
                &k.omega,
                &k.omega_jacobian_dot_qd,
            );
        }
    }

    /// `qdd = M^{-1} (tau - c - g)` at `(q, qd)`: the forward dynamics of one
    /// integrator stage, by the shortest route, [`Motion::compute`] then
    /// [`FullModel::motion_terms`] then an `L D L^T` solve of the symmetric `M`.
    /// Equal to [`Dynamics::forward_dynamics`] to rounding (the same
    /// formulas); the same errors (a state the kinematics refuses, an `M`
    /// that is not positive definite).
    #[inline]
    pub fn acceleration(
        &self,
        q: &Vector3<f64>,
        qd: &Vector3<f64>,
        tau: &Vector3<f64>,
    ) -> Result<Vector3<f64>> {
        let motion = Motion::compute(&self.mech, q, qd)?;
        let t = self.motion_terms(&motion);
        solve_spd(&t.mass_matrix, &(tau - t.velocity_product - t.gravity))
    }

    /// `M`, `c` and `g` of [`FullModel::terms_reference`], regrouped (exact,
    /// not an approximation):
    ///
    /// - the platform end `D_i` of each driven link moves with the platform, so
    ///   the three `sigma`-weighted ends join the platform as one rigid body of
    ///   mass `m_m + 3 sigma` and inertia `r^2 sigma diag(3/2, 3/2, 3)` about
    ///   `O_D` in platform axes (the points `r u_i` have centroid 0 and second
    ///   moment `r^2 diag(3/2, 3/2, 0)`);
    /// - `J_w = (2 / |p|) P` with `P = [n]x J`, and the inertia of that body,
    ///   axisymmetric about the platform axis `z_D`, gives
    ///   `J_w^T I J_w = (4 / |p|^2) (I_t P^T P + (I_a - I_t) P_z^T P_z)`, since
    ///   `z_D . (n x v) = -(n x v)_z` for every `v` (`P_z` is the last row of `P`);
    /// - the knee end `S_i` moves as `dS_i/dalpha_i dalpha_i`: one diagonal entry of
    ///   `M`, and no bias (`dS_i/dalpha_i . (S_i - B_i) = 0`);
    /// - the `delta`-weighted products between a link's two ends are rank-two
    ///   updates `e_i r_i^T + r_i e_i^T` of `M`, `r_i = J_D^T dS_i/dalpha_i`;
    /// - every `J^T` and `J_w^T = (2 / |p|) J^T [n]x^T` product of `c` is
    ///   summed first and multiplied once.
    ///
    /// The gravity terms have the lumped model's form (eq. 9, 14) with the
    /// full model's weights: `(m_a + m_s) g / 2 dS_i/dalpha_i . z` per joint and
    /// `(m_m + 3 m_s / 2) g J^T z`, the platform ends' lever arms summing to zero.
    pub fn motion_terms(&self, k: &Motion) -> DynamicsTerms {
        let c = &self.grouped;
        let legs = self.mech.legs();
        let jac = &k.jacobian;
        let n = &k.n;
        let two_over_p = 2.0 / k.p_norm;
        // P = [n]x J, and the symmetric products by their six entries.
        let pm = Matrix3::from_columns(&[
            n.cross(&jac.column(0)),
            n.cross(&jac.column(1)),
            n.cross(&jac.column(2)),
        ]);
        let lin = c.mass;
        let rot = c.transverse * two_over_p * two_over_p;
        let ax = (c.axial - c.transverse) * two_over_p * two_over_p;
        let mut m = Matrix3::zeros();
        for i in 0..3 {
            for j in i..3 {
                let v = lin * jac.column(i).dot(&jac.column(j))
                    + rot * pm.column(i).dot(&pm.column(j))
                    + ax * pm[(2, i)] * pm[(2, j)];
                m[(i, j)] = v;
                m[(j, i)] = v;
            }
        }

        // The platform axis z_D = R_D z = 2 n_z n - z, and the group's inertia
        // I = I_t 1 + (I_a - I_t) z_D z_D^T in world axes.
        let z_d = Vector3::new(2.0 * n.z * n.x, 2.0 * n.z * n.y, 2.0 * n.z * n.z - 1.0);
        let inertia =
            |x: &Vector3<f64>| c.transverse * x + ((c.axial - c.transverse) * z_d.dot(x)) * z_d;
        let omega = &k.omega;
        let alpha0 = &k.omega_jacobian_dot_qd;
        let a0 = &k.jacobian_dot_qd;
        let moment = inertia(alpha0) + omega.cross(&inertia(omega));
        // Everything of c that J^T multiplies: m a0 + (2/|p|) moment x n, and
        // the delta products' knee accelerations below.
        let mut y = lin * a0 + two_over_p * moment.cross(n);
        let mut vp = Vector3::zeros();
        for (i, leg) in legs.iter().enumerate() {
            let t = &k.knee_tangents[i];
            // o_i = D_i - p = (I - 2 n n^T) B_i, the platform end about O_D.
            let o = leg.base_joint - (2.0 * n.dot(&leg.base_joint)) * n;
            // r_i = J_D^T t_i = J^T (t_i + (2/|p|) (o_i x t_i) x n).
            let r_i = jac.tr_mul(&(t + two_over_p * o.cross(t).cross(n)));
            for j in 0..3 {
                m[(i, j)] += c.delta * r_i[j];
                m[(j, i)] += c.delta * r_i[j];
            }
            m[(i, i)] += c.axis;
            // delta J_S^T a_D: the platform end's acceleration along t_i.
            let a_d = a0 + alpha0.cross(&o) + omega.cross(&omega.cross(&o));
            vp[i] += c.delta * t.dot(&a_d);
            // delta J_D^T a_S, with a_S = -w^2 (S_i - B_i).
            let w = k.qd[i];
            let d = k.knees[i] - leg.base_joint;
            y -= (c.delta * w * w) * (d + two_over_p * o.cross(&d).cross(n));
        }
        vp += jac.tr_mul(&y);
        let gravity = Vector3::from_fn(|i, _| {
            c.knee_weight * k.knee_tangents[i].z + c.platform_weight * jac[(2, i)]
        });
        let mut acc = Accumulator::new(self.mech.params().gravity);
        acc.terms = DynamicsTerms {
            mass_matrix: m,
            velocity_product: vp,
            gravity,
        };
        if let Some(load) = self.mech.payload() {
            // A rigid body fixed to the platform, body by body (rare: no regrouping).
            let rotation = mirror_rotation(n);
            let omega_jacobian = pm * two_over_p;
            let offset = rotation * load.offset;
            let j_c = jac - offset.cross_matrix() * omega_jacobian;
            let a_c = a0 + alpha0.cross(&offset) + omega.cross(&omega.cross(&offset));
            acc.point_mass(load.mass, &j_c, &a_c);
            let i_world = rotation * load.inertia * rotation.transpose();
            acc.rotation(&i_world, &omega_jacobian, omega, alpha0);
        }
        acc.terms
    }
}

/// `R_D = (I - 2 n n^T) diag(1, 1, -1)`.
#[inline]
fn mirror_rotation(n: &Vector3<f64>) -> Matrix3<f64> {
    let mut r = Matrix3::identity() - 2.0 * n * n.transpose();
    r.column_mut(2).neg_mut();
    r
}

/// `M^{-1} rhs` for a symmetric `M` (its lower triangle is read), by
/// `M = L D L^T`; an error unless `M` is positive definite.
#[inline]
pub(crate) fn solve_spd(m: &Matrix3<f64>, rhs: &Vector3<f64>) -> Result<Vector3<f64>> {
    let d0 = m[(0, 0)];
    let l10 = m[(1, 0)] / d0;
    let l20 = m[(2, 0)] / d0;
    let d1 = m[(1, 1)] - l10 * m[(1, 0)];
    let l21 = (m[(2, 1)] - l20 * m[(1, 0)]) / d1;
    let d2 = m[(2, 2)] - l20 * m[(2, 0)] - l21 * l21 * d1;
    // NaN fails the test as well.
    if !(d0 > 0.0 && d1 > 0.0 && d2 > 0.0 && d2.is_finite()) {
        return Err(Error::Numerical(
            "the mass matrix is not positive definite".into(),
        ));
    }
    let y0 = rhs[0];
    let y1 = rhs[1] - l10 * y0;
    let y2 = rhs[2] - l20 * y0 - l21 * y1;
    let x2 = y2 / d2;
    let x1 = y1 / d1 - l21 * x2;
    let x0 = y0 / d0 - l10 * x1 - l20 * x2;
    Ok(Vector3::new(x0, x1, x2))
}

/// Velocity Jacobian and bias acceleration of the point `p + offset`, rigidly
/// attached to the platform (`offset` in world axes).
#[inline]
fn platform_point(k: &KinematicsData, offset: &Vector3<f64>) -> (Matrix3<f64>, Vector3<f64>) {
    let jac = k.jacobian - offset.cross_matrix() * k.omega_jacobian;
    let bias = k.jacobian_dot_qd
        + k.omega_jacobian_dot_qd.cross(offset)
        + k.omega.cross(&k.omega.cross(offset));
    (jac, bias)
}

impl Dynamics for FullModel {
    fn mechanism(&self) -> &Mechanism {
        &self.mech
    }

    /// The regrouped sums of [`FullModel::motion_terms`].
    fn terms(&self, k: &KinematicsData) -> DynamicsTerms {
        self.motion_terms(&Motion::from(k))
    }

    fn forward_dynamics(
        &self,
        q: &Vector3<f64>,
        qd: &Vector3<f64>,
        tau: &Vector3<f64>,
    ) -> Result<Vector3<f64>> {
        ensure_finite("tau", tau.as_slice())?;
        self.acceleration(q, qd, tau)
    }

    fn potential_energy(&self, k: &KinematicsData) -> f64 {
        let p = self.mech.params();
        let l = self.mech.link_length();
        let r = self.mech.radius();
        let mut mz = 0.0;
        for (i, leg) in self.mech.legs().iter().enumerate() {
            mz += p.master_mass * 0.5 * l * k.q[i].sin();
            let d = k.p + r * (k.rotation * leg.radial);
            mz += p.driven_mass * 0.5 * (k.knees[i].z + d.z);
        }
        mz += p.platform_mass * k.p.z;
        if let Some(load) = self.mech.payload() {
            mz += load.mass * (k.p + k.rotation * load.offset).z;
        }
        mz * p.gravity
    }
}

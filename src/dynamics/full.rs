use nalgebra::{Matrix3, Vector3};

use super::body::Accumulator;
use super::{Dynamics, DynamicsTerms};
use crate::error::{Error, Result, ensure_finite};
use crate::kinematics::{KinematicsData, Motion, all_finite};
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
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the processor has AVX (detected just above), the only
            // feature `acceleration_avx` enables.
            return unsafe { self.acceleration_avx(q, qd, tau) };
        }
        self.acceleration_portable(q, qd, tau)
    }

    /// [`FullModel::acceleration`] compiled with AVX's three-operand
    /// instructions: the same operations in the same order (Rust never fuses
    /// a multiply and an add), so the same bits, in fewer instructions.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    #[doc(hidden)]
    pub fn acceleration_avx(
        &self,
        q: &Vector3<f64>,
        qd: &Vector3<f64>,
        tau: &Vector3<f64>,
    ) -> Result<Vector3<f64>> {
        self.acceleration_portable(q, qd, tau)
    }

    /// [`FullModel::acceleration`] for any processor.
    #[inline(always)]
    #[doc(hidden)]
    pub fn acceleration_portable(
        &self,
        q: &Vector3<f64>,
        qd: &Vector3<f64>,
        tau: &Vector3<f64>,
    ) -> Result<Vector3<f64>> {
        match Motion::unless_refused(&self.mech, q, qd) {
            Some(motion) => {
                let t = self.regrouped(&motion);
                solve_spd(&t.mass_matrix, &(tau - t.velocity_product - t.gravity))
            }
            None => self.refused(q, qd, tau),
        }
    }

    /// [`FullModel::acceleration`] where the kinematics refuses the state:
    /// the error of [`Motion::compute`]. Out of line, so that the stage's
    /// motion stays in registers.
    #[cold]
    #[inline(never)]
    fn refused(
        &self,
        q: &Vector3<f64>,
        qd: &Vector3<f64>,
        tau: &Vector3<f64>,
    ) -> Result<Vector3<f64>> {
        let motion = Motion::compute_checked(&self.mech, q, qd)?;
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
    #[inline]
    pub fn motion_terms(&self, k: &Motion) -> DynamicsTerms {
        self.regrouped(k)
    }

    /// [`FullModel::motion_terms`], inlined into [`FullModel::acceleration`].
    #[inline(always)]
    fn regrouped(&self, k: &Motion) -> DynamicsTerms {
        let c = &self.grouped;
        let legs = self.mech.legs();
        let jac = &k.jacobian;
        let cols = [
            jac.column(0).into_owned(),
            jac.column(1).into_owned(),
            jac.column(2).into_owned(),
        ];
        let n = &k.n;
        // As Motion forms it (2 (1/|p|)), so that inlined the one division serves both.
        let two_over_p = 2.0 * (1.0 / k.p_norm);
        // P = [n]x J, column by column. (Not P^T P = J^T J - (J^T n) (J^T n)^T,
        // fewer operations but a difference that loses the digits of P^T P
        // where dp/dt runs along n, at small |p|, where P^T P weighs most.)
        let pm = cols.map(|col| n.cross(&col));
        let lin = c.mass;
        // The group's rotation weighs P^T P by I_t and (P^T z)(P^T z)^T by
        // I_a - I_t: P's z row by I_a in all, its x and y rows by I_t.
        let rot = c.transverse * two_over_p * two_over_p;
        let spin = c.axial * two_over_p * two_over_p;
        let entry = |i: usize, j: usize| {
            let (a, b) = (&pm[i], &pm[j]);
            lin * cols[i].dot(&cols[j]) + rot * (a.x * b.x + a.y * b.y) + spin * (a.z * b.z)
        };
        // Summed here, so that P is dead before the legs' loop (fewer values
        // live at once, fewer stored and reloaded).
        let rigid = [
            entry(0, 0),
            entry(1, 0),
            entry(2, 0),
            entry(1, 1),
            entry(2, 1),
            entry(2, 2),
        ];

        // The platform axis z_D = R_D z = 2 n_z n - z, and the group's inertia
        // I = I_t 1 + (I_a - I_t) z_D z_D^T in world axes. Its moment
        // I alpha0 + omega x I omega enters c as (2/|p|) J^T (moment x n), and
        // with omega x omega = 0, z_D x n = (n_y, -n_x, 0), omega . n = 0 and
        // z_D . n = n_z (exact for the unit n; to rounding here, a relative
        // eps of the terms):
        // moment x n = I_t alpha0 x n
        //   + (I_a - I_t) ((z_D . alpha0) (n_y, -n_x, 0) - n_z (z_D . omega) omega),
        // two dot products and one cross product instead of two inertia
        // products and two cross products.
        let z_d = Vector3::new(2.0 * n.z * n.x, 2.0 * n.z * n.y, 2.0 * n.z * n.z - 1.0);
        let omega = &k.omega;
        let alpha0 = &k.omega_jacobian_dot_qd;
        let a0 = &k.jacobian_dot_qd;
        let axial = c.axial - c.transverse;
        let moment_x_n = c.transverse * alpha0.cross(n)
            + axial
                * (z_d.dot(alpha0) * Vector3::new(n.y, -n.x, 0.0) - (n.z * z_d.dot(omega)) * omega);
        // Everything of c that J^T multiplies: m a0 + (2/|p|) moment x n, and
        // the delta products' knee accelerations below.
        let mut y = lin * a0 + two_over_p * moment_x_n;
        // A platform point at o from O_D accelerates (at qdd = 0) as
        // a0 + alpha0 x o + omega x (omega x o) = a0 + K o, with
        // K = [alpha0]x + omega omega^T - |omega|^2 I.
        let w2 = omega.norm_squared();
        let k_mat = Matrix3::new(
            omega.x * omega.x - w2,
            omega.x * omega.y - alpha0.z,
            omega.x * omega.z + alpha0.y,
            omega.y * omega.x + alpha0.z,
            omega.y * omega.y - w2,
            omega.y * omega.z - alpha0.x,
            omega.z * omega.x - alpha0.y,
            omega.z * omega.y + alpha0.x,
            omega.z * omega.z - w2,
        );
        let mut r = [[0.0; 3]; 3];
        let mut vp = Vector3::zeros();
        for (i, leg) in legs.iter().enumerate() {
            let t = &k.knee_tangents[i];
            let b = &leg.base_joint;
            // o_i = D_i - p = (I - 2 n n^T) B_i, the platform end about O_D;
            // o_i . n = -n . B_i, so (o_i x x) x n = -(n . B_i) x - (x . n) o_i.
            // B_i lies in the base plane (B_z = 0).
            let nb = n.x * b.x + n.y * b.y;
            let o = Vector3::new(b.x - 2.0 * nb * n.x, b.y - 2.0 * nb * n.y, -2.0 * nb * n.z);
            let keep = 1.0 - two_over_p * nb;
            // r_i = J_D^T t_i = J^T (t_i + (2/|p|) (o_i x t_i) x n).
            let x = keep * t - (two_over_p * t.dot(n)) * o;
            r[i] = cols.map(|col| col.dot(&x));
            // delta J_S^T a_D: the platform end's acceleration along t_i.
            vp[i] = c.delta * t.dot(&(a0 + k_mat * o));
            // delta J_D^T a_S, with a_S = -w^2 (S_i - B_i).
            let qd = k.qd[i];
            let knee = &k.knees[i];
            let d = Vector3::new(knee.x - b.x, knee.y - b.y, knee.z);
            y -= (c.delta * qd * qd) * (keep * d - (two_over_p * d.dot(n)) * o);
        }
        // The rank-two updates delta (e_i r_i^T + r_i e_i^T) and the diagonal.
        let sym = |e: f64, i: usize, j: usize| e + c.delta * (r[i][j] + r[j][i]);
        let m00 = sym(rigid[0], 0, 0) + c.axis;
        let m10 = sym(rigid[1], 1, 0);
        let m20 = sym(rigid[2], 2, 0);
        let m11 = sym(rigid[3], 1, 1) + c.axis;
        let m21 = sym(rigid[4], 2, 1);
        let m22 = sym(rigid[5], 2, 2) + c.axis;
        let m = Matrix3::new(m00, m10, m20, m10, m11, m21, m20, m21, m22);
        vp += Vector3::new(cols[0].dot(&y), cols[1].dot(&y), cols[2].dot(&y));
        let gravity = Vector3::from_fn(|i, _| {
            c.knee_weight * k.knee_tangents[i].z + c.platform_weight * jac[(2, i)]
        });
        let mut terms = DynamicsTerms {
            mass_matrix: m,
            velocity_product: vp,
            gravity,
        };
        if self.mech.payload().is_some() {
            self.add_payload_motion(k, &mut terms);
        }
        terms
    }

    /// A payload, a rigid body fixed to the platform, added body by body (no
    /// regrouping): out of line, the payload-free stage does not carry it.
    #[inline(never)]
    fn add_payload_motion(&self, k: &Motion, terms: &mut DynamicsTerms) {
        let Some(load) = self.mech.payload() else {
            return;
        };
        let n = &k.n;
        let jac = &k.jacobian;
        let two_over_p = 2.0 / k.p_norm;
        let omega_jacobian = Matrix3::from_columns(&[
            n.cross(&jac.column(0)),
            n.cross(&jac.column(1)),
            n.cross(&jac.column(2)),
        ]) * two_over_p;
        let (omega, alpha0, a0) = (&k.omega, &k.omega_jacobian_dot_qd, &k.jacobian_dot_qd);
        let rotation = mirror_rotation(n);
        let offset = rotation * load.offset;
        let j_c = jac - offset.cross_matrix() * omega_jacobian;
        let a_c = a0 + alpha0.cross(&offset) + omega.cross(&omega.cross(&offset));
        let mut acc = Accumulator::new(self.mech.params().gravity);
        acc.terms = *terms;
        acc.point_mass(load.mass, &j_c, &a_c);
        let i_world = rotation * load.inertia * rotation.transpose();
        acc.rotation(&i_world, &omega_jacobian, omega, alpha0);
        *terms = acc.terms;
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
        if !all_finite(tau) {
            ensure_finite("tau", tau.as_slice())?;
        }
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

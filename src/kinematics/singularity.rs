use nalgebra::{Matrix3, Vector3};

use super::differential::Configuration;
use crate::error::{Error, Result};
use crate::mechanism::Mechanism;

/// How close a configuration may come to a singularity before the kinematics
/// refuses it. Both measures are dimensionless and lie in `[-1, 1]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SingularityLimits {
    /// Least `|det A| / (|a_1| |a_2| |a_3|)` (parallel singularity at 0).
    pub min_det_a: f64,
    /// Least `B_ii / (|p| l)` per leg (serial singularity at 0: leg `i` at the
    /// edge of its reach; negative on the knee-in branch).
    pub min_b: f64,
}

impl Default for SingularityLimits {
    /// `1e-6` on both: the Jacobian's condition number stays below about 1e6.
    fn default() -> Self {
        SingularityLimits {
            min_det_a: 1e-6,
            min_b: 1e-6,
        }
    }
}

/// The singularity measures of a configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SingularityMeasures {
    /// `det A` in m^3.
    pub det_a: f64,
    /// `det A / (|a_1| |a_2| |a_3|)`, dimensionless: the volume spanned by the
    /// unit leg directions `p - S_i`; 0 at a parallel singularity.
    pub det_a_normalized: f64,
    /// `B_ii` in m^2.
    pub b: Vector3<f64>,
    /// `B_ii / (|p| l)`, dimensionless: the cosine between `p` and `dS_i/dalpha_i`.
    pub b_normalized: Vector3<f64>,
    /// Condition number of `J` (ratio of its extreme singular values).
    pub cond_j: f64,
}

/// How close to a singularity a configuration may come before
/// [`SingularityMeasures::warnings`] speaks (dimensionless measures; the
/// kinematics refuses only below [`SingularityLimits::default`]'s 1e-6).
pub const WARN_SINGULARITY: f64 = 0.01;

impl SingularityMeasures {
    /// Warnings for a configuration within [`WARN_SINGULARITY`] of a serial
    /// (`B_ii = 0`) or parallel (`det A = 0`) singularity: forward
    /// kinematics still has an answer there, but the working mode and the
    /// velocity maps do not. Empty when the configuration is clear of both.
    pub fn warnings(&self) -> Vec<String> {
        let mut out = Vec::new();
        let legs: Vec<String> = (0..3)
            .filter(|&i| self.b_normalized[i].abs() < WARN_SINGULARITY)
            .map(|i| (i + 1).to_string())
            .collect();
        if !legs.is_empty() {
            out.push(format!(
                "serial singularity: B_ii / (|p| l) = [{:.4}, {:.4}, {:.4}], within {WARN_SINGULARITY} of 0 \
                 for leg(s) {}: there the knee-out and knee-in branches meet (the working mode is \
                 undefined) and the leg's joint rate does not move the platform to first order",
                self.b_normalized.x,
                self.b_normalized.y,
                self.b_normalized.z,
                legs.join(", ")
            ));
        }
        if self.det_a_normalized.abs() < WARN_SINGULARITY {
            out.push(format!(
                "parallel singularity: det A normalized = {:.4}, within {WARN_SINGULARITY} of 0: \
                 the platform can move with the joints locked",
                self.det_a_normalized
            ));
        }
        out
    }
}

/// The singularity measures at joint angles `q` (no limit is applied).
///
/// Fails only where the forward kinematics does (collinear spherical joints,
/// `p = 0`) or on a non-finite `q`; at a singularity `cond_j` is infinite.
pub fn singularity_measures(mech: &Mechanism, q: &Vector3<f64>) -> Result<SingularityMeasures> {
    let c = Configuration::at(mech, q)?;
    Ok(SingularityMeasures {
        det_a: c.det_a,
        det_a_normalized: c.det_a / c.leg_direction_scale(),
        b: c.b,
        b_normalized: c.b * (1.0 / (c.p_norm * mech.link_length())),
        cond_j: jacobian_condition(&c),
    })
}

/// `cond J = sigma_max(J) / sigma_min(J) = sqrt(lambda_max(J^T J) lambda_max(J^{-1} J^{-T}))`:
/// two largest eigenvalues, each to full relative precision however
/// ill-conditioned `J` is, and six times faster than an SVD. With
/// `J = adj(A) B / det A` and `J^{-1} = B^{-1} A` both products are scaled Gram
/// matrices: `J^T J = B (adj^T adj) B / (det A)^2`, `J^{-1} J^{-T} = B^{-1} (A A^T) B^{-1}`.
fn jacobian_condition(c: &Configuration) -> f64 {
    let b = &c.b;
    if c.det_a == 0.0 || b.iter().any(|&b| b == 0.0) {
        return f64::INFINITY;
    }
    let adj = &c.adj_a;
    let scaled_adj_gram = Matrix3::from_fn(|i, j| b[i] * b[j] * adj.column(i).dot(&adj.column(j)));
    let scaled_a_gram = Matrix3::from_fn(|i, j| c.a.row(i).dot(&c.a.row(j)) / (b[i] * b[j]));
    let cond = (largest_eigenvalue(&scaled_adj_gram) * largest_eigenvalue(&scaled_a_gram)).sqrt()
        / c.det_a.abs();
    // NaN only from an overflow, so from a condition number beyond 1e150.
    if cond.is_nan() { f64::INFINITY } else { cond }
}

/// The largest eigenvalue of a symmetric positive semi-definite 3x3 matrix, to
/// full relative precision.
///
/// The closed form `lambda_k = q + 2 p cos(phi + 2 pi k / 3)`, `cos(3 phi) = r`
/// (O. K. Smith, "Eigenvalues of a symmetric 3x3 matrix", CACM 4(4), 1961) loses
/// half the digits of the largest eigenvalue when the two largest (nearly)
/// coincide (`r` near -1, where `cos(phi)` is a double root of the cubic below).
/// For `r < 0` the smallest is simple and exact instead: it is deflated and the
/// largest read from the 2x2 block left.
fn largest_eigenvalue(s: &Matrix3<f64>) -> f64 {
    let q = s.trace() / 3.0;
    let off = s.m12 * s.m12 + s.m13 * s.m13 + s.m23 * s.m23;
    let dev = (s.m11 - q).powi(2) + (s.m22 - q).powi(2) + (s.m33 - q).powi(2) + 2.0 * off;
    if dev == 0.0 {
        return q; // a multiple of the identity
    }
    let p = (dev / 6.0).sqrt();
    // det((S - q I) / p) / 2, dividing once
    let r = ((s - Matrix3::from_diagonal_element(q)).determinant() / (2.0 * p * p * p))
        .clamp(-1.0, 1.0);
    if r >= 0.0 {
        // phi <= pi/6: the largest is at least as far from the middle one as the smallest is.
        return q + 2.0 * p * cos_third_acos(r);
    }
    // cos(phi + 2 pi / 3) = -cos((acos(-r)) / 3)
    let smallest = q - 2.0 * p * cos_third_acos(-r);
    // The rows of S - smallest I span the complement of its eigenvector.
    let m = s - Matrix3::from_diagonal_element(smallest);
    let (r0, r1, r2) = (
        m.row(0).transpose(),
        m.row(1).transpose(),
        m.row(2).transpose(),
    );
    let v = [r0.cross(&r1), r0.cross(&r2), r1.cross(&r2)]
        .into_iter()
        .max_by(|a, b| a.norm_squared().total_cmp(&b.norm_squared()))
        .unwrap_or_default();
    let Some(v) = v.try_normalize(0.0) else {
        // Not reached for p > 0 (the smallest is simple); kept for safety.
        return q + 2.0 * p * (r.acos() / 3.0).cos();
    };
    let (e1, e2) = orthonormal_complement(&v);
    let (a, b, d) = (e1.dot(&(s * e1)), e1.dot(&(s * e2)), e2.dot(&(s * e2)));
    // The block's entries are at most lambda_max: their squares overflow only when
    // cond J is beyond 1e75, which then reads as infinite. A plain square root,
    // not the slower hypot.
    0.5 * (a + d) + (0.25 * (a - d) * (a - d) + b * b).sqrt()
}

/// Two unit vectors that complete the unit vector `v` to an orthonormal basis
/// (T. Duff et al., "Building an orthonormal basis, revisited", JCGT 6(1), 2017).
fn orthonormal_complement(v: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let sign = 1f64.copysign(v.z);
    let a = -1.0 / (sign + v.z);
    let b = v.x * v.y * a;
    (
        Vector3::new(1.0 + sign * v.x * v.x * a, sign * b, -sign * v.x),
        Vector3::new(b, sign + v.y * v.y * a, -v.y),
    )
}

/// `cos(acos(r) / 3)` for `r` in `[0, 1]`: the root in `[sqrt(3)/2, 1]` of the
/// Chebyshev cubic `4 c^3 - 3 c = r`, whose slope there is at least 6. Two
/// Halley steps from the chord reach full precision (relative error below
/// 2e-16 on the whole interval), in less time than `acos` and `cos`.
fn cos_third_acos(r: f64) -> f64 {
    const HALF_SQRT_3: f64 = 0.866_025_403_784_438_6;
    let mut c = HALF_SQRT_3 + (1.0 - HALF_SQRT_3) * r;
    for _ in 0..2 {
        let f = (4.0 * c * c - 3.0) * c - r;
        let df = 12.0 * c * c - 3.0;
        c -= 2.0 * f * df / (2.0 * df * df - 24.0 * c * f);
    }
    c
}

#[inline(always)]
pub(super) fn check_limits(
    mech: &Mechanism,
    c: &Configuration,
    limits: &SingularityLimits,
) -> Result<()> {
    let det = c.det_a / c.leg_direction_scale();
    // NaN (from a degenerate configuration) fails as well.
    if det.is_nan() || det.abs() < limits.min_det_a {
        return Err(Error::Singular {
            measure: "det A / (|a1| |a2| |a3|)",
            value: det,
            limit: limits.min_det_a,
            meaning: "parallel singularity: the platform gains a freedom",
        });
    }
    let scale = c.p_norm * mech.link_length();
    for i in 0..3 {
        let bn = c.b[i] / scale;
        if bn.is_nan() || bn.abs() < limits.min_b {
            return Err(Error::Singular {
                measure: ["B_11 / (|p| l)", "B_22 / (|p| l)", "B_33 / (|p| l)"][i],
                value: bn,
                limit: limits.min_b,
                meaning: "serial singularity: a leg is at the edge of its reach",
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cos_third_acos_is_exact() {
        for k in 0..=100_000 {
            let r = k as f64 / 100_000.0;
            let exact = (r.acos() / 3.0).cos();
            let c = cos_third_acos(r);
            assert!(
                (c - exact).abs() <= 3e-16 * exact,
                "r = {r}: {c} vs {exact}"
            );
        }
    }

    #[test]
    fn orthonormal_complement_completes_a_basis() {
        let mut vs = vec![
            Vector3::z(),
            -Vector3::z(),
            Vector3::x(),
            Vector3::new(1e-300, 0.0, -1.0),
        ];
        for k in 0..50 {
            let t = 0.37 * k as f64;
            vs.push(Vector3::new(
                t.cos() * (2.0 * t).sin(),
                t.sin() * (2.0 * t).sin(),
                (2.0 * t).cos(),
            ));
        }
        for v in vs {
            let v = v.normalize();
            let (e1, e2) = orthonormal_complement(&v);
            let m = Matrix3::from_columns(&[v, e1, e2]);
            assert!(
                (m.transpose() * m - Matrix3::identity()).amax() < 1e-15,
                "{v}"
            );
        }
    }

    /// `Q diag(l) Q^T` for a rotation `Q` about a skew axis.
    fn with_eigenvalues(l: [f64; 3], angle: f64) -> Matrix3<f64> {
        let axis = nalgebra::Unit::new_normalize(Vector3::new(0.3, -0.8, 0.5));
        let q = nalgebra::Rotation3::from_axis_angle(&axis, angle).into_inner();
        q * Matrix3::from_diagonal(&Vector3::from(l)) * q.transpose()
    }

    /// Against eigenvalues set by construction: simple, double at the top (the
    /// closed form's weak case), double at the bottom, triple, and 1e12 apart.
    #[test]
    fn largest_eigenvalue_is_exact() {
        let cases = [
            [3.0, 2.0, 1.0],
            [5.0, 5.0, 1.0],
            [5.0, 5.0 * (1.0 - 1e-9), 0.1],
            [5.0, 5.0 * (1.0 - 1e-5), 2.0],
            [5.0, 1.0, 1.0],
            [2.0, 2.0, 2.0],
            [1e6, 1e6, 1e-6],
            [1.0, 1e-6, 1e-12],
            [1.0, 0.0, 0.0],
        ];
        for l in cases {
            for k in 0..20 {
                let s = with_eigenvalues(l, 0.31 * k as f64);
                let got = largest_eigenvalue(&s);
                assert!(
                    (got - l[0]).abs() <= 4e-15 * l[0],
                    "{l:?}, angle {k}: {got} (error {:e})",
                    (got - l[0]) / l[0]
                );
            }
        }
        assert_eq!(
            largest_eigenvalue(&Matrix3::from_diagonal_element(0.7)),
            0.7
        );
    }
}

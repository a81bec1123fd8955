//! Joint-space dynamics `tau = M(q) qdd + c(q, qd) + g(q)` (eq. 7), with
//! `c = C(q, qd) qd`, in two models of the same machine (docs/model.md sections 4-5):
//!
//! - [`LumpedModel`]: the paper's estimate (eq. 1-14, corrected), what a
//!   controller believes;
//! - [`FullModel`]: every body with its own mass and inertia, the virtual
//!   prototype that stands in for ADAMS.
//!
//! Both implement [`Dynamics`]. A model is immutable; an evaluation reads a
//! [`KinematicsData`] and returns plain values, allocating nothing.

mod body;
mod full;
mod lumped;
pub mod model_error;
pub mod regressor;

pub use full::FullModel;
pub use lumped::{LumpedModel, LumpedVariant};

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result, ensure_finite};
use crate::kinematics::KinematicsData;
use crate::mechanism::Mechanism;

/// The three terms of the joint-space equation of motion at one state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DynamicsTerms {
    /// `M(q)`, symmetric positive definite, kg m^2.
    pub mass_matrix: Matrix3<f64>,
    /// `c(q, qd) = C(q, qd) qd`, the velocity-product (Coriolis and centripetal) torques, N m.
    pub velocity_product: Vector3<f64>,
    /// `g(q)`, the gravity torques (gradient of the potential energy), N m.
    pub gravity: Vector3<f64>,
}

impl DynamicsTerms {
    /// `tau = M qdd + c + g` (eq. 7).
    pub fn inverse_dynamics(&self, qdd: &Vector3<f64>) -> Vector3<f64> {
        self.mass_matrix * qdd + self.velocity_product + self.gravity
    }

    /// `qdd = M^{-1} (tau - c - g)`, by Cholesky factorisation of `M`.
    pub fn forward_dynamics(&self, tau: &Vector3<f64>) -> Result<Vector3<f64>> {
        self.solve_mass(&(tau - self.velocity_product - self.gravity))
    }

    /// `M^{-1} rhs`, by Cholesky factorisation; an error if `M` is not positive definite.
    pub fn solve_mass(&self, rhs: &Vector3<f64>) -> Result<Vector3<f64>> {
        let chol = self
            .mass_matrix
            .cholesky()
            .ok_or_else(|| Error::Numerical("the mass matrix is not positive definite".into()))?;
        Ok(chol.solve(rhs))
    }
}

/// Kinetic and potential energy, J. The potential is zero with every centre
/// of mass at `z = 0`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Energy {
    pub kinetic: f64,
    pub potential: f64,
}

/// Which model: the full rigid-body prototype or the paper's lumped estimate.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ModelKind {
    #[default]
    Full,
    Lumped,
}

/// A dynamics model of the wrist.
pub trait Dynamics: Send + Sync {
    /// The mechanism the model describes.
    fn mechanism(&self) -> &Mechanism;

    /// `M`, `c` and `g` at the state whose kinematics is `k`.
    fn terms(&self, k: &KinematicsData) -> DynamicsTerms;

    /// Potential energy at the configuration of `k`, J.
    fn potential_energy(&self, k: &KinematicsData) -> f64;

    /// Kinematics and dynamics terms at `(q, qd)`.
    fn evaluate(
        &self,
        q: &Vector3<f64>,
        qd: &Vector3<f64>,
    ) -> Result<(KinematicsData, DynamicsTerms)> {
        let k = KinematicsData::compute(self.mechanism(), q, qd)?;
        Ok((k, self.terms(&k)))
    }

    /// `M(q)`.
    fn mass_matrix(&self, q: &Vector3<f64>) -> Result<Matrix3<f64>> {
        Ok(self.evaluate(q, &Vector3::zeros())?.1.mass_matrix)
    }

    /// `tau = M(q) qdd + c(q, qd) + g(q)`.
    fn inverse_dynamics(
        &self,
        q: &Vector3<f64>,
        qd: &Vector3<f64>,
        qdd: &Vector3<f64>,
    ) -> Result<Vector3<f64>> {
        ensure_finite("qdd", qdd.as_slice())?;
        Ok(self.evaluate(q, qd)?.1.inverse_dynamics(qdd))
    }

    /// `qdd = M(q)^{-1} (tau - c(q, qd) - g(q))`.
    fn forward_dynamics(
        &self,
        q: &Vector3<f64>,
        qd: &Vector3<f64>,
        tau: &Vector3<f64>,
    ) -> Result<Vector3<f64>> {
        ensure_finite("tau", tau.as_slice())?;
        self.evaluate(q, qd)?.1.forward_dynamics(tau)
    }

    /// Kinetic energy `qd^T M qd / 2` and potential energy at `(q, qd)`.
    fn energy(&self, q: &Vector3<f64>, qd: &Vector3<f64>) -> Result<Energy> {
        let (k, terms) = self.evaluate(q, qd)?;
        Ok(Energy {
            kinetic: 0.5 * qd.dot(&(terms.mass_matrix * qd)),
            potential: self.potential_energy(&k),
        })
    }
}

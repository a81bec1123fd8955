//! Adaptive computed torque: Slotine and Li's passivity-based law on the
//! lumped model written as `Y theta` (docs/control.md, "Adaptive computed
//! torque"; J.-J. E. Slotine and W. Li, "On the adaptive control of robot
//! manipulators", Int. J. Robotics Research 6(3), 1987).
//!
//! With the error `e = q_d - q` and `Lambda` a positive diagonal matrix:
//!
//! - reference rates `qr_d = qd_d + Lambda e`, `qr_dd = qdd_d + Lambda de`,
//!   and the sliding variable `s = qr_d - qd = de + Lambda e`;
//! - torque `tau = Y(q, qd, qr_d, qr_dd) theta^ + K_s s`, with
//!   `K_s = K^(1/2) M_0(q) K^(1/2)` (`M_0` the nominal lumped mass matrix);
//! - adaptation `d theta^/dt = Gamma Y^T s`, projected onto the box
//!   `[theta_min, theta_max]`, with an optional dead zone on `|s|` and
//!   sigma-modification (leakage to the nominal) against noise; by default
//!   the update sees `Y` and `s` through a 10 ms low-pass
//!   ([`AdaptiveGains::filter`]) against the bias of differenced rates;
//! - a check of the gains against the sampled update's stability bound
//!   ([`AdaptiveComputedTorque::check_adaptation_bound`]).
//!
//! With the true `theta`, `M ds/dt + C s + K_s s = Y theta~`, and
//! `V = s^T M s / 2 + theta~^T Gamma^-1 theta~ / 2` has
//! `dV/dt = -s^T K_s s <= 0` (`dM/dt - 2 C` is skew symmetric for the
//! Christoffel `C` of [`slotine_li_regressor`]); the projection onto a box
//! with diagonal `Gamma` never increases `V` while the truth lies in the box.
//!
//! `Lambda` and `K` come from the paper's PD gains: with exact parameters and
//! `C = 0`, `s' = -K s` and `s = e' + Lambda e` give
//! `e'' + (Lambda + K) e' + Lambda K e = 0`, the PD's error equation
//! `e'' + K_D e' + K_P e = 0` when `Lambda + K = K_D` and `Lambda K = K_P`: the
//! real roots of `x^2 - K_D x + K_P`. So the default (400, 40) gives
//! `Lambda = K = 20`, and any gain in accuracy over the PD is the
//! adaptation's, not a higher gain's.

use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

use super::{ControlInput, ControlOutput, Controller, check_per_joint, check_step, fmt_vec3};
use crate::dynamics::regressor::{
    LumpedParameters, N_PARAMETERS, PARAMETER_NAMES, ParameterVector, Regressor,
    inverse_dynamics_regressor, mass_times, slotine_li_regressor,
};
use crate::error::{Error, Result};
use crate::kinematics::KinematicsData;
use crate::mechanism::Mechanism;
use crate::trajectory::JointPoint;

/// Where the adaptation law evaluates its regressor (the torque always uses
/// `Y(q, qd, qr_d, qr_dd)` at the measured state).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RegressorState {
    /// `d theta^/dt = Gamma Y(q, qd, qr_d, qr_dd)^T s`: Slotine and Li's law.
    #[default]
    Measured,
    /// `d theta^/dt = Gamma Y_d^T s` with `Y_d = Y(q_d, qd_d, qd_d, qdd_d)`
    /// at the reference: the adaptation of Sadegh and Horowitz's desired
    /// compensation law (DCAL). `Y_d` carries no sensor noise, so the
    /// adaptation integrates zero-mean noise instead of the bias of
    /// `Y(qd)^T s` when `qd` (through `qr_dd = qdd_d + Lambda de` and the
    /// velocity terms) and `s` share the same noise (docs/control.md).
    /// `dV/dt = -s^T K_s s + s^T (Y - Y_d) theta~`: stability is local, the
    /// second term being of the order of the errors times `theta~`.
    Desired,
}

/// The settings of [`AdaptiveComputedTorque`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptiveGains {
    /// `K_P` of the PD it replaces, 1/s^2. Default 400.
    pub kp: Vector3<f64>,
    /// `K_D` of the PD it replaces, 1/s. Default 40. Needs `K_D^2 >= 4 K_P`.
    pub kd: Vector3<f64>,
    /// The diagonal of `Gamma`, one adaptation gain per parameter (units of
    /// the parameter squared per N m rad, per s); 0 keeps a parameter at its
    /// nominal value.
    pub gamma: ParameterVector,
    /// Least value of each parameter (the projection's box).
    pub theta_min: ParameterVector,
    /// Greatest value of each parameter.
    pub theta_max: ParameterVector,
    /// Sigma-modification: leakage of the estimate towards the nominal, 1/s.
    /// Default 0 (the pure law).
    pub sigma: f64,
    /// Dead zone: no adaptation while `|s|` (rad/s) is at most this. Default 0.
    pub dead_zone: f64,
    /// Where the regressor is evaluated. Default [`RegressorState::Measured`].
    pub regressor: RegressorState,
    /// Time constant of the first-order low-pass through which the update
    /// sees `Y` and `s`, s: `d theta^/dt = Gamma Y_f^T s_f` (the torque never
    /// sees it). Default [`AdaptiveGains::DEFAULT_FILTER`]; 0 is Slotine and
    /// Li's law exactly. Differenced rates put the same noise `n` in `s`
    /// and (through `qr_dd = qdd_d + Lambda de`) in `Y`, and `Y^T s` then
    /// integrates the bias `Lambda E[n n]`; filtered, the noise of a
    /// differenced rate keeps a fraction of order `(dt / tau)^2` of its
    /// power, while the mean of `Y^T s` over the adaptation's time scale
    /// (seconds) is the same up to a lag `tau` (docs/control.md, 3b).
    pub filter: f64,
}

impl AdaptiveGains {
    /// The defaults for a machine whose nominal parameters are `nominal`:
    /// the PD's gains, adaptation of the platform body's mass, first moment
    /// and diagonal inertia (what a payload changes) and of the two leg
    /// parameters, bounds from zero (masses and inertias) to about ten times
    /// what a payload of five times the platform could add.
    pub fn defaults_for(nominal: &LumpedParameters) -> Self {
        let n = nominal.to_vector();
        let m = nominal.platform_mass;
        // A payload of up to 5 m at up to 0.05 m: first moment 0.25 m kg m,
        // inertia about O_D up to about 5 m (0.05 m)^2 + its own.
        let h_max = 10.0 * 5.0 * m * 0.05;
        let i_max = 10.0 * (n[8] + 5.0 * m * 0.05 * 0.05);
        let mut gamma = ParameterVector::zeros();
        let mut lo = ParameterVector::zeros();
        let mut hi = ParameterVector::zeros();
        for j in 0..N_PARAMETERS {
            let (g, l, h) = match j {
                0 => (2e-4, 0.0, 10.0 * n[0]),
                1 => (2e-3, 0.0, 10.0 * n[1]),
                2 => (0.5, 0.0, 10.0 * 6.0 * m),
                3..=5 => (2e-3, -h_max, h_max),
                6..=8 => (2e-5, 0.0, i_max),
                _ => (0.0, -i_max, i_max),
            };
            gamma[j] = g;
            lo[j] = l;
            hi[j] = h;
        }
        AdaptiveGains {
            kp: Vector3::repeat(400.0),
            kd: Vector3::repeat(40.0),
            gamma,
            theta_min: lo,
            theta_max: hi,
            sigma: 0.0,
            dead_zone: 0.0,
            regressor: RegressorState::Measured,
            filter: Self::DEFAULT_FILTER,
        }
    }

    /// The default time constant of the adaptation's filter, s.
    pub const DEFAULT_FILTER: f64 = FILTER_DEFAULT;

    /// `Lambda` and `K` from `K_P`, `K_D` (the real roots of
    /// `x^2 - K_D x + K_P`, `Lambda` the smaller), or an error naming the
    /// joint whose gains have complex roots.
    pub fn factor(&self) -> Result<(Vector3<f64>, Vector3<f64>)> {
        check_per_joint("kp", &self.kp, 0.0, true, "a gain")?;
        check_per_joint("kd", &self.kd, 0.0, true, "a gain")?;
        let mut lambda = Vector3::zeros();
        let mut k = Vector3::zeros();
        for i in 0..3 {
            let (kp, kd) = (self.kp[i], self.kd[i]);
            let disc = kd * kd - 4.0 * kp;
            if disc < 0.0 {
                return Err(Error::invalid(
                    "kd",
                    fmt_vec3(&self.kd),
                    format!(
                        "joint {}: adaptive computed torque factors e'' + K_D e' + K_P e into two \
                         real first-order loops, which needs K_D^2 >= 4 K_P (K_D >= {} for \
                         K_P = {kp}); an underdamped PD has no such factorisation",
                        i + 1,
                        2.0 * kp.sqrt()
                    ),
                ));
            }
            // The smaller root by the stable formula (no cancellation).
            let big = 0.5 * (kd + disc.sqrt());
            lambda[i] = kp / big;
            k[i] = big;
        }
        Ok((lambda, k))
    }

    /// Every setting usable: gains as [`Self::factor`] wants, adaptation
    /// gains finite and non-negative, a box that holds `nominal`, sigma and
    /// the dead zone finite and non-negative.
    pub fn validate(&self, nominal: &ParameterVector) -> Result<()> {
        self.factor()?;
        for j in 0..N_PARAMETERS {
            let name = PARAMETER_NAMES[j].0;
            let g = self.gamma[j];
            if !(g.is_finite() && g >= 0.0) {
                return Err(Error::invalid(
                    format!("gamma.{name}"),
                    g,
                    "an adaptation gain must be finite and at least 0",
                ));
            }
            let (lo, hi, n) = (self.theta_min[j], self.theta_max[j], nominal[j]);
            if !(lo.is_finite() && hi.is_finite() && lo <= n && n <= hi) {
                return Err(Error::invalid(
                    format!("theta_min.{name}, theta_max.{name}"),
                    format!("[{lo}, {hi}]"),
                    format!("the bounds must be finite and hold the nominal value {n}"),
                ));
            }
        }
        for (key, v) in [
            ("sigma", self.sigma),
            ("dead_zone", self.dead_zone),
            ("filter", self.filter),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::invalid(key, v, "must be finite and at least 0"));
            }
        }
        Ok(())
    }
}

/// What the law computes at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptiveLaw {
    /// The commanded torque, N m.
    pub tau: Vector3<f64>,
    /// `d theta^/dt` of the continuous law without its filter (dead zone and
    /// leakage included, before projection).
    pub theta_rate: ParameterVector,
    /// The sliding variable `s = de + Lambda e`, rad/s.
    pub s: Vector3<f64>,
    /// The regressor the update uses (`Y`, or `Y_d` with
    /// [`RegressorState::Desired`]).
    pub update_regressor: Regressor,
}

/// The fastest mode of the adaptation on a reference and the bound that the
/// sampled update needs (see [`AdaptiveComputedTorque::adaptation_bound`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptationBound {
    /// The largest `omega^2 = lambda_max(M_0^-1 Y Gamma Y^T)` met, 1/s^2.
    pub omega2: f64,
    /// Where: the reference's time, s.
    pub at: f64,
    /// Each parameter's part of `omega2` there, `gamma_j Y_j^T M_0^-1 Y_j`
    /// (their sum bounds `omega2` from above).
    pub parts: ParameterVector,
    /// The largest `omega^2` for which the sampled loop is stable, 1/s^2.
    pub limit: f64,
}

/// Default of [`AdaptiveGains::filter`], s.
/// 10 ms: a cutoff of 100 rad/s, five times the loop's `K = 20` 1/s, keeps
/// the default gains (fastest mode about 31 rad/s on the circle of
/// scenarios/adaptive-payload.toml) at less than half of the sampled
/// update's bound, and takes the bias of differenced rates below the
/// ideal-sensor error (docs/control.md, 3b).
const FILTER_DEFAULT: f64 = 0.01;

/// Adaptive computed torque (Slotine-Li) on the lumped model of `mech`.
#[derive(Clone, Debug)]
pub struct AdaptiveComputedTorque {
    mech: Mechanism,
    gains: AdaptiveGains,
    lambda: Vector3<f64>,
    k_sqrt: Vector3<f64>,
    nominal: ParameterVector,
    theta: ParameterVector,
    /// The filtered regressor and sliding variable of the update, and
    /// whether they hold a sample yet (the first step starts them there).
    y_f: Regressor,
    s_f: Vector3<f64>,
    primed: bool,
}

impl AdaptiveComputedTorque {
    /// The law on the estimate's mechanism `mech` (its payload, if any, is
    /// part of the nominal parameters), starting from the nominal estimate.
    pub fn new(mech: Mechanism, gains: AdaptiveGains) -> Result<Self> {
        let mut nominal = LumpedParameters::of_mechanism(&mech);
        if let Some(load) = mech.payload() {
            nominal = nominal.with_payload(load);
        }
        let nominal = nominal.to_vector();
        gains.validate(&nominal)?;
        let (lambda, k) = gains.factor()?;
        Ok(AdaptiveComputedTorque {
            mech,
            gains,
            lambda,
            k_sqrt: k.map(f64::sqrt),
            nominal,
            theta: nominal,
            y_f: Regressor::zeros(),
            s_f: Vector3::zeros(),
            primed: false,
        })
    }

    /// The current estimate `theta^`.
    pub fn theta(&self) -> &ParameterVector {
        &self.theta
    }

    /// The nominal `theta` (where a reset returns).
    pub fn nominal(&self) -> &ParameterVector {
        &self.nominal
    }

    /// Sets the estimate (clamped into the box), e.g. to start a test from a
    /// known error.
    pub fn set_theta(&mut self, theta: &ParameterVector) {
        self.theta =
            theta.zip_zip_map(&self.gains.theta_min, &self.gains.theta_max, |t, lo, hi| {
                t.clamp(lo, hi)
            });
    }

    pub fn gains(&self) -> &AdaptiveGains {
        &self.gains
    }

    /// `Lambda`, 1/s.
    pub fn lambda(&self) -> Vector3<f64> {
        self.lambda
    }

    /// The continuous-time law at the state of `k` (kinematics at the
    /// measured `q`, `qd`) with the estimate `theta`, without the update's
    /// filter.
    pub fn law(
        &self,
        k: &KinematicsData,
        reference: &JointPoint,
        theta: &ParameterVector,
    ) -> Result<AdaptiveLaw> {
        let mut law = self.torque_and_regressor(k, reference, theta)?;
        law.theta_rate = self.rate(&law.update_regressor, &law.s, theta);
        Ok(law)
    }

    /// [`Self::law`] without `theta_rate` (left 0): what a step with the
    /// update's filter needs.
    #[inline]
    fn torque_and_regressor(
        &self,
        k: &KinematicsData,
        reference: &JointPoint,
        theta: &ParameterVector,
    ) -> Result<AdaptiveLaw> {
        let e = reference.q - k.q;
        let de = reference.qd - k.qd;
        let qr_d = reference.qd + self.lambda.component_mul(&e);
        let qr_dd = reference.qdd + self.lambda.component_mul(&de);
        let s = qr_d - k.qd;
        let y = slotine_li_regressor(&self.mech, k, &qr_d, &qr_dd)?;
        // K_s s = K^(1/2) M_0 K^(1/2) s.
        let a = self.k_sqrt.component_mul(&s);
        let m0_a = mass_times(k, &self.nominal, &a);
        let tau = y * theta + self.k_sqrt.component_mul(&m0_a);
        let update_regressor = match self.gains.regressor {
            RegressorState::Measured => y,
            // Y(q_d, qd_d, qd_d, qdd_d) = M qdd_d + C(qd_d) qd_d + g is the
            // inverse dynamics at the reference (C(qd) qd = c(qd)).
            RegressorState::Desired => {
                let kd = KinematicsData::compute(&self.mech, &reference.q, &reference.qd)?;
                inverse_dynamics_regressor(&kd, &reference.qdd, self.mech.params().gravity)
            }
        };
        Ok(AdaptiveLaw {
            tau,
            theta_rate: ParameterVector::zeros(),
            s,
            update_regressor,
        })
    }

    /// `Gamma Y^T s` outside the dead zone, less the leakage.
    #[inline]
    fn rate(&self, y: &Regressor, s: &Vector3<f64>, theta: &ParameterVector) -> ParameterVector {
        let mut theta_rate = ParameterVector::zeros();
        if s.norm() > self.gains.dead_zone {
            theta_rate += self.gains.gamma.component_mul(&y.tr_mul(s));
        }
        if self.gains.sigma > 0.0 {
            theta_rate -=
                self.gains.sigma * self.gains.gamma.component_mul(&(theta - self.nominal));
        }
        theta_rate
    }

    /// The nominal lumped mass matrix `M_0(q)` at the configuration of `k`.
    fn nominal_mass(&self, k: &KinematicsData) -> Matrix3<f64> {
        Matrix3::from_columns(&[
            mass_times(k, &self.nominal, &Vector3::x()),
            mass_times(k, &self.nominal, &Vector3::y()),
            mass_times(k, &self.nominal, &Vector3::z()),
        ])
    }

    /// How fast the adaptation is against what a period `dt` allows.
    ///
    /// Linearised about exact tracking with the nominal mass, the error
    /// `theta~` and `s` obey `s' = -K s - M_0^-1 Y theta~`,
    /// `theta~' = Gamma Y^T s_f`, `s_f` the filtered `s`: in the modes of
    /// `M_0^-1 Y Gamma Y^T` (eigenvalues `omega^2`), a damped oscillator at
    /// `omega` per mode. The controller samples it: explicit Euler over
    /// `dt` for `s` (the held torque) and `theta` (the update), the filter's
    /// `s_f += a (s - s_f)` with `a = dt / (tau + dt)`. Without a filter the
    /// recursion `s+ = (1 - dt K) s - dt z`, `z+ = z + dt omega^2 s` has
    /// `|lambda|^2 = det = 1 - dt K + dt^2 omega^2`: stable for
    /// `omega^2 dt < K` (the gradient update's `Gamma |Y|^2 dt < 2` in the
    /// plant's metric, with the loop's damping in place of the 2); with a
    /// filter the bound is found on the three-state recursion
    /// ([`sampled_limit`]), about `K / tau + K^2` for `tau >> dt`. `points` are reference
    /// samples `(t, point)`, where `Y = Y(q_d, qd_d, qd_d, qdd_d)` (zero
    /// error); `K` is the least of the joints'. An error where the
    /// kinematics refuse a point.
    pub fn adaptation_bound(
        &self,
        points: impl IntoIterator<Item = (f64, JointPoint)>,
        dt: f64,
    ) -> Result<AdaptationBound> {
        let (_, k) = self.gains.factor()?;
        let k_min = k.min();
        let g = self.mech.params().gravity;
        let mut out = AdaptationBound {
            omega2: 0.0,
            at: 0.0,
            parts: ParameterVector::zeros(),
            limit: sampled_limit(k_min, dt, self.filter_coefficient(dt)),
        };
        for (t, r) in points {
            let kin = KinematicsData::compute(&self.mech, &r.q, &r.qd)?;
            let y = inverse_dynamics_regressor(&kin, &r.qdd, g);
            let Some(chol) = self.nominal_mass(&kin).cholesky() else {
                continue;
            };
            // L^-1 Y Gamma^(1/2): its Gram matrix has the eigenvalues of
            // M_0^-1 Y Gamma Y^T.
            let mut b = y;
            for j in 0..N_PARAMETERS {
                let mut c = b.column_mut(j);
                c *= self.gains.gamma[j].sqrt();
            }
            let lb = chol.l().solve_lower_triangular(&b).unwrap_or(b);
            let gram = lb * lb.transpose();
            let omega2 = gram.symmetric_eigenvalues().max();
            if omega2 > out.omega2 {
                out.omega2 = omega2;
                out.at = t;
                out.parts = ParameterVector::from_fn(|j, _| lb.column(j).norm_squared());
            }
        }
        Ok(out)
    }

    /// `a` of the update's filter `s_f += a (s - s_f)` at the period `dt`
    /// (backward Euler of `tau s_f' = s - s_f`, stable for every `dt`); 1
    /// without a filter.
    fn filter_coefficient(&self, dt: f64) -> f64 {
        dt / (self.gains.filter + dt)
    }

    /// [`Self::adaptation_bound`] on `points`, refused when the fastest mode
    /// is at or beyond the bound: the error names the adaptation gain with
    /// the largest part, the mode, the bound and the scale the gains need.
    pub fn check_adaptation_bound(
        &self,
        points: impl IntoIterator<Item = (f64, JointPoint)>,
        dt: f64,
    ) -> Result<AdaptationBound> {
        let b = self.adaptation_bound(points, dt)?;
        if b.omega2 < b.limit {
            return Ok(b);
        }
        let j = b.parts.imax();
        let name = PARAMETER_NAMES[j].0;
        let scale = b.limit / b.omega2;
        Err(Error::invalid(
            format!("gamma.{name}"),
            self.gains.gamma[j],
            format!(
                "the adaptation is too fast for the control period of {dt} s: its fastest mode, \
                 omega^2 = lambda_max(M_0^-1 Y Gamma Y^T) = {:.4e} 1/s^2 at t = {:.3} s of the \
                 reference ({:.0} % of it from gamma.{name}), is beyond the sampled update's \
                 stability bound {:.4e} 1/s^2 (K = {} 1/s, filter {} s); the update would \
                 diverge or chatter. Scale the adaptation gains by less than {:.3e} \
                 (gamma.{name} < {:.3e} with the others as given)",
                b.omega2,
                b.at,
                100.0 * b.parts[j] / b.parts.sum(),
                b.limit,
                self.gains.factor()?.1.min(),
                self.gains.filter,
                scale,
                self.gains.gamma[j] * scale,
            ),
        ))
    }
}

/// The largest `omega^2` for which the sampled adaptation of
/// [`AdaptiveComputedTorque::adaptation_bound`] is stable with the loop rate
/// `k`, the period `dt` and the filter coefficient `a`: the spectral radius
/// of the recursion in `(s, s_f, z)` (`z = M_0^-1 Y theta~` in one mode),
/// `s+ = (1 - dt k) s - dt z`, `s_f+ = (1 - a) s_f + a s`,
/// `z+ = z + dt omega^2 s_f+`, stays below 1. Bisection on `omega^2` (the
/// recursion is stable at small `omega^2` for `dt k < 2`).
pub fn sampled_limit(k: f64, dt: f64, a: f64) -> f64 {
    let radius = |w2: f64| {
        let m = Matrix3::new(
            1.0 - dt * k,
            0.0,
            -dt,
            a,
            1.0 - a,
            0.0,
            dt * w2 * a,
            dt * w2 * (1.0 - a),
            1.0,
        );
        m.complex_eigenvalues()
            .iter()
            .map(|l| l.norm())
            .fold(0.0, f64::max)
    };
    // The stable range starts above 0 (at 0 the integrator has radius 1):
    // halve down from 1/dt^2 to a stable point, then bisect.
    let mut hi = 4.0 / (dt * dt);
    let mut lo = 1.0 / (dt * dt);
    while radius(lo) >= 1.0 && lo > 1e-12 {
        hi = lo;
        lo *= 0.5;
    }
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if radius(mid) < 1.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

impl Controller for AdaptiveComputedTorque {
    fn name(&self) -> &str {
        "adaptive CT"
    }

    /// Back to the nominal estimate, the filter empty.
    fn reset(&mut self) {
        self.theta = self.nominal;
        self.primed = false;
    }

    fn step(&mut self, input: &ControlInput, dt: f64) -> Result<ControlOutput> {
        check_step(input, dt)?;
        let k = KinematicsData::compute(&self.mech, &input.q, &input.qd)?;
        let used = self.theta;
        let filtered = self.gains.filter > 0.0;
        let law = if filtered {
            self.torque_and_regressor(&k, &input.reference, &used)?
        } else {
            self.law(&k, &input.reference, &used)?
        };
        let rate = if filtered {
            if self.primed {
                let a = self.filter_coefficient(dt);
                self.y_f += a * (law.update_regressor - self.y_f);
                self.s_f += a * (law.s - self.s_f);
            } else {
                self.y_f = law.update_regressor;
                self.s_f = law.s;
                self.primed = true;
            }
            self.rate(&self.y_f, &self.s_f, &used)
        } else {
            law.theta_rate
        };
        // Explicit Euler over the period, then the projection onto the box
        // (the Gamma-metric projection, since Gamma is diagonal).
        let next = used + dt * rate;
        self.set_theta(&next);
        // No PD gains: K_P, K_D only set Lambda and K. The estimate logged is
        // the one the torque was computed with.
        Ok(ControlOutput {
            tau: law.tau,
            gains: None,
            estimate: Some(used),
        })
    }
}

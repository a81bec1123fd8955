//! Integration of the plant over one control period with the torque held:
//! classical fixed-step RK4, or Dormand-Prince 5(4) with error control.

use nalgebra::SVector;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// The plant state `x = [q, qd]`.
pub type State = SVector<f64, 6>;

/// How the plant is integrated.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum IntegratorConfig {
    /// Classical fourth-order Runge-Kutta with a fixed step, s (the last step
    /// of a control period is shortened to land on its end).
    Rk4 { step: f64 },
    /// Dormand-Prince 5(4) with local error control: the error of each step,
    /// measured component-wise against `atol + rtol |x|` in the RMS norm, stays
    /// below 1; steps between `min_step` and `max_step`.
    DormandPrince {
        rtol: f64,
        atol: f64,
        max_step: f64,
        min_step: f64,
    },
}

/// RK4 at 1 ms, one step per control period at the default 1 kHz: the
/// paper's experiment's setting, chosen by the work-precision study
/// (`spw bench integrators`, docs/simulation.md).
impl Default for IntegratorConfig {
    fn default() -> Self {
        IntegratorConfig::Rk4 { step: 1e-3 }
    }
}

impl IntegratorConfig {
    /// Checks the values, naming the key that is wrong.
    pub fn validate(&self) -> Result<()> {
        let pos = |key: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(Error::invalid(key, v, "must be a positive number"))
            }
        };
        match *self {
            IntegratorConfig::Rk4 { step } => pos("sim.integrator.step", step),
            IntegratorConfig::DormandPrince {
                rtol,
                atol,
                max_step,
                min_step,
            } => {
                pos("sim.integrator.rtol", rtol)?;
                pos("sim.integrator.atol", atol)?;
                pos("sim.integrator.max_step", max_step)?;
                pos("sim.integrator.min_step", min_step)?;
                if min_step > max_step {
                    return Err(Error::invalid(
                        "sim.integrator.min_step",
                        min_step,
                        format!("must not exceed max_step = {max_step}"),
                    ));
                }
                Ok(())
            }
        }
    }
}

/// Classical RK4's stability interval on the negative real axis: the mode
/// `x' = -lambda x` decays under steps `h` only while `h lambda` is below this
/// (the root of `|1 - z + z^2/2 - z^3/6 + z^4/24| = 1` at z = 2.7853; Hairer &
/// Wanner, Solving ODEs II, section IV.2). Beyond it the stiff mode grows
/// from step to step until the nonlinearity caps it: with the Coulomb
/// friction's steep slope near zero rate, the integration rings at every
/// velocity reversal.
pub const RK4_STABILITY_LIMIT: f64 = 2.785;

/// An integrator with the state it carries from one period to the next (the
/// adaptive step size) and its work counters.
#[derive(Clone, Debug)]
pub struct Integrator {
    config: IntegratorConfig,
    next_step: f64,
    /// Accepted steps so far.
    pub steps: usize,
    /// Rejected (retried) steps so far.
    pub rejected: usize,
    /// Right-hand-side evaluations so far.
    pub evaluations: usize,
}

// Dormand-Prince 5(4) tableau (Dormand & Prince 1980; Hairer, Norsett & Wanner,
// Solving ODEs I, table 5.2).
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
// Differences between the 5th-order and the embedded 4th-order weights.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;

impl Integrator {
    pub fn new(config: IntegratorConfig) -> Result<Self> {
        config.validate()?;
        let next_step = match config {
            IntegratorConfig::Rk4 { step } => step,
            IntegratorConfig::DormandPrince {
                max_step, min_step, ..
            } => (1e-4f64).clamp(min_step, max_step),
        };
        Ok(Integrator {
            config,
            next_step,
            steps: 0,
            rejected: 0,
            evaluations: 0,
        })
    }

    pub fn config(&self) -> &IntegratorConfig {
        &self.config
    }

    /// The step the adaptive integrator will try next (the fixed step for
    /// RK4), s: with the counters, all the state it carries between periods.
    pub fn next_step(&self) -> f64 {
        self.next_step
    }

    /// Restores the step to try next (a co-simulation master rolling back);
    /// kept within the configured bounds.
    pub fn set_next_step(&mut self, h: f64) {
        self.next_step = match self.config {
            IntegratorConfig::Rk4 { step } => step,
            IntegratorConfig::DormandPrince {
                max_step, min_step, ..
            } if h.is_finite() => h.clamp(min_step, max_step),
            IntegratorConfig::DormandPrince { .. } => self.next_step,
        };
    }

    /// Advances `x` from `t0` to `t1` under `f(t, x) -> dx/dt`.
    pub fn advance<F>(&mut self, f: &mut F, t0: f64, t1: f64, x: &mut State) -> Result<()>
    where
        F: FnMut(f64, &State) -> Result<State>,
    {
        match self.config {
            IntegratorConfig::Rk4 { step } => {
                let n = ((t1 - t0) / step - 1e-9).ceil().max(1.0) as usize;
                let h = (t1 - t0) / n as f64;
                for i in 0..n {
                    let t = t0 + i as f64 * h;
                    *x = self.rk4_step(f, t, h, x)?;
                }
                Ok(())
            }
            IntegratorConfig::DormandPrince {
                rtol,
                atol,
                max_step,
                min_step,
            } => self.dopri_advance(f, t0, t1, x, rtol, atol, max_step, min_step),
        }
    }

    fn rk4_step<F>(&mut self, f: &mut F, t: f64, h: f64, x: &State) -> Result<State>
    where
        F: FnMut(f64, &State) -> Result<State>,
    {
        let k1 = f(t, x)?;
        let k2 = f(t + 0.5 * h, &(x + k1 * (0.5 * h)))?;
        let k3 = f(t + 0.5 * h, &(x + k2 * (0.5 * h)))?;
        let k4 = f(t + h, &(x + k3 * h))?;
        self.steps += 1;
        self.evaluations += 4;
        Ok(x + (k1 + 2.0 * k2 + 2.0 * k3 + k4) * (h / 6.0))
    }

    #[allow(clippy::too_many_arguments)]
    fn dopri_advance<F>(
        &mut self,
        f: &mut F,
        t0: f64,
        t1: f64,
        x: &mut State,
        rtol: f64,
        atol: f64,
        max_step: f64,
        min_step: f64,
    ) -> Result<()>
    where
        F: FnMut(f64, &State) -> Result<State>,
    {
        let mut t = t0;
        // The held torque changes at t0, so the derivative is re-evaluated
        // here rather than carried over (FSAL only within a period).
        let mut k1 = f(t, x)?;
        self.evaluations += 1;
        while t < t1 {
            let remaining = t1 - t;
            let mut h = self.next_step.min(max_step);
            let last = h >= remaining * (1.0 - 1e-12);
            if last {
                h = remaining;
            }
            let k2 = f(t + C2 * h, &(*x + k1 * (A21 * h)))?;
            let k3 = f(t + C3 * h, &(*x + (k1 * A31 + k2 * A32) * h))?;
            let k4 = f(t + C4 * h, &(*x + (k1 * A41 + k2 * A42 + k3 * A43) * h))?;
            let k5 = f(
                t + C5 * h,
                &(*x + (k1 * A51 + k2 * A52 + k3 * A53 + k4 * A54) * h),
            )?;
            let k6 = f(
                t + h,
                &(*x + (k1 * A61 + k2 * A62 + k3 * A63 + k4 * A64 + k5 * A65) * h),
            )?;
            let x_new = *x + (k1 * B1 + k3 * B3 + k4 * B4 + k5 * B5 + k6 * B6) * h;
            let k7 = f(t + h, &x_new)?;
            self.evaluations += 6;
            let err_vec = (k1 * E1 + k3 * E3 + k4 * E4 + k5 * E5 + k6 * E6 + k7 * E7) * h;
            let mut sum = 0.0;
            for i in 0..6 {
                let sc = atol + rtol * x[i].abs().max(x_new[i].abs());
                sum += (err_vec[i] / sc).powi(2);
            }
            let err = (sum / 6.0).sqrt();
            if !err.is_finite() {
                return Err(Error::Numerical(format!(
                    "the adaptive integrator met a non-finite state at t = {t:.6} s"
                )));
            }
            let factor = if err == 0.0 {
                5.0
            } else {
                (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
            };
            if err <= 1.0 {
                t = if last { t1 } else { t + h };
                *x = x_new;
                k1 = k7;
                self.steps += 1;
                // A step shortened to land on t1 says nothing about the next one.
                if !last {
                    self.next_step = (h * factor).clamp(min_step, max_step);
                }
            } else {
                self.rejected += 1;
                if h <= min_step {
                    return Err(Error::Numerical(format!(
                        "the adaptive integrator cannot meet its tolerance at t = {t:.6} s with the smallest step \
                         {min_step:e} s (error ratio {err:.3e})"
                    )));
                }
                self.next_step = (h * factor).clamp(min_step, max_step);
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The harmonic oscillator `q'' = -w^2 q` in each of the three joints with
    /// different frequencies, exact solution `q = cos(w t)`.
    fn oscillator(_t: f64, x: &State) -> Result<State> {
        let w = [1.0, 2.0, 3.0];
        let mut d = State::zeros();
        for i in 0..3 {
            d[i] = x[i + 3];
            d[i + 3] = -w[i] * w[i] * x[i];
        }
        Ok(d)
    }

    fn exact(t: f64) -> State {
        let w = [1.0f64, 2.0, 3.0];
        let mut x = State::zeros();
        for i in 0..3 {
            x[i] = (w[i] * t).cos();
            x[i + 3] = -w[i] * (w[i] * t).sin();
        }
        x
    }

    fn run(config: IntegratorConfig, periods: usize, period: f64) -> (State, Integrator) {
        let mut integ = Integrator::new(config).unwrap();
        let mut x = exact(0.0);
        let mut f = oscillator;
        for k in 0..periods {
            integ
                .advance(&mut f, k as f64 * period, (k + 1) as f64 * period, &mut x)
                .unwrap();
        }
        (x, integ)
    }

    #[test]
    fn rk4_is_fourth_order() {
        let err =
            |h: f64| (run(IntegratorConfig::Rk4 { step: h }, 100, 0.02).0 - exact(2.0)).norm();
        let (e1, e2) = (err(2e-3), err(1e-3));
        let order = (e1 / e2).log2();
        assert!((order - 4.0).abs() < 0.1, "observed order {order}");
        assert!(e2 < 1e-9);
    }

    #[test]
    fn rk4_lands_on_the_period_end_with_a_step_that_does_not_divide_it() {
        let (x, integ) = run(IntegratorConfig::Rk4 { step: 3e-4 }, 10, 1e-3);
        assert_eq!(integ.steps, 40, "4 equal steps of 2.5e-4 s per period");
        assert!((x - exact(0.01)).norm() < 1e-12);
    }

    #[test]
    fn dormand_prince_meets_its_tolerance() {
        for tol in [1e-6, 1e-9] {
            let cfg = IntegratorConfig::DormandPrince {
                rtol: tol,
                atol: tol,
                max_step: 0.1,
                min_step: 1e-12,
            };
            let (x, integ) = run(cfg, 20, 0.1);
            let err = (x - exact(2.0)).abs().max();
            // The global error of 2 s over ~tens of steps stays within a small
            // multiple of the local tolerance.
            assert!(err < 20.0 * tol, "tol {tol:e}: error {err:e}");
            assert!(err > 1e-4 * tol, "suspiciously exact: {err:e}");
            assert!(integ.steps > 20);
        }
    }

    #[test]
    fn bad_integrator_settings_are_named() {
        let e = Integrator::new(IntegratorConfig::Rk4 { step: 0.0 })
            .unwrap_err()
            .to_string();
        assert!(e.contains("sim.integrator.step"), "{e}");
        let e = Integrator::new(IntegratorConfig::DormandPrince {
            rtol: 1e-6,
            atol: -1.0,
            max_step: 1e-3,
            min_step: 1e-9,
        })
        .unwrap_err()
        .to_string();
        assert!(e.contains("atol"), "{e}");
    }
}
